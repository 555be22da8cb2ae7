//! The report's figures, built from the fitted and read data as [`Plot`]s.
//!
//! Every series names its origin: `measured`, `synthetic-camera analysis` (or whatever the
//! outcomes say), `simulated`, `fit`, `reference`. Synthetic data are never labelled measured.

use super::runs::{AnalysisRun, SimRun};
use crate::fit::onset::{GroupOnset, Onset};
use crate::outcomes::{known, Outcome};
use crate::physics;
use crate::svg::{Axis, Marker, Plot, Point, Scale, Series, PALETTE};
use std::collections::BTreeMap;

/// A file-name-safe version of a label.
pub fn slug(s: &str) -> String {
    let s: String = s.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect();
    s.trim_matches('_').to_string()
}

/// N_S/N against U for one particle and liquid, with the logistic fit and the bracket.
pub fn onset_probability_plot(g: &GroupOnset, origin: &str) -> Plot {
    let o = &g.onset;
    let mut p = Plot::new(
        &format!("onset_{}_{}", slug(&o.particle), slug(&o.liquid)),
        &format!("Splash probability: {} in {}", o.particle, o.liquid),
        Axis::new("impact speed U (m/s)", "impact_speed_m_s", Scale::Linear),
        Axis::new("splash probability N_S/N", "splash_probability", Scale::Linear).with_range(-0.05, 1.05),
    );
    p.series.push(
        Series::new("N_S/N per speed", origin, PALETTE[0]).points(
            g.levels
                .iter()
                .map(|l| {
                    Point::xy(l.speed_m_s, l.probability())
                        .labelled(format!("{}/{} splashed", l.n_splashed, l.n_runs))
                })
                .collect(),
        ),
    );
    if let Some(f) = &g.fit {
        let (lo, hi) = (
            g.levels.first().map(|l| l.speed_min_m_s).unwrap_or(1.0),
            g.levels.last().map(|l| l.speed_max_m_s).unwrap_or(2.0),
        );
        let (a, b) = ((lo * 0.9).ln(), (hi * 1.1).ln());
        let curve: Vec<Point> = (0..=80)
            .map(|i| {
                let x = a + (b - a) * i as f64 / 80.0;
                Point::xy(x.exp(), f.probability(x))
            })
            .collect();
        p.series.push(
            Series::new(
                match f.method {
                    crate::fit::Method::MaximumLikelihood => "logistic fit in ln U",
                    crate::fit::Method::Firth => "logistic fit in ln U (Firth)",
                },
                "fit",
                PALETTE[1],
            )
            .marker(Marker::None)
            .line(false)
            .points(curve),
        );
        let mut u50 =
            Point::xy(f.x50.exp(), 0.5).labelled("logistic 50 % speed, 95 % profile-likelihood interval");
        u50.x_err = Some((f.ci95.0.exp(), f.ci95.1.exp()));
        p.series.push(
            Series::new("U₅₀ (logistic) with 95 % CI", "fit", PALETTE[1])
                .marker(Marker::Diamond)
                .points(vec![u50]),
        );
    }
    if let (Some(u), Some(lo), Some(hi)) = (o.u_star_m_s, o.u_low_m_s, o.u_high_m_s) {
        // A dashed vertical line through U* with the bracket as a bar at N_S/N = ½, drawn first
        // and without a marker so that the N_S/N points lie on top of it, never under it.
        let mut pt =
            Point::xy(u, 0.5).labelled("bracket: highest never-splashed to lowest always-splashed speed");
        pt.x_err = Some((lo, hi));
        let end = |y: f64| Point::xy(u, y).labelled("U* line end");
        let f = |v: f64| crate::readable::short(v, 4);
        let line =
            Series::new(format!("U* = {} m/s, bracket {}–{} m/s", f(u), f(lo), f(hi)), origin, PALETTE[2])
                .marker(Marker::None)
                .line(true)
                .points(vec![end(-0.05), pt, end(1.05)]);
        p.series.insert(0, line);
    }
    p
}

