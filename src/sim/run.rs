//! Running a scene: pack the drop, build the model from the effects that are on, step, record the
//! timeseries and snapshots, and summarise.

use crate::config::Override;
use crate::error::{Error, Result};
use crate::fsutil::{write_atomic, write_json_atomic, StagedDir};
use crate::materials::Materials;
use crate::sim::effects::{self, dry_restitution, Effect};
use crate::sim::ejection::{EjectionRule, EjectionTracker};
use crate::sim::integrate::{LubricationModel, Model, Simulation, SolverStats, Timing};
use crate::sim::observe::{self, Row};
use crate::sim::packing::{self, PackingReport};
use crate::sim::particles::Particles;
use crate::sim::render;
use crate::sim::scene::{self, ResolvedScene};
use crate::sim::team;
use crate::sim::vtp;
use crate::video::synth::SynthCamera;
use crate::view::View;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run (not what: that is the scene).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// No progress bar.
    pub quiet: bool,
    /// Worker threads (None: rayon's default, one per core). Results are the same bits for any
    /// thread count.
    pub threads: Option<usize>,
    /// Write VTP snapshots into this folder (None: no snapshots).
    pub snapshot_dir: Option<PathBuf>,
    /// A materials file laid over the shipped one.
    pub materials: Option<PathBuf>,
    /// PNG pictures at these times (the list syntax of [`render::parse_snapshot_times`]: t/t₀
    /// values, or seconds with an `s` suffix, comma-separated). [`run_scene_file`] writes them as
    /// `pictures/t_<t/t0>.png`; [`simulate`] keeps the states in [`Outcome::pictures`].
    pub snapshot_times: Option<String>,
    /// Film the run through the synthetic camera (`--render`): [`run_scene_file`] writes the
    /// video and its truth table; [`simulate`] keeps the frames' states in [`Outcome::film`].
    pub render: Option<RenderOptions>,
}

/// How to film a run (`splashlab simulate --render side|bottom`). The run is recorded at the
/// video's frame times (positions only); before t = 0 the drop's free fall is continued
/// backwards (every particle moves at −U₀ then, under gravity if it is on), so the video opens
/// with background frames, the drop arriving (side view: falling in from above the frame;
/// bottom view: its shadow appears when it comes within four drop radii of the glass, the
/// synthetic camera's convention) and then the simulated impact.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Side or bottom view.
    pub view: View,
    /// Frames per second (default 6200, the paper's camera).
    pub fps: f64,
    /// µm per pixel (default 20, the paper's).
    pub um_per_px: f64,
    /// Frame size (px); None: from the drop's size (3.5 diameters wide; side views 2.6 high
    /// with the plate at 80 %).
    pub size_px: Option<(u32, u32)>,
    /// Background frames before the drop comes into view (default 12; the analysis uses up to 9).
    pub background_frames: usize,
    /// The video's file name in the output folder: `.cine` (16-bit Phantom), `.tif` (TIFF stack)
    /// or anything else for a folder of PNGs. Default `render.cine`.
    pub file_name: String,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Side,
            fps: 6200.0,
            um_per_px: 20.0,
            size_px: None,
            background_frames: 12,
            file_name: "render.cine".into(),
        }
    }
}

/// A recorded state for a PNG picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureState {
    /// Time (s).
    pub time_s: f64,
    /// Centres (m).
    pub positions: Vec<[f64; 3]>,
    /// Velocities (m/s).
    pub velocities: Vec<[f64; 3]>,
}

/// What a run recorded for its film.
#[derive(Debug, Clone, PartialEq)]
pub struct FilmRecord {
    /// The camera, sized and placed for the run.
    pub settings: render::FilmSettings,
    /// States at the frame times, the free-fall lead-in included.
    pub states: Vec<render::RecordedState>,
    /// Radii (m).
    pub radii: Vec<f64>,
}

impl FilmRecord {
    /// The video as the synthetic camera sees it (a `FrameSource` the analysis reads).
    pub fn video(&self, dimensions: usize) -> Result<crate::video::synth::SynthVideo> {
        render::film(&self.states, &self.radii, dimensions, &self.settings)
    }
}

/// An effect that was off, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectOff {
    /// Effect name.
    pub effect: String,
    /// Why it was off.
    pub reason: String,
}

