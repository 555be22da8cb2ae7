//! Running a scene: pack the drop, build the model from the effects that are on, step, record the
//! timeseries and snapshots, and summarise.
//!
//! - this file: the run loop ([`simulate`], [`run_scene_file`]) and the options;
//! - [`progress`]: what the loop reports to the caller's callback, which may stop it;
//! - [`record`]: the timeseries rows and the energy balance;
//! - [`film`] and [`pictures`]: what is filmed through the synthetic camera and pictured as PNGs;
//! - [`summary`]: `summary.json` and the end-of-run block.

pub mod film;
pub mod pictures;
pub mod progress;
pub mod record;
pub mod summary;

pub use film::{write_film, FilmRecord, RenderOptions};
pub use pictures::{write_pictures, PictureState};
pub use progress::{no_progress, Progress, ProgressFn, PROGRESS_INTERVAL_STEPS};
pub use record::write_timeseries;
pub use summary::{end_of_run_block, solver_warnings, EffectOff, EnergyBudget, Summary};

use film::start_film;
use pictures::xyz_of;
use record::Recorder;
use summary::{finite, ok_status};

use crate::config::Override;
use crate::error::{Error, Result};
use crate::fsutil::{write_json_atomic, StagedDir};
use crate::materials::Materials;
use crate::sim::effects::{self, dry_restitution, Effect};
use crate::sim::ejection::{EjectionRule, EjectionTracker};
use crate::sim::escapes::{write_escapes, Escape, EscapeLog};
use crate::sim::integrate::{LubricationModel, Model, Simulation};
use crate::sim::observe::{self, Row};
use crate::sim::overlap_limits::{self, DeepestContact};
use crate::sim::packing::{self, PackingReport};
use crate::sim::particles::Particles;
use crate::sim::render;
use crate::sim::scene::{self, ResolvedScene};
use crate::sim::team;
use crate::sim::vtp;
use crate::view::View;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run (not what: that is the scene).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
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
    /// Film the run through the synthetic camera: [`run_scene_file`] writes the
    /// video and its truth table; [`simulate`] keeps the frames' states in [`Outcome::film`].
    pub render: Option<RenderOptions>,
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
    /// The ejected particles, where each came from (`sim::escapes`; `escapes.csv`).
    pub escapes: Vec<Escape>,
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
            numerics: scene.numerics.clone(),
        }),
        gravity_m_s2: scene.has(Effect::Gravity).then_some(scene.gravity_m_s2),
        dt_s: scene.dt_s,
        skin_m: scene.numerics.neighbour_skin_over_radius * r_mean,
    }
}

/// Run a resolved scene in memory (snapshots go to `options.snapshot_dir` if given), reporting
/// nothing.
pub fn simulate(scene: &ResolvedScene, options: &RunOptions) -> Result<Outcome> {
    simulate_with_progress(scene, options, &mut no_progress)
}

/// Pictures asked for after the run's end are refused before it starts, rather than taken
/// silently at the end.
fn check_picture_times(times_s: &[f64], scene: &ResolvedScene) -> Result<()> {
    let end_t0 = scene.duration_s / scene.t0_s;
    match times_s.iter().find(|&&t| t > scene.duration_s + 0.5 * scene.dt_s) {
        Some(&t) => Err(Error::usage(
            "snapshot_times",
            format!(
                "{} t₀ is after the run's end at {} t₀ (run.duration_t0): give times from 0 to {} t₀, \
                 or lengthen the run",
                crate::readable::short(t / scene.t0_s, 4),
                crate::readable::short(end_t0, 4),
                crate::readable::short(end_t0, 4)
            ),
        )),
        None => Ok(()),
    }
}

/// [`simulate`], reporting its progress to `progress`, which may stop it ([`ProgressFn`]).
pub fn simulate_with_progress(
    scene: &ResolvedScene,
    options: &RunOptions,
    progress: &mut ProgressFn,
) -> Result<Outcome> {
    // The whole loop runs inside the pool: parallel loops called from a pool thread split work
    // directly instead of sending each one across threads, which dominated small drops.
    //
    // Called from a task of another rayon pool (a sweep running cases in parallel), the default
    // is one thread, since the caller already fills the cores; and the caller's worker waits on a
    // plain thread. A pool worker that waits for another pool's `install` steals its own pool's
    // tasks meanwhile, that is, starts other cases nested inside this one: every run's wall time
    // then included the runs nested in it, and far more runs than cores ran at once.
    if let Some(t) = &options.snapshot_times {
        check_picture_times(&render::parse_snapshot_times(t, scene.t0_s)?, scene)?;
    }
    let nested = rayon::current_thread_index().is_some();
    let threads = options.threads.unwrap_or_else(|| if nested { 1 } else { rayon::current_num_threads() });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Failed(format!("cannot start {threads} threads: {e}")))?;
    let mut run = || pool.install(|| simulate_here(scene, options, threads, progress));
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