/// Inputs of the comparison figures.
#[derive(Debug, Clone, Default)]
pub struct Figures<'a> {
    /// Measured (or synthetic-camera) runs with their origin label.
    pub outcomes: Vec<(&'a Outcome, String)>,
    /// Measured onsets and the origin label of the runs behind them.
    pub onsets: Vec<(Onset, String)>,
    pub sim: Vec<&'a SimRun>,
    pub analysis_runs: Vec<&'a AnalysisRun>,
    pub packing_fraction: f64,
    /// Runs whose h(t) and energy budget are shown.
    pub chosen: Vec<&'a SimRun>,
}

/// A simulated onset: the bracket in We_p of one group of simulated runs.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOnset {
    pub label: String,
    pub st_low: f64,
    pub we_low: f64,
    pub st_high: f64,
    pub we_high: f64,
}

/// Simulated onsets: runs grouped by particle, liquid and β; in each group, the highest-We_p run
/// that did not splash and the lowest-We_p run above it that did, when both exist.
pub fn simulated_onsets(sim: &[&SimRun]) -> Vec<SimOnset> {
    let mut groups: BTreeMap<String, Vec<&SimRun>> = BTreeMap::new();
    for r in
        sim.iter().filter(|r| r.splashed.is_some() && r.particle_weber.is_finite() && r.stokes.is_finite())
    {
        groups.entry(sim_group_label(r)).or_default().push(r);
    }
    let mut out = vec![];
    for (label, mut runs) in groups {
        runs.sort_by(|a, b| a.particle_weber.total_cmp(&b.particle_weber));
        let never = runs.iter().rev().find(|r| r.splashed == Some(false)).copied();
        let Some(never) = never else { continue };
        let always =
            runs.iter().find(|r| r.splashed == Some(true) && r.particle_weber > never.particle_weber);
        if let Some(always) = always {
            out.push(SimOnset {
                label,
                st_low: never.stokes,
                we_low: never.particle_weber,
                st_high: always.stokes,
                we_high: always.particle_weber,
            });
        }
    }
    out
}

fn beta_label(b: Option<f64>) -> String {
    b.map(|b| format!("β = {}", crate::readable::short(b, 4))).unwrap_or_else(|| "β not given".into())
}

fn sim_group_label(r: &SimRun) -> String {
    format!(
        "{} in {}, {}",
        r.particle.as_deref().unwrap_or("?"),
        r.liquid.as_deref().unwrap_or("?"),
        beta_label(r.wall_drag_beta)
    )
}

fn geo_mid(a: f64, b: f64) -> f64 {
    (a * b).sqrt()
}

