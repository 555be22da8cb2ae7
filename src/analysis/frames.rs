//! The recording's frames as the analysis reads them: each frame read by the worker thread that
//! uses it, so that reading (decoding, converting) a frame is work done in parallel like the rest
//! rather than a serial stage in front of it.
//!
//! A source that serves frames through a shared reference ([`FrameSource::shared_frames`]: frames
//! in memory are lent, not copied) is read by all workers at once; any other is read under a
//! lock, one frame at a time, while the other workers go on with the frames they hold.

use crate::error::{Error, Result};
use crate::video::{Frame, FrameSource, SharedFrames, VideoInfo};
use rayon::prelude::*;
use std::borrow::Cow;
use std::sync::Mutex;

/// The frames of one recording, readable from any thread.
pub struct Frames<'a> {
    info: VideoInfo,
    reader: Reader<'a>,
}

enum Reader<'a> {
    Shared(&'a dyn SharedFrames),
    Locked(Mutex<&'a mut dyn FrameSource>),
}

impl<'a> Frames<'a> {
    /// The frames of `source`.
    pub fn new(source: &'a mut dyn FrameSource) -> Self {
        let mut info = source.info().clone();
        info.frame_count = source.len();
        let reader = if source.shared_frames().is_some() {
            Reader::Shared(source.shared_frames().expect("checked just above"))
        } else {
            Reader::Locked(Mutex::new(source))
        };
        Frames { info, reader }
    }

    /// The recording's metadata.
    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.info.frame_count
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Frame `index`.
    pub fn get(&self, index: usize) -> Result<Cow<'_, Frame>> {
        match &self.reader {
            Reader::Shared(s) => s.frame_at(index),
            // A reader that panicked left nothing half-done that a later read depends on. The
            // lock is held only inside `read_frame`, which never waits on rayon work (no reader
            // does), so a worker cannot block on a lock that a job it stole holds.
            Reader::Locked(m) => {
                m.lock().unwrap_or_else(|e| e.into_inner()).read_frame(index).map(Cow::Owned)
            }
        }
    }

    /// Frames `indices`, read in parallel; on failure, the error of the first failing one in
    /// the order given.
    pub fn get_many(&self, indices: &[usize]) -> Result<Vec<Cow<'_, Frame>>> {
        first_error(indices.par_iter().map(|&i| self.get(i)).collect())
    }

    /// Fold frames `indices` in parallel, each read by the worker that folds it (and its size
    /// checked), into values that `reduce` combines: for results that are the same in any
    /// grouping. On failure, the error of the first failing frame in the order given.
    pub fn fold<T: Send>(
        &self,
        indices: &[usize],
        identity: impl Fn() -> T + Sync + Send,
        fold: impl Fn(&mut T, &Frame) + Sync + Send,
        reduce: impl Fn(T, T) -> T + Sync + Send,
    ) -> Result<T> {
        type Failure = Option<(usize, Error)>;
        let earliest = |a: Failure, b: Failure| match (a, b) {
            (Some(a), Some(b)) => Some(if a.0 <= b.0 { a } else { b }),
            (a, b) => a.or(b),
        };
        let (value, failure) = indices
            .par_iter()
            .enumerate()
            .fold(
                || (identity(), None),
                |(mut acc, failure): (T, Failure), (k, &i)| {
                    let done = self.get(i).and_then(|f| {
                        self.check_size(i, &f)?;
                        fold(&mut acc, &f);
                        Ok(())
                    });
                    let failure = match done {
                        Ok(()) => failure,
                        Err(e) => earliest(failure, Some((k, e))),
                    };
                    (acc, failure)
                },
            )
            .reduce(|| (identity(), None), |(a, fa), (b, fb)| (reduce(a, b), earliest(fa, fb)));
        match failure {
            Some((_, e)) => Err(e),
            None => Ok(value),
        }
    }

    /// The frame's size checked against the recording's.
    pub fn check_size(&self, index: usize, frame: &Frame) -> Result<()> {
        if (frame.width(), frame.height()) != (self.info.width, self.info.height) {
            return Err(Error::input(
                &self.info.path,
                format!("frame {index}"),
                "frame size differs from the first frame's",
            ));
        }
        Ok(())
    }
}

/// The values in order, or the first error among them: the same error whatever the thread count.
pub fn first_error<T>(results: Vec<Result<T>>) -> Result<Vec<T>> {
    results.into_iter().collect()
}
