//! `splashlab onset` and `splashlab compare` driven as a user would, including bad input.

mod common;

use assert_cmd::Command;
use common::browser;
use common::*;
use predicates::prelude::*;
use std::path::Path;

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn csv_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| h.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

#[test]
fn onset_writes_brackets_fits_probabilities_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let out = tmp.path().join("onsets");
    splashlab()
        .args(["onset", "--quiet"])
        .arg(&outcomes)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("P2 in water: U* = 1.300 m/s [1.000 – 1.600]"));
    let rows = csv_rows(&out.join("onsets.csv"));
    assert_eq!(rows.len(), Expected::GROUPS);
    let water = rows.iter().find(|r| r["liquid"] == "water").unwrap();
    let f = |k: &str| water[k].parse::<f64>().unwrap();
    assert_eq!((f("u_star_m_s"), f("u_low_m_s"), f("u_high_m_s")), (1.3, 1.0, 1.6));
    // We_p = 3840 · 138e-6 · U² / 0.072; St = (2/9) · 3840 · 138e-6 · U / 1e-3.
    assert!(
        (f("particle_weber_low") - 7.36).abs() < 1e-9
            && (f("particle_weber_high") - 7.36 * 2.56).abs() < 1e-9
    );
    assert!((f("stokes_star") - 117.76 * 1.3).abs() < 1e-9);
    assert!(f("logistic_u50_m_s") > 1.0 && f("logistic_u50_m_s") < 1.6);
    assert!(
        f("logistic_u50_low_m_s") < f("logistic_u50_m_s")
            && f("logistic_u50_m_s") < f("logistic_u50_high_m_s")
    );
    assert!((f("logistic_particle_weber50") - 7.36 * f("logistic_u50_m_s").powi(2)).abs() < 1e-9);
    assert_eq!(water["n_runs"], "12");
    // The oil runs have no splash verdict: no onset, said in the note, empty cells rather than NaN.
    let oil = rows.iter().find(|r| r["liquid"] == "silicone-oil-1055").unwrap();
    assert_eq!(oil["u_star_m_s"], "");
    assert!(oil["note"].contains("without a splash verdict"), "{}", oil["note"]);
    for r in &rows {
        for (k, v) in r {
            assert!(!["nan", "inf", "-inf"].contains(&v.to_ascii_lowercase().as_str()), "{k} = {v}");
        }
    }
    assert_eq!(csv_rows(&out.join("probabilities.csv")).len(), 4 + 3);
    let svg = |id: &str| std::fs::read_to_string(out.join(format!("{id}.svg"))).unwrap();
    assert!(svg("onset_P2_water").contains("data-series=\"logistic fit in ln U\""));
    assert!(svg("onset_P2_water")
        .contains("data-series=\"N_S/N per speed\" data-origin=\"measured\" data-points=\"4\""));
    // One mixed speed only: no ML fit; Firth's fit instead, said so in the legend and the table.
    assert!(svg("onset_P2_glycerol-85wt").contains("data-series=\"logistic fit in ln U (Firth)\""));
    // U* as a dashed line drawn before (under) the N_S/N points: both stay visible.
    let gly_svg = svg("onset_P2_glycerol-85wt");
    let line = gly_svg.find("data-series=\"U* = 2.5 m/s, bracket 2–3 m/s\"").expect("the U* line");
    let points = gly_svg.find("data-series=\"N_S/N per speed\"").unwrap();
    assert!(line < points, "U* drawn over the points");
    assert!(gly_svg[line..points].contains("stroke-dasharray"));
    let gly = rows.iter().find(|r| r["liquid"] == "glycerol-85wt").unwrap();
    assert_eq!(gly["logistic_method"], "firth");
    assert_eq!(water["logistic_method"], "maximum_likelihood");
    let u50: f64 = gly["logistic_u50_m_s"].parse().unwrap();
    assert!(u50 > 2.0 && u50 < 3.0, "{u50}");
    assert!(out.join("onset_P2_water.csv").is_file());
    assert!(!out.join("onset_P3_silicone-oil-1055.svg").exists(), "no verdicts, no plot");
}

