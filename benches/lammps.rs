//! splashlab beside the simulator's reference, LAMMPS, on the same work, measured on this
//! machine in one run instead of taken from elsewhere: a shared machine's speed moves by tens of
//! percent from day to day, so every ratio comes from rounds taking turns (splashlab, then each
//! LAMMPS input, again) and only figures of one run are compared.
//!
//! **Dry** (`--only dry`; "a dry Hertz drop of about 3,000 particles at about 1e7
//! particle-steps/s on one core of a machine like this one; aim for twice that"). Both codes step
//! the same packed `dry-3d` drop (splashlab's packing, written as a LAMMPS data file: the same
//! radii, masses, positions and velocities) for the same steps of the same dt from t = 0, on one
//! thread. The model in LAMMPS terms is splashlab's dry limit:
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
//! **Wet** (`--only wet`). The packed `wet-3d` drop (μ = 0.109 Pa·s) with two overrides that
//! both codes run, because LAMMPS cannot run the scene as it is (`WET_OVERRIDES`):
//! - `particle.radius_spread_m=0`: `pair_style lubricate` refuses unequal radii, and
//!   `lubricate/poly` takes its inner cut-off as one centre distance for every pair, which for
//!   radii spread by ±2 × 11 µm falls inside the larger pairs' overlap, where its gap and so its
//!   coefficient turn negative. The equal-radius drop packs to 2,914 particles (`dry-3d`, spread, to 2,873).
//! - `wall.beta=0`: LAMMPS has no lubrication with a wall, so splashlab's wall drag is off too
//!   and the wall is Hertz alone on both sides (`wall/gran` with the pairs' Hertz law).
//!
//! Same dt (splashlab's), same steps, one thread. In LAMMPS terms:
//! - `pair_style hybrid/overlay granular lubricate μ 0 0 (2r + R_l) (2r + h_c) 1 0`, i.e.
//!   `flaglog 0` (no log terms, no shear or pumping: the squeeze term only), `flagfld 0` (no
//!   isotropic Stokes drag on each particle), inner cut-off at centre distance 2r + R_l (the
//!   paper's saturation, R_l = 0.01 r), outer at 2r + h_c (h_c = 0.5 r, splashlab's cut-off),
//!   `flagHI 1` (the pair terms on), `flagVF 0` (no volume-fraction correction);
//! - `granular` `hertz k_N 0 … damping velocity`: Hertz with no dashpot (the wet scene's effects
//!   are hertz, lubrication and gravity: the liquid dissipates, not a restitution);
//! - the lubrication law: LAMMPS's squeeze force at `flaglog 0` is 6π μ r (r/4h) ΔU_n =
//!   (3π/2) μ r² ΔU_n / h, with h = max(s, R_l) (a gap below the inner cut-off counts as R_l),
//!   s the surface gap; splashlab's pair law is (3π/2) μ r² ΔU_n / (max(s, 0) + R_l)
//!   (`sim::effects::lubrication`, docs/model.md). No constant factor: the two are equal at
//!   contact and in overlap, and LAMMPS's is the larger in between by (s + R_l)/max(s, R_l):
//!   2× at s = R_l, 1.1× at 10 R_l, 1.02× at the cut-off. Both cut off at s = h_c.
//! - the schemes: LAMMPS's velocity Verlet takes the drag explicitly from the half-step velocity;
//!   splashlab its default (corrected explicit) scheme.
//! - `lubricate`'s set-up takes any fix whose style contains "wall" for a `fix wall` (to find the
//!   volume the particles may fill) and so reads `wall/gran` as one; that volume enters only the
//!   isotropic and volume-fraction terms, both off here, and the runs are unaffected.
//!
//! The check that both simulated the same impact: the centre of mass at the end, its vertical
//! velocity over U₀ and its height over the fall U₀ T, within `WET_TOLERANCE` (the laws differ
//! between R_l and a few R_l, so the two do not agree to rounding).
//!
//! **Viscous drops at equal accuracy** (`--only viscous`): the time to simulate the same 2 t₀ of
//! impact of the wet drop above at μ = 0.109, 1 and 10 Pa·s (`--viscosities`), 10 samples of the
//! centre of mass along the run. splashlab runs at its default step (the Hertz step, the drag's
//! scheme chosen by its load: solved where it is stiff), its accuracy shown against its own run at
//! a quarter of the step. LAMMPS's drag is explicit, so its step must shrink with the load: it
//! runs at dt, dt/2, dt/4, … (a run whose fastest particle passes 20 U₀ is halted, `fix halt`,
//! and counts as unstable, as does a run LAMMPS stops) until two halvings in a row agree within
//! 0.1 % (`CONVERGED`, at most `MAX_HALVINGS`); the finest run is the converged trajectory, and
//! LAMMPS's step is the largest whose run is within 1 % of it (`ACCURACY`: the largest difference
//! of the centre of mass's vertical velocity over U₀ and of its height over U₀ T). Converged
//! means LAMMPS's own finest run, not splashlab's: the laws differ (above), and the bench prints
//! how far splashlab's quarter-step run lies from it. The search is run once; the time rounds
//! (`--viscous-rounds`, 3) then take turns at the two chosen steps. The viscous rows take
//! `--viscous-diameter-m` (a smaller drop keeps the μ = 10 Pa·s search affordable on two cores).
//!
//! The tables give particle-steps/s or wall time (fastest or least, and median of the rounds, the
//! loop only: LAMMPS's "Loop time", splashlab's steps timed alone, without its timeseries and
//! sampling) and each round's centre of mass at the end.
//!
//! `cargo bench --bench lammps` (dry and wet over the whole 40 t₀ of their scenes, 3 rounds; the
//! viscous rows; `-- --only dry,wet,viscous` for some, `--steps N --rounds R` for the dry and wet
//! rows, `--diameter-m D` for a drop of another size: 10.2e-3 holds about 30,000 particles).
//! Needs `lmp` on the PATH (`apt-get install lammps`: Debian 12 has LAMMPS 29 Sep 2021, update 2,
//! with the COLLOID package, which this was written against); without it every LAMMPS row is
//! skipped, saying so.

