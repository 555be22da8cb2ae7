//! Named accuracy presets of the simulator's numerics: `numerics.preset = "fast" | "default" |
//! "precise"` in a scene file (or `--set numerics.preset=fast`).
//!
//! A preset is a partial `[numerics]` table ([`NumericsFile`]) laid over the defaults; any
//! numerics field the scene (or `--set`) gives explicitly wins over the preset. The resolved
//! scene records the preset (`scene.json`: `numerics.preset`) and every run writes it into
//! `summary.json` as `numerics_preset`.
//!
//! The bundles were chosen from the measured front of `splashlab tradeoff` on `wet-3d`; what each
//! costs and gains against a fine reference is in `docs/numerics.md` (the command and its table:
//! `reports/tradeoff/README.md`). The time step sets the energy balance (its error goes as the
//! square of the step) and the trajectory error (about as the step), so the presets change the
//! steps per contact only: the solver tolerance does not matter at the default step, and the
//! lubrication cut-off is a modelling choice, not an accuracy setting.

use crate::sim::numerics::NumericsFile;
use serde::{Deserialize, Serialize};

/// A named bundle of numerics settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// Half the steps of `default`: cheaper, less accurate (`docs/numerics.md`).
    Fast,
    /// The documented defaults of every numerics field.
    #[default]
    Default,
    /// Twice the steps of `default`: dearer, more accurate (`docs/numerics.md`).
    Precise,
}

impl Preset {
    /// Every preset, cheapest first.
    pub const ALL: [Preset; 3] = [Preset::Fast, Preset::Default, Preset::Precise];

    /// The name as written in a scene.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Fast => "fast",
            Preset::Default => "default",
            Preset::Precise => "precise",
        }
    }

    /// The numerics the preset sets, laid over the defaults (a field it leaves `None` keeps its
    /// default).
    pub fn values(self) -> NumericsFile {
        let steps_per_contact = match self {
            Preset::Fast => Some(20.0),
            Preset::Default => None,
            Preset::Precise => Some(80.0),
        };
        NumericsFile { steps_per_contact, ..NumericsFile::default() }
    }
}
