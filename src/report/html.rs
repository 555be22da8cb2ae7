//! The report page: inline SVG plots, tables, where every number came from, and a self-check.

use super::plots::{Agreement, Figures, OnsetAgreement, SimOnset};
use super::Inputs;
use crate::readable::{short, sig};
use crate::svg::{esc, Plot};
use std::fmt::Write as _;

pub const STATE_CAPTION: &str = "Particle Weber number against Stokes number, log axes, as the paper's state diagram. \
Each run is a point (filled: splash, hollow: no splash, triangles: bounces). Onsets are the midpoint of the bracket \
(highest speed that never splashed, lowest that always did) with the bracket as a diagonal error bar, since U moves \
both We_p ∝ U² and St ∝ U. The horizontal line is the inviscid onset We_p ≈ 14; the vertical lines are the \
appendix's bouncing bound in the paper's form 10φ²/(1−φ)³ and the per-particle Kozeny–Carman form 10φ/(1−φ)³.";
pub const ENERGY_CAPTION: &str = "Restored energy E_p/E_k = g h/(U²/2) against St. Measured: mean ± standard \
deviation of the repeats at one speed, per particle and liquid, labelled by St/U (independent of speed). Simulated: \
one curve per wall-drag factor β, from the vertical velocity of the drop's centre of mass after impact.";
pub const ONSET_SPEED_CAPTION: &str =
    "Splash onset speed U* against the liquid's viscosity, per particle type; \
the error bar is the bracket.";
pub const HEIGHT_CAPTION: &str =
    "Height of the drop's centre of mass against time for chosen simulated runs \
(timeseries.csv, com_z_m) and analysed recordings (frames.csv, height_m). Zero of time: each source's \
impact (a simulated run's impact_time_s, a recording's impact frame); zero of height: each source's own.";
pub const ENERGY_BUDGET_CAPTION: &str =
    "Energy budget of a simulated run from its timeseries.csv: the energy \
columns it has (kinetic, elastic, dissipated, ...).";

/// What the page shows.
pub struct Page<'a> {
    pub inputs: &'a Inputs,
    pub figures: &'a Figures<'a>,
    pub plots: &'a [(Plot, String)],
    /// Onset probability plots written beside the page: (id, title).
    pub images: &'a [(String, String)],
    pub agreement: &'a [Agreement],
    pub sim_onsets: &'a [SimOnset],
    pub onset_agreement: &'a [OnsetAgreement],
}

/// A number of the page's tables: 4 significant figures, trailing zeros dropped.
fn num(v: f64) -> String {
    short(v, 4)
}

/// A number whose precision is that of a fit or a measurement: 3 significant figures, kept.
fn fit(v: f64) -> String {
    sig(v, 3)
}

/// A mean to the precision its standard deviation gives it (4 figures when that is zero).
fn mean_of(mean: f64, std: f64) -> String {
    if std > 0.0 && std.is_finite() {
        crate::readable::to_step(mean, std)
    } else {
        num(mean)
    }
}

/// A standard deviation to 2 significant figures.
fn std_of(std: f64) -> String {
    if std > 0.0 {
        sig(std, 2)
    } else {
        "0".into()
    }
}

fn opt(v: Option<f64>) -> String {
    v.filter(|v| v.is_finite()).map(num).unwrap_or_else(|| "—".into())
}

fn range(lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (None, None) => String::new(),
        (lo, hi) => {
            let f = |v: Option<f64>, inf: &str| match v {
                Some(v) if v.is_finite() => num(v),
                Some(_) => inf.to_string(),
                None => "?".into(),
            };
            format!(" [{} – {}]", f(lo, "−∞"), f(hi, "∞"))
        }
    }
}