use splashlab::config::Override;
use splashlab::sim::effects::dry_restitution;
use splashlab::sim::integrate::Simulation;
use splashlab::sim::scene::{scene_from_toml, ResolvedScene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Samples of the centre of mass along a time-to-solution run (and the step 0 one).
const SAMPLES: u64 = 10;

/// The accuracy a viscous run must reach against the converged trajectory: the largest
/// difference of the centre of mass's vertical velocity over U₀ and of its height over the
/// distance U₀ T it falls in the run.
const ACCURACY: f64 = 0.01;

/// Two halvings in a row whose trajectories differ by less than this end the search: the finer is
/// converged (the next halving would move it by about a third of this, velocity Verlet being
/// second order).
const CONVERGED: f64 = 1e-3;

/// At most this many halvings of the step in the search.
const MAX_HALVINGS: u32 = 9;

/// One code's round: particle-steps/s, the loop's wall time and the centre of mass (height,
/// vertical velocity) at each sample, the last at the end.
#[derive(Clone)]
struct Round {
    rate: f64,
    loop_s: f64,
    trajectory: Vec<(f64, f64)>,
}

impl Round {
    fn end(&self) -> (f64, f64) {
        *self.trajectory.last().expect("a round has its end sample")
    }
}

/// A scene file of `data/scenes` with the bench's overrides (no snapshots) and `extra`.
fn load_scene(file: &str, extra: &[String]) -> Result<ResolvedScene, String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes").join(file);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut overrides = vec!["run.snapshot_interval_t0=0".to_string()];
    overrides.extend(extra.iter().cloned());
    let overrides = overrides.iter().map(|o| Override::parse(o)).collect::<Result<Vec<_>, _>>();
    let overrides = overrides.map_err(|e| format!("{file}: {e}"))?;
    scene_from_toml(&text, &overrides).map_err(|e| format!("{file}: {e}"))
}

