//! Named accuracy presets of the simulator's numerics: `numerics.preset = "fast" | "default" |
//! "precise"` in a scene file (or `--set numerics.preset=fast`).
//!
//! A preset is a bundle of `[numerics]` values laid over the defaults; any numerics field the
//! scene (or `--set`) gives explicitly wins over the preset. The resolved scene records the
//! preset (`scene.json`: `numerics.preset`) and every run writes it into
//! `summary.json` as `numerics_preset`.
//!
//! The bundles were chosen from the measured front of `splashlab tradeoff` on `wet-3d` (a 2.5 mm,
//! 437-particle drop, 40 t₀; `reports/tradeoff/README.md` has the table, the command and the
//! machine). There, against a fine reference (160 steps per contact, solver tolerance 1e-12),
//! release build, one run (wall times: the median of the rungs with the default's settings):
//!
//! | preset | what it sets | wall time | COM RMS | energy balance error |
//! |---|---|---|---|---|
//! | `fast` | 20 steps per contact | 1.0 s (0.5× default) | 2.7e-8 m (1.6× default) | 9.7e-3 |
//! | `default` | the defaults (40 steps per contact, tolerance 1e-6) | 2.0 s | 1.7e-8 m | 4.9e-3 |
//! | `precise` | 80 steps per contact | 3.5 s (1.7× default) | 6.6e-9 m (0.39× default) | 2.4e-3 |
//!
//! The time step sets the energy balance (its error goes as 1/steps per contact) and most of the
//! trajectory error. Loosening the solver tolerance from 1e-6 to 1e-4 makes the trajectory 9×
//! worse (1.5e-7 m) for no measurable saving, so no preset does it; tightening it below 1e-6
//! bought nothing measurable on top of 80 steps per contact, so `precise` leaves it. No preset
//! changes the lubrication cut-off: it moves the trajectory 4,000× more than any numerical
//! setting (6e-5 m), so it is a modelling choice, not an accuracy knob.

use serde::{Deserialize, Serialize};

/// A named bundle of numerics settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// About half the cost of `default`, about twice its trajectory error.
    Fast,
    /// The documented defaults of every numerics field.
    #[default]
    Default,
    /// About twice the cost of `default`, under half its trajectory error.
    Precise,
}

/// The numerics a preset changes from the defaults (`None`: the default stays).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PresetValues {
    /// `numerics.steps_per_contact`.
    pub steps_per_contact: Option<f64>,
    /// `numerics.solver_tolerance`.
    pub solver_tolerance: Option<f64>,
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

    /// What the preset sets.
    pub fn values(self) -> PresetValues {
        match self {
            Preset::Fast => PresetValues { steps_per_contact: Some(20.0), solver_tolerance: None },
            Preset::Default => PresetValues::default(),
            Preset::Precise => PresetValues { steps_per_contact: Some(80.0), solver_tolerance: None },
        }
    }
}
