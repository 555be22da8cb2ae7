//! The dry drop beside the simulator's reference, LAMMPS's granular package
//! ("a dry Hertz drop of about 3,000 particles at about 1e7 particle-steps/s on one core of a
//! machine like this one; aim for twice that"), measured on this machine in one run instead of
//! taken from elsewhere: a shared machine's speed moves by tens of percent from day to day.
//!
//! Both codes step the same packed `dry-3d` drop (splashlab's packing, written as a LAMMPS data
//! file: the same radii, masses, positions and velocities) for the same steps of the same dt from
//! t = 0, on one thread, rounds taking turns. The model in LAMMPS terms is splashlab's dry limit:
//! - `pair_style granular`, `hertz` with k_N = (4/3) E, so F = k_N √R_eff δ^{3/2} is splashlab's
//!   K δ^{3/2};
//! - `damping tsuji` with e = 0.95 and `limit_damping`: η = α √(m* K) δ^{1/4}, splashlab's
//!   dashpot, the total normal force kept ≥ 0 (LAMMPS takes α from its polynomial fit of e,
//!   splashlab solves for it, so the two restitutions differ slightly);
//! - `tangential linear_nohistory 0 0`: frictionless (LAMMPS still computes the tangential
//!   velocity and the torques, and `nve/sphere` integrates the spins: that is its package's cost);
//! - `wall/gran` with the same law at z = 0, `gravity`, the same skin, rebuilt when a particle has
//!   moved half of it (`neigh_modify delay 0 every 1 check yes`), `boundary m m m`;
//! - and, as a second LAMMPS row, the classic `gran/hertz/history` kernel with no friction, whose
//!   dashpot differs (`classic_input_file`).
//!
//! The table gives particle-steps/s (fastest and median of the rounds, the loop only: LAMMPS's
//! "Loop time", splashlab's steps timed alone, without its timeseries) and each round's centre
//! of mass at the end, which shows that the two simulated the same impact.
//!
//! `cargo bench --bench lammps` (the whole 40 t₀ of the scene, 3 rounds; `-- --steps N
//! --rounds R` for others, `--diameter-m D` for a drop of another size: 10.2e-3 holds about
//! 30,000 particles). Needs `lmp` on the PATH (`apt-get install lammps`: Debian 12 has
//! LAMMPS 29 Sep 2021, update 2, which this was written against); without it the comparison is
//! skipped, saying so.

use splashlab::config::Override;
use splashlab::sim::effects::dry_restitution;
use splashlab::sim::integrate::Simulation;
use splashlab::sim::scene::{scene_from_toml, ResolvedScene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// One code's round: particle-steps/s and the centre of mass (height, vertical velocity) at the end.
#[derive(Clone)]
struct Round {
    rate: f64,
    com_z_m: f64,
    com_vz_m_s: f64,
}

/// `dry-3d`, with `diameter` (a `drop.diameter_m` value) for other particle counts.
fn scene(diameter: Option<&str>) -> Result<ResolvedScene, String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dry-3d.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut overrides = vec!["run.snapshot_interval_t0=0".to_string()];
    if let Some(d) = diameter {
        overrides.push(format!("drop.diameter_m={d}"));
    }
    let overrides = overrides.iter().map(|o| Override::parse(o)).collect::<Result<Vec<_>, _>>();
    let overrides = overrides.map_err(|e| format!("--diameter-m: {e}"))?;
    scene_from_toml(&text, &overrides).map_err(|e| format!("--diameter-m: {e}"))
}

/// A bad option: said on stderr, exit status 2 (nothing is written before the options are read).
fn bad_option(message: &str) -> ! {
    eprintln!("lammps bench: {message}");
    std::process::exit(2)
}

/// The packed drop at t = 0 (the same bits as `simulate`'s).
fn packed(scene: &ResolvedScene) -> Simulation {
    splashlab::sim::run::start(scene).expect("packing").0
}

/// The drop as a LAMMPS data file (`atom_style sphere`: id type diameter density x y z).
fn data_file(sim: &Simulation) -> String {
    let p = &sim.particles;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (x, r) in p.position_m.iter().zip(&p.radius_m) {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k] - r);
            hi[k] = hi[k].max(x[k] + r);
        }
    }
    let mut s = String::new();
    let _ = writeln!(s, "splashlab dry-3d packed drop (SI)\n\n{} atoms\n1 atom types\n", p.len());
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:.17e} {:.17e} {axis}lo {axis}hi", lo[k].min(0.0), hi[k]);
    }
    s.push_str("\nAtoms # sphere\n\n");
    for (i, ((x, r), m)) in p.position_m.iter().zip(&p.radius_m).zip(&p.mass_kg).enumerate() {
        let density = m / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        let _ = writeln!(
            s,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            i + 1,
            2.0 * r,
            density,
            x.x,
            x.y,
            x.z
        );
    }
    s.push_str("\nVelocities\n\n");
    for (i, v) in p.velocity_m_s.iter().enumerate() {
        let _ = writeln!(s, "{} {:.17e} {:.17e} {:.17e} 0 0 0", i + 1, v.x, v.y, v.z);
    }
    s
}

