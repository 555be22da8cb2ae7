//! The splash rule of the simulation (separated, moving away, not back by the end).
#![allow(clippy::needless_range_loop)] // the reference is written the plain way on purpose

mod capillary_util;

use capillary_util::{dense_packing, Shape};
use rand::{Rng, SeedableRng};
use splashlab::sim::ejection::{cluster_labels, EjectionRule, EjectionTracker};

#[test]
fn clusters_match_a_brute_force_flood_fill() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let pos: Vec<[f64; 3]> = (0..300)
        .map(|_| [rng.random_range(0.0..40.0), rng.random_range(0.0..40.0), rng.random_range(0.0..4.0)])
        .collect();
    let radii: Vec<f64> = (0..300).map(|_| rng.random_range(0.9..1.1)).collect();
    let labels = cluster_labels(&pos, &radii, 0.3);
    // Slow reference: flood fill over all pairs.
    let n = pos.len();
    let touching = |i: usize, j: usize| {
        let d: f64 = (0..3).map(|k| (pos[i][k] - pos[j][k]).powi(2)).sum::<f64>().sqrt();
        d - radii[i] - radii[j] < 0.3 * 0.5 * (radii[i] + radii[j])
    };
    let mut reference = vec![usize::MAX; n];
    for start in 0..n {
        if reference[start] != usize::MAX {
            continue;
        }
        let mut stack = vec![start];
        reference[start] = start;
        while let Some(i) = stack.pop() {
            for j in 0..n {
                if j != i && reference[j] == usize::MAX && touching(i, j) {
                    reference[j] = start;
                    stack.push(j);
                }
            }
        }
    }
    assert_eq!(labels, reference);
    assert!(
        labels.iter().collect::<std::collections::HashSet<_>>().len() > 10,
        "a test with one cluster tests little"
    );
}

/// A packed drop at rest; some particles are moved out and given velocities, over three
/// observations.
#[test]
fn leaving_particles_count_returning_and_resting_ones_do_not() {
    let p = dense_packing(300, 3, Shape::Round { r: 1.0 }, 0.58, 0.1, 3);
    let n = p.positions.len();
    let mut pos = p.positions.clone();
    let mut vel = vec![[0.0; 3]; n];
    let mut tracker = EjectionTracker::new(n, 3, EjectionRule::default());
    let first = tracker.observe(0.0, &pos, &vel, &p.radii);
    assert_eq!((first.main_cluster_count, first.separated_count), (n, 0));

    // Pick the particles farthest out along +x, -x, +y, -y.
    let far = |dir: [f64; 3]| -> usize {
        (0..n)
            .max_by(|&a, &b| {
                let da: f64 = (0..3).map(|k| pos[a][k] * dir[k]).sum();
                let db: f64 = (0..3).map(|k| pos[b][k] * dir[k]).sum();
                da.partial_cmp(&db).unwrap()
            })
            .unwrap()
    };
    let flying = far([1.0, 0.0, 0.0]);
    let returning = far([-1.0, 0.0, 0.0]);
    let resting = far([0.0, 1.0, 0.0]);
    let falling_back = far([0.0, -1.0, 0.0]);
    let r = 15.0;
    pos[flying] = [r + 5.0, 0.0, 0.0];
    vel[flying] = [1.0, 0.0, 0.0];
    pos[returning] = [-(r + 5.0), 0.0, 0.0];
    vel[returning] = [-1.0, 0.0, 0.0];
    pos[resting] = [0.0, r + 5.0, 0.0];
    pos[falling_back] = [0.0, -(r + 5.0), 0.0];
    vel[falling_back] = [0.0, -1.0, 0.0];
    let second = tracker.observe(1.0e-3, &pos, &vel, &p.radii);
    assert_eq!(second.separated_count, 4);
    assert_eq!(second.leaving_count, 3);

    // Later: `flying` still flies, `returning` is back in the drop, `falling_back` now moves
    // towards the drop.
    pos[flying] = [r + 10.0, 0.0, 0.0];
    pos[returning] = p.positions[returning];
    vel[returning] = [0.0; 3];
    vel[falling_back] = [0.0, 1.0, 0.0];
    tracker.observe(2.0e-3, &pos, &vel, &p.radii);
    let s = tracker.summary();
    assert_eq!(s.ejected_count, 1, "{s:?}");
    assert!(s.splashed);
    assert_eq!(s.ejected_fragments, 1);
    assert_eq!(s.first_ejection_time_s, Some(1.0e-3));
    assert!(tracker.is_ejected(flying) && !tracker.is_ejected(returning) && !tracker.is_ejected(resting));

    // A drop that never lost anything did not splash.
    let mut calm = EjectionTracker::new(n, 3, EjectionRule::default());
    calm.observe(0.0, &p.positions, &vec![[0.0, 0.0, -1.0]; n], &p.radii);
    let s = calm.summary();
    assert!(!s.splashed && s.ejected_count == 0 && s.first_ejection_time_s.is_none());
}