#[test]
fn onset_of_degenerate_data_gives_notes_not_nan() {
    let tmp = tempfile::tempdir().unwrap();
    let mut s = format!("{OUTCOMES_HEADER}\n");
    for (u, sp) in [(1.0, true), (1.0, true), (2.0, true)] {
        s += &format!("r,v,P1,water,76e-6,2520,1e-3,0.072,{u},,,,{sp},,,,,ok,\n");
    }
    for (u, sp) in [(1.0, false), (2.0, true)] {
        s += &format!("r,v,P2,water,138e-6,3840,1e-3,0.072,{u},,,,{sp},,,,,ok,\n");
    }
    let p = tmp.path().join("o.csv");
    std::fs::write(&p, s).unwrap();
    let out = tmp.path().join("out");
    splashlab().args(["onset", "--quiet"]).arg(&p).arg("--out").arg(&out).assert().success();
    let rows = csv_rows(&out.join("onsets.csv"));
    assert!(rows[0]["note"].contains("all 3 outcomes are successes"), "{}", rows[0]["note"]);
    assert!(rows[0]["note"].contains("no speed at which no run splashed"), "{}", rows[0]["note"]);
    assert!(rows[1]["note"].contains("none to all within one speed step"), "{}", rows[1]["note"]);
    assert_eq!(rows[1]["logistic_method"], "firth", "{}", rows[1]["note"]);
    assert_eq!(rows[1]["u_star_m_s"], "1.5");
    for r in &rows {
        for (k, v) in r {
            assert!(!["nan", "inf", "-inf"].contains(&v.to_ascii_lowercase().as_str()), "{k} = {v}");
        }
    }
}

#[test]
fn another_unit_in_the_outcomes_is_named_and_nothing_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let header = OUTCOMES_HEADER
        .replace("impact_speed_m_s,impact_speed_err_m_s", "impact_speed_mm_s,impact_speed_err_mm_s");
    let outcomes = write_outcomes(tmp.path(), &header);
    let sweep = write_sweep(tmp.path());
    let out = tmp.path().join("out");
    splashlab().args(["onset"]).arg(&outcomes).arg("--out").arg(&out).assert().code(2).stderr(
        predicate::str::contains("outcomes.csv: column impact_speed_mm_s: expected `impact_speed_m_s`"),
    );
    splashlab()
        .args(["compare", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("outcomes.csv: column impact_speed_mm_s"));
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(tmp.path())
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
            .count(),
        0
    );
}

#[test]
fn a_missing_column_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let header = OUTCOMES_HEADER.replace("surface_tension_n_m,", "");
    let p = tmp.path().join("o.csv");
    std::fs::write(&p, format!("{header}\n")).unwrap();
    splashlab()
        .args(["onset"])
        .arg(&p)
        .arg("--out")
        .arg(tmp.path().join("out"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("o.csv: column surface_tension_n_m: missing required column"));
}

#[test]
fn a_simulation_folder_without_summary_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let empty = tmp.path().join("not_a_run");
    std::fs::create_dir_all(empty.join("case1")).unwrap();
    std::fs::write(empty.join("case1").join("timeseries.csv"), "time_s\n0\n").unwrap();
    let out = tmp.path().join("out");
    splashlab()
        .args(["compare", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&empty)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not_a_run/summary.json").and(predicate::str::contains("missing")));
    assert!(!out.exists());
}

#[test]
fn a_summary_without_stokes_is_named_and_a_bad_timeseries_column_too() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let run = tmp.path().join("run");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::write(run.join("summary.json"), r#"{"splashed": false, "particle_weber": 3.0}"#).unwrap();
    let go = || {
        splashlab()
            .args(["compare", "--experiment"])
            .arg(&outcomes)
            .arg("--simulation")
            .arg(&run)
            .arg("--out")
            .arg(tmp.path().join("out"))
            .assert()
            .code(2)
    };
    go().stderr(predicate::str::contains("run/summary.json: field stokes: missing"));
    std::fs::write(run.join("summary.json"), r#"{"splashed": false, "particle_weber": 3.0, "stokes": 1.0}"#)
        .unwrap();
    std::fs::write(run.join("timeseries.csv"), "time_ms,com_z_m\n0,1\n").unwrap();
    go().stderr(predicate::str::contains("timeseries.csv: column time_ms: expected `time_s`"));
}

#[test]
fn compare_reads_onsets_from_the_onset_command_and_labels_measured_data() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let sweep = write_sweep(tmp.path());
    let onsets = tmp.path().join("onsets");
    splashlab().args(["onset", "--quiet"]).arg(&outcomes).arg("--out").arg(&onsets).assert().success();
    let out = tmp.path().join("report");
    splashlab()
        .args(["compare", "--quiet", "--experiment"])
        .arg(&outcomes)
        .arg("--onsets")
        .arg(onsets.join("onsets.csv"))
        .arg("--simulation")
        .arg(&sweep)
        .arg("--show")
        .arg("st0.3")
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("Onsets: read from"));
    assert!(html.contains("data-series=\"onset (bracket)\" data-origin=\"measured\" data-points=\"2\""));
    assert!(!html.contains("synthetic-camera analysis"));
    // --show picks the energy budget shown.
    assert!(out.join("energy_st0_3.svg").is_file() && !out.join("energy_st0_1.svg").exists());
    let e = splashlab()
        .args(["compare", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sweep)
        .args(["--show", "nope", "--out"])
        .arg(tmp.path().join("r2"))
        .assert()
        .code(2);
    e.stderr(predicate::str::contains("--show: no simulated run named `nope`"));
}

