//! Calibration of the capillary parameters α and s_c so that the simulated splash onsets match
//! target onsets (We_p* ≈ 14 at high St by default, as the paper does).
//!
//! - One target: α alone, s_c fixed (0.3 r_p by default), by Brent's root finder (argmin's
//!   `BrentRoot`) on f(α) = We_p*(α) − target inside `alpha_range`.
//! - Two or more targets (for example onsets measured at lower St with `splashlab onset`): α and
//!   s_c together by Nelder–Mead (argmin) on Σ ((We_p*,t − target_t) / target_t)².
//!
//! Every evaluation of a point measures the simulated onsets ([`crate::sweep::onset`]): a sweep
//! over We_p × seeds per target in `evaluations/NNN-tT/`, run through the sweep mechanism (here,
//! or as a SLURM array). The objective is noisy, so the seeds are the same at every evaluation
//! (the objective is then a deterministic function of α and s_c), repeated points are answered
//! from a cache, the iterations are bounded, and the best point is measured again with fresh
//! seeds: the onset reported, and its interval, come from that last measurement.

use crate::config::{self, Checker, Override};
use crate::error::{Error, Result};
use crate::fsutil;
use crate::svg::{self, Axis, Marker, Plot, Point, Scale, Series, PALETTE};
use crate::sweep::onset::{self, Executor, Onset, OnsetRequest, OnsetResult, WeberKnob};
use crate::sweep::plan::{Seeds, Values};
use crate::sweep::runner::{CaseRunner, Model};
use argmin::core::{CostFunction, Executor as ArgminExecutor, State};
use argmin::solver::brent::BrentRoot;
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A calibration file as written.
///
/// ```toml
/// scene = "../scenes/onset-3d.toml"   # relative to this file
/// particle_weber = { from = 6.0, to = 24.0, count = 10 }
/// seeds = { count = 8 }
/// [[target]]
/// particle_weber = 14.0               # the onset to reach (default: one target at 14)
/// ```
///
/// The old names `we_p`, `we_p_via` and `[[target]] we_p` still load, with a note
/// ([`RENAMED_FIELDS`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// The base scene, relative to this file: a particle and a liquid at high St.
    pub scene: PathBuf,
    /// What runs the cases.
    #[serde(default)]
    pub model: Model,
    /// The scene field that takes the seed; default: the model's own (`run.seed`, `seed`).
    #[serde(default)]
    pub seed_path: Option<String>,
    /// The scene field of α.
    #[serde(default = "default_alpha_path")]
    pub alpha_path: String,
    /// The scene field of s_c / r_p.
    #[serde(default = "default_s_c_path")]
    pub s_c_path: String,
    /// How We_p is set: "surface_tension" (default; St unchanged) or "speed"
    /// (`particle_weber_via` in the file).
    #[serde(default, rename = "particle_weber_via")]
    pub we_p_via: WeberKnob,
    /// The scene field that takes the speed or σ; default: the model's own.
    #[serde(default)]
    pub knob_path: Option<String>,
    /// The particle Weber numbers run at every evaluation (`particle_weber` in the file).
    #[serde(rename = "particle_weber")]
    pub we_p: Values,
    /// Seeds at every We_p, the same at every evaluation.
    pub seeds: Seeds,
    /// Seeds for re-measuring the best point; default: as many as `seeds`, after the largest.
    #[serde(default)]
    pub fresh_seeds: Option<Seeds>,
    /// Search interval of α.
    #[serde(default = "default_alpha_range")]
    pub alpha_range: [f64; 2],
    /// s_c / r_p, fixed with one target; the start with several.
    #[serde(default = "default_s_c")]
    pub s_c_over_r: f64,
    /// Search interval of s_c / r_p (with several targets).
    #[serde(default = "default_s_c_range")]
    pub s_c_range: [f64; 2],
    /// Start of α for Nelder–Mead; default: the middle of `alpha_range`.
    #[serde(default)]
    pub alpha_start: Option<f64>,
    /// At most this many evaluations (distinct points measured), the re-measurement excluded.
    #[serde(default = "default_max_evaluations")]
    pub max_evaluations: usize,
    /// Stop when α is known to within this (Brent) or the simplex is this small (Nelder–Mead).
    #[serde(default = "default_alpha_tolerance")]
    pub alpha_tolerance: f64,
    /// Overrides for every case.
    #[serde(default)]
    pub fixed: BTreeMap<String, toml::Value>,
    /// The onsets to reach.
    #[serde(default = "default_targets")]
    pub target: Vec<Target>,
    /// When a run counts as a splash: `{ min_ejected = 1, min_ejected_fraction = 0.0 }`, the
    /// paper's one particle, by default (`sweep::splash_rule`).
    #[serde(default)]
    pub splash: crate::sweep::splash_rule::SplashRule,
}

/// One onset to reach.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Target {
    /// A name for tables and plots.
    #[serde(default)]
    pub name: Option<String>,
    /// The onset We_p* (`particle_weber` in the file).
    #[serde(rename = "particle_weber")]
    pub we_p: f64,
    /// Overrides that make this target's condition (a viscosity, a particle...).
    #[serde(default)]
    pub set: BTreeMap<String, toml::Value>,
}

