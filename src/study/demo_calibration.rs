//! The demo's short calibration: `data/calibration/demo-p2-water-alpha.toml` (α of the capillary
//! bridges to the We_p* = 14 onset, P2 in water, on the particle simulator) run through
//! [`crate::calibrate`] as `splashlab calibrate` runs it. When the calibration refuses (its
//! α range does not bracket the target), the refusal and its reason are the stage's result.
//!
//! The calibration writes its sweeps, `trace.csv` and `calibration.json` into a work folder
//! that is removed afterwards: they hold wall times, and the demo's output must be the same bits
//! on every run. What is kept, in `inputs/calibration/`: the file and scene that ran, and
//! `result.json` (each evaluation's α and onset, and the fitted α or the refusal).

use crate::calibrate::{calibrate, Calibration, TraceRow};
use crate::error::{Error, Result};
use crate::fsutil::{write_atomic, write_json_atomic};
use crate::study::demo_sim::DemoSimRunner;
use crate::svg::esc;
use crate::sweep::onset::Executor;
use serde::Serialize;
use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::Path;

/// The calibration file the demo runs, and the scene it names.
pub const CONFIG: &str = include_str!("../../data/calibration/demo-p2-water-alpha.toml");
/// The scene of [`CONFIG`] (`../scenes/onset-water-3d.toml` from the file).
pub const SCENE: &str = include_str!("../../data/scenes/onset-water-3d.toml");

/// One evaluation, without its wall time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    pub evaluation: usize,
    pub phase: &'static str,
    pub alpha: f64,
    pub s_c_over_r: f64,
    /// The onset reached (first target) and how it was found (`below_range`: every run splashed).
    #[serde(rename = "onset_particle_weber")]
    pub onset_we_p: f64,
    pub onset_method: &'static str,
    pub simulations: usize,
}

/// What the calibration stage did.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationOutcome {
    pub evaluations: Vec<Evaluation>,
    /// The fitted α, when the calibration finished.
    pub alpha: Option<f64>,
    /// The reached onset and its 95 % interval (fresh seeds), when it finished.
    #[serde(rename = "onset_particle_weber")]
    pub onset_we_p: Option<(f64, f64, f64)>,
    /// Why it stopped (the search's termination, or the refusal's message).
    pub termination: String,
    /// Whether it refused (a bad-input error from `calibrate`: exit status 2 on the command line).
    pub refused: bool,
    pub simulations: usize,
    pub simulations_per_evaluation: usize,
    /// Wall time (s): not written to `result.json` (it goes to the demo's timings).
    #[serde(skip)]
    pub wall_time_s: f64,
}

/// Write the calibration file and its scene under `dir` (`config/calibration.toml`,
/// `scenes/onset-water-3d.toml`), run it, and write `dir/result.json`. A refusal is a result;
/// any other failure is an error.
pub fn run(dir: &Path) -> Result<CalibrationOutcome> {
    let start = std::time::Instant::now();
    let config = dir.join("config").join("calibration.toml");
    std::fs::create_dir_all(dir.join("config")).map_err(|e| Error::write(dir, e))?;
    std::fs::create_dir_all(dir.join("scenes")).map_err(|e| Error::write(dir, e))?;
    write_atomic(&config, CONFIG.as_bytes())?;
    write_atomic(&dir.join("scenes").join("onset-water-3d.toml"), SCENE.as_bytes())?;
    let runner = DemoSimRunner;
    let cal = Calibration::load(&config, &runner)?;
    let work = dir.join(".work");
    let trace: RefCell<Vec<TraceRow>> = RefCell::new(vec![]);
    let result = calibrate(&cal, &runner, &Executor::Local { jobs: None }, &work, &|row| {
        trace.borrow_mut().push(row.clone())
    });
    std::fs::remove_dir_all(&work).map_err(|e| Error::write(&work, e))?;
    let evaluations: Vec<Evaluation> = trace
        .borrow()
        .iter()
        .map(|r| Evaluation {
            evaluation: r.evaluation,
            phase: r.phase,
            alpha: r.alpha,
            s_c_over_r: r.s_c_over_r,
            onset_we_p: r.onsets.first().map_or(f64::NAN, |o| o.we_p),
            onset_method: r.onsets.first().map_or("?", |o| o.method),
            simulations: r.simulations,
        })
        .collect();
    let simulations = evaluations.last().map_or(0, |e| e.simulations);
    let mut outcome = CalibrationOutcome {
        evaluations,
        alpha: None,
        onset_we_p: None,
        termination: String::new(),
        refused: false,
        simulations,
        simulations_per_evaluation: cal.simulations_per_evaluation(),
        wall_time_s: 0.0,
    };
    match result {
        Ok(r) => {
            outcome.alpha = Some(r.alpha);
            outcome.onset_we_p =
                r.targets.first().map(|t| (t.onset_we_p, t.onset_we_p_low, t.onset_we_p_high));
            outcome.termination = r.termination;
            outcome.simulations = r.simulations;
        }
        Err(e @ Error::Input { .. }) => {
            outcome.refused = true;
            // The message names the file by its path in the (staging) output: keep it relative.
            outcome.termination =
                e.to_string().replace(&format!("{}/", dir.display()), "inputs/calibration/");
        }
        Err(e) => return Err(e),
    }
    write_json_atomic(&dir.join("result.json"), &outcome)?;
    outcome.wall_time_s = start.elapsed().as_secs_f64();
    Ok(outcome)
}

/// The stage's sentence for the page.
pub fn detail(c: &CalibrationOutcome) -> String {
    let evals: Vec<String> = c
        .evaluations
        .iter()
        .map(|e| {
            format!(
                "α = {} → We_p* = {:.3} ({})",
                crate::readable::sig(e.alpha, 4),
                e.onset_we_p,
                e.onset_method
            )
        })
        .collect();
    let mut s = format!(
        "<code>splashlab calibrate</code> on <code>inputs/calibration/config/calibration.toml</code> (a copy of \
         <code>data/calibration/demo-p2-water-alpha.toml</code>: α with s_c = 0.3 r_p to We_p* = 14, P2 in water, a \
         1.6 mm drop on the particle simulator, {} simulations per evaluation): {} evaluation(s), {} simulations: {}. ",
        c.simulations_per_evaluation,
        c.evaluations.len(),
        c.simulations,
        esc(&evals.join("; "))
    );
    match (c.refused, c.alpha) {
        (true, _) => {
            let _ = write!(
                s,
                "<b class=\"warn\">The calibration refused</b> (exit status 2 on the command line), so no α is \
                 reported: <code>{}</code>. The full calibration and what moves the onset: \
                 <code>reports/calibration/README.md</code>.",
                esc(&c.termination)
            );
        }
        (false, Some(a)) => {
            let _ = write!(s, "<b>α = {a:.4}</b> ({})", esc(&c.termination));
            if let Some((w, lo, hi)) = c.onset_we_p {
                let _ = write!(
                    s,
                    ", reaching We_p* = {w:.3} (95 % interval {} to {}, fresh seeds)",
                    crate::readable::sig(lo, 4),
                    crate::readable::sig(hi, 4)
                );
            }
            s.push('.');
        }
        (false, None) => s.push_str("no result."),
    }
    let _ = write!(
        s,
        " <code>inputs/calibration/result.json</code>. This short run shows the mechanism; its \
         {} simulations per evaluation leave the onset too noisy to fix α. The full fit \
         (<code>reports/calibration/README.md</code>, 32 simulations per evaluation) gives α = {}, \
         which the simulation stage's splash uses.",
        c.simulations_per_evaluation,
        crate::study::demo_sim::SPLASH_ALPHA
    );
    s
}