/// The energy budget at the end (J).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnergyBudget {
    /// Kinetic + elastic + stored energy at t = 0.
    pub initial_j: f64,
    /// Kinetic energy at the end.
    pub final_kinetic_j: f64,
    /// Elastic energy at the end.
    pub final_elastic_j: f64,
    /// Dissipated by the dry-limit dashpot.
    pub dissipated_dashpot_j: f64,
    /// Dissipated by lubrication.
    pub dissipated_lubrication_j: f64,
    /// Surface energy released by capillary bridges that formed after the start.
    pub dissipated_bridge_formation_j: f64,
    /// Surface energy the capillary bridges hold at the end (their potential is minus this).
    pub final_capillary_j: f64,
    /// Work done by gravity.
    pub gravity_work_j: f64,
    /// The largest |balance − initial| over the run, relative to initial + |gravity work|.
    pub max_balance_error_ratio: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `"ok"`, or `"warnings"` when the run finished but [`warnings`](Summary::warnings) says
    /// where its results may not be what the scene asked (a drag solve stopped unconverged).
    #[serde(default = "ok_status")]
    pub status: String,
    /// What the run could not do as asked, one sentence each (also printed on stderr).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Number of particles.
    pub particles: usize,
    /// 2 or 3.
    pub dimensions: u32,
    /// Effects that were on.
    pub effects: Vec<String>,
    /// Effects that were off, with the reason.
    pub effects_off: Vec<EffectOff>,
    /// Steps taken.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// The effect whose limit set dt.
    pub limiting_effect: String,
    /// The accuracy preset the numerics came from (`numerics.preset`; explicit fields override it).
    #[serde(default)]
    pub numerics_preset: crate::sim::preset::Preset,
    /// Wall-clock time of the run (s): the loop, from t = 0 to the end.
    pub wall_time_s: f64,
    /// Wall-clock time of the set-up before it (s): packing the drop, the first neighbour list
    /// and forces. Not in `wall_time_s`: for a large drop it is minutes of its own.
    #[serde(default)]
    pub setup_wall_time_s: f64,
    /// particles × steps / wall time.
    pub particle_steps_per_s: f64,
    /// (largest upward centre-of-mass velocity after the first wall contact / U₀)².
    pub restored_energy_ratio: f64,
    /// Largest upward centre-of-mass velocity after impact (m/s).
    pub max_upward_com_velocity_m_s: f64,
    /// Time of the first wall contact (s), null if none.
    pub impact_time_s: Option<f64>,
    /// Ejected particles (the rule of `sim::ejection`, shared with the video analysis).
    pub ejected_count: usize,
    /// What a side-view camera (looking along y) can count: the blobs of the particles'
    /// projection that the same rule calls ejected at the end of the run (`sim::ejection`, "the
    /// rule in projection").
    /// 2D runs lie in the x–z plane, so theirs is the rule on the run itself, by blobs.
    #[serde(default)]
    pub ejected_blobs_side: usize,
    /// The same for a camera looking up through the wall (along z); null for 2D runs.
    #[serde(default)]
    pub ejected_blobs_bottom: Option<usize>,
    /// At least one particle ejected.
    pub splashed: bool,
    /// When the first ejected particle last left the drop (s), null without a splash.
    pub first_ejection_time_s: Option<f64>,
    /// Not splashed and the centre of mass rose with (v/U₀)² ≥ observe::BOUNCE_RATIO.
    pub bounced: bool,
    /// Which ejection rule counted.
    pub ejection_rule: String,
    /// U₀ (m/s).
    pub impact_speed_m_s: f64,
    /// t₀ = r_p/U₀ (s).
    pub t0_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// St (null when μ = 0).
    pub stokes: Option<f64>,
    /// St_w (null when β μ = 0).
    pub wall_stokes: Option<f64>,
    /// We_p (null when σ = 0).
    pub particle_weber: Option<f64>,
    /// How the drop was packed.
    pub packing: PackingReport,
    /// Energies.
    pub energy: EnergyBudget,
    /// Neighbour-list builds.
    pub neighbour_builds: u64,
    /// Implicit solver statistics.
    pub solver: SolverStats,
    /// Where the time went.
    pub timing: Timing,
    /// Threads used.
    pub threads: usize,
    /// Seed.
    pub seed: u64,
}

/// A finished run in memory.
pub struct Outcome {
    /// The summary.
    pub summary: Summary,
    /// The timeseries rows.
    pub timeseries: Vec<Row>,
    /// The particles at the end.
    pub particles: Particles,
    /// States for the PNG pictures asked for in [`RunOptions::snapshot_times`].
    pub pictures: Vec<PictureState>,
    /// The film's states, when [`RunOptions::render`] asked for one.
    pub film: Option<FilmRecord>,
}

fn ok_status() -> String {
    "ok".into()
}