/// The state diagram, We_p against St on log axes.
pub fn state_diagram(f: &Figures) -> Plot {
    let mut p = Plot::new(
        "state_diagram",
        "Splashing state diagram",
        Axis::new("Stokes number St = (2/9) ρ_p r_p U / μ", "stokes", Scale::Log),
        Axis::new("particle Weber number We_p = ρ_p r_p U² / σ", "particle_weber", Scale::Log),
    );
    // Measured runs, by origin label, split into splash / no splash / bounce.
    let mut by_origin: BTreeMap<String, [Vec<Point>; 3]> = BTreeMap::new();
    for (o, origin) in &f.outcomes {
        let kind = if o.bounced == Some(true) {
            2
        } else {
            match o.splashed {
                Some(true) => 0,
                Some(false) => 1,
                None => continue,
            }
        };
        let label = if o.run_id.is_empty() {
            format!("{} in {}", o.particle.as_deref().unwrap_or(""), o.liquid.as_deref().unwrap_or(""))
        } else {
            o.run_id.clone()
        };
        by_origin.entry(origin.clone()).or_default()[kind].push(
            Point::xy(o.st(), o.we_p()).labelled(format!(
                "{label}, U = {} m/s",
                crate::readable::short(known(o.impact_speed_m_s), 4)
            )),
        );
    }
    for (origin, [splash, none, bounce]) in by_origin {
        if !splash.is_empty() {
            p.series.push(Series::new("splash", &origin, PALETTE[1]).points(splash));
        }
        if !none.is_empty() {
            p.series.push(Series::new("no splash", &origin, PALETTE[0]).hollow().points(none));
        }
        if !bounce.is_empty() {
            p.series.push(Series::new("bounce", &origin, PALETTE[6]).marker(Marker::Triangle).points(bounce));
        }
    }
    // Measured onsets with their diagonal bars.
    let mut by_origin: BTreeMap<String, Vec<Point>> = BTreeMap::new();
    for (o, origin) in &f.onsets {
        if let (Some(u), Some(lo), Some(hi)) = (o.u_star_m_s, o.u_low_m_s, o.u_high_m_s) {
            let mut pt = Point::xy(o.st(u), o.we_p(u))
                .labelled(format!("{} in {}, U* = {u:.3} m/s", o.particle, o.liquid));
            pt.diagonal = Some(((o.st(lo), o.we_p(lo)), (o.st(hi), o.we_p(hi))));
            by_origin.entry(origin.clone()).or_default().push(pt);
        }
    }
    for (origin, pts) in by_origin {
        p.series
            .push(Series::new("onset (bracket)", &origin, PALETTE[4]).marker(Marker::Diamond).points(pts));
    }
    // Simulated runs and onsets.
    let (mut ss, mut sn) = (vec![], vec![]);
    for r in &f.sim {
        let pt =
            Point::xy(r.stokes, r.particle_weber).labelled(format!("{} ({})", r.name, sim_group_label(r)));
        match r.splashed {
            Some(true) => ss.push(pt),
            Some(false) => sn.push(pt),
            None => {}
        }
    }
    if !ss.is_empty() {
        p.series.push(Series::new("splash", "simulated", PALETTE[3]).marker(Marker::Square).points(ss));
    }
    if !sn.is_empty() {
        p.series.push(
            Series::new("no splash", "simulated", PALETTE[3]).marker(Marker::Square).hollow().points(sn),
        );
    }
    let so = simulated_onsets(&f.sim);
    if !so.is_empty() {
        let pts = so
            .iter()
            .map(|o| {
                let mut pt = Point::xy(geo_mid(o.st_low, o.st_high), geo_mid(o.we_low, o.we_high))
                    .labelled(o.label.clone());
                pt.diagonal = Some(((o.st_low, o.we_low), (o.st_high, o.we_high)));
                pt
            })
            .collect();
        p.series.push(
            Series::new("onset (bracket)", "simulated", PALETTE[2]).marker(Marker::Diamond).points(pts),
        );
    }
    // Reference lines across the data's range.
    let (mut xlo, mut xhi, mut ylo, mut yhi) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &p.series {
        for q in &s.points {
            for (x, y) in [(q.x, q.y)].into_iter().chain(q.diagonal.map(|d| [d.0, d.1]).into_iter().flatten())
            {
                if x > 0.0 && x.is_finite() && y > 0.0 && y.is_finite() {
                    xlo = xlo.min(x);
                    xhi = xhi.max(x);
                    ylo = ylo.min(y);
                    yhi = yhi.max(y);
                }
            }
        }
    }
    let phi = f.packing_fraction;
    let (b_paper, b_kc) =
        (physics::bounce_bound_stokes_paper(phi), physics::bounce_bound_stokes_kozeny_carman(phi));
    if !xlo.is_finite() {
        (xlo, xhi, ylo, yhi) = (1.0, 1000.0, 1.0, 1000.0);
    }
    xlo = xlo.min(b_paper) / 2.0;
    xhi = xhi.max(b_kc) * 2.0;
    ylo = ylo.min(14.0) / 2.0;
    yhi = yhi.max(14.0) * 2.0;
    p.x.range = Some((xlo, xhi));
    p.y.range = Some((ylo, yhi));
    p.series.push(
        Series::new("We_p = 14 (inviscid onset, Peters et al. 2013)", "reference", PALETTE[6])
            .marker(Marker::None)
            .line(true)
            .points(vec![Point::xy(xlo, 14.0), Point::xy(xhi, 14.0)]),
    );
    p.series.push(
        Series::new(
            format!("bounce bound St = 10φ²/(1−φ)³ = {b_paper:.0} (paper, φ = {phi})"),
            "reference",
            PALETTE[5],
        )
        .marker(Marker::None)
        .line(true)
        .points(vec![Point::xy(b_paper, ylo), Point::xy(b_paper, yhi)]),
    );
    p.series.push(
        Series::new(
            format!("bounce bound St = 10φ/(1−φ)³ = {b_kc:.0} (per-particle Kozeny–Carman)"),
            "reference",
            PALETTE[5],
        )
        .marker(Marker::None)
        .line(true)
        .points(vec![Point::xy(b_kc, ylo), Point::xy(b_kc, yhi)]),
    );
    p.series.last_mut().unwrap().dashed = true;
    p
}