/// The calibration file's old field names, read under the new ones with a note.
pub const RENAMED_FIELDS: &[config::Renamed] = &[
    config::Renamed { old: "we_p", new: "particle_weber" },
    config::Renamed { old: "we_p_via", new: "particle_weber_via" },
    config::Renamed { old: "target[].we_p", new: "target[].particle_weber" },
];

/// Read a calibration file as written, old field names included: the file and one note per old
/// name met.
pub fn read_file(path: &Path) -> Result<(CalibrationFile, Vec<String>)> {
    config::load_renamed(path, &[], RENAMED_FIELDS)
}

/// The paper's splash onset at high St, the default target.
pub const PAPER_ONSET_WE_P: f64 = 14.0;
/// The range α is searched in by default.
pub const DEFAULT_ALPHA_RANGE: [f64; 2] = [0.5, 10.0];
/// The paper's rupture distance s_c / r_p, the default (and, with one target, fixed).
pub const DEFAULT_S_C_OVER_R: f64 = 0.3;
/// The range s_c / r_p is searched in by default (two or more targets).
pub const DEFAULT_S_C_RANGE: [f64; 2] = [0.05, 1.0];
/// Evaluations at most, by default.
pub const DEFAULT_MAX_EVALUATIONS: usize = 20;
/// How close in α the root finder stops, by default.
pub const DEFAULT_ALPHA_TOLERANCE: f64 = 0.02;
/// Nelder–Mead's starting simplex reaches this fraction of the search box in each direction.
const SIMPLEX_FRACTION_OF_BOX: f64 = 0.2;
/// Nelder–Mead stops when the simplex's objective values spread less than this fraction of
/// the squared α tolerance (the objective is a sum of squared relative misfits).
const SIMPLEX_SD_TOLERANCE_OVER_ALPHA_TOLERANCE_SQUARED: f64 = 1e-2;
/// The objective outside the search box: above any misfit inside it, and growing with the
/// distance outside so that Nelder–Mead turns back.
const OUTSIDE_BOX_PENALTY: f64 = 1e3;

fn default_alpha_path() -> String {
    "capillary.alpha".into()
}
fn default_s_c_path() -> String {
    "capillary.s_c_over_r".into()
}
fn default_alpha_range() -> [f64; 2] {
    DEFAULT_ALPHA_RANGE
}
fn default_s_c() -> f64 {
    DEFAULT_S_C_OVER_R
}
fn default_s_c_range() -> [f64; 2] {
    DEFAULT_S_C_RANGE
}
fn default_max_evaluations() -> usize {
    DEFAULT_MAX_EVALUATIONS
}
fn default_alpha_tolerance() -> f64 {
    DEFAULT_ALPHA_TOLERANCE
}
fn default_targets() -> Vec<Target> {
    vec![Target { name: Some("high St".into()), we_p: PAPER_ONSET_WE_P, set: BTreeMap::new() }]
}

/// A calibration, read and checked: nothing has run yet.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The file it came from (errors point here).
    pub file: PathBuf,
    /// As written.
    pub spec: CalibrationFile,
    /// The base scene, resolved.
    pub scene: PathBuf,
    /// The scene field the Weber number is set through.
    pub knob_path: String,
    /// The scene field that takes the seed.
    pub seed_path: String,
    /// The Weber numbers, resolved.
    pub we_p: Vec<f64>,
    /// The seeds of every evaluation.
    pub seeds: Vec<u64>,
    /// The seeds of the final re-measurement.
    pub fresh_seeds: Vec<u64>,
    /// Fields the file gives under an old name ([`RENAMED_FIELDS`]), one sentence each.
    pub old_names: Vec<String>,
}

