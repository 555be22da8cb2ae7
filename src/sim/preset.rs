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
//! | `fast` | 20 steps per contact | 1.19 s (0.54× default) | 8.8e-8 m (10× default) | 5.0e-5 |
//! | `default` | the defaults (40 steps per contact, tolerance 1e-6) | 2.22 s | 8.6e-9 m | 1.2e-5 |
//! | `precise` | 80 steps per contact | 4.23 s (1.9× default) | 3.7e-9 m (0.43× default) | 3.2e-6 |
//!
//! (At every one of these steps this drop's drag is explicit, corrected for the pairs' coupling:
//! its load stays within 2. Session 12's ladder: both the reference and the explicit schemes
//! take the drag after the half kick. The wall times are single runs on a machine whose speed
//! swung 2× within the hour. Session 11's, with the explicit drag before the kick: 3.5e-7 /
//! 2.7e-7 / 1.6e-7 m.)
//!
//! The time step sets the energy balance (its error goes as the square of the step) and the
//! trajectory error (about as the step). The solver tolerance does not matter at the default step
//! (with the drag solved, 1e-4 gave 2.1e-7 m against 2.6e-7 m: the step's error dominates), but the stiff cases need
//! the iterations, so no preset loosens it; tightening it below 1e-6 buys nothing on top of the
//! step, so `precise` leaves it. No preset changes the lubrication cut-off: it moves the
//! trajectory 240× more than the default's numerical error (6e-5 m), so it is a modelling choice,
//! not an accuracy knob.

use serde::{Deserialize, Serialize};

/// A named bundle of numerics settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// About half the cost of `default`, about ten times its trajectory error (the table in the module doc).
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
