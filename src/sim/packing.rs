//! The initial drop: a random packing of the particles inside the drop's shape at a chosen
//! packing fraction, not compressed, every particle moving down at U₀.
//!
//! Method (reported as `packing.method`): radii are drawn from a normal law around r_p with the
//! particle type's spread, cut at ±2 spreads; their count fills the shape to φ; centres are placed
//! uniformly at random inside the shape; overlaps are then relaxed by Jacobi position corrections
//! (each overlapping pair pushed apart by half its overlap each, radii grown from 70 % to full
//! size over the first 150 sweeps) with every centre projected back inside the shape, until the
//! largest overlap is below `numerics.packing_overlap_tolerance_over_radius` · r_p (default
//! 1e-3). Seeded with ChaCha8.
//!
//! `drop.packing = "loose"` stops there: below close packing such a drop has gaps everywhere and
//! no contact network, so it cannot carry an impact elastically (measured on `bounce-2d` at
//! St = 0.03, β = 0: restored energy 1e-4 loose against 3.7e-3 jammed). The default,
//! `"jammed"`, then compacts it (`compact` below): the drop is pressed toward its centre and relaxed
//! back until its particles just touch, the paper's "random close packing ... not elastically
//! compressed". Measured: interior coordination within 1 % r_p of contact 5.7 in 3D (dry-3d,
//! isostatic 6; loose 5.0) and 3.8 in 2D (bounce-2d, isostatic 4; loose 3.2), 1,200 sweeps for
//! 2,873 particles (a 0.01 t₀ run of dry-3d: 4.7 s against 1.7 s loose, release build). The drop then fills its shape at the
//! packing fraction it jams at; `packing.diameter_m` and `packing.packing_fraction` report the
//! result.
//!
//! What a packing costs against the drop's size, and its statistics (φ, the interior contact
//! number, the radial profile): `cargo bench --bench packing`, in `docs/performance.md`.
//!
//! The shape bounds the particle *centres*: the liquid surface of a suspension drop wraps its
//! outer particles, which stick out by up to a radius. φ is then the particles' volume over the
//! shape's, as a count of beads in a drop of that size would give it, and the paper's φ = 0.59 is
//! reachable at the paper's drop sizes (with the surfaces inside the shape, the loose layer at the
//! hard boundary kept a 4.7 mm P2 sphere at φ = 0.59 from relaxing below 1.4e-3 r_p of overlap in
//! 20,000 sweeps).

use crate::error::{Error, Result};
use crate::sim::neighbours::Grid;
use crate::sim::particles::Particles;
use crate::sim::scene::{PackingKind, ResolvedScene, Shape};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

/// How the packing came out.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct PackingReport {
    /// Packing fraction reached: particle volume (area in 2D) over the shape's.
    pub packing_fraction: f64,
    /// Largest overlap left, in mean radii.
    pub max_overlap_over_radius: f64,
    /// Relaxation sweeps used.
    pub sweeps: usize,
    /// How it was made.
    pub method: String,
    /// The drop's size used (m): diameter of the sphere, disc or syringe.
    pub diameter_m: f64,
}

/// The drop's region, with its bottom at z = 0 and its axis on x = y = 0.
#[derive(Debug, Clone, Copy)]
enum Region {
    Ball { radius: f64, two_d: bool },
    Syringe { radius: f64, cylinder: f64, tip: f64 },
    Point,
}

impl Region {
    fn measure(&self) -> f64 {
        match *self {
            Region::Ball { radius, two_d: true } => PI * radius * radius,
            Region::Ball { radius, two_d: false } => 4.0 / 3.0 * PI * radius.powi(3),
            Region::Syringe { radius, cylinder, tip } => {
                PI * radius * radius * (2.0 / 3.0 * radius + cylinder + tip / 3.0)
            }
            Region::Point => 0.0,
        }
    }

    fn height(&self) -> f64 {
        match *self {
            Region::Ball { radius, .. } => 2.0 * radius,
            Region::Syringe { radius, cylinder, tip } => radius + cylinder + tip,
            Region::Point => 0.0,
        }
    }

