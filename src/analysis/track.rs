//! Droplet tracking: the main drop in each frame, linked from frame to frame, with its sub-pixel
//! centre of mass.
//!
//! The centre of mass is the area-weighted centroid of the drop's pixels, holes filled (default),
//! or the darkness-weighted one ([`CentroidMode::Intensity`]). Pixel centres are at integer
//! coordinates: (0, 0) is the centre of the top-left pixel, y points down. A centre of mass is
//! not trusted while the drop touches the frame's edge, since part of it is then outside.

use super::segment::{Component, Silhouette};
use serde::{Deserialize, Serialize};

/// How the drop's centre of mass is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum CentroidMode {
    /// Every pixel of the drop (holes filled) counts the same: robust to bright specular spots.
    #[default]
    Area,
    /// Pixels weighted by their relative darkness: follows soft edges, but bright spots inside
    /// the drop pull it.
    Intensity,
}

/// The main drop in one frame. Two observations are equal when their pixels are (area, centre,
/// box and flags): a held picture re-encoded with palette noise moves the sub-pixel edges a
/// little but is the same picture.
#[derive(Debug, Clone, Serialize)]
pub struct DropObservation {
    /// Area (px), holes filled.
    pub area_px: u64,
    /// Centre of mass x (px).
    pub com_x_px: f64,
    /// Centre of mass y (px, down).
    pub com_y_px: f64,
    /// Bounding box, inclusive: left, top, right, bottom (px).
    pub bbox: [u32; 4],
    /// Cut by the frame edge.
    pub touches_edge: bool,
    /// Reaching the plate (side views).
    pub touches_plate: bool,
    /// Whether the centre of mass can be trusted (not cut by the edge).
    pub trusted: bool,
    /// Horizontal extent with sub-pixel edges (px).
    pub extent_px: f64,
    /// Volume of the outline as a body of revolution about the vertical (px³).
    pub volume_px3: f64,
    /// Side views: the wetted width at the plate line (px), 0 when the drop does not touch it.
    pub contact_width_px: f64,
    /// The centre of the outline's volume, y (px, down): the centre of mass of a body of
    /// revolution about the vertical.
    pub volume_centre_y_px: f64,
}

impl PartialEq for DropObservation {
    fn eq(&self, o: &Self) -> bool {
        self.area_px == o.area_px
            && self.com_x_px == o.com_x_px
            && self.com_y_px == o.com_y_px
            && self.bbox == o.bbox
            && self.touches_edge == o.touches_edge
            && self.touches_plate == o.touches_plate
            && self.trusted == o.trusted
    }
}

/// Tracks of the large objects (drops, fragments, labels) through the recording, each a list of
/// (frame, component index).
///
/// Components of at least `min_area_px` are linked from frame to frame: each track is moved on
/// by its last velocity and takes the nearest unclaimed component within its gate (its own size,
/// and at least [`MIN_GATE_PX`]) whose area is within a factor [`MAX_AREA_RATIO`] of its last
/// one (any area while either is cut by the frame's edge, as a drop entering the frame grows).
/// The nearest pairs are linked first; a component no track takes starts a track of its own. A
/// track may go unseen for [`MAX_MISSED_FRAMES`] frames. So a drop is never swapped for a
/// satellite or a fragment: those are tracks of their own.
/// Frames marked in `skip` (held copies of the frame before) are passed over: they neither show
/// an object nor count as frames it went unseen in.
pub fn link_objects(comps: &[Vec<Component>], skip: &[bool], min_area_px: u64) -> Vec<Vec<(usize, usize)>> {
    // Frames counted without the skipped ones.
    let live: Vec<usize> = skip
        .iter()
        .scan(0usize, |k, &s| {
            let r = *k;
            *k += !s as usize;
            Some(r)
        })
        .collect();
    let mut tracks: Vec<Vec<(usize, usize)>> = Vec::new();
    for (f, frame) in comps.iter().enumerate() {
        if skip[f] {
            continue;
        }
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (ti, t) in tracks.iter().enumerate() {
            let &(lf, li) = t.last().expect("tracks are never empty");
            if live[f] - live[lf] > MAX_MISSED_FRAMES + 1 {
                continue;
            }
            let last = &comps[lf][li];
            let (vx, vy) = match t.len() {
                n if n >= 2 => {
                    let (pf, pi) = t[n - 2];
                    let p = &comps[pf][pi];
                    let df = (live[lf] - live[pf]) as f64;
                    ((last.centroid_x_px - p.centroid_x_px) / df, (last.centroid_y_px - p.centroid_y_px) / df)
                }
                _ => (0.0, 0.0),
            };
            let df = (live[f] - live[lf]) as f64;
            let (px, py) = (last.centroid_x_px + vx * df, last.centroid_y_px + vy * df);
            let size = (last.bbox[2] - last.bbox[0]).max(last.bbox[3] - last.bbox[1]) as f64 + 1.0;
            let gate = size.max(MIN_GATE_PX) + vx.hypot(vy) * df;
            for (ci, c) in frame.iter().enumerate() {
                if c.area_px < min_area_px {
                    continue;
                }
                let ratio = c.area_px.max(last.area_px) as f64 / c.area_px.min(last.area_px).max(1) as f64;
                if ratio > MAX_AREA_RATIO && !c.touches_edge && !last.touches_edge {
                    continue;
                }
                let d = (c.centroid_x_px - px).hypot(c.centroid_y_px - py);
                if d <= gate {
                    pairs.push((d, ti, ci));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut track_used = vec![false; tracks.len()];
        let mut comp_used = vec![false; frame.len()];
        for (_, ti, ci) in pairs {
            if !track_used[ti] && !comp_used[ci] {
                track_used[ti] = true;
                comp_used[ci] = true;
                tracks[ti].push((f, ci));
            }
        }
        for (ci, c) in frame.iter().enumerate() {
            if !comp_used[ci] && c.area_px >= min_area_px {
                tracks.push(vec![(f, ci)]);
            }
        }
    }
    tracks
}

/// Smallest gate when linking a large object (px).
pub const MIN_GATE_PX: f64 = 30.0;
/// Largest change of area between linked frames of an object not cut by the edge.
pub const MAX_AREA_RATIO: f64 = 4.0;
/// Frames an object may go unseen and its track still be continued.
pub const MAX_MISSED_FRAMES: usize = 2;

/// The observation of a component picked as the drop, with the centre of mass `com` and its
/// sub-pixel outline `outline`.
pub fn observe(c: &Component, com: (f64, f64), outline: &Silhouette) -> DropObservation {
    DropObservation {
        area_px: c.area_px,
        com_x_px: com.0,
        com_y_px: com.1,
        bbox: c.bbox,
        touches_edge: c.touches_edge,
        touches_plate: c.touches_plate,
        trusted: !c.touches_edge,
        extent_px: outline.extent_px,
        volume_px3: outline.volume_px3,
        contact_width_px: if c.touches_plate { outline.lowest_row_width_px } else { 0.0 },
        volume_centre_y_px: outline.volume_centre_y_px,
    }
}