/// Measured restored energy per particle and liquid and speed: (St, mean, std, n, label).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyPoint {
    pub group: String,
    pub origin: String,
    pub stokes: f64,
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

/// Group measured E_p/E_k by particle, liquid and speed level (3 % tolerance, as the onsets).
pub fn measured_energy_points(outcomes: &[(&Outcome, String)]) -> Vec<EnergyPoint> {
    let mut groups: BTreeMap<(String, String, String), Vec<&Outcome>> = BTreeMap::new();
    for (o, origin) in outcomes {
        if o.ep_over_ek.is_some_and(|v| v.is_finite()) {
            groups
                .entry((
                    o.particle.clone().unwrap_or_default(),
                    o.liquid.clone().unwrap_or_default(),
                    origin.clone(),
                ))
                .or_default()
                .push(o);
        }
    }
    let mut out = vec![];
    for ((particle, liquid, origin), mut rows) in groups {
        rows.sort_by(|a, b| known(a.impact_speed_m_s).total_cmp(&known(b.impact_speed_m_s)));
        let st_per_u = physics::stokes(
            known(rows[0].particle_density_kg_m3),
            known(rows[0].radius_m),
            1.0,
            known(rows[0].viscosity_pa_s),
        );
        let group = format!("{particle} in {liquid}, St/U = {} s/m", crate::svg::num(st_per_u));
        let mut level: Vec<&Outcome> = vec![];
        let flush = |level: &mut Vec<&Outcome>, out: &mut Vec<EnergyPoint>| {
            if level.is_empty() {
                return;
            }
            let n = level.len();
            let vals: Vec<f64> = level.iter().map(|o| o.ep_over_ek.unwrap()).collect();
            let mean = vals.iter().sum::<f64>() / n as f64;
            let var = if n > 1 {
                vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64
            } else {
                0.0
            };
            let st = level.iter().map(|o| o.st()).sum::<f64>() / n as f64;
            out.push(EnergyPoint {
                group: group.clone(),
                origin: origin.clone(),
                stokes: st,
                mean,
                std: var.sqrt(),
                n,
            });
            level.clear();
        };
        for o in rows {
            if level.first().is_some_and(|f| known(o.impact_speed_m_s) > known(f.impact_speed_m_s) * 1.03) {
                flush(&mut level, &mut out);
            }
            level.push(o);
        }
        flush(&mut level, &mut out);
    }
    out
}

/// A simulated restored-energy curve: its β label and (St, E_p/E_k, run name) sorted by St.
pub type EnergyCurve = (String, Vec<(f64, f64, String)>);

/// Simulated restored energy, one curve per β value.
pub fn simulated_energy_curves(sim: &[&SimRun]) -> Vec<EnergyCurve> {
    let mut by_beta: BTreeMap<String, Vec<(f64, f64, String)>> = BTreeMap::new();
    for r in sim {
        if let Some(e) = r.restored_energy_ratio.filter(|e| e.is_finite()) {
            by_beta.entry(beta_label(r.wall_drag_beta)).or_default().push((r.stokes, e, r.name.clone()));
        }
    }
    by_beta
        .into_iter()
        .map(|(k, mut v)| {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            (k, v)
        })
        .collect()
}

/// The simulated restored energy at one St of one β: the median over the runs there (seeds),
/// their range, and each run's (value, name).
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyMedian {
    pub stokes: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
    pub runs: Vec<(f64, String)>,
}

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Simulated restored energy per β, the runs at one St (within 1e-6, i.e. the same drop, speed
/// and liquid with other seeds) taken together as their median and range.
pub fn simulated_energy_medians(sim: &[&SimRun]) -> Vec<(String, Vec<EnergyMedian>)> {
    simulated_energy_curves(sim)
        .into_iter()
        .map(|(beta, curve)| {
            let mut out: Vec<EnergyMedian> = vec![];
            for (st, e, name) in curve {
                match out.last_mut() {
                    Some(m) if (st - m.stokes).abs() <= 1e-6 * st.abs().max(m.stokes.abs()) => {
                        m.runs.push((e, name))
                    }
                    _ => out.push(EnergyMedian {
                        stokes: st,
                        median: e,
                        min: e,
                        max: e,
                        runs: vec![(e, name)],
                    }),
                }
            }
            for m in &mut out {
                let mut v: Vec<f64> = m.runs.iter().map(|r| r.0).collect();
                v.sort_by(f64::total_cmp);
                (m.median, m.min, m.max) = (median(&v), v[0], v[v.len() - 1]);
            }
            (beta, out)
        })
        .collect()
}

/// A colour mixed 70 % toward white: the faint points of single runs behind their median.
fn faint(color: &str) -> String {
    let hex = color.trim_start_matches('#');
    if hex.len() != 6 {
        return "#cccccc".into();
    }
    let ch = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).unwrap_or(0) as f64;
    let mix = |c: f64| (c + 0.7 * (255.0 - c)).round() as u8;
    format!("#{:02x}{:02x}{:02x}", mix(ch(0)), mix(ch(2)), mix(ch(4)))
}