/// The rule in projection: particles that leave the drop in front of it or behind it (along y)
/// are hidden in the side view's blob and seen from below; two that fly side by side at
/// different depths are one blob from the side. Checked against the 3D rule on the same states
/// and against a slow reference that projects, flood-fills and judges every blob by hand.
#[test]
fn the_projected_rule_counts_the_blobs_a_camera_sees() {
    use splashlab::view::View;
    let p = dense_packing(300, 3, Shape::Round { r: 1.0 }, 0.58, 0.1, 4);
    let n = p.positions.len();
    let mut pos = p.positions.clone();
    let mut vel = vec![[0.0; 3]; n];
    let rule = EjectionRule::default();
    let mut trackers = [
        EjectionTracker::new(n, 3, rule),
        EjectionTracker::projected(n, rule, View::Side),
        EjectionTracker::projected(n, rule, View::Bottom),
    ];
    let r = 15.0;
    // Behind the drop (along +y, at the drop's height): gone in 3D and from below, hidden from the side.
    pos[0] = [0.0, r + 5.0, 0.0];
    vel[0] = [0.0, 1.0, 0.0];
    // Two side by side along +x at depths ±2, 4.5 apart in 3D: two particles, one blob from the
    // side (the same projected centre up to 0.1), two blobs from below.
    pos[1] = [r + 6.0, 2.0, 0.0];
    pos[2] = [r + 6.1, -2.0, 0.0];
    vel[1] = [1.0, 0.0, 0.0];
    vel[2] = [1.0, 0.0, 0.0];
    // Above the drop, rising: hidden from below, seen from the side.
    pos[3] = [0.0, 0.0, r + 5.0];
    vel[3] = [0.0, 0.0, 1.0];
    // Beside the drop but falling back towards it in the picture: no count anywhere.
    pos[4] = [-(r + 5.0), 0.0, 0.0];
    vel[4] = [1.0, 0.0, 0.0];
    for t in trackers.iter_mut() {
        t.observe(0.0, &p.positions, &vec![[0.0; 3]; n], &p.radii);
        t.observe(1.0e-3, &pos, &vel, &p.radii);
    }
    let [s3, side, bottom] = trackers.map(|t| t.summary());
    assert_eq!((s3.ejected_count, s3.ejected_clusters), (4, 4), "{s3:?}");
    assert_eq!(side.ejected_clusters, 2, "side: the pair and the rising one, {side:?}");
    assert_eq!(bottom.ejected_clusters, 3, "bottom: behind, and the pair as two, {bottom:?}");
    for (view, depth, got) in
        [(View::Side, 1, side.ejected_clusters), (View::Bottom, 2, bottom.ejected_clusters)]
    {
        assert_eq!(got, reference_blobs(&pos, &vel, &p.radii, depth), "{view:?}");
    }
}

/// Slow reference of the projected rule: project by dropping `depth`, flood-fill over all pairs
/// (gap < 0.3 mean radius in the picture), take the largest blob, count the others whose
/// area-weighted centre moves away from its centre.
fn reference_blobs(pos: &[[f64; 3]], vel: &[[f64; 3]], radii: &[f64], depth: usize) -> usize {
    let n = pos.len();
    let flat = |v: &[f64; 3]| {
        let mut q = *v;
        q[depth] = 0.0;
        q
    };
    let (x, v): (Vec<_>, Vec<_>) = (pos.iter().map(flat).collect(), vel.iter().map(flat).collect());
    let touching = |i: usize, j: usize| {
        let d: f64 = (0..3).map(|k| (x[i][k] - x[j][k]).powi(2)).sum::<f64>().sqrt();
        d - radii[i] - radii[j] < 0.3 * 0.5 * (radii[i] + radii[j])
    };
    let mut blob = vec![usize::MAX; n];
    let mut blobs: Vec<Vec<usize>> = vec![];
    for start in 0..n {
        if blob[start] != usize::MAX {
            continue;
        }
        let mut members = vec![start];
        blob[start] = blobs.len();
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for j in 0..n {
                if blob[j] == usize::MAX && touching(i, j) {
                    blob[j] = blobs.len();
                    members.push(j);
                }
            }
            k += 1;
        }
        blobs.push(members);
    }
    let centre = |m: &[usize], f: &[[f64; 3]]| -> [f64; 3] {
        let w: f64 = m.iter().map(|&i| radii[i] * radii[i]).sum();
        let mut c = [0.0; 3];
        for &i in m {
            for k in 0..3 {
                c[k] += radii[i] * radii[i] * f[i][k] / w;
            }
        }
        c
    };
    let main = (0..blobs.len()).max_by_key(|&b| (blobs[b].len(), std::cmp::Reverse(b))).unwrap();
    let (xm, vm) = (centre(&blobs[main], &x), centre(&blobs[main], &v));
    (0..blobs.len())
        .filter(|&b| b != main)
        .filter(|&b| {
            let (xb, vb) = (centre(&blobs[b], &x), centre(&blobs[b], &v));
            (0..3).map(|k| (xb[k] - xm[k]) * (vb[k] - vm[k])).sum::<f64>() > 0.0
        })
        .count()
}
