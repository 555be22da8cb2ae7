//! A splash in the simulation: one or more particles leave the drop.
//!
//! The paper defines a splash as "the ejection of one or more particles from the suspension
//! droplet". The rule, shared with the video analysis (`src/analysis/ejecta.rs` applies the same
//! three conditions to blobs in the frames):
//!
//! 1. **Separated.** The drop is the *main cluster*: the largest connected component (by
//!    particle count; ties to the one holding the lowest index) of the graph whose edges join
//!    particles closer than a contact gap, surface to surface s < `contact_gap_over_r` · r̄_ij
//!    (r̄_ij the pair's mean radius). A particle outside it is separated. The default gap,
//!    0.3 r, is the paper's bridge rupture distance s_c: a particle still within bridge range of
//!    the drop has not left it.
//! 2. **Moving away.** Its velocity relative to the main cluster's centre-of-mass velocity points
//!    away from the main cluster's centre of mass: (x − X)·(v − V) > 0. A particle that was only
//!    left behind on the plate, at rest next to the spreading drop, has not been ejected.
//! 3. **Not coming back within the run.** Both hold at the end of the run, and it has not
//!    rejoined the main cluster since it last left. Its ejection time is the time it last left.
//!
//! Clusters are found by union–find over the pairs of a cell grid, O(N) per observation; the
//! simulation observes at its output interval, so a particle that leaves and rejoins between two
//! observations is never seen to leave, as in a video between two frames.
//!
//! # What a camera can count: the rule in projection
//!
//! A camera sees the particles' shadows, not the particles: discs that overlap in the picture
//! are one blob, whatever their depth. [`EjectionTracker::projected`] applies the same three
//! conditions to the projection onto a camera's image plane (the depth coordinate dropped:
//! y for a side view, z for a bottom view; 2D runs lie in the x–z plane, so their side view is
//! the run itself): two particles are joined when their *projected* surface gap is below the
//! same `contact_gap_over_r` · r̄_ij, the main blob is the largest, and a blob is ejected when
//! it is outside the main blob at the end of the run and its centre moves away from the main
//! blob's centre in the picture, (X_b − X)·(V_b − V) > 0. Centres in projection are weighted by
//! r², the disc's area in the picture (the camera's area centroid). [`EjectionSummary`]'s
//! `ejected_clusters` of a projected tracker is the number of such blobs, the figure the video
//! analysis's ejected-track count (`analysis::ejecta`) can be held to.

use crate::sim::neighbours::Grid;
use crate::sim::render::VERTICAL_AXIS;
use crate::union_find::UnionFind;
use crate::view::View;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The rule's one parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EjectionRule {
    /// Two particles are in contact for clustering when their surface gap is below this many
    /// mean radii of the pair. Default 0.3 (the paper's s_c / r_p).
    pub contact_gap_over_r: f64,
}

impl Default for EjectionRule {
    fn default() -> Self {
        Self { contact_gap_over_r: 0.3 }
    }
}

/// Connected components of the contact graph: a label per particle (labels are the smallest
/// particle index in the component). Give projected positions ([`project`]) for the blobs of a
/// picture.
pub fn cluster_labels(positions: &[[f64; 3]], radii: &[f64], contact_gap_over_r: f64) -> Vec<usize> {
    let n = positions.len();
    if n == 0 {
        return Vec::new();
    }
    let mut sets = UnionFind::new(n);
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let range = 2.0 * rmax * (1.0 + contact_gap_over_r);
    // The simulator's neighbour grid: each candidate pair once, and a table of cells however
    // far the drop has flown apart (`CellGrid` coarsens its cells then, and with them the
    // candidates multiplied: 2.9 ms an observation of the splashed `dry-3d` drop).
    let x: Vec<Vector3<f64>> = positions.iter().map(|&p| Vector3::from(p)).collect();
    Grid::new(&x, range, false).for_each_candidate_pair(&x, |i, j| {
        let mean_r = 0.5 * (radii[i] + radii[j]);
        if (x[i] - x[j]).norm() - radii[i] - radii[j] < contact_gap_over_r * mean_r {
            sets.union(i, j);
        }
    });
    sets.labels()
}

/// The axis a camera looks along: y from the side, z (the vertical) from below.
pub fn depth_axis(view: View) -> usize {
    match view {
        View::Side => 1,
        View::Bottom => VERTICAL_AXIS,
    }
}

/// Vectors as seen on a camera's image plane: the component along `depth_axis` set to 0, so
/// distances between them are distances in the picture.
pub fn project(v: &[[f64; 3]], depth_axis: usize) -> Vec<[f64; 3]> {
    v.iter()
        .map(|p| {
            let mut q = *p;
            q[depth_axis] = 0.0;
            q
        })
        .collect()
}