/// splashlab's dry limit as a `pair_style granular` model (module doc).
fn granular_law(scene: &ResolvedScene, sim: &Simulation) -> String {
    let kn = 4.0 / 3.0 * sim.model.youngs_modulus_pa;
    let e = scene.dry_limit.restitution;
    format!("hertz {kn:.17e} {e} tangential linear_nohistory 0.0 0.0 damping tsuji limit_damping")
}

/// The LAMMPS input: splashlab's dry limit in LAMMPS's granular package (module doc).
fn input_file(scene: &ResolvedScene, sim: &Simulation, steps: u64) -> String {
    let law = granular_law(scene, sim);
    let g = sim.model.gravity_m_s2.unwrap_or(0.0);
    format!(
        "units si\natom_style sphere\natom_modify map array\nboundary m m m\ncomm_modify vel yes\n\
         read_data drop.data\npair_style granular\npair_coeff * * {law}\n\
         neighbor {skin:.17e} bin\nneigh_modify delay 0 every 1 check yes\n\
         fix wall all wall/gran granular {law} zplane 0.0 NULL\n\
         fix gravity all gravity {g} vector 0 0 -1\nfix integrate all nve/sphere\n\
         compute com all com\nvariable com_vz equal vcm(all,z)\n\
         thermo_style custom step atoms c_com[3] v_com_vz\nthermo_modify format float %.10e\n\
         thermo {steps}\ntimestep {dt:.17e}\nrun {steps}\n",
        skin = sim.model.skin_m,
        dt = sim.model.dt_s,
    )
}

/// The classic `gran/hertz/history` style with no friction (Kt = 0, xmu = 0): LAMMPS's older,
/// specialised Hertz kernel. Its dashpot is m* γ_n √(R_eff δ) δ̇, not splashlab's, so its
/// restitution depends on the speed; γ_n is set to give 0.95 for a particle of the mean size
/// hitting the wall at the impact speed (`classic_damping`).
fn classic_input_file(scene: &ResolvedScene, sim: &Simulation, steps: u64) -> String {
    let kn = 4.0 / 3.0 * sim.model.youngs_modulus_pa;
    let gamma_n = classic_damping(scene, sim, kn);
    let law = format!("hertz/history {kn:.17e} 0.0 {gamma_n:.17e} 0.0 0.0 0");
    input_file(scene, sim, steps)
        .replace(
            &format!("pair_style granular\npair_coeff * * {}\n", granular_law(scene, sim)),
            &format!("pair_style gran/{law} limit_damping\npair_coeff * *\n"),
        )
        .replace(&format!("wall/gran granular {}", granular_law(scene, sim)), &format!("wall/gran {law}"))
}

/// γ_n of `gran/hertz/history` that gives the dry limit's restitution for a particle of the mean
/// radius and mass hitting the wall (R_eff = r, m* = m) at the impact speed v₀. In the units
/// δ₀ = (m v₀²/K)^{2/5}, T = δ₀/v₀ (K = k_n √r) its collision m ẍ = −max(0, K x^{3/2} +
/// m γ_n √(r x) ẋ) is x'' = −max(0, x^{3/2} + b x^{1/2} x') with b = γ_n √(r δ₀) T, solved and
/// bisected as splashlab's own dashpot is (`dry_restitution`).
fn classic_damping(scene: &ResolvedScene, sim: &Simulation, kn: f64) -> f64 {
    let p = &sim.particles;
    let r = p.radius_m.iter().sum::<f64>() / p.len() as f64;
    let m = p.mass_kg.iter().sum::<f64>() / p.len() as f64;
    let v0 = scene.drop.impact_speed_m_s;
    let delta0 = (m * v0 * v0 / (kn * r.sqrt())).powf(0.4);
    let restitution = |b: f64| {
        let accel = |x: f64, v: f64| {
            let x = x.max(0.0);
            -(x * x.sqrt() + b * x.sqrt() * v).max(0.0)
        };
        dry_restitution::rebound_speed(accel, 2e-4)
    };
    let b = dry_restitution::damping_giving(scene.dry_limit.restitution, restitution);
    b / ((r * delta0).sqrt() * delta0 / v0)
}

fn splashlab_round(scene: &ResolvedScene, steps: u64) -> Round {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| {
        let mut sim = packed(scene);
        let t = Instant::now();
        for _ in 0..steps {
            sim.step();
        }
        let loop_s = t.elapsed().as_secs_f64();
        Round {
            rate: (sim.particles.len() as u64 * steps) as f64 / loop_s,
            com_z_m: sim.particles.centre_of_mass_m().z,
            com_vz_m_s: sim.particles.centre_of_mass_velocity_m_s().z,
        }
    })
}

