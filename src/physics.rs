//! The paper's quantities, as plain functions with their units in their names.
//!
//! This is the ground floor: every stage may use it, it uses nothing of theirs. The forms are the
//! ones in Klein Schaarsberg et al., "From splashing to bouncing" (restated, with every choice, in
//! `docs/model.md`); where the paper leaves a choice open, the doc comment says which one is taken.

use std::f64::consts::PI;

/// Standard gravity (m/s²), used unless a user gives another value.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// The paper's roughness length as a fraction of the particle radius (R_l = 0.01 r_p).
pub const PAPER_ROUGHNESS_OVER_RADIUS: f64 = 0.01;

/// Random close packing of monodisperse spheres, the upper bound a packing fraction may take.
pub const CLOSE_PACKING_3D: f64 = 0.64;

/// Random close packing of monodisperse discs in a plane.
pub const CLOSE_PACKING_2D: f64 = 0.84;

/// Hertz contact time in units of δ_max / v for the force law F = K δ^{3/2}:
/// t_c = 2 (δ_max/v) ∫₀¹ (1 − x^{5/2})^{−1/2} dx = 2 (δ_max/v) · (2/5) B(2/5, 1/2) = 2.9432 δ_max/v.
pub const HERTZ_CONTACT_TIME_OVER_DMAX_V: f64 = 2.943_275;

/// Particle Weber number We_p = ρ_p r_p U² / σ, with r_p the particle **radius**.
/// Infinite when σ = 0 (no confinement by surface tension).
pub fn particle_weber(density_kg_m3: f64, radius_m: f64, speed_m_s: f64, surface_tension_n_m: f64) -> f64 {
    density_kg_m3 * radius_m * speed_m_s * speed_m_s / surface_tension_n_m
}

/// Stokes number St = (2/9) ρ_p r_p U / μ. Infinite when μ = 0.
pub fn stokes(density_kg_m3: f64, radius_m: f64, speed_m_s: f64, viscosity_pa_s: f64) -> f64 {
    2.0 / 9.0 * density_kg_m3 * radius_m * speed_m_s / viscosity_pa_s
}

/// Wall Stokes number St_w = (2/9) ρ_p r_p U / (β μ), β ∈ [0, 1] the wall-drag factor.
/// Infinite when β μ = 0.
pub fn wall_stokes(
    density_kg_m3: f64,
    radius_m: f64,
    speed_m_s: f64,
    viscosity_pa_s: f64,
    wall_drag_beta: f64,
) -> f64 {
    stokes(density_kg_m3, radius_m, speed_m_s, wall_drag_beta * viscosity_pa_s)
}

/// Restored energy E_p/E_k = g h / (U²/2), from the centre of mass's rise `rise_m` after an
/// impact at `impact_speed_m_s`.
pub fn restored_energy_ratio(rise_m: f64, impact_speed_m_s: f64, gravity_m_s2: f64) -> f64 {
    gravity_m_s2 * rise_m / (0.5 * impact_speed_m_s * impact_speed_m_s)
}

/// Mean density of a suspension, φ ρ_p + (1 − φ) ρ_l.
pub fn suspension_density_kg_m3(
    packing_fraction: f64,
    particle_density_kg_m3: f64,
    liquid_density_kg_m3: f64,
) -> f64 {
    packing_fraction * particle_density_kg_m3 + (1.0 - packing_fraction) * liquid_density_kg_m3
}

/// The droplet's potential energy at a rise `rise_m`:
/// E_p ≈ (4/3) π r_d³ [φ ρ_p + (1 − φ) ρ_l] g h (the paper's estimate for a spherical drop).
pub fn droplet_potential_energy_j(
    drop_radius_m: f64,
    packing_fraction: f64,
    particle_density_kg_m3: f64,
    liquid_density_kg_m3: f64,
    rise_m: f64,
    gravity_m_s2: f64,
) -> f64 {
    let rho = suspension_density_kg_m3(packing_fraction, particle_density_kg_m3, liquid_density_kg_m3);
    4.0 / 3.0 * PI * drop_radius_m.powi(3) * rho * gravity_m_s2 * rise_m
}