/// E_p/E_k against St.
pub fn restored_energy_plot(f: &Figures) -> Plot {
    let mut p = Plot::new(
        "restored_energy",
        "Restored energy against Stokes number",
        Axis::new("Stokes number St", "stokes", Scale::Log),
        Axis::new("restored energy E_p/E_k = g h / (U²/2)", "ep_over_ek", Scale::Linear),
    );
    let pts = measured_energy_points(&f.outcomes);
    let mut groups: BTreeMap<(String, String), Vec<Point>> = BTreeMap::new();
    for e in &pts {
        let mut q = Point::xy(e.stokes, e.mean).labelled(format!("mean ± std of {} runs", e.n));
        q.y_err = Some((e.mean - e.std, e.mean + e.std));
        groups.entry((e.group.clone(), e.origin.clone())).or_default().push(q);
    }
    let markers = [Marker::Circle, Marker::Square, Marker::Triangle, Marker::TriangleDown, Marker::Diamond];
    for (i, ((g, origin), q)) in groups.into_iter().enumerate() {
        p.series.push(Series::new(g, origin, PALETTE[i % 6]).marker(markers[i % markers.len()]).points(q));
    }
    for (i, (beta, v)) in simulated_energy_medians(&f.sim).into_iter().enumerate() {
        let color = PALETTE[(i + 3) % 7];
        let seeds = v.iter().map(|m| m.runs.len()).max().unwrap_or(0);
        let q = v
            .iter()
            .map(|m| {
                if m.runs.len() == 1 {
                    Point::xy(m.stokes, m.median).labelled(m.runs[0].1.clone())
                } else {
                    let mut q = Point::xy(m.stokes, m.median)
                        .labelled(format!("median of {} runs, bar: their range", m.runs.len()));
                    q.y_err = Some((m.min, m.max));
                    q
                }
            })
            .collect();
        let name = if seeds > 1 {
            format!("simulation, {beta}: median and range over seeds")
        } else {
            format!("simulation, {beta}")
        };
        let mut s = Series::new(name, "simulated", color).marker(Marker::Cross);
        s.line = true;
        s.dashed = i % 2 == 1;
        p.series.push(s.points(q));
        if seeds > 1 {
            let runs = v
                .iter()
                .flat_map(|m| m.runs.iter().map(move |(e, n)| Point::xy(m.stokes, *e).labelled(n.clone())))
                .collect();
            p.series.push(
                Series::new(format!("simulation, {beta}: single runs"), "simulated", &faint(color))
                    .hollow()
                    .points(runs),
            );
        }
    }
    p
}

/// U* against viscosity, one series per particle type, with the bracket as the error bar.
pub fn onset_speed_plot(f: &Figures) -> Plot {
    let mut p = Plot::new(
        "onset_speed_viscosity",
        "Splash onset speed against viscosity",
        Axis::new("liquid viscosity μ (Pa·s)", "viscosity_pa_s", Scale::Log),
        Axis::new("splash onset speed U* (m/s)", "u_star_m_s", Scale::Linear),
    );
    let mut by: BTreeMap<(String, String), Vec<Point>> = BTreeMap::new();
    for (o, origin) in &f.onsets {
        if let (Some(u), Some(lo), Some(hi)) = (o.u_star_m_s, o.u_low_m_s, o.u_high_m_s) {
            let mut q = Point::xy(o.viscosity_pa_s, u).labelled(format!("{} in {}", o.particle, o.liquid));
            q.y_err = Some((lo, hi));
            by.entry((o.particle.clone(), origin.clone())).or_default().push(q);
        }
    }
    for (i, ((particle, origin), mut q)) in by.into_iter().enumerate() {
        q.sort_by(|a, b| a.x.total_cmp(&b.x));
        p.series.push(Series::new(particle, origin, PALETTE[i % 7]).line(false).points(q));
    }
    p
}

