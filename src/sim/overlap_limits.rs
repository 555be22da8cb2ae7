//! How far a run may push the Hertz contact law before its results stop meaning anything, and
//! the fastest closing speed the time step must resolve.
//!
//! Hertz's law is a small-overlap law: up to [`HERTZ_RANGE_OVERLAP_OVER_RADIUS`] (0.1 r_p) it
//! describes elastic spheres. Beyond that a run goes on, but its contacts are outside the law's
//! range, and `summary.json` says so in `warnings` (`check` and `numbers` warn of the same range
//! before a run, from the predicted peak overlap). Past [`PASSED_THROUGH_OVER_RADIUS`] (r_p) a
//! particle's centre is inside its neighbour or below the wall: the drop has passed through
//! itself or through the wall, and whatever the run would report afterwards (a bounce, a restored
//! energy) is an artefact, so the run stops with an error and writes nothing.

use crate::error::Error;
use crate::readable;
use crate::sim::effects::Effect;
use crate::sim::scene::{ResolvedScene, Shape};
use std::f64::consts::PI;

pub use crate::physics::HERTZ_RANGE_OVERLAP_OVER_RADIUS;

/// The overlap (in radii) beyond which a particle has passed into its neighbour or the wall.
pub const PASSED_THROUGH_OVER_RADIUS: f64 = 1.0;

/// Whether an overlap (in radii) is beyond the range the Hertz law describes; `simulate`,
/// `check` and `numbers` all decide with this.
pub fn beyond_hertz_range(overlap_over_radius: f64) -> bool {
    overlap_over_radius > HERTZ_RANGE_OVERLAP_OVER_RADIUS
}

