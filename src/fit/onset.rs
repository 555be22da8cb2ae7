//! Splash onsets from an outcomes table, per particle and liquid.
//!
//! Decisions (the paper leaves them open):
//! - **Speed levels.** Repeats at one release height do not give identical measured speeds, so
//!   runs are grouped into levels: sorted by speed, a run joins the current level while its speed
//!   is within `speed_tolerance_rel` (default 3 %) of the level's slowest run, else it opens a new
//!   level. 3 % is above the scatter of a fitted impact speed (≈ 1 %) and below the paper's speed
//!   steps (release heights 1 to 180 cm give steps of 5 % or more). A level's speed is the mean of
//!   its runs.
//! - **Bracket.** As in the paper: U_low is the highest level at which no run splashed, U_high the
//!   lowest at which every run did; U* is their midpoint (arithmetic, in m/s). The onset exists
//!   only when both exist (the paper keeps only combinations with the complete transition from
//!   N_S/N = 0 to 1). If U_low > U_high the data are not monotone: the ends are swapped so the
//!   bar still spans the region, and the note says so. We_p and St at the ends give the diagonal
//!   error bar, since U moves both: We_p ∝ U², St ∝ U.
//! - **Logistic fit** of P(splash | U) over the individual runs, in ln U: then ln We_p = 2 ln U +
//!   const, so the same curve is a logistic in ln We_p (and ln St), the 50 % We_p is exactly
//!   We_p(U₅₀), and the profile-likelihood interval maps through unchanged (it is invariant under
//!   a monotone reparametrisation). See [`super::logistic`] for the interval and the degenerate
//!   cases, which leave the fit empty with the reason in the note instead of failing the run.

use super::logistic::{fit_logistic, fit_logistic_firth, LogisticFit, Method};
use crate::error::{Error, Result};
use crate::outcomes::{known, Columns, Outcome, OutcomeTable};
use crate::physics;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Settings of the onset estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct OnsetSettings {
    /// Relative speed tolerance within one level (default 0.03).
    pub speed_tolerance_rel: f64,
}

impl Default for OnsetSettings {
    fn default() -> Self {
        OnsetSettings { speed_tolerance_rel: 0.03 }
    }
}

/// Runs at (nearly) one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedLevel {
    /// Mean speed of the level's runs (m/s).
    pub speed_m_s: f64,
    pub speed_min_m_s: f64,
    pub speed_max_m_s: f64,
    pub n_runs: usize,
    pub n_splashed: usize,
}

impl SpeedLevel {
    /// N_S/N.
    pub fn probability(&self) -> f64 {
        self.n_splashed as f64 / self.n_runs as f64
    }
}

/// The onset of one particle and liquid combination.
#[derive(Debug, Clone, PartialEq)]
pub struct Onset {
    pub particle: String,
    pub liquid: String,
    pub radius_m: f64,
    pub particle_density_kg_m3: f64,
    pub viscosity_pa_s: f64,
    pub surface_tension_n_m: f64,
    /// St/U (s/m), the combination's label independent of speed.
    pub stokes_per_speed_s_m: f64,
    /// Bracket midpoint and ends (m/s); `None` without a complete transition.
    pub u_star_m_s: Option<f64>,
    pub u_low_m_s: Option<f64>,
    pub u_high_m_s: Option<f64>,
    /// The logistic 50 % speed and its 95 % profile-likelihood interval (m/s).
    pub logistic_u50_m_s: Option<f64>,
    pub logistic_u50_low_m_s: Option<f64>,
    pub logistic_u50_high_m_s: Option<f64>,
    /// Which likelihood gave the logistic columns: ML, or Firth's when ML has no finite slope.
    pub logistic_method: Option<Method>,
    pub n_runs: usize,
    pub n_splashed: usize,
    /// What was decided and why (no transition, non-monotone data, no logistic fit, ...).
    pub note: String,
}

impl Onset {
    /// We_p at a speed for this combination.
    pub fn we_p(&self, u: f64) -> f64 {
        physics::particle_weber(self.particle_density_kg_m3, self.radius_m, u, self.surface_tension_n_m)
    }
    /// St at a speed for this combination.
    pub fn st(&self, u: f64) -> f64 {
        physics::stokes(self.particle_density_kg_m3, self.radius_m, u, self.viscosity_pa_s)
    }
}

