//! Jacobi overlap sweeps over a kept list of candidate pairs: every overlapping pair pushed apart
//! by half its overlap each, all pushes from the same positions, centres then kept inside the
//! region. The list holds the pairs closer than their grown contact distance plus a skin and is
//! rebuilt only when the particles have moved (or the radii grown) by more than the skin allows:
//! a packing's particles move a small fraction of a radius per sweep, so one grid build serves
//! tens of sweeps, and a sweep walks about 7 pairs a particle instead of searching 27 cells.

use super::Region;
use crate::sim::neighbours::Grid;
use nalgebra::Vector3;

/// The kept pair list and the sweep's scratch.
#[derive(Default)]
pub(super) struct PairSweeps {
    /// Candidate pairs (i, j), i before j in the grid's cell order.
    pairs: Vec<(u32, u32)>,
    /// Positions when the list was built.
    anchor: Vec<Vector3<f64>>,
    /// The radius scale the list was built for.
    built_scale: f64,
    /// The pushes of the sweep in progress.
    push: Vec<Vector3<f64>>,
    /// Each particle's last displacement, carried into the next sweep (heavy-ball momentum).
    velocity: Vec<Vector3<f64>>,
    /// The previous sweep's largest overlap: when a sweep's is larger, the momentum restarts.
    last_worst: f64,
    /// Times the list was built (for the report's cost figures).
    pub(super) builds: usize,
}

impl PairSweeps {
    /// The list's margin beyond contact, in mean radii: wide enough to last many sweeps, narrow
    /// enough to keep the list near the contacts themselves.
    const SKIN_OVER_RADIUS: f64 = 0.3;
    /// The share of a particle's last displacement it keeps: plain Jacobi sweeps are steepest
    /// descent, and close a jammed network's long, soft modes only after many sweeps; carried
    /// momentum, restarted whenever the largest overlap grows, closes them in far fewer.
    const MOMENTUM: f64 = 0.9;

    /// One sweep with the radii scaled by `scale`; returns the largest overlap seen and the mean
    /// over the overlapping pairs (m).
    pub(super) fn sweep(
        &mut self,
        pos: &mut [Vector3<f64>],
        radii: &[f64],
        r_mean: f64,
        scale: f64,
        region: Option<&Region>,
        two_d: bool,
    ) -> (f64, f64) {
        let skin = Self::SKIN_OVER_RADIUS * r_mean;
        let r_max = radii.iter().cloned().fold(0.0, f64::max);
        if self.stale(pos, r_max, scale, skin) {
            self.build(pos, radii, r_max, scale, skin, two_d);
        }
        self.push.clear();
        self.push.resize(pos.len(), Vector3::zeros());
        let mut worst = 0.0_f64;
        let (mut sum, mut count) = (0.0, 0usize);
        for &(i, j) in &self.pairs {
            let (i, j) = (i as usize, j as usize);
            let d = pos[i] - pos[j];
            let dist2 = d.norm_squared();
            let lim = (radii[i] + radii[j]) * scale;
            if dist2 >= lim * lim {
                continue;
            }
            let dist = dist2.sqrt();
            let ov = lim - dist;
            worst = worst.max(ov);
            sum += ov;
            count += 1;
            let dir = if dist > 0.0 {
                d / dist
            } else {
                // Coincident centres: separate along a direction fixed by the indices.
                let a = (i as f64 * 0.618 + j as f64 * 0.382) * std::f64::consts::TAU;
                Vector3::new(a.cos(), 0.0, a.sin())
            };
            let half = dir * (0.5 * ov);
            self.push[i] += half;
            self.push[j] -= half;
        }
        self.velocity.resize(pos.len(), Vector3::zeros());
        let carry = if worst > self.last_worst { 0.0 } else { Self::MOMENTUM };
        self.last_worst = worst;
        for ((x, m), v) in pos.iter_mut().zip(&self.push).zip(&mut self.velocity) {
            let before = *x;
            *x += m + *v * carry;
            if let Some(region) = region {
                *x = region.project(*x, 0.0);
            }
            if two_d {
                x.y = 0.0;
            }
            *v = *x - before;
        }
        (worst, sum / count.max(1) as f64)
    }

    /// Whether a pair now overlapping could be missing from the list: two particles each moved
    /// by up to the largest displacement, and the radii grown since the build, within the skin.
    fn stale(&self, pos: &[Vector3<f64>], r_max: f64, scale: f64, skin: f64) -> bool {
        if self.anchor.len() != pos.len() {
            return true;
        }
        let moved2 = pos.iter().zip(&self.anchor).map(|(x, a)| (x - a).norm_squared()).fold(0.0, f64::max);
        2.0 * moved2.sqrt() + 2.0 * r_max * (scale - self.built_scale).max(0.0) >= skin
    }

