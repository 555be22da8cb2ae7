//! The demo's simulated impacts: a few small drops run with the particle simulator, and a small
//! sweep through the sweep mechanism, written as run folders the comparison report reads.
//!
//! Run folders here hold `summary.json` and `timeseries.csv` only (no snapshots, no scene with
//! absolute paths), and the summary leaves out the wall times (`wall_time_s`, `setup_wall_time_s`,
//! `particle_steps_per_s`, `timing`, `threads`) so that the demo writes the same bits on every
//! run; the wall times go to the demo's `timings.json` (not committed). The sweep's case records
//! (`case.json`) leave out their wall time likewise. The summary gains what the report needs
//! to label a run and the simulator's summary does not carry: `particle`, `liquid`,
//! `wall_drag_beta`, and `stokes = "inf"` for a dry run (no liquid: St is infinite).

use crate::config::Override;
use crate::error::{Error, Result};
use crate::fsutil::{write_atomic, write_json_atomic};
use crate::materials::Materials;
use crate::sim::run::{simulate, write_timeseries, Outcome, RenderOptions, RunOptions, Summary};
use crate::sim::scene::{self, ResolvedScene};
use crate::study::demo_film::{self, FilmResult};
use crate::sweep::onset::WeberKnob;
use crate::sweep::sim_runner::SimRunner;
use crate::sweep::{self, CaseRunner, ImpactScales, RunSettings};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The shipped scenes the demo starts from, written beside its runs so the output says what ran.
pub const SCENES: [(&str, &str); 3] = [
    ("onset-water-3d", include_str!("../../data/scenes/onset-water-3d.toml")),
    ("wet-3d", include_str!("../../data/scenes/wet-3d.toml")),
    ("bounce-2d", include_str!("../../data/scenes/bounce-2d.toml")),
];

/// One simulated impact of the demo: a shipped scene and the overrides that make it small.
#[derive(Debug, Clone)]
pub struct SimCase {
    /// Run folder name.
    pub name: String,
    /// Which of [`SCENES`].
    pub scene: &'static str,
    /// `--set` overrides, as text.
    pub overrides: Vec<String>,
}

/// Overrides every demo run takes: no snapshots, a short run, a fixed seed.
fn small(duration_t0: f64, diameter_m: f64) -> Vec<String> {
    vec![
        format!("drop.diameter_m={diameter_m:e}"),
        format!("run.duration_t0={duration_t0}"),
        "run.snapshot_interval_t0=0".into(),
        "run.seed=1".into(),
    ]
}

/// Drop diameter of the 3D runs (m): about 190 P2 particles at φ = 0.59.
pub const DROP_3D_DIAMETER_M: f64 = 1.9e-3;
/// Disc diameter of the 2D runs (m): data/scenes/bounce-2d.toml's 2 mm, about 42 P2 particles at
/// φ = 0.8 (larger discs bounce at lower St: the map over St and D/d is `reports/bounce-2d`).
pub const DROP_2D_DIAMETER_M: f64 = 2.0e-3;
/// Stokes numbers and wall drags β of the 2D restored-energy runs: the paper's 2D figure shows
/// St = 0.25 (a bounce), St = 2 (all motion dissipated) and higher St (fragmentation).
pub const STOKES_2D: [f64; 3] = [0.25, 2.0, 20.0];
pub const BETAS_2D: [f64; 2] = [0.0, 0.1];
/// The splash: the calibration's drop (`onset-water-3d`, P2 in water with capillary bridges,
/// 2.0 mm, about 222 particles) at the α its 8-seed calibration fitted for We_p* = 14 on it
/// (`reports/calibration`: 50.8), hit at 2.0 m/s (We_p ≈ 29, twice the onset) and run 20 t₀ so
/// the ejecta fly clear: a few particles leave (seeds 1–3: 2, 4, 5), a real splash and not the
/// fragmentation of a dry drop (at 2.5 m/s, We_p ≈ 46, 23–67 of them leave).
pub const SPLASH_ALPHA: f64 = 50.8;
/// Impact speed of the splash (m/s).
pub const SPLASH_SPEED_M_S: f64 = 2.0;
/// Duration of the splash (t₀).
pub const SPLASH_DURATION_T0: f64 = 20.0;
/// Seed of the splash's packing.
pub const SPLASH_SEED: u64 = 2;
/// Impact speeds of the wet sweep (m/s).
pub const SWEEP_SPEEDS_M_S: [f64; 4] = [0.5, 1.0, 2.0, 3.0];