/// The warnings a run's solver statistics call for.
pub fn solver_warnings(s: &SolverStats, tolerance: f64, max_iterations: usize) -> Vec<String> {
    let mut w = Vec::new();
    if s.unconverged > 0 {
        w.push(format!(
            "{} of {} drag solves stopped at numerics.solver_max_iterations = {max_iterations} before \
             reaching numerics.solver_tolerance = {tolerance:e}: their velocities carry the residual left \
             (raise numerics.solver_max_iterations, or numerics.steps_per_contact for a shorter step \
             and a lighter drag load)",
            s.unconverged, s.solves
        ));
    }
    w
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The force model a scene asks for.
pub fn model_for(scene: &ResolvedScene, particles: &Particles) -> Model {
    let n = particles.len().max(1);
    let r_mean = particles.radius_m.iter().sum::<f64>() / n as f64;
    Model {
        dimensions: scene.dimensions,
        youngs_modulus_pa: scene.particle.youngs_modulus_pa,
        dry_damping: scene
            .has(Effect::DryRestitution)
            .then(|| dry_restitution::damping_for(scene.dry_limit.restitution)),
        lubrication: scene.has(Effect::Lubrication).then_some(LubricationModel {
            geometry: scene.lubrication_geometry,
            viscosity_pa_s: scene.liquid.viscosity_pa_s,
            wall_viscosity_pa_s: scene.wall.beta * scene.liquid.viscosity_pa_s,
            roughness_ratio: scene.particle.roughness_over_radius,
            cutoff_ratio: scene.numerics.lubrication_cutoff_over_radius,
            tolerance: scene.numerics.solver_tolerance,
            max_iterations: scene.numerics.solver_max_iterations,
            explicit_limit: scene.numerics.explicit_drag_limit,
            corrected_limit: scene.numerics.corrected_drag_limit,
            drag_after_kick: scene.numerics.drag_after_kick,
        }),
        gravity_m_s2: scene.has(Effect::Gravity).then_some(scene.gravity_m_s2),
        dt_s: scene.dt_s,
        skin_m: scene.numerics.neighbour_skin_over_radius * r_mean,
    }
}

/// Run a resolved scene in memory (snapshots go to `options.snapshot_dir` if given).
pub fn simulate(scene: &ResolvedScene, options: &RunOptions) -> Result<Outcome> {
    // The whole loop runs inside the pool: parallel loops called from a pool thread split work
    // directly instead of sending each one across threads, which dominated small drops.
    //
    // Called from a task of another rayon pool (a sweep running cases in parallel), the default
    // is one thread, since the caller already fills the cores; and the caller's worker waits on a
    // plain thread. A pool worker that waits for another pool's `install` steals its own pool's
    // tasks meanwhile, that is, starts other cases nested inside this one: every run's wall time
    // then included the runs nested in it, and far more runs than cores ran at once.
    let nested = rayon::current_thread_index().is_some();
    let threads = options.threads.unwrap_or_else(|| if nested { 1 } else { rayon::current_num_threads() });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Failed(format!("cannot start {threads} threads: {e}")))?;
    let run = || pool.install(|| simulate_here(scene, options, threads));
    if nested {
        std::thread::scope(|s| s.spawn(run).join()).unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    } else {
        run()
    }
}

/// Pack a scene's drop and set up its simulation at t = 0 (for benchmarks and callers that step
/// it themselves).
pub fn start(scene: &ResolvedScene) -> Result<(Simulation, PackingReport)> {
    let (particles, packing) = packing::pack(scene)?;
    let model = model_for(scene, &particles);
    let hooks = effects::hooks_for(scene, &particles);
    Ok((Simulation::new(model, particles, hooks), packing))
}

/// Σ m v_z (kg·m/s, summed in index order) and whether every velocity component is finite, in
/// one pass without a branch per particle (two passes, the second branching per component, were
/// 1.5 % of the whole `dry-3d` run): 0·c is ±0 for a finite c and NaN otherwise, so the sum of
/// those is 0 exactly when all are finite.
fn vertical_momentum_and_finite(velocity_m_s: &[Vector3<f64>], mass_kg: &[f64]) -> (f64, bool) {
    let (momentum_z, zero) = velocity_m_s
        .iter()
        .zip(mass_kg)
        .fold((0.0, 0.0), |(s, z), (v, m)| (s + v.z * m, z + (0.0 * v.x + 0.0 * v.y + 0.0 * v.z)));
    (momentum_z, zero == 0.0)
}