/// `drop.diameter_m` from `--diameter-m` (or the like), if given.
fn diameter_override(value: Option<String>) -> Vec<String> {
    value.map(|d| format!("drop.diameter_m={d}")).into_iter().collect()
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
    let _ = writeln!(s, "splashlab packed drop (SI)\n\n{} atoms\n1 atom types\n", p.len());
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

/// Hertz alone as a `pair_style granular` model: the wet drop's contacts, whose dissipation is
/// the liquid's (`damping velocity` with η₀ = 0: no dashpot).
fn hertz_law(sim: &Simulation) -> String {
    let kn = 4.0 / 3.0 * sim.model.youngs_modulus_pa;
    format!("hertz {kn:.17e} 0.0 tangential linear_nohistory 0.0 0.0 damping velocity")
}

/// A LAMMPS input: the drop of drop.data under `pair` (the pair_style and pair_coeff lines),
/// the wall `wall/gran granular {wall_law}` at z = 0, gravity, `steps` steps of `dt_s`, the
/// centre of mass printed every `thermo_every` steps and at the end.
fn deck(pair: &str, wall: &str, sim: &Simulation, steps: u64, thermo_every: u64, dt_s: f64) -> String {
    let g = sim.model.gravity_m_s2.unwrap_or(0.0);
    format!(
        "units si\natom_style sphere\natom_modify map array\nboundary m m m\ncomm_modify vel yes\n\
         read_data drop.data\n{pair}\
         neighbor {skin:.17e} bin\nneigh_modify delay 0 every 1 check yes\n\
         fix wall all wall/gran {wall} zplane 0.0 NULL\n\
         fix gravity all gravity {g} vector 0 0 -1\nfix integrate all nve/sphere\n\
         compute com all com\nvariable com_vz equal vcm(all,z)\n\
         thermo_style custom step atoms c_com[3] v_com_vz\nthermo_modify format float %.10e\n\
         thermo {thermo_every}\ntimestep {dt_s:.17e}\nrun {steps}\n",
        skin = sim.model.skin_m,
    )
}

/// The LAMMPS input: splashlab's dry limit in LAMMPS's granular package (module doc).
fn input_file(scene: &ResolvedScene, sim: &Simulation, steps: u64) -> String {
    let law = granular_law(scene, sim);
    let pair = format!("pair_style granular\npair_coeff * * {law}\n");
    deck(&pair, &format!("granular {law}"), sim, steps, steps, sim.model.dt_s)
}

/// The classic `gran/hertz/history` style with no friction (Kt = 0, xmu = 0): LAMMPS's older,
/// specialised Hertz kernel. Its dashpot is m* γ_n √(R_eff δ) δ̇, not splashlab's, so its
/// restitution depends on the speed; γ_n is set to give 0.95 for a particle of the mean size
/// hitting the wall at the impact speed (`classic_damping`).
fn classic_input_file(scene: &ResolvedScene, sim: &Simulation, steps: u64) -> String {
    let kn = 4.0 / 3.0 * sim.model.youngs_modulus_pa;
    let gamma_n = classic_damping(scene, sim, kn);
    let law = format!("hertz/history {kn:.17e} 0.0 {gamma_n:.17e} 0.0 0.0 0");
    let pair = format!("pair_style gran/{law} limit_damping\npair_coeff * *\n");
    deck(&pair, &law, sim, steps, steps, sim.model.dt_s)
}

/// A LAMMPS run of the step search whose fastest particle exceeds this many U₀ (checked every
/// `HALT_EVERY` steps) has blown up and stops there (`fix halt`): its trajectory is short, and
/// the run counts as unstable. The timed runs have no such check.
const HALT_SPEED_OVER_IMPACT_SPEED: f64 = 20.0;

/// Steps between two checks of the fastest particle in the step search.
const HALT_EVERY: u64 = 10;

/// The wet drop's input (module doc): Hertz without a dashpot overlaid with `lubricate`, squeeze
/// term only, between centre distances 2r + R_l and 2r + h_c; the wall is Hertz alone (the
/// scene's wall drag is off, β = 0); with `halt_speed_m_s`, the run stops when a particle is
/// faster. Refused for a drop of unequal radii: `lubricate` is for
/// monodisperse particles.
fn wet_input_file(
    sim: &Simulation,
    halt_speed_m_s: Option<f64>,
    steps: u64,
    thermo_every: u64,
    dt_s: f64,
) -> Result<String, String> {
    let lub = sim.model.lubrication.as_ref().ok_or("the wet scene has no lubrication")?;
    if lub.wall_viscosity_pa_s != 0.0 {
        return Err(format!(
            "the wall's drag is on (β μ = {:e} Pa·s); LAMMPS has none",
            lub.wall_viscosity_pa_s
        ));
    }
    let r = sim.particles.radius_m[0];
    if sim.particles.radius_m.iter().any(|&ri| ri != r) {
        return Err("the drop's radii differ; `pair_style lubricate` needs equal radii".into());
    }
    let inner = 2.0 * r + lub.roughness_ratio * r;
    let outer = 2.0 * r + lub.numerics.lubrication_cutoff_over_radius * r;
    let hertz = hertz_law(sim);
    let halt = match halt_speed_m_s {
        Some(v) => format!(
            "variable speed atom sqrt(vx*vx+vy*vy+vz*vz)\ncompute fastest all reduce max v_speed\n\
             variable fastest equal c_fastest\nfix halt all halt {HALT_EVERY} v_fastest > {v:.17e} error continue\n"
        ),
        None => String::new(),
    };
    let pair = format!(
        "pair_style hybrid/overlay granular lubricate {mu:.17e} 0 0 {inner:.17e} {outer:.17e} 1 0\n\
         pair_coeff * * granular {hertz}\npair_coeff * * lubricate\n{halt}",
        mu = lub.viscosity_pa_s,
    );
    Ok(deck(&pair, &format!("granular {hertz}"), sim, steps, thermo_every, dt_s))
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

/// `steps` steps of the packed drop on one thread, the centre of mass sampled at step 0, every
/// `sample_every` steps and at the end; the clock runs over the steps alone.
fn splashlab_round(scene: &ResolvedScene, steps: u64, sample_every: u64) -> Round {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| {
        let mut sim = packed(scene);
        let sample = |sim: &Simulation| {
            (sim.particles.centre_of_mass_m().z, sim.particles.centre_of_mass_velocity_m_s().z)
        };
        let mut trajectory = vec![sample(&sim)];
        let mut loop_s = 0.0;
        let mut done = 0;
        while done < steps {
            let chunk = sample_every.min(steps - done);
            let t = Instant::now();
            for _ in 0..chunk {
                sim.step();
            }
            loop_s += t.elapsed().as_secs_f64();
            done += chunk;
            trajectory.push(sample(&sim));
        }
        Round { rate: (sim.particles.len() as u64 * steps) as f64 / loop_s, loop_s, trajectory }
    })
}

/// One LAMMPS run of `dir/in.NAME` (beside drop.data); its rate from the log's
/// "Loop time of T on 1 procs for N steps with M atoms" and the thermo lines between the header
/// and "Loop time" (step atoms com_z com_vz).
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
    let run: Vec<&str> = log
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("Step"))
        .skip(1)
        .take_while(|l| !l.starts_with("Loop time of"))
        .collect();
    let mut trajectory = Vec::new();
    for line in run {
        // A line from `fix halt` or a warning is no sample (a halted run is short: unstable).
        if line.split_whitespace().next().is_none_or(|w| w.parse::<u64>().is_err()) {
            continue;
        }
        // A non-finite value ("nan", "inf") parses as a float too: a run that blew up is read.
        let fields: Vec<f64> = line.split_whitespace().filter_map(|w| w.parse().ok()).collect();
        if fields.len() != 4 {
            return Err(format!("cannot read the thermo line {line:?} in {log_name}"));
        }
        trajectory.push((fields[2], fields[3]));
    }
    if trajectory.is_empty() {
        return Err(format!("no thermo lines in {log_name}"));
    }
    Ok(Round { rate: atoms * steps / loop_s, loop_s, trajectory })
}

