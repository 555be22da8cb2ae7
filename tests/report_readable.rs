//! The report and the plots as a person reads them: numbers at their precision (no float noise
//! in the page's text nor in any committed SVG's labels), the calibration and the self-check as
//! tables that fit the page, energy budgets titled by their physics (never by a sweep's hash),
//! h(t) on one clock zero at impact, restored energy as median and range over seeds, the
//! tradeoff plot's title inside it and every rung named, convergence's α on its own axis. The
//! layout checks run in headless Chromium (skipped, printing why, when it is absent).

mod common;

use assert_cmd::Command;
use common::browser::{self, unescape};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `html` without its `open`…`close` blocks.
fn without(html: &str, open: &str, close: &str) -> String {
    let mut kept = String::new();
    let mut rest = html;
    while let Some(i) = rest.find(open) {
        kept.push_str(&rest[..i]);
        rest = rest[i..].find(close).map(|j| &rest[i + j + close.len()..]).unwrap_or("");
    }
    kept + rest
}

/// The text of `html` a person reads: tags, scripts and styles removed.
fn page_text(html: &str) -> String {
    let html = without(&without(html, "<script", "</script>"), "<style", "</style>");
    let mut text = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                text.push(' ');
            }
            _ if !in_tag => text.push(c),
            _ => {}
        }
    }
    unescape(&text)
}

/// The contents of every `<text>` element of an SVG.
fn svg_texts(svg: &str) -> String {
    let mut out = String::new();
    for part in svg.split("<text").skip(1) {
        if let Some(end) = part.find("</text>") {
            let inner = &part[..end];
            out.push_str(&page_text(&inner[inner.find('>').map(|i| i + 1).unwrap_or(0)..]));
            out.push(' ');
        }
    }
    out
}

/// Numbers in `text` written with more than 6 significant digits (`117.75999999999999`),
/// long integers that are no measurements (dates, hashes of digits) aside.
fn noisy_numbers(text: &str) -> Vec<String> {
    let mut out = vec![];
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let starts =
            chars[i].is_ascii_digit() && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '.'));
        if !starts {
            i += 1;
            continue;
        }
        let mut j = i;
        while j < chars.len() && (chars[j].is_ascii_digit() || chars[j] == '.') {
            j += 1;
        }
        let token: String = chars[i..j].iter().collect::<String>().trim_end_matches('.').to_string();
        let followed_by_word = j < chars.len() && chars[j].is_alphabetic() && chars[j] != 'e';
        if token.contains('.') && !followed_by_word {
            let digits: String = token.chars().filter(|c| c.is_ascii_digit()).collect();
            if digits.trim_start_matches('0').len() > 6 {
                out.push(token);
            }
        }
        i = j.max(i + 1);
    }
    out
}

#[test]
fn the_noise_finder_finds_noise_and_only_noise() {
    assert_eq!(
        noisy_numbers("U* = 1.3999990273767304 m/s, St 117.75999999999999"),
        vec!["1.3999990273767304", "117.75999999999999"]
    );
    assert!(noisy_numbers("St = 117.8, 0.000125 s, 2026-12-24, frame 12345678, 1.2e-7, v0.1.0").is_empty());
}

/// Every committed report's page text and SVG labels: no number with more than 6 significant
/// digits.
#[test]
fn committed_reports_show_no_float_noise() {
    let mut files = vec![];
    for dir in ["reports/demo", "reports/tradeoff", "reports/tradeoff-bounce", "reports/calibration/run"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "svg" || x == "html") {
                files.push(p);
            }
        }
    }
    assert!(files.len() > 10, "{files:?}");
    let mut bad = vec![];
    for p in &files {
        let text = std::fs::read_to_string(p).unwrap();
        let readable = if p.extension().unwrap() == "html" {
            // The inline SVGs' labels are checked as the SVG files are; their tooltips too.
            page_text(&text)
        } else {
            svg_texts(&text)
        };
        for n in noisy_numbers(&readable) {
            bad.push(format!("{}: {n}", p.strip_prefix(root()).unwrap().display()));
        }
    }
    assert!(bad.is_empty(), "float noise where a person reads:\n{}", bad.join("\n"));
}

