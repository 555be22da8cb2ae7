//! Where the ejected particles come from: for each particle the splash rule ejects, where it
//! started in the drop, what held it when it was last seen in the drop, and how it left.
//!
//! The splash rule counts particles (`sim::ejection`); near the onset a handful decide it, so
//! whether they are surface particles torn off against their bridges, interior particles squeezed
//! out where no bridge can hold them, or particles that the rule calls ejected while they drift
//! beside the drop, is what decides what α means. [`EscapeLog`] follows every particle at the
//! run's observations (the timeseries rows, as the splash rule does); a run folder gets
//! `escapes.csv`, one [`Escape`] per ejected particle (the earliest to leave first), and
//! `summary.json`'s `escapes` an [`EscapeTally`] over them.
//!
//! Depth at the start is measured from the drop's bounding sphere (disc in 2D) about its centre
//! of mass: d_i = (R − |x_i − c| − r_i) / r_i with R = max_j (|x_j − c| + r_j), so 0 for a particle
//! touching the drop's outline and about R/r_p at its centre.

use crate::sim::effects::BridgeView;
use crate::sim::ejection::EjectionTracker;
use serde::{Deserialize, Serialize};

/// One ejected particle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Escape {
    /// Particle index.
    pub particle: usize,
    /// Depth at the start below the drop's outline, in its radii (0 on the outline).
    pub initial_depth_over_r: f64,
    /// Flagged as surface at the start (null without the capillary effect).
    pub surface_at_start: Option<bool>,
    /// Bridges at the start.
    pub bridges_at_start: usize,
    /// Whether it had a bridge at any observation while in the drop.
    pub ever_bridged: bool,
    /// Time of the last observation that saw it in the drop (t/t₀), null if it never was in it.
    pub last_in_drop_t0: Option<f64>,
    /// Its bridges at that observation.
    pub bridges_when_last_in_drop: usize,
    /// Its surface flag at that observation (null without the capillary effect).
    pub surface_when_last_in_drop: Option<bool>,
    /// When it last left the drop (t/t₀): the first observation that saw it outside.
    pub left_t0: f64,
    /// Its speed relative to the drop's (the main cluster's) velocity at the end, over U₀.
    pub speed_over_u0: f64,
    /// Height of its centre above the wall at the end, in its radii.
    pub height_over_r: f64,
    /// Smallest surface gap to a particle of the drop at the end, in its radii.
    pub gap_to_drop_over_r: f64,
}

/// Counts over every ejected particle.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EscapeTally {
    /// Ejected particles.
    pub ejected: usize,
    /// Of those, not flagged as surface at the start.
    pub interior_at_start: usize,
    /// Without a bridge at the last observation in the drop.
    pub unbridged_when_last_in_drop: usize,
    /// Not flagged as surface at the last observation in the drop.
    pub not_surface_when_last_in_drop: usize,
    /// Never bridged at any observation in the drop.
    pub never_bridged: usize,
    /// Slower than U₀/2 relative to the drop at the end.
    pub slower_than_half_u0: usize,
}

/// Follows each particle's state while it is in the drop.
#[derive(Debug, Clone)]
pub struct EscapeLog {
    initial_depth_over_r: Vec<f64>,
    surface_at_start: Option<Vec<bool>>,
    bridges_at_start: Vec<usize>,
    ever_bridged: Vec<bool>,
    last_in_drop_s: Vec<Option<f64>>,
    bridges_last: Vec<usize>,
    surface_last: Vec<Option<bool>>,
}

fn partner_counts(n: usize, view: Option<&BridgeView<'_>>) -> Vec<usize> {
    (0..n).map(|i| view.map_or(0, |v| v.bridges.partners_of(i).len())).collect()
}

impl EscapeLog {
    /// Start on the drop at t = 0 (`bridges`: the capillary effect's state, if it is on).
    pub fn new(positions: &[[f64; 3]], radii: &[f64], bridges: Option<BridgeView<'_>>) -> Self {
        let n = positions.len();
        let centre = weighted_centre(positions, radii);
        let dist: Vec<f64> = positions.iter().map(|p| norm(sub(*p, centre))).collect();
        let outline = dist.iter().zip(radii).map(|(d, r)| d + r).fold(0.0, f64::max);
        let initial_depth_over_r =
            dist.iter().zip(radii).map(|(d, r)| ((outline - d - r) / r).max(0.0)).collect();
        let bridges_at_start = partner_counts(n, bridges.as_ref());
        EscapeLog {
            initial_depth_over_r,
            surface_at_start: bridges.map(|v| v.is_surface.to_vec()),
            ever_bridged: bridges_at_start.iter().map(|&c| c > 0).collect(),
            bridges_at_start,
            last_in_drop_s: vec![None; n],
            bridges_last: vec![0; n],
            surface_last: vec![None; n],
        }
    }