fn simulate_here(scene: &ResolvedScene, options: &RunOptions, threads: usize) -> Result<Outcome> {
    let setup_started = Instant::now();
    // Packing a large drop takes minutes before the first step: say so meanwhile.
    let packing_spinner = if options.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let spinner = indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
        spinner.set_message(format!("packing about {} particles", packing::expected_count(scene)));
        spinner.enable_steady_tick(std::time::Duration::from_millis(200));
        spinner
    };
    let started = start(scene);
    packing_spinner.finish_and_clear();
    let (mut sim, packing) = started?;
    let setup_wall_time_s = setup_started.elapsed().as_secs_f64();
    let steps = scene.steps();
    let n = sim.particles.len();
    let u0 = scene.drop.speed_m_s;
    let g = if scene.has(Effect::Gravity) { scene.gravity_m_s2 } else { 0.0 };
    let total_mass = sim.particles.total_mass_kg();
    let com_z0 = sim.particles.centre_of_mass_m().z;

    let progress = if options.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar =
            indicatif::ProgressBar::with_draw_target(Some(steps), indicatif::ProgressDrawTarget::stderr());
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} simulate [{bar:40}] {pos}/{len} steps {per_sec} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar
    };

    let mut rows = Vec::new();
    let mut snaps: Vec<(f64, String)> = Vec::new();
    if let Some(dir) = &options.snapshot_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    }
    let mut initial_energy = None;
    let mut max_err = 0.0_f64;
    let record = |sim: &Simulation, rows: &mut Vec<Row>| -> (f64, f64) {
        let o = sim.observe();
        let p = &sim.particles;
        let com = p.centre_of_mass_m();
        let vc = p.centre_of_mass_velocity_m_s();
        let l = p.angular_momentum_kg_m2_s();
        let gravity_work = total_mass * g * (com_z0 - com.z);
        let cols = sim.hook_columns();
        let col = |name: &str| cols.iter().find(|(n, _)| n == name).map_or(0.0, |c| c.1);
        let balance = o.kinetic_j + o.elastic_j + o.hook_j + sim.dissipated_j() - gravity_work;
        rows.push(Row {
            time_s: sim.time_s,
            com_z_m: com.z,
            com_vz_m_s: vc.z,
            kinetic_energy_j: o.kinetic_j,
            elastic_energy_j: o.elastic_j,
            hook_energy_j: o.hook_j,
            dissipated_energy_j: sim.dissipated_j(),
            gravity_work_j: gravity_work,
            energy_balance_j: balance,
            angular_momentum_x_kg_m2_s: l.x,
            angular_momentum_y_kg_m2_s: l.y,
            angular_momentum_z_kg_m2_s: l.z,
            contact_count: o.contacts,
            wall_contact_count: o.wall_contacts,
            max_overlap_over_radius: o.max_overlap_over_radius,
            surface_particle_count: col("surface_particle_count") as usize,
            bridge_count: col("bridge_count") as usize,
            capillary_energy_j: col("capillary_energy_j"),
        });
        (balance, gravity_work)
    };
    let snapshot = |sim: &Simulation, snaps: &mut Vec<(f64, String)>| -> Result<()> {
        if let Some(dir) = &options.snapshot_dir {
            let name = format!("step_{:08}.vtp", sim.steps);
            vtp::write_snapshot(&dir.join(&name), &sim.particles)?;
            snaps.push((sim.time_s, name));
        }
        Ok(())
    };

    let started = Instant::now();
    let (b0, _) = record(&sim, &mut rows);
    initial_energy.get_or_insert(b0);
    let e0 = b0;
    let snap_every = if scene.snapshot_interval_s > 0.0 && options.snapshot_dir.is_some() {
        Some(((scene.snapshot_interval_s / scene.dt_s).round() as u64).max(1))
    } else {
        None
    };
    if snap_every.is_some() {
        snapshot(&sim, &mut snaps)?;
    }
    let row_every = ((scene.output_interval_s / scene.dt_s).round() as u64).max(1);
    let mut impact_time = None;
    let mut max_up = 0.0_f64;
    let picture_times = match &options.snapshot_times {
        Some(t) => render::parse_snapshot_times(t, scene.t0_s)?,
        None => Vec::new(),
    };
    let mut pictures = Vec::new();
    let mut next_picture = 0;
    let take_pictures = |sim: &Simulation, next: &mut usize, pictures: &mut Vec<PictureState>, last: bool| {
        while *next < picture_times.len() && (sim.time_s >= picture_times[*next] - 0.5 * scene.dt_s || last) {
            let p = &sim.particles;
            pictures.push(PictureState {
                time_s: sim.time_s,
                positions: xyz_of(p),
                velocities: p.velocity_m_s.iter().map(|v| [v.x, v.y, v.z]).collect(),
            });
            *next += 1;
        }
    };
    take_pictures(&sim, &mut next_picture, &mut pictures, false);
    let mut film = match &options.render {
        Some(r) => Some(start_film(scene, &sim.particles, r)?),
        None => None,
    };
    let frame_dt = options.render.as_ref().map_or(f64::INFINITY, |r| 1.0 / r.fps);
    let mut next_frame = 1u64;
    // The splash rule, observed at every timeseries row (as a camera sees a run frame by frame).
    let rule = EjectionRule::default();
    let mut tracker = EjectionTracker::new(n, scene.dimensions as usize, rule);
    let observe_ejection = |sim: &Simulation, tracker: &mut EjectionTracker| {
        let p = &sim.particles;
        let x: Vec<[f64; 3]> = p.position_m.iter().map(|v| [v.x, v.y, v.z]).collect();
        let v: Vec<[f64; 3]> = p.velocity_m_s.iter().map(|v| [v.x, v.y, v.z]).collect();
        tracker.observe(sim.time_s, &x, &v, &p.radius_m);
    };
    observe_ejection(&sim, &mut tracker);
    // The loop's passes on the run's threads (`team.rs`: workers that spin between passes);
    // packing above used rayon's pool, which the spinning workers would have slowed.
    let (looped, team_note) = team::install(threads, || -> Result<()> {
        for _ in 0..steps {
            sim.step();
            let p = &sim.particles;
            if impact_time.is_none() && p.position_m.iter().zip(&p.radius_m).any(|(x, r)| x.z < *r) {
                impact_time = Some(sim.time_s);
            }
            let (momentum_z, finite) = vertical_momentum_and_finite(&p.velocity_m_s, &p.mass_kg);
            if impact_time.is_some() {
                max_up = max_up.max(momentum_z / total_mass);
            }
            if !finite {
                return Err(Error::Failed(format!("the simulation went non-finite at step {}", sim.steps)));
            }
            let t = Instant::now();
            take_pictures(&sim, &mut next_picture, &mut pictures, sim.steps == steps);
            if let Some(f) = film.as_mut() {
                // Label the state with the frame time it stands for (it is at most dt later).
                while sim.time_s >= next_frame as f64 * frame_dt {
                    f.states.push(render::RecordedState {
                        time_s: next_frame as f64 * frame_dt,
                        positions: xyz_of(&sim.particles),
                    });
                    next_frame += 1;
                }
            }
            sim.timing.output_s += t.elapsed().as_secs_f64();
            let due_row = sim.steps % row_every == 0 || sim.steps == steps;
            let due_snap = snap_every.is_some_and(|k| sim.steps % k == 0 || sim.steps == steps);
            if due_row || due_snap {
                let t = Instant::now();
                if due_row {
                    let (b, w) = record(&sim, &mut rows);
                    observe_ejection(&sim, &mut tracker);
                    max_err = max_err.max((b - e0).abs() / (e0.abs() + w.abs()).max(f64::MIN_POSITIVE));
                }
                if due_snap {
                    snapshot(&sim, &mut snaps)?;
                }
                sim.timing.output_s += t.elapsed().as_secs_f64();
            }
            if sim.steps % 256 == 0 {
                progress.set_position(sim.steps);
            }
        }
        Ok(())
    });
    if let (Some(note), false) = (&team_note, options.quiet) {
        eprintln!("warning: {note}");
    }
    looped?;
    progress.finish_and_clear();
    if let Some(dir) = &options.snapshot_dir {
        if !snaps.is_empty() {
            vtp::write_collection(&dir.join("snapshots.pvd"), &snaps)?;
        }
    }
    // Beside the splash rule's particle count, what a camera can count: the same rule on the
    // projections of a side view and, in 3D, a bottom view. Its blob count depends on the last state alone (a blob is ejected
    // when it is apart from the main blob and moving away at the end; the history only dates
    // the ejections), so it is observed once, at the end, not at every row: a projected
    // observation costs about twice the 3D one (`benches/capillary.rs`).
    let t = Instant::now();
    let projected_blobs = |view: View| {
        let mut projected = EjectionTracker::projected(n, rule, view);
        observe_ejection(&sim, &mut projected);
        projected.summary().ejected_clusters
    };
    let blobs_side = projected_blobs(View::Side);
    let blobs_bottom = (scene.dimensions == 3).then(|| projected_blobs(View::Bottom));
    sim.timing.output_s += t.elapsed().as_secs_f64();
    let wall_time_s = started.elapsed().as_secs_f64();
    let last = rows.last().cloned().expect("at least the first row");
    let ejection = tracker.summary();
    let ejected = ejection.ejected_count;
    let restored = (max_up / u0).powi(2);
    let n_num = &scene.numbers;
    let warnings =
        solver_warnings(&sim.solver, scene.numerics.solver_tolerance, scene.numerics.solver_max_iterations);
    let summary = Summary {
        status: if warnings.is_empty() { ok_status() } else { "warnings".into() },
        warnings,
        particles: n,
        dimensions: scene.dimensions,
        effects: scene.effects_on(),
        effects_off: scene
            .effects
            .iter()
            .filter(|d| !d.on)
            .map(|d| EffectOff { effect: d.effect.name().into(), reason: d.reason.clone() })
            .collect(),
        steps: sim.steps,
        dt_s: scene.dt_s,
        limiting_effect: scene.limiting_effect.clone(),
        numerics_preset: scene.numerics.preset,
        wall_time_s,
        setup_wall_time_s,
        particle_steps_per_s: n as f64 * sim.steps as f64 / wall_time_s.max(1e-9),
        restored_energy_ratio: restored,
        max_upward_com_velocity_m_s: max_up,
        impact_time_s: impact_time,
        ejected_count: ejected,
        ejected_blobs_side: blobs_side,
        ejected_blobs_bottom: blobs_bottom,
        splashed: ejection.splashed,
        first_ejection_time_s: ejection.first_ejection_time_s,
        bounced: ejected == 0 && restored >= observe::BOUNCE_RATIO,
        ejection_rule: format!(
            "outside the main cluster (links: gap < {} r), moving away from it, not back by the end \
             (sim::ejection, observed at every timeseries row); ejected_blobs_*: the same on the side and \
             bottom projections at the end, by blobs",
            rule.contact_gap_over_r
        ),
        impact_speed_m_s: u0,
        t0_s: scene.t0_s,
        duration_s: sim.time_s,
        stokes: finite(n_num.stokes),
        wall_stokes: finite(n_num.wall_stokes),
        particle_weber: finite(n_num.particle_weber),
        packing,
        energy: EnergyBudget {
            initial_j: e0,
            final_kinetic_j: last.kinetic_energy_j,
            final_elastic_j: last.elastic_energy_j,
            dissipated_dashpot_j: sim.dissipated_dashpot_j,
            dissipated_lubrication_j: sim.dissipated_lubrication_j,
            dissipated_bridge_formation_j: sim.dissipated_hooks_j(),
            final_capillary_j: last.capillary_energy_j,
            gravity_work_j: last.gravity_work_j,
            max_balance_error_ratio: max_err,
        },
        neighbour_builds: sim.neighbours.builds,
        solver: sim.solver.clone(),
        timing: sim.timing.clone(),
        threads,
        seed: scene.seed,
    };
    Ok(Outcome { summary, timeseries: rows, particles: sim.particles, pictures, film })
}