/// Outcomes with the impact metrics: P2 in water measured (We computed by the reader from ρ_l, φ,
/// U, D₀ and σ), P3 in silicone oil from the synthetic camera with `drop_weber` written.
fn write_metric_outcomes(dir: &Path) -> std::path::PathBuf {
    let header = format!(
        "{OUTCOMES_HEADER},origin,d0_m,d0_err_m,beta_max,beta_max_err,restitution,restitution_err,\
         liquid_density_kg_m3,packing_fraction,drop_weber,drop_weber_err"
    );
    let mut s = format!("{header}\n");
    for (i, (u, d0, b)) in [(1.0, 2.6e-3, 1.8), (1.3, 2.5e-3, 2.1), (1.6, 2.7e-3, 2.4)].iter().enumerate() {
        s += &format!(
            "w{i},w{i}.cine,P2,water,138e-6,3840,1e-3,0.072,{u},0.01,,,false,0,false,,,ok,,measured,{d0},0.02e-3,\
             {b},0.03,,,998,0.59,,\n"
        );
    }
    for (i, (u, e, ek, we)) in [(0.5, 0.31, 0.095, 40.0), (1.0, 0.26, 0.066, 160.0)].iter().enumerate() {
        s += &format!(
            "o{i},o{i}.cine,P3,silicone-oil-1055,362e-6,3930,1.055,0.0212,{u},0.005,,,,0,true,{ek},,ok,,synthetic,\
             2.9e-3,0.01e-3,1.2,0.02,{e},0.004,960,0.59,{we},{}\n",
            we * 0.02
        );
    }
    let p = dir.join("outcomes.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn num(r: &std::collections::HashMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = `{}`", r[k]))
}

#[test]
fn onset_plots_beta_max_against_we_and_restitution_against_st_from_the_outcomes() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_metric_outcomes(tmp.path());
    let out = tmp.path().join("onsets");
    splashlab().args(["onset", "--quiet"]).arg(&outcomes).arg("--out").arg(&out).assert().success();
    for id in ["beta_max_weber", "restitution_stokes"] {
        assert!(out.join(format!("{id}.svg")).is_file() && out.join(format!("{id}.csv")).is_file(), "{id}");
    }
    let rows = csv_rows(&out.join("beta_max_weber.csv"));
    assert_eq!(rows.len(), 5);
    // We = ρ_susp U² D₀ / σ with ρ_susp = φ ρ_p + (1 − φ) ρ_l; its error from U's and D₀'s.
    let rho = 0.59 * 3840.0 + 0.41 * 998.0;
    for (i, &(u, d0, b)) in
        [(1.0f64, 2.6e-3f64, 1.8f64), (1.3, 2.5e-3, 2.1), (1.6, 2.7e-3, 2.4)].iter().enumerate()
    {
        let r = rows.iter().find(|r| r["label"].starts_with(&format!("w{i},"))).unwrap();
        assert_eq!((r["series"].as_str(), r["origin"].as_str()), ("P2 in water", "measured"));
        let we = rho * u * u * d0 / 0.072;
        let err = we * ((2.0 * 0.01 / u).powi(2) + (0.02e-3 / d0).powi(2)).sqrt();
        assert!((num(r, "drop_weber") - we).abs() < 1e-9 * we, "{r:?} against {we}");
        assert!((num(r, "drop_weber_low") - (we - err)).abs() < 1e-9 * we);
        assert!((num(r, "drop_weber_high") - (we + err)).abs() < 1e-9 * we);
        assert_eq!(num(r, "beta_max"), b);
        assert!((num(r, "beta_max_low") - (b - 0.03)).abs() < 1e-12);
    }
    let oil: Vec<_> = rows.iter().filter(|r| r["series"] == "P3 in silicone-oil-1055").collect();
    assert_eq!(oil.len(), 2);
    assert!(oil.iter().all(|r| r["origin"] == "synthetic-camera analysis"));
    assert_eq!(num(oil[0], "drop_weber"), 40.0);
    assert!((num(oil[0], "drop_weber_high") - 40.8).abs() < 1e-9);
    let rows = csv_rows(&out.join("restitution_stokes.csv"));
    let series: std::collections::BTreeSet<(String, String)> =
        rows.iter().map(|r| (r["series"].clone(), r["origin"].clone())).collect();
    let syn = "synthetic-camera analysis".to_string();
    assert_eq!(
        series.into_iter().collect::<Vec<_>>(),
        vec![
            ("E_p/E_k, P3 in silicone-oil-1055".to_string(), syn.clone()),
            ("restitution e, P3 in silicone-oil-1055".to_string(), syn)
        ]
    );
    let e0 = rows.iter().find(|r| r["series"].starts_with("restitution") && r["label"] == "o0").unwrap();
    let st = 2.0 / 9.0 * 3930.0 * 362e-6 * 0.5 / 1.055;
    assert!((num(e0, "stokes") - st).abs() < 1e-9 * st);
    assert_eq!(num(e0, "restitution_or_ep_over_ek"), 0.31);
    assert!((num(e0, "restitution_or_ep_over_ek_low") - 0.306).abs() < 1e-12);
    let svg = std::fs::read_to_string(out.join("beta_max_weber.svg")).unwrap();
    assert!(svg.contains("data-series=\"P2 in water\" data-origin=\"measured\" data-points=\"3\""));
    screenshot_shows_the_series(&out.join("beta_max_weber.svg"), [0x00, 0x72, 0xB2]);
    // A table without the metrics draws neither figure.
    let plain = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let out2 = tmp.path().join("plain");
    splashlab().args(["onset", "--quiet"]).arg(&plain).arg("--out").arg(&out2).assert().success();
    assert!(!out2.join("beta_max_weber.svg").exists() && !out2.join("restitution_stokes.svg").exists());
}