    fn build(&mut self, pos: &[Vector3<f64>], radii: &[f64], r_max: f64, scale: f64, skin: f64, two_d: bool) {
        let grid = Grid::new(pos, 2.0 * r_max * scale + skin, two_d);
        self.pairs.clear();
        grid.for_each_candidate_pair(pos, |i, j| {
            let reach = (radii[i] + radii[j]) * scale + skin;
            if (pos[i] - pos[j]).norm_squared() < reach * reach {
                self.pairs.push((i as u32, j as u32));
            }
        });
        self.anchor.clear();
        self.anchor.extend_from_slice(pos);
        self.built_scale = scale;
        self.builds += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::packing::draw_radius;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The sweep written the obvious way: every pair of particles, pushes from one snapshot,
    /// the last displacements carried at `PairSweeps::MOMENTUM` unless the largest overlap grew.
    struct AllPairs {
        velocity: Vec<Vector3<f64>>,
        last_worst: f64,
    }

    impl AllPairs {
        fn sweep(&mut self, pos: &mut [Vector3<f64>], radii: &[f64], scale: f64, region: &Region) -> f64 {
            let snapshot = pos.to_vec();
            let mut pushes = vec![Vector3::zeros(); pos.len()];
            let mut worst = 0.0_f64;
            for i in 0..pos.len() {
                for j in 0..pos.len() {
                    let d = snapshot[i] - snapshot[j];
                    let lim = (radii[i] + radii[j]) * scale;
                    if j != i && d.norm() < lim {
                        worst = worst.max(lim - d.norm());
                        pushes[i] += d / d.norm() * (0.5 * (lim - d.norm()));
                    }
                }
            }
            let carry = if worst > self.last_worst { 0.0 } else { PairSweeps::MOMENTUM };
            self.last_worst = worst;
            for i in 0..pos.len() {
                pos[i] = region.project(snapshot[i] + pushes[i] + self.velocity[i] * carry, 0.0);
                self.velocity[i] = pos[i] - snapshot[i];
            }
            worst
        }
    }

    #[test]
    fn kept_list_sweeps_match_the_all_pairs_sweep() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let region = Region::Ball { radius: 4e-4, two_d: false };
        let n = 1_500;
        let radii: Vec<f64> = (0..n).map(|_| draw_radius(&mut rng, 3e-5, 3e-6)).collect();
        let r_mean = radii.iter().sum::<f64>() / n as f64;
        // Uniform in the ball (whose bottom is at z = 0), by rejection.
        let mut pos: Vec<Vector3<f64>> = Vec::new();
        while pos.len() < n {
            let x = Vector3::from_fn(|k, _| rng.random_range(-4e-4..4e-4) + if k == 2 { 4e-4 } else { 0.0 });
            if region.contains(x, 0.0) {
                pos.push(x);
            }
        }
        let mut reference = pos.clone();
        let mut sweeps = PairSweeps::default();
        let mut all_pairs = AllPairs { velocity: vec![Vector3::zeros(); n], last_worst: 0.0 };
        // Relaxed first, as a packing's sweeps are past their start, so the list lasts.
        for k in 0..100 {
            sweeps.sweep(&mut pos, &radii, r_mean, 0.7 + 0.0025 * k as f64, Some(&region), false);
        }
        let builds_before = sweeps.builds;
        // Radii growing sweep by sweep, so the list must notice growth as well as motion. Each
        // sweep starts both from the same state: from overlapping random centres the sweeps
        // amplify rounding differences, so compared over many sweeps they would part anyway.
        for sweep in 0..60 {
            let scale = 0.95 + 0.0005 * sweep as f64;
            reference.copy_from_slice(&pos);
            all_pairs.velocity =
                if sweeps.velocity.is_empty() { vec![Vector3::zeros(); n] } else { sweeps.velocity.clone() };
            all_pairs.last_worst = sweeps.last_worst;
            let (worst, _) = sweeps.sweep(&mut pos, &radii, r_mean, scale, Some(&region), false);
            let worst_reference = all_pairs.sweep(&mut reference, &radii, scale, &region);
            assert!(worst > 0.0, "sweep {sweep} found no overlap to compare");
            assert!(
                (worst - worst_reference).abs() <= 1e-12 * r_mean,
                "sweep {sweep}: {worst} against {worst_reference}"
            );
            let apart = pos.iter().zip(&reference).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
            assert!(apart <= 1e-12 * r_mean, "sweep {sweep}: positions {apart} m apart");
        }
        let builds = sweeps.builds - builds_before;
        assert!(builds > 1 && builds < 30, "{builds} list builds in 60 sweeps");
    }
}
