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
//! - 2D runs (`lubrication_2d`): the paper's 2D figure has discs in a plane and does not say which
//!   law it used. A disc in a 2D flow is a cylinder seen end-on, and the liquid squeezed out of
//!   the gap between two parallel cylinders can leave only in the plane, so its drag grows as
//!   s^(-3/2), not s^(-1): Reynolds' equation for the gap h + x²/(2 R_eff) gives, per unit length,
//!   F/L = 3√2 π μ ΔU (R_eff/h)^(3/2) (for equal radii (3π/2) μ ΔU (r_p/h)^(3/2), the paper's
//!   form with r_p²/h → (r_p/h)^(3/2)). The length L is the one that gives a cylinder the mass of
//!   its sphere, L = (4/3) · 2 R_eff (= 4/3 r_p), so masses, St and t₀ keep their 3D meaning:
//!   c = 8√2 π μ R_eff^(5/2) / (s + R_l)^(3/2), at contact (4/3)√(r_p/R_l) ≈ 13× the sphere law.
//!   The wall is again the equal-radius pair law with r_p = r_i: 2π β μ r_i^(5/2)/(s + R_l)^(3/2).
//!   `lubrication_2d = "sphere"` keeps the 3D law for discs.
//!
//! The drag is integrated implicitly (backward Euler on the velocities, see `integrate.rs`), so it
//! never limits the time step.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Which gap law lubrication follows: spheres (3D, and 2D on request) or cylinders (2D default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Geometry {
    /// c ∝ 1/(s + R_l): the paper's law for spheres.
    #[default]
    Sphere,
    /// c ∝ 1/(s + R_l)^(3/2): parallel cylinders of the sphere's mass (2D flow).
    Cylinder,
}

/// The law of one pair (or of a particle and the wall) with its geometry fixed, c(s): the radii do
/// not change during a run, so the simulator keeps one per neighbour pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    numerator: f64,
    cutoff_gap_m: f64,
    roughness_m: f64,
    cylinder: bool,
}

impl Law {
    /// No drag at any gap.
    pub const NONE: Law =
        Law { numerator: 0.0, cutoff_gap_m: f64::NEG_INFINITY, roughness_m: 1.0, cylinder: false };

    /// Two particles of effective radius `r_eff_m` with the given gap law.
    pub fn pair(
        geometry: Geometry,
        viscosity_pa_s: f64,
        r_eff_m: f64,
        roughness_ratio: f64,
        cutoff_ratio: f64,
    ) -> Law {
        let scale = 2.0 * r_eff_m;
        let numerator = match geometry {
            Geometry::Sphere => 6.0 * PI * viscosity_pa_s * r_eff_m * r_eff_m,
            Geometry::Cylinder => 8.0 * 2f64.sqrt() * PI * viscosity_pa_s * r_eff_m.powf(2.5),
        };
        Law {
            numerator,
            cutoff_gap_m: cutoff_ratio * scale,
            roughness_m: roughness_ratio * scale,
            cylinder: geometry == Geometry::Cylinder,
        }
    }

    /// A particle of radius `radius_m` and the wall with the given gap law: the equal-radius pair
    /// law with r_p = `radius_m` (R_eff = r_p/2) and the wall's viscosity β μ.
    pub fn wall(
        geometry: Geometry,
        wall_viscosity_pa_s: f64,
        radius_m: f64,
        roughness_ratio: f64,
        cutoff_ratio: f64,
    ) -> Law {
        Self::pair(geometry, wall_viscosity_pa_s, 0.5 * radius_m, roughness_ratio, cutoff_ratio)
    }

    /// The dashpot coefficient (N·s/m) at surface gap `gap_m`, or 0 beyond the cut-off.
    #[inline]
    pub fn coefficient(&self, gap_m: f64) -> f64 {
        if gap_m >= self.cutoff_gap_m {
            return 0.0;
        }
        self.numerator / self.denominator(gap_m)
    }

    /// c′/|d|² with c′ = c/(1 + c τ) at surface gap `gap_m`, τ = dt/m* (dt/m at the wall), for
    /// centres `d` apart with |d|² = `distance2_m2`, or 0 beyond the cut-off: c′ is the
    /// coefficient whose explicit impulse over a step dt equals backward Euler's on this drag
    /// alone (the relative speed u → u/(1 + c τ)), so that an explicit step neither overshoots
    /// nor loses accuracy where c τ is not small. One division: N/((d(s) + N τ) |d|²).
    #[inline]
    pub fn weight_over_step(&self, gap_m: f64, distance2_m2: f64, tau_s_per_kg: f64) -> f64 {
        if gap_m >= self.cutoff_gap_m {
            return 0.0;
        }
        self.numerator / ((self.denominator(gap_m) + self.numerator * tau_s_per_kg) * distance2_m2)
    }

