//! The impact metrics' figures: β_max against the drop's Weber number, and the restitution
//! coefficient against St beside the restored energy E_p/E_k, for `onset` and `compare`.
//!
//! Measured (or synthetic-camera) series are grouped by particle, liquid and origin, and carry
//! the origin label as every report series does ([`super::origin_label`]). The simulated
//! counterpart of the restitution is the run's largest upward centre-of-mass speed over its
//! impact speed (`summary.json`'s `max_upward_com_velocity_m_s` and `impact_speed_m_s`), labelled
//! `simulated`. A figure with nothing to draw is left out.

use super::runs::SimRun;
use crate::error::{Error, Result};
use crate::outcomes::Outcome;
use crate::readable::{short, sig};
use crate::svg::{Axis, Marker, Plot, Point, Scale, Series, PALETTE};
use std::collections::BTreeMap;

/// Caption of [`beta_max_weber_plot`] on the report page.
pub const BETA_MAX_CAPTION: &str = "Maximum spreading factor β_max = D_max/D₀ against the drop's Weber \
number We = ρ_susp U² D₀/σ, with ρ_susp = φ ρ_p + (1 − φ) ρ_l (outcomes.csv: beta_max, drop_weber). \
Error bars: beta_max_err and drop_weber_err (from the errors of U and D₀); a run whose We error is \
unknown (a speed from the manifest) has none in x. One point per run.";

/// Caption of [`restitution_stokes_plot`] on the report page.
pub const RESTITUTION_CAPTION: &str = "Restitution coefficient e = v_up/v_down (filled; error bars \
restitution_err) beside the restored energy E_p/E_k = g h/(U²/2) (hollow) against St, one point per \
run. For a free rise E_p/E_k = e². Simulated: e = the run's largest upward centre-of-mass speed over \
its impact speed, and its restored_energy_ratio.";

/// What a simulated run gives these figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SimMetrics {
    pub name: String,
    pub stokes: f64,
    pub wall_drag_beta: Option<f64>,
    /// max_upward_com_velocity_m_s / impact_speed_m_s.
    pub restitution: Option<f64>,
    pub restored_energy_ratio: Option<f64>,
}

/// The restitution of each simulated run, from its `summary.json` (read again: the report's
/// run reader keeps only what the other figures need).
pub fn read_sim_metrics(sim: &[&SimRun]) -> Result<Vec<SimMetrics>> {
    sim.iter()
        .map(|r| {
            let path = r.dir.join("summary.json");
            let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                Error::input(
                    &path,
                    format!("line {}, column {}", e.line(), e.column()),
                    format!("not valid JSON: {e}"),
                )
            })?;
            let num = |key: &str| v.get(key).and_then(|x| x.as_f64()).filter(|x| x.is_finite());
            let up = num("max_upward_com_velocity_m_s");
            let u = r.impact_speed_m_s.or_else(|| num("impact_speed_m_s")).filter(|u| *u > 0.0);
            Ok(SimMetrics {
                name: r.name.clone(),
                stokes: r.stokes,
                wall_drag_beta: r.wall_drag_beta,
                restitution: up.zip(u).map(|(up, u)| up.max(0.0) / u),
                restored_energy_ratio: r.restored_energy_ratio,
            })
        })
        .collect()
}

/// Each row with its origin label, as the report labels rows (`origin` cell, else `default`).
pub fn labelled_rows<'a>(rows: &'a [Outcome], default: &str) -> Vec<(&'a Outcome, String)> {
    rows.iter()
        .map(|o| (o, o.origin.as_deref().map(super::origin_label).unwrap_or_else(|| default.to_string())))
        .collect()
}

/// Rows by (particle in liquid, origin), in a stable order.
fn groups<'a>(outcomes: &[(&'a Outcome, String)]) -> BTreeMap<(String, String), Vec<&'a Outcome>> {
    let mut g: BTreeMap<(String, String), Vec<&Outcome>> = BTreeMap::new();
    for (o, origin) in outcomes {
        let name =
            format!("{} in {}", o.particle.as_deref().unwrap_or("?"), o.liquid.as_deref().unwrap_or("?"));
        g.entry((name, origin.clone())).or_default().push(o);
    }
    g
}

fn run_name(o: &Outcome) -> &str {
    if o.run_id.is_empty() {
        &o.video
    } else {
        &o.run_id
    }
}

fn around(v: f64, err: Option<f64>) -> Option<(f64, f64)> {
    err.filter(|e| e.is_finite() && *e >= 0.0).map(|e| (v - e, v + e))
}

const MARKERS: [Marker; 5] =
    [Marker::Circle, Marker::Square, Marker::Triangle, Marker::TriangleDown, Marker::Diamond];