/// The demo's individual runs: a wet splash, a wet spread, and the 2D drop over St and β.
pub fn cases() -> Vec<SimCase> {
    let splash = vec![
        format!("capillary.alpha={SPLASH_ALPHA:?}"),
        format!("drop.impact_speed_m_s={SPLASH_SPEED_M_S:?}"),
        format!("run.duration_t0={SPLASH_DURATION_T0:?}"),
        "run.snapshot_interval_t0=0".into(),
        format!("run.seed={SPLASH_SEED}"),
    ];
    let mut out = vec![
        SimCase { name: "wet-3d-splash".into(), scene: "onset-water-3d", overrides: splash },
        SimCase { name: "wet-3d-spread".into(), scene: "wet-3d", overrides: small(15.0, DROP_3D_DIAMETER_M) },
    ];
    for &b in &BETAS_2D {
        for &st in &STOKES_2D {
            let mut o = small(30.0, DROP_2D_DIAMETER_M);
            o.push(format!("liquid.stokes={st}"));
            o.push(format!("wall.beta={b}"));
            out.push(SimCase { name: format!("bounce-2d-st{st}-beta{b}"), scene: "bounce-2d", overrides: o });
        }
    }
    out
}

/// The summary as the demo writes it: without wall times, with the labels the report needs.
pub fn report_summary(summary: &Summary, scene: &ResolvedScene) -> Result<Value> {
    let mut v = serde_json::to_value(summary).map_err(|e| Error::Failed(e.to_string()))?;
    let obj = v.as_object_mut().ok_or_else(|| Error::Failed("summary is not an object".into()))?;
    for key in ["wall_time_s", "setup_wall_time_s", "particle_steps_per_s", "timing", "threads"] {
        obj.remove(key);
    }
    if let Some(p) = &scene.particle.name {
        obj.insert("particle".into(), Value::from(p.clone()));
    }
    if let Some(l) = &scene.liquid.name {
        obj.insert("liquid".into(), Value::from(l.clone()));
    }
    if scene.liquid.present {
        obj.insert("wall_drag_beta".into(), Value::from(scene.wall.beta));
    } else if obj.get("stokes").is_none_or(Value::is_null) {
        // JSON has no infinity; the report reads "inf".
        obj.insert("stokes".into(), Value::from("inf"));
    }
    Ok(v)
}

/// Run a resolved scene into `out_dir` (which exists): summary and timeseries, no snapshots,
/// filmed when `render` says how (filming records positions only: the run is the same bits).
/// Returns the outcome (its summary with the wall time).
fn run_into(
    scene: &ResolvedScene,
    out_dir: &Path,
    threads: Option<usize>,
    render: Option<RenderOptions>,
) -> Result<Outcome> {
    let options = RunOptions { threads, render, ..Default::default() };
    let outcome = simulate(scene, &options)?;
    write_timeseries(&out_dir.join("timeseries.csv"), &outcome.timeseries)?;
    write_json_atomic(&out_dir.join("summary.json"), &report_summary(&outcome.summary, scene)?)?;
    Ok(outcome)
}

fn parse_overrides(texts: &[String]) -> Result<Vec<Override>> {
    texts.iter().map(|t| Override::parse(t)).collect()
}

/// A finished demo run.
#[derive(Debug, Clone)]
pub struct SimResult {
    pub case: SimCase,
    pub dir: PathBuf,
    pub summary: Summary,
}

/// The 2D run the demo shows as its bounce: the paper's St = 0.25, with no wall drag.
pub const BOUNCE_RUN: &str = "bounce-2d-st0.25-beta0";
/// The runs the demo films (a splash, a spread and a bounce).
pub const FILMED: [&str; 3] = ["wet-3d-splash", "wet-3d-spread", BOUNCE_RUN];

/// Write the shipped scenes into `dir/scenes/` and run every case of [`cases`] into `dir/NAME/`;
/// the runs of [`FILMED`] are also filmed and their films analysed into `film_dir/NAME/`
/// ([`demo_film::film_and_analyse`]).
pub fn run_cases(dir: &Path, film_dir: &Path) -> Result<(Vec<SimResult>, Vec<FilmResult>)> {
    let scenes = dir.join("scenes");
    std::fs::create_dir_all(&scenes).map_err(|e| Error::write(&scenes, e))?;
    for (name, text) in SCENES {
        write_atomic(&scenes.join(format!("{name}.toml")), text.as_bytes())?;
    }
    let materials = Materials::builtin();
    let mut out = vec![];
    let mut films = vec![];
    for case in cases() {
        let path = scenes.join(format!("{}.toml", case.scene));
        let scene = scene::load_scene(&path, &parse_overrides(&case.overrides)?, &materials)?;
        let run_dir = dir.join(&case.name);
        std::fs::create_dir_all(&run_dir).map_err(|e| Error::write(&run_dir, e))?;
        let render = FILMED.contains(&case.name.as_str()).then(|| demo_film::render_options(&scene));
        let outcome = run_into(&scene, &run_dir, None, render)?;
        if let Some(film) = &outcome.film {
            films.push(demo_film::film_and_analyse(
                &case.name,
                &scene,
                film,
                &outcome.summary,
                &outcome.timeseries,
                &film_dir.join(&case.name),
            )?);
        }
        out.push(SimResult { case, dir: run_dir, summary: outcome.summary });
    }
    Ok((out, films))
}

