//! Ejected particles: objects that leave the drop, linked into tracks.
//!
//! # The splash rule
//!
//! **A particle (or any object) is ejected when it is separated from the main drop's body (not
//! connected to it), moves away from it, and does not come back within the recording. A run
//! splashed when at least one object was ejected.**
//!
//! In the video analysis this reads: an object is a connected component other than the drop,
//! of at least `min_area_px` pixels, dark against the background made before the drop arrived
//! (so static dust and the plate never count), seen whole beside the whole drop (neither it nor
//! the drop cut by the frame's edge: a drop crossing the edge falls apart into pieces there, and
//! a cut object's centroid is not its own); it is **separated** in every frame it is seen in
//! (it is its own component, not touching the drop's); it is seen in at least `min_frames` frames,
//! linked into one track; it **moves**: its own position changes by at least `min_departure_px`
//! over its track (a label, a needle or dust stays put while the drop moves past it); it
//! **moves away** when its distance from the drop's centre of mass grows by at least
//! `min_departure_px` over its track, and it is seen at least that far outside the drop's
//! bounding box (a dark patch inside a drop's bright centre never is); it is first seen at
//! the impact or after it (a label fading out before, or a satellite of the drop, is not
//! ejected by the impact); and it **comes back** when its track ends
//! before the recording does with its last position within `return_gap_px` of the drop's
//! bounding box (it merged back into the drop). The simulator applies the same rule to its
//! particles: separated = not in contact with (or bridged to) the drop's main cluster, moving
//! away = its distance from the drop's centre of mass growing, not coming back = still separated
//! at the end of the run.

use serde::{Deserialize, Serialize};

/// Settings of the ejecta detection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EjectaSettings {
    /// Smallest object that counts (px). Default 3: a particle 3 px across, blurred by the lens,
    /// keeps 3 to 7 pixels above a threshold near half its contrast.
    pub min_area_px: u64,
    /// Fewest frames a track must be seen in. Default 2.
    pub min_frames: usize,
    /// Largest jump from the predicted position when linking (px). Default 30.
    pub max_link_px: f64,
    /// Frames a track may go unseen (too faint, or touching another object) and still be
    /// continued. Default 2.
    pub max_missed_frames: usize,
    /// Smallest growth of the distance from the drop over a track (px). Default 2.
    pub min_departure_px: f64,
    /// A track that ends this close to the drop's bounding box before the recording does has
    /// merged back (px). Default 3.
    pub return_gap_px: f64,
}

impl Default for EjectaSettings {
    fn default() -> Self {
        EjectaSettings {
            min_area_px: 3,
            min_frames: 2,
            max_link_px: 30.0,
            max_missed_frames: 2,
            min_departure_px: 2.0,
            return_gap_px: 3.0,
        }
    }
}

/// An object seen in one frame, apart from the drop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    /// Frame index.
    pub frame: usize,
    /// Time (s).
    pub time_s: f64,
    /// Centroid x (px).
    pub x_px: f64,
    /// Centroid y (px, down).
    pub y_px: f64,
    /// Area (px).
    pub area_px: u64,
    /// Distance from the drop's centre of mass (px).
    pub distance_px: f64,
    /// Distance from the drop's bounding box (px, 0 inside it).
    pub gap_px: f64,
}

/// The detection of component `c` in frame `frame` at `time_s`, measured against the drop.
pub fn detection(
    frame: usize,
    time_s: f64,
    c: &super::segment::Component,
    drop: Option<&super::track::DropObservation>,
) -> Detection {
    let (distance_px, gap_px) = match drop {
        Some(d) => {
            let b = d.bbox;
            let dx = (b[0] as f64 - 0.5 - c.centroid_x_px).max(c.centroid_x_px - b[2] as f64 - 0.5).max(0.0);
            let dy = (b[1] as f64 - 0.5 - c.centroid_y_px).max(c.centroid_y_px - b[3] as f64 - 0.5).max(0.0);
            ((c.centroid_x_px - d.com_x_px).hypot(c.centroid_y_px - d.com_y_px), dx.hypot(dy))
        }
        None => (f64::NAN, f64::NAN),
    };
    Detection {
        frame,
        time_s,
        x_px: c.centroid_x_px,
        y_px: c.centroid_y_px,
        area_px: c.area_px,
        distance_px,
        gap_px,
    }
}