/// The fastest round's value of `key` and the median (the mean of the middle two for an even
/// count).
fn fastest_and_median(rounds: &[Round], key: impl Fn(&Round) -> f64) -> (f64, f64) {
    let mut r: Vec<f64> = rounds.iter().map(key).collect();
    r.sort_by(f64::total_cmp);
    let n = r.len();
    let median = if n % 2 == 1 { r[n / 2] } else { 0.5 * (r[n / 2 - 1] + r[n / 2]) };
    (r[n - 1], median)
}

/// The smallest round's value of `key` and the median.
fn least_and_median(rounds: &[Round], key: impl Fn(&Round) -> f64) -> (f64, f64) {
    let (neg_least, neg_median) = fastest_and_median(rounds, |r| -key(r));
    (-neg_least, -neg_median)
}

/// How far trajectory `a` is from `b` (the same sample times): the largest difference of the
/// centre of mass's vertical velocity over U₀ and of its height over the fall U₀ T; infinite
/// for a run that blew up (a non-finite sample) or a different sample count.
fn deviation(a: &[(f64, f64)], b: &[(f64, f64)], speed_m_s: f64, duration_s: f64) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let fall_m = speed_m_s * duration_s;
    a.iter().zip(b).fold(0.0, |worst: f64, (&(za, va), &(zb, vb))| {
        let d = ((va - vb) / speed_m_s).abs().max(((za - zb) / fall_m).abs());
        if d.is_finite() {
            worst.max(d)
        } else {
            f64::INFINITY
        }
    })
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