/// One combination's onset with the levels and the fit behind it.
#[derive(Debug, Clone)]
pub struct GroupOnset {
    pub onset: Onset,
    pub levels: Vec<SpeedLevel>,
    pub fit: Option<LogisticFit>,
    /// The runs' speeds and outcomes, as fitted.
    pub runs: Vec<(f64, bool)>,
}

/// Onsets of every particle and liquid combination in `table` (in name order). Rows without a
/// splash verdict (side views) are left out and counted in the note.
pub fn compute_onsets(table: &OutcomeTable, settings: &OnsetSettings) -> Vec<GroupOnset> {
    let mut groups: BTreeMap<(String, String), Vec<&Outcome>> = BTreeMap::new();
    for r in &table.rows {
        groups
            .entry((r.particle.clone().unwrap_or_default(), r.liquid.clone().unwrap_or_default()))
            .or_default()
            .push(r);
    }
    groups.into_iter().map(|((p, l), rows)| onset_of_group(&p, &l, &rows, settings)).collect()
}

/// Mean as first + mean deviation, so that equal values give exactly that value back.
fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    let first = v.first().copied().unwrap_or(f64::NAN);
    first + v.iter().map(|x| x - first).sum::<f64>() / v.len() as f64
}

fn onset_of_group(particle: &str, liquid: &str, rows: &[&Outcome], settings: &OnsetSettings) -> GroupOnset {
    let mut notes = vec![];
    let radius_m = mean(rows.iter().map(|r| known(r.radius_m)));
    let rho = mean(rows.iter().map(|r| known(r.particle_density_kg_m3)));
    let mu = mean(rows.iter().map(|r| known(r.viscosity_pa_s)));
    let sigma = mean(rows.iter().map(|r| known(r.surface_tension_n_m)));
    let varies = |f: &dyn Fn(&Outcome) -> f64, m: f64| rows.iter().any(|r| (f(r) - m).abs() > 1e-6 * m.abs());
    if varies(&|r| known(r.radius_m), radius_m)
        || varies(&|r| known(r.particle_density_kg_m3), rho)
        || varies(&|r| known(r.viscosity_pa_s), mu)
        || varies(&|r| known(r.surface_tension_n_m), sigma)
    {
        notes.push("material numbers differ between runs: their means are used".to_string());
    }
    let mut runs: Vec<(f64, bool)> =
        rows.iter().filter_map(|r| r.splashed.map(|s| (known(r.impact_speed_m_s), s))).collect();
    let unjudged = rows.len() - runs.len();
    if unjudged > 0 {
        notes.push(format!("{unjudged} run(s) without a splash verdict left out"));
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let levels = speed_levels(&runs, settings.speed_tolerance_rel);
    let mut onset = Onset {
        particle: particle.into(),
        liquid: liquid.into(),
        radius_m,
        particle_density_kg_m3: rho,
        viscosity_pa_s: mu,
        surface_tension_n_m: sigma,
        stokes_per_speed_s_m: physics::stokes(rho, radius_m, 1.0, mu),
        u_star_m_s: None,
        u_low_m_s: None,
        u_high_m_s: None,
        logistic_u50_m_s: None,
        logistic_u50_low_m_s: None,
        logistic_u50_high_m_s: None,
        logistic_method: None,
        n_runs: runs.len(),
        n_splashed: runs.iter().filter(|r| r.1).count(),
        note: String::new(),
    };
    let (lo, hi, why) = bracket(&levels);
    if let Some(w) = why {
        notes.push(w);
    }
    if let (Some(lo), Some(hi)) = (lo, hi) {
        onset.u_low_m_s = Some(lo);
        onset.u_high_m_s = Some(hi);
        onset.u_star_m_s = Some(0.5 * (lo + hi));
    }
    let fit = if runs.is_empty() {
        None
    } else {
        let x: Vec<f64> = runs.iter().map(|r| r.0.ln()).collect();
        let y: Vec<bool> = runs.iter().map(|r| r.1).collect();
        let record = |f: &LogisticFit, onset: &mut Onset, notes: &mut Vec<String>| {
            onset.logistic_u50_m_s = Some(f.x50.exp());
            onset.logistic_u50_low_m_s = Some(f.ci95.0.exp());
            onset.logistic_u50_high_m_s = Some(f.ci95.1.exp());
            onset.logistic_method = Some(f.method);
            if !f.ci95.0.is_finite() || !f.ci95.1.is_finite() {
                notes.push("the logistic 50 % speed is not bounded at 95 % (slope not significant)".into());
            }
        };
        match fit_logistic(&x, &y) {
            Ok(f) => {
                record(&f, &mut onset, &mut notes);
                Some(f)
            }
            Err(e) if e.to_string().contains("separated") => {
                // Say it in speeds, not in the ln U the fit sees, and fall back to Firth's fit.
                let mixed: Vec<String> = levels
                    .iter()
                    .filter(|l| l.n_splashed > 0 && l.n_splashed < l.n_runs)
                    .map(|l| format!("{} m/s", crate::readable::short(l.speed_m_s, 4)))
                    .collect();
                notes.push(format!(
                    "splashing goes from none to all within one speed step (mixed outcomes at {}), so the \
                     maximum-likelihood slope is infinite; the logistic columns are Firth's penalised fit",
                    if mixed.is_empty() { "no speed".to_string() } else { mixed.join(", ") }
                ));
                match fit_logistic_firth(&x, &y) {
                    Ok(f) => {
                        record(&f, &mut onset, &mut notes);
                        Some(f)
                    }
                    Err(e) => {
                        notes.push(format!(
                            "no Firth fit either: {}",
                            e.to_string().trim_start_matches("logistic fit: ")
                        ));
                        None
                    }
                }
            }
            Err(e) => {
                notes.push(format!(
                    "no logistic fit in ln U: {}",
                    e.to_string().trim_start_matches("logistic fit: ")
                ));
                None
            }
        }
    };
    onset.note = notes.join("; ");
    GroupOnset { onset, levels, fit, runs }
}

/// Group sorted (speed, splashed) runs into levels (see the module docs).
pub fn speed_levels(sorted_runs: &[(f64, bool)], tolerance_rel: f64) -> Vec<SpeedLevel> {
    let mut levels: Vec<(f64, Vec<(f64, bool)>)> = vec![];
    for &r in sorted_runs {
        match levels.last_mut() {
            Some((first, members)) if r.0 <= *first * (1.0 + tolerance_rel) => members.push(r),
            _ => levels.push((r.0, vec![r])),
        }
    }
    levels
        .into_iter()
        .map(|(_, m)| SpeedLevel {
            speed_m_s: mean(m.iter().map(|r| r.0)),
            speed_min_m_s: m.first().map(|r| r.0).unwrap_or(f64::NAN),
            speed_max_m_s: m.last().map(|r| r.0).unwrap_or(f64::NAN),
            n_runs: m.len(),
            n_splashed: m.iter().filter(|r| r.1).count(),
        })
        .collect()
}

/// The paper's bracket: (highest never-splashed level, lowest always-splashed level, note).
pub fn bracket(levels: &[SpeedLevel]) -> (Option<f64>, Option<f64>, Option<String>) {
    let never = levels
        .iter()
        .filter(|l| l.n_splashed == 0)
        .map(|l| l.speed_m_s)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))));
    let always = levels
        .iter()
        .filter(|l| l.n_splashed == l.n_runs)
        .map(|l| l.speed_m_s)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.min(v))));
    match (never, always) {
        (None, None) if levels.is_empty() => (None, None, Some("no runs with a splash verdict".into())),
        (Some(_), None) => (
            never,
            None,
            Some("no speed at which every run splashed: no complete transition, no bracket".into()),
        ),
        (None, Some(_)) => (
            None,
            always,
            Some("no speed at which no run splashed: no complete transition, no bracket".into()),
        ),
        (None, None) => (None, None, Some("splashing was mixed at every speed: no bracket".into())),
        (Some(lo), Some(hi)) if lo > hi => (
            Some(hi),
            Some(lo),
            Some(format!(
                "not monotone: no splash at {lo} m/s but splashes in every run at {hi} m/s; the bar spans both"
            )),
        ),
        (Some(lo), Some(hi)) => (Some(lo), Some(hi), None),
    }
}

