//! The lubrication drag over a step, taken around the drift, per pair and at the wall: the
//! coefficients each scheme takes.
//!
//! A pair's step coefficient c is taken with the cut-off crossing located inside the step
//! (`Law::step_coefficient`), its load z = dt c/m* (τ = dt/m*). The solve takes the coupled
//! drag by a two-stage L-stable SDIRK ([`SDIRK_GAMMA`]), both stages (M + dt γC) y = M y_prev
//! before the drift; the corrected scheme takes each stage by fixed-point steps; each pair's
//! scheme takes the pair alone in closed form. A split of each pair's drag into a part before
//! the drift and one after it (the exponential integrator's, exact for a pair alone) was tried
//! and dropped: applied pair by pair to a packed drop whose modes are stiffer than any of its
//! pairs, it let pressed clusters creep up to twice too fast (the 2D bounce at St = 0.25
//! restored 0.27 at the default step against 0.207 converged, `docs/numerics.md`).

use crate::sim::effects::lubrication::Law;

/// One pair's (or particle and wall's) drag over a step, split around the drift.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Split {
    /// The step's coefficient c (N·s/m), the cut-off crossing located.
    pub(super) c: f64,
    /// The pair alone: the impulse before the drift per unit u_a, over dt, (1 − D)/τ.
    pub(super) alone_before: f64,
    /// The pair alone: the impulse after the drift per unit u_a, over dt, (D − R)/τ.
    pub(super) alone_after: f64,
    /// The pair alone: the first stage's impulse per unit u_a, over dt, (1 − 1/(1 + γz))/τ (the
    /// corrected scheme's predictor of y₁).
    pub(super) alone_stage: f64,
    /// The pair alone: both stages' impulse per unit u_a, over dt, (1 − 1/(1 + γz)²)/τ (the
    /// corrected scheme's predictor of y₂).
    pub(super) alone_stage2: f64,
    /// The solve's stage coefficient γ c ([`SDIRK_GAMMA`]): both stages solve
    /// (M + dt C_γ) y = M y_prev with it.
    pub(super) stage: f64,
}

/// The solved drag's two-stage L-stable SDIRK (γ = 1 − 1/√2): per mode of load Z the stages
/// y₁ = v_a/(1 + γZ), y₂ = y₁/(1 + γZ) give the drift velocity v_b = γ y₁ + (1 − γ) y₂
/// = (1 + γ²Z)/(1 + γZ)² v_a and the step's end v = (1 + √2) y₂ − √2 y₁ = (1 + (1 − √2)Z)/(1 + γZ)² v_a:
/// second order, v → 0 as Z → ∞, and v_a − v = Z v_b exactly, so that every mode of the
/// coupled drag (not only a pair alone) creeps at F/c under a steady force.
pub(super) const SDIRK_GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// The split of a pair at mid-step gap `mid_gap_m` whose gap moves by `gap_change_m` over the
/// step, τ = dt/m* (dt/m at the wall): the pair alone takes the solve's two stages
/// ([`SDIRK_GAMMA`]) in closed form, u_b = D(z) u_a and u = R(z) u_a with z = c τ,
/// D = (1 + γ²z)/(1 + γz)² and R = (1 + (1 − √2) z)/(1 + γz)².
#[inline(always)]
pub(super) fn split(law: &Law, mid_gap_m: f64, gap_change_m: f64, tau: f64) -> Split {
    let c = law.step_coefficient(mid_gap_m, gap_change_m);
    if c <= 0.0 {
        return Split::default();
    }
    let (g, z) = (SDIRK_GAMMA, c * tau);
    let stage = 1.0 / (1.0 + g * z);
    let (drift, end) =
        ((1.0 + g * g * z) * stage * stage, (1.0 + (1.0 - std::f64::consts::SQRT_2) * z) * stage * stage);
    let inv_tau = 1.0 / tau;
    Split {
        c,
        alone_before: (1.0 - drift) * inv_tau,
        alone_after: (drift - end) * inv_tau,
        alone_stage: (1.0 - stage) * inv_tau,
        alone_stage2: (1.0 - stage * stage) * inv_tau,
        stage: g * c,
    }
}