const STYLE: &str = "body{font-family:Helvetica,Arial,sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;\
color:#222;line-height:1.4}h1{font-size:1.7em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}\
figure{margin:1em 0}figure svg{max-width:100%;height:auto;border:1px solid #eee}\
figcaption{font-size:.95em;color:#444;max-width:900px}table{border-collapse:collapse;margin:.6em 0;font-size:.92em}\
td,th{border:1px solid #ccc;padding:3px 7px;text-align:left}th{background:#f3f3f3}\
.origin{padding:.6em 1em;background:#eef6ff;border-left:4px solid #0072B2}\
.warn{padding:.6em 1em;background:#fff4e5;border-left:4px solid #D55E00;font-weight:bold}\
.files a{margin-right:1em}.thumbs img{width:440px;max-width:100%;border:1px solid #eee;margin:4px}\
pre{white-space:pre-wrap;font-size:.85em;background:#f7f7f7;padding:.5em}\
td.pass{color:#007a3d;font-weight:bold}td.fail{color:#b00020;font-weight:bold}";

/// The self-check: counts what the browser actually drew and any script errors.
const SELFCHECK_HEAD: &str = "<script>window.__errors=[];window.addEventListener('error',function(e){\
window.__errors.push(String(e.message||e.type))},true);</script>";
const SELFCHECK_BODY: &str = r#"<script>
window.addEventListener('load', function () {
  var plots = Array.prototype.slice.call(document.querySelectorAll('svg.plot')).map(function (svg) {
    var box = svg.getBoundingClientRect();
    var series = Array.prototype.slice.call(svg.querySelectorAll('g.series')).map(function (g) {
      return { name: g.getAttribute('data-series'), origin: g.getAttribute('data-origin'),
               declared: Number(g.getAttribute('data-points')), drawn: g.querySelectorAll('.point').length };
    });
    return { id: svg.getAttribute('data-plot'), width: box.width, height: box.height, series: series };
  });
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var s = 0, p = 0, mismatched = 0;
  plots.forEach(function (pl) { pl.series.forEach(function (x) { s++; p += x.drawn; if (x.drawn !== x.declared) mismatched++; }); });
  var json = JSON.stringify({
    plots: plots.length, series: s, points: p, mismatched_series: mismatched, images: imgs.length,
    broken_images: broken.length, broken: broken.map(function (i) { return i.getAttribute('src'); }),
    errors: window.__errors, detail: plots });
  document.getElementById('selfcheck').textContent = json;
  document.getElementById('selfcheck-json').href = 'data:application/json;charset=utf-8,' + encodeURIComponent(json);
  var unlaid = plots.filter(function (pl) { return !(pl.width > 0 && pl.height > 0); }).length;
  var rows = [
    ['plots drawn and laid out', plots.length + ' plots, ' + (plots.length - unlaid) + ' laid out', unlaid === 0],
    ['series drawn with every point they declare', (s - mismatched) + ' of ' + s + ' series, ' + p + ' points', mismatched === 0],
    ['images that load', (imgs.length - broken.length) + ' of ' + imgs.length +
      (broken.length ? ' (broken: ' + broken.map(function (i) { return i.getAttribute('src'); }).join(', ') + ')' : ''), broken.length === 0],
    ['script errors', window.__errors.length ? window.__errors.join('; ') : 'none', window.__errors.length === 0]
  ];
  var table = document.getElementById('selfcheck-table');
  while (table.rows.length > 1) table.deleteRow(1);
  rows.forEach(function (r) {
    var tr = table.insertRow();
    tr.setAttribute('data-pass', r[2] ? 'yes' : 'no');
    tr.insertCell().textContent = r[0];
    tr.insertCell().textContent = r[1];
    var c = tr.insertCell();
    c.textContent = r[2] ? 'pass' : 'FAIL';
    c.className = r[2] ? 'pass' : 'fail';
  });
});
</script>"#;

