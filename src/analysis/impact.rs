//! Impact: the frame and time of first contact, and the impact speed U from a least-squares fit
//! of free fall with gravity to the centre of mass before it.
//!
//! At 6200 frames/s and 20 µm/px one pixel per frame is 0.124 m/s, so a two-frame difference of
//! centroids is not good enough. The fit is y(t) = a + v t + ½ g t² with g fixed (known, in
//! px/s²) and a, v free: a straight-line fit of y − ½ g t² against t, so its uncertainty is the
//! textbook one, σ_v² = s² / Σ(t − t̄)² with s² the residual variance over n − 2.

use serde::Serialize;

/// A free-fall fit y(t) = a + v t + ½ g t² with g fixed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreeFallFit {
    /// Position at t = 0 (px).
    pub a_px: f64,
    /// Velocity at t = 0 (px/s, y down).
    pub v_px_s: f64,
    /// Gravity used (px/s², y down).
    pub g_px_s2: f64,
    /// Standard error of `v_px_s` (px/s).
    pub v_err_px_s: f64,
    /// RMS residual (px).
    pub rms_px: f64,
    /// Number of points.
    pub n: usize,
}

impl FreeFallFit {
    /// Position at `t` (px).
    pub fn y_px(&self, t: f64) -> f64 {
        self.a_px + self.v_px_s * t + 0.5 * self.g_px_s2 * t * t
    }

    /// Velocity at `t` (px/s).
    pub fn v_at_px_s(&self, t: f64) -> f64 {
        self.v_px_s + self.g_px_s2 * t
    }
}

/// Fit free fall to points (t, y) with gravity `g_px_s2` (px/s², positive down). Needs at least
/// three points with distinct times.
pub fn fit_free_fall(t: &[f64], y: &[f64], g_px_s2: f64) -> Option<FreeFallFit> {
    let n = t.len();
    if n < 3 || y.len() != n {
        return None;
    }
    let z: Vec<f64> = t.iter().zip(y).map(|(&t, &y)| y - 0.5 * g_px_s2 * t * t).collect();
    let tm = t.iter().sum::<f64>() / n as f64;
    let zm = z.iter().sum::<f64>() / n as f64;
    let sxx: f64 = t.iter().map(|&t| (t - tm).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxz: f64 = t.iter().zip(&z).map(|(&t, &z)| (t - tm) * (z - zm)).sum();
    let v = sxz / sxx;
    let a = zm - v * tm;
    let rss: f64 = t.iter().zip(&z).map(|(&t, &z)| (z - a - v * t).powi(2)).sum();
    let s2 = rss / (n - 2) as f64;
    Some(FreeFallFit {
        a_px: a,
        v_px_s: v,
        g_px_s2,
        v_err_px_s: (s2 / sxx).sqrt(),
        rms_px: (rss / n as f64).sqrt(),
        n,
    })
}

/// The acceleration (px/s², down positive) of a least-squares parabola y = a + v t + ½ A t²
/// through (t, y), with its standard error: the check that the scale and frame rate agree with
/// gravity. Needs at least five points with distinct times.
pub fn fitted_acceleration(t: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    if t.len() < 5 {
        return None;
    }
    let p = fit_parabola(t, y)?;
    Some((p.coefficients[2], p.covariance[(2, 2)].max(0.0).sqrt()))
}

/// A least-squares y = c₀ + c₁ t + ½ c₂ t², every coefficient free.
pub struct Parabola {
    /// (c₀, c₁, c₂).
    pub coefficients: nalgebra::Vector3<f64>,
    /// Their covariance, scaled by the residual variance rss/(n − 3).
    pub covariance: nalgebra::Matrix3<f64>,
    /// The residual sum of squares.
    pub rss: f64,
}

/// [`Parabola`] through (t, y), by the normal equations; needs at least four points with
/// distinct times.
pub fn fit_parabola(t: &[f64], y: &[f64]) -> Option<Parabola> {
    let n = t.len();
    if n < 4 || y.len() != n {
        return None;
    }
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for (&t, &y) in t.iter().zip(y) {
        let v = nalgebra::Vector3::new(1.0, t, 0.5 * t * t);
        m += v * v.transpose();
        r += v * y;
    }
    let inv = m.try_inverse()?;
    let c = inv * r;
    let rss: f64 = t.iter().zip(y).map(|(&t, &y)| (y - c[0] - c[1] * t - 0.5 * c[2] * t * t).powi(2)).sum();
    Some(Parabola { coefficients: c, covariance: inv * (rss / (n - 3) as f64), rss })
}

/// Where the fitted fall meets the plate: the time in `[t_lo, t_hi]` at which the drop's lowest
/// point, `bottom_offset_px` below its centre of mass, reaches `plate_y_px`; the interval's end
/// nearest to it when the root lies outside.
pub fn contact_time(fit: &FreeFallFit, bottom_offset_px: f64, plate_y_px: f64, t_lo: f64, t_hi: f64) -> f64 {
    let target = plate_y_px - bottom_offset_px;
    // Bisection: y is increasing over a fall.
    let f = |t: f64| fit.y_px(t) - target;
    let (mut lo, mut hi) = (t_lo, t_hi);
    if f(lo) >= 0.0 {
        return lo;
    }
    if f(hi) <= 0.0 {
        return hi;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_a_noiseless_fall_and_its_error_scales_with_noise() {
        let g = 9.81 / 20e-6;
        let t: Vec<f64> = (0..12).map(|i| i as f64 / 6200.0).collect();
        let y: Vec<f64> = t.iter().map(|&t| 10.0 + 50_000.0 * t + 0.5 * g * t * t).collect();
        let f = fit_free_fall(&t, &y, g).unwrap();
        assert!((f.v_px_s - 50_000.0).abs() < 1e-6 && (f.a_px - 10.0).abs() < 1e-9);
        assert!(f.v_err_px_s < 1e-6);
        // Alternating ±0.1 px noise: the error estimate is of the size a textbook fit gives.
        let yn: Vec<f64> =
            y.iter().enumerate().map(|(i, &y)| y + if i % 2 == 0 { 0.1 } else { -0.1 }).collect();
        let f = fit_free_fall(&t, &yn, g).unwrap();
        let sxx: f64 = t.iter().map(|&x| (x - t.iter().sum::<f64>() / 12.0).powi(2)).sum();
        let expected = (0.01 * 12.0 / 10.0 / sxx).sqrt();
        assert!((f.v_err_px_s / expected - 1.0).abs() < 0.05, "{} vs {expected}", f.v_err_px_s);
        assert!(fit_free_fall(&t[..2], &y[..2], g).is_none());
    }

    #[test]
    fn contact_time_solves_for_the_plate() {
        let fit = FreeFallFit { a_px: 0.0, v_px_s: 100.0, g_px_s2: 0.0, v_err_px_s: 0.0, rms_px: 0.0, n: 3 };
        let t = contact_time(&fit, 5.0, 55.0, 0.0, 1.0);
        assert!((t - 0.5).abs() < 1e-12);
        assert_eq!(contact_time(&fit, 5.0, 55.0, 0.6, 1.0), 0.6);
    }
}