/// Write drop.data and the inputs `in.NAME` into `dir`.
fn write_inputs(dir: &Path, sim: &Simulation, inputs: &[(String, String)]) -> Result<(), String> {
    let written =
        std::fs::create_dir_all(dir).and_then(|_| std::fs::write(dir.join("drop.data"), data_file(sim)));
    let written = inputs.iter().fold(written, |w, (name, text)| {
        w.and_then(|_| std::fs::write(dir.join(format!("in.{name}")), text))
    });
    written.map_err(|e| format!("cannot write {}: {e}", dir.display()))
}

/// Throughput rows: splashlab against each LAMMPS input over the same steps, rounds taking
/// turns, with the centre of mass at the end of each round; `tolerance`, if given, is the
/// largest end difference (vz over U₀, z over the fall U₀ T) at which the impacts count as the
/// same, checked against the median LAMMPS round.
fn throughput(
    label: &str,
    slug: &str,
    scene: &ResolvedScene,
    codes: &[(&str, &str, String)],
    steps: u64,
    rounds: u64,
    tolerance: Option<f64>,
) {
    let sim = packed(scene);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("lammps-{slug}"));
    let inputs: Vec<(String, String)> = codes.iter().map(|c| (c.0.to_string(), c.2.clone())).collect();
    if let Err(e) = write_inputs(&dir, &sim, &inputs) {
        println!("{label}: lammps comparison skipped: {e}");
        return;
    }
    println!(
        "\n{label}: {} particles, {steps} steps of {:.4e} s, 1 thread, {rounds} rounds taking turns (inputs in {})",
        sim.particles.len(),
        sim.model.dt_s,
        dir.display()
    );
    let mut results: Vec<Vec<Round>> = vec![Vec::new(); codes.len() + 1];
    for _ in 0..rounds {
        results[0].push(splashlab_round(scene, steps, steps));
        for (k, (name, _, _)) in codes.iter().enumerate() {
            match lammps_round(&dir, name) {
                Ok(r) => results[k + 1].push(r),
                Err(e) => {
                    println!("{label}: lammps comparison skipped: {e}");
                    return;
                }
            }
        }
    }
    println!("\n| code | particle-steps/s (fastest) | (median) | splashlab's over this (fastest / median) | centre of mass at the end, z (m) / vz (m/s), each round |");
    println!("|---|---|---|---|---|");
    let names = std::iter::once("splashlab").chain(codes.iter().map(|c| c.1));
    let (of, om) = fastest_and_median(&results[0], |r| r.rate);
    for (name, r) in names.zip(&results) {
        let (fast, median) = fastest_and_median(r, |r| r.rate);
        let ends: Vec<String> = r
            .iter()
            .map(|r| {
                let (z, vz) = r.end();
                format!("{z:.6e} / {vz:.4e}")
            })
            .collect();
        println!(
            "| {name} | {fast:.3e} | {median:.3e} | {:.2}× / {:.2}× | {} |",
            of / fast,
            om / median,
            ends.join("; ")
        );
    }
    if let Some(tolerance) = tolerance {
        let duration_s = steps as f64 * sim.model.dt_s;
        for (k, (_, title, _)) in codes.iter().enumerate() {
            let d = deviation(
                &[results[0][0].end()],
                &[results[k + 1][0].end()],
                scene.drop.impact_speed_m_s,
                duration_s,
            );
            let verdict = if d <= tolerance { "the same impact" } else { "NOT the same impact" };
            println!(
                "{label}: centre of mass at the end, splashlab against {title}: {:.2} % (vz over U₀, z over U₀ T; tolerance {:.0} %): {verdict}",
                100.0 * d,
                100.0 * tolerance
            );
        }
    }
}

