//! The simulator's numerical settings: the scene file's `[numerics]` table.
//!
//! Every field is declared once, in the `numerics!` table below, with its unit, meaning, default
//! and range check. From it come the resolved settings ([`Numerics`], written into `scene.json`),
//! the table as written ([`NumericsFile`], every field optional), their defaults and their
//! checks. A preset ([`Preset`], `numerics.preset`) is a [`NumericsFile`] laid over the
//! defaults, and the fields a scene gives are laid over the preset. What each preset costs and
//! gains is measured in `docs/numerics.md`.

use crate::config::Checker;
use crate::error::Result;
use crate::physics;
use crate::sim::preset::Preset;
use serde::{Deserialize, Serialize};

/// Declares the numerics fields once: `doc, name: type = default, check`. `check` is a closure
/// `|checker, field name, value| -> Result<()>`.
macro_rules! numerics {
    ($($(#[doc = $doc:literal])+ $name:ident: $ty:ty = $default:expr, check $check:expr;)+) => {
        /// Numerical settings as resolved: the defaults, then the preset's values, then the
        /// fields the scene gave. Each field's doc gives its unit, meaning and default.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct Numerics {
            /// The accuracy preset these settings started from (`default` when none was named).
            pub preset: Preset,
            $($(#[doc = $doc])+ pub $name: $ty,)+
        }

        impl Default for Numerics {
            fn default() -> Self {
                Numerics { preset: Preset::Default, $($name: $default,)+ }
            }
        }

        /// The `[numerics]` table as written: an optional accuracy preset and any field of
        /// [`Numerics`] (whose docs give each field's unit, meaning and default).
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct NumericsFile {
            /// `"fast"`, `"default"` (when absent) or `"precise"` ([`Preset`]).
            pub preset: Option<Preset>,
            $(#[doc = concat!("[`Numerics::", stringify!($name), "`].")] pub $name: Option<$ty>,)+
        }

        impl NumericsFile {
            /// These fields laid over `base`: each field given here replaces `base`'s.
            pub fn over(&self, mut base: Numerics) -> Numerics {
                if let Some(p) = self.preset {
                    base.preset = p;
                }
                $(if let Some(v) = self.$name {
                    base.$name = v;
                })+
                base
            }
        }

        impl Numerics {
            /// Each field within its range; an error names the field (`numerics.<name>`).
            pub fn check(&self, c: &Checker) -> Result<()> {
                $({
                    let check: fn(&Checker, &str, $ty) -> Result<()> = $check;
                    check(c, concat!("numerics.", stringify!($name)), self.$name)?;
                })+
                Ok(())
            }
        }
    };
}

numerics! {
    /// Time steps per Hertz contact (default 40, `physics::DEFAULT_STEPS_PER_CONTACT`: velocity
    /// Verlet then keeps a collision's energy to about 1e-4). From 5 to 1e6.
    steps_per_contact: f64 = physics::DEFAULT_STEPS_PER_CONTACT,
        check |c, f, v| c.within(f, v, 5.0, 1e6).map(drop);
    /// The highest closing speed the time step must resolve, in units of the fastest a particle
    /// meets the wall falling (U₀, with gravity √(U₀² + 2 g H) over the farthest fall H;
    /// `sim::overlap_limits`) (default 2: a particle rebounding from the wall meets one still
    /// coming down). From 1 to 100.
    closing_speed_over_impact_speed: f64 = 2.0,
        check |c, f, v| c.within(f, v, 1.0, 100.0).map(drop);
    /// Verlet-list skin, in r_p (default 0.2): the list holds pairs within range + skin and is
    /// rebuilt when a particle has moved more than skin/2 since the last build. Above 0, below 10.
    neighbour_skin_over_radius: f64 = 0.2,
        check |c, f, v| c.strictly_within(f, v, 0.0, 10.0).map(drop);
    /// Lubrication acts while the surface gap s is below this, in r_p (default 0.5). The paper
    /// gives no outer cut-off; 0.5 r_p keeps the log-law's reach (ln((h₀+R_l)/R_l) ≈ 3.9 at
    /// R_l = 0.01 r_p). A modelling choice more than an accuracy setting: no preset changes it
    /// (`docs/numerics.md`). Above 0, below 10.
    lubrication_cutoff_over_radius: f64 = 0.5,
        check |c, f, v| c.strictly_within(f, v, 0.0, 10.0).map(drop);
    /// The lubrication solve's relative residual ‖r‖/‖M v*‖ to reach (default 1e-6: velocity
    /// errors of about 1e-6 U₀, far below the drag's own effect; the closed-form tests use
    /// 1e-12). Above 0, below 1.
    solver_tolerance: f64 = 1e-6,
        check |c, f, v| c.strictly_within(f, v, 0.0, 1.0).map(drop);
    /// The lubrication solve's most conjugate-gradient iterations per step (default 200; at
    /// least 1).
    solver_max_iterations: usize = 200,
        check |c, f, v| if v == 0 { Err(c.fail(f, "expected at least 1")) } else { Ok(()) };
    /// Lubrication is integrated explicitly by each pair's own backward Euler (no solve, no
    /// correction) while its load, the bound dt·λ_max of the drag's rate (dimensionless), stays
    /// at or below this; above it the corrected scheme takes over up to `corrected_drag_limit`,
    /// then the solve; 0 with `corrected_drag_limit` 0 always solves (`sim::integrate::drag`).
    /// From 0 to 1 (at 1 the drag may stop a relative velocity within a step, never reverse
    /// it). Default 0.25: below it each pair's drag alone is as accurate as the solve, the
    /// contacts' step error dominating (`docs/numerics.md`).
    explicit_drag_limit: f64 = 0.25,
        check |c, f, v| c.within(f, v, 0.0, 1.0).map(drop);
    /// Above `explicit_drag_limit` and up to this load the drag stays explicit, corrected for the
    /// coupling of the pairs (each pair's drag as a predictor, then fixed-point steps of the
    /// coupled backward Euler: two after the kick, one before it), and is solved only above it;
    /// at or below `explicit_drag_limit` it is off. From 0 to 2 (the load, of the plain
    /// coefficients, bounds the spectral radius of dt M⁻¹C: the fixed-point steps contract the
    /// predictor's error below 1, and their explicit part alone is stable to 2). Default 2:
    /// closer than the solve at the default step, and cheaper (`docs/numerics.md`).
    corrected_drag_limit: f64 = 2.0,
        check |c, f, v| c.within(f, v, 0.0, 2.0).map(drop);
    /// Every step takes the drag after the first half kick, just before the drift (kick, drag,
    /// drift, kick); `false` takes it before the kick (default true). Before the kick the drift
    /// moves with a velocity the drag has not seen, and under a stiff drag (load ≫ 1) that error
    /// dominates: the approach converges only to first order in the step (`docs/numerics.md`).
    drag_after_kick: bool = true,
        check |_, _, _| Ok(());
    /// Packing: the largest overlap left after relaxation, in r_p (default 1e-3). Above 0,
    /// below 0.5.
    packing_overlap_tolerance_over_radius: f64 = 1e-3,
        check |c, f, v| c.strictly_within(f, v, 0.0, 0.5).map(drop);
}

impl NumericsFile {
    /// The settings: the defaults, then the preset's values, then the fields given.
    pub fn resolve(&self) -> Numerics {
        let preset = self.preset.unwrap_or_default();
        self.over(preset.values().over(Numerics { preset, ..Numerics::default() }))
    }
}