/// Size and place the camera for a run and record the free-fall lead-in before t = 0.
fn start_film(scene: &ResolvedScene, particles: &Particles, r: &RenderOptions) -> Result<FilmRecord> {
    if scene.dimensions == 2 && r.view == View::Bottom {
        return Err(Error::usage("--render", "a 2D run has no bottom view: use --render side"));
    }
    if !(r.fps.is_finite() && r.fps > 0.0) {
        return Err(Error::usage("--render-fps", "expected a positive frame rate"));
    }
    if !(r.um_per_px.is_finite() && r.um_per_px > 0.0) {
        return Err(Error::usage("--render-um-per-px", "expected a positive scale"));
    }
    let vertical = render::VERTICAL_AXIS;
    let m_per_px = r.um_per_px * 1e-6;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (x, rad) in particles.position_m.iter().zip(&particles.radius_m) {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k] - rad);
            hi[k] = hi[k].max(x[k] + rad);
        }
    }
    let diameter_m = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let d_px = diameter_m / m_per_px;
    let round16 = |v: f64| ((v / 16.0).ceil() as u32 * 16).clamp(64, 4096);
    let (w, h) = r.size_px.unwrap_or(match r.view {
        View::Side => (round16(3.5 * d_px), round16(2.6 * d_px)),
        View::Bottom => (round16(3.5 * d_px), round16(3.5 * d_px)),
    });
    let mut camera = SynthCamera::new(r.view, w, h);
    camera.fps = r.fps;
    camera.um_per_px = r.um_per_px;
    camera.check(Path::new("--render"))?;
    let settings = render::FilmSettings { camera: camera.clone(), centre_x_px: None, centre_y_px: None };
    // Lead-in: how long before t = 0 the drop enters the view, plus the background frames.
    let u0 = scene.drop.speed_m_s;
    let g = if scene.has(Effect::Gravity) { scene.gravity_m_s2 } else { 0.0 };
    let bottom_m = lo[vertical];
    let enter_gap_m = match r.view {
        // The drop's lowest point above the frame's top edge.
        View::Side => camera.plate_y_px * m_per_px - bottom_m,
        View::Bottom => 4.0 * 0.5 * diameter_m,
    }
    .max(0.0);
    // How long before t = 0 the drop was that gap higher: u₀ τ − g τ²/2 = gap.
    let disc = u0 * u0 - 2.0 * g * enter_gap_m;
    if disc < 0.0 {
        return Err(Error::usage(
            "--render",
            format!(
                "the drop fell from only U₀²/2g = {:.3e} m above the plate, less than the {:.3e} m the \
                 camera needs to show it arriving: use a smaller frame, a coarser --render-um-per-px \
                 or a faster drop",
                u0 * u0 / (2.0 * g),
                enter_gap_m
            ),
        ));
    }
    let t_enter = if g > 0.0 { (u0 - disc.sqrt()) / g } else { enter_gap_m / u0 };
    let frames_before = (t_enter * r.fps).ceil() as u64 + r.background_frames as u64;
    let x0 = xyz_of(particles);
    let mut states = Vec::with_capacity(frames_before as usize + 1);
    for k in (1..=frames_before).rev() {
        let t = -(k as f64) / r.fps;
        // Free fall continued backwards: height z0 − U₀ t − g t²/2 for t < 0.
        let lift = -u0 * t - 0.5 * g * t * t;
        let visible = r.view == View::Side || bottom_m + lift <= enter_gap_m;
        let positions = if visible {
            x0.iter()
                .map(|p| {
                    let mut q = *p;
                    q[vertical] += lift;
                    q
                })
                .collect()
        } else {
            // Out of the bottom camera's depth of view: nothing in front of the lens.
            Vec::new()
        };
        states.push(render::RecordedState { time_s: t, positions });
    }
    states.push(render::RecordedState { time_s: 0.0, positions: x0 });
    Ok(FilmRecord { settings, states, radii: particles.radius_m.clone() })
}

