//! Which way a camera looks at the impact: the one word the synthetic camera, the analysis and
//! the simulator's films share, so none of them has to stand on another for it.

use serde::{Deserialize, Serialize};

/// Which way the camera looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// From the side, level with the plate: the plate line crosses the frame, the glass band and
    /// the drop's reflection lie below it. Gives the bounce.
    Side,
    /// From below, through the glass plate. Gives the splash (ejected particles).
    Bottom,
}

impl std::fmt::Display for View {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            View::Side => "side",
            View::Bottom => "bottom",
        })
    }
}
