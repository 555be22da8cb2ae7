//! Hard cases as property tests (small N): viscosities up to 10 Pa·s, moduli up to
//! 1 GPa, speeds up to 10 m/s, gaps down to 1e-6 r_p and slight initial overlaps. Never NaN or
//! infinite; the energy never rises above the initial energy plus gravity's work beyond the
//! integrator's error; momentum is conserved when only pair forces act.

use nalgebra::Vector3;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use splashlab::physics::{hertz_contact_time_s, hertz_stiffness, sphere_mass_kg};
use splashlab::sim::effects::dry_restitution;
use splashlab::sim::integrate::{LubricationModel, Model, Simulation};
use splashlab::sim::numerics::Numerics;
use splashlab::sim::particles::Particles;

const R: f64 = 138e-6;
const RHO: f64 = 3840.0;

/// A small random cluster: a chain of particles placed one after another at a random gap
/// (from an overlap of 1e-3 r_p to 1e-6 r_p apart, or up to 0.3 r_p), random velocities.
fn cluster(n: usize, seed: u64, speed: f64, z0: f64) -> Particles {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut p = Particles::default();
    let mut x = Vector3::new(0.0, 0.0, z0);
    for i in 0..n {
        let r = R * rng.random_range(0.9..1.1);
        if i > 0 {
            // Try directions until the new particle overlaps no earlier one by more than 1e-3 r_p.
            let gap = match rng.random_range(0..3) {
                0 => -1e-3 * R,
                1 => 1e-6 * R,
                _ => rng.random_range(0.0..0.3) * R,
            };
            let prev = x;
            loop {
                let dir = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                )
                .normalize();
                let cand = prev + dir * (p.radius_m[i - 1] + r + gap);
                let clear =
                    (0..i - 1).all(|j| (cand - p.position_m[j]).norm() > p.radius_m[j] + r - 1e-3 * R);
                if clear {
                    x = cand;
                    break;
                }
            }
        }
        let v = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * speed;
        p.push(x, v, r, sphere_mass_kg(r, RHO));
    }
    // Lift the cluster so its lowest surface sits z0 above the wall.
    let bottom = p.position_m.iter().zip(&p.radius_m).map(|(x, r)| x.z - r).fold(f64::INFINITY, f64::min);
    for x in &mut p.position_m {
        x.z += z0 - bottom;
    }
    p
}

/// The drag's schemes as (`explicit_limit`, `corrected_limit`): the scenes' default (each pair's
/// backward Euler while soft, corrected to 2, solved above), the per-pair scheme to 1, the
/// corrected scheme alone to 2, always solved.
const SCHEMES: [(f64, f64); 4] = [(0.25, 2.0), (1.0, 0.0), (0.0, 2.0), (0.0, 0.0)];

fn model(
    e: f64,
    mu: f64,
    speed: f64,
    dry: bool,
    gravity: bool,
    (explicit_limit, corrected_limit): (f64, f64),
) -> Model {
    let r = 0.9 * R;
    let m = sphere_mass_kg(r, RHO);
    // Closing speeds up to 2√3 · speed between two particles of random velocities.
    let v = (4.0 * speed).max(0.1);
    let dt = hertz_contact_time_s(0.5 * m, v, hertz_stiffness(e, r / 2.0)) / 40.0;
    Model {
        dimensions: 3,
        youngs_modulus_pa: e,
        dry_damping: dry.then(|| dry_restitution::damping_for(0.95)),
        lubrication: (mu > 0.0).then_some(LubricationModel {
            geometry: splashlab::sim::effects::lubrication::Geometry::Sphere,
            viscosity_pa_s: mu,
            wall_viscosity_pa_s: 0.5 * mu,
            roughness_ratio: 0.01,
            numerics: Numerics {
                solver_tolerance: 1e-12,
                solver_max_iterations: 500,
                explicit_drag_limit: explicit_limit,
                corrected_drag_limit: corrected_limit,
                ..Numerics::default()
            },
        }),
        gravity_m_s2: gravity.then_some(9.81),
        dt_s: dt,
        skin_m: 0.2 * R,
    }
}

/// The property test's allowance on the energy balance, relative to its energy scale: the largest
/// excess over 600 random cases at 40 steps per contact was 1.09e-4 without lubrication and
/// 1.11e-4 with it (dashpot on or off), so 3e-4 leaves a margin of 2.7.
const ENERGY_ALLOWANCE: f64 = 3e-4;

fn energy(sim: &Simulation) -> f64 {
    let o = sim.observe();
    o.kinetic_j + o.elastic_j + sim.dissipated_j()
}