fn xyz_of(p: &Particles) -> Vec<[f64; 3]> {
    p.position_m.iter().map(|v| [v.x, v.y, v.z]).collect()
}

/// Write the timeseries as CSV (columns as [`Row`]'s fields, units in the names).
pub fn write_timeseries(path: &Path, rows: &[Row]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).map_err(|e| Error::Failed(e.to_string()))?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Failed(e.to_string()))?;
    write_atomic(path, &bytes)
}

/// Load, run and write a scene file: `out_dir/summary.json`, `timeseries.csv`, `scene.json`
/// (the scene as resolved) and `snapshots/` (VTP). The folder is staged and swapped in whole
/// (`fsutil::StagedDir`) when the run succeeded; an existing `out_dir` must be an earlier
/// output (it holds `summary.json`) or empty.
pub fn run_scene_file(
    scene_path: &Path,
    overrides: &[Override],
    out_dir: &Path,
    options: &RunOptions,
) -> Result<Summary> {
    let materials = Materials::with_user_file(options.materials.as_deref())?;
    let scene = scene::load_scene(scene_path, overrides, &materials)?;
    let mut inputs = vec![scene_path];
    inputs.extend(options.materials.as_deref());
    let staged = StagedDir::replacing(out_dir, "summary.json", &inputs)?;
    let summary = run_scene_into(&scene, staged.path(), options)?;
    staged.commit()?;
    Ok(summary)
}