impl Calibration {
    /// Read and check a calibration file, validating the scene with every target's and the
    /// parameters' overrides through `runner`, so that a bad path or target fails before any run.
    pub fn load(path: &Path, runner: &dyn CaseRunner) -> Result<Self> {
        let (spec, old_names) = read_file(path)?;
        let c = Checker::new(path);
        let scene = path.parent().unwrap_or(Path::new(".")).join(&spec.scene);
        if !scene.is_file() {
            return Err(c.fail(
                "scene",
                format!("{} is not a file (the path is relative to this file)", scene.display()),
            ));
        }
        let we_p: Vec<f64> = spec
            .we_p
            .resolve(&c, "particle_weber")?
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let x = v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                x.ok_or_else(|| {
                    c.fail(&format!("particle_weber[{i}]"), format!("expected a number, got {v}"))
                })
                .and_then(|x| c.positive(&format!("particle_weber[{i}]"), x))
            })
            .collect::<Result<_>>()?;
        if we_p.len() < 3 {
            return Err(c.fail(
                "particle_weber",
                format!("{} Weber numbers: give at least 3 to fit an onset", we_p.len()),
            ));
        }
        let (lo, hi) =
            (we_p.iter().copied().fold(f64::INFINITY, f64::min), we_p.iter().copied().fold(0.0, f64::max));
        let seeds = spec.seeds.to_vec();
        if seeds.is_empty() {
            return Err(c.fail("seeds", "no seeds: give at least one"));
        }
        let fresh_seeds = match &spec.fresh_seeds {
            Some(s) => s.to_vec(),
            None => {
                let first = seeds.iter().max().copied().unwrap_or(0) + 1;
                (first..first + seeds.len() as u64).collect()
            }
        };
        if fresh_seeds.is_empty() {
            return Err(c.fail("fresh_seeds", "no seeds: give at least one"));
        }
        if let Some(s) = fresh_seeds.iter().find(|s| seeds.contains(s)) {
            return Err(c.fail("fresh_seeds", format!("seed {s} is also in seeds: fresh seeds must be new")));
        }
        if spec.target.is_empty() {
            return Err(c.fail("target", "no targets: give at least one [[target]] (or none for We_p* = 14)"));
        }
        for (i, t) in spec.target.iter().enumerate() {
            c.positive(&format!("target[{i}].particle_weber"), t.we_p)?;
            if t.we_p <= lo || t.we_p >= hi {
                return Err(c.fail(
                    &format!("target[{i}].particle_weber"),
                    format!(
                        "the target onset {} is outside the simulated range of We_p ({lo} to {hi}): \
                         widen particle_weber so that it lies inside",
                        t.we_p
                    ),
                ));
            }
        }
        let [a_lo, a_hi] = spec.alpha_range;
        c.positive("alpha_range[0]", a_lo)?;
        c.positive("alpha_range[1]", a_hi)?;
        if a_lo >= a_hi {
            return Err(
                c.fail("alpha_range", format!("expected [low, high] with low < high, got [{a_lo}, {a_hi}]"))
            );
        }
        let [s_lo, s_hi] = spec.s_c_range;
        c.positive("s_c_range[0]", s_lo)?;
        if s_lo >= s_hi {
            return Err(
                c.fail("s_c_range", format!("expected [low, high] with low < high, got [{s_lo}, {s_hi}]"))
            );
        }
        c.positive("s_c_over_r", spec.s_c_over_r)?;
        if spec.target.len() > 1 {
            c.within("s_c_over_r", spec.s_c_over_r, s_lo, s_hi)?;
        }
        if let Some(a) = spec.alpha_start {
            c.within("alpha_start", a, a_lo, a_hi)?;
        }
        if spec.max_evaluations < 3 {
            return Err(
                c.fail("max_evaluations", format!("expected at least 3, got {}", spec.max_evaluations))
            );
        }
        c.positive("alpha_tolerance", spec.alpha_tolerance)?;
        spec.splash.check(&c, "splash")?;
        let knob_path = match &spec.knob_path {
            Some(p) => p.clone(),
            None => runner.knob_path(spec.we_p_via).ok_or_else(|| {
                c.fail(
                    "knob_path",
                    "this model has no default scene field for the Weber number: give knob_path",
                )
            })?,
        };
        let seed_path = spec.seed_path.clone().unwrap_or_else(|| runner.seed_path().to_string());
        let cal = Calibration {
            file: path.to_path_buf(),
            spec,
            scene,
            knob_path,
            seed_path,
            we_p,
            seeds,
            fresh_seeds,
            old_names,
        };
        // Validate each target's scene, at the start point, at the lowest and highest We_p.
        let (alpha, s_c) = cal.start();
        for t in 0..cal.spec.target.len() {
            let request = cal.onset_request(t, alpha, s_c, &cal.seeds);
            onset::plan_onset(&request, runner, path).map_err(|e| match e {
                Error::Input { .. } => e,
                other => c.fail(&format!("target[{t}]"), other.to_string()),
            })?;
        }
        Ok(cal)
    }

    /// α and s_c/r_p where the search starts.
    pub fn start(&self) -> (f64, f64) {
        let [a_lo, a_hi] = self.spec.alpha_range;
        (self.spec.alpha_start.unwrap_or(0.5 * (a_lo + a_hi)), self.spec.s_c_over_r)
    }

    /// The onset measurement of target `t` at (α, s_c) with `seeds`.
    pub fn onset_request(&self, t: usize, alpha: f64, s_c_over_r: f64, seeds: &[u64]) -> OnsetRequest {
        let mut fixed = self.spec.fixed.clone();
        fixed.extend(self.spec.target[t].set.clone());
        fixed.insert(self.spec.alpha_path.clone(), toml::Value::Float(alpha));
        fixed.insert(self.spec.s_c_path.clone(), toml::Value::Float(s_c_over_r));
        OnsetRequest {
            model: self.spec.model,
            scene: self.scene.clone(),
            seed_path: self.seed_path.clone(),
            fixed,
            knob: self.spec.we_p_via,
            knob_path: self.knob_path.clone(),
            we_p: self.we_p.clone(),
            seeds: seeds.to_vec(),
            splash: self.spec.splash,
        }
    }

    /// Simulations one evaluation costs.
    pub fn simulations_per_evaluation(&self) -> usize {
        self.we_p.len() * self.seeds.len() * self.spec.target.len()
    }
}

