//! Bounce: h(t), the rise of the centre of mass after impact, its maximum, E_p/E_k, and whether
//! the drop bounced.
//!
//! The rise is measured from the centre of mass's height at the moment of contact (from the
//! free-fall fit: the drop's centre of mass when its lowest point meets the plate), so that
//! E_p = m g h_max is the potential energy regained. Two senses of "bounced", as in the paper:
//! **detached** when the drop left the plate completely in some frame after impact (a gap of at
//! least one pixel row), and **bounced** in the less strict sense when its centre of mass rose
//! after impact by at least `min_rise_px` above its height at contact (the paper: "any upward
//! motion after the impact", measured as the h of E_p = m g h), or it detached. So `bounced`
//! implies a positive `max_rise_m` and E_p/E_k, and `rising_at_end` is only ever true of a
//! bounce. A recoil that stays below the contact height is `upward_rise_m`, not a bounce.
//! `bounced` is unknown (`None`) when the film ends before the outcome shows (the caller
//! decides that: it knows the drop's size and speed).

use serde::Serialize;

/// The bounce measured from the frames after impact.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bounce {
    /// Largest rise of the centre of mass above its height at contact (m), 0 when it never
    /// rose above it.
    pub max_rise_m: f64,
    /// Time of the largest rise (s).
    pub max_rise_time_s: Option<f64>,
    /// Largest upward excursion of the centre of mass above its lowest point so far (m).
    pub upward_rise_m: f64,
    /// E_p/E_k = g h_max / (U²/2).
    pub ep_over_ek: f64,
    /// The drop detached or its centre of mass rose at least the minimum rise above its height
    /// at contact; unknown when the film ends before the outcome shows.
    pub bounced: Option<bool>,
    /// The drop left the plate completely in some frame after impact.
    pub detached: bool,
    /// The centre of mass was highest in the last frame, or the drop was in flight on an arc
    /// whose apex comes after the last frame: the film ended before the apex, so `max_rise_m`
    /// and `ep_over_ek` are lower bounds.
    pub rising_at_end: bool,
}

/// A film shorter than this many frames after contact cannot show that a drop did not bounce.
pub const DECIDE_FRAMES: usize = 10;
/// Nor one shorter than this many inertial times D/U of the drop after contact (a drop's
/// spreading and recoil take a few of them).
pub const DECIDE_INERTIAL_TIMES: f64 = 3.0;
/// Above this E_p/E_k the drop would have gained energy in the impact beyond any measurement
/// error: the film runs backwards or its scale or rate is wrong.
pub const MAX_PLAUSIBLE_EP_OVER_EK: f64 = 1.25;

/// Measure the bounce from the frames after impact: times `t_s`, rise above the contact height
/// `rise_m` (trusted centres of mass only), whether the drop touched the plate in each, the
/// impact speed and gravity, and the smallest upward motion that counts (m).
pub fn measure(
    t_s: &[f64],
    rise_m: &[f64],
    touching: &[bool],
    impact_speed_m_s: f64,
    gravity_m_s2: f64,
    min_rise_m: f64,
) -> Bounce {
    let detached = touching.iter().any(|&t| !t);
    let mut upward: f64 = 0.0;
    let mut lowest = f64::INFINITY;
    for &r in rise_m {
        lowest = lowest.min(r);
        upward = upward.max(r - lowest);
    }
    let last_is_highest = rise_m
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .is_some_and(|(k, _)| k + 1 == rise_m.len());
    let (max_rise_m, max_rise_time_s) = match refined_maximum(t_s, rise_m) {
        Some((t, h)) if h > 0.0 => (h, Some(t)),
        _ => (0.0, None),
    };
    // Still in flight at the end, on a ballistic arc whose apex lies after the last frame: the
    // apex is not filmed (a fit of the whole flight, so the centroid's wobble does not decide).
    let n = rise_m.len();
    let flight_start = touching.iter().rposition(|&t| t).map_or(0, |k| k + 1);
    let rising_in_flight = n >= 3 && !touching[n - 1] && n - flight_start >= 3 && {
        // Times from the last frame: the fitted velocity and its error are the last frame's.
        let t: Vec<f64> = t_s[flight_start..].iter().map(|&t| t - t_s[n - 1]).collect();
        super::impact::fit_free_fall(&t, &rise_m[flight_start..], -gravity_m_s2)
            .is_some_and(|f| f.v_px_s > 2.0 * f.v_err_px_s)
    };
    let last_is_highest = last_is_highest || rising_in_flight;
    let bounced = detached || max_rise_m >= min_rise_m;
    Bounce {
        max_rise_m,
        max_rise_time_s,
        upward_rise_m: upward,
        ep_over_ek: crate::physics::restored_energy_ratio(max_rise_m, impact_speed_m_s, gravity_m_s2),
        bounced: Some(bounced),
        detached,
        rising_at_end: bounced && last_is_highest,
    }
}