    fn half_width(&self) -> f64 {
        match *self {
            Region::Ball { radius, .. } | Region::Syringe { radius, .. } => radius,
            Region::Point => 0.0,
        }
    }

    /// Move a centre into the region shrunk by r (the identity inside it); r = 0 bounds the
    /// centre by the region itself.
    fn project(&self, x: Vector3<f64>, r: f64) -> Vector3<f64> {
        match *self {
            Region::Point => x,
            Region::Ball { radius, .. } => {
                let c = Vector3::new(0.0, 0.0, radius);
                let d = x - c;
                let lim = (radius - r).max(0.0);
                if d.norm() > lim {
                    c + d * (lim / d.norm())
                } else {
                    x
                }
            }
            Region::Syringe { radius, cylinder, tip } => {
                // Round bottom (z < R), cylinder (R ≤ z ≤ R + H), cone tip above; radial
                // clamping at the clamped height keeps the centre at least r from every face.
                let slant = (tip * tip + radius * radius).sqrt() / tip;
                let z_top = radius + cylinder + tip * (1.0 - r * slant / radius);
                let z = x.z.clamp(r, z_top.max(r));
                let rho_max = if z < radius {
                    ((radius - r).powi(2) - (z - radius).powi(2)).max(0.0).sqrt()
                } else if z <= radius + cylinder {
                    radius - r
                } else {
                    (radius * (1.0 - (z - radius - cylinder) / tip) - r * slant).max(0.0)
                };
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let (px, py) =
                    if rho > rho_max { (x.x * rho_max / rho, x.y * rho_max / rho) } else { (x.x, x.y) };
                Vector3::new(px, py, z)
            }
        }
    }