/// `v` projected along `depth_axis`, or `v` itself for none.
fn in_view(v: &[[f64; 3]], depth_axis: Option<usize>) -> Cow<'_, [[f64; 3]]> {
    match depth_axis {
        Some(d) => Cow::Owned(project(v, d)),
        None => Cow::Borrowed(v),
    }
}

/// What one observation found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterObservation {
    /// Particles in the main cluster.
    pub main_cluster_count: usize,
    /// Particles outside it.
    pub separated_count: usize,
    /// Separated particles moving away from the main cluster now.
    pub leaving_count: usize,
    /// Number of clusters (the main one included).
    pub cluster_count: usize,
    /// Clusters outside the main one whose centre moves away from the main one's.
    pub leaving_clusters: usize,
}

/// The splash result of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EjectionSummary {
    /// Particles ejected by the rule.
    pub ejected_count: usize,
    /// Clusters those particles form (single particles and fragments).
    pub ejected_fragments: usize,
    /// Clusters outside the main one at the end whose centre moves away from the main one's:
    /// the fragments ejected as a whole. For a [`EjectionTracker::projected`] tracker, the blobs
    /// a camera looking along its view counts as ejected.
    pub ejected_clusters: usize,
    /// At least one particle ejected.
    pub splashed: bool,
    /// Earliest ejection time among the ejected particles (s), None without a splash.
    pub first_ejection_time_s: Option<f64>,
}

/// Follows the clusters through a run and applies the rule at the end.
#[derive(Debug, Clone)]
pub struct EjectionTracker {
    rule: EjectionRule,
    /// Power of the radius that weights a particle in a centre: the dimension (mass) for the
    /// particles, 2 (a disc's area in the picture) for a projection.
    weight_power: i32,
    /// The camera's depth axis for the projected rule; None for the particles themselves.
    depth_axis: Option<usize>,
    /// Time each particle last left the main cluster; None while in it.
    left_at: Vec<Option<f64>>,
    /// Whether each separated particle was moving away at the last observation.
    leaving: Vec<bool>,
    /// Cluster labels at the last observation.
    labels: Vec<usize>,
    /// Clusters moving away from the main one at the last observation.
    leaving_clusters: usize,
    /// The main cluster's label, weighted centre and velocity at the last observation.
    main: (usize, [f64; 3], [f64; 3]),
}

impl EjectionTracker {
    /// A tracker for `n` particles in `dimensions` (2 or 3; sets the mass weights r² or r³).
    pub fn new(n: usize, dimensions: usize, rule: EjectionRule) -> Self {
        Self {
            rule,
            weight_power: if dimensions == 2 { 2 } else { 3 },
            depth_axis: None,
            left_at: vec![None; n],
            leaving: vec![false; n],
            labels: (0..n).collect(),
            leaving_clusters: 0,
            main: (0, [0.0; 3], [0.0; 3]),
        }
    }

    /// A tracker of the rule as a camera looking along `view` can apply it: on the particles'
    /// projection onto its image plane (see the module's documentation). Positions and
    /// velocities are given in 3D as to [`EjectionTracker::new`]'s; the tracker projects them.
    pub fn projected(n: usize, rule: EjectionRule, view: View) -> Self {
        Self { weight_power: 2, depth_axis: Some(depth_axis(view)), ..Self::new(n, 3, rule) }
    }