/// `wet-3d` as LAMMPS can run it (module doc): no wall drag (LAMMPS's `lubricate` has none) and
/// equal radii (`lubricate` is for monodisperse particles).
const WET_OVERRIDES: [&str; 2] = ["wall.beta=0", "particle.radius_spread_m=0"];

/// The wet rows' tolerance on the end centre of mass (module doc: the two drag laws differ by
/// up to 2×, at the gap s = R_l).
const WET_TOLERANCE: f64 = 0.02;

/// Time to solution at viscosity `mu_pa_s`: the wet drop over 2 t₀, splashlab at its default
/// step, LAMMPS at the largest step 2⁻ᵏ dt within [`ACCURACY`] of its own converged run (module
/// doc), then `rounds` rounds taking turns at those steps.
fn viscous(extra: &[String], mu_pa_s: f64, rounds: u64) -> Result<String, String> {
    let mut overrides = WET_OVERRIDES.iter().map(|o| o.to_string()).collect::<Vec<_>>();
    overrides.push(format!("liquid.viscosity_pa_s={mu_pa_s}"));
    overrides.push("run.duration_t0=2".into());
    overrides.extend(extra.iter().cloned());
    let scene = load_scene("wet-3d.toml", &overrides)?;
    let sim = packed(&scene);
    let dt = sim.model.dt_s;
    let base_steps = scene.steps().div_ceil(SAMPLES) * SAMPLES;
    let duration_s = base_steps as f64 * dt;
    let speed = scene.drop.impact_speed_m_s;
    let label = format!("viscous μ = {mu_pa_s} Pa·s");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("lammps-viscous-{mu_pa_s}"));
    // k{k}: the search's run at dt/2^k, halted if it blows up; t{k}: the same, timed, unchecked.
    let halt = Some(HALT_SPEED_OVER_IMPACT_SPEED * speed);
    let inputs = (0..=MAX_HALVINGS)
        .flat_map(|k| [(format!("k{k}"), halt), (format!("t{k}"), None)].map(|(name, h)| (k, name, h)))
        .map(|(k, name, h)| {
            let steps = base_steps << k;
            wet_input_file(&sim, h, steps, steps / SAMPLES, dt / f64::from(1u32 << k)).map(|t| (name, t))
        })
        .collect::<Result<Vec<_>, _>>()?;
    write_inputs(&dir, &sim, &inputs)?;
    println!(
        "\n{label}: {} particles, {:.4e} s ({:.2} t₀ = {base_steps} steps of splashlab's {dt:.4e} s), 1 thread (inputs in {})",
        sim.particles.len(),
        duration_s,
        duration_s / scene.t0_s,
        dir.display()
    );
    // splashlab's own accuracy: its default step against a quarter of it.
    let fine_scene = {
        let spc = 4.0 * scene.numerics.steps_per_contact;
        let mut o = overrides.clone();
        o.push(format!("numerics.steps_per_contact={spc}"));
        load_scene("wet-3d.toml", &o)?
    };
    let fine_steps = (duration_s / fine_scene.dt_s).round() as u64;
    if fine_steps != 4 * base_steps {
        return Err(format!("splashlab's quarter step gives {fine_steps} steps, not {}", 4 * base_steps));
    }
    let coarse = splashlab_round(&scene, base_steps, base_steps / SAMPLES);
    let fine = splashlab_round(&fine_scene, fine_steps, fine_steps / SAMPLES);
    let own = deviation(&coarse.trajectory, &fine.trajectory, speed, duration_s);
    println!("{label}: splashlab at dt against dt/4: {:.3} %", 100.0 * own);
    // LAMMPS: halve until two halvings in a row agree within CONVERGED (the finer is the
    // reference) or MAX_HALVINGS; keep the largest step within ACCURACY of the reference.
    let mut runs: Vec<Round> = Vec::new();
    for k in 0..=MAX_HALVINGS {
        let run = lammps_round(&dir, &format!("k{k}"));
        // A run LAMMPS stopped, or `fix halt` ended early, is unstable: no trajectory to compare.
        let unstable = Round { rate: 0.0, loop_s: f64::INFINITY, trajectory: vec![(f64::NAN, f64::NAN)] };
        let run = match run {
            Ok(r) if r.trajectory.len() == SAMPLES as usize + 1 => r,
            Ok(r) => {
                println!(
                    "{label}: dt/{}: halted after {} of {SAMPLES} samples",
                    1u32 << k,
                    r.trajectory.len() - 1
                );
                unstable
            }
            Err(e) => {
                println!("{label}: dt/{}: {e}", 1u32 << k);
                unstable
            }
        };
        let step_change = runs.last().map(|p| deviation(&p.trajectory, &run.trajectory, speed, duration_s));
        runs.push(run);
        if step_change.is_some_and(|d| d < CONVERGED) {
            break;
        }
    }
    let reference = runs.last().expect("at least one run").trajectory.clone();
    let finest = runs.len() - 1;
    let errors: Vec<f64> =
        runs.iter().map(|r| deviation(&r.trajectory, &reference, speed, duration_s)).collect();
    let search: Vec<String> = errors
        .iter()
        .enumerate()
        .map(|(k, e)| {
            if e.is_finite() {
                format!("dt/{}: {:.3} %", 1u32 << k, 100.0 * e)
            } else {
                format!("dt/{}: unstable", 1u32 << k)
            }
        })
        .collect();
    println!("{label}: LAMMPS against its dt/{} run: {}", 1u32 << finest, search.join(", "));
    let converged =
        finest > 0 && deviation(&runs[finest - 1].trajectory, &reference, speed, duration_s) < CONVERGED;
    if !converged {
        println!("{label}: LAMMPS did not converge within {MAX_HALVINGS} halvings; its finest run is the reference");
    }
    let chosen = (0..finest).find(|&k| errors[k] <= ACCURACY).unwrap_or(finest);
    if !errors[chosen].is_finite() {
        return Err(format!("no stable LAMMPS run down to dt/{}", 1u32 << finest));
    }
    let model_gap = deviation(&fine.trajectory, &reference, speed, duration_s);
    println!(
        "{label}: LAMMPS's step dt/{} = {:.4e} s; splashlab (dt/4) against LAMMPS (dt/{}): {:.2} % (the laws differ, module doc)",
        1u32 << chosen,
        dt / f64::from(1u32 << chosen),
        1u32 << finest,
        100.0 * model_gap
    );
    let name = format!("t{chosen}");
    let (mut ours, mut theirs) = (Vec::new(), Vec::new());
    for _ in 0..rounds {
        ours.push(splashlab_round(&scene, base_steps, base_steps / SAMPLES));
        theirs.push(lammps_round(&dir, &name)?);
    }
    let (o_least, o_median) = least_and_median(&ours, |r| r.loop_s);
    let (t_least, t_median) = least_and_median(&theirs, |r| r.loop_s);
    Ok(format!(
        "| {mu_pa_s} | {dt:.3e} | {o_least:.3} / {o_median:.3} | {:.3e} | {t_least:.3} / {t_median:.3} | {:.2}× / {:.2}× | {rounds} |",
        dt / f64::from(1u32 << chosen),
        t_least / o_least,
        t_median / o_median
    ))
}