/// The `onsets.csv` header: units in the names.
pub const ONSETS_HEADER: &str = "particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,\
stokes_per_speed_s_m,u_star_m_s,u_low_m_s,u_high_m_s,particle_weber_star,particle_weber_low,particle_weber_high,stokes_star,stokes_low,stokes_high,\
logistic_u50_m_s,logistic_u50_low_m_s,logistic_u50_high_m_s,logistic_particle_weber50,logistic_particle_weber50_low,logistic_particle_weber50_high,\
logistic_method,n_runs,n_splashed,note";

fn opt(v: Option<f64>) -> String {
    v.filter(|v| v.is_finite()).map(|v| format!("{v}")).unwrap_or_default()
}

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The `logistic_method` cell.
pub fn method_name(m: Method) -> &'static str {
    match m {
        Method::MaximumLikelihood => "maximum_likelihood",
        Method::Firth => "firth",
    }
}

/// `onsets.csv` text. Empty cells: not available (see `note`); an infinite interval end is empty.
pub fn onsets_csv(onsets: &[GroupOnset]) -> String {
    let mut out = format!("{ONSETS_HEADER}\n");
    for g in onsets {
        let o = &g.onset;
        let we = |u: Option<f64>| u.map(|u| o.we_p(u));
        let st = |u: Option<f64>| u.map(|u| o.st(u));
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            field(&o.particle),
            field(&o.liquid),
            o.radius_m,
            o.particle_density_kg_m3,
            o.viscosity_pa_s,
            o.surface_tension_n_m,
            o.stokes_per_speed_s_m,
            opt(o.u_star_m_s),
            opt(o.u_low_m_s),
            opt(o.u_high_m_s),
            opt(we(o.u_star_m_s)),
            opt(we(o.u_low_m_s)),
            opt(we(o.u_high_m_s)),
            opt(st(o.u_star_m_s)),
            opt(st(o.u_low_m_s)),
            opt(st(o.u_high_m_s)),
            opt(o.logistic_u50_m_s),
            opt(o.logistic_u50_low_m_s),
            opt(o.logistic_u50_high_m_s),
            opt(we(o.logistic_u50_m_s)),
            opt(we(o.logistic_u50_low_m_s)),
            opt(we(o.logistic_u50_high_m_s)),
            o.logistic_method.map(method_name).unwrap_or(""),
            o.n_runs,
            o.n_splashed,
            field(&o.note)
        );
    }
    out
}