/// The height of the drop's shape (m): its diameter (a sphere or a disc), the round bottom,
/// cylinder and tip of a syringe drop, one particle's diameter. A drop given by its particle count
/// fills its shape at the packing fraction with particles of the mean radius, as the packing
/// sizes it (the packing's compaction can only make it lower).
pub fn drop_height_m(scene: &ResolvedScene) -> f64 {
    let d = &scene.drop;
    let r_p = scene.particle.radius_m;
    let two_d = scene.dimensions == 2;
    // The shape's measure at a diameter (area in 2D, volume in 3D), and its height.
    let shape = |diameter: f64| {
        let radius = 0.5 * diameter;
        match d.shape {
            Shape::Syringe => {
                let (cylinder, tip) =
                    (d.cylinder_height_m.unwrap_or(radius), d.tip_height_m.unwrap_or(radius));
                (PI * radius * radius * (2.0 / 3.0 * radius + cylinder + tip / 3.0), radius + cylinder + tip)
            }
            _ if two_d => (PI * radius * radius, diameter),
            _ => (PI / 6.0 * diameter.powi(3), diameter),
        }
    };
    match (d.shape, d.diameter_m, d.particle_count) {
        (Shape::Single, _, _) => 2.0 * r_p,
        (_, Some(diameter), _) => shape(diameter).1,
        (_, None, n) => {
            let particle = if two_d { PI * r_p * r_p } else { 4.0 / 3.0 * PI * r_p.powi(3) };
            let need = n.unwrap_or(1) as f64 * particle / d.packing_fraction;
            // The measure grows with the diameter: bisect for the one that holds `need`.
            let (mut lo, mut hi) = (0.0, 2.0 * r_p);
            while shape(hi).0 < need {
                hi *= 2.0;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if shape(mid).0 < need {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            shape(hi).1
        }
    }
}

/// The farthest a particle falls to the wall (m): from the lowest point of the drop's highest
/// particle, `drop.initial_gap_over_radius` r_p above the wall plus the drop's height less a
/// particle's diameter. The whole drop falls at U₀ until it touches; then its upper particles
/// go on falling onto the ones stopped below (in a dry 4.7 mm disc at 0.1 m/s the deepest
/// contact comes 2 t₀ after the impact, 33 % deeper than the Hertz peak overlap at twice U₀), so
/// the fall of the highest particle bounds the speed gravity adds.
pub fn fall_height_m(scene: &ResolvedScene) -> f64 {
    let r_p = scene.particle.radius_m;
    scene.drop.initial_gap_over_radius * r_p + (drop_height_m(scene) - 2.0 * r_p).max(0.0)
}

/// The fastest a particle meets the wall falling (m/s): every particle starts at U₀ downwards
/// and the wall is at rest, so it is U₀ without gravity and √(U₀² + 2 g H) with it, H the
/// farthest fall ([`fall_height_m`]).
pub fn fastest_fall_speed_m_s(scene: &ResolvedScene) -> f64 {
    let u = scene.drop.impact_speed_m_s;
    if !scene.has(Effect::Gravity) {
        return u;
    }
    (u * u + 2.0 * scene.gravity_m_s2.max(0.0) * fall_height_m(scene)).sqrt()
}

/// The fastest closing speed of a contact the time step and the overlap checks resolve (m/s):
/// `numerics.closing_speed_over_impact_speed` times [`fastest_fall_speed_m_s`] (a particle
/// thrown back up meets one still coming down).
pub fn closing_speed_m_s(scene: &ResolvedScene) -> f64 {
    fastest_fall_speed_m_s(scene) * scene.numerics.closing_speed_over_impact_speed
}

/// An overlap in radii as a percentage of a radius, to three figures (`23.4 %`).
pub fn percent_of_radius(overlap_over_radius: f64) -> String {
    format!("{} %", readable::sig(100.0 * overlap_over_radius, 3))
}

/// The deepest contact a run met, and when.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DeepestContact {
    /// The overlap over the particle's radius.
    pub overlap_over_radius: f64,
    /// When (s).
    pub time_s: f64,
}

impl DeepestContact {
    /// Keep `overlap_over_radius` at `time_s` if it is deeper.
    pub fn meet(&mut self, overlap_over_radius: f64, time_s: f64) {
        if overlap_over_radius > self.overlap_over_radius {
            *self = DeepestContact { overlap_over_radius, time_s };
        }
    }

    /// The warning for a run whose deepest contact went beyond Hertz's range (None within it);
    /// `t0_s` is t₀, the time unit a person reads the run in.
    pub fn warning(&self, t0_s: f64) -> Option<String> {
        beyond_hertz_range(self.overlap_over_radius).then(|| {
            format!(
                "a contact overlapped {} of a radius (at t = {} t₀), beyond the {} up to which the Hertz \
                 law holds: the contacts are softer than the law at this speed, so forces and contact \
                 times there extrapolate it (a lower drop.impact_speed_m_s or a stiffer \
                 particle.youngs_modulus_pa keeps them in range)",
                percent_of_radius(self.overlap_over_radius),
                readable::sig(self.time_s / t0_s, 3),
                percent_of_radius(HERTZ_RANGE_OVERLAP_OVER_RADIUS)
            )
        })
    }
}

/// The error for a run in which a particle passed into its neighbour or through the wall (None
/// while every overlap is within a radius); `what` says which contact ("with the wall", "between
/// two particles").
pub fn passed_through_error(
    overlap_over_radius: f64,
    what: &str,
    time_s: f64,
    t0_s: f64,
    step: u64,
) -> Option<Error> {
    (overlap_over_radius > PASSED_THROUGH_OVER_RADIUS).then(|| {
        Error::Failed(format!(
            "at t = {} t₀ (step {step}) a contact {what} overlapped more than a whole radius ({} of \
             it): particles passed into each other or through the wall, so the run's outcome would \
             mean nothing; it was stopped and nothing was written (a lower drop.impact_speed_m_s, a \
             stiffer particle.youngs_modulus_pa or more numerics.steps_per_contact)",
            readable::sig(time_s / t0_s, 3),
            percent_of_radius(overlap_over_radius)
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_deepest_contact_warns_past_the_hertz_range_only() {
        let mut d = DeepestContact::default();
        d.meet(0.05, 1e-3);
        d.meet(0.02, 2e-3);
        assert_eq!(d, DeepestContact { overlap_over_radius: 0.05, time_s: 1e-3 });
        assert!(d.warning(1e-4).is_none());
        d.meet(0.234, 3e-3);
        let w = d.warning(1e-4).expect("beyond 0.1 r_p");
        assert!(w.contains("23.4 % of a radius (at t = 30.0 t₀)") && w.contains("beyond the 10.0 %"), "{w}");
    }

    #[test]
    fn passing_a_radius_is_an_error_of_the_run() {
        assert!(passed_through_error(0.99, "with the wall", 1e-3, 1e-4, 10).is_none());
        let e = passed_through_error(2.95, "with the wall", 1e-3, 1e-4, 10).expect("past a radius");
        assert!(!e.is_bad_input());
        assert!(
            e.to_string().contains("with the wall overlapped more than a whole radius (295 % of it)"),
            "{e}"
        );
    }
}