/// The maximum of a sampled curve, refined by a least-squares parabola through the points
/// within five samples of the largest one (which averages the centroid noise at the apex);
/// the sampled maximum when the parabola does not open downward or its vertex falls outside.
pub fn refined_maximum(t: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let k = (0..y.len()).max_by(|&a, &b| y[a].total_cmp(&y[b]))?;
    let (lo, hi) = (k.saturating_sub(5), (k + 6).min(y.len()));
    if hi - lo >= 5 && k > 0 && k + 1 < y.len() {
        let t0 = t[k];
        let pts: Vec<(f64, f64)> = (lo..hi).map(|i| (t[i] - t0, y[i])).collect();
        if let Some((a, b, c)) = fit_parabola(&pts) {
            if a < 0.0 {
                let tv = -b / (2.0 * a);
                if tv >= pts[0].0 && tv <= pts[pts.len() - 1].0 {
                    return Some((t0 + tv, c - b * b / (4.0 * a)));
                }
            }
        }
    }
    Some((t[k], y[k]))
}

/// Least-squares y = a t² + b t + c.
fn fit_parabola(pts: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for &(t, y) in pts {
        let v = nalgebra::Vector3::new(t * t, t, 1.0);
        m += v * v.transpose();
        r += v * y;
    }
    let s = m.lu().solve(&r)?;
    Some((s[0], s[1], s[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_apex_between_samples() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|&t| 2.0 - (t - 0.2037f64).powi(2)).collect();
        let (tm, ym) = refined_maximum(&t, &y).unwrap();
        assert!((tm - 0.2037).abs() < 1e-9 && (ym - 2.0).abs() < 1e-12);
    }

    #[test]
    fn sinking_drop_does_not_bounce_and_a_rising_one_does() {
        let t: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let sink: Vec<f64> = t.iter().map(|&t| -1e-5 * t).collect();
        let b = measure(&t, &sink, &[true; 20], 1.0, 9.81, 20e-6);
        assert!(b.bounced == Some(false) && !b.detached && b.max_rise_m == 0.0 && b.ep_over_ek == 0.0);
        let rise: Vec<f64> = t.iter().map(|&t| 1e-4 * t - 5e-6 * t * t).collect();
        let b = measure(&t, &rise, &[false; 20], 1.0, 9.81, 20e-6);
        assert!(b.bounced == Some(true) && b.detached && !b.rising_at_end);
        // Cut before the apex (t = 10): still rising at the end, so the rise is a lower bound.
        let cut = measure(&t[..8], &rise[..8], &[false; 8], 1.0, 9.81, 20e-6);
        assert!(cut.bounced == Some(true) && cut.rising_at_end && cut.max_rise_m < b.max_rise_m);
        assert!((b.max_rise_m - 5e-4).abs() < 1e-12);
        assert!((b.ep_over_ek - 9.81 * 5e-4 / 0.5).abs() < 1e-12);
        // Squashed, then recoiling below its contact height: upward motion but no bounce, and
        // no flag that says otherwise.
        let recoil: Vec<f64> = t.iter().map(|&t| -1e-4 * (t - 10.0).abs().min(6.0) - 4e-4).collect();
        let b = measure(&t, &recoil, &[true; 20], 1.0, 9.81, 20e-6);
        assert!(b.upward_rise_m > 20e-6, "{b:?}");
        assert!(b.bounced == Some(false) && !b.rising_at_end && b.max_rise_m == 0.0 && b.ep_over_ek == 0.0);
    }
}