    /// The point the compaction draws toward: on the axis at half the height.
    fn centre(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, 0.5 * self.height())
    }

    /// The smallest factor λ such that the region scaled by λ about its centre holds every point
    /// (bisection: containment is monotone in λ for these star-shaped regions).
    fn smallest_scale_holding(&self, points: &[Vector3<f64>]) -> f64 {
        if matches!(self, Region::Point) || points.is_empty() {
            return 1.0;
        }
        let c = self.centre();
        // Centres projected onto the boundary may sit a rounding error outside it.
        let slack = 1e-9 * self.height();
        let holds = |lambda: f64| {
            points.iter().all(|&x| {
                let y = c + (x - c) / lambda;
                (self.project(y, 0.0) - y).norm() <= slack
            })
        };
        let (mut lo, mut hi) = (1e-3, 1.0);
        while !holds(hi) {
            hi *= 1.25;
        }
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if holds(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    fn contains(&self, x: Vector3<f64>, r: f64) -> bool {
        (self.project(x, r) - x).norm_squared() == 0.0
    }
}

fn region_for(scene: &ResolvedScene, diameter: f64) -> Region {
    let radius = 0.5 * diameter;
    match scene.drop.shape {
        Shape::Sphere => Region::Ball { radius, two_d: false },
        Shape::Disc => Region::Ball { radius, two_d: true },
        Shape::Syringe => Region::Syringe {
            radius,
            cylinder: scene.drop.cylinder_height_m.unwrap_or(radius),
            tip: scene.drop.tip_height_m.unwrap_or(radius),
        },
        Shape::Single => Region::Point,
    }
}

fn particle_measure(r: f64, two_d: bool) -> f64 {
    if two_d {
        PI * r * r
    } else {
        4.0 / 3.0 * PI * r.powi(3)
    }
}

/// The number of particles a scene's drop will hold, to within the radius draws.
pub fn expected_count(scene: &ResolvedScene) -> usize {
    expected_count_f64(scene) as usize
}

/// [`expected_count`] before rounding to an integer (it may exceed any integer type).
pub fn expected_count_f64(scene: &ResolvedScene) -> f64 {
    if scene.drop.shape == Shape::Single {
        return 1.0;
    }
    if let Some(n) = scene.drop.particle_count {
        return n as f64;
    }
    let two_d = scene.dimensions == 2;
    let region = region_for(scene, scene.drop.diameter_m.unwrap_or(0.0));
    (scene.drop.packing_fraction * region.measure() / particle_measure(scene.particle.radius_m, two_d))
        .round()
}

fn draw_radius(rng: &mut ChaCha8Rng, mean: f64, spread: f64) -> f64 {
    if spread <= 0.0 {
        return mean;
    }
    let normal = Normal::new(mean, spread).expect("spread checked > 0");
    loop {
        let r = normal.sample(rng);
        if (r - mean).abs() <= 2.0 * spread {
            return r;
        }
    }
}

/// Pack the scene's drop. Positions are final (bottom gap applied), velocities (0, 0, −U₀).
pub fn pack(scene: &ResolvedScene) -> Result<(Particles, PackingReport)> {
    let mut rng = ChaCha8Rng::seed_from_u64(scene.seed);
    let p = &scene.particle;
    let two_d = scene.dimensions == 2;
    let phi = scene.drop.packing_fraction;
    let density = p.density_kg_m3;

    // Radii and the region's size.
    let mut radii = Vec::new();
    let (region, diameter) = match (scene.drop.shape, scene.drop.diameter_m, scene.drop.particle_count) {
        (Shape::Single, _, _) => {
            radii.push(p.radius_m);
            (Region::Point, 2.0 * p.radius_m)
        }
        (_, Some(d), _) => {
            let region = region_for(scene, d);
            let target = phi * region.measure();
            let mut filled = 0.0;
            loop {
                let r = draw_radius(&mut rng, p.radius_m, p.radius_spread_m);
                let v = particle_measure(r, two_d);
                // Stop at the count whose filled measure is closest to the target.
                if filled + v > target && (filled + v - target) > (target - filled) {
                    break;
                }
                radii.push(r);
                filled += v;
            }
            (region, d)
        }
        (_, None, Some(n)) => {
            radii = (0..n).map(|_| draw_radius(&mut rng, p.radius_m, p.radius_spread_m)).collect();
            let need: f64 = radii.iter().map(|&r| particle_measure(r, two_d)).sum::<f64>() / phi;
            // Bisect the diameter whose region holds `need`.
            let (mut lo, mut hi) = (0.0, 1.0);
            while region_for(scene, hi).measure() < need {
                hi *= 2.0;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if region_for(scene, mid).measure() < need {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (region_for(scene, hi), hi)
        }
        (_, None, None) => return Err(Error::Failed("drop size unresolved".into())),
    };
    if radii.len() < 2 && scene.drop.shape != Shape::Single {
        return Err(Error::input(&scene.source, "drop.diameter_m", "the drop holds fewer than 2 particles"));
    }

    let n = radii.len();
    let mut pos: Vec<Vector3<f64>> = Vec::with_capacity(n);
    let (w, h) = (region.half_width(), region.height());
    for _ in &radii {
        if matches!(region, Region::Point) {
            pos.push(Vector3::zeros());
            continue;
        }
        let mut tries = 0;
        loop {
            let x = Vector3::new(
                rng.random_range(-w..w),
                if two_d { 0.0 } else { rng.random_range(-w..w) },
                rng.random_range(0.0..h),
            );
            tries += 1;
            if region.contains(x, 0.0) || tries > 1000 {
                pos.push(region.project(x, 0.0));
                break;
            }
        }
    }

    let r_mean = radii.iter().sum::<f64>() / n as f64;
    let tol = scene.numerics.packing_overlap_tolerance_over_radius * r_mean;
    let (mut sweeps, mut max_overlap) = relax(&mut pos, &radii, &region, two_d, tol);
    let jammed = scene.drop.packing == PackingKind::Jammed && !matches!(region, Region::Point);
    let mut shrink = 1.0;
    if jammed && max_overlap <= 0.05 * r_mean {
        let (more, left, factor) = compact(&mut pos, &radii, &region, two_d, tol, r_mean);
        sweeps += more;
        max_overlap = left;
        shrink = factor;
    }
    if max_overlap > 0.05 * r_mean {
        return Err(Error::input(
            &scene.source,
            "drop.packing_fraction",
            format!(
                "could not pack φ = {phi} without overlap (largest overlap {:.3} r_p after {sweeps} sweeps); \
                 choose a lower packing fraction",
                max_overlap / r_mean
            ),
        ));
    }

    // Order by cell so that neighbours sit close in memory, then place above the wall.
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let order = Grid::new(&pos, 2.0 * r_max, two_d).order();
    let pos: Vec<Vector3<f64>> = order.iter().map(|&i| pos[i as usize]).collect();
    let radii: Vec<f64> = order.iter().map(|&i| radii[i as usize]).collect();
    let bottom = pos.iter().zip(&radii).map(|(x, r)| x.z - r).fold(f64::INFINITY, f64::min);
    let lift = scene.drop.initial_gap_over_radius * p.radius_m - bottom;
    let mut particles = Particles::default();
    let v0 = Vector3::new(0.0, 0.0, -scene.drop.impact_speed_m_s);
    for (x, &r) in pos.iter().zip(&radii) {
        particles.push(x + Vector3::new(0.0, 0.0, lift), v0, r, crate::physics::sphere_mass_kg(r, density));
    }
    let filled: f64 = radii.iter().map(|&r| particle_measure(r, two_d)).sum();
    // A compacted drop is smaller than its shape: report the shape shrunk with it.
    let measure = region.measure() * shrink.powi(if two_d { 2 } else { 3 });
    let report = PackingReport {
        packing_fraction: if measure > 0.0 { filled / measure } else { 0.0 },
        max_overlap_over_radius: max_overlap / r_mean,
        sweeps,
        method: if matches!(region, Region::Point) {
            "single particle".into()
        } else if jammed {
            "random placement in the shape, Jacobi overlap relaxation with radius growth, then \
             compaction toward the shape's centre with a vanishing drift until jammed"
                .into()
        } else {
            "random placement in the shape, then Jacobi overlap relaxation with radius growth".into()
        },
        diameter_m: diameter * shrink,
    };
    Ok((particles, report))
}

/// Compact a relaxed packing until it jams: a drift toward the shape's centre, unconfined by the
/// shape, presses the drop together (the role sedimentation plays in the paper's syringe); it
/// over-compresses the middle, since the Jacobi sweeps pass the push on only slowly, and then,
/// as the drift decays to nothing, the overlaps relax outward and the drop expands until its
/// particles just touch: the jamming point approached from above, as in the decompression
/// protocols of soft-sphere jamming. The drift is 2 % of a radius per sweep for 300 sweeps,
/// then decays by 3 % a sweep; a last relaxation brings the overlaps below `tol`. The result is
/// a force-bearing network of touching, uncompressed particles (the paper's random close packing),
/// rattlers left free, in a drop somewhat smaller than its shape. Returns the sweeps used, the
/// largest overlap left, and the factor by which the drop is smaller than its shape.
fn compact(
    pos: &mut [Vector3<f64>],
    radii: &[f64],
    region: &Region,
    two_d: bool,
    tol: f64,
    r_mean: f64,
) -> (usize, f64, f64) {
    const STEADY_SWEEPS: usize = 150;
    const DECAY_SWEEPS: usize = 250;
    const DECAY_PER_SWEEP: f64 = 0.95;
    let centre = region.centre();
    let mut sweeper = Sweeper::default();
    let mut step = 0.02 * r_mean;
    for sweep in 0..STEADY_SWEEPS + DECAY_SWEEPS {
        if sweep >= STEADY_SWEEPS {
            step *= DECAY_PER_SWEEP;
        }
        for x in pos.iter_mut() {
            let d = centre - *x;
            let dist = d.norm();
            if dist > 0.0 {
                *x += d * (step.min(dist) / dist);
            }
        }
        separate_once(&mut sweeper, pos, radii, None, two_d, 1.0);
    }
    let (more, left) = relax_with(pos, radii, None, two_d, tol, 20_000, |_| 1.0);
    (STEADY_SWEEPS + DECAY_SWEEPS + more, left, region.smallest_scale_holding(pos))
}

/// Relax overlaps inside the region, the radii growing from 70 % to full size over the first
/// 150 sweeps; returns the sweeps used and the largest overlap left (m).
fn relax(pos: &mut [Vector3<f64>], radii: &[f64], region: &Region, two_d: bool, tol: f64) -> (usize, f64) {
    const GROW_SWEEPS: f64 = 150.0;
    relax_with(pos, radii, Some(region), two_d, tol, 20_000, |sweep| {
        (0.7 + 0.3 * sweep as f64 / GROW_SWEEPS).min(1.0)
    })
}

/// Jacobi sweeps with the radii scaled by `scale_at(sweep)` until, at full size, the largest
/// overlap is below `tol`, for at most `max_sweeps`. Returns the sweeps used and that overlap (m).
fn relax_with(
    pos: &mut [Vector3<f64>],
    radii: &[f64],
    region: Option<&Region>,
    two_d: bool,
    tol: f64,
    max_sweeps: usize,
    scale_at: impl Fn(usize) -> f64,
) -> (usize, f64) {
    if pos.len() < 2 {
        return (0, 0.0);
    }
    let mut worst = f64::INFINITY;
    let mut sweeper = Sweeper::default();
    for sweep in 0..max_sweeps {
        let scale = scale_at(sweep);
        worst = separate_once(&mut sweeper, pos, radii, region, two_d, scale);
        if scale >= 1.0 && worst < tol {
            return (sweep + 1, worst);
        }
    }
    (max_sweeps, worst)
}

/// What a sweep builds, kept for the next one: allocated afresh each sweep, the grid's cell table
/// (up to 64 entries a particle) was faulted in and freed thousands of times a packing.
#[derive(Default)]
struct Sweeper {
    grid: Grid,
    /// Centres and radii in the grid's cell order.
    packed: Vec<[f64; 4]>,
    /// Each particle's push and largest overlap, in the same order.
    moves: Vec<(Vector3<f64>, f64)>,
}

/// One Jacobi sweep: every overlapping pair (radii scaled by `scale`) pushed apart by half its
/// overlap each, centres kept inside the region if one is given. Returns the largest overlap seen (m).
fn separate_once(
    sweeper: &mut Sweeper,
    pos: &mut [Vector3<f64>],
    radii: &[f64],
    region: Option<&Region>,
    two_d: bool,
    scale: f64,
) -> f64 {
    let r_max = radii.iter().cloned().fold(0.0, f64::max);
    let Sweeper { grid, packed, moves } = sweeper;
    grid.rebuild(pos, 2.0 * r_max * scale, two_d);
    let grid = &*grid;
    // The candidates' centres and radii in cell order, read in sequence (gathered by index they
    // were scattered: the particles are in random order until the end of `pack`).
    let sorted = grid.sorted_indices();
    packed.clear();
    packed.extend(sorted.iter().map(|&j| {
        let x = pos[j as usize];
        [x.x, x.y, x.z, radii[j as usize]]
    }));
    let packed = &*packed;
    // Each particle's push is its own sum over its candidates in the grid's order, so the order
    // the particles are taken in does not change a bit of it: taken in cell order, neighbouring
    // particles read neighbouring cells (in index order, random in space, every candidate cell
    // was a cache miss). With the grid kept across sweeps: a 97,103-particle drop packs in 157 s
    // instead of 248 s (141 s with the branchless search below), 29,379 in 25.5–26.3 s instead
    // of 33.1–33.8 s, 2,873 on one thread in 1.69–1.73 s instead of 1.92–2.00 s (whole
    // `simulate` runs of 0.01 t₀), the same bits.
    //
    // The overlapping candidates are found first without a branch (which ones overlap is
    // unpredictable, and a mispredicted branch discarded the square roots and divisions in
    // flight), into a buffer per task, then pushed in the same order.
    (0..packed.len())
        .into_par_iter()
        .with_min_len(256)
        .map_init(Vec::new, |overlapping: &mut Vec<(u32, Vector3<f64>, f64, f64)>, s| {
            let [x, y, z, r] = packed[s];
            let xi = Vector3::new(x, y, z);
            let ri = r * scale;
            let mut found = 0;
            grid.for_each_near_sorted(xi, |c| {
                let [px, py, pz, rj] = packed[c];
                let d = xi - Vector3::new(px, py, pz);
                let dist2 = d.norm_squared();
                let lim = ri + rj * scale;
                if found == overlapping.len() {
                    overlapping.push((0, Vector3::zeros(), 0.0, 0.0));
                }
                overlapping[found] = (c as u32, d, dist2, lim);
                found += ((dist2 < lim * lim) & (c != s)) as usize;
            });
            let mut push = Vector3::zeros();
            let mut worst = 0.0_f64;
            for &(c, d, dist2, lim) in &overlapping[..found] {
                let dist = dist2.sqrt();
                let ov = lim - dist;
                worst = worst.max(ov);
                let dir = if dist > 0.0 {
                    d / dist
                } else {
                    // Coincident centres: separate along a direction fixed by the indices.
                    let (i, j) = (sorted[s] as f64, sorted[c as usize] as f64);
                    let a = (i * 0.618 + j * 0.382) * std::f64::consts::TAU;
                    Vector3::new(a.cos(), 0.0, a.sin())
                };
                push += dir * (0.5 * ov);
            }
            (push, worst)
        })
        .collect_into_vec(moves);
    let mut worst = 0.0_f64;
    for (&i, &(m, ov)) in sorted.iter().zip(moves.iter()) {
        let i = i as usize;
        worst = worst.max(ov);
        pos[i] += m;
        if let Some(region) = region {
            pos[i] = region.project(pos[i], 0.0);
        }
        if two_d {
            pos[i].y = 0.0;
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sweep as first written, obviously right and slow: each particle in index order, its
    /// candidates from a fresh grid, every overlap pushed by half.
    fn separate_once_reference(pos: &mut [Vector3<f64>], radii: &[f64], region: &Region, scale: f64) -> f64 {
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        let grid = Grid::new(pos, 2.0 * r_max * scale, false);
        let sorted = grid.sorted_indices();
        let snapshot = pos.to_vec();
        let mut worst = 0.0_f64;
        for i in 0..pos.len() {
            let (xi, ri) = (snapshot[i], radii[i] * scale);
            let mut push = Vector3::zeros();
            grid.for_each_near_sorted(xi, |s| {
                let j = sorted[s] as usize;
                if j == i {
                    return;
                }
                let d = xi - snapshot[j];
                let lim = ri + radii[j] * scale;
                if d.norm_squared() < lim * lim {
                    let dist = d.norm_squared().sqrt();
                    worst = worst.max(lim - dist);
                    push += d / dist * (0.5 * (lim - dist));
                }
            });
            pos[i] = region.project(snapshot[i] + push, 0.0);
        }
        worst
    }

    #[test]
    fn sweeps_in_cell_order_give_the_reference_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let region = Region::Ball { radius: 1e-3, two_d: false };
        let n = 2_000;
        let radii: Vec<f64> = (0..n).map(|_| draw_radius(&mut rng, 3e-5, 3e-6)).collect();
        let mut pos: Vec<Vector3<f64>> = (0..n)
            .map(|_| region.project(Vector3::from_fn(|_, _| rng.random_range(-1e-3..1e-3)), 0.0))
            .collect();
        let start = pos.clone();
        let mut reference = pos.clone();
        let mut sweeper = Sweeper::default();
        for sweep in 0..30 {
            let worst = separate_once(&mut sweeper, &mut pos, &radii, Some(&region), false, 0.9);
            let worst_reference = separate_once_reference(&mut reference, &radii, &region, 0.9);
            assert_eq!(worst.to_bits(), worst_reference.to_bits(), "sweep {sweep}");
            assert!(pos == reference, "sweep {sweep}: positions differ");
            assert!(worst > 0.0, "sweep {sweep} found no overlap to compare");
        }
        let moved = pos.iter().zip(&start).filter(|(a, b)| a != b).count();
        assert!(moved > n / 10, "only {moved} of {n} particles moved");
    }
}