/// One row of `trace.csv`: one evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct TraceRow {
    /// 1, 2, ...; the fresh-seed re-measurement is the last.
    pub evaluation: usize,
    /// "search" or "fresh_seeds".
    pub phase: &'static str,
    /// α.
    pub alpha: f64,
    /// s_c / r_p.
    pub s_c_over_r: f64,
    /// Per target: the onset reached.
    #[serde(skip)]
    pub onsets: Vec<Onset>,
    /// The objective: Σ ((We*_t − target_t)/target_t)².
    pub objective: f64,
    /// Simulations so far.
    pub simulations: usize,
    /// Wall time so far (s).
    pub wall_time_s: f64,
    /// What the executor reported beside this evaluation's results ([`OnsetResult::notices`]).
    #[serde(skip)]
    pub notices: Vec<String>,
}

/// One target's outcome in `calibration.json`.
#[derive(Debug, Clone, Serialize)]
pub struct TargetOutcome {
    /// The target's name.
    pub name: String,
    /// The target onset (`target_particle_weber`).
    #[serde(rename = "target_particle_weber")]
    pub target_we_p: f64,
    /// St of the target's scene at the target We_p (null when inviscid).
    pub stokes: Option<f64>,
    /// The onset reached (fresh seeds; `onset_particle_weber`).
    #[serde(rename = "onset_particle_weber")]
    pub onset_we_p: f64,
    /// Its 95 % interval, low end.
    #[serde(rename = "onset_particle_weber_low")]
    pub onset_we_p_low: f64,
    /// Its 95 % interval, high end.
    #[serde(rename = "onset_particle_weber_high")]
    pub onset_we_p_high: f64,
    /// How the onset was estimated (see [`Onset::method`]).
    pub onset_method: &'static str,
    /// Whether the target lies inside the interval.
    pub target_within_interval: bool,
    /// Splash probability per We_p at the best point (fresh seeds).
    pub points: Vec<onset::OnsetPoint>,
}

/// `calibration.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationResult {
    /// The fitted α.
    pub alpha: f64,
    /// The fitted (or fixed) s_c / r_p.
    pub s_c_over_r: f64,
    /// Whether s_c was fitted.
    pub s_c_fitted: bool,
    /// "brent_root" or "nelder_mead".
    pub method: &'static str,
    /// Why the search stopped, in words ("converged", "... reached before convergence").
    pub termination: String,
    /// Whether the search converged to `alpha_tolerance` within `max_evaluations`.
    pub converged: bool,
    /// `"converged"`; `"not_converged"` (the budget ran out: the α given is the best one
    /// measured); or `"target_outside_interval"` (converged, but on fresh seeds the onset's 95 %
    /// interval misses a target: the seeds' noise is larger than the search's tolerance).
    pub status: &'static str,
    /// The targets and the onsets reached with fresh seeds.
    pub targets: Vec<TargetOutcome>,
    /// Distinct points measured in the search (the re-measurement not counted).
    pub evaluations: usize,
    /// Simulations run, re-measurement included.
    pub simulations: usize,
    /// Simulations per evaluation (We_p values × seeds × targets).
    pub simulations_per_evaluation: usize,
    /// Wall time (s).
    pub wall_time_s: f64,
    /// Seeds of the search.
    pub seeds: Vec<u64>,
    /// Seeds of the re-measurement.
    pub fresh_seeds: Vec<u64>,
    /// The particle Weber numbers run (`particle_weber`).
    #[serde(rename = "particle_weber")]
    pub we_p: Vec<f64>,
    /// Fields the calibration file gives under an old name, one sentence each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub old_names: Vec<String>,
}

/// Measures points, remembering them: the objective for argmin.
struct Evaluator<'a> {
    cal: &'a Calibration,
    runner: &'a dyn CaseRunner,
    executor: &'a Executor,
    root: PathBuf,
    start: Instant,
    trace: RefCell<Vec<TraceRow>>,
    cache: RefCell<HashMap<(u64, u64), Vec<OnsetResult>>>,
    simulations: RefCell<usize>,
    progress: &'a dyn Fn(&TraceRow),
}

