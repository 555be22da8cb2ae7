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
//! Last measured (2026-12-13, session 4, 2-core Xeon VM, nothing else running, load average
//! 0.9; figures move by ±20 % between identical runs, so compare only runs back to back), at
//! 6d13040 (the lubrication solve before the kick, fused set-up, reused preconditioner; exact
//! dashpot booking, half-stencil neighbour build), `-- --quick` three times:
//! - dry-3d (2,873 particles) 1 thread 10.2e6, 10.4e6, 12.1e6; 2 threads 10.4e6, 8.8e6;
//! - wet-3d 1 thread 3.91e6, 2.90e6, 3.12e6; 2 threads 2.54e6, 2.61e6;
//! - dry drop of 300 / 3,000 / 30,000 particles on 1 thread: 26.3e6 / 13.2e6 / 9.09e6;
//! - capillary cost (1,000 particles, 1 thread): 5.41e6 without bridges, 3.84e6 with.
//!
//! Session 5, with the drag explicit at `wet-3d`'s load (`explicit_drag_limit` 1, fcc5d8b;
//! the default became 0.25 after `reports/tradeoff` showed it 23× less accurate there, so
//! `wet-3d` solves again), one `-- --quick` run: dry-3d
//! 1 thread 10.5e6, 2 threads 9.5e6; wet-3d 1 thread 4.41e6, 2 threads 5.58e6; sizes 300 /
//! 3,000 / 30,000: 25.5e6 / 9.28e6 / 7.26e6; capillary 4.31e6 / 2.99e6. Criterion's quick runs
//! moved by up to 2× between identical runs on this VM that day (dry 8.6e6 and 18.9e6), so
//! the wet/dry ratio comes from `simulate --set run.duration_t0=6 --threads 1`, fastest of
//! five alternations: dry 0.778 s, wet 1.298 s (1.67×); again later: 0.938 s, 1.916 s (2.04×),
//! with the solve forced (`numerics.explicit_drag_limit=0`) 3.13 s (3.3×).
//!
//! Session 6 (f5bd1e2, the table `print_wet_over_dry` prints first, 7 rounds taking turns):
//! dry-3d 1 thread 1.06e7 fastest / 8.6e6 median; wet-3d solved 3.60× / 3.39× dry's step;
//! wet-3d explicit (`explicit_drag_limit=1`) 2.24× / 1.90×; 2 threads dry 9.5e6 / 8.6e6, wet
//! 4.3× / 4.2× (the threaded passes forced). Where the solved wet step goes (instrumented,
//! 6 t₀, 1 thread, 2.06 s of lubrication in a 2.94 s loop): the pair pass 1.09 s (finding the
//! pairs within reach and their weights 0.54 s, packing them with the preconditioner and A x₀
//! 0.54 s), the preconditioner and first residual 0.13 s, 1.54 CG iterations a step 0.60 s,
//! the passes over particles the rest. Tried and measured, same bits, no gain: the weights in
//! one vectorised loop over a whole pass's pairs (arrays side by side); the pair constants
//! from the radii instead of a 48-byte record; the particles sorted along a Morton curve; the
//! skin from 0.22 to 0.5 r_p. The one gain: the solve's row buffer resized only upward (6 %).
//!
//! Session 7 (the corrected drag: each pair's explicit drag as a predictor, then one
//! fixed-point step of the coupled backward Euler; the default up to a load of 2), one
//! `-- --quick nomatch` run (the tables only), 7 rounds taking turns: dry-3d 1 thread 1.10e7
//! fastest / 8.7e6 median; wet-3d (corrected) 3.45× / 2.80× dry's step; solved
//! (`corrected_drag_limit=0`) 4.11× / 3.59×; each pair's drag alone 2.21× / 2.03×; 2 threads
//! wet 3.11× / 3.18×. `simulate wet-3d --set run.duration_t0=6 --threads 1`, three
//! alternations: corrected 2.88–2.96 s, solved 3.39–3.43 s (0.85×). Where the corrected step
//! goes (`perf`, 6 t₀): the explicit pass (`explicit_drag::serial`) about 1.7 s of a 3.0 s loop,
//! latency-bound on its square root and two divisions per pair within reach; the correction's
//! pass over the kept pairs and the passes over particles about 0.3 s. Tried, no gain: both
//! weights from one division (three more multiplications; within noise). Build flags, same
//! bits: `-C target-cpu=native` dry 0.68–0.85 s against 0.73–0.84 s, wet within noise; fat LTO
//! with one codegen unit the same: neither kept.
//!
//! Session 8 (the neighbour grid: its cell table up to 64 entries a particle, kept across
//! builds; clusters for the splash rule on the same grid; the first half kick fused with the
//! drift; same bits throughout), one `-- --quick nomatch` run: dry-3d 1 thread 1.17e7 fastest /
//! 9.2e6 median; wet-3d (corrected) 3.00× / 2.98× dry's step; solved 3.38× / 3.70×; each pair's
//! drag alone 2.21× / 2.32×; 2 threads dry 1.00e7 / 8.2e6, wet 3.03× / 3.35×. These rounds step
//! the drop just after impact; the gain is in the splash, when the drop has flown apart: the
//! whole 40 t₀ `simulate data/scenes/dry-3d.toml --set run.snapshot_interval_t0=0 --threads 1`,
//! three alternations, 1.05–1.07e7 → 1.35–1.37e7 particle-steps/s (Neighbours 2.20–2.25 s →
//! 1.36–1.37 s: with the cell table limited to 8 entries a particle, the spread drop's builds
//! binary-searched every cell; Output 0.48 s → 0.26 s; Forces 2.14–2.25 s unchanged). On the
//! whole 40 t₀ `wet-3d` run, two alternations, 3.08–3.20e6 → 3.19–3.22e6: there the explicit
//! pass is 14.5 s of a 19.5 s loop, and wet costs 4.3× dry per step over the whole run (the
//! spread drop keeps its lubricated pairs; the splashed dry one loses its contacts).
//! Tried, measured, not kept: the dry contact pass in 8-lane batches (AVX-512 by runtime
//! detection; same bits, but the lanes' loads and the in-order sums cost more than the
//! branches saved: forces 0.86 s flat over structure-of-arrays pairs, 1.31–1.40 s per row,
//! against 0.61–0.67 s pair by pair on 6 t₀; branch `prototype/contact-lanes`); rebuilding when
//! the two largest displacements sum to the skin instead of one exceeding half of it (1,240
//! builds against 1,244: most of the splashed drop moves fast, not a few particles); the build's
//! count kept in a register and its forward runs found once per cell (no change).
//!
//! Session 9 (the serial wall-and-gravity passes inlined, dry and wet; the per-step momentum and
//! finiteness check in one pass; same bits throughout), one `-- --quick nomatch` run: dry-3d
//! 1 thread 1.51e7 fastest / 1.20e7 median; wet-3d (corrected) 2.49× / 2.61× dry's step; solved
//! 3.08× / 4.38×; each pair's drag alone 1.55× / 1.77×; 2 threads dry 1.49e7 / 1.13e7, wet
//! 2.78× / 2.37×. The VM ran faster that day than in session 8 (the same binary's whole dry run:
//! 1.5–2.4e7 against 1.35e7), so compare the ratios. LAMMPS itself is measured beside the dry
//! drop by `benches/lammps.rs`: 1.65–2.12× (three runs of 3 rounds). Where the wet step goes: its
//! drags loop alone (each lubricated pair's square root and two divisions) is about 30 % of the
//! 6 t₀ loop (run twice per pass, the loop took 0.49–0.54 s longer out of 1.65–1.79 s), so a
//! drag three times cheaper would take about a fifth off the wet step: from 2.5–2.6× dry to
//! about 2.0–2.1× (estimated from those figures, not measured; session 10 below measured the
//! arithmetic alone at 6–14 %, which that estimate overstated). Tried, not kept: the dry contact
//! pass without a branch (every pair of the contact rows through the square roots and the
//! division, the force masked to zero when apart; same bits, Forces 2.12–2.24 s against
//! 1.30–1.33 s over 40 t₀: 60 % of those pairs are apart); the list build's candidate count and
//! slots in locals (same bits, Neighbours/Forces 0.76–0.80 against 0.79–0.82: within noise); a
//! second Verlet level inside the contact rows for the serial pass (the pairs within a quarter
//! of the skin, filtered again whenever a particle had moved half of that: same bits, but the
//! filter ran every 4.5 steps and kept 70 % of the dense drop's pairs, whose gaps sit close to
//! contact; Forces/Neighbours 1.36–1.42 against 1.21–1.29).
//!
//! Session 10 (nothing kept on main; the VM ran about 1.7× slower than in session 9's best
//! hour), one `-- --quick nomatch` run: dry-3d 1 thread 1.32e7 fastest / 1.06e7 median; wet-3d
//! (corrected) 2.29× / 3.14× dry's step; solved 3.13× / 4.19×; each pair's drag alone 1.54× /
//! 2.09×; 2 threads dry 1.16e7 / 9.5e6, wet 2.76× / 3.08×. The whole 40 t₀ runs
//! (`simulate ... --set run.snapshot_interval_t0=0 --threads 1`): dry-3d 2.33e7 particle-steps/s
//! (2.70 s), wet-3d 4.41e6 (14.22 s, Forces 10.33 s), so 5.3× over the whole run. Session 9's
//! estimate above overstated what a cheaper drag would give: its "drags loop run twice" repeated
//! the loads too. With only the drag's arithmetic run twice (a second `corrected_drag` on the
//! same loaded values, kept by `black_box`), the 6 t₀ wet loop took 0.19–0.40 s longer out of
//! 2.79–3.10 s (three alternations): the square roots and divisions are 6–14 % of the wet
//! step, so even free arithmetic would leave wet at about 2.2× dry. The rest is data moved per
//! pair (the list walk, the scatters to i and j, the kept pairs). Tried, not kept (same bits,
//! `cmp` of the 6 t₀ timeseries.csv): the corrected drag over blocks of 128 pairs side by side,
//! four pairs per instruction by AVX2 detected at run time (branch `prototype/drag-lanes`).
//! Forces over 6 t₀ went from 1.89–2.24 s to 3.02–3.25 s; the rows in blocks with the same
//! pair-by-pair drag took 2.77 s, so the block structure lost about 0.5 s and the lanes'
//! stores and loads another 0.25 s more than the vector arithmetic saved. Also: skipping the
//! dashpot's work term in the kick for particles with no dashpot force (a branch; same bits)
//! raised Integration/Forces on the whole dry run from 0.39–0.42 to 0.47–0.49.
//!
//! Session 11 (nothing kept on main; the VM's speed doubled and halved again within the hour),
//! two `-- --quick nomatch` runs: dry-3d 1 thread 1.10e7 / 9.3e6 and, an hour later, 2.18e7 /
//! 1.67e7 (fastest / median); wet-3d (corrected) 3.15× / 3.01× and 3.18× / 2.60× dry's step;
//! solved 4.28× / 3.83× and 4.37× / 3.60×; each pair's drag alone 2.28× / 2.23× and 2.46× /
//! 1.92×. Where the wet step goes, each pass timed alone on a frozen state (both drops stepped
//! 800 steps, 1.5 t₀ after impact, then each pass called 400 times in turn, 9 rounds, 1 thread;
//! `cargo run --release --example probe` on branch `probe/frozen`), medians of two runs:
//! - dry-3d's contact pass 252–257 µs (4,364 touching pairs);
//! - wet-3d's force pass 708–715 µs: without the drags (the list walk, 4,927 touching pairs'
//!   contacts, the wall) 321 µs, so the ~14,000 lubricated pairs' drags are ~390 µs; with each
//!   pair's drag alone (no pairs kept) 609–617 µs;
//! - wet-3d's correction (the second pass over the kept pairs) 146 µs.
//!
//! So the lubrication alone costs ~530 µs a step, twice dry's whole contact pass, and the wet
//! list walk without it already costs 1.25× that pass (16,000 pairs walked against 11,000). For
//! wet under 2× dry (a dry step ~280 µs), the lubrication would have to fit in ~210 µs, 2.5×
//! less: ~8 ns for both passes of a lubricated pair, where its square root and two divisions
//! alone take 6–12 ns (multiplications in their place took 80–160 µs off the frozen pass).
//! Counted in square roots and divisions (which share one unit), a dry step takes four per
//! touching pair (the distance, 1/distance, √δ for the spring and √√δ for the dashpot:
//! ~17,500), a wet one three per touching pair and three per lubricated pair (~57,000): 3.2×. Tried, not kept: both weights from one
//! division (three more multiplications, the bits change): the frozen force pass 342–351 µs
//! against 330–333 µs (fastest; a fast hour); four running sums in the dry kick's work instead
//! of one (only the dissipated energy's last digit changes): the kick's share of the dry
//! samples 10.4 % against 11.2 %, against the force pass's 23.8 % and 25.0 % (no gain). A larger
//! skin (0.35 r_p instead of 0.2) speeds both codes of `benches/lammps.rs` alike (splashlab over
//! LAMMPS `granular` 2.10× / 1.91× against 1.87× / 2.08× at 0.2, one run each) and is not
//! bit-neutral on the splash: the list's pair order follows its builds.
//!
//! Later in session 11 a solved step takes the drag after the first half kick (a kick, a clone
//! of the velocities and a drift with the energy booking in place of the fused kick and drift;
//! `Simulation::kick_drag_drift`), one run: dry-3d 1 thread 1.65e7 / 1.17e7; wet-3d corrected
//! 3.75× / 2.91×, solved 5.17× / 4.03× (1.38× the corrected step, 1.27–1.36× earlier that day),
//! each pair's drag alone 2.63× / 2.13×; 2 threads wet 3.16× / 2.93×. The solve is now 16× more
//! accurate than the corrected scheme on `reports/tradeoff`'s drop (1.7e-8 m against 2.7e-7),
//! so the ratio the aim names is, at equal accuracy, the solve's.
//!
//! Session 12: both explicit schemes take the drag after the half kick, the corrected one with
//! two fixed-point steps (32× closer on `reports/tradeoff`'s drop, 8.6e-9 m against 2.7e-7).
//! `-- --quick nomatch`, fastest / median of 7 rounds, one run each:
//! - the drag taken afresh from weights the force pass kept (a predictor pass and two
//!   fixed-point steps, not kept): dry-3d 1 thread 1.51e7 / 1.08e7; wet-3d corrected 3.90× /
//!   3.89×, solved 4.16× / 4.18×, each pair's drag alone 3.02× / 3.07×; 2 threads 4.55× / 4.33×;
//! - the force pass's drag at the predicted kick (kept): dry-3d 1 thread 1.24e7 / 1.01e7; wet-3d
//!   corrected 3.72× / 3.62×, solved 3.64× / 3.91×, each pair's drag alone 2.78× / 2.31×;
//!   2 threads 5.09× / 3.63×.
//!
//! Before that: wet per step cost 2.6–3.9× dry on 1 thread (the target is < 2×; it was 4–5×): the implicit
//! solve is still about two thirds of a wet step (its pair pass: a square root, a division and
//! the preconditioner and drag sums per lubricated pair; then about 1.5 applications of A).
//! Against the previous build with `simulate ... --set run.duration_t0=6 --threads 1`, three
//! alternations: dry-3d 0.96–1.20e7 → 1.09–1.33e7, wet-3d 2.5–2.9e6 → 3.3–4.2e6.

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
    prepared_with(name, count, threads, &[])
}

