//! Frames held in memory: for tests and for the synthetic camera before (or instead of) writing
//! a file.

use super::{Frame, FrameSource, SharedFrames, VideoInfo};
use crate::error::{Error, Result};
use std::borrow::Cow;

/// A [`FrameSource`] over frames in memory.
#[derive(Debug, Clone)]
pub struct MemorySource {
    info: VideoInfo,
    frames: Vec<Frame>,
    times_s: Option<Vec<f64>>,
}

impl MemorySource {
    /// Wrap `frames`; `info.frame_count` is set to their number. Every frame must have
    /// `info.width × info.height` pixels and no value above `info.bit_depth` bits.
    pub fn new(mut info: VideoInfo, frames: Vec<Frame>) -> Result<Self> {
        let max = info.max_value();
        for (i, f) in frames.iter().enumerate() {
            if f.dimensions() != (info.width, info.height) {
                return Err(Error::input(
                    &info.path,
                    format!("frame {i}"),
                    format!("is {}×{}; expected {}×{}", f.width(), f.height(), info.width, info.height),
                ));
            }
            if let Some(v) = f.as_raw().iter().find(|&&v| v as u32 > max) {
                return Err(Error::input(
                    &info.path,
                    format!("frame {i}"),
                    format!("holds the value {v}; expected at most {max} at {} bits", info.bit_depth),
                ));
            }
        }
        info.frame_count = frames.len();
        Ok(MemorySource { info, frames, times_s: None })
    }

    /// Give every frame its own time (s); without it times come from the frame rate.
    pub fn with_frame_times(mut self, times_s: Vec<f64>) -> Result<Self> {
        if times_s.len() != self.frames.len() {
            return Err(Error::input(
                &self.info.path,
                "frame times",
                format!("{} times for {} frames", times_s.len(), self.frames.len()),
            ));
        }
        self.times_s = Some(times_s);
        Ok(self)
    }

    /// The frames, in order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
}

impl FrameSource for MemorySource {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn own_frame_times_s(&self) -> Option<&[f64]> {
        self.times_s.as_deref()
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        self.frame_at(index).map(Cow::into_owned)
    }

    fn shared_frames(&self) -> Option<&dyn SharedFrames> {
        Some(self)
    }
}

impl SharedFrames for MemorySource {
    /// The frame itself, not a copy.
    fn frame_at(&self, index: usize) -> Result<Cow<'_, Frame>> {
        self.frames.get(index).map(Cow::Borrowed).ok_or_else(|| {
            Error::input(
                &self.info.path,
                format!("frame {index}"),
                format!("only {} frames", self.frames.len()),
            )
        })
    }
}
