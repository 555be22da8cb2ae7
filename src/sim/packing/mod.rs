//! The initial drop: a random packing of the particles inside the drop's shape at a chosen
//! packing fraction, not compressed, every particle moving down at U₀.
//!
//! Method (reported as `packing.method`): radii are drawn from a normal law around r_p with the
//! particle type's spread, cut at ±2 spreads; their count fills the shape to φ; centres are placed
//! uniformly at random inside the shape; the radii, scaled from 70 % of full size, then grow over
//! 200 Jacobi overlap sweeps (each overlapping pair pushed apart by half its overlap each, with
//! momentum; `pair_sweeps`), every centre held inside the shape. Seeded with ChaCha8.
//!
//! `drop.packing = "loose"` grows the radii to full size and relaxes there until the largest
//! overlap is below `numerics.packing_overlap_tolerance_over_radius` · r_p (default 1e-3): below
//! close packing such a drop has gaps everywhere and no contact network, so it cannot carry an
//! impact elastically (measured on `bounce-2d` at St = 0.03, β = 0: restored energy 1e-4 loose
//! against 3.7e-3 jammed). The default, `"jammed"`, grows them past jamming and lets them shrink
//! back to it (`growth`): the paper's "random close packing ... not elastically compressed",
//! every part of the drop compressed alike, so the sweeps needed do not depend on the drop's
//! size. The drop then fills its shape shrunk by the growth; `packing.diameter_m` and
//! `packing.packing_fraction` report the result. What a packing costs against its size, and its
//! statistics (φ, the interior contact number, the radial profile): `cargo bench --bench
//! packing`, in `docs/performance.md`.
//!
//! The shape bounds the particle *centres*: the liquid surface of a suspension drop wraps its
//! outer particles, which stick out by up to a radius. φ is then the particles' volume over the
//! shape's, as a count of beads in a drop of that size would give it, and the paper's φ = 0.59 is
//! reachable at the paper's drop sizes (with the surfaces inside the shape, the loose layer at the
//! hard boundary kept a 4.7 mm P2 sphere at φ = 0.59 from relaxing below 1.4e-3 r_p of overlap in
//! 20,000 sweeps).

mod growth;
mod pair_sweeps;

use crate::error::{Error, Result};
use crate::sim::neighbours::Grid;
use crate::sim::particles::Particles;
use crate::sim::scene::{PackingKind, ResolvedScene, Shape};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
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

    /// The point the drop shrinks toward as its particles grow: on the axis at half the height.
    fn centre(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, 0.5 * self.height())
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

pub(crate) fn draw_radius(rng: &mut ChaCha8Rng, mean: f64, spread: f64) -> f64 {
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

    // Cell order from the start: the sweeps then read neighbours close in memory.
    let order = Grid::new(&pos, 2.0 * p.radius_m, two_d).order();
    let mut pos: Vec<Vector3<f64>> = order.iter().map(|&i| pos[i as usize]).collect();
    let radii: Vec<f64> = order.iter().map(|&i| radii[i as usize]).collect();

    let r_mean = radii.iter().sum::<f64>() / n as f64;
    let tol = scene.numerics.packing_overlap_tolerance_over_radius * r_mean;
    let jammed = scene.drop.packing == PackingKind::Jammed && !matches!(region, Region::Point);
    let (sweeps, max_overlap, shrink) = if matches!(region, Region::Point) {
        (0, 0.0, 1.0)
    } else {
        let grown = growth::grow(&mut pos, &radii, &region, two_d, tol, phi, !jammed);
        let dims = if two_d { 2 } else { 3 };
        if grown.scale < 1.0 || grown.max_overlap_m > 0.05 * r_mean {
            let why = if grown.scale < 1.0 {
                format!("the particles jam at φ = {:.3} in this shape", phi * grown.scale.powi(dims))
            } else {
                format!("largest overlap {:.3} r_p", grown.max_overlap_m / r_mean)
            };
            return Err(Error::input(
                &scene.source,
                "drop.packing_fraction",
                format!(
                    "could not pack φ = {phi} without overlap ({why}, after {} sweeps); choose a \
                     lower packing fraction",
                    grown.sweeps
                ),
            ));
        }
        // Grown radii in the shape are full-size radii in the shape shrunk by the growth.
        let centre = region.centre();
        for x in pos.iter_mut() {
            *x = centre + (*x - centre) / grown.scale;
        }
        (grown.sweeps, grown.max_overlap_m / grown.scale, 1.0 / grown.scale)
    };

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
            "random placement in the shape, then the radii grown in steps, each relaxed by Jacobi \
             overlap sweeps with the centres in the shape, until the particles jam"
                .into()
        } else {
            "random placement in the shape, then the radii grown in steps, each relaxed by Jacobi \
             overlap sweeps with the centres in the shape, to full size"
                .into()
        },
        diameter_m: diameter * shrink,
    };
    Ok((particles, report))
}