/// The deepest overlap of a particle with the wall, over its radius (≤ 0 while none touches it):
/// one pass over the positions each step, which also dates the impact.
fn deepest_wall_overlap_over_radius(position_m: &[Vector3<f64>], radius_m: &[f64]) -> f64 {
    position_m.iter().zip(radius_m).fold(f64::NEG_INFINITY, |d, (x, r)| d.max(1.0 - x.z / r))
}

/// The capillary effect's surface flags and bridges, if it is on.
fn bridge_view(sim: &Simulation) -> Option<effects::BridgeView<'_>> {
    sim.hooks.iter().find_map(|h| h.bridge_view())
}

fn simulate_here(
    scene: &ResolvedScene,
    options: &RunOptions,
    threads: usize,
    progress: &mut ProgressFn,
) -> Result<Outcome> {
    let steps = scene.steps();
    let interrupted = |step| Error::Interrupted { step, steps };
    let setup_started = Instant::now();
    if progress(&Progress::Packing { expected_particles: packing::expected_count(scene) }).is_break() {
        return Err(interrupted(0));
    }
    let (mut sim, packing) = start(scene)?;
    let setup_wall_time_s = setup_started.elapsed().as_secs_f64();
    let n = sim.particles.len();
    let u0 = scene.drop.impact_speed_m_s;
    let g = if scene.has(Effect::Gravity) { scene.gravity_m_s2 } else { 0.0 };
    let total_mass = sim.particles.total_mass_kg();
    let com_z0 = sim.particles.centre_of_mass_m().z;
    if progress(&Progress::Stepping { step: 0, steps }).is_break() {
        return Err(interrupted(0));
    }

    let mut rows = Vec::new();
    let mut snaps: Vec<(f64, String)> = Vec::new();
    if let Some(dir) = &options.snapshot_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    }
    let mut max_err = 0.0_f64;
    let recorder = Recorder { total_mass_kg: total_mass, g_m_s2: g, com_z0_m: com_z0 };
    let record = |sim: &Simulation, rows: &mut Vec<Row>| recorder.record(sim, rows);
    let snapshot = |sim: &Simulation, snaps: &mut Vec<(f64, String)>| -> Result<()> {
        if let Some(dir) = &options.snapshot_dir {
            let name = format!("step_{:08}.vtp", sim.steps);
            vtp::write_snapshot(&dir.join(&name), &sim.particles, sim.time_s)?;
            snaps.push((sim.time_s, name));
        }
        Ok(())
    };

    let started = Instant::now();
    let (e0, _) = record(&sim, &mut rows);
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
    // The deepest contact: with the wall at every step (a particle sinking through it is stopped
    // at once), between particles too at every timeseries row.
    let mut deepest = DeepestContact::default();
    deepest.meet(rows[0].max_overlap_over_radius, 0.0);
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
    // Where the ejected particles come from (`sim::escapes`), observed with the splash rule.
    let mut escapes = EscapeLog::new(&xyz_of(&sim.particles), &sim.particles.radius_m, bridge_view(&sim));
    escapes.observe(sim.time_s, &tracker, bridge_view(&sim));
    // The loop's passes on the run's threads (`team.rs`: workers that spin between passes);
    // packing above used rayon's pool, which the spinning workers would have slowed.
    let (looped, team_note) = team::install(threads, || -> Result<()> {
        for _ in 0..steps {
            sim.step();
            let p = &sim.particles;
            let wall_overlap = deepest_wall_overlap_over_radius(&p.position_m, &p.radius_m);
            if impact_time.is_none() && wall_overlap > 0.0 {
                impact_time = Some(sim.time_s);
            }
            if let Some(e) = overlap_limits::passed_through_error(
                wall_overlap,
                "with the wall",
                sim.time_s,
                scene.t0_s,
                sim.steps,
            ) {
                return Err(e);
            }
            deepest.meet(wall_overlap, sim.time_s);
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
                    let overlap = rows.last().map_or(0.0, |r| r.max_overlap_over_radius);
                    if let Some(e) = overlap_limits::passed_through_error(
                        overlap,
                        "in the drop or with the wall",
                        sim.time_s,
                        scene.t0_s,
                        sim.steps,
                    ) {
                        return Err(e);
                    }
                    deepest.meet(overlap, sim.time_s);
                    observe_ejection(&sim, &mut tracker);
                    escapes.observe(sim.time_s, &tracker, bridge_view(&sim));
                    max_err = max_err.max((b - e0).abs() / (e0.abs() + w.abs()).max(f64::MIN_POSITIVE));
                }
                if due_snap {
                    snapshot(&sim, &mut snaps)?;
                }
                sim.timing.output_s += t.elapsed().as_secs_f64();
            }
            if (sim.steps % PROGRESS_INTERVAL_STEPS == 0 || sim.steps == steps)
                && progress(&Progress::Stepping { step: sim.steps, steps }).is_break()
            {
                return Err(interrupted(sim.steps));
            }
        }
        Ok(())
    });
    if let Err(e) = looped {
        // Nothing half-written: the snapshots of a run that did not finish go.
        if let Some(dir) = &options.snapshot_dir {
            for (_, name) in &snaps {
                let _ = std::fs::remove_file(dir.join(name));
            }
        }
        return Err(e);
    }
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
    let (escape_tally, escapes) = escapes.report(
        &tracker,
        &xyz_of(&sim.particles),
        &sim.particles.velocity_m_s.iter().map(|v| [v.x, v.y, v.z]).collect::<Vec<_>>(),
        &sim.particles.radius_m,
        scene.t0_s,
        u0,
    );
    let restored = (max_up / u0).powi(2);
    let n_num = &scene.numbers;
    let mut warnings =
        solver_warnings(&sim.solver, scene.numerics.solver_tolerance, scene.numerics.solver_max_iterations);
    warnings.extend(deepest.warning(scene.t0_s));
    let summary = Summary {
        status: if warnings.is_empty() { ok_status() } else { "warnings".into() },
        warnings,
        notes: team_note.into_iter().collect(),
        old_names: scene.notes.clone(),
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
        escapes: escape_tally,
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
    Ok(Outcome { summary, timeseries: rows, particles: sim.particles, pictures, film, escapes })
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
    run_scene_file_with_progress(scene_path, overrides, out_dir, options, &mut no_progress)
}

