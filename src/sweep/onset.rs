//! The simulated splash onset: for one scene (a particle and a liquid, given α and s_c), runs over
//! a range of particle Weber numbers and seeds, the splash probability per We_p, and the onset
//! We_p* with a 95 % interval from a logistic fit of the outcomes.
//!
//! We_p = ρ_p r_p U² / σ is set through the impact speed (which also moves St) or through the
//! surface tension (which leaves St alone: the natural choice for an onset at one St).
//! The runs are an ordinary sweep in a folder of their own, so a cluster can carry them.
//!
//! The fit is the one `splashlab onset` uses on measured runs ([`crate::fit::logistic`]), in
//! ln We_p: since We_p ∝ U², a logistic in ln We_p is the same family as the onset command's
//! logistic in ln U, so simulated and measured onsets are estimated alike. Its 95 % interval is
//! the profile-likelihood one and assumes independent runs.

use crate::error::{Error, Result};
use crate::fit::{fit_logistic, fit_logistic_firth};
use crate::sweep::collect;
use crate::sweep::manifest::Manifest;
use crate::sweep::plan::{plan, PlanRequest};
use crate::sweep::run::{run, RunSettings};
use crate::sweep::runner::{CaseRunner, ImpactScales, Model};
use crate::sweep::shard::Shard;
use crate::sweep::splash_rule::SplashRule;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How We_p is set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeberKnob {
    /// U = √(We_p σ / (ρ_p r_p)).
    Speed,
    /// σ = ρ_p r_p U² / We_p (St unchanged).
    #[default]
    SurfaceTension,
}

/// One onset measurement to make.
#[derive(Debug, Clone)]
pub struct OnsetRequest {
    /// What runs the cases.
    pub model: Model,
    /// The base scene.
    pub scene: PathBuf,
    /// The scene field that takes the seed.
    pub seed_path: String,
    /// Overrides for every case (α, s_c, the target's condition...).
    pub fixed: BTreeMap<String, toml::Value>,
    /// How We_p is set, and the scene path that takes the value.
    pub knob: WeberKnob,
    /// The scene path of the speed or the surface tension.
    pub knob_path: String,
    /// The Weber numbers to run.
    pub we_p: Vec<f64>,
    /// The seeds, each run at every We_p.
    pub seeds: Vec<u64>,
    /// When a run counts as a splash (default: the paper's one particle).
    pub splash: SplashRule,
}

/// Where the cases run.
#[derive(Debug, Clone)]
pub enum Executor {
    /// In this process, on `jobs` threads (`None`: every core).
    Local {
        /// Cases at once.
        jobs: Option<usize>,
    },
    /// As a SLURM array of `shards` tasks, each running `splashlab sweep run DIR`; waits for it.
    Slurm {
        /// The `splashlab` binary the tasks run.
        splashlab: PathBuf,
        /// Array size (capped at the number of cases).
        shards: usize,
        /// Extra `sbatch` arguments (partition, time limit, account...).
        sbatch_args: Vec<String>,
    },
}

/// Splash frequency at one We_p.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct OnsetPoint {
    /// The particle Weber number (`particle_weber`).
    #[serde(rename = "particle_weber")]
    pub we_p: f64,
    /// The Stokes number there.
    pub stokes: f64,
    /// Runs.
    pub runs: usize,
    /// Runs that splashed.
    pub splashes: usize,
    /// splashes / runs.
    pub probability: f64,
}

/// An onset estimate.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Onset {
    /// We_p*: where the fitted splash probability is 1/2 (`particle_weber`).
    #[serde(rename = "particle_weber")]
    pub we_p: f64,
    /// 95 % interval, low end.
    #[serde(rename = "particle_weber_low")]
    pub we_p_low: f64,
    /// 95 % interval, high end.
    #[serde(rename = "particle_weber_high")]
    pub we_p_high: f64,
    /// How it was found: "logistic" (a fit), "firth" (Firth's penalised fit, when splashing and
    /// dry runs meet at one We_p only), "bracket" (no overlap between splashing and
    /// non-splashing runs: the interval is the gap between them), "above_range" (nothing
    /// splashed: the onset is above the highest We_p run) or "below_range" (everything splashed).
    pub method: &'static str,
}

