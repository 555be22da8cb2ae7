//! The cost of packing a drop against its size, and the packings' statistics.
//!
//! Packs `dry-3d`'s 4.7 mm P2 sphere scaled to several diameters (about 2,900 to 97,000
//! particles) on one thread, several seeds each, the sizes taking turns within each seed, and
//! prints per size: particles, relaxation sweeps, the least wall time, the cost per particle and
//! its ratio to the smallest drop's (the aim: within 1.5× up to 100,000 particles), and the
//! statistics a packing must keep: φ, the mean contact number of interior particles (gaps within
//! 1 % r_p, more than 3 d from the surface) and the radial profile (the local packing fraction in
//! four shells of equal width out to the drop's radius), each as the mean and range over seeds.
//!
//! `cargo bench --bench packing` (all sizes, 3 seeds); `-- --diameters-m 4.7e-3,7e-3 --seeds 5`
//! picks sizes and seeds; `-- --threads 2` packs on two threads.

use splashlab::config::Override;
use splashlab::sim::neighbours::Grid;
use splashlab::sim::packing;
use splashlab::sim::scene::scene_from_toml;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Instant;

/// One packing's figures.
struct Packed {
    particles: usize,
    sweeps: usize,
    wall_s: f64,
    packing_fraction: f64,
    contact_number: f64,
    shells: [f64; 4],
}

fn pack(diameter_m: f64, seed: u64) -> Packed {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dry-3d.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let overrides = [format!("drop.diameter_m={diameter_m}"), format!("run.seed={seed}")];
    let overrides: Vec<Override> = overrides.iter().map(|o| Override::parse(o).unwrap()).collect();
    let scene = scene_from_toml(&text, &overrides).unwrap();
    let start = Instant::now();
    let (p, report) = packing::pack(&scene).unwrap();
    let wall_s = start.elapsed().as_secs_f64();

    let x = &p.position_m;
    let r = &p.radius_m;
    let n = x.len();
    let centre = x.iter().sum::<nalgebra::Vector3<f64>>() / n as f64;
    let drop_radius = 0.5 * report.diameter_m;
    let r_mean = r.iter().sum::<f64>() / n as f64;
    let r_max = r.iter().cloned().fold(0.0, f64::max);
    let mut contacts = vec![0u32; n];
    let grid = Grid::new(x, 2.0 * r_max * 1.01, false);
    grid.for_each_candidate_pair(x, |i, j| {
        if (x[i] - x[j]).norm() < r[i] + r[j] + 0.01 * r_mean {
            contacts[i] += 1;
            contacts[j] += 1;
        }
    });
    let interior: Vec<usize> =
        (0..n).filter(|&i| (x[i] - centre).norm() < drop_radius - 6.0 * r_mean).collect();
    let contact_number =
        interior.iter().map(|&i| contacts[i] as f64).sum::<f64>() / interior.len().max(1) as f64;
    let mut shells = [0.0; 4];
    for i in 0..n {
        let k = (((x[i] - centre).norm() / drop_radius) * 4.0).floor() as usize;
        if k < 4 {
            shells[k] += 4.0 / 3.0 * PI * r[i].powi(3);
        }
    }
    for (k, v) in shells.iter_mut().enumerate() {
        let (a, b) = (k as f64 / 4.0 * drop_radius, (k + 1) as f64 / 4.0 * drop_radius);
        *v /= 4.0 / 3.0 * PI * (b.powi(3) - a.powi(3));
    }
    Packed {
        particles: n,
        sweeps: report.sweeps,
        wall_s,
        packing_fraction: report.packing_fraction,
        contact_number,
        shells,
    }
}

fn arg<T: std::str::FromStr>(args: &[String], name: &str) -> Option<T> {
    args.iter().position(|a| a == name).map(|k| args[k + 1].parse().ok().expect(name))
}

/// "mean (lo–hi)" of a figure over seeds.
fn spread(values: &[f64], digits: usize) -> String {
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    let lo = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    format!("{mean:.digits$} ({lo:.digits$}–{hi:.digits$})")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let diameters: Vec<f64> = arg::<String>(&args, "--diameters-m")
        .map(|s| s.split(',').map(|d| d.parse().expect("--diameters-m")).collect())
        .unwrap_or_else(|| vec![4.7e-3, 7.0e-3, 10.2e-3, 15.2e-3]);
    let seeds: u64 = arg(&args, "--seeds").unwrap_or(3);
    let threads: usize = arg(&args, "--threads").unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    println!("packing dry-3d's drop on {threads} thread(s), {seeds} seed(s), sizes taking turns per seed");
    let mut runs: Vec<Vec<Packed>> = diameters.iter().map(|_| Vec::new()).collect();
    for seed in 1..=seeds {
        for (k, &d) in diameters.iter().enumerate() {
            let p = pool.install(|| pack(d, seed));
            eprintln!(
                "  seed {seed}, {d} m: {} particles, {} sweeps, {:.2} s",
                p.particles, p.sweeps, p.wall_s
            );
            runs[k].push(p);
        }
    }
    let per_particle =
        |r: &[Packed]| r.iter().map(|p| p.wall_s / p.particles as f64).fold(f64::INFINITY, f64::min);
    let base = per_particle(&runs[0]);
    println!(
        "| diameter_m | particles | sweeps | least wall_s | us per particle | over the smallest | phi | \
         interior contact number | shell phi 0-1/4 R | 1/4-1/2 | 1/2-3/4 | 3/4-1 |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (d, r) in diameters.iter().zip(&runs) {
        let f = |g: &dyn Fn(&Packed) -> f64| r.iter().map(g).collect::<Vec<f64>>();
        let least = f(&|p| p.wall_s).into_iter().fold(f64::INFINITY, f64::min);
        println!(
            "| {d} | {} | {} | {least:.2} | {:.1} | {:.2}x | {} | {} | {} | {} | {} | {} |",
            spread(&f(&|p| p.particles as f64), 0),
            spread(&f(&|p| p.sweeps as f64), 0),
            per_particle(r) * 1e6,
            per_particle(r) / base,
            spread(&f(&|p| p.packing_fraction), 4),
            spread(&f(&|p| p.contact_number), 3),
            spread(&f(&|p| p.shells[0]), 3),
            spread(&f(&|p| p.shells[1]), 3),
            spread(&f(&|p| p.shells[2]), 3),
            spread(&f(&|p| p.shells[3]), 3),
        );
    }
}
