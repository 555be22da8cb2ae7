//! The dry limit: frictionless inelastic collisions with a constant coefficient of restitution
//! (the paper: 0.95).
//!
//! Law: a Hertzian (Kuwabara–Kono / Tsuji) dashpot added to the Hertz spring,
//! F = K δ^{3/2} + γ √(m* K) δ^{1/4} δ̇, with the total normal force clamped at ≥ 0 (no
//! attraction while unloading). Scaling δ = δ₀ x, t = (δ₀/v) τ with δ₀ = (m* v²/K)^{2/5} turns it
//! into x'' = −max(0, x^{3/2} + γ x^{1/4} x'), so the restitution depends on γ alone: it is the same
//! for every speed, radius and pair, which is what a *constant* restitution asks for. (A linear
//! dashpot on a Hertz spring would make it speed-dependent.) γ(e) is found here by solving that
//! dimensionless equation (RK4, fine steps) and bisecting on γ.

/// Restitution of the dimensionless collision with damping `gamma`.
pub fn restitution_of(gamma: f64) -> f64 {
    rebound_speed(
        |x, v| {
            let x = x.max(0.0);
            -(x * x.sqrt() + gamma * x.sqrt().sqrt() * v).max(0.0)
        },
        2e-4,
    )
}

/// The rebound speed of a dimensionless collision x'' = `accel`(x, x') from x(0) = 0,
/// x'(0) = 1, by RK4 at step `h`, for any force that pushes only while x > 0: the contact ends
/// when x returns to 0, or when the force has vanished while x decreases (after a clamp the
/// particle coasts at constant speed, so its final speed is the speed there); 0 if it has not
/// ended by t = 100.
pub fn rebound_speed(accel: impl Fn(f64, f64) -> f64, h: f64) -> f64 {
    let (mut x, mut v) = (0.0_f64, 1.0_f64);
    let mut t = 0.0;
    loop {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        t += h;
        if xn <= 0.0 && t > h {
            return -vn;
        }
        if vn < 0.0 && accel(xn, vn) == 0.0 {
            return -vn; // clamped: free flight from here on
        }
        x = xn;
        v = vn;
        if t > 100.0 {
            return 0.0;
        }
    }
}

/// The damping coefficient γ that gives restitution `e` ∈ (0, 1]; 0 for e = 1.
pub fn damping_for(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    damping_giving(e, restitution_of)
}

/// The damping at which `restitution`, falling from 1 at no damping, reaches `e` < 1: bisection
/// to 1e-9 from a bracket doubled until it holds `e`.
pub fn damping_giving(e: f64, restitution: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while restitution(hi) > e {
        hi *= 2.0;
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The dashpot's force coefficient at overlap δ for a contact of stiffness K and reduced mass m*:
/// η = γ √(m* K) δ^{1/4}, so the damping force is η δ̇.
#[inline]
pub fn dashpot(gamma: f64, reduced_mass_kg: f64, stiffness: f64, overlap_m: f64) -> f64 {
    dashpot_at(dashpot_prefactor(gamma, reduced_mass_kg, stiffness), overlap_m)
}

/// The part of [`dashpot`] fixed for a pair, γ √(m* K) (the simulator keeps it per pair).
#[inline]
pub fn dashpot_prefactor(gamma: f64, reduced_mass_kg: f64, stiffness: f64) -> f64 {
    gamma * (reduced_mass_kg * stiffness).sqrt()
}

/// [`dashpot`] from its prefactor: η = prefactor · δ^{1/4}.
#[inline]
pub fn dashpot_at(prefactor: f64, overlap_m: f64) -> f64 {
    prefactor * overlap_m.sqrt().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_damping_is_elastic() {
        assert!((restitution_of(0.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn damping_found_for_095_gives_095() {
        let g = damping_for(0.95);
        assert!(g > 0.0 && g < 1.0, "{g}");
        assert!((restitution_of(g) - 0.95).abs() < 1e-6);
        assert!(restitution_of(2.0 * g) < 0.95);
    }
}