/// The result of one onset measurement.
#[derive(Debug, Clone, Serialize)]
pub struct OnsetResult {
    /// Per We_p.
    pub points: Vec<OnsetPoint>,
    /// The onset.
    pub onset: Onset,
    /// Simulations run for it (finished earlier ones included).
    pub simulations: usize,
    /// What the executor reported beside the results, for the caller to show (a SLURM array
    /// whose tasks did not all complete names their states).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notices: Vec<String>,
}

/// The case overrides that set `we_p` through `knob` on a scene with `scales`.
pub fn knob_value(knob: WeberKnob, scales: &ImpactScales, we_p: f64) -> f64 {
    match knob {
        WeberKnob::Speed => {
            (we_p * scales.surface_tension_n_m / (scales.density_kg_m3 * scales.radius_m)).sqrt()
        }
        WeberKnob::SurfaceTension => scales.density_kg_m3 * scales.radius_m * scales.speed_m_s.powi(2) / we_p,
    }
}

/// Plan the onset's sweep (validated), with each case tagged by its `particle_weber` and `stokes`.
pub fn plan_onset(request: &OnsetRequest, runner: &dyn CaseRunner, origin: &Path) -> Result<Manifest> {
    let fixed: Vec<_> = request
        .fixed
        .iter()
        .map(|(p, v)| crate::config::Override { path: p.clone(), value: v.clone() })
        .collect();
    let scales = runner.impact_scales(&request.scene, &fixed)?;
    let mut points = Vec::new();
    for &we in &request.we_p {
        let value = knob_value(request.knob, &scales, we);
        let mut s = scales;
        match request.knob {
            WeberKnob::Speed => s.speed_m_s = value,
            WeberKnob::SurfaceTension => s.surface_tension_n_m = value,
        }
        let values = BTreeMap::from([(request.knob_path.clone(), toml::Value::Float(value))]);
        let mut tags = BTreeMap::from([("particle_weber".to_string(), we)]);
        // JSON has no infinity: an inviscid scene's St is left out (and read back as infinite).
        if s.stokes().is_finite() {
            tags.insert("stokes".to_string(), s.stokes());
        }
        points.push((values, tags));
    }
    let plan_request = PlanRequest {
        model: request.model,
        scene: request.scene.clone(),
        seed_path: request.seed_path.clone(),
        fixed: request.fixed.clone(),
        points,
        seeds: request.seeds.clone(),
    };
    plan(&plan_request, runner, origin)
}

/// Run the sweep in `dir` with `executor` (skipping finished cases). Returns the executor's
/// notices (see [`OnsetResult::notices`]).
pub fn execute(
    dir: &Path,
    manifest: &Manifest,
    runner: &dyn CaseRunner,
    executor: &Executor,
) -> Result<Vec<String>> {
    let mut notices = Vec::new();
    match executor {
        Executor::Local { jobs } => {
            run(dir, manifest, runner, RunSettings { shard: Shard::ALL, jobs: *jobs }, &|_, _| {})?;
        }
        Executor::Slurm { splashlab, shards, sbatch_args } => {
            let n = (*shards).clamp(1, manifest.cases.len().max(1));
            let job = crate::sweep::slurm::submit(splashlab, dir, n, sbatch_args)?;
            let states = crate::sweep::slurm::wait(&job)?;
            if states.iter().any(|s| s != "COMPLETED") {
                // A failed case fails its task too; the collection that follows names the case.
                notices.push(format!(
                    "SLURM job {job} for {}: task states {}",
                    dir.display(),
                    states.join(", ")
                ));
            }
        }
    }
    Ok(notices)
}