impl Evaluator<'_> {
    fn objective(&self, onsets: &[Onset]) -> f64 {
        onsets.iter().zip(&self.cal.spec.target).map(|(o, t)| ((o.we_p - t.we_p) / t.we_p).powi(2)).sum()
    }

    fn measure(&self, alpha: f64, s_c: f64, seeds: &[u64], phase: &'static str) -> Result<Vec<OnsetResult>> {
        let key = (alpha.to_bits(), s_c.to_bits());
        if phase == "search" {
            if let Some(r) = self.cache.borrow().get(&key) {
                return Ok(r.clone());
            }
        }
        let n = self.trace.borrow().len() + 1;
        let mut results = Vec::new();
        for t in 0..self.cal.spec.target.len() {
            let dir = self.root.join(format!("{n:03}-t{t}"));
            let request = self.cal.onset_request(t, alpha, s_c, seeds);
            let r = onset::measure(&dir, &request, self.runner, self.executor, &self.cal.file)?;
            *self.simulations.borrow_mut() += r.simulations;
            results.push(r);
        }
        let onsets: Vec<Onset> = results.iter().map(|r| r.onset).collect();
        let row = TraceRow {
            evaluation: n,
            phase,
            alpha,
            s_c_over_r: s_c,
            objective: self.objective(&onsets),
            onsets,
            simulations: *self.simulations.borrow(),
            wall_time_s: self.start.elapsed().as_secs_f64(),
            notices: results.iter().flat_map(|r| r.notices.iter().cloned()).collect(),
        };
        (self.progress)(&row);
        self.trace.borrow_mut().push(row);
        if phase == "search" {
            self.cache.borrow_mut().insert(key, results.clone());
        }
        Ok(results)
    }

    fn evaluations(&self) -> usize {
        self.trace.borrow().iter().filter(|r| r.phase == "search").count()
    }
}

/// f(α) = We*(α) − target for Brent.
struct AlphaRoot<'a, 'b>(&'b Evaluator<'a>);

impl CostFunction for AlphaRoot<'_, '_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, alpha: &f64) -> std::result::Result<f64, argmin::core::Error> {
        if self.0.evaluations() >= self.0.cal.spec.max_evaluations {
            return Err(argmin::core::Error::msg(BUDGET));
        }
        let r = self.0.measure(*alpha, self.0.cal.spec.s_c_over_r, &self.0.cal.seeds, "search")?;
        Ok(r[0].onset.we_p - self.0.cal.spec.target[0].we_p)
    }
}

/// The summed squared relative misfit for Nelder–Mead; outside the search box a penalty that
/// grows with the distance, without running anything.
struct Misfit<'a, 'b>(&'b Evaluator<'a>);

impl CostFunction for Misfit<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        let spec = &self.0.cal.spec;
        let (a, s) = (p[0], p[1]);
        let out_a = (spec.alpha_range[0] - a).max(a - spec.alpha_range[1]).max(0.0);
        let out_s = (spec.s_c_range[0] - s).max(s - spec.s_c_range[1]).max(0.0);
        if out_a > 0.0 || out_s > 0.0 {
            return Ok(OUTSIDE_BOX_PENALTY * (1.0 + out_a + out_s));
        }
        if self.0.evaluations() >= spec.max_evaluations {
            return Err(argmin::core::Error::msg(BUDGET));
        }
        let r = self.0.measure(a, s, &self.0.cal.seeds, "search")?;
        Ok(self.0.objective(&r.iter().map(|r| r.onset).collect::<Vec<_>>()))
    }
}

const BUDGET: &str = "evaluation budget (max_evaluations) used up";