    /// c/(1 + c τ) at surface gap `gap_m` ([`Law::weight_over_step`] times |d|²): the wall's.
    #[inline]
    pub fn coefficient_over_step(&self, gap_m: f64, tau_s_per_kg: f64) -> f64 {
        self.weight_over_step(gap_m, 1.0, tau_s_per_kg)
    }

    /// The coefficient over a step in which the gap moves linearly by `gap_change_m` about
    /// `mid_gap_m` (its value at mid-step): c at the middle of the part of the step spent inside
    /// the cut-off, times that part's fraction of the step. Where the whole step is inside it is
    /// c(`mid_gap_m`), the midpoint rule; a step that crosses the cut-off takes its drag from the
    /// crossing on, so the drag's switch-on is located inside the step and the impulse stays
    /// second order in dt (c itself jumps from 0 at the cut-off).
    #[inline]
    pub fn step_coefficient(&self, mid_gap_m: f64, gap_change_m: f64) -> f64 {
        let half = 0.5 * gap_change_m.abs();
        let (low, high) = (mid_gap_m - half, mid_gap_m + half);
        if high < self.cutoff_gap_m {
            return self.numerator / self.denominator(mid_gap_m);
        }
        if low >= self.cutoff_gap_m {
            return 0.0;
        }
        let inside = (self.cutoff_gap_m - low) / (high - low);
        inside * self.numerator / self.denominator(0.5 * (low + self.cutoff_gap_m))
    }

    /// The gap beyond which the drag is off (m).
    pub fn cutoff_gap_m(&self) -> f64 {
        self.cutoff_gap_m
    }

    /// c(s)/|d|² for a pair at surface gap `gap_m` (inside the cut-off) whose centres are `d`
    /// apart, with |d|² = `distance2_m2`: the weight w of the dashpot c n nᵀ = w d dᵀ, which the
    /// solver uses so that a pair costs one division and no normalisation.
    #[inline]
    pub fn weight_over_distance2(&self, gap_m: f64, distance2_m2: f64) -> f64 {
        self.numerator / (self.denominator(gap_m) * distance2_m2)
    }

    /// c(s) = numerator / this.
    #[inline(always)]
    fn denominator(&self, gap_m: f64) -> f64 {
        let h = gap_m.max(0.0) + self.roughness_m;
        if self.cylinder {
            h * h.sqrt()
        } else {
            h
        }
    }
}

/// The closed form of two particles closing under lubrication alone, for either gap law:
/// m* dv/ds = c(s), so v(s) = v₀ − (1/m*) ∫ₛ^{s₀} c. For spheres (MODEL.md)
/// v(s) = v₀ − (6π μ R_eff² / m*) ln((s₀ + R_l)/(s + R_l)); for cylinders c = N (s + R_l)^(-3/2)
/// with N = 8√2 π μ R_eff^(5/2), and the integral is 2 N [(s + R_l)^(-1/2) − (s₀ + R_l)^(-1/2)].
#[allow(clippy::too_many_arguments)]
pub fn approach_speed_m_s(
    geometry: Geometry,
    v0_m_s: f64,
    viscosity_pa_s: f64,
    r_eff_m: f64,
    reduced_mass_kg: f64,
    roughness_m: f64,
    s0_m: f64,
    s_m: f64,
) -> f64 {
    let integral = match geometry {
        Geometry::Sphere => {
            6.0 * PI * viscosity_pa_s * r_eff_m * r_eff_m * ((s0_m + roughness_m) / (s_m + roughness_m)).ln()
        }
        Geometry::Cylinder => {
            8.0 * 2f64.sqrt()
                * PI
                * viscosity_pa_s
                * r_eff_m.powf(2.5)
                * 2.0
                * ((s_m + roughness_m).powf(-0.5) - (s0_m + roughness_m).powf(-0.5))
        }
    };
    v0_m_s - integral / reduced_mass_kg
}

/// The critical wall Stokes number below which a particle falling on the wall through liquid
/// stops before contact, from the approach law with the wall form above. For spheres the speed
/// lost between the cut-off h₀ and contact is U · ln((h₀ + R_l)/R_l) / (4 St_w), so
/// St_c = ln((h₀ + R_l)/R_l) / 4; for cylinders it is
/// (2/3) U [ε^(-1/2) − (ε + h₀/r_p)^(-1/2)] / St_w with ε = R_l/r_p, so that is St_c.
pub fn critical_wall_stokes(geometry: Geometry, roughness_ratio: f64, cutoff_ratio: f64) -> f64 {
    match geometry {
        Geometry::Sphere => ((cutoff_ratio + roughness_ratio) / roughness_ratio).ln() / 4.0,
        Geometry::Cylinder => {
            2.0 / 3.0 * (roughness_ratio.powf(-0.5) - (roughness_ratio + cutoff_ratio).powf(-0.5))
        }
    }
}
