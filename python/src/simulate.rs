//! `check` and `simulate`: a scene from a file or from TOML text, run off the GIL and stopped by
//! Ctrl-C.

use crate::errors::to_py;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use splashlab::config::Override;
use splashlab::fsutil::StagedDir;
use splashlab::materials::Materials;
use splashlab::sim::run::write_outputs;
use splashlab::sim::scene;
use splashlab::sim::{RenderOptions, ResolvedScene, RunOptions};
use splashlab::Error;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The name errors give a scene passed as text.
const SCENE_TEXT: &str = "(scene text)";

/// How often the waiting thread looks for Ctrl-C while a run goes on.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Read, override and resolve a scene given as a file or as TOML text.
fn load(
    path: Option<&Path>,
    text: Option<&str>,
    set: &[String],
    materials: Option<&Path>,
    allow_huge: bool,
    seed: Option<u64>,
) -> splashlab::Result<ResolvedScene> {
    let mut overrides = set.iter().map(|s| Override::parse(s)).collect::<splashlab::Result<Vec<_>>>()?;
    if allow_huge {
        overrides.push(Override::parse("run.allow_huge=true")?);
    }
    if let Some(seed) = seed {
        overrides.push(Override::parse(&format!("run.seed={seed}"))?);
    }
    let m = Materials::with_user_file(materials)?;
    match (path, text) {
        (Some(p), _) => scene::load_scene(p, &overrides, &m),
        (None, Some(t)) => scene::scene_from_text(Path::new(SCENE_TEXT), t, &overrides, &m),
        (None, None) => Err(Error::usage("scene", "give a scene file or its TOML text")),
    }
}

/// `splashlab check --json`: the scene resolved, as JSON text.
#[pyfunction]
#[pyo3(signature = (scene_path=None, scene_text=None, set=Vec::new(), materials=None, allow_huge=false))]
pub fn check(
    py: Python<'_>,
    scene_path: Option<PathBuf>,
    scene_text: Option<String>,
    set: Vec<String>,
    materials: Option<PathBuf>,
    allow_huge: bool,
) -> PyResult<String> {
    load(scene_path.as_deref(), scene_text.as_deref(), &set, materials.as_deref(), allow_huge, None)
        .and_then(|s| serde_json::to_string(&s).map_err(|e| Error::Failed(e.to_string())))
        .map_err(|e| to_py(py, e))
}

/// Run `f` on its own thread with the GIL released, looking for signals meanwhile: on Ctrl-C
/// (any signal handler that raises), set `stop`, wait for the run to end and raise.
fn run_stoppable<T: Send>(py: Python<'_>, stop: &AtomicBool, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| {
        std::thread::scope(|s| {
            let worker = s.spawn(f);
            loop {
                if worker.is_finished() {
                    return worker.join().map_err(|panic| {
                        let what = panic
                            .downcast_ref::<&str>()
                            .map(|s| s.to_string())
                            .or_else(|| panic.downcast_ref::<String>().cloned())
                            .unwrap_or_default();
                        Python::attach(|py| to_py(py, Error::Failed(format!("the run panicked: {what}"))))
                    });
                }
                std::thread::sleep(SIGNAL_POLL);
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    stop.store(true, Ordering::Relaxed);
                    let _ = worker.join();
                    return Err(e);
                }
            }
        })
    })
}

/// Summary JSON, timeseries.csv, final positions and velocities (N × 3), radii, folder written.
type Run<'py> = (
    String,
    String,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Option<PathBuf>,
);

/// `splashlab simulate`, in memory, and into `out` when given (staged and swapped in whole).
#[pyfunction]
#[pyo3(signature = (
    scene_path=None, scene_text=None, set=Vec::new(), threads=None, out=None, seed=None,
    materials=None, allow_huge=false, snapshot_times=None, render=None, render_fps=6200.0,
    render_um_per_px=20.0, render_file="render.cine".to_string()
))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    scene_path: Option<PathBuf>,
    scene_text: Option<String>,
    set: Vec<String>,
    threads: Option<usize>,
    out: Option<PathBuf>,
    seed: Option<u64>,
    materials: Option<PathBuf>,
    allow_huge: bool,
    snapshot_times: Option<String>,
    render: Option<String>,
    render_fps: f64,
    render_um_per_px: f64,
    render_file: String,
) -> PyResult<Run<'py>> {
    let stop = Arc::new(AtomicBool::new(false));
    let prepared = (|| -> splashlab::Result<_> {
        if threads == Some(0) {
            return Err(Error::usage("threads", "expected at least 1"));
        }
        if let Some(t) = &snapshot_times {
            splashlab::sim::render::parse_snapshot_times(t, 1.0)?;
        }
        let name = Path::new(&render_file);
        if name.file_name().map(|f| f != name.as_os_str()).unwrap_or(true) {
            return Err(Error::usage("render_file", "expected a plain file name inside out"));
        }
        let render = match &render {
            Some(v) => Some(RenderOptions {
                view: crate::enum_value("render", v, "\"side\" or \"bottom\"")?,
                fps: render_fps,
                um_per_px: render_um_per_px,
                file_name: render_file.clone(),
                ..RenderOptions::default()
            }),
            None => None,
        };
        let scene =
            load(scene_path.as_deref(), scene_text.as_deref(), &set, materials.as_deref(), allow_huge, seed)?;
        let mut inputs: Vec<&Path> = scene_path.iter().map(|p| p.as_path()).collect();
        inputs.extend(materials.as_deref());
        let staged = match &out {
            Some(dir) => Some(StagedDir::replacing(dir, "summary.json", &inputs)?),
            None => None,
        };
        let options = RunOptions {
            threads,
            snapshot_dir: staged.as_ref().map(|s| s.path().join("snapshots")),
            materials: materials.clone(),
            snapshot_times: snapshot_times.clone(),
            render,
        };
        Ok((scene, staged, options))
    })()
    .map_err(|e| to_py(py, e))?;
    let (scene, staged, options) = prepared;
    // Dropped unfinished (an error, Ctrl-C), the staged folder is removed: `out` stays as it was.
    let outcome = run_stoppable(py, &stop, || {
        splashlab::sim::simulate_with_progress(&scene, &options, &mut |_| {
            if stop.load(Ordering::Relaxed) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
    })?;
    let finished = (|| -> splashlab::Result<_> {
        let mut outcome = outcome?;
        let written = match staged {
            Some(staged) => {
                write_outputs(&scene, &mut outcome, staged.path(), &options)?;
                Some(staged.commit()?)
            }
            None => None,
        };
        let failed = |e: &dyn std::fmt::Display| Error::Failed(e.to_string());
        let summary = serde_json::to_string(&outcome.summary).map_err(|e| failed(&e))?;
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in &outcome.timeseries {
            w.serialize(r).map_err(|e| failed(&e))?;
        }
        let series = String::from_utf8_lossy(&w.into_inner().map_err(|e| failed(&e))?).into_owned();
        Ok((summary, series, outcome.particles, written))
    })()
    .map_err(|e| to_py(py, e))?;
    let (summary, series, particles, written) = finished;
    let n = particles.radius_m.len();
    let rows = |flat: Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
        Array2::from_shape_vec((n, 3), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| to_py(py, Error::Failed(e.to_string())))
    };
    let positions = rows(particles.position_m.iter().flat_map(|x| [x.x, x.y, x.z]).collect())?;
    let velocities = rows(particles.velocity_m_s.iter().flat_map(|x| [x.x, x.y, x.z]).collect())?;
    Ok((summary, series, positions, velocities, particles.radius_m.into_pyarray(py), written))
}