/// The appendix's bouncing bound as the paper writes it: St ≲ 10 φ² / (1 − φ)³ (≈ 56 at φ = 0.6).
pub fn bounce_bound_stokes_paper(packing_fraction: f64) -> f64 {
    10.0 * packing_fraction * packing_fraction / (1.0 - packing_fraction).powi(3)
}

/// The same bound with the usual per-particle Kozeny–Carman factor, 10 φ / (1 − φ)³ (≈ 94 at
/// φ = 0.6): the Kozeny–Carman drag per particle carries one power of φ less than the drag per
/// volume of bed that the paper's form uses.
pub fn bounce_bound_stokes_kozeny_carman(packing_fraction: f64) -> f64 {
    10.0 * packing_fraction / (1.0 - packing_fraction).powi(3)
}

/// Mass of a sphere (kg).
pub fn sphere_mass_kg(radius_m: f64, density_kg_m3: f64) -> f64 {
    4.0 / 3.0 * PI * radius_m.powi(3) * density_kg_m3
}

/// Hertz stiffness K in F = K δ^{3/2} for two equal spheres of radius r, the paper's law
/// F = (2E/3) √(2 r_p) δ^{3/2}.
pub fn hertz_stiffness_equal_spheres(youngs_modulus_pa: f64, radius_m: f64) -> f64 {
    2.0 * youngs_modulus_pa / 3.0 * (2.0 * radius_m).sqrt()
}

/// Hertz stiffness for unequal radii, K = (4/3) E √(R_eff) with R_eff = r_i r_j / (r_i + r_j);
/// it reduces to the paper's law when r_i = r_j. The paper's E plays the role of the reduced
/// modulus E*. A wall is the limit r_j → ∞ (R_eff = r_i).
pub fn hertz_stiffness(youngs_modulus_pa: f64, effective_radius_m: f64) -> f64 {
    4.0 / 3.0 * youngs_modulus_pa * effective_radius_m.sqrt()
}

/// Peak overlap of a Hertz collision with closing speed `speed_m_s` and reduced mass
/// `reduced_mass_kg`: δ_max = (5 m* v² / (4 K))^{2/5}, from ½ m* v² = (2/5) K δ_max^{5/2}.
pub fn hertz_peak_overlap_m(reduced_mass_kg: f64, speed_m_s: f64, stiffness: f64) -> f64 {
    (5.0 * reduced_mass_kg * speed_m_s * speed_m_s / (4.0 * stiffness)).powf(0.4)
}

/// Density of air at 20 °C and 1 atm (kg/m³): what fills a dry granular drop's pores.
pub const AIR_DENSITY_KG_M3: f64 = 1.204;

/// The overlap, in radii, up to which the Hertz law describes a contact. Hertz theory assumes a
/// contact radius a = √(R_eff δ) small against the radius; at δ = 0.1 r (a ≈ 0.22 r between equal
/// spheres) it is already stretched, and beyond it the predicted force and contact time are the
/// law's extrapolation, not the material's.
pub const HERTZ_RANGE_OVERLAP_OVER_RADIUS: f64 = 0.1;

/// Duration of a Hertz collision, t_c = 2.9432 δ_max / v.
pub fn hertz_contact_time_s(reduced_mass_kg: f64, speed_m_s: f64, stiffness: f64) -> f64 {
    HERTZ_CONTACT_TIME_OVER_DMAX_V * hertz_peak_overlap_m(reduced_mass_kg, speed_m_s, stiffness) / speed_m_s
}

/// Lubrication dashpot coefficient at a gap `gap_m`: c = (3π/2) μ r_p² / (s + R_l), with the gap
/// taken as zero at overlap (the paper's saturation).
pub fn lubrication_coefficient_n_s_m(
    viscosity_pa_s: f64,
    radius_m: f64,
    gap_m: f64,
    roughness_m: f64,
) -> f64 {
    1.5 * PI * viscosity_pa_s * radius_m * radius_m / (gap_m.max(0.0) + roughness_m)
}

/// Time constant m*/c of the lubrication dashpot at contact for two equal particles (m* = m/2).
pub fn lubrication_time_constant_s(
    density_kg_m3: f64,
    radius_m: f64,
    viscosity_pa_s: f64,
    roughness_m: f64,
) -> f64 {
    let reduced_mass = 0.5 * sphere_mass_kg(radius_m, density_kg_m3);
    reduced_mass / lubrication_coefficient_n_s_m(viscosity_pa_s, radius_m, 0.0, roughness_m)
}