/// Run the calibration, writing the evaluations' sweeps under `out/evaluations/` and
/// `calibration.json`, `trace.csv` and `convergence.svg` into `out`. `progress` sees each
/// evaluation as it finishes.
pub fn calibrate(
    cal: &Calibration,
    runner: &dyn CaseRunner,
    executor: &Executor,
    out: &Path,
    progress: &dyn Fn(&TraceRow),
) -> Result<CalibrationResult> {
    let ev = Evaluator {
        cal,
        runner,
        executor,
        root: out.join("evaluations"),
        start: Instant::now(),
        trace: RefCell::new(Vec::new()),
        cache: RefCell::new(HashMap::new()),
        simulations: RefCell::new(0),
        progress,
    };
    let spec = &cal.spec;
    let (best_alpha, best_s, method, termination) = if spec.target.len() == 1 {
        let [lo, hi] = spec.alpha_range;
        let f_lo = AlphaRoot(&ev).cost(&lo).map_err(argmin_error)?;
        let f_hi = AlphaRoot(&ev).cost(&hi).map_err(argmin_error)?;
        if f_lo > 0.0 || f_hi < 0.0 {
            let t = spec.target[0].we_p;
            // How each end's onset was found: "below_range" (every run splashed) or
            // "above_range" (none did) means the We_p range, not α, is what failed to bracket.
            let how: Vec<&str> = ev.trace.borrow().iter().map(|r| r.onsets[0].method).collect();
            return Err(Error::input(
                &cal.file,
                "alpha_range",
                format!(
                    "the target onset {t} is not between the onsets at the ends of alpha_range: \
                     We_p* = {:.3} ({}) at α = {lo} and {:.3} ({}) at α = {hi}; widen alpha_range \
                     (or particle_weber, when an end is below_range: every run splashed, or above_range: none did)",
                    f_lo + t,
                    how.first().unwrap_or(&"?"),
                    f_hi + t,
                    how.get(1).unwrap_or(&"?"),
                ),
            ));
        }
        let solver = BrentRoot::new(lo, hi, spec.alpha_tolerance);
        let result = ArgminExecutor::new(AlphaRoot(&ev), solver)
            .configure(|s| s.max_iters(spec.max_evaluations as u64))
            .run();
        let termination = termination_text(result)?;
        // Best: the evaluated α with the smallest |We* − target|.
        let trace = ev.trace.borrow();
        let best = trace
            .iter()
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .ok_or_else(|| Error::Failed("no evaluation".into()))?;
        (best.alpha, spec.s_c_over_r, "brent_root", termination)
    } else {
        let (a0, s0) = cal.start();
        let [a_lo, a_hi] = spec.alpha_range;
        let [s_lo, s_hi] = spec.s_c_range;
        // A simplex of a fraction of the box in each direction, kept inside it.
        let da = SIMPLEX_FRACTION_OF_BOX * (a_hi - a_lo);
        let ds = SIMPLEX_FRACTION_OF_BOX * (s_hi - s_lo);
        let step = |x: f64, d: f64, hi: f64| if x + d <= hi { x + d } else { x - d };
        let simplex = vec![vec![a0, s0], vec![step(a0, da, a_hi), s0], vec![a0, step(s0, ds, s_hi)]];
        let solver: NelderMead<Vec<f64>, f64> = NelderMead::new(simplex)
            .with_sd_tolerance(
                spec.alpha_tolerance.powi(2) * SIMPLEX_SD_TOLERANCE_OVER_ALPHA_TOLERANCE_SQUARED,
            )
            .map_err(|e| Error::Failed(e.to_string()))?;
        let result = ArgminExecutor::new(Misfit(&ev), solver)
            .configure(|s| s.max_iters(spec.max_evaluations as u64))
            .run();
        let termination = termination_text(result)?;
        let trace = ev.trace.borrow();
        let best = trace
            .iter()
            .min_by(|a, b| a.objective.total_cmp(&b.objective))
            .ok_or_else(|| Error::Failed("no evaluation".into()))?;
        (best.alpha, best.s_c_over_r, "nelder_mead", termination)
    };
    let (termination, converged) = termination;
    let evaluations = ev.evaluations();
    let fresh = ev.measure(best_alpha, best_s, &cal.fresh_seeds, "fresh_seeds")?;
    let mut targets = Vec::new();
    for (t, (target, r)) in spec.target.iter().zip(&fresh).enumerate() {
        let o = r.onset;
        let stokes = r
            .points
            .iter()
            .min_by(|a, b| (a.we_p - target.we_p).abs().total_cmp(&(b.we_p - target.we_p).abs()))
            .map(|p| p.stokes)
            .filter(|s| s.is_finite());
        targets.push(TargetOutcome {
            name: target.name.clone().unwrap_or_else(|| format!("target {t}")),
            target_we_p: target.we_p,
            stokes,
            onset_we_p: o.we_p,
            onset_we_p_low: o.we_p_low,
            onset_we_p_high: o.we_p_high,
            onset_method: o.method,
            target_within_interval: o.we_p_low <= target.we_p && target.we_p <= o.we_p_high,
            points: r.points.clone(),
        });
    }
    let result = CalibrationResult {
        alpha: best_alpha,
        s_c_over_r: best_s,
        s_c_fitted: spec.target.len() > 1,
        method,
        termination,
        converged,
        status: if !converged {
            "not_converged"
        } else if targets.iter().all(|t| t.target_within_interval) {
            "converged"
        } else {
            "target_outside_interval"
        },
        targets,
        evaluations,
        simulations: *ev.simulations.borrow(),
        simulations_per_evaluation: cal.simulations_per_evaluation(),
        wall_time_s: ev.start.elapsed().as_secs_f64(),
        seeds: cal.seeds.clone(),
        fresh_seeds: cal.fresh_seeds.clone(),
        we_p: cal.we_p.clone(),
        old_names: cal.old_names.clone(),
    };
    let trace = ev.trace.borrow();
    fsutil::write_json_atomic(&out.join("calibration.json"), &result)?;
    write_trace(&out.join("trace.csv"), cal, &trace)?;
    plot_convergence(&out.join("convergence.svg"), cal, &trace)?;
    Ok(result)
}

fn argmin_error(e: argmin::core::Error) -> Error {
    // Our own errors travel through argmin's anyhow-like error; give them back unchanged.
    match e.downcast::<Error>() {
        Ok(e) => e,
        Err(e) => Error::Failed(format!("calibration: {e}")),
    }
}

/// Why argmin stopped; a failure other than the evaluation budget is the calibration's failure.
fn termination_text<O, S, I: State>(
    r: std::result::Result<argmin::core::OptimizationResult<O, S, I>, argmin::core::Error>,
) -> Result<(String, bool)> {
    use argmin::core::TerminationReason;
    match r {
        Ok(res) => Ok(match res.state().get_termination_reason() {
            Some(TerminationReason::SolverConverged) => ("converged".into(), true),
            Some(TerminationReason::MaxItersReached) => {
                ("iteration limit (max_evaluations) reached before convergence".into(), false)
            }
            Some(other) => (other.to_string().to_lowercase(), false),
            None => ("stopped".into(), false),
        }),
        Err(e) if e.to_string() == BUDGET => Ok((format!("{BUDGET} before convergence"), false)),
        Err(e) => Err(argmin_error(e)),
    }
}

