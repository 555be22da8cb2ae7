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
//! Figures (2026-12-18; `-- --quick nomatch`, 7
//! rounds taking turns; rates fastest / median, ratios the median of the rounds' and their range):
//! - dry-3d (2,873 particles) 1 thread 2.87e7 / 2.17e7 particle-steps/s;
//! - wet-3d per step against dry's: the default (corrected) drag 3.25× (2.74–4.06), the drag
//!   solved 3.71× (3.27–4.46), each pair's drag alone 2.10× (1.85–2.71) (the simulator's aim: under
//!   2×); by round the default's ratio rose from 2.87× (0.7 t₀) to 4.25× (3.3 t₀) as the dry
//!   drop splashed (a scratch print of one run, the next after these);
//! - 2 threads (on the simulator's team, `sim::team`): dry 3.29e7 / 2.42e7, wet 1.18e7 /
//!   1.13e7, 2.14× (2.07–2.83) dry's step; solved 9.86e6 / 9.05e6.
//!
//! Where a wet step goes, what each session tried to make it cheaper and what that measured:
//! `docs/performance-log.md`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use splashlab::config::Override;
use splashlab::materials::Materials;
use splashlab::sim::integrate::Simulation;
use splashlab::sim::scene::{load_scene, scene_from_toml};
use splashlab::sim::team;
use std::path::PathBuf;
use std::time::Duration;

const STEPS_PER_ITER: u64 = 10;

fn scene_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(name)
}

/// The scene packed and stepped 400 steps, to be stepped further inside [`on_two_threads`]: on
/// its team of two when `threads` is 2 (the threaded passes forced, even below the size where
/// a run would choose them), serially when it is 1.
fn prepared(name: &str, count: Option<usize>, threads: usize) -> Simulation {
    prepared_with(name, count, threads, &[])
}

/// `prepared` with `--set`-style overrides of the scene.
fn prepared_with(name: &str, count: Option<usize>, threads: usize, overrides: &[&str]) -> Simulation {
    let mut text = std::fs::read_to_string(scene_path(name)).unwrap();
    if let Some(n) = count {
        text = text.replace("diameter_m = 4.7e-3", &format!("particle_count = {n}"));
    }
    let overrides: Vec<Override> = overrides.iter().map(|o| Override::parse(o).unwrap()).collect();
    let scene = scene_from_toml(&text, &overrides).unwrap();
    let mut sim = splashlab::sim::run::start(&scene).unwrap().0;
    sim.force_parallel(Some(threads > 1));
    for _ in 0..400 {
        sim.step();
    }
    sim
}

/// Run `f` with a team of two simulator threads installed (`sim::team`), as `simulate --threads
/// 2` runs its loop; the simulations forced serial ignore it.
fn on_two_threads<R>(f: impl FnOnce() -> R) -> R {
    let (r, note) = team::install(2, f);
    if let Some(note) = note {
        eprintln!("warning: {note}");
    }
    r
}

fn bench_scenes(c: &mut Criterion) {
    let mut g = c.benchmark_group("scene");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for name in ["dry-3d.toml", "wet-3d.toml"] {
        for threads in [1, 2] {
            on_two_threads(|| {
                let mut sim = prepared(name, None, threads);
                g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
                let id = BenchmarkId::new(name.trim_end_matches(".toml"), format!("{threads}t"));
                g.bench_function(id, |b| {
                    b.iter(|| {
                        for _ in 0..STEPS_PER_ITER {
                            sim.step();
                        }
                    })
                });
            });
        }
    }
    g.finish();
}

