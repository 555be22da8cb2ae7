//! A drop whose drag's load crosses the explicit limit during the impact: its steps switch
//! between the explicit drag and the solve. The run must close its energy balance as tightly as
//! one that always solves, and differ from it only by a step error that halves with the step.

use splashlab::config::Override;
use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{simulate, RunOptions};

/// 150 P2 beads at μ = 0.14 Pa·s, 1 m/s: the packed drop starts with a load just below 1 (explicit),
/// the impact squeezes it above (solved), and it relaxes below 0.8 again.
const SCENE: &str = r#"
dimensions = 3
effects = ["hertz", "lubrication", "gravity"]
[particle]
name = "P2"
[liquid]
name = "glycerol-85wt"
viscosity_pa_s = 0.14
[drop]
shape = "sphere"
particle_count = 150
packing_fraction = 0.55
speed_m_s = 1.0
[run]
duration_t0 = 3
snapshot_interval_t0 = 0
seed = 7
"#;

#[test]
fn switching_between_explicit_and_solved_drag_agrees_with_always_solving() {
    let run_at = |limit: &str, steps_per_contact: f64| {
        let sets = [
            Override::parse(&format!("numerics.explicit_drag_limit={limit}")).unwrap(),
            Override::parse(&format!("numerics.steps_per_contact={steps_per_contact}")).unwrap(),
        ];
        let scene = scene_from_toml(SCENE, &sets).unwrap();
        simulate(&scene, &RunOptions { quiet: true, threads: Some(1), ..Default::default() }).unwrap()
    };
    let mixed = run_at("1", 40.0);
    let solved = run_at("0", 40.0);
    let (mixed_fine, solved_fine) = (run_at("1", 80.0), run_at("0", 80.0));
    let (sm, ss) = (&mixed.summary, &solved.summary);
    println!(
        "mixed: {:?}, balance {:.3e}; always solved: {} solves, balance {:.3e}",
        sm.solver, sm.energy.max_balance_error_ratio, ss.solver.solves, ss.energy.max_balance_error_ratio
    );
    assert!(sm.solver.explicit_steps > 0 && sm.solver.solves > 0, "no switch: {:?}", sm.solver);
    assert!(sm.solver.largest_drag_load > 1.0, "{:?}", sm.solver);
    assert_eq!(ss.solver.explicit_steps, 0);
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
    // Each pair's own backward Euler is not the coupled solve where loads near 1: first order in
    // dt, like the solve, with a larger constant (measured: 2.5e-3 against the solve's 2.8e-4).
    assert!(dcom < 5e-3, "centre-of-mass velocities differ by {dcom:.3e} m/s");
    assert!(dcom > 1.5 * dcom_fine, "the difference does not shrink with dt: {dcom:.3e} → {dcom_fine:.3e}");
    assert!(rms < 1e-2, "particle velocities differ by {rms:.3e} m/s RMS");
}