/// `probabilities.csv` text: N_S/N per speed level.
pub fn probabilities_csv(onsets: &[GroupOnset]) -> String {
    let mut out = String::from(
        "particle,liquid,speed_m_s,speed_min_m_s,speed_max_m_s,n_runs,n_splashed,probability,particle_weber,stokes\n",
    );
    for g in onsets {
        for l in &g.levels {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{}",
                field(&g.onset.particle),
                field(&g.onset.liquid),
                l.speed_m_s,
                l.speed_min_m_s,
                l.speed_max_m_s,
                l.n_runs,
                l.n_splashed,
                l.probability(),
                g.onset.we_p(l.speed_m_s),
                g.onset.st(l.speed_m_s)
            );
        }
    }
    out
}

/// Read an `onsets.csv` back (for `compare --onsets`). Extra columns are allowed.
pub fn read_onsets(path: &Path) -> Result<Vec<Onset>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::input(path, "line 1", format!("cannot read the header: {e}")))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    let required = [
        "particle",
        "liquid",
        "radius_m",
        "particle_density_kg_m3",
        "viscosity_pa_s",
        "surface_tension_n_m",
        "u_star_m_s",
        "u_low_m_s",
        "u_high_m_s",
    ];
    let cols = Columns::new(path, &headers, &required)?;
    let mut out = vec![];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| Error::input(path, "row", format!("malformed CSV row: {e}")))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let num = |name: &str| -> Result<Option<f64>> {
            match cols.get(&rec, name) {
                None | Some("") => Ok(None),
                Some(s) => s.parse::<f64>().map(Some).map_err(|_| {
                    Error::input(
                        path,
                        format!("line {line}, column {name}"),
                        format!("expected a number, found `{s}`"),
                    )
                }),
            }
        };
        let need = |name: &str| -> Result<f64> {
            num(name)?.ok_or_else(|| {
                Error::input(path, format!("line {line}, column {name}"), "empty: a value is required")
            })
        };
        let (r, rho, mu) = (need("radius_m")?, need("particle_density_kg_m3")?, need("viscosity_pa_s")?);
        let count = |name: &str| num(name).map(|v| v.unwrap_or(0.0) as usize);
        out.push(Onset {
            particle: cols.get(&rec, "particle").unwrap_or("").into(),
            liquid: cols.get(&rec, "liquid").unwrap_or("").into(),
            radius_m: r,
            particle_density_kg_m3: rho,
            viscosity_pa_s: mu,
            surface_tension_n_m: need("surface_tension_n_m")?,
            stokes_per_speed_s_m: physics::stokes(rho, r, 1.0, mu),
            u_star_m_s: num("u_star_m_s")?,
            u_low_m_s: num("u_low_m_s")?,
            u_high_m_s: num("u_high_m_s")?,
            logistic_u50_m_s: num("logistic_u50_m_s")?,
            logistic_u50_low_m_s: num("logistic_u50_low_m_s")?,
            logistic_u50_high_m_s: num("logistic_u50_high_m_s")?,
            logistic_method: match cols.get(&rec, "logistic_method") {
                Some("firth") => Some(Method::Firth),
                Some("maximum_likelihood") => Some(Method::MaximumLikelihood),
                _ => None,
            },
            n_runs: count("n_runs")?,
            n_splashed: count("n_splashed")?,
            note: cols.get(&rec, "note").unwrap_or("").into(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcomes::parse_outcomes;
    use approx::assert_relative_eq;

    /// P2 in water, worked by hand:
    /// levels 1.00 (0/3), 1.20 (1/3, runs at 1.19/1.20/1.21), 1.40 (2/3), 1.60 (3/3), 1.80 (3/3).
    /// Highest never: 1.00; lowest always: 1.60 → U* = 1.30, bar 1.00–1.60 m/s.
    /// We_p = 3840 · 138e-6 · U² / 0.072 = 7.36 U²: 7.36, 12.4384, 18.8416.
    /// St = (2/9) 3840 · 138e-6 · U / 1e-3 = 117.76 U: 117.76, 153.088, 188.416.
    fn hand_case() -> String {
        let mut s = String::from(
            "particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,impact_speed_m_s,splashed,status\n",
        );
        let runs = [
            (1.0, 0),
            (1.0, 0),
            (1.0, 0),
            (1.19, 0),
            (1.20, 1),
            (1.21, 0),
            (1.4, 1),
            (1.4, 0),
            (1.4, 1),
            (1.6, 1),
            (1.6, 1),
            (1.6, 1),
            (1.8, 1),
            (1.8, 1),
            (1.8, 1),
        ];
        for (u, s_) in runs {
            s.push_str(&format!("P2,water,138e-6,3840,1e-3,0.072,{u},{s_},ok\n"));
        }
        s.push_str("P2,water,138e-6,3840,1e-3,0.072,2.0,,failed\n");
        s
    }

    #[test]
    fn bracket_of_the_hand_computed_case() {
        let t = parse_outcomes(Path::new("o.csv"), &hand_case()).unwrap();
        let g = &compute_onsets(&t, &OnsetSettings::default())[0];
        let lv: Vec<(f64, usize, usize)> =
            g.levels.iter().map(|l| (l.speed_m_s, l.n_splashed, l.n_runs)).collect();
        assert_eq!(lv.len(), 5);
        assert_relative_eq!(lv[1].0, 1.2, max_relative = 1e-12);
        assert_eq!((lv[1].1, lv[1].2), (1, 3));
        let o = &g.onset;
        assert_eq!((o.u_low_m_s, o.u_high_m_s), (Some(1.0), Some(1.6)));
        assert_relative_eq!(o.u_star_m_s.unwrap(), 1.3, max_relative = 1e-12);
        assert_relative_eq!(o.we_p(1.0), 7.36, max_relative = 1e-9);
        assert_relative_eq!(o.we_p(1.3), 12.4384, max_relative = 1e-9);
        assert_relative_eq!(o.we_p(1.6), 18.8416, max_relative = 1e-9);
        assert_relative_eq!(o.st(1.3), 153.088, max_relative = 1e-9);
        assert_relative_eq!(o.stokes_per_speed_s_m, 117.76, max_relative = 1e-9);
        assert_eq!((o.n_runs, o.n_splashed), (15, 9));
        // The logistic fit exists (two mixed levels) and its 50 % speed lies inside the bracket.
        let u50 = o.logistic_u50_m_s.unwrap();
        assert!(u50 > 1.0 && u50 < 1.6, "{u50}");
        assert!(o.logistic_u50_low_m_s.unwrap() < u50 && u50 < o.logistic_u50_high_m_s.unwrap());
        let csv = onsets_csv(&compute_onsets(&t, &OnsetSettings::default()));
        let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(&row[7..10], &["1.3", "1", "1.6"]);
        assert_eq!(row[22], "maximum_likelihood");
    }

    #[test]
    fn a_sharp_transition_gives_a_bracket_and_a_firth_fit_and_says_why() {
        let text = "particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,impact_speed_m_s,splashed\n\
                    P1,w,76e-6,2520,1e-3,0.072,1.0,false\nP1,w,76e-6,2520,1e-3,0.072,1.0,false\n\
                    P1,w,76e-6,2520,1e-3,0.072,2.0,true\nP1,w,76e-6,2520,1e-3,0.072,2.0,true\n";
        let t = parse_outcomes(Path::new("o.csv"), text).unwrap();
        let g = &compute_onsets(&t, &OnsetSettings::default())[0];
        assert_eq!(g.onset.u_star_m_s, Some(1.5));
        assert!(
            g.onset.note.contains("within one speed step (mixed outcomes at no speed)"),
            "{}",
            g.onset.note
        );
        // Firth's fit instead: by symmetry in ln U its 50 % point is the geometric mean √2.
        assert_eq!(g.onset.logistic_method, Some(Method::Firth));
        assert_relative_eq!(g.onset.logistic_u50_m_s.unwrap(), 2f64.sqrt(), max_relative = 1e-9);
        let (lo, hi) = (g.onset.logistic_u50_low_m_s.unwrap(), g.onset.logistic_u50_high_m_s.unwrap());
        assert!(lo < 2f64.sqrt() && 2f64.sqrt() < hi);
    }

    #[test]
    fn no_transition_and_non_monotone_data_are_noted() {
        let levels = |v: &[(f64, usize, usize)]| -> Vec<SpeedLevel> {
            v.iter()
                .map(|&(u, k, n)| SpeedLevel {
                    speed_m_s: u,
                    speed_min_m_s: u,
                    speed_max_m_s: u,
                    n_runs: n,
                    n_splashed: k,
                })
                .collect()
        };
        let (lo, hi, why) = bracket(&levels(&[(1.0, 0, 3), (2.0, 1, 3)]));
        assert_eq!((lo, hi), (Some(1.0), None));
        assert!(why.unwrap().contains("no complete transition"));
        let (lo, hi, why) = bracket(&levels(&[(1.0, 0, 3), (1.5, 3, 3), (2.0, 0, 2), (2.5, 3, 3)]));
        assert_eq!((lo, hi), (Some(1.5), Some(2.0)));
        assert!(why.unwrap().contains("not monotone"));
    }

    #[test]
    fn onsets_csv_reads_back() {
        let t = parse_outcomes(Path::new("o.csv"), &hand_case()).unwrap();
        let g = compute_onsets(&t, &OnsetSettings::default());
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("onsets.csv");
        std::fs::write(&p, onsets_csv(&g)).unwrap();
        let back = read_onsets(&p).unwrap();
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].u_star_m_s, g[0].onset.u_star_m_s);
        assert_relative_eq!(
            back[0].logistic_u50_m_s.unwrap(),
            g[0].onset.logistic_u50_m_s.unwrap(),
            max_relative = 1e-12
        );
    }
}