fn bench_sizes(c: &mut Criterion) {
    let mut g = c.benchmark_group("dry-3d-size");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    for n in [300usize, 3_000, 30_000] {
        let mut sim = prepared("dry-3d.toml", Some(n), 1);
        g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                for _ in 0..STEPS_PER_ITER {
                    sim.step();
                }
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
             [drop]\nshape = \"sphere\"\nparticle_count = 1000\nimpact_speed_m_s = 1.0\n"
        );
        let scene = scene_from_toml(&text, &[]).unwrap();
        let mut sim = splashlab::sim::run::start(&scene).unwrap().0;
        for _ in 0..400 {
            sim.step();
        }
        g.throughput(Throughput::Elements(sim.particles.len() as u64 * STEPS_PER_ITER));
        g.bench_function(name, |b| {
            b.iter(|| {
                for _ in 0..STEPS_PER_ITER {
                    sim.step();
                }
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

/// Wet against dry per step, measured in one run: the configurations take turns, `RATIO_ROUNDS`
/// rounds of `RATIO_STEPS` steps each, and the table gives each one's fastest and median round
/// and the cost of its step over dry's on as many threads, round by round (dry's rate over its
/// own in the same round): the median of those ratios and their range. Taking turns is what
/// makes the ratio mean something on a shared machine: criterion measures one configuration
/// after another, and a shared machine's speed can drift by 2× within minutes (the same drift hits
/// every configuration of a round). Round by round, because each round goes on from the last:
/// the rounds cover 0.7 to 3.3 t₀, over which the dry drop splashes and loses more than half its
/// contacts while the wet one keeps them, so dry's fastest round is its last, and dividing the
/// fastest rounds would compare the dry drop at 3.3 t₀ with the wet one at another time.
fn print_wet_over_dry() {
    const RATIO_ROUNDS: usize = 7;
    const RATIO_STEPS: u64 = 200;
    // wet-3d's default drag is the corrected scheme (its load ~0.9); the solve and each pair's
    // explicit drag alone for comparison.
    let configs: [(&str, &str, usize, &[&str]); 7] = [
        ("dry-3d", "dry-3d.toml", 1, &[]),
        ("wet-3d", "wet-3d.toml", 1, &[]),
        ("wet-3d solved", "wet-3d.toml", 1, &["numerics.corrected_drag_limit=0"]),
        (
            "wet-3d per-pair drag",
            "wet-3d.toml",
            1,
            &["numerics.explicit_drag_limit=1", "numerics.corrected_drag_limit=0"],
        ),
        ("dry-3d", "dry-3d.toml", 2, &[]),
        ("wet-3d", "wet-3d.toml", 2, &[]),
        ("wet-3d solved", "wet-3d.toml", 2, &["numerics.corrected_drag_limit=0"]),
    ];
    let mut rates = vec![Vec::new(); configs.len()];
    on_two_threads(|| {
        let mut runs: Vec<_> = configs
            .iter()
            .map(|&(_, file, threads, overrides)| prepared_with(file, None, threads, overrides))
            .collect();
        for _ in 0..RATIO_ROUNDS {
            for (sim, rate) in runs.iter_mut().zip(rates.iter_mut()) {
                let t = std::time::Instant::now();
                for _ in 0..RATIO_STEPS {
                    sim.step();
                }
                rate.push((sim.particles.len() as u64 * RATIO_STEPS) as f64 / t.elapsed().as_secs_f64());
            }
        }
    });
    let sorted = |r: &[f64]| {
        let mut r = r.to_vec();
        r.sort_by(f64::total_cmp);
        r
    };
    eprintln!("\nparticle-steps/s, {RATIO_ROUNDS} alternating rounds of {RATIO_STEPS} steps (after 400):");
    eprintln!(
        "{:<22} {:>7} {:>12} {:>12} {:>28} {:>12}",
        "scene", "threads", "fastest", "median", "step cost/dry by round, median", "range"
    );
    for (k, &(label, _, threads, _)) in configs.iter().enumerate() {
        let r = sorted(&rates[k]);
        let dry = configs.iter().position(|c| c.0 == "dry-3d" && c.2 == threads).unwrap();
        let ratios: Vec<f64> = rates[dry].iter().zip(&rates[k]).map(|(d, w)| d / w).collect();
        let q = sorted(&ratios);
        eprintln!(
            "{label:<22} {threads:>7} {:>12.3e} {:>12.3e} {:>30.2} {:>6.2}–{:.2}",
            r[r.len() - 1],
            r[r.len() / 2],
            q[q.len() / 2],
            q[0],
            q[q.len() - 1]
        );
    }
}

fn all(c: &mut Criterion) {
    print_wet_dt();
    print_wet_over_dry();
    bench_scenes(c);
    bench_sizes(c);
    bench_capillary(c);
}

criterion_group!(benches, all);
criterion_main!(benches);
