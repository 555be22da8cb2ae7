//! A drop whose drag's load crosses an explicit limit during the impact: its steps switch
//! between an explicit drag (each pair alone in closed form, or the corrected scheme) and the solve. The run
//! must close its energy balance as tightly as one that always solves, and differ from it only by
//! a step error: one that halves with the step (per pair), or one below the solve's own (corrected).

use splashlab::config::Override;
use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{simulate, RunOptions};

/// 150 P2 beads at μ = 0.14 Pa·s, 1 m/s: the packed drop starts with a load just below 1 (explicit),
/// the impact squeezes it above (solved), and it relaxes below 0.8 again.
/// The lubricated 3D drop, run for 3 t₀ without snapshots.
fn scene_text() -> String {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/p2-glycerol-sphere.toml");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A viscosity at which the corrected scheme's load (of the plain coefficients, higher than the per-pair
/// scheme's) crosses 1 during the impact.
const MU_CORRECTED: &str = "0.12";

/// The run with the drag's limits (`explicit_drag_limit`, `corrected_drag_limit`) at a step.
fn run_at(
    viscosity: &str,
    (explicit, corrected): (&str, &str),
    steps_per_contact: f64,
) -> splashlab::sim::Outcome {
    let sets = [
        Override::parse("run.duration_t0=3").unwrap(),
        Override::parse("run.snapshot_interval_t0=0").unwrap(),
        Override::parse(&format!("liquid.viscosity_pa_s={viscosity}")).unwrap(),
        Override::parse(&format!("numerics.explicit_drag_limit={explicit}")).unwrap(),
        Override::parse(&format!("numerics.corrected_drag_limit={corrected}")).unwrap(),
        Override::parse(&format!("numerics.steps_per_contact={steps_per_contact}")).unwrap(),
    ];
    let scene = scene_from_toml(&scene_text(), &sets).unwrap();
    simulate(&scene, &RunOptions { threads: Some(1), ..Default::default() }).unwrap()
}

#[test]
fn switching_between_per_pair_explicit_and_solved_drag_agrees_with_always_solving() {
    // Each pair alone is not the coupled drag where loads near 1: its error misses the pairs'
    // coupling, first order in dt (measured: 1.1e-3 m/s at 40 steps per contact, 7.0e-4 at 80,
    // against the solve's own 2.1e-4 between the two steps).
    switching_agrees_with_always_solving("0.14", ("1", "0"), 5e-3);
}

#[test]
fn switching_between_corrected_and_solved_drag_agrees_with_always_solving() {
    // The correction couples the pairs: the run is as far from a fine solved run as the solve
    // at the same step, converges at second order, and is much closer to the solved run at its
    // own step than that is to itself at dt/2 (measured at μ = 0.12 Pa·s, where the load peaks
    // at 1.088 and 832 of 1,644 steps are solved: against 320 steps per contact 1.46e-4 m/s
    // against the solve's 1.49e-4 at 40 steps per contact, 3.0e-5 against 1.5e-5 at 80; from
    // the solved run 3.3e-6, the solve from itself at dt/2 1.6e-4).
    switching_agrees_with_always_solving(MU_CORRECTED, ("0", "1"), 1e-3);
}

fn switching_agrees_with_always_solving(
    viscosity: &str,
    limits: (&str, &str),
    largest_com_difference_m_s: f64,
) {
    let mixed = run_at(viscosity, limits, 40.0);
    let solved = run_at(viscosity, ("0", "0"), 40.0);
    let (mixed_fine, solved_fine) = (run_at(viscosity, limits, 80.0), run_at(viscosity, ("0", "0"), 80.0));
    let (sm, ss) = (&mixed.summary, &solved.summary);
    println!(
        "mixed {limits:?}: {:?}, balance {:.3e}; always solved: {} solves, balance {:.3e}",
        sm.solver, sm.energy.max_balance_error_ratio, ss.solver.solves, ss.energy.max_balance_error_ratio
    );
    assert!(sm.solver.explicit_steps > 0 && sm.solver.solves > 0, "no switch: {:?}", sm.solver);
    assert!(sm.solver.largest_drag_load > 1.0, "{:?}", sm.solver);
    assert_eq!(ss.solver.explicit_steps, 0);
    let corrected = limits.1 != "0";
    assert_eq!(sm.solver.corrected_steps > 0, corrected, "{:?}", sm.solver);
    // Both close their balance to the integrator's O(dt²).
    let (em, es) = (sm.energy.max_balance_error_ratio, ss.energy.max_balance_error_ratio);
    assert!(em < 1.5 * es && em < 1e-4, "balance {em:.3e} against {es:.3e}");
    // The motion at the end: the centre of mass's velocity, and the particles' velocities
    // (a packed drop's contacts make single particles chaotic: the RMS, not the largest).
    let (pm, ps) = (&mixed.particles, &solved.particles);
    let com = |p: &splashlab::sim::particles::Particles| p.momentum_kg_m_s() / p.total_mass_kg();
    let dcom = (com(pm) - com(ps)).norm();
    let n = pm.len() as f64;
    let rms =
        (pm.velocity_m_s.iter().zip(&ps.velocity_m_s).map(|(a, b)| (a - b).norm_squared()).sum::<f64>() / n)
            .sqrt();
    let dcom_fine = (com(&mixed_fine.particles) - com(&solved_fine.particles)).norm();
    let own = (com(ps) - com(&solved_fine.particles)).norm();
    println!(
        "end: centre-of-mass velocity differs by {dcom:.3e} m/s, {dcom_fine:.3e} at dt/2 (the solved run from itself at dt/2: {own:.3e}); particles by {rms:.3e} m/s RMS (impact 1 m/s)"
    );
    assert!(dcom < largest_com_difference_m_s, "centre-of-mass velocities differ by {dcom:.3e} m/s");
    if corrected {
        assert!(
            dcom < 0.25 * own,
            "{dcom:.3e} m/s from the solved run, which is {own:.3e} from itself at dt/2"
        );
        // Against a fine solved run (8× the steps), the switching run's error is the solve's own
        // at the default step, within a factor 2, and falls at second order (more than 3× per
        // halving; the solve's own fell 10× here, past its order, which a factor to it would not
        // survive). (The solved steps take the drag after the half kick, and so do the explicit
        // ones.)
        let reference = com(&run_at(viscosity, ("0", "0"), 320.0).particles);
        let err = |p: &splashlab::sim::particles::Particles| (com(p) - reference).norm();
        let (em, es) = (err(pm), err(ps));
        let (em_fine, es_fine) = (err(&mixed_fine.particles), err(&solved_fine.particles));
        println!("against 320 steps per contact: switching {em:.3e} and {em_fine:.3e} at dt/2, solved {es:.3e} and {es_fine:.3e}");
        assert!(em < 2.0 * es, "beyond twice the solve's own step error: {em:.3e} against {es:.3e}");
        assert!(
            em_fine < em / 3.0,
            "not second order: {em:.3e}, then {em_fine:.3e} at dt/2 (the solve's {es_fine:.3e})"
        );
    } else {
        assert!(
            dcom > 1.5 * dcom_fine,
            "the difference does not shrink with dt: {dcom:.3e} → {dcom_fine:.3e}"
        );
    }
    assert!(rms < 1e-2, "particle velocities differ by {rms:.3e} m/s RMS");
}
