//! `splashlab._native`: the library's entry points for Python. The package `splashlab` (the
//! Python files beside this crate) wraps them into the documented API; tables come back as the
//! library's CSV text and summaries as its JSON, so that they hold exactly what the command line
//! writes, and the Python side turns them into numpy columns and dicts.

mod errors;
mod simulate;
mod video;

use errors::to_py;
use pyo3::prelude::*;
use splashlab::analysis::background::BackgroundSource;
use splashlab::analysis::{analyze_with_progress, output, AnalysisSettings, DropletMaterial};
use splashlab::config::Checker;
use splashlab::fsutil::StagedDir;
use splashlab::materials::{Materials, Origin};
use splashlab::physics::{ImpactNumbers, CLOSE_PACKING_3D};
use splashlab::Error;
use std::path::{Path, PathBuf};

/// What `analyze` returns: summary JSON, frames.csv, ejecta.csv, and the folder written (if any).
type AnalysisTexts = (String, String, String, Option<PathBuf>);

/// A value of a serde enum (`side`, `area`) from its name, as the files spell it.
fn enum_value<T: serde::de::DeserializeOwned>(
    option: &str,
    text: &str,
    expected: &str,
) -> splashlab::Result<T> {
    serde_json::from_value(serde_json::Value::String(text.to_string()))
        .map_err(|_| Error::usage(option, format!("{text:?}: expected {expected}")))
}

fn json<T: serde::Serialize>(value: &T) -> splashlab::Result<String> {
    serde_json::to_string(value).map_err(|e| Error::Failed(e.to_string()))
}

/// `splashlab analyze` on a path or an open video.
#[pyfunction]
#[pyo3(signature = (
    video, view, scale_um_per_px, fps=None, plate_row=None, threshold=None, centroid="area",
    roi=None, background=None, background_frames=None, overlay_every=10, particle=None,
    liquid=None, phi=0.59, drop_radius_m=None, materials=None, out=None
))]
#[allow(clippy::too_many_arguments)]
fn analyze(
    py: Python<'_>,
    video: &Bound<'_, PyAny>,
    view: &str,
    scale_um_per_px: f64,
    fps: Option<f64>,
    plate_row: Option<u32>,
    threshold: Option<f64>,
    centroid: &str,
    roi: Option<String>,
    background: Option<PathBuf>,
    background_frames: Option<String>,
    overlay_every: usize,
    particle: Option<String>,
    liquid: Option<String>,
    phi: f64,
    drop_radius_m: Option<f64>,
    materials: Option<PathBuf>,
    out: Option<PathBuf>,
) -> PyResult<AnalysisTexts> {
    let settings = (|| -> splashlab::Result<_> {
        let m = Materials::with_user_file(materials.as_deref())?;
        let particle = match &particle {
            Some(n) => Some(m.particle(n, &Origin::Option("particle".into()))?.clone()),
            None => None,
        };
        let liquid = match &liquid {
            Some(n) => Some(m.liquid(n, &Origin::Option("liquid".into()))?.clone()),
            None => None,
        };
        if !(phi > 0.0 && phi < 1.0) {
            return Err(Error::usage(
                "phi",
                format!("expected a packing fraction between 0 and 1, got {phi}"),
            ));
        }
        let droplet = match (&particle, &liquid) {
            (Some(p), Some(l)) => Some(DropletMaterial {
                packing_fraction: phi,
                particle_density_kg_m3: p.density_kg_m3,
                liquid_density_kg_m3: l.density_kg_m3,
                radius_m: drop_radius_m,
            }),
            (None, None) => None,
            _ => {
                return Err(Error::usage(
                    "particle",
                    "give both particle and liquid for the droplet's energy",
                ))
            }
        };
        let roi = match &roi {
            Some(t) => Some(t.parse().map_err(|e: String| Error::usage("roi", e))?),
            None => None,
        };
        if background.is_some() && background_frames.is_some() {
            return Err(Error::usage("background", "give background or background_frames, not both"));
        }
        Ok(AnalysisSettings {
            view: enum_value("view", view, "\"side\" or \"bottom\"")?,
            roi,
            background: BackgroundSource::Auto,
            um_per_px: scale_um_per_px,
            fps,
            plate_row,
            threshold,
            centroid: enum_value("centroid", centroid, "\"area\" or \"intensity\"")?,
            droplet,
            ..AnalysisSettings::default()
        })
    })()
    .map_err(|e| to_py(py, e))?;

    let run = |source: &mut dyn splashlab::video::FrameSource| -> splashlab::Result<AnalysisTexts> {
        let mut settings = settings.clone();
        settings.background = match (&background, &background_frames) {
            (Some(file), _) => BackgroundSource::File(file.clone()),
            (None, Some(text)) => {
                let r = splashlab::video::parse_frame_range(text, source.len(), "background_frames")?;
                BackgroundSource::Frames { start: r.start, end: r.end }
            }
            (None, None) => BackgroundSource::Auto,
        };
        let input = source.info().path.clone();
        let staged = match &out {
            Some(dir) => Some(StagedDir::replacing(dir, "summary.json", &[&input])?),
            None => None,
        };
        let analysis = analyze_with_progress(source, &settings, &mut |_, _| {})?;
        let summary = json(&analysis.summary())?;
        let frames = String::from_utf8_lossy(&output::frames_csv(&analysis)?).into_owned();
        let ejecta = String::from_utf8_lossy(&output::ejecta_csv(&analysis)?).into_owned();
        let written = match staged {
            Some(staged) => {
                output::write_all(&analysis, source, staged.path(), overlay_every)?;
                Some(staged.commit()?)
            }
            None => None,
        };
        Ok((summary, frames, ejecta, written))
    };
    let result = if let Ok(v) = video.cast::<video::Video>() {
        let v = v.get();
        py.detach(|| v.with_source(|s| run(s)))
    } else {
        let path: PathBuf = video.extract()?;
        py.detach(|| splashlab::video::open(&path).and_then(|mut s| run(s.as_mut())))
    };
    result.map_err(|e| to_py(py, e))
}