/// The whole page.
pub fn page(pg: &Page) -> String {
    let inputs = pg.inputs;
    let req = &inputs.request;
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width\">\
         <title>splashlab: experiment and simulation</title><style>{STYLE}</style>{SELFCHECK_HEAD}</head><body>"
    );
    let _ = write!(s, "<h1>Dense-suspension impacts: experiment beside simulation</h1>");
    // Origins, first, so nobody takes synthetic data for measurements.
    let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
    for (_, o) in &pg.figures.outcomes {
        *counts.entry(o.as_str()).or_default() += 1;
    }
    let origin_list: Vec<String> =
        counts.iter().map(|(k, v)| format!("{v} run(s) <b>{}</b>", esc(k))).collect();
    let from = if inputs.outcomes.rows.iter().any(|r| r.origin.is_some()) {
        "from the table's <code>origin</code> column".to_string()
    } else {
        format!(
            "the table has no <code>origin</code> column: every row takes the report's experiment origin, \
             <code>{}</code>",
            esc(&req.experiment_origin)
        )
    };
    if counts.keys().any(|k| *k != "measured") {
        let _ = write!(
            s,
            "<p class=\"warn\">Not all of the “experiment” is measured: {}. Series are labelled by origin in every \
             legend; synthetic data are not measurements.</p>",
            origin_list.join(", ")
        );
    }
    let _ = write!(
        s,
        "<div class=\"origin\" id=\"origins\"><p>Experiment: <code>{}</code>: {} ({from}).<br>Simulation: {} run(s) \
         from {} (labelled <b>simulated</b>).{}</p></div>",
        esc(&req.experiment.display().to_string()),
        origin_list.join(", "),
        inputs.sim.len(),
        req.simulation.iter().map(|p| format!("<code>{}</code>", esc(&p.display().to_string()))).collect::<Vec<_>>().join(", "),
        if inputs.analysis.is_empty() {
            String::new()
        } else {
            format!(
                "<br>Analysis runs (h(t)): {}.",
                inputs
                    .analysis
                    .iter()
                    .map(|a| format!(
                        "<code>{}</code> (<b>{}</b>)",
                        esc(&a.name),
                        esc(&super::analysis_origin(a, inputs))
                    ))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    let _ = write!(
        s,
        "<p>Onsets: {}.</p>",
        match &req.onsets {
            Some(p) => format!("read from <code>{}</code>", esc(&p.display().to_string())),
            None => "computed from the outcomes (as <code>splashlab onset</code> does)".into(),
        }
    );
    // Plots.
    for (p, caption) in pg.plots {
        let _ = write!(s, "<h2 id=\"{}\">{}</h2><figure>", esc(&p.id), esc(&p.title));
        s.push_str(&p.to_svg());
        let _ = write!(
            s,
            "<figcaption>{}</figcaption><p class=\"files\"><a href=\"{id}.svg\">{id}.svg</a><a href=\"{id}.csv\">{id}.csv</a> \
             (the data of every series drawn)</p></figure>",
            esc(caption),
            id = esc(&p.id)
        );
        if p.series.iter().all(|x| x.points.is_empty()) || p.series.is_empty() {
            let _ = write!(s, "<p class=\"warn\">No data for this plot in the inputs.</p>");
        }
    }
    // Onsets.
    let _ = write!(s, "<h2 id=\"onsets\">Splash onsets</h2><table><tr><th>particle</th><th>liquid</th><th>origin</th>\
        <th>St/U (s/m)</th><th>U* (m/s) [bracket]</th><th>We_p*</th><th>St*</th><th>logistic U₅₀ (m/s) [95 % CI]</th>\
        <th>logistic We_p₅₀</th><th>runs</th><th>note</th></tr>");
    for (o, origin) in &inputs.onsets {
        let we = |u: Option<f64>| u.map(|u| o.we_p(u));
        let st = |u: Option<f64>| u.map(|u| o.st(u));
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}{}</td><td>{}{}</td><td>{}{}</td><td>{}{}</td><td>{}{}</td>\
             <td>{}</td><td>{}</td></tr>",
            esc(&o.particle),
            esc(&o.liquid),
            esc(origin),
            num(o.stokes_per_speed_s_m),
            opt(o.u_star_m_s),
            range(o.u_low_m_s, o.u_high_m_s),
            opt(we(o.u_star_m_s)),
            range(we(o.u_low_m_s), we(o.u_high_m_s)),
            opt(st(o.u_star_m_s)),
            range(st(o.u_low_m_s), st(o.u_high_m_s)),
            opt(o.logistic_u50_m_s),
            range(o.logistic_u50_low_m_s, o.logistic_u50_high_m_s),
            opt(we(o.logistic_u50_m_s)),
            range(we(o.logistic_u50_low_m_s), we(o.logistic_u50_high_m_s)),
            o.n_runs,
            esc(&o.note)
        );
    }
    let _ = write!(s, "</table>");
    if !pg.images.is_empty() {
        let _ = write!(s, "<p>Splash probability N_S/N against U per combination, with the logistic fit in ln U:</p><div class=\"thumbs\">");
        for (id, title) in pg.images {
            let _ = write!(
                s,
                "<a href=\"{id}.svg\"><img src=\"{id}.svg\" alt=\"{}\"></a>",
                esc(title),
                id = esc(id)
            );
        }
        let _ = write!(s, "</div>");
    }
    if !pg.sim_onsets.is_empty() {
        let _ = write!(s, "<h3>Simulated onsets</h3><table><tr><th>group</th><th>no splash at (St, We_p)</th><th>splash at (St, We_p)</th></tr>");
        for o in pg.sim_onsets {
            let _ = write!(
                s,
                "<tr><td>{}</td><td>({}, {})</td><td>({}, {})</td></tr>",
                esc(&o.label),
                num(o.st_low),
                num(o.we_low),
                num(o.st_high),
                num(o.we_high)
            );
        }
        let _ = write!(s, "</table>");
    }
    // Agreement.
    agreement_section(&mut s, pg.agreement);
    onset_agreement_section(&mut s, pg.onset_agreement);
    // Calibration.
    if let Some(c) = &inputs.calibration {
        let source = req.calibration.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
        s.push_str(&super::calibration_table::section(c, &source));
    }
    // Notes.
    let mut notes = vec![];
    for (line, run, err) in &inputs.outcomes.failed {
        notes.push(format!("outcomes line {line}: run `{run}` failed ({err}): left out"));
    }
    let no_verdict =
        inputs.outcomes.rows.iter().filter(|r| r.splashed.is_none() && r.bounced != Some(true)).count();
    if no_verdict > 0 {
        notes.push(format!(
            "{no_verdict} run(s) have no splash verdict (side views): not in the state diagram"
        ));
    }
    let no_e = inputs.sim.iter().filter(|r| r.restored_energy_ratio.is_none()).count();
    if no_e > 0 {
        notes.push(format!("{no_e} simulated run(s) without restored_energy_ratio"));
    }
    let no_we = inputs.sim.iter().filter(|r| !r.particle_weber.is_finite()).count();
    if no_we > 0 {
        notes.push(format!(
            "{no_we} simulated run(s) have no finite particle_weber (absent, or infinite without surface tension): \
             not in the state diagram"
        ));
    }
    let no_beta = inputs.sim.iter().filter(|r| r.wall_drag_beta.is_none()).count();
    if no_beta > 0 {
        notes.push(format!(
            "{no_beta} simulated run(s) without wall_drag_beta in summary.json: shown as “β not given”"
        ));
    }
    if !notes.is_empty() {
        let _ = write!(s, "<h2>Notes</h2><ul>");
        for n in notes {
            let _ = write!(s, "<li>{}</li>", esc(&n));
        }
        let _ = write!(s, "</ul>");
    }
    let _ = write!(
        s,
        "<h2 id=\"selfcheck-section\">Self-check</h2><p>What the browser drew when the page loaded, checked against \
         what the page declares.</p><table id=\"selfcheck-table\"><tr><th>check</th><th>value</th><th>result</th></tr>\
         <tr><td colspan=\"3\">not run (scripts disabled?)</td></tr></table><p class=\"files\"><a id=\"selfcheck-json\" \
         download=\"selfcheck.json\">selfcheck.json</a> (the same, for programs)</p>\
         <pre id=\"selfcheck\" hidden>not run (scripts disabled?)</pre>{SELFCHECK_BODY}</body></html>"
    );
    s
}

