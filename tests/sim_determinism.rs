//! Same scene and seed on the same thread count: the same bits (and, by construction, the same
//! bits on any thread count: every threaded pair pass adds each particle's sum in the serial
//! order, and every sum is chunked).

use splashlab::config::Override;
use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{simulate, RunOptions};

/// The lubricated 3D drop (150 particles, 1.5 t₀, seed 7) with `sets` applied.
fn scene(sets: &[&str]) -> splashlab::sim::scene::ResolvedScene {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/p2-glycerol-sphere.toml");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let sets: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    scene_from_toml(&text, &sets).unwrap()
}

/// The same drop in water with capillary bridges (and surface detection every 5 steps).
const CAPILLARY: &[&str] = &[
    "liquid.name=water",
    r#"effects=["hertz", "lubrication", "capillary"]"#,
    "capillary.surface_interval_steps=5",
];

fn bits(threads: usize) -> (Vec<u64>, splashlab::sim::Summary) {
    bits_of(&[], threads)
}

fn bits_of(sets: &[&str], threads: usize) -> (Vec<u64>, splashlab::sim::Summary) {
    let scene = scene(sets);
    let out = simulate(&scene, &RunOptions { threads: Some(threads), ..Default::default() }).unwrap();
    let p = &out.particles;
    let mut b = Vec::new();
    for (x, v) in p.position_m.iter().zip(&p.velocity_m_s) {
        b.extend(x.iter().chain(v.iter()).map(|c| c.to_bits()));
    }
    // The energies booked on the way: sums over particles, which the positions need not show.
    let e = &out.summary.energy;
    b.extend([e.dissipated_dashpot_j, e.dissipated_lubrication_j, e.final_kinetic_j].map(f64::to_bits));
    (b, out.summary)
}

#[test]
fn same_seed_same_threads_same_bits_and_across_thread_counts() {
    let (a, sa) = bits(2);
    let (b, _) = bits(2);
    assert_eq!(a, b, "two runs on 2 threads differ");
    let (c, _) = bits(1);
    assert_eq!(a, c, "1 and 2 threads differ");
    assert!(sa.impact_time_s.is_some(), "the drop should reach the wall: {sa:?}");
    // Too stiff for each pair's own backward Euler (the default limit 0.25): the corrected scheme.
    assert!(sa.solver.corrected_steps > 0, "{:?}", sa.solver);
}

/// A drop large enough for the threaded passes on two threads (lubricated drops from 1,024
/// particles, on a machine with two cores or more): the blocks and their crossing pairs, and
/// the sums over particles cut one part per thread (the booked energies), give the serial bits,
/// with the corrected drag's fixed-point steps and with each pair's drag alone.
/// (Solved steps run threaded only from 12,000 pairs: the next test.)
#[test]
fn a_threaded_drop_gives_the_serial_bits() {
    let per_pair: &[&str] = &["numerics.explicit_drag_limit=1", "numerics.corrected_drag_limit=0"];
    for numerics in [&[][..], per_pair] {
        let sets = [&["drop.particle_count=1200", "run.duration_t0=0.6"][..], numerics].concat();
        let (a, sa) = bits_of(&sets, 2);
        let (b, _) = bits_of(&sets, 1);
        assert!(a == b, "1 and 2 threads differ ({numerics:?})");
        assert!(sa.particles >= 1024 && sa.impact_time_s.is_some(), "{sa:?}");
        let s = &sa.solver;
        if numerics.is_empty() {
            assert!(s.corrected_steps > 0, "the corrected drag: {s:?}");
        } else {
            assert!(
                s.explicit_steps > s.corrected_steps && s.corrected_steps == 0,
                "each pair's drag: {s:?}"
            );
        }
    }
}

/// A drop whose list holds more than the 12,000 pairs from which solved steps run threaded (2,300
/// particles hold about 13,000), solved every step: the solve's blocks (`solve_blocks.rs`) give
/// the serial bits. (The unit test `serial_and_parallel_passes_give_the_same_bits` forces every
/// threaded pass on a small drop.)
#[test]
fn a_threaded_solve_gives_the_serial_bits() {
    let sets = [
        "drop.particle_count=2300",
        "run.duration_t0=0.3",
        "numerics.explicit_drag_limit=0",
        "numerics.corrected_drag_limit=0",
    ];
    let (a, sa) = bits_of(&sets, 2);
    let (b, _) = bits_of(&sets, 1);
    assert!(a == b, "1 and 2 threads differ with the drag solved");
    assert!(
        sa.impact_time_s.is_some() && sa.solver.iterations > 0 && sa.solver.explicit_steps == 0,
        "{sa:?}"
    );
}

/// The scene with `numerics` settings: two runs on 2 threads and one on 1 give the same bits.
fn same_bits_with(numerics: &[&str]) -> splashlab::sim::Summary {
    let (a, sa) = bits_of(numerics, 2);
    let (b, _) = bits_of(numerics, 2);
    let (c, _) = bits_of(numerics, 1);
    assert!(a == b && a == c, "runs differ ({numerics:?})");
    sa
}

/// The same with the drag solved on every step.
#[test]
fn solved_drag_gives_the_same_bits_on_every_run() {
    let s = same_bits_with(&["numerics.explicit_drag_limit=0", "numerics.corrected_drag_limit=0"]);
    assert!(s.solver.solves > 0 && s.solver.explicit_steps == 0, "{:?}", s.solver);
}

/// The same with each pair's explicit backward Euler to a load of 1 (the corrected scheme then off).
#[test]
fn explicit_drag_gives_the_same_bits_on_every_run() {
    let s = same_bits_with(&["numerics.explicit_drag_limit=1"]);
    assert!(s.solver.explicit_steps > 0 && s.solver.corrected_steps == 0, "{:?}", s.solver);
}

#[test]
fn capillary_runs_are_the_same_bits_on_one_and_two_threads() {
    let (a, sa) = bits_of(CAPILLARY, 2);
    let (b, _) = bits_of(CAPILLARY, 1);
    assert_eq!(a, b, "1 and 2 threads differ with capillary bridges");
    assert!(sa.effects.contains(&"capillary".to_string()));
}

#[test]
fn another_seed_gives_another_packing() {
    let s1 = scene(&[]);
    let s2 = scene(&["run.seed=8"]);
    let (p1, _) = splashlab::sim::packing::pack(&s1).unwrap();
    let (p2, _) = splashlab::sim::packing::pack(&s2).unwrap();
    assert_ne!(p1.position_m, p2.position_m);
}
