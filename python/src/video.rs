//! An open recording: what `splashlab info --json` prints, and frames as numpy arrays.

use crate::errors::to_py;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use splashlab::video::{self, FrameSource};
use splashlab::Error;
use std::path::PathBuf;
use std::sync::Mutex;

/// A recording opened by the library's reader (`.cine`, TIFF stack, GIF, folder of images).
#[pyclass(frozen, module = "splashlab._native")]
pub struct Video {
    source: Mutex<Box<dyn FrameSource>>,
    len: usize,
    height: usize,
    width: usize,
}

impl Video {
    /// Run `f` on the reader (one caller at a time).
    pub fn with_source<T>(&self, f: impl FnOnce(&mut dyn FrameSource) -> T) -> T {
        let mut guard = self.source.lock().unwrap_or_else(|p| p.into_inner());
        f(guard.as_mut())
    }

    fn check_index(&self, index: usize) -> splashlab::Result<()> {
        if index >= self.len {
            return Err(Error::usage("index", format!("{index}: the video has frames 0..{}", self.len)));
        }
        Ok(())
    }
}

#[pymethods]
impl Video {
    #[new]
    fn open(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let source = py.detach(|| video::open(&path)).map_err(|e| to_py(py, e))?;
        let i = source.info();
        let (height, width) = (i.height as usize, i.width as usize);
        Ok(Video { len: source.len(), height, width, source: Mutex::new(source) })
    }

    fn __len__(&self) -> usize {
        self.len
    }

    /// What `splashlab info --json` prints, as JSON text.
    fn info_json(&self, py: Python<'_>) -> PyResult<String> {
        self.with_source(|s| info_json(s)).map_err(|e| to_py(py, e))
    }

    /// Frame `index` (0-based) as rows × columns of uint16, the reader's own values.
    fn frame<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyArray2<u16>>> {
        let (h, w) = (self.height, self.width);
        let pixels = py
            .detach(|| {
                self.check_index(index)?;
                self.with_source(|s| s.read_frame(index)).map(|f| f.into_raw())
            })
            .map_err(|e| to_py(py, e))?;
        let a =
            Array2::from_shape_vec((h, w), pixels).map_err(|e| to_py(py, Error::Failed(e.to_string())))?;
        Ok(a.into_pyarray(py))
    }

    /// The frames at `indices`, stacked as frames × rows × columns of uint16.
    fn frames<'py>(&self, py: Python<'py>, indices: Vec<usize>) -> PyResult<Bound<'py, PyArray3<u16>>> {
        let (h, w) = (self.height, self.width);
        let pixels = py
            .detach(|| -> splashlab::Result<Vec<u16>> {
                let mut all = Vec::with_capacity(indices.len() * h * w);
                self.with_source(|s| {
                    for &k in &indices {
                        self.check_index(k)?;
                        all.extend_from_slice(s.read_frame(k)?.as_raw());
                    }
                    Ok(())
                })?;
                Ok(all)
            })
            .map_err(|e| to_py(py, e))?;
        let a = Array3::from_shape_vec((indices.len(), h, w), pixels)
            .map_err(|e| to_py(py, Error::Failed(e.to_string())))?;
        Ok(a.into_pyarray(py))
    }

    /// Every frame's time (s), or None when the file records neither a rate nor frame times.
    fn times_s<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.with_source(|s| {
            (s.has_frame_times() || s.info().fps.is_some())
                .then(|| (0..s.len()).map(|k| s.frame_time_s(k)).collect::<Vec<f64>>())
        })
        .map(|t| t.into_pyarray(py))
    }
}

/// `splashlab info --json`: the reader's metadata, the first and last frame times where the file
/// knows them, the duration, where each value came from, and the format's raw header.
pub fn info_json(src: &mut dyn FrameSource) -> splashlab::Result<String> {
    let i = src.info().clone();
    let n = src.len();
    let times_known = src.has_frame_times() || i.fps.is_some();
    let (t_first, t_last) = if n > 0 && times_known {
        (Some(src.frame_time_s(0)), Some(src.frame_time_s(n - 1)))
    } else {
        (None, None)
    };
    let duration_s = i.fps.filter(|f| *f > 0.0).map(|f| n as f64 / f);
    let source = |field: &str| -> String {
        if field == "frame_times" && src.has_frame_times() {
            i.sources.get(field).cloned().unwrap_or_else(|| "the file's own frame times".into())
        } else {
            i.source_of(field)
        }
    };
    let failed = |e: serde_json::Error| Error::Failed(e.to_string());
    let mut v = serde_json::to_value(&i).map_err(failed)?;
    let o = v.as_object_mut().ok_or_else(|| Error::Failed("VideoInfo is not an object".into()))?;
    o.insert("first_frame_time_s".into(), t_first.into());
    o.insert("last_frame_time_s".into(), t_last.into());
    o.insert("duration_s".into(), duration_s.into());
    o.insert("last_frame_number".into(), (i.first_frame_number + n as i64 - 1).into());
    let sources: serde_json::Map<String, serde_json::Value> =
        video::SOURCED_FIELDS.iter().map(|f| (f.to_string(), source(f).into())).collect();
    o.insert("sources".into(), sources.into());
    if let Some(d) = src.details() {
        o.insert("header".into(), d);
    }
    serde_json::to_string(&v).map_err(failed)
}

/// `A..B` (B excluded), `A..=B`, `A..`, `..B` over 0-based frame indices, checked against `n`
/// (the command line's `--frames` and `--background-frames` syntax).
pub fn parse_frame_range(text: &str, n: usize, option: &str) -> splashlab::Result<std::ops::Range<usize>> {
    let bad = |m: String| Error::usage(option, m);
    let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
        (a, b, true)
    } else if let Some((a, b)) = text.split_once("..") {
        (a, b, false)
    } else {
        return Err(bad(format!("{text:?}: expected A..B, A..=B, A.. or ..B (0-based frame indices)")));
    };
    let num = |s: &str, default: usize| -> splashlab::Result<usize> {
        if s.trim().is_empty() {
            Ok(default)
        } else {
            s.trim().parse().map_err(|_| bad(format!("{s:?} is not a frame index (0, 1, 2, …)")))
        }
    };
    let start = num(a, 0)?;
    let end = if inclusive { num(b, usize::MAX)?.saturating_add(1) } else { num(b, n)? };
    if start >= end || end > n {
        return Err(bad(format!(
            "{text}: the video has frames 0..{n}; expected a non-empty range inside it"
        )));
    }
    Ok(start..end)
}