fn agreement_section(s: &mut String, rows: &[Agreement]) {
    let _ = write!(s, "<h2 id=\"agreement\">Agreement of restored energy</h2>");
    if rows.is_empty() {
        let _ = write!(s, "<p>No measured restored energy lies within the St range of a simulated curve (a curve needs two or more runs).</p>");
        return;
    }
    let mut betas: Vec<&str> = rows.iter().map(|r| r.beta.as_str()).collect();
    betas.dedup();
    let _ = write!(s, "<table id=\"agreement-summary\"><tr><th>simulation</th><th>St range compared</th><th>points</th>\
        <th>RMS difference (sim − measured)</th><th>within the measured std</th><th>where they part</th></tr>");
    for b in &betas {
        let r: Vec<&Agreement> = rows.iter().filter(|r| r.beta == *b).collect();
        let rms = (r.iter().map(|a| a.difference * a.difference).sum::<f64>() / r.len() as f64).sqrt();
        let ok = r.iter().filter(|a| a.agrees).count();
        let part = r
            .iter()
            .find(|a| !a.agrees)
            .map(|a| format!("from St = {} (first outside the error bar)", num(a.stokes)));
        let upto =
            r.iter().take_while(|a| a.agrees).last().map(|a| format!("agree up to St = {}; ", num(a.stokes)));
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{} – {}</td><td>{}</td><td>{}</td><td>{ok} of {}</td><td>{}{}</td></tr>",
            esc(b),
            num(r[0].stokes),
            num(r[r.len() - 1].stokes),
            r.len(),
            fit(rms),
            r.len(),
            upto.unwrap_or_default(),
            part.unwrap_or_else(|| "nowhere in the range compared".into())
        );
    }
    let _ = write!(s, "</table><table id=\"agreement-detail\"><tr><th>simulation</th><th>measured group</th><th>St</th><th>measured E_p/E_k (mean ± std, n)</th>\
        <th>simulated</th><th>difference</th><th>agrees</th></tr>");
    for a in rows {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{} ± {} ({})</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&a.beta),
            esc(&a.group),
            num(a.stokes),
            mean_of(a.measured_mean, a.measured_std),
            std_of(a.measured_std),
            a.n,
            fit(a.simulated),
            fit(a.difference),
            if a.agrees { "yes" } else { "no" }
        );
    }
    let _ = write!(s, "</table>");
}