/// The largest stable forward-Euler time step when a particle is held by `neighbours` lubrication
/// dashpots at contact: dt < m / (Z c). With R_l = 0.01 r_p this is ρ r² / (112.5 Z μ). An
/// implicit treatment of lubrication removes this limit; it is shown so a user sees what it saves.
pub fn explicit_lubrication_dt_limit_s(
    density_kg_m3: f64,
    radius_m: f64,
    viscosity_pa_s: f64,
    roughness_m: f64,
    neighbours: f64,
) -> f64 {
    sphere_mass_kg(radius_m, density_kg_m3)
        / (neighbours * lubrication_coefficient_n_s_m(viscosity_pa_s, radius_m, 0.0, roughness_m))
}

/// Time steps per Hertz contact: the explicit integrator resolves a collision with this many
/// steps (velocity Verlet keeps the energy of a Hertz collision to about 1e-4 at 40 steps).
pub const DEFAULT_STEPS_PER_CONTACT: f64 = 40.0;

/// The explicit time step a Hertz contact asks for, t_c / [`DEFAULT_STEPS_PER_CONTACT`].
pub fn contact_time_step_s(contact_time_s: f64) -> f64 {
    contact_time_s / DEFAULT_STEPS_PER_CONTACT
}

/// Everything `splashlab numbers` prints: the dimensionless numbers of an impact and the time
/// scales that decide how it can be simulated.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ImpactNumbers {
    pub radius_m: f64,
    pub particle_density_kg_m3: f64,
    pub viscosity_pa_s: f64,
    pub surface_tension_n_m: f64,
    pub impact_speed_m_s: f64,
    pub wall_drag_beta: f64,
    pub packing_fraction: f64,
    pub youngs_modulus_pa: f64,
    pub particle_weber: f64,
    pub stokes: f64,
    pub wall_stokes: f64,
    /// St/U (s/m): a particle and liquid's label, independent of speed (the paper's Fig. 9).
    pub stokes_per_speed_s_m: f64,
    /// The appendix's bound as the paper writes it, 10 φ²/(1 − φ)³.
    pub bounce_bound_stokes_paper: f64,
    /// The per-particle Kozeny–Carman form, 10 φ/(1 − φ)³.
    pub bounce_bound_stokes_kozeny_carman: f64,
    /// Hertz peak overlap of two particles closing at U (m).
    pub hertz_peak_overlap_m: f64,
    /// Hertz contact time of two particles closing at U (s).
    pub hertz_contact_time_s: f64,
    /// Lubrication time constant m*/c at contact, R_l = 0.01 r_p (s); infinite without viscosity.
    pub lubrication_time_constant_s: f64,
    /// Time step the contacts ask for, t_c / DEFAULT_STEPS_PER_CONTACT (s).
    pub contact_time_step_s: f64,
    /// Forward-Euler limit from lubrication with 12 close neighbours (s); infinite without viscosity.
    pub explicit_lubrication_dt_limit_s: f64,
    /// Which of the two limits an explicit scheme would be bound by: `contact` or `lubrication`.
    pub explicit_limiting_effect: String,
}

/// Close neighbours of a particle in a random close packing, for the explicit lubrication limit.
pub const CLOSE_NEIGHBOURS: f64 = 12.0;