/// A sweep named by hashes, with several seeds at each St (their restored energies differ),
/// timeseries whose clock starts before impact, and an analysis run with its impact time.
fn write_fixture(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let outcomes = dir.join("outcomes.csv");
    let mut o = String::from(
        "run_id,particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,impact_speed_m_s,splashed,ep_over_ek,origin\n",
    );
    for (i, u) in [0.5, 0.5, 1.0, 1.0].iter().enumerate() {
        o += &format!(
            "r{i},P3,silicone-oil-1055,0.000121,2520,0.0105,0.0205,{u},false,{},synthetic\n",
            0.1 + 0.01 * i as f64
        );
    }
    std::fs::write(&outcomes, o).unwrap();
    let sweep = dir.join("sweep");
    std::fs::create_dir_all(sweep.join("cases")).unwrap();
    std::fs::write(sweep.join("manifest.json"), r#"{"model": "simulate", "scene": "inputs/bounce-2d.toml"}"#)
        .unwrap();
    let mut k = 0;
    for (speed, st) in [(0.5, 0.6), (1.0, 1.2), (2.0, 2.4)] {
        for seed in 1..=3u64 {
            k += 1;
            let id = format!("{:016x}", 0x0dbf_ffbb_d459_af00u64 + k);
            let case = sweep.join("cases").join(&id);
            std::fs::create_dir_all(&case).unwrap();
            std::fs::write(
                case.join("case.json"),
                format!(r#"{{"id": "{id}", "seed": {seed}, "values": {{"drop.speed_m_s": {speed}}}}}"#),
            )
            .unwrap();
            let e = 0.1 / st + 0.02 * seed as f64;
            std::fs::write(
                case.join("summary.json"),
                format!(
                    r#"{{"particle": "P3", "liquid": "silicone-oil-1055", "impact_speed_m_s": {speed}, "stokes": {st},
                    "particle_weber": 7.439999999999998, "wall_drag_beta": 0.5, "restored_energy_ratio": {e},
                    "splashed": false, "bounced": true, "seed": {seed}, "impact_time_s": 0.0004}}"#
                ),
            )
            .unwrap();
            let mut ts = String::from("time_s,com_z_m,kinetic_energy_j,dissipated_energy_j\n");
            for i in 0..20 {
                let t = i as f64 * 1e-4;
                ts += &format!("{t},{},{},{}\n", 1e-3 + (t - 4e-4).abs(), 1e-6 * (1.0 - t), 1e-6 * t);
            }
            std::fs::write(case.join("timeseries.csv"), ts).unwrap();
        }
    }
    let analysis = dir.join("analysis_run");
    std::fs::create_dir_all(&analysis).unwrap();
    let mut frames = String::from("frame,time_s,height_m\n");
    for i in 0..15 {
        frames += &format!("{i},{},{}\n", i as f64 / 5000.0, 1e-3 + 1e-5 * i as f64);
    }
    std::fs::write(analysis.join("frames.csv"), frames).unwrap();
    std::fs::write(analysis.join("summary.json"), r#"{"impact_time_s": 0.0012}"#).unwrap();
    (outcomes, sweep, analysis)
}

/// Chromium's layout of a page: the document's and every table's and plot's right edge
/// against the page width, filled in by a script added to a copy of the page.
fn layout(bin: &Path, page: &Path) -> serde_json::Value {
    let html = std::fs::read_to_string(page).unwrap();
    let probe = r#"<script>window.addEventListener('load', function () { setTimeout(function () {
      var w = document.documentElement.clientWidth;
      var wide = Array.prototype.slice.call(document.querySelectorAll('table, svg.plot, pre'))
        .filter(function (e) { var b = e.getBoundingClientRect(); return b.width > 0 && b.right > w + 1; })
        .map(function (e) { return (e.id || e.getAttribute('data-plot') || e.tagName) + ' ' + Math.round(e.getBoundingClientRect().right); });
      var vis = function (id) { var e = document.getElementById(id); if (!e) return null; var b = e.getBoundingClientRect(); return b.width > 0 && b.height > 0; };
      var rows = Array.prototype.slice.call(document.querySelectorAll('#selfcheck-table tr[data-pass]'))
        .map(function (r) { return [r.cells[0].textContent, r.cells[1].textContent, r.getAttribute('data-pass')]; });
      var out = document.createElement('pre'); out.id = 'layout-probe';
      out.textContent = JSON.stringify({ client_width: w, scroll_width: document.documentElement.scrollWidth,
        too_wide: wide, selfcheck_json_visible: vis('selfcheck'), selfcheck_table_visible: vis('selfcheck-table'),
        calibration_visible: vis('calibration-result'), selfcheck_rows: rows,
        json_link: (document.getElementById('selfcheck-json') || {}).href || null });
      document.body.appendChild(out); }, 0); });</script>"#;
    let probed = html.replace("</body>", &format!("{probe}</body>"));
    browser::probe(bin, page.parent().unwrap(), "layout", &probed, "layout-probe", Some("1280,900"))
}