/// β_max against We (log), one series per particle, liquid and origin.
pub fn beta_max_weber_plot(outcomes: &[(&Outcome, String)]) -> Plot {
    let mut p = Plot::new(
        "beta_max_weber",
        "Maximum spreading against the drop's Weber number",
        Axis::new("drop Weber number We = ρ_susp U² D₀ / σ", "drop_weber", Scale::Log),
        Axis::new("maximum spreading factor β_max = D_max / D₀", "beta_max", Scale::Linear),
    );
    for (i, ((name, origin), rows)) in groups(outcomes).into_iter().enumerate() {
        let pts: Vec<Point> = rows
            .iter()
            .filter_map(|o| {
                let (we, we_err) = o.drop_weber_with_err()?;
                let b = o.beta_max?;
                let mut q = Point::xy(we, b).labelled(format!(
                    "{}, U = {} m/s, D₀ = {} mm",
                    run_name(o),
                    o.impact_speed_m_s.map(|u| sig(u, 3)).unwrap_or_else(|| "unknown".into()),
                    o.d0_m.map(|d| sig(d * 1e3, 3)).unwrap_or_else(|| "unknown".into())
                ));
                q.x_err = around(we, we_err);
                q.y_err = around(b, o.beta_max_err);
                Some(q)
            })
            .collect();
        if !pts.is_empty() {
            p.series.push(
                Series::new(name, origin, PALETTE[i % 6]).marker(MARKERS[i % MARKERS.len()]).points(pts),
            );
        }
    }
    p
}

fn beta_words(b: Option<f64>) -> String {
    b.map(|b| format!("β = {}", short(b, 4))).unwrap_or_else(|| "β not given".into())
}

/// Restitution e and E_p/E_k against St (log), measured per particle, liquid and origin, and
/// simulated per wall-drag β.
pub fn restitution_stokes_plot(outcomes: &[(&Outcome, String)], sim: &[SimMetrics]) -> Plot {
    let mut p = Plot::new(
        "restitution_stokes",
        "Restitution and restored energy against Stokes number",
        Axis::new("Stokes number St = (2/9) ρ_p r_p U / μ", "stokes", Scale::Log),
        Axis::new(
            "restitution e = v_up / v_down (filled), E_p/E_k (hollow)",
            "restitution_or_ep_over_ek",
            Scale::Linear,
        ),
    );
    for (i, ((name, origin), rows)) in groups(outcomes).into_iter().enumerate() {
        let (color, marker) = (PALETTE[i % 6], MARKERS[i % MARKERS.len()]);
        let e: Vec<Point> = rows
            .iter()
            .filter_map(|o| {
                let e = o.restitution?;
                let mut q = Point::xy(o.st(), e).labelled(run_name(o));
                q.y_err = around(e, o.restitution_err);
                Some(q)
            })
            .collect();
        let ek: Vec<Point> = rows
            .iter()
            .filter_map(|o| Some(Point::xy(o.st(), o.ep_over_ek?).labelled(run_name(o))))
            .collect();
        // Hollow (white-filled) markers first, so that a filled one at the same place stays seen.
        if !ek.is_empty() {
            p.series.push(
                Series::new(format!("E_p/E_k, {name}"), origin.clone(), color)
                    .marker(marker)
                    .hollow()
                    .points(ek),
            );
        }
        if !e.is_empty() {
            p.series
                .push(Series::new(format!("restitution e, {name}"), origin, color).marker(marker).points(e));
        }
    }
    let mut by_beta: BTreeMap<String, (Vec<Point>, Vec<Point>)> = BTreeMap::new();
    for r in sim {
        let entry = by_beta.entry(beta_words(r.wall_drag_beta)).or_default();
        if let Some(e) = r.restitution {
            entry.0.push(Point::xy(r.stokes, e).labelled(r.name.clone()));
        }
        if let Some(x) = r.restored_energy_ratio.filter(|x| x.is_finite()) {
            entry.1.push(Point::xy(r.stokes, x).labelled(r.name.clone()));
        }
    }
    for (j, (beta, (e, ek))) in by_beta.into_iter().enumerate() {
        let color = PALETTE[(j + 3) % 7];
        let sort = |mut v: Vec<Point>| {
            v.sort_by(|a, b| a.x.total_cmp(&b.x));
            v
        };
        if !ek.is_empty() {
            p.series.push(
                Series::new(format!("E_p/E_k, simulation, {beta}"), "simulated", color)
                    .marker(Marker::Diamond)
                    .hollow()
                    .points(sort(ek)),
            );
        }
        if !e.is_empty() {
            p.series.push(
                Series::new(
                    format!("restitution e = max upward v_com / U, simulation, {beta}"),
                    "simulated",
                    color,
                )
                .marker(Marker::Square)
                .points(sort(e)),
            );
        }
    }
    p
}

/// The figures that have something to draw, each with its caption: β_max when a run has β_max
/// and We, the restitution figure when a run (measured or simulated) has a restitution (E_p/E_k
/// alone is the report's restored-energy figure already).
pub fn metric_plots(outcomes: &[(&Outcome, String)], sim: &[SimMetrics]) -> Vec<(Plot, String)> {
    let drawn = |p: &Plot, prefix: &str| {
        p.series.iter().zip(p.drawn_points()).any(|(s, n)| n > 0 && s.name.starts_with(prefix))
    };
    let mut out = vec![];
    let beta = beta_max_weber_plot(outcomes);
    if drawn(&beta, "") {
        out.push((beta, BETA_MAX_CAPTION.to_string()));
    }
    let e = restitution_stokes_plot(outcomes, sim);
    if drawn(&e, "restitution") {
        out.push((e, RESTITUTION_CAPTION.to_string()));
    }
    out
}
