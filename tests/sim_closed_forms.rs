//! The simulator against the closed forms of docs/model.md: Hertz peak overlap and contact time, elastic and
//! dry-limit restitution, the lubrication approach law, and a sphere's restitution through liquid.

use nalgebra::Vector3;
use splashlab::physics::{hertz_contact_time_s, hertz_peak_overlap_m, hertz_stiffness, sphere_mass_kg};
use splashlab::sim::effects::lubrication::Geometry;
use splashlab::sim::effects::{dry_restitution, lubrication};
use splashlab::sim::integrate::{LubricationModel, Model, Simulation};
use splashlab::sim::numerics::Numerics;
use splashlab::sim::particles::Particles;

const R: f64 = 138e-6;
const RHO: f64 = 3840.0;
const E: f64 = 50e6;

fn model(dt: f64) -> Model {
    Model {
        dimensions: 3,
        youngs_modulus_pa: E,
        dry_damping: None,
        lubrication: None,
        gravity_m_s2: None,
        dt_s: dt,
        skin_m: 0.2 * R,
    }
}

/// Lubrication between particles at `mu` and with the wall at `wall_mu` (R_l = 0.01 r_p, cut-off
/// 0.5 r_p, a tight solve, the drag after the kick), the drag explicit up to the `limits`.
fn lubrication(
    geometry: Geometry,
    mu: f64,
    wall_mu: f64,
    (explicit_limit, corrected_limit): (f64, f64),
) -> LubricationModel {
    LubricationModel {
        geometry,
        viscosity_pa_s: mu,
        wall_viscosity_pa_s: wall_mu,
        roughness_ratio: 0.01,
        numerics: Numerics {
            solver_tolerance: 1e-12,
            solver_max_iterations: 100,
            explicit_drag_limit: explicit_limit,
            corrected_drag_limit: corrected_limit,
            ..Numerics::default()
        },
    }
}

/// Two equal spheres on the x axis, far above the wall, closing at `v` with gap `gap`.
fn pair(v: f64, gap: f64) -> Particles {
    let m = sphere_mass_kg(R, RHO);
    let mut p = Particles::default();
    let z = 100.0 * R;
    p.push(Vector3::new(-R - gap / 2.0, 0.0, z), Vector3::new(v / 2.0, 0.0, 0.0), R, m);
    p.push(Vector3::new(R + gap / 2.0, 0.0, z), Vector3::new(-v / 2.0, 0.0, 0.0), R, m);
    p
}

fn gap(p: &Particles) -> f64 {
    (p.position_m[1] - p.position_m[0]).norm() - p.radius_m[0] - p.radius_m[1]
}
fn closing(p: &Particles) -> f64 {
    (p.velocity_m_s[0] - p.velocity_m_s[1]).x
}

struct Collision {
    peak_overlap: f64,
    contact_time: f64,
    restitution: f64,
}

/// Run a head-on collision and measure it (contact start and end interpolated linearly in the gap).
fn collide(m: Model, v: f64) -> Collision {
    let dt = m.dt_s;
    let mut sim = Simulation::new(m, pair(v, 0.02 * R), Vec::new());
    let (mut start, mut end, mut peak) = (None, None, 0.0_f64);
    let mut prev = gap(&sim.particles);
    for _ in 0..200_000 {
        sim.step();
        let g = gap(&sim.particles);
        peak = peak.max(-g);
        if start.is_none() && g < 0.0 {
            start = Some(sim.time_s - dt * g / (g - prev));
        }
        if start.is_some() && end.is_none() && g >= 0.0 {
            end = Some(sim.time_s - dt * g / (g - prev));
        }
        prev = g;
        if end.is_some() && g > 0.01 * R {
            break;
        }
    }
    Collision {
        peak_overlap: peak,
        contact_time: end.unwrap() - start.unwrap(),
        restitution: -closing(&sim.particles) / v,
    }
}

fn contact_dt(v: f64) -> f64 {
    let m_star = 0.5 * sphere_mass_kg(R, RHO);
    hertz_contact_time_s(m_star, v, hertz_stiffness(E, R / 2.0))
        / splashlab::physics::DEFAULT_STEPS_PER_CONTACT
}

#[test]
fn hertz_peak_overlap_and_contact_time_within_one_percent_and_elastic_restitution_one() {
    for v in [0.1, 1.0, 5.0] {
        let m_star = 0.5 * sphere_mass_kg(R, RHO);
        let k = hertz_stiffness(E, R / 2.0);
        let c = collide(model(contact_dt(v)), v);
        let want_peak = hertz_peak_overlap_m(m_star, v, k);
        let want_tc = hertz_contact_time_s(m_star, v, k);
        assert!(
            (c.peak_overlap / want_peak - 1.0).abs() < 0.01,
            "v = {v}: peak {} vs {want_peak}",
            c.peak_overlap
        );
        assert!(
            (c.contact_time / want_tc - 1.0).abs() < 0.01,
            "v = {v}: t_c {} vs {want_tc}",
            c.contact_time
        );
        assert!((c.restitution - 1.0).abs() < 1e-3, "v = {v}: e = {}", c.restitution);
    }
}

