//! A run's progress, reported to the caller through a callback that may also stop the run.

use std::ops::ControlFlow;

/// Where a run is, as reported to the caller's progress callback ([`ProgressFn`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Progress {
    /// Packing the drop, about `expected_particles` of them: reported once, before the set-up
    /// (which takes minutes for a large drop).
    Packing {
        /// The particle count the packing aims at.
        expected_particles: usize,
    },
    /// `step` of `steps` taken: reported once the set-up is done (step 0), every
    /// [`PROGRESS_INTERVAL_STEPS`] steps and after the last.
    Stepping {
        /// Steps taken.
        step: u64,
        /// Steps of the whole run.
        steps: u64,
    },
}

/// Steps between two [`Progress::Stepping`] reports.
pub const PROGRESS_INTERVAL_STEPS: u64 = 256;

/// A run's progress callback. `ControlFlow::Break` stops the run at that report: the run then
/// returns [`Error::Interrupted`](crate::Error::Interrupted) and writes nothing (the VTP snapshots it wrote so far are
/// removed, a scene file's output folder is left as it was).
pub type ProgressFn<'a> = dyn FnMut(&Progress) -> ControlFlow<()> + Send + 'a;

/// A progress callback that shows nothing and never stops the run.
pub fn no_progress(_: &Progress) -> ControlFlow<()> {
    ControlFlow::Continue(())
}