/// A linked track and the verdict of the splash rule on it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EjectaTrack {
    /// Track number (from 1, in order of first appearance).
    pub id: usize,
    /// Its detections, in frame order.
    pub points: Vec<Detection>,
    /// Whether the splash rule calls it ejected.
    pub ejected: bool,
    /// Why (or why not).
    pub reason: &'static str,
    /// Velocity x (m/s, right positive), from a straight-line fit over the track.
    pub vx_m_s: f64,
    /// Velocity y (m/s, **up** positive).
    pub vy_up_m_s: f64,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// Direction of motion (degrees counter-clockwise from +x, y up).
    pub direction_deg: f64,
}

/// Links detections frame by frame (nearest predicted position first, within the gate).
#[derive(Debug, Clone, Default)]
pub struct EjectaTracker {
    tracks: Vec<Vec<Detection>>,
}

impl EjectaTracker {
    /// An empty tracker.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the detections of one frame (frames in increasing order).
    pub fn push(&mut self, frame: usize, dets: &[Detection], s: &EjectaSettings) {
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (ti, t) in self.tracks.iter().enumerate() {
            let last = t[t.len() - 1];
            let gap = frame - last.frame;
            if gap == 0 || gap > s.max_missed_frames + 1 {
                continue;
            }
            let (px, py) = match t.len() {
                1 => (last.x_px, last.y_px),
                n => {
                    let p = t[n - 2];
                    let df = (last.frame - p.frame) as f64;
                    let k = gap as f64 / df;
                    (last.x_px + (last.x_px - p.x_px) * k, last.y_px + (last.y_px - p.y_px) * k)
                }
            };
            for (di, d) in dets.iter().enumerate() {
                let dist = (d.x_px - px).hypot(d.y_px - py);
                if dist <= s.max_link_px {
                    pairs.push((dist, ti, di));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut track_used = vec![false; self.tracks.len()];
        let mut det_used = vec![false; dets.len()];
        for (_, ti, di) in pairs {
            if !track_used[ti] && !det_used[di] {
                track_used[ti] = true;
                det_used[di] = true;
                self.tracks[ti].push(dets[di]);
            }
        }
        for (di, d) in dets.iter().enumerate() {
            if !det_used[di] {
                self.tracks.push(vec![*d]);
            }
        }
    }

    /// Judge every track by the splash rule; `last_frame` is the recording's last frame.
    /// Objects first seen before `impact_frame` (one frame's slack) were not ejected by the
    /// impact: a label fading, a satellite of the drop's pinch-off.
    pub fn finish(
        self,
        last_frame: usize,
        impact_frame: Option<usize>,
        s: &EjectaSettings,
        m_per_px: f64,
    ) -> Vec<EjectaTrack> {
        self.tracks
            .into_iter()
            .enumerate()
            .map(|(i, points)| {
                let before = impact_frame.is_some_and(|k| points[0].frame + 1 < k);
                let mut t = judge(i + 1, points, last_frame, s, m_per_px);
                if before && t.ejected {
                    t.ejected = false;
                    t.reason = "seen before the impact";
                }
                t
            })
            .collect()
    }
}

fn judge(
    id: usize,
    points: Vec<Detection>,
    last_frame: usize,
    s: &EjectaSettings,
    m_per_px: f64,
) -> EjectaTrack {
    let (first, last) = (points[0], points[points.len() - 1]);
    let departure = last.distance_px - first.distance_px;
    let ended_early = last.frame + s.max_missed_frames < last_frame;
    // Its own motion in the frame, not only relative to the (moving) drop.
    let travel = points.iter().map(|p| (p.x_px - first.x_px).hypot(p.y_px - first.y_px)).fold(0.0, f64::max);
    let (ejected, reason) = if points.len() < s.min_frames {
        (false, "seen in too few frames")
    } else if travel < s.min_departure_px {
        (false, "does not move (a fixed object: dust, a label, a needle)")
    } else if points.iter().map(|p| p.gap_px).fold(0.0, f64::max) < s.min_departure_px {
        // Never clear of the drop's bounding box: a piece of the drop's own image (a dark
        // patch inside its bright centre), not something that left it.
        (false, "never clear of the drop")
    } else if departure < s.min_departure_px {
        (false, "not moving away from the drop")
    } else if ended_early && last.gap_px <= s.return_gap_px {
        (false, "came back to the drop")
    } else {
        (true, "separated, moving away, not back")
    };
    let (vx, vy) = velocity(&points);
    let (vx_m_s, vy_up_m_s) = (vx * m_per_px, -vy * m_per_px);
    EjectaTrack {
        id,
        points,
        ejected,
        reason,
        vx_m_s,
        vy_up_m_s,
        speed_m_s: vx_m_s.hypot(vy_up_m_s),
        direction_deg: vy_up_m_s.atan2(vx_m_s).to_degrees(),
    }
}

/// Straight-line fit of x(t) and y(t) (px/s); 0 for a single point.
fn velocity(p: &[Detection]) -> (f64, f64) {
    let n = p.len() as f64;
    if p.len() < 2 {
        return (0.0, 0.0);
    }
    let tm = p.iter().map(|d| d.time_s).sum::<f64>() / n;
    let xm = p.iter().map(|d| d.x_px).sum::<f64>() / n;
    let ym = p.iter().map(|d| d.y_px).sum::<f64>() / n;
    let stt: f64 = p.iter().map(|d| (d.time_s - tm).powi(2)).sum();
    if stt <= 0.0 {
        return (0.0, 0.0);
    }
    let stx: f64 = p.iter().map(|d| (d.time_s - tm) * (d.x_px - xm)).sum();
    let sty: f64 = p.iter().map(|d| (d.time_s - tm) * (d.y_px - ym)).sum();
    (stx / stt, sty / stt)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(frame: usize, x: f64, y: f64, drop_x: f64) -> Detection {
        let distance_px = (x - drop_x).abs().hypot(y - 50.0);
        Detection {
            frame,
            time_s: frame as f64 * 1e-3,
            x_px: x,
            y_px: y,
            area_px: 9,
            distance_px,
            gap_px: distance_px - 10.0,
        }
    }

    #[test]
    fn two_crossing_free_particles_link_and_a_returning_one_is_not_ejected() {
        let s = EjectaSettings::default();
        let mut tr = EjectaTracker::new();
        for f in 0..6 {
            let k = f as f64;
            let mut d = vec![
                det(f, 60.0 + 5.0 * k, 50.0 - 2.0 * k, 50.0),
                det(f, 40.0 - 6.0 * k, 50.0 - 1.0 * k, 50.0),
            ];
            // A third object that goes out and back into the drop, gone after frame 3.
            if f < 4 {
                let x = 50.0 + if f < 2 { 12.0 + 3.0 * k } else { 18.0 - 4.0 * (k - 1.0) };
                d.push(det(f, x, 80.0, 50.0));
            }
            tr.push(f, &d, &s);
        }
        let tracks = tr.finish(9, Some(0), &s, 1e-5);
        let ejected: Vec<_> = tracks.iter().filter(|t| t.ejected).collect();
        assert_eq!(ejected.len(), 2, "{tracks:#?}");
        let right = ejected.iter().find(|t| t.vx_m_s > 0.0).unwrap();
        assert!((right.vx_m_s - 5.0 * 1e-5 / 1e-3).abs() < 1e-9);
        assert!((right.vy_up_m_s - 2.0 * 1e-5 / 1e-3).abs() < 1e-9);
        assert!(tracks.iter().any(|t| !t.ejected));
    }
}