fn main() {
    // `cargo bench` passes `--bench`; `cargo test --benches` runs this too, and must stay short.
    if std::env::args().all(|a| a != "--bench") {
        println!("lammps: a benchmark; run it with `cargo bench --bench lammps`");
        return;
    }
    let parts = arg_text("--only").unwrap_or_else(|| "dry,wet,viscous".into());
    let parts: Vec<&str> = parts.split(',').collect();
    if let Some(p) = parts.iter().find(|p| !["dry", "wet", "viscous"].contains(p)) {
        bad_option(&format!("--only {p:?}: expected dry, wet, viscous or a list of them"));
    }
    let diameter = diameter_override(arg_text("--diameter-m"));
    let dry =
        load_scene("dry-3d.toml", &diameter).unwrap_or_else(|e| bad_option(&format!("--diameter-m: {e}")));
    let mut wet_overrides = WET_OVERRIDES.iter().map(|o| o.to_string()).collect::<Vec<_>>();
    wet_overrides.extend(diameter.iter().cloned());
    let wet = load_scene("wet-3d.toml", &wet_overrides)
        .unwrap_or_else(|e| bad_option(&format!("--diameter-m: {e}")));
    let steps = arg("--steps");
    let rounds = arg("--rounds").unwrap_or(3);
    let viscous_rounds = arg("--viscous-rounds").unwrap_or(3);
    let viscosities: Vec<f64> = arg_text("--viscosities")
        .unwrap_or_else(|| "0.109,1,10".into())
        .split(',')
        .map(|v| v.parse().unwrap_or_else(|_| bad_option(&format!("--viscosities {v:?}: expected numbers"))))
        .collect();
    let viscous_diameter = diameter_override(arg_text("--viscous-diameter-m"));
    if steps == Some(0)
        || rounds == 0
        || viscous_rounds == 0
        || viscosities.iter().any(|&m| !m.is_finite() || m <= 0.0)
    {
        bad_option("--steps and the rounds: expected at least 1; --viscosities: above 0");
    }
    if Command::new("lmp").arg("-h").output().is_err() {
        println!("lammps comparison skipped: no `lmp` on the PATH (apt-get install lammps)");
        return;
    }
    if parts.contains(&"dry") {
        let sim = packed(&dry);
        let steps = steps.unwrap_or_else(|| dry.steps());
        let codes = [
            ("granular", "LAMMPS `granular`", input_file(&dry, &sim, steps)),
            ("classic", "LAMMPS `gran/hertz/history`", classic_input_file(&dry, &sim, steps)),
        ];
        throughput("dry-3d", "dry-3d", &dry, &codes, steps, rounds, None);
    }
    if parts.contains(&"wet") {
        let sim = packed(&wet);
        let steps = steps.unwrap_or_else(|| wet.steps());
        match wet_input_file(&sim, None, steps, steps, sim.model.dt_s) {
            Ok(text) => {
                let codes = [("lubricate", "LAMMPS `granular` + `lubricate`", text)];
                throughput(
                    "wet-3d (β = 0, equal radii)",
                    "wet-3d",
                    &wet,
                    &codes,
                    steps,
                    rounds,
                    Some(WET_TOLERANCE),
                );
            }
            Err(e) => println!("wet-3d: lammps comparison skipped: {e}"),
        }
    }
    if parts.contains(&"viscous") {
        let mut rows = Vec::new();
        for mu in viscosities {
            match viscous(&viscous_diameter, mu, viscous_rounds) {
                Ok(row) => rows.push(row),
                Err(e) => println!("viscous μ = {mu} Pa·s: lammps comparison skipped: {e}"),
            }
        }
        println!("\n| μ (Pa·s) | splashlab dt (s) | splashlab wall time, least / median (s) | LAMMPS dt (s) | LAMMPS wall time, least / median (s) | LAMMPS's over splashlab's (least / median) | rounds |");
        println!("|---|---|---|---|---|---|---|");
        for row in rows {
            println!("{row}");
        }
    }
}