#[test]
fn dry_limit_restitution_is_095_within_1e3_at_every_speed() {
    let gamma = dry_restitution::damping_for(0.95);
    for v in [0.05, 1.0, 10.0] {
        let mut m = model(contact_dt(v));
        m.dry_damping = Some(gamma);
        let c = collide(m, v);
        assert!((c.restitution - 0.95).abs() < 1e-3, "v = {v}: e = {}", c.restitution);
    }
}

#[test]
fn dry_limit_restitution_at_the_wall_is_095() {
    let gamma = dry_restitution::damping_for(0.95);
    let v = 1.0;
    let mass = sphere_mass_kg(R, RHO);
    let dt = hertz_contact_time_s(mass, v, hertz_stiffness(E, R)) / 40.0;
    let mut m = model(dt);
    m.dry_damping = Some(gamma);
    let mut p = Particles::default();
    p.push(Vector3::new(0.0, 0.0, 1.01 * R), Vector3::new(0.0, 0.0, -v), R, mass);
    let mut sim = Simulation::new(m, p, Vec::new());
    while sim.particles.position_m[0].z < 1.02 * R || sim.particles.velocity_m_s[0].z < 0.0 {
        sim.step();
    }
    let e = sim.particles.velocity_m_s[0].z / v;
    assert!((e - 0.95).abs() < 1e-3, "e = {e}");
}

#[test]
fn lubrication_approach_law_within_one_percent_from_1_mpa_s_to_1_pa_s() {
    approach_law_within_one_percent(Geometry::Sphere);
}

#[test]
fn cylinder_lubrication_approach_law_within_one_percent_from_1_mpa_s_to_1_pa_s() {
    approach_law_within_one_percent(Geometry::Cylinder);
}

/// The drag's schemes: (name, `explicit_limit`, `corrected_limit`).
const SCHEMES: [(&str, f64, f64); 4] = [
    // The scenes' default: each pair's backward Euler while the load is small, corrected
    // to 1, solved above.
    ("default", 0.25, 2.0),
    ("per-pair explicit to 1", 1.0, 0.0),
    ("corrected to 2", 0.0, 2.0),
    ("always solved", 0.0, 0.0),
];

fn approach_law_within_one_percent(geometry: Geometry) {
    for scheme in SCHEMES {
        approach_law_with(geometry, scheme);
    }
}

fn approach_law_with(geometry: Geometry, (scheme, explicit_limit, corrected_limit): (&str, f64, f64)) {
    let m_star = 0.5 * sphere_mass_kg(R, RHO);
    let r_eff = R / 2.0;
    let rl = 0.01 * R;
    let s0 = 0.45 * R;
    let law = |v0, mu, s| lubrication::approach_speed_m_s(geometry, v0, mu, r_eff, m_star, rl, s0, s);
    for mu in [1e-3, 1e-2, 0.1, 1.0] {
        // A closing speed that the drag brings to rest at s ≈ 0.05 r_p, so the whole law is seen.
        let v0 = law(0.0, -mu, 0.05 * R);
        // The time step a contact at this closing speed asks for (the stronger 2D law needs up to
        // 10 m/s to reach 0.05 r_p at 1 Pa·s).
        let mut m = model(contact_dt(v0.max(1.0)));
        m.lubrication = Some(lubrication(geometry, mu, 0.0, (explicit_limit, corrected_limit)));
        let mut sim = Simulation::new(m, pair(v0, s0), Vec::new());
        let mut checked = 0;
        while closing(&sim.particles) > 0.05 * v0 {
            sim.step();
            let s = gap(&sim.particles);
            let v = closing(&sim.particles);
            let want = law(v0, mu, s);
            assert!((v - want).abs() < 0.01 * v0, "μ = {mu}: at s = {:.4} r_p v = {v}, law {want}", s / R);
            checked += 1;
            assert!(s > 0.0, "μ = {mu}: touched");
        }
        let st = &sim.solver;
        println!(
            "{geometry:?} μ = {mu}, {scheme}: {checked} steps checked, {} explicit ({} corrected), {} solved",
            st.explicit_steps, st.corrected_steps, st.solves
        );
        if explicit_limit == 0.0 && corrected_limit == 0.0 {
            assert_eq!(st.explicit_steps, 0);
        }
        if corrected_limit <= explicit_limit {
            assert_eq!(st.corrected_steps, 0);
        }
        // The fastest case takes 19 steps: the stages' step-end speed decays by
        // (1 + (1 − √2) z)/(1 + γz)² ≈ e^{−z} per step (z = dt c/m*), as the law does, where the
        // whole step's backward Euler (1/(1 + z)) lagged and took 20.
        assert!(checked >= 19, "μ = {mu}: only {checked} steps");
    }
}