/// Run a resolved scene and write its outputs straight into the existing folder `dir`, for a
/// caller that stages the folder itself (a sweep's case).
pub fn run_scene_into(scene: &ResolvedScene, dir: &Path, options: &RunOptions) -> Result<Summary> {
    let mut opts = options.clone();
    opts.snapshot_dir = Some(dir.join("snapshots"));
    let outcome = simulate(scene, &opts)?;
    let t = Instant::now();
    write_pictures(scene, &outcome, &dir.join("pictures"))?;
    if let (Some(f), Some(r)) = (&outcome.film, &options.render) {
        write_film(f, scene.dimensions as usize, &dir.join(&r.file_name))?;
    }
    write_timeseries(&dir.join("timeseries.csv"), &outcome.timeseries)?;
    write_json_atomic(&dir.join("scene.json"), scene)?;
    let mut summary = outcome.summary;
    summary.timing.output_s += t.elapsed().as_secs_f64();
    write_json_atomic(&dir.join("summary.json"), &summary)?;
    Ok(summary)
}

/// Write the run's pictures as `dir/t_<t/t0>.png` (coloured by vertical velocity, clipped at
/// ±0.1 U₀, one view box for all so they compare); nothing when none were asked for.
pub fn write_pictures(scene: &ResolvedScene, outcome: &Outcome, dir: &Path) -> Result<()> {
    if outcome.pictures.is_empty() {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let dims = scene.dimensions as usize;
    let radii = &outcome.particles.radius_m;
    // One box around every picture's particles (and the wall).
    let vertical = render::VERTICAL_AXIS;
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, 0.0_f64, f64::NEG_INFINITY];
    for p in &outcome.pictures {
        for (x, r) in p.positions.iter().zip(radii) {
            b[0] = b[0].min(x[0] - r);
            b[1] = b[1].max(x[0] + r);
            b[2] = b[2].min(x[vertical] - r);
            b[3] = b[3].max(x[vertical] + r);
        }
    }
    let margin = 0.05 * (b[1] - b[0]).max(b[3] - b[2]);
    let style = render::SnapshotStyle {
        view_box_m: Some([b[0] - margin, b[1] + margin, b[2] - margin, b[3] + margin]),
        ..render::SnapshotStyle::default()
    };
    for p in &outcome.pictures {
        let label = format!("t/t0 = {:.2}", p.time_s / scene.t0_s);
        let input = render::SnapshotInput {
            positions: &p.positions,
            radii,
            velocities: &p.velocities,
            dimensions: dims,
            impact_speed_m_s: scene.drop.speed_m_s,
            wall_height_m: Some(0.0),
            label: &label,
        };
        let img = render::render_snapshot(&input, &style);
        render::write_png(&dir.join(format!("t_{:08.3}.png", p.time_s / scene.t0_s)), &img)?;
    }
    Ok(())
}

