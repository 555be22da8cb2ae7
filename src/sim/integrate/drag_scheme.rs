//! How each step integrates the lubrication drag, decided by the force pass before it: each
//! pair's backward Euler while the drag's load is within `numerics.explicit_drag_limit`, the
//! corrected scheme up to `numerics.corrected_drag_limit`, the solve above.

use super::solve::{CgRow, WarmChoice, WarmStart};
use super::sym3::Sym;
use super::{explicit_drag, Simulation, V3};
use crate::sim::effects::lubrication;

/// After an implicit step the force pass computes the explicit drag, to see whether the next
/// step may use it, only every this many steps: the pass costs about as much as a solve, so a
/// stiff run pays about 1/64 of one per step for the chance to turn explicit.
pub(super) const PROBE_INTERVAL_STEPS: u64 = 64;

/// After an implicit step the drag turns explicit only at this fraction of the limit.
pub(super) const RETURN_FRACTION: f64 = 0.8;

/// How a step integrates the lubrication drag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum DragScheme {
    /// Backward Euler, solved over all pairs (or no lubrication at all).
    Solved,
    /// The explicit drag of the last force pass, each pair's backward Euler as if alone.
    PerPair,
    /// The explicit drag of the last force pass as a predictor, corrected by fixed-point steps of
    /// the coupled backward Euler (two after the kick, one before).
    Corrected,
}

/// The lubrication drag's buffers, kept between steps (none when lubrication is off).
pub(super) struct LubState {
    /// The velocities the explicit pass takes the drag at (after the kick: v + dt F/m).
    pub(super) drag_velocity: Vec<V3>,
    /// The explicit pass's or the solve's blocks of rows (one when serial), with the pairs the
    /// corrected scheme or the solve keeps (the last pass's: a step either solves or not).
    pub(super) blocks: Vec<explicit_drag::ExplicitBlock>,
    /// Per particle: the wall's law and its coefficient this step.
    pub(super) wall_law: Vec<lubrication::Law>,
    pub(super) wall_c: Vec<f64>,
    /// The kicked velocities v_a, before the drag (the dissipation's booking, `kick.rs`); the
    /// solve's step end from its second stage to after the drift.
    pub(super) kicked: Vec<V3>,
    /// Whether the last solve found any lubricated pair or wall (else its second stage is
    /// skipped too).
    pub(super) solved_any: bool,
    /// Positions predicted for mid-step.
    pub(super) midpoint: Vec<V3>,
    /// The block-Jacobi preconditioner (accumulated, then inverted in place).
    pub(super) precond: Vec<Sym>,
    /// CG vectors: those of each particle together, then the search direction and A p.
    pub(super) rows: Vec<CgRow>,
    /// The last two solved steps' corrections, the next one's starting guesses.
    pub(super) warm: Vec<WarmStart>,
    /// Which stages start from the extrapolated corrections.
    pub(super) warm_choice: WarmChoice,
    pub(super) p: Vec<V3>,
    pub(super) q: Vec<V3>,
}

impl Simulation {
    /// The drag between the first half kick and the drift (`Numerics::drag_after_kick`).
    pub(super) fn drag_after_kick(&self) -> bool {
        self.model.lubrication.as_ref().is_some_and(|l| l.numerics.drag_after_kick)
    }

    /// The pair, wall and gravity forces at the current positions and velocities (and, with the
    /// dry limit on, their dashpot share in `damping_force`), with the explicit drag when this
    /// step is explicit or probes whether the next can be. Returns how the next step integrates the
    /// drag: explicitly while the drag's load is within a limit (within `RETURN_FRACTION` of it
    /// after an implicit step, so that a load near a limit does not switch every step), each
    /// pair's backward Euler up to `explicit_drag_limit` and the corrected scheme up to
    /// `corrected_drag_limit`;
    /// solved above. The pass computes the drag for one scheme (the corrected one needs the plain
    /// coefficients): a per-pair pass over the limit hands one step to the solve and has the
    /// next pass compute the corrected drag; a corrected pass well within the per-pair limit has the next
    /// pass compute that.
    pub(super) fn pair_forces(&mut self) -> DragScheme {
        let (single, corrected) = self
            .model
            .lubrication
            .as_ref()
            .map_or((0.0, 0.0), |l| (l.numerics.explicit_drag_limit, l.numerics.corrected_drag_limit));
        let corrected_on = corrected > single;
        let from_solve = self.drag_step == DragScheme::Solved;
        let probe = !from_solve || self.probe_next || (self.steps + 1) % PROBE_INTERVAL_STEPS == 0;
        if (single > 0.0 || corrected_on) && probe {
            // Handed over from the per-pair scheme, not returning from a stiff stretch.
            let handoff = std::mem::take(&mut self.probe_next);
            let corrected_pass = self.corrected_pass;
            let load = self.explicit_pass(corrected_pass);
            self.solver.largest_drag_load = self.solver.largest_drag_load.max(load);
            let margin = if from_solve && !handoff { RETURN_FRACTION } else { 1.0 };
            if !corrected_pass {
                if load <= margin * single {
                    DragScheme::PerPair
                } else if corrected_on {
                    // The next pass computes the corrected drag; this one's serves one more step if
                    // within the per-pair scheme's own bound (module doc of `explicit_drag.rs`).
                    self.corrected_pass = true;
                    if load <= 1.0 {
                        DragScheme::PerPair
                    } else {
                        self.probe_next = true;
                        DragScheme::Solved
                    }
                } else {
                    DragScheme::Solved
                }
            } else if load <= margin * corrected {
                if load <= RETURN_FRACTION * single {
                    self.corrected_pass = false;
                }
                DragScheme::Corrected
            } else {
                DragScheme::Solved
            }
        } else {
            self.contact_pass();
            DragScheme::Solved
        }
    }

    /// The step just taken by `scheme`, counted in the solver's statistics.
    pub(super) fn count_drag_step(&mut self, scheme: DragScheme) {
        if scheme != DragScheme::Solved && self.lub.is_some() {
            self.solver.explicit_steps += 1;
            self.solver.corrected_steps += (scheme == DragScheme::Corrected) as u64;
        }
    }
}