/// `prepared` with `--set`-style overrides of the scene.
fn prepared_with(
    name: &str,
    count: Option<usize>,
    threads: usize,
    overrides: &[&str],
) -> (Simulation, rayon::ThreadPool) {
    let mut text = std::fs::read_to_string(scene_path(name)).unwrap();
    if let Some(n) = count {
        text = text.replace("diameter_m = 4.7e-3", &format!("particle_count = {n}"));
    }
    let overrides: Vec<Override> = overrides.iter().map(|o| Override::parse(o).unwrap()).collect();
    let scene = scene_from_toml(&text, &overrides).unwrap();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut sim = pool.install(|| splashlab::sim::run::start(&scene).unwrap().0);
    // On several threads, the threaded passes even below the size where a run would choose them.
    if threads > 1 {
        sim.force_parallel(Some(true));
    }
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

/// Wet against dry per step, measured in one run: the configurations take turns, `RATIO_ROUNDS`
/// rounds of `RATIO_STEPS` steps each, and the table gives each one's fastest and median round
/// and the cost of its step over dry's on as many threads (dry's rate over its own). Taking
/// turns is what makes the ratio mean something on a shared machine: criterion measures one
/// configuration after another, and this VM's speed drifts by up to 2× within minutes (the same
/// drift hits every configuration of a round).
fn print_wet_over_dry() {
    const RATIO_ROUNDS: usize = 7;
    const RATIO_STEPS: u64 = 200;
    // wet-3d's default drag is the corrected scheme (its load ~0.9); the solve and each pair's
    // explicit drag alone for comparison.
    let configs: [(&str, &str, usize, &[&str]); 6] = [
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
    ];
    let mut runs: Vec<_> = configs
        .iter()
        .map(|&(_, file, threads, overrides)| prepared_with(file, None, threads, overrides))
        .collect();
    let mut rates = vec![Vec::new(); configs.len()];
    for _ in 0..RATIO_ROUNDS {
        for ((sim, pool), rate) in runs.iter_mut().zip(rates.iter_mut()) {
            let t = std::time::Instant::now();
            pool.install(|| {
                for _ in 0..RATIO_STEPS {
                    sim.step();
                }
            });
            rate.push((sim.particles.len() as u64 * RATIO_STEPS) as f64 / t.elapsed().as_secs_f64());
        }
    }
    let summary = |r: &Vec<f64>| {
        let mut r = r.clone();
        r.sort_by(f64::total_cmp);
        (r[r.len() - 1], r[r.len() / 2])
    };
    eprintln!("\nparticle-steps/s, {RATIO_ROUNDS} alternating rounds of {RATIO_STEPS} steps (after 400):");
    eprintln!(
        "{:<22} {:>7} {:>12} {:>12} {:>20} {:>19}",
        "scene", "threads", "fastest", "median", "step cost/dry, fastest", "step cost/dry, median"
    );
    for (k, &(label, _, threads, _)) in configs.iter().enumerate() {
        let (best, median) = summary(&rates[k]);
        let dry = configs.iter().position(|c| c.0 == "dry-3d" && c.2 == threads).unwrap();
        let (dry_best, dry_median) = summary(&rates[dry]);
        eprintln!(
            "{label:<22} {threads:>7} {best:>12.3e} {median:>12.3e} {:>22.2} {:>21.2}",
            dry_best / best,
            dry_median / median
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
