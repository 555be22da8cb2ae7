//! Lubrication drag (Ball & Melrose 1995, the paper's law): a dashpot along the line of centres,
//! F = −c ΔU n with c = (3π/2) μ r_p² / (s + R_l), ΔU the normal relative velocity and s the
//! surface gap; at overlap (s ≤ 0) it saturates at (3π/2) μ r_p² / R_l.
//!
//! Choices the paper leaves open, written down here:
//! - unequal radii: r_p² → (2 R_eff)², R_eff = r_i r_j/(r_i + r_j), i.e. c = 6π μ R_eff²/(s + R_l),
//!   the Reynolds form of MODEL.md's approach law; R_l and the cut-off scale with 2 R_eff too;
//! - outer cut-off: the drag acts only while s < h_c = `lubrication_cutoff_over_radius` · r_p
//!   (default 0.5); beyond it the pair feels nothing;
//! - the wall: the same law with r_p = r_i and viscosity β μ (the paper's "effective viscosity at
//!   the wall"). The physical sphere–wall Reynolds drag would be 4× the pair law at equal radius;
//!   the paper's β absorbs such factors.
//!
//! The drag is integrated implicitly (backward Euler on the velocities, see `integrate.rs`), so it
//! never limits the time step.

use std::f64::consts::PI;

/// The law of one pair (or of a particle and the wall) with its geometry fixed, c(s): the radii do
/// not change during a run, so the simulator keeps one per neighbour pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    numerator: f64,
    cutoff_gap_m: f64,
    roughness_m: f64,
}

impl Law {
    /// No drag at any gap.
    pub const NONE: Law = Law { numerator: 0.0, cutoff_gap_m: f64::NEG_INFINITY, roughness_m: 1.0 };

    /// Two particles of effective radius `r_eff_m`.
    pub fn pair(viscosity_pa_s: f64, r_eff_m: f64, roughness_ratio: f64, cutoff_ratio: f64) -> Law {
        let scale = 2.0 * r_eff_m;
        Law {
            numerator: 6.0 * PI * viscosity_pa_s * r_eff_m * r_eff_m,
            cutoff_gap_m: cutoff_ratio * scale,
            roughness_m: roughness_ratio * scale,
        }
    }

    /// A particle of radius `radius_m` and the wall, with the wall's viscosity β μ.
    pub fn wall(wall_viscosity_pa_s: f64, radius_m: f64, roughness_ratio: f64, cutoff_ratio: f64) -> Law {
        Law {
            numerator: 1.5 * PI * wall_viscosity_pa_s * radius_m * radius_m,
            cutoff_gap_m: cutoff_ratio * radius_m,
            roughness_m: roughness_ratio * radius_m,
        }
    }

    /// The dashpot coefficient (N·s/m) at surface gap `gap_m`, or 0 beyond the cut-off.
    #[inline]
    pub fn coefficient(&self, gap_m: f64) -> f64 {
        if gap_m >= self.cutoff_gap_m {
            return 0.0;
        }
        self.numerator / (gap_m.max(0.0) + self.roughness_m)
    }
}

/// Pair dashpot coefficient (N·s/m), or 0 beyond the cut-off.
#[inline]
pub fn pair_coefficient(
    viscosity_pa_s: f64,
    r_eff_m: f64,
    gap_m: f64,
    roughness_ratio: f64,
    cutoff_ratio: f64,
) -> f64 {
    Law::pair(viscosity_pa_s, r_eff_m, roughness_ratio, cutoff_ratio).coefficient(gap_m)
}

/// Wall dashpot coefficient (N·s/m) for a particle of radius `radius_m` at gap `gap_m`, with the
/// wall's viscosity β μ already applied, or 0 beyond the cut-off.
#[inline]
pub fn wall_coefficient(
    wall_viscosity_pa_s: f64,
    radius_m: f64,
    gap_m: f64,
    roughness_ratio: f64,
    cutoff_ratio: f64,
) -> f64 {
    Law::wall(wall_viscosity_pa_s, radius_m, roughness_ratio, cutoff_ratio).coefficient(gap_m)
}

/// The closed form of two spheres closing under lubrication alone (MODEL.md): the closing speed at
/// gap s, starting at v₀ from gap s₀: v(s) = v₀ − (6π μ R_eff² / m*) ln((s₀ + R_l)/(s + R_l)).
pub fn approach_speed_m_s(
    v0_m_s: f64,
    viscosity_pa_s: f64,
    r_eff_m: f64,
    reduced_mass_kg: f64,
    roughness_m: f64,
    s0_m: f64,
    s_m: f64,
) -> f64 {
    v0_m_s
        - 6.0 * PI * viscosity_pa_s * r_eff_m * r_eff_m / reduced_mass_kg
            * ((s0_m + roughness_m) / (s_m + roughness_m)).ln()
}

/// The critical wall Stokes number below which a sphere falling on the wall through liquid stops
/// before contact, from the approach law with the wall form above: the speed lost between the
/// cut-off h₀ and contact is U · ln((h₀ + R_l)/R_l) / (4 St_w), so St_c = ln((h₀ + R_l)/R_l) / 4.
pub fn critical_wall_stokes(roughness_ratio: f64, cutoff_ratio: f64) -> f64 {
    ((cutoff_ratio + roughness_ratio) / roughness_ratio).ln() / 4.0
}