/// Measure the onset: plan into `dir` (unless a manifest for the same cases is there), run what
/// is not finished, collect, fit.
pub fn measure(
    dir: &Path,
    request: &OnsetRequest,
    runner: &dyn CaseRunner,
    executor: &Executor,
    origin: &Path,
) -> Result<OnsetResult> {
    let manifest = plan_onset(request, runner, origin)?;
    match Manifest::read(dir) {
        Ok(existing) if existing == manifest => {}
        _ => {
            std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
            manifest.write(dir)?;
        }
    }
    let notices = execute(dir, &manifest, runner, executor)?;
    let collected = collect::collect(dir)?;
    if !collected.is_complete() {
        let failed: Vec<String> = collected.failed.iter().map(|(id, m)| format!("{id}: {m}")).collect();
        return Err(Error::Failed(format!(
            "{}: {} of {} cases did not finish (missing: {}; failed: {})",
            dir.display(),
            collected.missing.len() + collected.failed.len(),
            collected.planned,
            collected.missing.join(", "),
            failed.join("; ")
        )));
    }
    let mut x = Vec::new();
    let mut splashed = Vec::new();
    for row in &collected.rows {
        let we = row
            .case
            .tags
            .get("particle_weber")
            // The tag's old name, in sweeps planned before it was named as in the summaries.
            .or_else(|| row.case.tags.get("we_p"))
            .copied()
            .ok_or_else(|| Error::Failed("case without a particle_weber tag".into()))?;
        let s = request.splash.splashed(&row.summary).ok_or_else(|| {
            Error::Failed(format!(
                "case {}: summary.json has no boolean `splashed` (or no `ejected_count` and `particles` for \
                 the splash rule)",
                row.case.id
            ))
        })?;
        x.push(we);
        splashed.push(s);
    }
    let mut points: Vec<OnsetPoint> = Vec::new();
    for (i, &we) in request.we_p.iter().enumerate() {
        let rows: Vec<usize> = (0..x.len()).filter(|&j| x[j] == we).collect();
        let splashes = rows.iter().filter(|&&j| splashed[j]).count();
        let stokes =
            manifest.cases[i * request.seeds.len()].tags.get("stokes").copied().unwrap_or(f64::INFINITY);
        points.push(OnsetPoint {
            we_p: we,
            stokes,
            runs: rows.len(),
            splashes,
            probability: splashes as f64 / rows.len().max(1) as f64,
        });
    }
    Ok(OnsetResult { points, onset: estimate(&x, &splashed), simulations: collected.rows.len(), notices })
}