#[test]
fn report_tables_and_plots_read_well() {
    let tmp = tempfile::tempdir().unwrap();
    let (outcomes, sweep, analysis) = write_fixture(tmp.path());
    let out = tmp.path().join("report");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["compare", "--quiet", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sweep)
        .arg("--analysis")
        .arg(&analysis)
        .arg("--calibration")
        .arg(root().join("reports/calibration/run/calibration.json"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let text = page_text(&html);

    // 1. The calibration: named columns, α to its precision, no JSON.
    assert!(html.contains("<table id=\"calibration-result\">"), "no calibration table");
    assert!(html.contains("<th>α (bridge strength)</th><td>50.8</td>"));
    assert!(html.contains("<td>9.9 (6.9 – 14.2)</td>"), "onset not to its interval");
    let calibration = &text[text.find("Calibration").unwrap()..];
    for raw in ["{", "}", "\"", "[", "27.999", "50.839"] {
        let upto = calibration.find("Self-check").unwrap_or(calibration.len());
        assert!(!calibration[..upto].contains(raw), "raw JSON `{raw}` in the calibration section");
    }

    // 2. The self-check: a table; its JSON hidden, for programs.
    assert!(html.contains("<table id=\"selfcheck-table\">"));
    assert!(html.contains("<pre id=\"selfcheck\" hidden>"), "the self-check JSON is shown to the reader");

    // 3. Energy budgets titled by the scene and the physics, never by a hash.
    let titles: Vec<&str> = html
        .split("<h2 id=\"energy_")
        .skip(1)
        .map(|s| &s[s.find('>').unwrap() + 1..s.find("</h2>").unwrap()])
        .collect();
    assert!(!titles.is_empty(), "no energy budget");
    for t in &titles {
        assert!(t.starts_with("Energy budget of bounce-2d, drop.speed_m_s = "), "{t}");
        for part in ["St = ", "We_p = 7.44", "μ = 1.05 Pa·s", "β = 0.5", "seed "] {
            assert!(t.contains(part), "`{part}` not in the title `{t}`");
        }
        let hashless =
            t.chars().collect::<Vec<_>>().windows(16).all(|w| !w.iter().all(|c| c.is_ascii_hexdigit()));
        assert!(hashless, "a hash in the title `{t}`");
    }

    // 4. h(t) on one clock: zero at each source's impact, said on the axis.
    let height = std::fs::read_to_string(out.join("height.csv")).unwrap();
    assert!(height.lines().next().unwrap().contains("time_since_impact_s"), "{height}");
    let rows: Vec<Vec<String>> = csv::Reader::from_reader(height.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(|c| c.to_string()).collect())
        .collect();
    let sim_first = rows.iter().find(|r| r[1] == "simulated").unwrap();
    assert!((sim_first[2].parse::<f64>().unwrap() + 4e-4).abs() < 1e-12, "simulated clock: {sim_first:?}");
    let film_first = rows.iter().find(|r| r[0] == "analysis_run").unwrap();
    assert!((film_first[2].parse::<f64>().unwrap() + 1.2e-3).abs() < 1e-12, "analysis clock: {film_first:?}");
    assert!(html.contains("time since impact"), "the axis does not say the time zero");

    // 5. Restored energy over seeds: the median with the range, the seeds faint.
    let energy = std::fs::read_to_string(out.join("restored_energy.csv")).unwrap();
    let median: Vec<Vec<String>> = csv::Reader::from_reader(energy.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(|c| c.to_string()).collect::<Vec<_>>())
        .filter(|r| r[0].contains("median and range over seeds"))
        .collect();
    assert_eq!(median.len(), 3, "{energy}");
    for r in &median {
        let st: f64 = r[2].parse().unwrap();
        let (y, lo, hi): (f64, f64, f64) =
            (r[3].parse().unwrap(), r[6].parse().unwrap(), r[7].parse().unwrap());
        let base = 0.1 / st;
        assert!(
            (y - (base + 0.04)).abs() < 1e-9
                && (lo - (base + 0.02)).abs() < 1e-9
                && (hi - (base + 0.06)).abs() < 1e-9,
            "{r:?}"
        );
    }
    assert_eq!(energy.lines().filter(|l| l.contains("single runs")).count(), 9);

    let Some(bin) = browser::chromium_or_skip("the browser part") else { return };
    let l = layout(&bin, &out.join("index.html"));
    assert_eq!(l["too_wide"].as_array().unwrap().len(), 0, "wider than the page: {}", l["too_wide"]);
    assert!(l["scroll_width"].as_f64() <= l["client_width"].as_f64(), "the page scrolls sideways: {l}");
    assert_eq!(l["calibration_visible"], true, "{l}");
    assert_eq!(l["selfcheck_table_visible"], true, "{l}");
    assert_eq!(l["selfcheck_json_visible"], false, "the raw self-check JSON is visible: {l}");
    let rows = l["selfcheck_rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "{l}");
    assert!(rows.iter().all(|r| r[2] == "yes"), "a self-check failed: {l}");
    assert!(l["json_link"].as_str().unwrap().starts_with("data:application/json"), "{l}");
}

#[test]
fn the_committed_demo_page_fits_and_its_selfcheck_is_a_table() {
    let Some(bin) = browser::chromium_or_skip("the layout check") else { return };
    // The probe is written beside the page's own files, so its images load.
    let page = root().join("reports/demo/index.html");
    let l = layout(&bin, &page);
    assert_eq!(l["too_wide"].as_array().unwrap().len(), 0, "wider than the page: {}", l["too_wide"]);
    assert_eq!(l["selfcheck_json_visible"], false, "{l}");
    let rows = l["selfcheck_rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "{l}");
    assert!(rows.iter().all(|r| r[2] == "yes"), "{l}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("time since impact"), "h(t) does not say its time zero");
}

/// An SVG's layout in Chromium: every `<text>`'s box against the picture's, and the labels.
fn svg_layout(bin: &Path, svg: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(svg).unwrap();
    let probe = r#"<script>window.addEventListener('load', function () {
      var svg = document.querySelector('svg'); var box = svg.getBoundingClientRect();
      var out_of = Array.prototype.slice.call(svg.querySelectorAll('text')).filter(function (t) {
        var b = t.getBoundingClientRect(); return b.left < box.left - 0.5 || b.right > box.right + 0.5 || b.top < box.top - 0.5 || b.bottom > box.bottom + 0.5; })
        .map(function (t) { return t.textContent; });
      var labels = Array.prototype.slice.call(svg.querySelectorAll('text.point-label tspan')).map(function (t) { return t.textContent; });
      var pre = document.createElement('pre'); pre.id = 'svg-probe';
      pre.textContent = JSON.stringify({ outside: out_of, labels: labels }); document.body.appendChild(pre); });</script>"#;
    let page = format!("<!DOCTYPE html><html><body style=\"margin:0\">{text}{probe}</body></html>");
    browser::probe(bin, svg.parent().unwrap(), "svg", &page, "svg-probe", None)
}

#[test]
fn tradeoff_plots_fit_their_title_and_name_every_rung() {
    for dir in ["reports/tradeoff", "reports/tradeoff-bounce"] {
        let dir = root().join(dir);
        let svg = std::fs::read_to_string(dir.join("tradeoff.svg")).unwrap();
        let table = std::fs::read_to_string(dir.join("tradeoff.csv")).unwrap();
        let settings: Vec<String> =
            csv::Reader::from_reader(table.as_bytes()).records().map(|r| r.unwrap()[0].to_string()).collect();
        let labels = svg_texts(svg.split("class=\"point-labels\"").nth(1).unwrap_or(""));
        for s in &settings {
            assert!(labels.contains(s.as_str()), "{}: rung `{s}` not named on the plot", dir.display());
        }
        let Some(bin) = browser::chromium_or_skip("the browser part") else { continue };
        for file in ["tradeoff.svg", "analysis_tradeoff.svg"] {
            let l = svg_layout(&bin, &dir.join(file));
            assert_eq!(
                l["outside"].as_array().unwrap().len(),
                0,
                "{file}: text outside the picture: {}",
                l["outside"]
            );
        }
        let l = svg_layout(&bin, &dir.join("tradeoff.svg"));
        let drawn: Vec<&str> = l["labels"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
        for s in &settings {
            assert!(drawn.contains(&s.as_str()), "rung `{s}` not drawn");
        }
    }
}

#[test]
fn convergence_puts_alpha_on_its_own_axis() {
    let svg = std::fs::read_to_string(root().join("reports/calibration/run/convergence.svg")).unwrap();
    let panels: Vec<&str> = svg.split("data-plot=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]).collect();
    assert!(panels.contains(&"convergence_onset") && panels.contains(&"convergence_alpha"), "{panels:?}");
    let ylabels: Vec<String> = svg
        .split("class=\"ylabel\"")
        .skip(1)
        .map(|s| unescape(&s[s.find('>').unwrap() + 1..s.find("</text>").unwrap()]))
        .collect();
    assert!(
        ylabels.iter().all(|l| !(l.contains('α') && l.contains("s_c"))),
        "α and s_c on one axis: {ylabels:?}"
    );
    assert!(ylabels.iter().any(|l| l == "α"), "{ylabels:?}");
    if let Some(bin) = browser::chromium_or_skip("the layout check") {
        let l = svg_layout(&bin, &root().join("reports/calibration/run/convergence.svg"));
        assert_eq!(l["outside"].as_array().unwrap().len(), 0, "{}", l["outside"]);
    }
}
