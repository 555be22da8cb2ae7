//! Jamming the drop inside its shape from above: the radii, scaled by g, grow past the point
//! where the particles jam (over-compressing them inside the shape), then shrink back, each
//! sweep in proportion to the mean overlap left, while Jacobi sweeps relax the overlaps with the
//! centres held inside the shape, until the largest overlap is below the tolerance: the
//! jamming point approached from above, as in the decompression protocols of soft-sphere
//! jamming. A loose drop only grows to full size and relaxes there.
//!
//! Why growth in a fixed shape: growing every radius by the same factor compresses every part of
//! the drop alike, and the shape's boundary takes the pressure, so relaxing needs only local
//! rearrangements, and the sweeps do not depend on the drop's size. A drift toward the centre,
//! relaxed by the same sweeps, compresses the middle more the bigger the drop and must push the
//! excess back out through the whole drop, which Jacobi sweeps do diffusively: 1,206 sweeps at
//! 2,873 particles, 5,361 at 97,103, and the middle of the bigger drops over-compressed
//! (interior contact number 5.69 at 2,873 particles, 6.18 at 97,103).

use super::pair_sweeps::PairSweeps;
use super::Region;
use nalgebra::Vector3;

/// The radius scale the growth starts from (random centres overlap less with smaller particles).
const START_SCALE: f64 = 0.7;
/// Sweeps over which the radii grow from the start to `OVER_SCALE` times full size.
const GROWTH_SWEEPS: usize = 200;
/// The packing fraction the radii grow to, past any random close packing (about 0.64 for
/// spheres, 0.84 for discs), so the drop is jammed and pressed before it is let out; and at
/// least this growth past full size.
const OVER_PACKING_FRACTION_3D: f64 = 0.70;
const OVER_PACKING_FRACTION_2D: f64 = 0.90;
const OVER_SCALE: f64 = 1.06;
/// The decompression's gain: each sweep the radii shrink by this share of the mean overlap
/// (over the mean diameter).
const SHRINK_GAIN: f64 = 0.005;
/// The most sweeps a packing may take.
const MAX_SWEEPS: usize = 20_000;

/// How a packing ended.
pub(super) struct Grown {
    /// The radius scale reached.
    pub scale: f64,
    /// Sweeps used.
    pub sweeps: usize,
    /// The largest overlap left (m), at `scale`.
    pub max_overlap_m: f64,
}

/// Grow the radii from `START_SCALE` inside the region (filled to `packing_fraction` at full size), to
/// full size and no further when `loose`, past jamming and back to it otherwise. `tol` is the largest overlap left, in m at full size.
pub(super) fn grow(
    pos: &mut [Vector3<f64>],
    radii: &[f64],
    region: &Region,
    two_d: bool,
    tol: f64,
    packing_fraction: f64,
    loose: bool,
) -> Grown {
    let r_mean = radii.iter().sum::<f64>() / radii.len() as f64;
    let mut sweeps = PairSweeps::default();
    let (over, dims) = if two_d { (OVER_PACKING_FRACTION_2D, 2.0) } else { (OVER_PACKING_FRACTION_3D, 3.0) };
    let top = if loose { 1.0 } else { OVER_SCALE.max((over / packing_fraction).powf(1.0 / dims)) };
    let start = START_SCALE;
    let mut scale = start;
    let mut used = 0;
    for k in 0..GROWTH_SWEEPS {
        scale = start + (top - start) * (k + 1) as f64 / GROWTH_SWEEPS as f64;
        sweeps.sweep(pos, radii, r_mean, scale, Some(region), two_d);
        used += 1;
    }
    while used < MAX_SWEEPS {
        let (worst, mean) = sweeps.sweep(pos, radii, r_mean, scale, Some(region), two_d);
        used += 1;
        if worst < tol * scale {
            return Grown { scale, sweeps: used, max_overlap_m: worst };
        }
        if !loose {
            scale *= 1.0 - SHRINK_GAIN * mean / (2.0 * r_mean * scale);
        }
    }
    let (worst, _) = sweeps.sweep(pos, radii, r_mean, scale, Some(region), two_d);
    Grown { scale, sweeps: used, max_overlap_m: worst }
}