/// The onset from outcomes: a logistic fit where splashing and non-splashing runs overlap,
/// otherwise the gap between them, or the end of the range where all runs agree.
pub fn estimate(x: &[f64], splashed: &[bool]) -> Onset {
    let lo = x.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let highest_dry =
        x.iter().zip(splashed).filter(|(_, s)| !**s).map(|(x, _)| *x).fold(f64::NEG_INFINITY, f64::max);
    let lowest_splash =
        x.iter().zip(splashed).filter(|(_, s)| **s).map(|(x, _)| *x).fold(f64::INFINITY, f64::min);
    if !splashed.iter().any(|s| *s) {
        return Onset { we_p: hi, we_p_low: hi, we_p_high: f64::INFINITY, method: "above_range" };
    }
    if splashed.iter().all(|s| *s) {
        return Onset { we_p: lo, we_p_low: 0.0, we_p_high: lo, method: "below_range" };
    }
    if highest_dry < lowest_splash {
        return Onset {
            we_p: 0.5 * (highest_dry + lowest_splash),
            we_p_low: highest_dry,
            we_p_high: lowest_splash,
            method: "bracket",
        };
    }
    let ln_x: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    match fit_logistic(&ln_x, splashed) {
        Ok(f) => Onset {
            we_p: f.x50.exp(),
            we_p_low: f.ci95.0.exp(),
            we_p_high: f.ci95.1.exp(),
            method: "logistic",
        },
        // Overlapping outcomes whose maximum-likelihood slope is infinite (quasi-complete
        // separation: splashing and dry runs meet at one We_p, where both occur): Firth's
        // penalised fit, as `splashlab onset` does; without one either, the onset is at the
        // shared We_p, bounded by the nearest We_p values run on either side.
        Err(_) => match fit_logistic_firth(&ln_x, splashed) {
            Ok(f) => Onset {
                we_p: f.x50.exp(),
                we_p_low: f.ci95.0.exp(),
                we_p_high: f.ci95.1.exp(),
                method: "firth",
            },
            Err(_) => {
                let below =
                    x.iter().copied().filter(|v| *v < lowest_splash).fold(f64::NEG_INFINITY, f64::max);
                let above = x.iter().copied().filter(|v| *v > highest_dry).fold(f64::INFINITY, f64::min);
                Onset {
                    we_p: 0.5 * (lowest_splash + highest_dry),
                    we_p_low: if below.is_finite() { below } else { lowest_splash },
                    we_p_high: if above.is_finite() { above } else { highest_dry },
                    method: "bracket",
                }
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::synthetic::{example_scene_text, SyntheticRunner};

    #[test]
    fn knob_values_give_the_weber_number_back() {
        let s = ImpactScales {
            density_kg_m3: 3840.0,
            radius_m: 138e-6,
            speed_m_s: 1.3,
            surface_tension_n_m: 0.072,
            viscosity_pa_s: 1e-3,
        };
        let mut a = s;
        a.speed_m_s = knob_value(WeberKnob::Speed, &s, 14.0);
        assert!((a.we_p() - 14.0).abs() < 1e-9);
        let mut b = s;
        b.surface_tension_n_m = knob_value(WeberKnob::SurfaceTension, &s, 14.0);
        assert!((b.we_p() - 14.0).abs() < 1e-9 && b.stokes() == s.stokes());
    }

    #[test]
    fn estimate_handles_every_outcome_pattern() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(estimate(&x, &[false; 4]).method, "above_range");
        assert_eq!(estimate(&x, &[true; 4]).method, "below_range");
        let b = estimate(&x, &[false, false, true, true]);
        assert_eq!((b.method, b.we_p, b.we_p_low, b.we_p_high), ("bracket", 2.5, 2.0, 3.0));
        // Quasi-complete separation: both outcomes only at 3. No ML fit exists; Firth's does,
        // with its 50 % point between the dry and splashing neighbours and 3 inside its interval.
        let x = [1.0, 2.0, 3.0, 3.0, 4.0, 5.0];
        let q = estimate(&x, &[false, false, false, true, true, true]);
        assert_eq!(q.method, "firth");
        assert!(q.we_p > 2.0 && q.we_p < 4.0, "{q:?}");
        assert!(q.we_p_low < 3.0 && q.we_p_high > 3.0, "{q:?}");
    }

    #[test]
    fn simulated_onset_of_the_synthetic_model_covers_its_true_value() {
        let tmp = tempfile::tempdir().unwrap();
        let scene = tmp.path().join("scene.toml");
        std::fs::write(&scene, example_scene_text(1.0, 0.0, 2.8, 0.3)).unwrap();
        let request = OnsetRequest {
            model: Model::Synthetic,
            scene: scene.clone(),
            seed_path: "run.seed".into(),
            fixed: BTreeMap::new(),
            knob: WeberKnob::SurfaceTension,
            knob_path: "liquid.surface_tension_n_m".into(),
            we_p: crate::sweep::plan::spaced(8.0, 20.0, 13, crate::sweep::plan::Spacing::Linear),
            seeds: (1..=12).collect(),
            splash: SplashRule::default(),
        };
        let r = measure(
            &tmp.path().join("onset"),
            &request,
            &SyntheticRunner,
            &Executor::Local { jobs: None },
            &scene,
        )
        .unwrap();
        assert_eq!(r.simulations, 13 * 12);
        assert_eq!(r.onset.method, "logistic");
        // The model's onset is 14 (k α = 5 × 2.8).
        assert!(r.onset.we_p_low < 14.0 && 14.0 < r.onset.we_p_high, "{:?}", r.onset);
        assert!(r.onset.we_p_high - r.onset.we_p_low < 3.0, "{:?}", r.onset);
        assert_eq!(r.points[0].runs, 12);
        assert!(r.points[0].probability < 0.2 && r.points[12].probability > 0.8, "{:?}", r.points);
    }
}