/// `trace.csv`: one row per evaluation, one onset column group per target.
fn write_trace(path: &Path, cal: &Calibration, trace: &[TraceRow]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> =
        ["evaluation", "phase", "alpha", "s_c_over_r", "objective", "simulations", "wall_time_s"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    for t in 0..cal.spec.target.len() {
        for col in [
            "target_particle_weber",
            "onset_particle_weber",
            "onset_particle_weber_low",
            "onset_particle_weber_high",
            "onset_method",
        ] {
            header.push(format!("t{t}_{col}"));
        }
    }
    let err = |e: csv::Error| Error::Failed(format!("{}: {e}", path.display()));
    w.write_record(&header).map_err(err)?;
    for r in trace {
        let mut rec = vec![
            r.evaluation.to_string(),
            r.phase.to_string(),
            r.alpha.to_string(),
            r.s_c_over_r.to_string(),
            r.objective.to_string(),
            r.simulations.to_string(),
            format!("{:.3}", r.wall_time_s),
        ];
        for (o, t) in r.onsets.iter().zip(&cal.spec.target) {
            rec.extend([
                t.we_p.to_string(),
                o.we_p.to_string(),
                o.we_p_low.to_string(),
                o.we_p_high.to_string(),
                o.method.to_string(),
            ]);
        }
        w.write_record(&rec).map_err(err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Failed(e.to_string()))?;
    fsutil::write_atomic(path, &bytes)
}

/// `convergence.svg`: the panels of [`convergence_plots`], one above the other.
fn plot_convergence(path: &Path, cal: &Calibration, trace: &[TraceRow]) -> Result<()> {
    let targets: Vec<(String, f64)> = cal
        .spec
        .target
        .iter()
        .enumerate()
        .map(|(t, target)| (target.name.clone().unwrap_or_else(|| format!("target {t}")), target.we_p))
        .collect();
    let rows: Vec<ConvergenceRow> = trace
        .iter()
        .map(|r| ConvergenceRow {
            evaluation: r.evaluation,
            alpha: r.alpha,
            s_c_over_r: r.s_c_over_r,
            onsets: r.onsets.iter().map(|o| (o.we_p, o.we_p_low, o.we_p_high)).collect(),
        })
        .collect();
    fsutil::write_atomic(path, svg::stacked(&convergence_plots(&targets, &cal.we_p, &rows)).as_bytes())
}

/// One evaluation as the convergence plot draws it (a row of `trace.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceRow {
    pub evaluation: usize,
    pub alpha: f64,
    pub s_c_over_r: f64,
    /// Per target: the onset We_p* reached and its 95 % interval.
    pub onsets: Vec<(f64, f64, f64)>,
}

/// Read `trace.csv` (as `calibrate` writes it) back into the rows the convergence plot
/// draws; `targets` are the target count.
pub fn read_convergence_rows(path: &Path, targets: usize) -> Result<Vec<ConvergenceRow>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let head: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::input(path, "line 1", format!("cannot read the header: {e}")))?
        .iter()
        .map(|h| h.to_string())
        .collect();
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .ok_or_else(|| Error::input(path, format!("column {name}"), "missing"))
    };
    let (ie, ia, is) = (col("evaluation")?, col("alpha")?, col("s_c_over_r")?);
    // Tables written before the rename name the onset `we_p`.
    let onset_col = |t: usize, end: &str| {
        col(&format!("t{t}_onset_particle_weber{end}"))
            .or_else(|e| col(&format!("t{t}_onset_we_p{end}")).map_err(|_| e))
    };
    let mut onset_cols = vec![];
    for t in 0..targets {
        onset_cols.push((onset_col(t, "")?, onset_col(t, "_low")?, onset_col(t, "_high")?));
    }
    let mut rows = vec![];
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| Error::input(path, format!("line {}", i + 2), e.to_string()))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c).unwrap_or("").trim().parse::<f64>().map_err(|_| {
                Error::input(path, format!("line {}, column {}", i + 2, head[c]), "expected a number")
            })
        };
        rows.push(ConvergenceRow {
            evaluation: num(ie)? as usize,
            alpha: num(ia)?,
            s_c_over_r: num(is)?,
            onsets: onset_cols
                .iter()
                .map(|&(a, b, c)| Ok((num(a)?, num(b)?, num(c)?)))
                .collect::<Result<_>>()?,
        });
    }
    Ok(rows)
}