#[test]
fn compare_draws_the_metric_figures_with_the_simulated_restitution_labelled() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_metric_outcomes(tmp.path());
    let sim = tmp.path().join("sim");
    for (name, st, up, u, ratio) in [("a", 0.2, 0.15, 0.5, 0.09), ("b", 0.6, 0.05, 0.5, 0.01)] {
        let d = sim.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(
            d.join("summary.json"),
            format!(
                r#"{{"particles": 10, "dimensions": 2, "stokes": {st}, "particle_weber": 300.0, "splashed": false,
 "bounced": true, "restored_energy_ratio": {ratio}, "max_upward_com_velocity_m_s": {up},
 "impact_speed_m_s": {u}, "wall_drag_beta": 0.5}}"#
            ),
        )
        .unwrap();
    }
    let out = tmp.path().join("report");
    splashlab()
        .args(["compare", "--quiet", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sim)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("data-plot=\"beta_max_weber\"") && html.contains("data-plot=\"restitution_stokes\"")
    );
    let rows = csv_rows(&out.join("restitution_stokes.csv"));
    let sim_e: Vec<_> =
        rows.iter().filter(|r| r["series"].starts_with("restitution e = max upward")).collect();
    assert_eq!(sim_e.len(), 2);
    assert!(sim_e.iter().all(|r| r["origin"] == "simulated" && r["series"].ends_with("simulation, β = 0.5")));
    assert_eq!((sim_e[0]["label"].as_str(), num(sim_e[0], "restitution_or_ep_over_ek")), ("a", 0.15 / 0.5));
    assert_eq!(num(sim_e[1], "restitution_or_ep_over_ek"), 0.05 / 0.5);
    let sim_ek: Vec<_> = rows.iter().filter(|r| r["series"] == "E_p/E_k, simulation, β = 0.5").collect();
    assert_eq!(
        sim_ek.iter().map(|r| num(r, "restitution_or_ep_over_ek")).collect::<Vec<_>>(),
        vec![0.09, 0.01]
    );
    assert!(sim_ek.iter().all(|r| r["origin"] == "simulated"));
    let beta = csv_rows(&out.join("beta_max_weber.csv"));
    assert_eq!(beta.len(), 5);
    assert!(beta.iter().all(|r| r["origin"] != "simulated"), "no simulated β_max is drawn");
}

/// Headless Chromium draws the SVG with pixels of the first series' colour (skipped, printing
/// why, without Chromium).
fn screenshot_shows_the_series(svg: &Path, rgb: [u8; 3]) {
    let Some(bin) = browser::chromium_or_skip("the screenshot") else { return };
    let shot = svg.with_extension("png");
    let png = browser::screenshot(&bin, svg, &shot, (900, 520), browser::PAGE_LIMIT);
    let coloured = png.pixels().filter(|p| p.0.iter().zip(rgb).all(|(a, b)| a.abs_diff(b) < 8)).count();
    assert!(coloured > 100, "{coloured} pixels of the series' colour in {}", shot.display());
}