/// `splashlab numbers --json`.
#[pyfunction]
#[pyo3(signature = (
    impact_speed_m_s, particle=None, liquid=None, beta=1.0, phi=0.59, youngs_pa=None, radius_m=None,
    density_kg_m3=None, viscosity_pa_s=None, surface_tension_n_m=None, materials=None
))]
#[allow(clippy::too_many_arguments)]
fn numbers(
    py: Python<'_>,
    impact_speed_m_s: f64,
    particle: Option<String>,
    liquid: Option<String>,
    beta: f64,
    phi: f64,
    youngs_pa: Option<f64>,
    radius_m: Option<f64>,
    density_kg_m3: Option<f64>,
    viscosity_pa_s: Option<f64>,
    surface_tension_n_m: Option<f64>,
    materials: Option<PathBuf>,
) -> PyResult<String> {
    (|| -> splashlab::Result<String> {
        let m = Materials::with_user_file(materials.as_deref())?;
        let p = match &particle {
            Some(n) => Some(m.particle(n, &Origin::Option("particle".into()))?.clone()),
            None => None,
        };
        let l = match &liquid {
            Some(n) => Some(m.liquid(n, &Origin::Option("liquid".into()))?.clone()),
            None => None,
        };
        let need =
            |opt: &str, what: &str| Error::usage(opt, format!("give particle or {opt} for the {what}"));
        let radius = radius_m.or(p.as_ref().map(|p| p.radius_m)).ok_or_else(|| need("radius_m", "radius"))?;
        let density = density_kg_m3
            .or(p.as_ref().map(|p| p.density_kg_m3))
            .ok_or_else(|| need("density_kg_m3", "particle density"))?;
        let viscosity = viscosity_pa_s
            .or(l.as_ref().map(|l| l.viscosity_pa_s))
            .ok_or_else(|| Error::usage("viscosity_pa_s", "give liquid or viscosity_pa_s"))?;
        let sigma = surface_tension_n_m
            .or(l.as_ref().map(|l| l.surface_tension_n_m))
            .ok_or_else(|| Error::usage("surface_tension_n_m", "give liquid or surface_tension_n_m"))?;
        let youngs = youngs_pa
            .or(p.as_ref().map(|p| p.simulation_youngs_modulus_pa))
            .ok_or_else(|| need("youngs_pa", "Young's modulus"))?;
        // The same physical checks as the command line's (and as file fields).
        let c = Checker::new(Path::new("arguments"));
        c.positive("impact_speed_m_s", impact_speed_m_s)?;
        c.within("beta", beta, 0.0, 1.0)?;
        c.strictly_within("phi", phi, 0.0, CLOSE_PACKING_3D)?;
        c.positive("radius_m", radius)?;
        c.positive("density_kg_m3", density)?;
        c.non_negative("viscosity_pa_s", viscosity)?;
        c.non_negative("surface_tension_n_m", sigma)?;
        c.positive("youngs_pa", youngs)?;
        let n =
            ImpactNumbers::compute(radius, density, viscosity, sigma, impact_speed_m_s, beta, phi, youngs);
        let mut v = serde_json::to_value(&n).map_err(|e| Error::Failed(e.to_string()))?;
        if let Some(o) = v.as_object_mut() {
            o.insert("particle".into(), particle.clone().into());
            o.insert("liquid".into(), liquid.clone().into());
        }
        json(&v)
    })()
    .map_err(|e| to_py(py, e))
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<video::Video>()?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(numbers, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::check, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    Ok(())
}