/// The convergence plot's panels, each quantity on its own axis: the onset reached per
/// evaluation with its interval beside each target (dashed); α per evaluation; and s_c / r_p
/// when it moved (when fixed, the α panel's title gives its value).
pub fn convergence_plots(targets: &[(String, f64)], we_p: &[f64], trace: &[ConvergenceRow]) -> Vec<Plot> {
    let last = trace.len().max(1) as f64;
    // Half an evaluation of margin either side, so the first and last points stand clear.
    let evaluations = (0.5, last + 0.5);
    let we_lo = we_p.iter().copied().fold(f64::INFINITY, f64::min);
    let we_hi = we_p.iter().copied().fold(0.0, f64::max);
    let we_range = if we_hi > we_lo { (we_lo, we_hi) } else { (we_lo - 1.0, we_lo + 1.0) };
    let evaluation_axis =
        || Axis::new("evaluation", "evaluation", Scale::Linear).with_range(evaluations.0, evaluations.1);
    let mut onsets = Plot::new(
        "convergence_onset",
        "Simulated onset We_p* per evaluation (last: fresh seeds)",
        evaluation_axis(),
        Axis::new("onset We_p*", "onset_particle_weber", Scale::Linear).with_range(we_range.0, we_range.1),
    );
    for (t, (name, target)) in targets.iter().enumerate() {
        let color = PALETTE[t % PALETTE.len()];
        onsets.series.push(
            Series::new(format!("{name}: target"), "target", color)
                .marker(Marker::None)
                .line(true)
                .points(vec![Point::xy(evaluations.0, *target), Point::xy(evaluations.1, *target)]),
        );
        let reached = trace.iter().filter_map(|r| r.onsets.get(t).map(|o| (r.evaluation as f64, o)));
        onsets.series.push(
            Series::new(format!("{name}: reached"), "simulated", color).points(
                reached
                    .map(|(x, &(w, lo, hi))| Point {
                        y_err: Some((lo.max(we_range.0), hi.min(we_range.1))),
                        ..Point::xy(x, w.clamp(we_range.0, we_range.1))
                    })
                    .collect(),
            ),
        );
    }
    let per_evaluation = |value: fn(&ConvergenceRow) -> f64| -> Vec<Point> {
        trace.iter().map(|r| Point::xy(r.evaluation as f64, value(r))).collect()
    };
    let s_c: Vec<f64> = trace.iter().map(|r| r.s_c_over_r).collect();
    let s_c_fixed = s_c.windows(2).all(|w| w[0] == w[1]);
    let alpha_title = match (s_c_fixed, s_c.first()) {
        (true, Some(v)) => {
            format!("Bridge strength α per evaluation (s_c / r_p fixed at {})", crate::readable::short(*v, 4))
        }
        _ => "Bridge strength α per evaluation".to_string(),
    };
    let mut alpha = Plot::new(
        "convergence_alpha",
        &alpha_title,
        evaluation_axis(),
        Axis::new("α", "alpha", Scale::Linear),
    );
    alpha
        .series
        .push(Series::new("α", "simulated", PALETTE[0]).line(false).points(per_evaluation(|r| r.alpha)));
    let mut plots = vec![onsets, alpha];
    if !s_c_fixed {
        let mut cutoff = Plot::new(
            "convergence_s_c",
            "Bridge cut-off s_c / r_p per evaluation",
            evaluation_axis(),
            Axis::new("s_c / r_p", "s_c_over_r", Scale::Linear),
        );
        cutoff.series.push(
            Series::new("s_c / r_p", "simulated", PALETTE[1])
                .line(false)
                .points(per_evaluation(|r| r.s_c_over_r)),
        );
        plots.push(cutoff);
    }
    for p in &mut plots {
        p.height = 400.0;
    }
    plots
}

/// Overrides for one target's scene at (α, s_c): for callers that want to run it themselves.
pub fn target_overrides(cal: &Calibration, t: usize, alpha: f64, s_c_over_r: f64) -> Vec<Override> {
    cal.onset_request(t, alpha, s_c_over_r, &cal.seeds)
        .fixed
        .into_iter()
        .map(|(path, value)| Override { path, value })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_tables_are_read_under_the_new_and_the_old_column_names() {
        let dir = tempfile::tempdir().unwrap();
        let row = "1,search,2.5,0.3,0.01,90,1.000,14,13.5,12.0,15.0,logistic\n";
        for name in ["particle_weber", "we_p"] {
            let header = format!(
                "evaluation,phase,alpha,s_c_over_r,objective,simulations,wall_time_s,t0_target_{name},\
                 t0_onset_{name},t0_onset_{name}_low,t0_onset_{name}_high,t0_onset_method\n"
            );
            let path = dir.path().join(format!("trace-{name}.csv"));
            std::fs::write(&path, header + row).unwrap();
            let rows = read_convergence_rows(&path, 1).unwrap();
            assert_eq!(
                rows,
                [ConvergenceRow {
                    evaluation: 1,
                    alpha: 2.5,
                    s_c_over_r: 0.3,
                    onsets: vec![(13.5, 12.0, 15.0)]
                }]
            );
        }
        // Neither name: the new one is asked for.
        let path = dir.path().join("trace-none.csv");
        std::fs::write(&path, "evaluation,alpha,s_c_over_r\n1,2.5,0.3\n").unwrap();
        let e = read_convergence_rows(&path, 1).unwrap_err().to_string();
        assert!(e.contains("column t0_onset_particle_weber: missing"), "{e}");
    }
}