impl ImpactNumbers {
    /// Compute from the physical inputs.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        radius_m: f64,
        particle_density_kg_m3: f64,
        viscosity_pa_s: f64,
        surface_tension_n_m: f64,
        speed_m_s: f64,
        wall_drag_beta: f64,
        packing_fraction: f64,
        youngs_modulus_pa: f64,
    ) -> Self {
        let (r, rho, mu) = (radius_m, particle_density_kg_m3, viscosity_pa_s);
        let m_star = 0.5 * sphere_mass_kg(r, rho);
        let k = hertz_stiffness_equal_spheres(youngs_modulus_pa, r);
        let tc = hertz_contact_time_s(m_star, speed_m_s, k);
        let roughness = PAPER_ROUGHNESS_OVER_RADIUS * r;
        let tau = lubrication_time_constant_s(rho, r, mu, roughness);
        let dt_contact = contact_time_step_s(tc);
        let dt_lub = explicit_lubrication_dt_limit_s(rho, r, mu, roughness, CLOSE_NEIGHBOURS);
        ImpactNumbers {
            radius_m: r,
            particle_density_kg_m3: rho,
            viscosity_pa_s: mu,
            surface_tension_n_m,
            impact_speed_m_s: speed_m_s,
            wall_drag_beta,
            packing_fraction,
            youngs_modulus_pa,
            particle_weber: particle_weber(rho, r, speed_m_s, surface_tension_n_m),
            stokes: stokes(rho, r, speed_m_s, mu),
            wall_stokes: wall_stokes(rho, r, speed_m_s, mu, wall_drag_beta),
            stokes_per_speed_s_m: stokes(rho, r, 1.0, mu),
            bounce_bound_stokes_paper: bounce_bound_stokes_paper(packing_fraction),
            bounce_bound_stokes_kozeny_carman: bounce_bound_stokes_kozeny_carman(packing_fraction),
            hertz_peak_overlap_m: hertz_peak_overlap_m(m_star, speed_m_s, k),
            hertz_contact_time_s: tc,
            lubrication_time_constant_s: tau,
            contact_time_step_s: dt_contact,
            explicit_lubrication_dt_limit_s: dt_lub,
            explicit_limiting_effect: if dt_lub < dt_contact { "lubrication" } else { "contact" }.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    // P1: glass 76 µm, 2520 kg/m³; P2: ZrO2 138 µm, 3840 kg/m³; water: σ = 72 mN/m, μ = 1 mPa·s.

    #[test]
    fn impact_numbers_say_lubrication_limits_explicit_steps_when_viscous() {
        let water = ImpactNumbers::compute(138e-6, 3840.0, 1e-3, 0.072, 1.0, 1.0, 0.59, 50e6);
        assert_eq!(water.explicit_limiting_effect, "contact");
        let glycerol = ImpactNumbers::compute(76e-6, 2520.0, 1.0, 0.064, 1.0, 1.0, 0.59, 50e6);
        assert_eq!(glycerol.explicit_limiting_effect, "lubrication");
        assert!(glycerol.contact_time_step_s / glycerol.explicit_lubrication_dt_limit_s > 10.0);
        let dry = ImpactNumbers::compute(138e-6, 3840.0, 0.0, 0.0, 1.0, 1.0, 0.59, 50e6);
        assert!(dry.stokes.is_infinite() && dry.particle_weber.is_infinite());
        assert_eq!(dry.explicit_limiting_effect, "contact");
    }

    #[test]
    fn weber_and_stokes_of_p2_in_water_at_1_m_s() {
        // By hand: 3840 · 138e-6 · 1 / 0.072 = 7.36; (2/9) · 3840 · 138e-6 · 1 / 1e-3 = 117.76.
        assert_relative_eq!(particle_weber(3840.0, 138e-6, 1.0, 0.072), 7.36, max_relative = 1e-3);
        assert_relative_eq!(stokes(3840.0, 138e-6, 1.0, 1e-3), 117.76, max_relative = 1e-4);
    }

    #[test]
    fn stokes_of_p1_in_glycerol_99_at_0_44_m_s() {
        // (2/9) · 2520 · 76e-6 · 0.44 / 1.09 = 0.01718 (docs/model.md: ≈ 0.017).
        assert_relative_eq!(stokes(2520.0, 76e-6, 0.44, 1.09), 0.017_18, max_relative = 1e-3);
    }

    #[test]
    fn wall_stokes_scales_with_one_over_beta_and_is_infinite_at_zero_drag() {
        let st = stokes(3840.0, 138e-6, 1.0, 0.1);
        assert_relative_eq!(wall_stokes(3840.0, 138e-6, 1.0, 0.1, 0.5), 2.0 * st, max_relative = 1e-12);
        assert!(wall_stokes(3840.0, 138e-6, 1.0, 0.1, 0.0).is_infinite());
    }

    #[test]
    fn restored_energy_of_a_full_rebound_is_one() {
        // A ball thrown up at U rises U²/(2g).
        let u = 0.8;
        let h = u * u / (2.0 * 9.81);
        assert_relative_eq!(restored_energy_ratio(h, u, 9.81), 1.0, max_relative = 1e-12);
    }

    #[test]
    fn droplet_potential_energy_is_about_the_papers_2_uj() {
        // 362 µm ZrO2 (3930) in 1055 mPa·s silicone oil (971 kg/m³), φ = 0.59, r_d = 2.35 mm:
        // ρ = 0.59·3930 + 0.41·971 = 2716.9; E_p = 4/3 π (2.35e-3)³ · 2716.9 · 9.81 · h.
        // A rise of 1.4 mm gives 1.97 µJ, the paper's "about 2 µJ".
        let e = droplet_potential_energy_j(2.35e-3, 0.59, 3930.0, 971.0, 1.4e-3, 9.81);
        let by_hand = 4.0 / 3.0 * PI * 2.35e-3_f64.powi(3) * 2716.9 * 9.81 * 1.4e-3;
        assert_relative_eq!(e, by_hand, max_relative = 1e-4);
        assert!((1.5e-6..2.5e-6).contains(&e));
    }

    #[test]
    fn bounce_bounds_at_phi_0_6() {
        // 10 · 0.36 / 0.064 = 56.25 (the paper's 56); 10 · 0.6 / 0.064 = 93.75 (≈ 94).
        assert_relative_eq!(bounce_bound_stokes_paper(0.6), 56.25, max_relative = 1e-12);
        assert_relative_eq!(bounce_bound_stokes_kozeny_carman(0.6), 93.75, max_relative = 1e-12);
    }

    #[test]
    fn hertz_laws_agree_for_equal_spheres() {
        let r = 138e-6;
        assert_relative_eq!(
            hertz_stiffness_equal_spheres(50e6, r),
            hertz_stiffness(50e6, r / 2.0),
            max_relative = 1e-12
        );
    }

    #[test]
    fn hertz_contact_times_match_model_md() {
        // docs/model.md: at E = 50 MPa and v = 1 m/s, t_c ≈ 6.4 µs (P1), 14 µs (P2), 37 µs (P3).
        for (r, rho, expected_us) in [(76e-6, 2520.0, 6.4), (138e-6, 3840.0, 14.0), (362e-6, 3930.0, 37.0)] {
            let m_star = 0.5 * sphere_mass_kg(r, rho);
            let k = hertz_stiffness_equal_spheres(50e6, r);
            let tc_us = hertz_contact_time_s(m_star, 1.0, k) * 1e6;
            assert!((tc_us - expected_us).abs() / expected_us < 0.04, "r = {r}: {tc_us} µs vs {expected_us}");
        }
    }

    #[test]
    fn hertz_contact_time_matches_the_reduced_quantity_form() {
        // t_c = 2.8683 (m*² / (R* E*² v))^{1/5} with K = (4/3) E* √R*.
        let (m_star, e_star, r_star, v) = (1.3e-9, 7.0e7, 5e-5, 2.3);
        let k = hertz_stiffness(e_star, r_star);
        let tc = hertz_contact_time_s(m_star, v, k);
        let other = 2.8683 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2);
        assert_relative_eq!(tc, other, max_relative = 1e-4);
    }

    #[test]
    fn lubrication_time_constant_of_p1_at_1_pa_s() {
        // docs/model.md: m*/c = 0.065 µs for P1 at μ = 1 Pa·s, R_l = 0.01 r_p.
        let tau = lubrication_time_constant_s(2520.0, 76e-6, 1.0, 0.76e-6);
        assert_relative_eq!(tau * 1e6, 0.0647, max_relative = 1e-2);
    }

    #[test]
    fn explicit_lubrication_limit_is_rho_r2_over_112_5_z_mu() {
        let (rho, r, mu, z) = (2520.0, 76e-6, 1.0, 12.0);
        let dt = explicit_lubrication_dt_limit_s(rho, r, mu, 0.01 * r, z);
        assert_relative_eq!(dt, rho * r * r / (112.5 * z * mu), max_relative = 1e-12);
    }
}