fn onset_agreement_section(s: &mut String, rows: &[OnsetAgreement]) {
    let _ = write!(s, "<h2 id=\"onset-agreement\">Agreement of splash onsets</h2>");
    if rows.is_empty() {
        let _ = write!(s, "<p>No simulated onset lies within the St range of the measured onsets.</p>");
        return;
    }
    let _ = write!(
        s,
        "<p>Each simulated onset (bracket midpoint) beside the measured onset curve interpolated to its St \
         (log-log between neighbouring measured onsets). They agree when the brackets overlap.</p>\
         <table id=\"onset-agreement-table\"><tr><th>simulation</th><th>St</th><th>simulated We_p* [bracket]</th>\
         <th>measured We_p* [bracket]</th><th>ratio sim/measured</th><th>agrees</th></tr>"
    );
    for a in rows {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{} [{} – {}]</td><td>{} [{} – {}]</td><td>{}</td><td>{}</td></tr>",
            esc(&a.simulated.label),
            num(a.stokes),
            num(a.simulated_we_p),
            num(a.simulated.we_low),
            num(a.simulated.we_high),
            num(a.measured_we_p),
            num(a.measured_we_p_low),
            num(a.measured_we_p_high),
            num(a.ratio),
            if a.agrees { "yes" } else { "no" }
        );
    }
    let _ = write!(s, "</table>");
}