proptest! {
    // 256 cases each (about 5 s); both properties also hold over 1,000 cases each (18 s), and
    // 12 cases can miss a bug that 400 find.
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn stays_finite_and_never_gains_energy(
        n in 2usize..16,
        seed in 0u64..1000,
        log_mu in -4.0f64..1.0,
        wet in any::<bool>(),
        log_e in 7.0f64..9.0,
        speed in 0.01f64..10.0,
        dry in any::<bool>(),
        gravity in any::<bool>(),
        on_wall in any::<bool>(),
        scheme in 0usize..SCHEMES.len(),
    ) {
        let mu = if wet { 10f64.powf(log_mu) } else { 0.0 };
        let e = 10f64.powf(log_e);
        // On the wall: the cluster starts just above it, moving down, so it hits it.
        let z0 = if on_wall { 1e-4 * R } else { 100.0 * R };
        let mut p = cluster(n, seed, speed, z0);
        if on_wall {
            p.velocity_m_s.iter_mut().for_each(|v| v.z = -v.z.abs());
        }
        let m = model(e, mu, speed, dry, gravity, SCHEMES[scheme]);
        let mut sim = Simulation::new(m, p, Vec::new());
        let mass = sim.particles.total_mass_kg();
        let z_start = sim.particles.centre_of_mass_m().z;
        let e0 = energy(&sim);
        let scale = e0 + 0.5 * mass * speed * speed;
        // The energy balance errs only by velocity Verlet's O(dt²) wander of the conservative
        // part: the dashpot's dissipation is booked exactly per kick, and the lubrication solve
        // comes before the kick (between the kick and the drift it made the error first order:
        // 5e-2 at n = 4, seed 736, μ = 0.82 Pa·s, E = 6.6e8 Pa, 0.022 m/s).
        let allowance = ENERGY_ALLOWANCE;
        for _ in 0..400 {
            sim.step();
            for (x, v) in sim.particles.position_m.iter().zip(&sim.particles.velocity_m_s) {
                prop_assert!(x.iter().chain(v.iter()).all(|c| c.is_finite()), "non-finite state");
            }
            let g_work = if gravity { mass * 9.81 * (z_start - sim.particles.centre_of_mass_m().z) } else { 0.0 };
            let now = energy(&sim);
            prop_assert!(now <= e0 + g_work + allowance * scale, "energy {now} > {e0} + {g_work}");
        }
    }

    #[test]
    fn pair_forces_conserve_momentum(
        n in 2usize..16,
        seed in 0u64..1000,
        log_mu in -4.0f64..1.0,
        log_e in 7.0f64..9.0,
        speed in 0.01f64..10.0,
        dry in any::<bool>(),
        scheme in 0usize..SCHEMES.len(),
    ) {
        let p = cluster(n, seed, speed, 100.0 * R);
        let m = model(10f64.powf(log_e), 10f64.powf(log_mu), speed, dry, false, SCHEMES[scheme]);
        let mut sim = Simulation::new(m, p, Vec::new());
        let p0 = sim.particles.momentum_kg_m_s();
        let scale: f64 = sim.particles.velocity_m_s.iter().zip(&sim.particles.mass_kg).map(|(v, m)| m * v.norm()).sum();
        for _ in 0..300 {
            sim.step();
        }
        let dp = (sim.particles.momentum_kg_m_s() - p0).norm();
        prop_assert!(dp <= 1e-9 * scale, "momentum changed by {dp} (scale {scale})");
    }
}

/// The largest excess of kinetic + elastic + dissipated energy over its start, relative to it, for
/// a cluster of 12 particles at 10 m/s (E = 1 GPa, viscosity `mu`, no dashpot, no gravity) over
/// the same simulated time at `steps_per_contact`.
fn largest_energy_excess(mu: f64, steps_per_contact: f64, limits: (f64, f64)) -> f64 {
    let speed = 10.0;
    let mut m = model(1e9, mu, speed, false, false, limits);
    m.dt_s *= 40.0 / steps_per_contact;
    let mut sim = Simulation::new(m, cluster(12, 7, speed, 100.0 * R), Vec::new());
    let e0 = energy(&sim);
    let mut worst = 0.0_f64;
    let steps = (400.0 * steps_per_contact / 40.0) as usize;
    for _ in 0..steps {
        sim.step();
        worst = worst.max(energy(&sim) - e0);
    }
    worst / e0
}