/// One LAMMPS run of `dir/in.NAME` (beside drop.data); its rate from the log's
/// "Loop time of T on 1 procs for N steps with M atoms" and the last thermo line.
fn lammps_round(dir: &Path, name: &str) -> Result<Round, String> {
    let (input, log_name) = (format!("in.{name}"), format!("log.{name}"));
    let out = Command::new("lmp")
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .args(["-in", &input, "-log", &log_name, "-screen", "none"])
        .output()
        .map_err(|e| format!("`lmp` not runnable ({e}); apt-get install lammps"))?;
    let log = std::fs::read_to_string(dir.join(&log_name)).unwrap_or_default();
    if !out.status.success() {
        let last = log.lines().rev().find(|l| l.starts_with("ERROR")).unwrap_or("no ERROR line in the log");
        return Err(format!("lmp failed on {input} ({}): {last}", out.status));
    }
    let loop_line = log
        .lines()
        .find(|l| l.starts_with("Loop time of"))
        .ok_or(format!("no \"Loop time\" in {log_name}"))?;
    let words: Vec<&str> = loop_line.split_whitespace().collect();
    let num = |k: usize| {
        words.get(k).and_then(|w| w.parse::<f64>().ok()).ok_or(format!("cannot read {loop_line:?}"))
    };
    let (loop_s, steps, atoms) = (num(3)?, num(8)?, num(11)?);
    // The thermo line just before "Loop time": step atoms com_z com_vz.
    let before: Vec<&str> = log.lines().take_while(|l| !l.starts_with("Loop time of")).collect();
    let thermo: Vec<f64> = before
        .last()
        .map(|l| l.split_whitespace().filter_map(|w| w.parse().ok()).collect())
        .unwrap_or_default();
    if thermo.len() != 4 {
        return Err(format!("cannot read the last thermo line {:?}", before.last()));
    }
    Ok(Round { rate: atoms * steps / loop_s, com_z_m: thermo[2], com_vz_m_s: thermo[3] })
}

/// The fastest round's rate and the median (the mean of the middle two for an even count).
fn fastest_and_median(rounds: &[Round]) -> (f64, f64) {
    let mut r: Vec<f64> = rounds.iter().map(|r| r.rate).collect();
    r.sort_by(f64::total_cmp);
    let n = r.len();
    let median = if n % 2 == 1 { r[n / 2] } else { 0.5 * (r[n / 2 - 1] + r[n / 2]) };
    (r[n - 1], median)
}

/// The value after `name` on the command line.
fn arg_text(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|k| args.get(k + 1)).cloned()
}

/// The whole number after `name`, if given (a bad one is a bad option).
fn arg(name: &str) -> Option<u64> {
    arg_text(name)
        .map(|v| v.parse().unwrap_or_else(|_| bad_option(&format!("{name} {v:?}: expected a whole number"))))
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs this too, and must stay short.
    if std::env::args().all(|a| a != "--bench") {
        println!("lammps: a benchmark; run it with `cargo bench --bench lammps`");
        return;
    }
    let scene = scene(arg_text("--diameter-m").as_deref()).unwrap_or_else(|e| bad_option(&e));
    let steps = arg("--steps").unwrap_or_else(|| scene.steps());
    let rounds = arg("--rounds").unwrap_or(3);
    if steps == 0 || rounds == 0 {
        bad_option("--steps and --rounds: expected at least 1");
    }
    let sim = packed(&scene);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lammps-dry-3d");
    let codes = [
        ("granular", "LAMMPS `granular`", input_file(&scene, &sim, steps)),
        ("classic", "LAMMPS `gran/hertz/history`", classic_input_file(&scene, &sim, steps)),
    ];
    let written =
        std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(dir.join("drop.data"), data_file(&sim)));
    let written = codes.iter().fold(written, |w, (name, _, text)| {
        w.and_then(|_| std::fs::write(dir.join(format!("in.{name}")), text))
    });
    if let Err(e) = written {
        println!("lammps comparison skipped: cannot write {}: {e}", dir.display());
        return;
    }
    println!(
        "dry-3d: {} particles, {steps} steps of {:.4e} s, 1 thread, {rounds} rounds taking turns (inputs in {})",
        sim.particles.len(),
        sim.model.dt_s,
        dir.display()
    );
    let mut results: Vec<Vec<Round>> = vec![Vec::new(); codes.len() + 1];
    for _ in 0..rounds {
        results[0].push(splashlab_round(&scene, steps));
        for (k, (name, _, _)) in codes.iter().enumerate() {
            match lammps_round(&dir, name) {
                Ok(r) => results[k + 1].push(r),
                Err(e) => {
                    println!("lammps comparison skipped: {e}");
                    return;
                }
            }
        }
    }
    println!("\n| code | particle-steps/s (fastest) | (median) | splashlab's over this (fastest / median) | centre of mass at the end, z (m) / vz (m/s), each round |");
    println!("|---|---|---|---|---|");
    let names = std::iter::once("splashlab").chain(codes.iter().map(|c| c.1));
    let (of, om) = fastest_and_median(&results[0]);
    for (name, r) in names.zip(&results) {
        let (fast, median) = fastest_and_median(r);
        let ends: Vec<String> =
            r.iter().map(|r| format!("{:.6e} / {:.4e}", r.com_z_m, r.com_vz_m_s)).collect();
        println!(
            "| {name} | {fast:.3e} | {median:.3e} | {:.2}× / {:.2}× | {} |",
            of / fast,
            om / median,
            ends.join("; ")
        );
    }
}
