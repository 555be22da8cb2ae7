//! Gravity: a uniform acceleration g along −z. It matters for the rebound height in the
//! experiments, hardly during the impact itself.

use crate::sim::effects::hertz;

/// The force on a particle of mass `mass_kg` (z component; x and y are zero).
#[inline]
pub fn force_z(mass_kg: f64, g_m_s2: f64) -> f64 {
    -mass_kg * g_m_s2
}

/// The wall's normal force on a particle plus its weight with gravity `g` on (z), and the wall
/// dashpot's share ([`hertz::wall_contact`]'s arguments, and the particle's mass).
#[inline(always)]
pub(crate) fn wall_and_weight(
    k: f64,
    eta: Option<f64>,
    radius: f64,
    z: f64,
    vz: f64,
    mass: f64,
    g: Option<f64>,
) -> (f64, f64) {
    let (mut fz, fdz) = hertz::wall_contact(k, eta, radius, z, vz);
    if let Some(g) = g {
        fz += force_z(mass, g);
    }
    (fz, fdz)
}
