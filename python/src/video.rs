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

/// `splashlab info --json` as text (the library's [`video::info_json`]).
pub fn info_json(src: &mut dyn FrameSource) -> splashlab::Result<String> {
    serde_json::to_string(&video::info_json(src)).map_err(|e| Error::Failed(e.to_string()))
}