/// The centre-of-mass height of the chosen simulated runs and of analysis runs.
/// `analysis_origins[i]` labels `f.analysis_runs[i]`.
pub fn height_plot(f: &Figures, analysis_origins: &[String]) -> Plot {
    let mut p = Plot::new(
        "height",
        "Centre-of-mass height h(t)",
        Axis::new("time since impact t − t_impact (s)", "time_since_impact_s", Scale::Linear),
        Axis::new("centre-of-mass height (m)", "height_m", Scale::Linear),
    );
    // Without an impact time a series keeps its own clock, and its name says so.
    let own_clock = " (own clock: no impact time)";
    let mut i = 0;
    for r in &f.chosen {
        let Some(ts) = &r.timeseries else { continue };
        let (Some(t), Some(z)) = (ts.get("time_s"), ts.get("com_z_m")) else { continue };
        let details = super::run_details::sim_details(r);
        let t_impact = details.impact_time_s.filter(|t| t.is_finite());
        let q = t
            .iter()
            .zip(z)
            .filter(|(t, z)| t.is_finite() && z.is_finite())
            .map(|(t, z)| Point::xy(*t - t_impact.unwrap_or(0.0), *z))
            .collect();
        p.series.push(
            Series::new(
                format!(
                    "{} (St = {}){}",
                    super::run_details::run_name(r, &details),
                    crate::readable::short(r.stokes, 3),
                    if t_impact.is_some() { "" } else { own_clock }
                ),
                "simulated",
                PALETTE[i % 7],
            )
            .marker(Marker::None)
            .line(false)
            .points(q),
        );
        i += 1;
    }
    for (j, a) in f.analysis_runs.iter().enumerate() {
        let (Some(t), Some(h)) = (a.frames.get("time_s"), a.frames.get("height_m")) else { continue };
        let t_impact = super::run_details::analysis_impact_time_s(a).filter(|t| t.is_finite());
        let q = t
            .iter()
            .zip(h)
            .filter(|(t, h)| t.is_finite() && h.is_finite())
            .map(|(t, h)| Point::xy(*t - t_impact.unwrap_or(0.0), *h))
            .collect();
        p.series.push(
            Series::new(
                format!("{}{}", a.name, if t_impact.is_some() { "" } else { own_clock }),
                analysis_origins.get(j).map(|s| s.as_str()).unwrap_or("origin unknown"),
                PALETTE[i % 7],
            )
            .marker(Marker::Circle)
            .line(true)
            .points(q),
        );
        p.series.last_mut().unwrap().dashed = true;
        i += 1;
    }
    p
}

/// Energy columns a simulation's timeseries may carry, with their legend names.
const ENERGY_COLUMNS: [(&str, &str); 6] = [
    ("kinetic_energy_j", "kinetic"),
    ("elastic_energy_j", "elastic (Hertz)"),
    ("dissipated_energy_j", "dissipated"),
    ("capillary_energy_j", "capillary"),
    ("potential_energy_j", "gravitational"),
    ("total_energy_j", "total"),
];

/// An energy budget's title: the run (a sweep's case by its scene and values) and its physics.
pub fn energy_title(r: &SimRun) -> String {
    let d = super::run_details::sim_details(r);
    let params = super::run_details::parameters(r, &d);
    let name = super::run_details::run_name(r, &d);
    if params.is_empty() {
        format!("Energy budget of {name}")
    } else {
        format!("Energy budget of {name}: {params}")
    }
}