/// Write a run's film: the video at `path` (format from the extension, see
/// [`crate::video::VideoFormat::from_path`]) and its truth table beside it
/// (`<stem>_truth.csv`: every particle's true centre in every frame, in pixels).
pub fn write_film(film: &FilmRecord, dimensions: usize, path: &Path) -> Result<()> {
    use crate::video::FrameSource;
    let video = film.video(dimensions)?;
    let info = video.info().clone();
    let frames = (0..info.frame_count).map(|i| video.render(i));
    crate::video::write_video(path, crate::video::VideoFormat::from_path(path), &info, frames)?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
    video.write_truth_csv(&path.with_file_name(format!("{stem}_truth.csv")))
}

/// The LAMMPS-style end-of-run block: loop time, steps, particle-steps/s and the share of each stage.
pub fn end_of_run_block(s: &Summary) -> String {
    use std::fmt::Write;
    let t = &s.timing;
    let total = t.total_s().max(1e-12);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Loop time of {:.4} on {} threads for {} steps with {} particles",
        s.wall_time_s, s.threads, s.steps, s.particles
    );
    let _ = writeln!(
        o,
        "Performance: {:.4e} particle-steps/s, {:.1} steps/s, dt = {:.4e} s ({})",
        s.particle_steps_per_s,
        s.steps as f64 / s.wall_time_s.max(1e-12),
        s.dt_s,
        s.limiting_effect
    );
    let _ = writeln!(
        o,
        "Setup time of {:.4}: packing ({} sweeps), the first neighbour list and forces",
        s.setup_wall_time_s, s.packing.sweeps
    );
    let _ = writeln!(o, "Section     |  time (s)  | %total");
    let _ = writeln!(o, "------------+------------+-------");
    for (name, v) in [
        ("Forces", t.forces_s),
        ("Lubrication", t.lubrication_s),
        ("Neighbours", t.neighbours_s),
        ("Integration", t.integration_s),
        ("Output", t.output_s),
    ] {
        let _ = writeln!(o, "{name:<11} | {v:>10.4} | {:>5.1}", 100.0 * v / total);
    }
    let _ = writeln!(o, "Neighbour list builds = {}", s.neighbour_builds);
    if s.solver.explicit_steps > 0 {
        let _ = writeln!(
            o,
            "Explicit lubrication: {} steps, {} of them corrected for coupling (drag load dt·λ at most {:.3})",
            s.solver.explicit_steps, s.solver.corrected_steps, s.solver.largest_drag_load
        );
    }
    if s.solver.solves > 0 {
        let _ = writeln!(
            o,
            "Implicit lubrication: {} solves, {:.2} iterations each on average, at most {}, {} unconverged",
            s.solver.solves,
            s.solver.iterations as f64 / s.solver.solves as f64,
            s.solver.max_iterations,
            s.solver.unconverged
        );
    }
    let _ = writeln!(
        o,
        "Energy balance: largest error {:.3e} of the initial energy; effects on: {}",
        s.energy.max_balance_error_ratio,
        s.effects.join(", ")
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertical_momentum_sums_in_order_and_flags_any_nonfinite_component() {
        let v =
            vec![Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.0, 3.0, -1.25), Vector3::new(1e300, 0.0, 2.0)];
        let m = [2.0, 4.0, 0.5];
        let (p, finite) = vertical_momentum_and_finite(&v, &m);
        assert!(finite);
        assert_eq!(p, 2.0 * 0.5 + 4.0 * -1.25 + 0.5 * 2.0);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for k in 0..3 {
                let mut w = v.clone();
                w[1][k] = bad;
                assert!(!vertical_momentum_and_finite(&w, &m).1, "{bad} in component {k}");
            }
        }
        assert_eq!(vertical_momentum_and_finite(&[], &[]), (0.0, true));
    }
}