/// [`run_scene_file`], reporting the run's progress to `progress`, which may stop it: then the
/// staged folder is removed and `out_dir` left as it was ([`ProgressFn`]).
pub fn run_scene_file_with_progress(
    scene_path: &Path,
    overrides: &[Override],
    out_dir: &Path,
    options: &RunOptions,
    progress: &mut ProgressFn,
) -> Result<Summary> {
    let materials = Materials::with_user_file(options.materials.as_deref())?;
    let scene = scene::load_scene(scene_path, overrides, &materials)?;
    let mut inputs = vec![scene_path];
    inputs.extend(options.materials.as_deref());
    let staged = StagedDir::replacing(out_dir, "summary.json", &inputs)?;
    let summary = run_scene_into_with_progress(&scene, staged.path(), options, progress)?;
    staged.commit()?;
    Ok(summary)
}

/// Run a resolved scene and write its outputs straight into the existing folder `dir`, for a
/// caller that stages the folder itself (a sweep's case).
pub fn run_scene_into(scene: &ResolvedScene, dir: &Path, options: &RunOptions) -> Result<Summary> {
    run_scene_into_with_progress(scene, dir, options, &mut no_progress)
}

/// [`run_scene_into`], reporting the run's progress to `progress` ([`ProgressFn`]).
pub fn run_scene_into_with_progress(
    scene: &ResolvedScene,
    dir: &Path,
    options: &RunOptions,
    progress: &mut ProgressFn,
) -> Result<Summary> {
    let mut opts = options.clone();
    opts.snapshot_dir = Some(dir.join("snapshots"));
    let mut outcome = simulate_with_progress(scene, &opts, progress)?;
    write_outputs(scene, &mut outcome, dir, options)?;
    Ok(outcome.summary)
}

/// Write a finished run's outputs into `dir`: its pictures, its film (when `options.render`
/// asks for one), `timeseries.csv`, `scene.json` and, last, `summary.json`, whose output time
/// then includes this writing.
pub fn write_outputs(
    scene: &ResolvedScene,
    outcome: &mut Outcome,
    dir: &Path,
    options: &RunOptions,
) -> Result<()> {
    let t = Instant::now();
    write_pictures(scene, outcome, &dir.join("pictures"))?;
    if let (Some(f), Some(r)) = (&outcome.film, &options.render) {
        write_film(f, scene.dimensions as usize, &dir.join(&r.file_name))?;
    }
    write_timeseries(&dir.join("timeseries.csv"), &outcome.timeseries)?;
    write_escapes(&dir.join("escapes.csv"), &outcome.escapes)?;
    write_json_atomic(&dir.join("scene.json"), scene)?;
    outcome.summary.timing.output_s += t.elapsed().as_secs_f64();
    write_json_atomic(&dir.join("summary.json"), &outcome.summary)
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