/// A slow, obviously-right reference: the sphere's 1D equation of motion by RK4 at tiny steps.
fn reference_restitution(geometry: Geometry, mu_wall: f64, u: f64, gap0: f64, cutoff: f64) -> f64 {
    let mass = sphere_mass_kg(R, RHO);
    let k = hertz_stiffness(E, R);
    let accel = |s: f64, v: f64| {
        let elastic = if s < 0.0 { k * (-s).powf(1.5) } else { 0.0 };
        let c = lubrication::Law::wall(geometry, mu_wall, R, 0.01, cutoff).coefficient(s);
        (elastic - c * v) / mass
    };
    let h = contact_dt(u) / 400.0;
    let (mut s, mut v) = (gap0, -u);
    for _ in 0..50_000_000u64 {
        let (a1, b1) = (v, accel(s, v));
        let (a2, b2) = (v + 0.5 * h * b1, accel(s + 0.5 * h * a1, v + 0.5 * h * b1));
        let (a3, b3) = (v + 0.5 * h * b2, accel(s + 0.5 * h * a2, v + 0.5 * h * b2));
        let (a4, b4) = (v + h * b3, accel(s + h * a3, v + h * b3));
        s += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        v += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        if (v > 0.0 && s > cutoff * R) || (s > 0.0 && v.abs() < 1e-6 * u) {
            break;
        }
    }
    (v / u).max(0.0)
}

#[test]
fn sphere_restitution_through_liquid_falls_with_stokes_and_vanishes_below_critical() {
    restitution_falls_with_stokes(Geometry::Sphere, &[0.5, 0.9, 1.5, 3.0, 10.0, 30.0]);
}

#[test]
fn disc_restitution_with_cylinder_lubrication_falls_with_stokes_and_vanishes_below_critical() {
    // St_c = (2/3)(0.01^-1/2 − 0.51^-1/2) ≈ 5.73 for the 2D law's approach alone; the saturated
    // drag during contact, 13× the sphere law's, takes the rest: no rebound below St ≈ 20 (e = 0.047
    // at 25, 0.33 at 40, as the RK4 reference).
    restitution_falls_with_stokes(Geometry::Cylinder, &[3.0, 8.0, 15.0, 25.0, 40.0, 120.0]);
}

/// With each of the drag's `SCHEMES`: the same RK4 reference and the same bounds.
fn restitution_falls_with_stokes(geometry: Geometry, stokes: &[f64]) {
    let u = 1.0;
    let cutoff = 0.5;
    let st_c = lubrication::critical_wall_stokes(geometry, 0.01, cutoff);
    let mass = sphere_mass_kg(R, RHO);
    let dt = hertz_contact_time_s(mass, 2.0 * u, hertz_stiffness(E, R)) / 40.0;
    let mut results = SCHEMES.map(|_| Vec::new());
    for &st in stokes {
        let mu = 2.0 / 9.0 * RHO * R * u / st;
        let reference = reference_restitution(geometry, mu, u, 0.6 * R, cutoff);
        // The log-law estimate: the approach and the rebound each lose U St_c / St (contact damping
        // neglected), so e ≈ 1 − 2 St_c / St.
        let estimate = (1.0 - 2.0 * st_c / st).max(0.0);
        for ((scheme, explicit_limit, corrected_limit), results) in
            SCHEMES.into_iter().zip(results.iter_mut())
        {
            let mut m = model(dt);
            let mut lub = lubrication(geometry, mu, mu, (explicit_limit, corrected_limit));
            lub.numerics.lubrication_cutoff_over_radius = cutoff;
            m.lubrication = Some(lub);
            let mut p = Particles::default();
            p.push(Vector3::new(0.0, 0.0, R + 0.6 * R), Vector3::new(0.0, 0.0, -u), R, mass);
            let mut sim = Simulation::new(m, p, Vec::new());
            for _ in 0..200_000 {
                sim.step();
                let (z, v) = (sim.particles.position_m[0].z, sim.particles.velocity_m_s[0].z);
                if (v > 0.0 && z > R + cutoff * R) || (z > R && v.abs() < 1e-6 * u) {
                    break;
                }
            }
            let e = (sim.particles.velocity_m_s[0].z / u).max(0.0);
            println!(
                "{geometry:?} St = {st:6.2}, {scheme}: e = {e:.4} ({} steps explicit, {} of them corrected, {} solved), RK4 reference {reference:.4}, estimate 1 − 2 St_c/St = {estimate:.4}",
                sim.solver.explicit_steps, sim.solver.corrected_steps, sim.solver.solves
            );
            assert!((e - reference).abs() < 0.02, "St = {st}: e = {e} vs reference {reference}");
            assert!(e <= estimate + 0.02, "St = {st}: e = {e} above the no-contact-loss estimate {estimate}");
            results.push((st, e));
        }
    }
    for results in &results {
        for w in results.windows(2) {
            assert!(w[1].1 >= w[0].1, "restitution must not fall as St rises: {results:?}");
        }
        for &(st, e) in results {
            if st < st_c {
                assert_eq!(e, 0.0, "below St_c = {st_c:.3}, St = {st} must not rebound");
            }
        }
        assert!(results.last().unwrap().1 > 0.7, "{results:?}");
    }
}

