//! The capillary effect inside the simulator: off without surface tension, on with it; the energy
//! budget stays closed with bridges; a drop at rest with bridges holds together; a bridged pair
//! pulled apart in the real integrator breaks at s_c.

use splashlab::config::Override;
use splashlab::sim::effects::{self, Effect};
use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{simulate, RunOptions};

/// A small wet drop of P2 in water (We_p ≈ 7.4 at 1 m/s), effects decided by `auto`.
const WET: &str = r#"
dimensions = 3
effects = "auto"
[particle]
name = "P2"
[liquid]
name = "water"
[drop]
shape = "sphere"
particle_count = 200
packing_fraction = 0.58
impact_speed_m_s = 1.0
[run]
duration_t0 = 4
seed = 3
"#;

fn quiet() -> RunOptions {
    RunOptions { threads: Some(1), ..Default::default() }
}

#[test]
fn without_surface_tension_no_hook_no_surface_detection_and_the_summary_says_why() {
    let scene = scene_from_toml(WET, &[Override::parse("liquid.surface_tension_n_m=0").unwrap()]).unwrap();
    assert!(!scene.has(Effect::Capillary));
    let (particles, _) = splashlab::sim::packing::pack(&scene).unwrap();
    assert!(effects::hooks_for(&scene, &particles).is_empty(), "σ = 0 must build no hook");
    let out = simulate(&scene, &quiet()).unwrap();
    let off =
        out.summary.effects_off.iter().find(|e| e.effect == "capillary").expect("capillary listed as off");
    assert!(off.reason.contains("σ = 0"), "reason: {}", off.reason);
    assert!(out.timeseries.iter().all(|r| r.bridge_count == 0 && r.surface_particle_count == 0));
    assert_eq!(out.summary.energy.dissipated_bridge_formation_j, 0.0);
}

#[test]
fn with_surface_tension_bridges_exist_and_the_energy_budget_stays_closed() {
    let scene = scene_from_toml(WET, &[]).unwrap();
    assert!(scene.has(Effect::Capillary), "auto with σ > 0 switches capillary on");
    let (particles, _) = splashlab::sim::packing::pack(&scene).unwrap();
    assert_eq!(effects::hooks_for(&scene, &particles).len(), 1);
    let out = simulate(&scene, &quiet()).unwrap();
    let first = &out.timeseries[0];
    println!(
        "surface {} of {}, bridges {}, capillary energy {:.3e} J, balance error {:.3e}, formation {:.3e} J",
        first.surface_particle_count,
        out.summary.particles,
        first.bridge_count,
        first.capillary_energy_j,
        out.summary.energy.max_balance_error_ratio,
        out.summary.energy.dissipated_bridge_formation_j,
    );
    assert!(first.surface_particle_count > 0 && first.surface_particle_count < out.summary.particles);
    assert!(
        first.bridge_count > first.surface_particle_count,
        "a packed surface has several bridges per particle"
    );
    assert!(first.capillary_energy_j > 0.0);
    assert!((first.hook_energy_j + first.capillary_energy_j).abs() <= 1e-12 * first.capillary_energy_j);
    // The drop hits the wall within the run, so contacts and bridges both work.
    assert!(out.summary.impact_time_s.is_some());
    assert!(
        out.summary.energy.max_balance_error_ratio < 2e-3,
        "energy balance error {:.3e}",
        out.summary.energy.max_balance_error_ratio
    );
}

#[test]
fn a_drop_at_rest_with_bridges_stays_together_and_does_not_drift() {
    let scene = scene_from_toml(
        WET,
        &[
            Override::parse("effects=[\"hertz\", \"lubrication\", \"capillary\"]").unwrap(),
            // Well clear of the wall: the drop floats, nothing outside it acts.
            Override::parse("drop.initial_gap_over_radius=20").unwrap(),
        ],
    )
    .unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let (mut sim, _) = splashlab::sim::run::start(&scene).unwrap();
        sim.particles.velocity_m_s.iter_mut().for_each(|v| *v = nalgebra::Vector3::zeros());
        let n = sim.particles.len();
        let r = scene.particle.radius_m;
        let c0 = sim.particles.centre_of_mass_m();
        // Radius of gyration.
        let extent = |p: &splashlab::sim::particles::Particles| {
            let c = p.centre_of_mass_m();
            (p.position_m.iter().map(|x| (x - c).norm_squared()).sum::<f64>() / p.len() as f64).sqrt()
        };
        let e0 = extent(&sim.particles);
        let bridges0 = sim.hook_columns().iter().find(|c| c.0 == "bridge_count").unwrap().1;
        for _ in 0..1500 {
            sim.step();
        }
        let p = &sim.particles;
        let drift = (p.centre_of_mass_m() - c0).norm();
        let vcom = p.centre_of_mass_velocity_m_s().norm();
        let bridges = sim.hook_columns().iter().find(|c| c.0 == "bridge_count").unwrap().1;
        let x: Vec<[f64; 3]> = p.position_m.iter().map(|v| [v.x, v.y, v.z]).collect();
        let labels = splashlab::sim::ejection::cluster_labels(&x, &p.radius_m, 0.3);
        let in_main = labels.iter().filter(|&&l| l == labels[0]).count();
        println!(
            "{} steps ({:.2e} s): drift {:.2e} r_p, |V_com| {:.2e} m/s, extent {:.4} → {:.4} r_p, bridges {} → {}, main cluster {in_main}/{n}",
            sim.steps, sim.time_s, drift / r, vcom, e0 / r, extent(p) / r, bridges0, bridges
        );
        assert!(drift < 1e-6 * r, "the centre of mass drifted {:.3e} r_p", drift / r);
        assert!(vcom < 1e-7, "the drop started moving: {vcom:.3e} m/s");
        assert_eq!(in_main, n, "a particle left the drop at rest");
        assert!((extent(p) / e0 - 1.0).abs() < 0.03, "the drop changed size: {e0} → {}", extent(p));
        assert!(bridges >= 0.9 * bridges0, "bridges broke in a drop at rest: {bridges0} → {bridges}");
    });
}