    /// Record, after `tracker` observed the drop at `t_s`, the state of every particle in it.
    pub fn observe(&mut self, t_s: f64, tracker: &EjectionTracker, bridges: Option<BridgeView<'_>>) {
        for i in 0..self.last_in_drop_s.len() {
            if !tracker.in_main_cluster(i) {
                continue;
            }
            let count = bridges.as_ref().map_or(0, |v| v.bridges.partners_of(i).len());
            self.last_in_drop_s[i] = Some(t_s);
            self.bridges_last[i] = count;
            self.surface_last[i] = bridges.as_ref().map(|v| v.is_surface[i]);
            self.ever_bridged[i] |= count > 0;
        }
    }

    /// The tally and the ejected particles (by the time they left, ties by index) at the end of
    /// the run, for the particles `tracker` calls ejected.
    pub fn report(
        &self,
        tracker: &EjectionTracker,
        positions: &[[f64; 3]],
        velocities: &[[f64; 3]],
        radii: &[f64],
        t0_s: f64,
        u0_m_s: f64,
    ) -> (EscapeTally, Vec<Escape>) {
        let n = positions.len();
        let mut ejected: Vec<usize> = (0..n).filter(|&i| tracker.is_ejected(i)).collect();
        ejected.sort_by(|&a, &b| {
            tracker.left_at_s(a).partial_cmp(&tracker.left_at_s(b)).unwrap().then(a.cmp(&b))
        });
        let (_, drop_v) = tracker.main_centre_and_velocity();
        let speed = |i: usize| norm(sub(velocities[i], drop_v)) / u0_m_s;
        let in_drop: Vec<usize> = (0..n).filter(|&j| tracker.in_main_cluster(j)).collect();
        let mut tally = EscapeTally { ejected: ejected.len(), ..EscapeTally::default() };
        for &i in &ejected {
            let surface_start = self.surface_at_start.as_ref().map(|s| s[i]);
            tally.interior_at_start += (surface_start == Some(false)) as usize;
            tally.unbridged_when_last_in_drop += (self.bridges_last[i] == 0) as usize;
            tally.not_surface_when_last_in_drop += (self.surface_last[i] == Some(false)) as usize;
            tally.never_bridged += (!self.ever_bridged[i]) as usize;
            tally.slower_than_half_u0 += (speed(i) < 0.5) as usize;
        }
        let particles = ejected
            .iter()
            .map(|&i| {
                let gap = in_drop
                    .iter()
                    .map(|&j| norm(sub(positions[i], positions[j])) - radii[i] - radii[j])
                    .fold(f64::INFINITY, f64::min);
                Escape {
                    particle: i,
                    initial_depth_over_r: self.initial_depth_over_r[i],
                    surface_at_start: self.surface_at_start.as_ref().map(|s| s[i]),
                    bridges_at_start: self.bridges_at_start[i],
                    ever_bridged: self.ever_bridged[i],
                    last_in_drop_t0: self.last_in_drop_s[i].map(|t| t / t0_s),
                    bridges_when_last_in_drop: self.bridges_last[i],
                    surface_when_last_in_drop: self.surface_last[i],
                    left_t0: tracker.left_at_s(i).unwrap_or(f64::NAN) / t0_s,
                    speed_over_u0: speed(i),
                    height_over_r: positions[i][2] / radii[i],
                    gap_to_drop_over_r: gap / radii[i],
                }
            })
            .collect();
        (tally, particles)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Centre weighted by r³ (the particles' mass for one density).
fn weighted_centre(positions: &[[f64; 3]], radii: &[f64]) -> [f64; 3] {
    let (mut c, mut m) = ([0.0; 3], 0.0);
    for (p, r) in positions.iter().zip(radii) {
        let w = r * r * r;
        m += w;
        for k in 0..3 {
            c[k] += w * p[k];
        }
    }
    c.map(|x| x / m.max(f64::MIN_POSITIVE))
}

/// Write `escapes.csv`: one row per ejected particle, the columns of [`Escape`] (an empty cell for
/// a missing value); the header alone when nothing was ejected.
pub fn write_escapes(path: &std::path::Path, escapes: &[Escape]) -> crate::error::Result<()> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    let fail = |e: csv::Error| crate::error::Error::Failed(format!("{}: {e}", path.display()));
    w.write_record(ESCAPE_COLUMNS).map_err(fail)?;
    for e in escapes {
        w.serialize(e).map_err(fail)?;
    }
    let bytes = w.into_inner().map_err(|e| crate::error::Error::Failed(e.to_string()))?;
    crate::fsutil::write_atomic(path, &bytes)
}

/// The header of `escapes.csv`, in [`Escape`]'s field order.
pub const ESCAPE_COLUMNS: [&str; 12] = [
    "particle",
    "initial_depth_over_r",
    "surface_at_start",
    "bridges_at_start",
    "ever_bridged",
    "last_in_drop_t0",
    "bridges_when_last_in_drop",
    "surface_when_last_in_drop",
    "left_t0",
    "speed_over_u0",
    "height_over_r",
    "gap_to_drop_over_r",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::effects::capillary::Bridges;
    use crate::sim::ejection::EjectionRule;

    /// A line of five touching spheres on the wall; 0–1 bridged. Then particle 0 flies off to
    /// the left at 2 U₀ and particle 4 drifts right slowly: both are ejected, and the log says
    /// which was bridged, how deep each started and how fast each left.
    #[test]
    fn escapes_name_the_bridged_and_the_unbridged() {
        let r = vec![1.0; 5];
        let start: Vec<[f64; 3]> = (0..5).map(|i| [2.0 * i as f64, 0.0, 1.0]).collect();
        let still = vec![[0.0; 3]; 5];
        let surface = vec![true, false, false, false, true];
        let mut bridges = Bridges::default();
        bridges.insert(0, 1);
        let view = BridgeView { is_surface: &surface, bridges: &bridges };
        let mut tracker = EjectionTracker::new(5, 3, EjectionRule::default());
        tracker.observe(0.0, &start, &still, &r);
        let mut log = EscapeLog::new(&start, &r, Some(view));
        log.observe(0.0, &tracker, Some(view));
        assert_eq!(log.initial_depth_over_r[0], 0.0);
        assert!((log.initial_depth_over_r[2] - 4.0).abs() < 1e-12, "{:?}", log.initial_depth_over_r);
        // Later: 0 at x = −10 moving at −2, 4 at x = 11 moving at +0.1; their bridges gone.
        let mut end = start.clone();
        end[0][0] = -10.0;
        end[4][0] = 11.0;
        let mut v = still.clone();
        v[0][0] = -2.0;
        v[4][0] = 0.1;
        let none = Bridges::default();
        tracker.observe(3.0, &end, &v, &r);
        log.observe(3.0, &tracker, Some(BridgeView { is_surface: &surface, bridges: &none }));
        let (tally, particles) = log.report(&tracker, &end, &v, &r, 1.5, 1.0);
        assert_eq!(tally.ejected, 2);
        assert_eq!(tally.never_bridged, 1, "{tally:?}");
        assert_eq!(tally.slower_than_half_u0, 1);
        assert_eq!(tally.interior_at_start, 0);
        assert_eq!(tally.unbridged_when_last_in_drop, 1);
        let (a, b) = (particles[0], particles[1]);
        assert_eq!((a.particle, b.particle), (0, 4), "sorted by time left, then index");
        assert!(a.ever_bridged && a.bridges_at_start == 1 && a.bridges_when_last_in_drop == 1);
        assert!(!b.ever_bridged && b.bridges_when_last_in_drop == 0);
        assert_eq!(a.left_t0, 2.0);
        assert_eq!(a.last_in_drop_t0, Some(0.0));
        // The drop (1, 2, 3) is at rest: speeds are the particles' own.
        assert!((a.speed_over_u0 - 2.0).abs() < 1e-12 && (b.speed_over_u0 - 0.1).abs() < 1e-12);
        // Gaps to the nearest drop particle: 0 to 1 at x = 2 is 12 − 2 = 10; 4 to 3 at 6: 5 − 2 = 3.
        assert!((a.gap_to_drop_over_r - 10.0).abs() < 1e-12 && (b.gap_to_drop_over_r - 3.0).abs() < 1e-12);
        assert_eq!(a.height_over_r, 1.0);
    }
}