/// A sphere pressed toward the wall by its weight through a stiff wall drag creeps at m g / c(s):
/// its inertia is gone within m/c, a fraction of a step, so the distance it drifts in a step,
/// over dt, is that speed at the step's mid-gap, within 1 %, at drag loads dt c/m from 1 to 40
/// (the drag solved every step), and so at loads 0.5 and 1 under the per-pair (its limit raised
/// to 1) and corrected explicit schemes. With the drag taken before the half kick (`drag_after_kick = false`) the
/// drift carried the kick's (dt/2) g on top of m g/c: 1 + dt c/2m times too fast (the per-pair
/// scheme, whose drag saw neither half kick, 1 + dt c/m).
#[test]
fn stiff_drag_creep_speed_is_weight_over_drag() {
    let (mass, g, dt) = (sphere_mass_kg(R, RHO), 9.81, contact_dt(1.0));
    let coefficient =
        |mu: f64, s: f64| lubrication::Law::wall(Geometry::Sphere, mu, R, 0.01, 0.5).coefficient(s);
    let creep = |mu: f64, after_kick: bool, limits: (f64, f64)| {
        let mut m = model(dt);
        m.gravity_m_s2 = Some(g);
        let mut lub = lubrication(Geometry::Sphere, 0.0, mu, limits);
        lub.numerics.drag_after_kick = after_kick;
        m.lubrication = Some(lub);
        let mut p = Particles::default();
        p.push(Vector3::new(0.0, 0.0, R + 0.05 * R), Vector3::zeros(), R, mass);
        let mut sim = Simulation::new(m, p, Vec::new());
        for _ in 0..20 {
            sim.step();
        }
        let (mut worst, mut load) = (0.0_f64, 0.0_f64);
        for _ in 0..400 {
            let z0 = sim.particles.position_m[0].z;
            sim.step();
            let z1 = sim.particles.position_m[0].z;
            let c = coefficient(mu, 0.5 * (z0 + z1) - R);
            let want = mass * g / c;
            worst = worst.max(((z0 - z1) / dt - want).abs() / want);
            load = load.max(dt * c / mass);
        }
        (worst, load, sim.solver)
    };
    // The wall viscosity that gives each load at the starting gap: 6 to 450 Pa·s for one sphere
    // at this step (in a drop, many pairs' drags add up to such loads).
    let (solved, per_pair, corrected) = ((0.0, 0.0), (1.0, 2.0), (0.0, 2.0));
    for (target_load, limits) in
        [(0.5, per_pair), (1.0, corrected), (1.0, solved), (5.0, solved), (40.0, solved)]
    {
        let mu = target_load * mass / (dt * coefficient(1.0, 0.05 * R));
        let (err, load, stats) = creep(mu, true, limits);
        println!("β μ = {mu} Pa·s: load up to {load:.2}, creep speed within {err:.2e}; {stats:?}");
        assert!(err < 0.01, "β μ = {mu}: creep speed off by {err:.3e} (load {load:.1})");
        // Each case runs the scheme it names, every step.
        let explicit = stats.explicit_steps == 420;
        assert_eq!(
            (explicit, stats.corrected_steps == 420),
            (limits != solved, limits == corrected),
            "{stats:?}"
        );
        assert_eq!(stats.solves == 420, limits == solved, "{stats:?}");
        let (err_before, _, _) = creep(mu, false, limits);
        println!("  with the drag before the kick: off by {err_before:.2e}");
        // The per-pair drag is the force pass's, which saw neither half kick: 1 + dt c/m. (The
        // corrected scheme's correction sees the velocity after the first: alone at the wall it
        // is within 3e-5 either way; its splitting error shows where pairs couple.)
        if limits == corrected {
            continue;
        }
        let predicted = if limits == per_pair { load } else { 0.5 * load };
        assert!(
            (err_before - predicted).abs() < 0.1 * predicted,
            "the old splitting's error {err_before:.2e} at load {load:.1}, predicted {predicted:.2e}"
        );
    }
}