/// The energy budget of one simulated run (the columns it has).
pub fn energy_plot(r: &SimRun) -> Option<Plot> {
    let ts = r.timeseries.as_ref()?;
    let t = ts.get("time_s")?;
    let mut p = Plot::new(
        &format!("energy_{}", slug(&r.name)),
        &energy_title(r),
        Axis::new("time t (s)", "time_s", Scale::Linear),
        Axis::new("energy (J)", "energy_j", Scale::Linear),
    );
    for (i, (col, name)) in ENERGY_COLUMNS.iter().enumerate() {
        if let Some(v) = ts.get(col) {
            let q = t
                .iter()
                .zip(v)
                .filter(|(t, v)| t.is_finite() && v.is_finite())
                .map(|(t, v)| Point::xy(*t, *v))
                .collect();
            let mut s =
                Series::new(*name, "simulated", PALETTE[i]).marker(Marker::None).line(false).points(q);
            s.dashed = *col == "total_energy_j";
            p.series.push(s);
        }
    }
    if p.series.is_empty() {
        None
    } else {
        Some(p)
    }
}

/// One row of the agreement table: a measured mean beside the simulation at the same St.
#[derive(Debug, Clone, PartialEq)]
pub struct Agreement {
    pub beta: String,
    pub group: String,
    pub stokes: f64,
    pub measured_mean: f64,
    pub measured_std: f64,
    pub n: usize,
    pub simulated: f64,
    /// simulated − measured.
    pub difference: f64,
    /// |difference| within the measured standard deviation (the paper's error bar).
    pub agrees: bool,
}

/// Restored energy of the simulation (interpolated linearly in ln St between the simulated
/// points) beside every measured mean whose St lies in the simulated range.
pub fn energy_agreement(f: &Figures) -> Vec<Agreement> {
    let measured = measured_energy_points(&f.outcomes);
    let mut out = vec![];
    for (beta, medians) in simulated_energy_medians(&f.sim) {
        let curve: Vec<(f64, f64)> = medians.iter().map(|m| (m.stokes, m.median)).collect();
        if curve.len() < 2 {
            continue;
        }
        for m in &measured {
            let x = m.stokes.ln();
            let Some(w) = curve.windows(2).find(|w| w[0].0.ln() <= x && x <= w[1].0.ln()) else { continue };
            let (x0, x1) = (w[0].0.ln(), w[1].0.ln());
            let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
            let sim = w[0].1 + t * (w[1].1 - w[0].1);
            let d = sim - m.mean;
            out.push(Agreement {
                beta: beta.clone(),
                group: format!("{} [{}]", m.group, m.origin),
                stokes: m.stokes,
                measured_mean: m.mean,
                measured_std: m.std,
                n: m.n,
                simulated: sim,
                difference: d,
                agrees: d.abs() <= m.std.max(1e-12),
            });
        }
    }
    out.sort_by(|a, b| a.beta.cmp(&b.beta).then(a.stokes.total_cmp(&b.stokes)));
    out
}

/// A simulated onset beside the measured onset curve at the same St.
#[derive(Debug, Clone, PartialEq)]
pub struct OnsetAgreement {
    pub simulated: SimOnset,
    /// St of the simulated onset (geometric midpoint of its bracket).
    pub stokes: f64,
    /// Simulated We_p* (geometric midpoint of its bracket).
    pub simulated_we_p: f64,
    /// Measured We_p* interpolated at that St (log-log, between neighbouring measured onsets),
    /// with the interpolated ends of the measured brackets.
    pub measured_we_p: f64,
    pub measured_we_p_low: f64,
    pub measured_we_p_high: f64,
    /// simulated / measured We_p*.
    pub ratio: f64,
    /// Whether the simulated bracket overlaps the measured one.
    pub agrees: bool,
}

