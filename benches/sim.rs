//! Simulator throughput in particle-steps per second (criterion's "elements/s"): the dry and wet
//! 3D scenes on 1 and 2 threads, and the dry drop from 300 to 30,000 particles. Each simulation
//! is stepped 400 steps past t = 0 first, so the drop is on the wall and its contact network (and
//! lubrication) is active. Reference: LAMMPS granular runs a ~3,000-particle dry Hertz drop at
//! ~1e7 particle-steps/s on one core. Also printed: dt of the wet scene at μ from 0.01 to 10 Pa·s
//! (it must not shrink with μ).
//!
//! Also the cost of the capillary bridges: the same drop with and without them.
//!
//! `cargo bench --bench sim -- --quick` for a short run (`-- --quick capillary` for the last).
//!
//! Last measured (2026-12-13, 2-core Xeon VM shared with other sessions, load average 0.9–3;
//! figures move by ±30 % between identical runs, so compare only runs back to back). Packed
//! per-pair contact data, contact-only rows, the branch-free neighbour build and the fused
//! solver passes (same bits), before → after, one `--quick` run each, base and new alternated:
//! - full run at 07:48–07:51, load 2.9 → 1.2: dry-3d (2,873 particles) 1 thread 7.34e6 →
//!   13.5e6 (1.83×), 2 threads 9.53e6 → 10.2e6; wet-3d 1 thread 1.83e6 → 3.01e6 (1.65×),
//!   2 threads 1.99e6 → 1.92e6; dry drop of 300 / 3,000 / 30,000 on 1 thread 30.4e6 / 7.51e6 /
//!   7.46e6 → 21.9e6 / 8.78e6 / 7.38e6 (a rerun gave 22.6e6 / 12.7e6 / 7.24e6 new against
//!   25.1e6 / 6.62e6 / 5.13e6 base: the small and large sizes are within the noise);
//! - `-- --quick scene/` twice more, load about 1: dry-3d 1 thread 6.94e6 → 10.0e6 and
//!   8.50e6 → 13.5e6 (1.45×, 1.58×); wet-3d 1 thread 1.77e6 → 2.00e6 and 2.61e6 → 3.37e6
//!   (1.12×, 1.29×).
//!
//! Wet per step costs 4–5× dry on 1 thread (the target is < 2×): the implicit solve (its pair
//! set-up and about 2.7 applications of A per step) is three quarters of a wet step.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use splashlab::config::Override;
use splashlab::materials::Materials;
use splashlab::sim::integrate::Simulation;
use splashlab::sim::scene::{load_scene, scene_from_toml};
use std::path::PathBuf;
use std::time::Duration;

const STEPS_PER_ITER: u64 = 10;

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(name)
}

fn prepared(name: &str, count: Option<usize>, threads: usize) -> (Simulation, rayon::ThreadPool) {
    let mut text = std::fs::read_to_string(scene_path(name)).unwrap();
    if let Some(n) = count {
        text = text.replace("diameter_m = 4.7e-3", &format!("particle_count = {n}"));
    }
    let scene = scene_from_toml(&text, &[]).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut sim = pool.install(|| splashlab::sim::run::start(&scene).unwrap().0);
    pool.install(|| {
        for _ in 0..400 {
            sim.step();
        }
    });
    (sim, pool)
}

fn bench_scenes(c: &mut Criterion) {
    let mut g = c.benchmark_group("scene");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for name in ["dry-3d.toml", "wet-3d.toml"] {
        for threads in [1, 2] {
            let (mut sim, pool) = prepared(name, None, threads);
            g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
            g.bench_function(BenchmarkId::new(name.trim_end_matches(".toml"), format!("{threads}t")), |b| {
                b.iter(|| {
                    pool.install(|| {
                        for _ in 0..STEPS_PER_ITER {
                            sim.step();
                        }
                    })
                })
            });
        }
    }
    g.finish();
}

fn bench_sizes(c: &mut Criterion) {
    let mut g = c.benchmark_group("dry-3d-size");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for n in [300usize, 3_000, 30_000] {
        let (mut sim, pool) = prepared("dry-3d.toml", Some(n), 1);
        g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                pool.install(|| {
                    for _ in 0..STEPS_PER_ITER {
                        sim.step();
                    }
                })
            })
        });
    }
    g.finish();
}

/// The same 1,000-particle drop of P2 in water with and without capillary bridges (surface
/// detection at the scene's default interval, 50 steps), 1 thread: the cost of the effect.
fn bench_capillary(c: &mut Criterion) {
    let mut g = c.benchmark_group("capillary-cost");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for (name, effects) in [
        ("without-bridges", r#"["hertz", "lubrication", "gravity"]"#),
        ("with-bridges", r#"["hertz", "lubrication", "gravity", "capillary"]"#),
    ] {
        let text = format!(
            "dimensions = 3\neffects = {effects}\n[particle]\nname = \"P2\"\n[liquid]\nname = \"water\"\n\
             [drop]\nshape = \"sphere\"\nparticle_count = 1000\nspeed_m_s = 1.0\n"
        );
        let scene = scene_from_toml(&text, &[]).unwrap();
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut sim = pool.install(|| splashlab::sim::run::start(&scene).unwrap().0);
        pool.install(|| {
            for _ in 0..400 {
                sim.step();
            }
        });
        g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
        g.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| {
                    for _ in 0..STEPS_PER_ITER {
                        sim.step();
                    }
                })
            })
        });
    }
    g.finish();
}

fn print_wet_dt() {
    for mu in [0.01, 0.1, 1.0, 10.0] {
        let ov = [Override::parse(&format!("liquid.viscosity_pa_s={mu}")).unwrap()];
        let scene = load_scene(&scene_path("wet-3d.toml"), &ov, &Materials::builtin()).unwrap();
        eprintln!(
            "wet-3d at μ = {mu:>5} Pa·s: dt = {:.4e} s, limited by {}",
            scene.dt_s, scene.limiting_effect
        );
    }
}

fn all(c: &mut Criterion) {
    print_wet_dt();
    bench_scenes(c);
    bench_sizes(c);
    bench_capillary(c);
}

criterion_group!(benches, all);
criterion_main!(benches);