/// The simulator as a sweep's case runner, writing the demo's summary (no wall times, labels
/// for the report) and no snapshots. Everything else is [`SimRunner`]'s.
pub struct DemoSimRunner;

impl CaseRunner for DemoSimRunner {
    fn validate(&self, scene_path: &Path, overrides: &[Override]) -> Result<()> {
        SimRunner.validate(scene_path, overrides)
    }

    fn run(&self, scene_path: &Path, overrides: &[Override], out_dir: &Path) -> Result<()> {
        let scene = scene::load_scene(scene_path, overrides, &Materials::builtin())?;
        run_into(&scene, out_dir, Some(1), None).map(|_| ())
    }

    fn impact_scales(&self, scene_path: &Path, overrides: &[Override]) -> Result<ImpactScales> {
        SimRunner.impact_scales(scene_path, overrides)
    }

    fn seed_path(&self) -> &'static str {
        SimRunner.seed_path()
    }

    fn knob_path(&self, knob: WeberKnob) -> Option<String> {
        SimRunner.knob_path(knob)
    }
}

/// The sweep file the demo plans: the small wet drop over impact speed.
pub fn sweep_file() -> String {
    let speeds: Vec<String> = SWEEP_SPEEDS_M_S.iter().map(|u| format!("{u:?}")).collect();
    format!(
        "# The demo's sweep: the small wet drop (wet-3d, {} mm) over impact speed, one seed.\n\
         scene = \"scene.toml\"\nseeds = [1]\n\n[fixed]\n\"drop.diameter_m\" = {:e}\n\"run.duration_t0\" = 10.0\n\
         \"run.snapshot_interval_t0\" = 0.0\n\n[grid]\n\"drop.impact_speed_m_s\" = [{}]\n",
        DROP_3D_DIAMETER_M * 1e3,
        DROP_3D_DIAMETER_M,
        speeds.join(", ")
    )
}

/// What the sweep did.
#[derive(Debug, Clone)]
pub struct SweepResult {
    pub collected: sweep::Collected,
    pub wall_time_s: f64,
}

/// Plan, run and collect the demo's sweep in `dir` (which exists and is empty), a folder under
/// `prefix` (the demo's output folder), relative to which `manifest.json` names the scene.
pub fn run_sweep(dir: &Path, prefix: &Path) -> Result<SweepResult> {
    let start = Instant::now();
    write_atomic(&dir.join("scene.toml"), SCENES[1].1.as_bytes())?;
    write_atomic(&dir.join("sweep.toml"), sweep_file().as_bytes())?;
    let manifest = sweep::plan_file(&dir.join("sweep.toml"), &|_| Box::new(DemoSimRunner))?;
    let report = sweep::run(dir, &manifest, &DemoSimRunner, RunSettings::default(), &|_, _| {})?;
    if let Some((id, msg)) = report.failed.first() {
        return Err(Error::Failed(format!("demo sweep case {id} failed: {msg}")));
    }
    // The case records hold each case's wall time; the demo's leave it out (the sweep's whole
    // time goes to `timings.json`), so that they are the same bits on every run.
    for case in &manifest.cases {
        let path = sweep::Manifest::case_dir(dir, &case.id).join(sweep::run::CASE_RECORD);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
        let mut record: Value =
            serde_json::from_str(&text).map_err(|e| Error::Failed(format!("{}: {e}", path.display())))?;
        if let Some(obj) = record.as_object_mut() {
            obj.remove("wall_time_s");
        }
        write_json_atomic(&path, &record)?;
    }
    // The plan names the scene by its absolute path; the committed manifest names it relative
    // to the demo's output folder, so it is the same wherever the demo writes.
    let mut written = manifest.clone();
    written.scene = dir.strip_prefix(prefix).unwrap_or(dir).join("scene.toml");
    written.write(dir)?;
    let collected = sweep::collect(dir)?;
    Ok(SweepResult { collected, wall_time_s: start.elapsed().as_secs_f64() })
}
