//! Hertz contact: F = K δ^{3/2} along the line of centres, K = (4/3) E √R_eff with
//! R_eff = r_i r_j / (r_i + r_j); for equal radii this is the paper's (2E/3) √(2 r_p) δ^{3/2}.
//! The wall is the limit r_j → ∞ (R_eff = r_i). E is the paper's contact modulus (30–100 MPa).

use crate::physics::{hertz_contact_time_s, hertz_stiffness};
use crate::sim::effects::dry_restitution;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// The stiffness K of a contact with effective radius `r_eff_m`.
#[inline]
pub fn stiffness(youngs_pa: f64, r_eff_m: f64) -> f64 {
    hertz_stiffness(youngs_pa, r_eff_m)
}

/// The repulsive force magnitude at overlap `overlap_m` (> 0).
#[inline]
pub fn force(stiffness: f64, overlap_m: f64) -> f64 {
    stiffness * overlap_m * overlap_m.sqrt()
}

/// The elastic energy at overlap `overlap_m`: (2/5) K δ^{5/2}.
#[inline]
pub fn energy(stiffness: f64, overlap_m: f64) -> f64 {
    0.4 * stiffness * overlap_m * overlap_m * overlap_m.sqrt()
}

/// The duration of an elastic collision closing at `speed_m_s`.
pub fn contact_time_s(reduced_mass_kg: f64, r_eff_m: f64, youngs_pa: f64, speed_m_s: f64) -> f64 {
    hertz_contact_time_s(reduced_mass_kg, speed_m_s, stiffness(youngs_pa, r_eff_m))
}

/// The normal force on i of a touching pair (`dist2` = |d|² < `sum_radius`², d = x_i − x_j,
/// `dv` = v_i − v_j, read only when damped) and its dashpot's share.
#[inline(always)]
pub(crate) fn touching_force<const DAMPED: bool>(
    d: V3,
    dist2: f64,
    dv: V3,
    sum_radius: f64,
    stiffness: f64,
    dashpot: f64,
) -> (V3, V3) {
    let dist = dist2.sqrt();
    let overlap = sum_radius - dist;
    let inv = 1.0 / dist;
    let fe = force(stiffness, overlap);
    if DAMPED {
        let u = dv.dot(&d) * inv;
        let fnorm = (fe - dry_restitution::dashpot_at(dashpot, overlap) * u).max(0.0);
        (d * (fnorm * inv), d * ((fnorm - fe) * inv))
    } else {
        (d * (fe * inv), V3::zeros())
    }
}

/// The wall's normal force on a particle (z) and its dashpot's share (zero if undamped), from the
/// particle's wall stiffness and (if damped) its wall dashpot prefactor γ √(m K).
#[inline(always)]
pub(crate) fn wall_contact(k: f64, eta: Option<f64>, radius: f64, z: f64, vz: f64) -> (f64, f64) {
    let gap = z - radius;
    if gap >= 0.0 {
        return (0.0, 0.0);
    }
    let overlap = -gap;
    let fe = force(k, overlap);
    match eta {
        Some(eta) => {
            let fnorm = (fe - dry_restitution::dashpot_at(eta, overlap) * vz).max(0.0);
            (fnorm, fnorm - fe)
        }
        None => (fe, 0.0),
    }
}