/// The energy excess the property test above allows is the integrator's, not a leak: with only
/// Hertz contacts (nothing dissipates), velocity Verlet's energy wanders during a contact by
/// O(dt²) and returns after it. Halving dt must cut the largest excess about fourfold; a leak or a
/// wrong force would not scale so.
#[test]
fn energy_excess_is_second_order_in_the_time_step() {
    let coarse = largest_energy_excess(0.0, 40.0, SCHEMES[0]);
    let fine = largest_energy_excess(0.0, 80.0, SCHEMES[0]);
    println!(
        "largest energy excess / initial energy: {coarse:.3e} at 40 steps per contact, {fine:.3e} at 80"
    );
    assert!(coarse > 0.0 && coarse < 2e-3, "{coarse}");
    let order = (coarse / fine).log2();
    assert!((1.6..2.4).contains(&order), "order {order:.2} (excess {coarse:.3e} → {fine:.3e})");
}

/// With lubrication the same holds, dissipated energy counted, for the drag solved and explicit:
/// neither may add a first-order gain (the solve did when it acted between the kick and the
/// drift: the drift then moved with a velocity the kicks' work did not see; the explicit drag
/// did when it was applied inside the kick, through the cross term of the kick's work).
#[test]
fn energy_excess_with_lubrication_is_second_order_in_the_time_step() {
    for mu in [0.01, 0.1] {
        for limits in SCHEMES {
            let coarse = largest_energy_excess(mu, 40.0, limits);
            let fine = largest_energy_excess(mu, 80.0, limits);
            println!(
            "μ = {mu} Pa·s, explicit limits {limits:?}: largest energy excess {coarse:.3e} at 40 steps per contact, {fine:.3e} at 80"
        );
            assert!(coarse > 0.0 && coarse < 2e-3, "μ = {mu}: {coarse}");
            let order = (coarse / fine).log2();
            assert!(
                (1.6..2.6).contains(&order),
                "μ = {mu}: order {order:.2} (excess {coarse:.3e} → {fine:.3e})"
            );
        }
    }
}

/// The largest |E(t) − E(0)| over 400 steps of the case that once needed the property test's
/// allowance (n = 2, seed = 592, E = 10 MPa, 8.36 m/s onto the wall; in the regressions file),
/// relative to the property test's energy scale, with the dry-limit dashpot on or off.
fn regression_case_error(dry: bool) -> f64 {
    let speed = 8.358930877736418;
    let mut p = cluster(2, 592, speed, 1e-4 * R);
    p.velocity_m_s.iter_mut().for_each(|v| v.z = -v.z.abs());
    let mut sim = Simulation::new(model(1e7, 0.0, speed, dry, false, SCHEMES[0]), p, Vec::new());
    let e0 = energy(&sim);
    let scale = e0 + 0.5 * sim.particles.total_mass_kg() * speed * speed;
    let mut worst = 0.0_f64;
    for _ in 0..400 {
        sim.step();
        worst = worst.max((energy(&sim) - e0).abs());
    }
    worst / scale
}

/// The dashpot's dissipation is the energy the kicks remove, −h F_damp·(v + v′)/2 each, so with
/// it on the balance errs by no more than velocity Verlet's own wander with it off: 5.9e-5
/// against 5.7e-5 (booked as dt × the power at one velocity per step, it erred by 2.1e-4).
#[test]
fn dashpot_dissipation_is_booked_exactly() {
    let damped = regression_case_error(true);
    let undamped = regression_case_error(false);
    println!("largest energy balance error / energy: {damped:.3e} with the dashpot, {undamped:.3e} without");
    assert!(damped > 0.0 && undamped > 0.0);
    assert!(damped < 1.5 * undamped, "{damped:.3e} vs {undamped:.3e} undamped");
}

/// The case that showed the drag's old place (between the kick and the drift) gaining energy at
/// first order: 5.0e-2 of the energy scale, halving with dt. Now within the property test's
/// allowance.
#[test]
fn slow_viscous_cluster_gains_no_energy() {
    let speed = 0.022;
    for limits in SCHEMES {
        let mut sim = Simulation::new(
            model(6.64e8, 0.82, speed, false, false, limits),
            cluster(4, 736, speed, 100.0 * R),
            Vec::new(),
        );
        let e0 = energy(&sim);
        let scale = e0 + 0.5 * sim.particles.total_mass_kg() * speed * speed;
        let mut worst = 0.0_f64;
        for _ in 0..400 {
            sim.step();
            worst = worst.max(energy(&sim) - e0);
        }
        println!(
            "explicit limits {limits:?}: largest energy excess / scale {:.3e} ({} steps explicit, {} corrected, {} solved)",
            worst / scale,
            sim.solver.explicit_steps,
            sim.solver.corrected_steps,
            sim.solver.solves
        );
        assert!(worst <= ENERGY_ALLOWANCE * scale, "excess {:.3e} of the scale", worst / scale);
    }
}