#[test]
fn a_bridged_pair_pulled_apart_in_the_integrator_breaks_at_s_c_and_pays_the_bridge_energy() {
    use splashlab::sim::effects::capillary::{BridgeReform, CapillaryHook, CapillaryLaw, CapillarySettings};
    use splashlab::sim::integrate::{Model, Simulation};
    use splashlab::sim::particles::Particles;
    let r = 138e-6;
    let m = splashlab::physics::sphere_mass_kg(r, 3840.0);
    let v = 0.5; // each particle, apart along x: enough to escape the bridge's well
    let mut p = Particles::default();
    p.push(nalgebra::Vector3::new(-r, 0.0, 10.0 * r), nalgebra::Vector3::new(-v, 0.0, 0.0), r, m);
    p.push(nalgebra::Vector3::new(r, 0.0, 10.0 * r), nalgebra::Vector3::new(v, 0.0, 0.0), r, m);
    let law = CapillaryLaw { surface_tension_n_m: 0.072, alpha: 2.9, s_c_over_r: 0.3, c1: 1.05, c2: 2.5 };
    let settings = CapillarySettings { reform: BridgeReform::Never, ..CapillarySettings::default() };
    let hook = CapillaryHook::new(law, settings, &p, 3);
    let dt = 2e-9;
    let model = Model {
        dimensions: 3,
        youngs_modulus_pa: 50e6,
        dry_damping: None,
        lubrication: None,
        gravity_m_s2: None,
        dt_s: dt,
        skin_m: 0.2 * r,
    };
    let ke0 = p.kinetic_energy_j();
    let mut sim = Simulation::new(model, p, vec![Box::new(hook)]);
    let bridges = |sim: &Simulation| sim.hook_columns().iter().find(|c| c.0 == "bridge_count").unwrap().1;
    let gap = |sim: &Simulation| {
        let x = &sim.particles.position_m;
        (x[0] - x[1]).norm() - 2.0 * r
    };
    assert_eq!(bridges(&sim), 1.0, "the touching pair starts bridged");
    let mut last_bridged_gap = 0.0;
    let mut broke_at = None;
    for _ in 0..200_000 {
        sim.step();
        if bridges(&sim) == 1.0 {
            last_bridged_gap = gap(&sim);
        } else {
            broke_at = Some(gap(&sim));
            break;
        }
    }
    let broke_at = broke_at.expect("the bridge must break");
    let sc = 0.3 * r;
    let closing = sim.particles.velocity_m_s[1].x - sim.particles.velocity_m_s[0].x;
    println!(
        "bridged up to s = {:.6} r_p, broken at s = {:.6} r_p (s_c = 0.3 r_p, one step = {:.2e} r_p)",
        last_bridged_gap / r,
        broke_at / r,
        closing * dt / r
    );
    assert!(last_bridged_gap <= sc && broke_at > sc, "broke between {last_bridged_gap} and {broke_at}");
    assert!(broke_at - sc <= 1.01 * closing * dt, "broke late: {} r_p past s_c", (broke_at - sc) / r);
    // After the break the pair keeps the kinetic energy less the bridge's surface energy W(0).
    let w0 = law.bridge_energy_j(0.0, r);
    let ke = sim.particles.kinetic_energy_j();
    println!("KE {ke:.6e} J, expected KE0 − W(0) = {:.6e} J", ke0 - w0);
    assert!(((ke - (ke0 - w0)) / w0).abs() < 1e-3, "energy after the break {ke} vs {}", ke0 - w0);
}
