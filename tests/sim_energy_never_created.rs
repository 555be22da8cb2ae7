//! Energy is never created: in every shipped scene that `simulate` runs (shortened and shrunk),
//! the dissipated energy never falls from one timeseries row to the next beyond rounding, the 2D
//! bounce's free flight included (St = 0.1, with and without gravity); and the energy balance
//! still closes at second order in the step.

use splashlab::config::Override;
use splashlab::materials::Materials;
use splashlab::sim::{load_scene, simulate, RunOptions};
use std::path::{Path, PathBuf};

fn scenes() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        // Camera files (synth-*, with a [camera] table) are `synth`'s, not `simulate`'s.
        .filter(|p| !std::fs::read_to_string(p).unwrap().contains("[camera]"))
        .collect();
    out.sort();
    out
}

/// The run's timeseries (dissipated, balance error relative to the initial energy) with `sets`.
fn run(path: &Path, sets: &[String]) -> (Vec<f64>, f64, f64) {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    let scene = load_scene(path, &overrides, &Materials::builtin()).unwrap();
    let options = RunOptions { threads: Some(1), ..Default::default() };
    let o = simulate(&scene, &options).unwrap();
    let dissipated = o.timeseries.iter().map(|r| r.dissipated_energy_j).collect();
    (dissipated, o.summary.energy.initial_j, o.summary.energy.max_balance_error_ratio)
}

/// The largest fall of the dissipated energy between rows, over the initial energy.
fn largest_fall(dissipated: &[f64], initial: f64) -> f64 {
    dissipated.windows(2).map(|w| (w[0] - w[1]) / initial).fold(0.0, f64::max)
}

fn shortened(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut sets = vec!["run.duration_t0=3".to_string(), "run.output_interval_t0=0.02".into()];
    sets.push("run.snapshot_interval_t0=0".into());
    if text.contains("dimensions = 3") {
        if text.contains("particle_count") {
            sets.push("drop.particle_count=60".into());
        } else if text.contains("diameter_m") {
            sets.push("drop.diameter_m=1.2e-3".into());
        }
    }
    sets
}

/// Rounding of sums of ~1e3 terms, relative to the initial energy.
const ROUNDING: f64 = 1e-12;

/// The drag's impulse is booked at the drift's velocity, v_b·J (`Simulation::kick_drag_drift`),
/// never negative; the booking K(v_a) − K(v_b) − h F·(v_a − v_b) of the whole step's drag before
/// the drift fell by 1.2e-6 E0 in `bounce-2d` (3 t₀) and by 3.0e-5 / 3.2e-5 E0 in its St = 0.1
/// free flight with and without gravity.
#[test]
fn dissipated_energy_never_falls_in_any_shipped_scene() {
    let mut failures = Vec::new();
    for path in scenes() {
        let (d, e0, balance) = run(&path, &shortened(&path));
        let fall = largest_fall(&d, e0);
        println!(
            "{}: largest fall of the dissipated energy {fall:.3e} of E0, balance {balance:.2e}",
            path.display()
        );
        if fall > ROUNDING {
            failures.push(format!("{}: {fall:.3e}", path.display()));
        }
    }
    // The 2D bounce's free flight after the rebound, at St = 0.1, with and without gravity.
    let bounce = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/bounce-2d.toml");
    for g in ["9.81", "0"] {
        let sets = vec![
            "liquid.stokes=0.1".to_string(),
            format!("gravity_m_s2={g}"),
            "run.duration_t0=40".into(),
            "run.snapshot_interval_t0=0".into(),
        ];
        let (d, e0, _) = run(&bounce, &sets);
        let fall = largest_fall(&d, e0);
        println!("bounce-2d St = 0.1, g = {g}: largest fall {fall:.3e} of E0");
        if fall > ROUNDING {
            failures.push(format!("bounce-2d St = 0.1, g = {g}: {fall:.3e}"));
        }
    }
    assert!(failures.is_empty(), "the dissipated energy fell: {failures:?}");
}

/// The 2D bounce's balance error falls at least as the step squared (order at least 1.6; 2.91
/// between 40 and 80 steps per contact: 5.61e-4, 7.45e-5), with the solves converged to 1e-9:
/// at the default 1e-6, relative to ‖M v‖ and so to the whole drop's momentum, the solves'
/// residual is an energy error of its own (3.7e-4 at 80 steps per contact, order 0.6) that the
/// dissipation, booked as sums of squares of the drag, no longer absorbs.
#[test]
fn bounce_balance_closes_at_second_order() {
    let bounce = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/bounce-2d.toml");
    let error = |steps: u32| {
        let sets = vec![
            format!("numerics.steps_per_contact={steps}"),
            "run.duration_t0=15".to_string(),
            "numerics.solver_tolerance=1e-9".into(),
            "run.snapshot_interval_t0=0".into(),
        ];
        run(&bounce, &sets).2
    };
    let (coarse, fine) = (error(40), error(80));
    let order = (coarse / fine).log2();
    println!(
        "bounce-2d balance error {coarse:.3e} at 40 steps per contact, {fine:.3e} at 80: order {order:.2}"
    );
    assert!(order >= 1.6, "order {order:.2}");
}