    /// Observe the drop at time `t_s`.
    pub fn observe(
        &mut self,
        t_s: f64,
        positions: &[[f64; 3]],
        velocities: &[[f64; 3]],
        radii: &[f64],
    ) -> ClusterObservation {
        let n = positions.len();
        assert_eq!(n, self.left_at.len(), "particle count changed");
        let (positions, velocities) =
            (in_view(positions, self.depth_axis), in_view(velocities, self.depth_axis));
        let labels = cluster_labels(&positions, radii, self.rule.contact_gap_over_r);
        let mut sizes = vec![0usize; n];
        for &l in &labels {
            sizes[l] += 1;
        }
        let cluster_count = sizes.iter().filter(|&&s| s > 0).count();
        // Largest; ties to the lowest label (labels are smallest indices, so this is the one
        // holding the lowest index).
        let main = (0..n).max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a))).unwrap_or(0);
        // Every cluster's weighted centre and velocity, by label.
        let (mut m, mut x, mut v) = (vec![0.0; n], vec![[0.0f64; 3]; n], vec![[0.0f64; 3]; n]);
        for i in 0..n {
            let (l, w) = (labels[i], radii[i].powi(self.weight_power));
            m[l] += w;
            for k in 0..3 {
                x[l][k] += w * positions[i][k];
                v[l][k] += w * velocities[i][k];
            }
        }
        for l in (0..n).filter(|&l| sizes[l] > 0) {
            for k in 0..3 {
                x[l][k] /= m[l].max(f64::MIN_POSITIVE);
                v[l][k] /= m[l].max(f64::MIN_POSITIVE);
            }
        }
        let away = |p: &[f64; 3], u: &[f64; 3]| -> bool {
            (0..3).map(|k| (p[k] - x[main][k]) * (u[k] - v[main][k])).sum::<f64>() > 0.0
        };
        let (mut separated, mut leaving) = (0, 0);
        for i in 0..n {
            if labels[i] == main {
                self.left_at[i] = None;
                self.leaving[i] = false;
                continue;
            }
            separated += 1;
            if self.left_at[i].is_none() {
                self.left_at[i] = Some(t_s);
            }
            self.leaving[i] = away(&positions[i], &velocities[i]);
            if self.leaving[i] {
                leaving += 1;
            }
        }
        self.leaving_clusters = (0..n).filter(|&l| l != main && sizes[l] > 0 && away(&x[l], &v[l])).count();
        self.labels = labels;
        self.main = (main, x[main], v[main]);
        ClusterObservation {
            main_cluster_count: sizes[main],
            separated_count: separated,
            leaving_count: leaving,
            cluster_count,
            leaving_clusters: self.leaving_clusters,
        }
    }

    /// Whether particle `i` was in the main cluster at the last observation.
    pub fn in_main_cluster(&self, i: usize) -> bool {
        self.labels[i] == self.main.0
    }

    /// When particle `i` last left the main cluster (s); None while in it.
    pub fn left_at_s(&self, i: usize) -> Option<f64> {
        self.left_at[i]
    }

    /// The main cluster's weighted centre (m) and velocity (m/s) at the last observation.
    pub fn main_centre_and_velocity(&self) -> ([f64; 3], [f64; 3]) {
        (self.main.1, self.main.2)
    }

    /// Whether particle `i` counts as ejected if the run ended now.
    pub fn is_ejected(&self, i: usize) -> bool {
        self.left_at[i].is_some() && self.leaving[i]
    }

    /// Apply the rule to the last observation.
    pub fn summary(&self) -> EjectionSummary {
        let ejected: Vec<usize> = (0..self.left_at.len()).filter(|&i| self.is_ejected(i)).collect();
        let mut fragments: Vec<usize> = ejected.iter().map(|&i| self.labels[i]).collect();
        fragments.sort_unstable();
        fragments.dedup();
        let first = ejected
            .iter()
            .filter_map(|&i| self.left_at[i])
            .fold(None, |acc: Option<f64>, t| Some(acc.map_or(t, |a| a.min(t))));
        EjectionSummary {
            ejected_count: ejected.len(),
            ejected_fragments: fragments.len(),
            ejected_clusters: self.leaving_clusters,
            splashed: !ejected.is_empty(),
            first_ejection_time_s: first,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The slow, obviously right clusters: every pair checked.
    fn brute_force_labels(x: &[[f64; 3]], r: &[f64], gap: f64) -> Vec<usize> {
        let mut sets = UnionFind::new(x.len());
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let d = (Vector3::from(x[i]) - Vector3::from(x[j])).norm();
                if d - r[i] - r[j] < gap * 0.5 * (r[i] + r[j]) {
                    sets.union(i, j);
                }
            }
        }
        sets.labels()
    }

    /// A dense clump and a sparse spray far from it (so that the grid has many empty cells),
    /// in 3D and projected: the labels are those of checking every pair.
    #[test]
    fn cluster_labels_match_every_pair_checked() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut x: Vec<[f64; 3]> = (0..600).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
        x.extend((0..200).map(|_| [40.0 * rng.random::<f64>(), 40.0 * rng.random::<f64>(), rng.random()]));
        let r: Vec<f64> = x.iter().map(|_| 0.03 + 0.02 * rng.random::<f64>()).collect();
        for depth in [None, Some(1)] {
            let x = in_view(&x, depth);
            let got = cluster_labels(&x, &r, 0.3);
            assert_eq!(got, brute_force_labels(&x, &r, 0.3), "depth axis {depth:?}");
            let clusters = got.iter().enumerate().filter(|(i, l)| i == *l).count();
            assert!(clusters > 10 && clusters < 790, "{clusters} clusters: a test that can tell");
        }
    }
}