/// Simulated onsets inside the St range of the measured ones, against the measured curve.
pub fn onset_agreement(f: &Figures) -> Vec<OnsetAgreement> {
    // (ln St*, ln We*, ln We_low, ln We_high) of the measured onsets, sorted by St*.
    let mut m: Vec<(f64, f64, f64, f64)> = f
        .onsets
        .iter()
        .filter_map(|(o, _)| {
            let (u, lo, hi) = (o.u_star_m_s?, o.u_low_m_s?, o.u_high_m_s?);
            Some((o.st(u).ln(), o.we_p(u).ln(), o.we_p(lo).ln(), o.we_p(hi).ln()))
        })
        .filter(|t| t.0.is_finite() && t.1.is_finite())
        .collect();
    m.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![];
    for s in simulated_onsets(&f.sim) {
        let st = geo_mid(s.st_low, s.st_high);
        let we = geo_mid(s.we_low, s.we_high);
        let x = st.ln();
        let found = if m.len() == 1 && (m[0].0 - x).abs() < 1e-9 {
            Some((m[0], m[0], 0.0))
        } else {
            m.windows(2).find(|w| w[0].0 <= x && x <= w[1].0).map(|w| {
                let t = if w[1].0 > w[0].0 { (x - w[0].0) / (w[1].0 - w[0].0) } else { 0.0 };
                (w[0], w[1], t)
            })
        };
        let Some((a, b, t)) = found else { continue };
        let lerp = |p: f64, q: f64| (p + t * (q - p)).exp();
        let (mw, ml, mh) = (lerp(a.1, b.1), lerp(a.2, b.2), lerp(a.3, b.3));
        let (sl, sh) = (s.we_low.min(s.we_high), s.we_low.max(s.we_high));
        out.push(OnsetAgreement {
            stokes: st,
            simulated_we_p: we,
            measured_we_p: mw,
            measured_we_p_low: ml.min(mh),
            measured_we_p_high: ml.max(mh),
            ratio: we / mw,
            agrees: sl <= ml.max(mh) && ml.min(mh) <= sh,
            simulated: s,
        });
    }
    out.sort_by(|a, b| a.stokes.total_cmp(&b.stokes));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::onset::Onset;

    fn onset(mu: f64, lo: f64, hi: f64) -> Onset {
        Onset {
            particle: "P2".into(),
            liquid: format!("mu{mu}"),
            radius_m: 138e-6,
            particle_density_kg_m3: 3840.0,
            viscosity_pa_s: mu,
            surface_tension_n_m: 0.072,
            stokes_per_speed_s_m: 0.0,
            u_star_m_s: Some(0.5 * (lo + hi)),
            u_low_m_s: Some(lo),
            u_high_m_s: Some(hi),
            logistic_u50_m_s: None,
            logistic_u50_low_m_s: None,
            logistic_u50_high_m_s: None,
            logistic_method: None,
            n_runs: 6,
            n_splashed: 3,
            note: String::new(),
        }
    }

    fn sim(name: &str, st: f64, we: f64, splashed: bool) -> SimRun {
        SimRun {
            dir: name.into(),
            name: name.into(),
            particle: Some("P2".into()),
            liquid: Some("x".into()),
            stokes: st,
            particle_weber: we,
            wall_drag_beta: Some(1.0),
            impact_speed_m_s: None,
            restored_energy_ratio: None,
            splashed: Some(splashed),
            bounced: None,
            ejected_count: None,
            dimensions: None,
            timeseries: None,
        }
    }

    #[test]
    fn simulated_onset_is_compared_with_the_measured_curve_at_its_st() {
        // Measured: water (St* = 117.76 · 1.3, We* = 7.36 · 1.69) and μ = 10 mPa·s.
        let onsets =
            vec![(onset(1e-3, 1.0, 1.6), "measured".to_string()), (onset(1e-2, 2.0, 3.0), "measured".into())];
        let a = onset(1e-3, 1.0, 1.6);
        let st_mid = a.st(1.3);
        // A simulated bracket exactly at the water onset's St, with We_p 12 → 13.
        let runs =
            [sim("a", st_mid, 12.0, false), sim("b", st_mid, 13.0, true), sim("c", st_mid, 11.0, false)];
        let f = Figures { onsets, sim: runs.iter().collect(), ..Default::default() };
        let so = simulated_onsets(&f.sim);
        assert_eq!(so.len(), 1);
        assert_eq!((so[0].we_low, so[0].we_high), (12.0, 13.0));
        let ag = onset_agreement(&f);
        assert_eq!(ag.len(), 1);
        // At the first measured point t = 0: the measured values are that onset's own.
        assert!((ag[0].measured_we_p - a.we_p(1.3)).abs() < 1e-9, "{:?}", ag[0]);
        assert!((ag[0].measured_we_p_low - a.we_p(1.0)).abs() < 1e-9);
        assert!((ag[0].ratio - (12.0f64 * 13.0).sqrt() / a.we_p(1.3)).abs() < 1e-12);
        assert!(ag[0].agrees); // 12–13 overlaps 7.36–18.8
    }
}
