//! The lubrication drag split around the drift (`lubrication::drag_split`), per pair and at the
//! wall: the coefficients each scheme takes before and after the drift.
//!
//! A pair's step coefficient c is taken with the cut-off crossing located inside the step
//! (`Law::step_coefficient`), its load z = dt c/m*, and (p, q′) its split: before the drift the
//! coupled backward Euler (M + dt C_p) v_b = M v_a with c_p = p/τ per pair (τ = dt/m*), after it
//! (M + dt C_q′) v = M v_b with c_q′ = q′/τ. For one pair alone these are u_b = u_a/(1 + p) and
//! (1 − q) u_b exactly; with many, both parts are implicit and neither can overshoot. The
//! explicit schemes take each pair as if alone: impulse rates (p/τ)/(1 + p) and (q/τ)/(1 + p) on
//! u_a.

use crate::sim::effects::lubrication::{drag_split, Law};

/// One pair's (or particle and wall's) drag over a step, split around the drift.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Split {
    /// The step's coefficient c (N·s/m), the cut-off crossing located.
    pub(super) c: f64,
    /// The before-drift part's plain coefficient p/τ.
    pub(super) before: f64,
    /// The after-drift part's plain coefficient q′/τ.
    pub(super) after: f64,
    /// The pair alone: the before part's impulse over the step per unit u_a, over dt,
    /// (p/τ)/(1 + p).
    pub(super) alone_before: f64,
    /// The pair alone: the after part's, (q/τ)/(1 + p) (it acts on u_b = u_a/(1 + p)).
    pub(super) alone_after: f64,
}

/// The split of a pair at mid-step gap `mid_gap_m` whose gap moves by `gap_change_m` over the
/// step, τ = dt/m* (dt/m at the wall).
#[inline(always)]
pub(super) fn split(law: &Law, mid_gap_m: f64, gap_change_m: f64, tau: f64) -> Split {
    let c = law.step_coefficient(mid_gap_m, gap_change_m);
    if c <= 0.0 {
        return Split::default();
    }
    let (p, q_prime) = drag_split(c * tau);
    let inv_tau = 1.0 / tau;
    let per_u_a = inv_tau / (1.0 + p);
    Split {
        c,
        before: p * inv_tau,
        after: q_prime * inv_tau,
        alone_before: p * per_u_a,
        alone_after: q_prime / (1.0 + q_prime) * per_u_a,
    }
}
