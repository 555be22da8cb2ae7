//! Segmentation: background, threshold, hole filling, specks, the plate line, connected
//! components with area, centroid and bounding box.
//!
//! The picture is a backlit shadowgraph, so objects are darker than the background. Each pixel's
//! **relative darkness** d = (B − I) / B against a background B (the scene without the drop,
//! [`super::background`]) is the fraction of light the objects take away: it does not depend on how brightly
//! that part of the frame is lit, so uneven illumination and a static dust spot (both part of B)
//! drop out. A pixel is foreground when d ≥ T. Since T is one number per video, the test is done
//! as I < ⌊B (1 − T)⌋ + 1 against a precomputed cut-off image: one comparison per pixel; a
//! cut-off of 0 (a pixel outside the region of interest, or one the backlight leaves unlit)
//! is never foreground.
//!
//! Components are found on row runs (union–find over runs, 8-connected), which costs a few
//! operations per pixel plus a little per run, and their statistics come from the runs in closed
//! form. Holes (bright specular spots inside a dark drop) are the background regions, 4-connected,
//! that touch neither the frame edge nor the plate; they are filled into the component around
//! them. imageproc's labelling returns no statistics and its Otsu works on 8 bits only, so both
//! are written here.
//!
//! Coordinates: pixel centres at integers, (0, 0) the centre of the top-left pixel, y down.

use super::select::{mad_sigma, median_abs_deviation, nth_smallest};
use crate::union_find::UnionFind;
use crate::video::Frame;
use rayon::prelude::*;

/// Number of bins of the darkness histogram: the full 16 bits.
pub const DARKNESS_BINS: usize = 65536;

/// A horizontal run of foreground pixels `x0..x1` (x1 exclusive) in row `y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Run {
    /// Row.
    pub y: u32,
    /// First column.
    pub x0: u32,
    /// One past the last column.
    pub x1: u32,
}

/// A connected component, holes filled.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Area (pixels), holes included.
    pub area_px: u64,
    /// Area-weighted centroid x (px, pixel-centre convention).
    pub centroid_x_px: f64,
    /// Area-weighted centroid y (px, pixel-centre convention, y down).
    pub centroid_y_px: f64,
    /// Bounding box, inclusive: left, top, right, bottom (px).
    pub bbox: [u32; 4],
    /// Whether it touches the frame's edge (its centre of mass is then not to be trusted). The
    /// plate line is not an edge.
    pub touches_edge: bool,
    /// Whether it reaches the plate (side views): its lowest row is the last row above the plate
    /// or the one before.
    pub touches_plate: bool,
    /// Its pixels as runs, holes included, sorted by row.
    pub runs: Vec<Run>,
}

impl Component {
    /// Whether pixel (x, y) belongs to it.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        self.runs.iter().any(|r| r.y == y && r.x0 <= x && x < r.x1)
    }
}

/// A component's outline with sub-pixel edges ([`Segmenter::silhouette`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Silhouette {
    /// Horizontal extent: the rightmost edge minus the leftmost, over all rows (px).
    pub extent_px: f64,
    /// Leftmost edge (px, pixel-centre convention).
    pub left_px: f64,
    /// Rightmost edge (px).
    pub right_px: f64,
    /// Volume of the outline turned about a vertical axis: Σ over rows of π (w/2)² (px³).
    pub volume_px3: f64,
    /// Width of the lowest row (px): in side views, the wetted width at the plate line while the
    /// drop touches it.
    pub lowest_row_width_px: f64,
    /// Height of the centre of the outline's volume (px, down): each row weighted by its width
    /// squared, the centre of mass of a body of revolution. It follows an oscillating drop's
    /// flight where the area centroid wobbles.
    pub volume_centre_y_px: f64,
}

/// One row's leftmost and rightmost pixels of a component.
struct RowWidth {
    y: u32,
    left: u32,
    right: u32,
}

/// How a frame is cut into objects; built once per video.
#[derive(Debug, Clone)]
pub struct Segmenter {
    width: u32,
    height: u32,
    /// Rows analysed: 0..rows (above the plate in side views, all rows otherwise).
    rows: u32,
    /// Background brightness per pixel.
    background: Vec<f32>,
    /// Below this background level a pixel is unlit ([`lit_floor_of`]).
    lit_floor: f32,
    /// Foreground where the grey value is below this (exclusive, so that 0 means never: a pixel
    /// outside the region of interest, or one the background leaves unlit).
    cutoff: Vec<u16>,
    /// The region analysed (within rows `0..rows`); its border is the frame's edge for
    /// [`Component::touches_edge`].
    roi: Roi,
    /// Relative darkness threshold T.
    threshold: f64,
    /// Components smaller than this are specks and dropped.
    min_area_px: u64,
}

impl Segmenter {
    /// A segmenter for frames of `width` × `height`, with `background` (per pixel, grey levels),
    /// analysing rows `0..rows`, foreground where the relative darkness reaches `threshold`, and
    /// components below `min_area_px` dropped.
    pub fn new(
        width: u32,
        height: u32,
        rows: u32,
        background: Vec<f32>,
        threshold: f64,
        min_area_px: u64,
    ) -> Self {
        assert_eq!(background.len(), width as usize * height as usize);
        let floor = lit_floor_of(&background);
        let cutoff = cutoffs(&background, floor, threshold);
        let roi = Roi { x0: 0, y0: 0, x1: width, y1: height };
        Segmenter {
            width,
            height,
            rows: rows.min(height),
            background,
            lit_floor: floor,
            cutoff,
            roi,
            threshold,
            min_area_px,
        }
    }

    /// The same segmenter (background, rows, region) with another threshold and smallest area.
    pub fn with_threshold(self, threshold: f64, min_area_px: u64) -> Self {
        let roi = self.roi;
        let cutoff = cutoffs(&self.background, self.lit_floor, threshold);
        Segmenter { cutoff, threshold, min_area_px, ..self }.with_roi(roi)
    }

    /// The same segmenter restricted to `roi` (clipped to the frame): pixels outside are never
    /// foreground and an object reaching the region's border counts as cut by the edge.
    pub fn with_roi(mut self, roi: Roi) -> Self {
        let roi = Roi {
            x0: roi.x0.min(self.width),
            y0: roi.y0.min(self.height),
            x1: roi.x1.min(self.width),
            y1: roi.y1.min(self.height),
        };
        let w = self.width as usize;
        for (y, row) in self.cutoff.chunks_mut(w).enumerate() {
            let y = y as u32;
            if y < roi.y0 || y >= roi.y1 || roi.x0 >= roi.x1 {
                row.fill(0);
            } else {
                row[..roi.x0 as usize].fill(0);
                row[roi.x1 as usize..].fill(0);
            }
        }
        self.roi = roi;
        self
    }

    /// The region analysed.
    pub fn roi(&self) -> Roi {
        self.roi
    }

    /// Whether pixel `i` (row-major) can ever be foreground: lit and inside the region.
    pub fn analysed(&self, i: usize) -> bool {
        self.cutoff[i] > 0
    }

    /// The relative darkness threshold T.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// Rows analysed (0..rows).
    pub fn rows(&self) -> u32 {
        self.rows
    }

    /// The background (grey levels, row-major).
    pub fn background(&self) -> &[f32] {
        &self.background
    }

    /// Relative darkness of pixel `i` (row-major) with grey value `v`.
    pub fn darkness(&self, i: usize, v: u16) -> f64 {
        let b = self.background[i] as f64;
        if b <= 0.0 {
            0.0
        } else {
            (b - v as f64) / b
        }
    }

    /// The components of a frame, largest first.
    pub fn segment(&self, frame: &Frame) -> Vec<Component> {
        assert_eq!((frame.width(), frame.height()), (self.width, self.height), "frame size");
        let w = self.width as usize;
        let px = frame.as_raw();
        let mut runs: Vec<Run> = Vec::new();
        let mut row_start: Vec<usize> = Vec::with_capacity(self.rows as usize + 1);
        let mut mask = vec![0u8; w];
        for y in 0..self.rows as usize {
            row_start.push(runs.len());
            let (row, cut) = (&px[y * w..(y + 1) * w], &self.cutoff[y * w..(y + 1) * w]);
            // A branch-free comparison the compiler vectorises, then a scan that skips empty
            // stretches eight pixels at a time.
            for ((m, &v), &c) in mask.iter_mut().zip(row).zip(cut) {
                *m = (v < c) as u8;
            }
            scan_runs(&mask, y as u32, &mut runs);
        }
        row_start.push(runs.len());
        self.label(runs, &row_start)
    }

    fn label(&self, runs: Vec<Run>, row_start: &[usize]) -> Vec<Component> {
        let n = runs.len();
        if n == 0 {
            return Vec::new();
        }
        let mut uf = UnionFind::new(n);
        // 8-connectivity between consecutive rows: runs overlap or touch diagonally.
        for y in 1..self.rows as usize {
            let (prev, cur) = (row_start[y - 1]..row_start[y], row_start[y]..row_start[y + 1]);
            let mut j = prev.start;
            for i in cur {
                let r = runs[i];
                while j < prev.end && runs[j].x1 < r.x0 {
                    j += 1;
                }
                let mut k = j;
                while k < prev.end && runs[k].x0 <= r.x1 {
                    uf.union(i, k);
                    k += 1;
                }
            }
        }
        // Holes: background gaps between runs, 4-connected, touching no edge and not the plate.
        let holes = self.holes(&runs, row_start);
        // Filling a hole joins everything around and inside it into one component, as filling
        // and then labelling would.
        let mut region_run: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        for h in &holes {
            uf.union(h.left, h.right);
            let first = *region_run.entry(h.region).or_insert(h.left);
            uf.union(first, h.left);
        }
        let mut by_root: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
        let mut groups: Vec<Vec<Run>> = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            let root = uf.find(i);
            let g = *by_root.entry(root).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[g].push(*r);
        }
        for h in holes {
            let g = by_root[&uf.find(h.left)];
            groups[g].push(h.run);
        }
        let mut comps: Vec<Component> = groups
            .into_iter()
            .filter_map(|mut runs| {
                runs.sort_by_key(|r| (r.y, r.x0));
                // A filled hole sits between two runs of its row: join them into one.
                runs.dedup_by(|next, prev| {
                    let join = next.y == prev.y && next.x0 == prev.x1;
                    if join {
                        prev.x1 = next.x1;
                    }
                    join
                });
                let c = self.stats(runs);
                (c.area_px >= self.min_area_px).then_some(c)
            })
            .collect();
        comps.sort_by(|a, b| b.area_px.cmp(&a.area_px).then(a.bbox.cmp(&b.bbox)));
        comps
    }

    /// The hole runs, each with the foreground runs to its left and right and its region.
    fn holes(&self, runs: &[Run], row_start: &[usize]) -> Vec<Hole> {
        // Gaps strictly between two runs of a row (gaps reaching the frame edge are outside).
        let mut gaps: Vec<(usize, Run)> = Vec::new();
        let mut gap_start = Vec::with_capacity(row_start.len());
        for y in 0..self.rows as usize {
            gap_start.push(gaps.len());
            for i in row_start[y]..row_start[y + 1].saturating_sub(1) {
                let (a, b) = (runs[i], runs[i + 1]);
                if b.x0 > a.x1 {
                    gaps.push((i, Run { y: y as u32, x0: a.x1, x1: b.x0 }));
                }
            }
        }
        gap_start.push(gaps.len());
        if gaps.is_empty() {
            return Vec::new();
        }
        let mut uf = UnionFind::new(gaps.len());
        let mut open = vec![false; gaps.len()];
        // A gap is open (outside) when the row above or below has background over any of its
        // columns that is not another gap: i.e. a stretch reaching the edge. Track it by
        // checking coverage of the neighbouring row's gaps.
        for y in 0..self.rows as usize {
            let cur = gap_start[y]..gap_start[y + 1];
            for ny in [y.wrapping_sub(1), y + 1] {
                if ny >= self.rows as usize {
                    // The frame's top or bottom edge is open; the plate below the last analysed
                    // row closes a gap (a drop's bright centre that reaches the contact line
                    // is still inside the drop).
                    if ny != self.rows as usize || self.rows == self.height {
                        for g in cur.clone() {
                            open[g] = true;
                        }
                    }
                    continue;
                }
                let nbr = gap_start[ny]..gap_start[ny + 1];
                let nruns = &runs[row_start[ny]..row_start[ny + 1]];
                for g in cur.clone() {
                    let r = gaps[g].1;
                    // Columns of r in row ny that are background: not covered by runs of ny.
                    let covered: u32 =
                        nruns.iter().map(|q| q.x1.min(r.x1).saturating_sub(q.x0.max(r.x0))).sum();
                    let background = (r.x1 - r.x0) - covered;
                    let in_gaps: u32 = nbr
                        .clone()
                        .map(|h| {
                            let q = gaps[h].1;
                            let ov = q.x1.min(r.x1).saturating_sub(q.x0.max(r.x0));
                            if ov > 0 {
                                uf.union(g, h);
                            }
                            ov
                        })
                        .sum();
                    if background > in_gaps {
                        open[g] = true;
                    }
                }
            }
        }
        let mut open_root = vec![false; gaps.len()];
        for (g, &o) in open.iter().enumerate() {
            if o {
                open_root[uf.find(g)] = true;
            }
        }
        let mut holes = Vec::new();
        for (g, (left, run)) in gaps.into_iter().enumerate() {
            let region = uf.find(g);
            if !open_root[region] {
                holes.push(Hole { left, right: left + 1, run, region });
            }
        }
        holes
    }

    fn stats(&self, runs: Vec<Run>) -> Component {
        let (mut area, mut sx, mut sy) = (0u64, 0f64, 0f64);
        let mut bbox = [u32::MAX, u32::MAX, 0, 0];
        for r in &runs {
            let n = (r.x1 - r.x0) as u64;
            area += n;
            // Σ x over x0..x1 = n (x0 + x1 − 1) / 2.
            sx += n as f64 * (r.x0 as f64 + r.x1 as f64 - 1.0) / 2.0;
            sy += n as f64 * r.y as f64;
            bbox[0] = bbox[0].min(r.x0);
            bbox[1] = bbox[1].min(r.y);
            bbox[2] = bbox[2].max(r.x1 - 1);
            bbox[3] = bbox[3].max(r.y);
        }
        // Within one pixel row of the plate: a drop that bounces at once may never fill the last row.
        let touches_plate = self.rows < self.height && bbox[3] + 2 >= self.rows;
        let roi = self.roi;
        let touches_edge = bbox[0] <= roi.x0
            || bbox[1] <= roi.y0
            || bbox[2] + 1 >= roi.x1
            || (roi.y1 <= self.rows && bbox[3] + 1 >= roi.y1)
            || (self.rows == self.height && bbox[3] + 1 == self.height);
        Component {
            area_px: area,
            centroid_x_px: sx / area as f64,
            centroid_y_px: sy / area as f64,
            bbox,
            touches_edge,
            touches_plate,
            runs,
        }
    }

    /// Darkness-weighted centroid of a component: Σ d·x / Σ d over its pixels (d clamped to
    /// [0, 1]), an option for drops with soft, partly transparent edges.
    pub fn weighted_centroid(&self, frame: &Frame, c: &Component) -> (f64, f64) {
        let w = self.width as usize;
        let px = frame.as_raw();
        let (mut s, mut sx, mut sy) = (0f64, 0f64, 0f64);
        for r in &c.runs {
            for x in r.x0..r.x1 {
                let i = r.y as usize * w + x as usize;
                let d = self.darkness(i, px[i]).clamp(0.0, 1.0);
                s += d;
                sx += d * x as f64;
                sy += d * r.y as f64;
            }
        }
        if s > 0.0 {
            (sx / s, sy / s)
        } else {
            (c.centroid_x_px, c.centroid_y_px)
        }
    }

    /// The drop's outline with sub-pixel edges: in each row of `c`, its leftmost and rightmost
    /// edges where the relative darkness crosses the threshold, interpolated linearly between the
    /// last pixel inside and the first outside (a threshold near half the drop's contrast, as
    /// Otsu's is, puts the crossing on the true edge of a blurred outline).
    pub fn silhouette(&self, frame: &Frame, c: &Component) -> Silhouette {
        let w = self.width as usize;
        let px = frame.as_raw();
        let t = self.threshold;
        let d = |x: u32, y: u32| {
            let i = y as usize * w + x as usize;
            self.darkness(i, px[i])
        };
        // How far past the last pixel inside (at `x_in`) the threshold is crossed towards `x_out`.
        let past = |x_in: u32, x_out: Option<u32>, y: u32| -> f64 {
            let d_in = d(x_in, y);
            match x_out.filter(|&x| self.analysed(y as usize * w + x as usize)) {
                Some(x_out) => {
                    let d_out = d(x_out, y);
                    if d_in > d_out {
                        ((d_in - t) / (d_in - d_out)).clamp(0.0, 1.0)
                    } else {
                        0.5
                    }
                }
                None => 0.5,
            }
        };
        let mut rows: Vec<RowWidth> = Vec::new();
        for r in &c.runs {
            match rows.last_mut() {
                Some(last) if last.y == r.y => {
                    last.left = last.left.min(r.x0);
                    last.right = last.right.max(r.x1 - 1);
                }
                _ => rows.push(RowWidth { y: r.y, left: r.x0, right: r.x1 - 1 }),
            }
        }
        let (mut min_left, mut max_right, mut volume) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        let (mut lowest_width, mut sy) = (0.0, 0.0);
        for r in &rows {
            let left = r.left as f64 - past(r.left, r.left.checked_sub(1), r.y);
            let right_out = (r.right + 1 < self.width).then_some(r.right + 1);
            let right = r.right as f64 + past(r.right, right_out, r.y);
            let width = right - left;
            min_left = min_left.min(left);
            max_right = max_right.max(right);
            // A body of revolution about the vertical: each row a disc one pixel thick.
            volume += std::f64::consts::PI * width * width / 4.0;
            sy += std::f64::consts::PI * width * width / 4.0 * r.y as f64;
            lowest_width = width;
        }
        Silhouette {
            extent_px: (max_right - min_left).max(0.0),
            left_px: min_left,
            right_px: max_right,
            volume_px3: volume,
            lowest_row_width_px: lowest_width,
            volume_centre_y_px: if volume > 0.0 { sy / volume } else { c.centroid_y_px },
        }
    }

    /// Number of pixels of a component at least `darkness` dark (bottom views: the footprint).
    pub fn count_darker(&self, frame: &Frame, c: &Component, darkness: f64) -> u64 {
        let w = self.width as usize;
        let px = frame.as_raw();
        let mut n = 0;
        for r in &c.runs {
            for x in r.x0..r.x1 {
                let i = r.y as usize * w + x as usize;
                n += (self.darkness(i, px[i]) >= darkness) as u64;
            }
        }
        n
    }

    /// Add the relative darkness of the analysed rows of `frame` to a 16-bit histogram
    /// (negative darkness, brighter than the background, counts as 0).
    pub fn add_to_histogram(&self, frame: &Frame, hist: &mut [u64]) {
        let n = self.width as usize * self.rows as usize;
        assert_eq!(hist.len(), DARKNESS_BINS);
        // The bins first, a block at a time (a loop the compiler vectorises), then the counts
        // into two tables taking alternate pixels: neighbouring pixels mostly share a bin (most
        // are background, darkness 0), and one table would wait on its own last increment.
        const BLOCK: usize = 1024;
        let mut bins = [0u32; BLOCK];
        // One slot past the bins counts the pixels outside the analysed region.
        let mut even = vec![0u32; DARKNESS_BINS + 1];
        let mut odd = vec![0u32; DARKNESS_BINS + 1];
        let (px, bg, cut) = (&frame.as_raw()[..n], &self.background[..n], &self.cutoff[..n]);
        for start in (0..n).step_by(BLOCK) {
            let end = (start + BLOCK).min(n);
            let len = end - start;
            for (((o, &v), &b), &c) in
                bins[..len].iter_mut().zip(&px[start..end]).zip(&bg[start..end]).zip(&cut[start..end])
            {
                // clamp(d, 0, 1) · 65535 written as a clamp of the product (the same values, NaN
                // from an unlit pixel going to 0 as before), then rounded half away from zero as
                // f32::round does, in float arithmetic the compiler vectorises (the saturating
                // float-to-int cast and round's libm call keep it scalar): adding 2²³ rounds to
                // an integer (ties to even), which gives ⌊x⌋ exactly, x − ⌊x⌋ is exact, and the
                // integer is then read from the bits of 2²³ + bin.
                // Not f32::clamp: it keeps a NaN, which max sends to 0.
                #[allow(clippy::manual_clamp)]
                let x = ((b - v as f32) / b * 65535.0).max(0.0).min(65535.0);
                let r = (x + TWO_23) - TWO_23;
                let floor = if r > x { r - 1.0 } else { r };
                let bin = floor + if x - floor >= 0.5 { 1.0 } else { 0.0 };
                let k = (bin + TWO_23).to_bits() - TWO_23.to_bits();
                *o = if c > 0 { k } else { DARKNESS_BINS as u32 };
            }
            let mut pairs = bins[..len].chunks_exact(2);
            for p in &mut pairs {
                even[p[0] as usize] += 1;
                odd[p[1] as usize] += 1;
            }
            if let [k] = pairs.remainder() {
                even[*k as usize] += 1;
            }
        }
        // A frame holds fewer than 2³² pixels, so the u32 tables cannot overflow.
        for ((h, &e), &o) in hist.iter_mut().zip(&even).zip(&odd) {
            *h += (e + o) as u64;
        }
    }
}

/// The cut-off image: foreground below ⌊b (1 − T)⌋ + 1, never (0) where the background is unlit.
fn cutoffs(background: &[f32], floor: f32, threshold: f64) -> Vec<u16> {
    background
        .par_iter()
        .map(|&b| {
            // A pixel the backlight leaves (almost) unlit, such as an opaque plate's rough
            // top edge, can never show a drop: its darkness is noise over nothing.
            if b < floor {
                0
            } else {
                // ⌊x⌋ + 1 clamped to u16, x = b (1 − T): for x ≥ 0 the integer cast
                // truncates, which is ⌊x⌋, without f64::floor's libm call; below (or NaN)
                // the clamp gives 0.
                let x = b as f64 * (1.0 - threshold);
                if x >= 0.0 {
                    (x as u64 + 1).min(u16::MAX as u64) as u16
                } else {
                    0
                }
            }
        })
        .collect()
}

/// Otsu's threshold of a histogram of any length (here 65536 bins, full bit depth): the bin k
/// that maximises the between-class variance of {< k} and {≥ k}. Returns 0 for an empty or
/// one-valued histogram.
pub fn otsu_level(hist: &[u64]) -> usize {
    let total: f64 = hist.iter().map(|&c| c as f64).sum();
    if total == 0.0 {
        return 0;
    }
    let sum_all: f64 = hist.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum();
    let (mut w0, mut sum0) = (0f64, 0f64);
    let (mut best, mut best_k) = (-1f64, 0usize);
    for k in 1..hist.len() {
        // An empty bin leaves both classes as they were, so the variance as it was, which
        // never beats the best so far: skipped (most of the 65536 bins are empty).
        if k > 1 && hist[k - 1] == 0 {
            continue;
        }
        // Class 0 is bins 0..k.
        w0 += hist[k - 1] as f64;
        sum0 += (k - 1) as f64 * hist[k - 1] as f64;
        let w1 = total - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (sum0 / w0, (sum_all - sum0) / w1);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if between > best {
            best = between;
            best_k = k;
        }
    }
    best_k
}

/// Append the runs of ones in `mask` (row `y`).
fn scan_runs(mask: &[u8], y: u32, runs: &mut Vec<Run>) {
    let n = mask.len();
    let mut x = 0;
    while x < n {
        // Skip eight background pixels at a time.
        while x + 8 <= n && u64::from_ne_bytes(mask[x..x + 8].try_into().unwrap()) == 0 {
            x += 8;
        }
        while x < n && mask[x] == 0 {
            x += 1;
        }
        if x >= n {
            break;
        }
        let start = x;
        while x < n && mask[x] != 0 {
            x += 1;
        }
        runs.push(Run { y, x0: start as u32, x1: x as u32 });
    }
}

/// A region of interest: columns `x0..x1` and rows `y0..y1` (pixels, ends excluded, as in a
/// Python slice).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Roi {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl std::str::FromStr for Roi {
    type Err = String;

    /// `X0,Y0,X1,Y1`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let v: Vec<u32> = s
            .split(',')
            .map(|p| p.trim().parse::<u32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("expected X0,Y0,X1,Y1 as four whole pixel numbers, got {s:?}"))?;
        match v[..] {
            [x0, y0, x1, y1] if x1 > x0 && y1 > y0 => Ok(Roi { x0, y0, x1, y1 }),
            [_, _, _, _] => Err(format!("expected X0 < X1 and Y0 < Y1 (ends excluded), got {s:?}")),
            _ => Err(format!("expected four numbers X0,Y0,X1,Y1, got {s:?}")),
        }
    }
}

/// Fraction of the background's bright level below which a pixel counts as unlit.
const UNLIT_FRACTION: f32 = 0.1;

/// The grey level below which a background pixel is unlit: a tenth of its bright level (the
/// 90th percentile), and at least one grey level.
pub fn lit_floor_of(background: &[f32]) -> f32 {
    lit_floor_of_sampled(background.iter().step_by(lit_sample_step(background.len())).copied().collect())
}

/// [`lit_floor_of`] a frame: the same pixels sampled, so the same value.
pub fn lit_floor(frame: &Frame) -> f32 {
    let raw = frame.as_raw();
    lit_floor_of_sampled(raw.iter().step_by(lit_sample_step(raw.len())).map(|&p| p as f32).collect())
}

/// Every how many pixels the lit floor samples: about 100,000 pixels of any frame.
fn lit_sample_step(pixels: usize) -> usize {
    (pixels / 100_000).max(1)
}

/// [`lit_floor_of`] from its sample of the background.
fn lit_floor_of_sampled(v: Vec<f32>) -> f32 {
    if v.is_empty() {
        return 1.0;
    }
    let k = (v.len() - 1) * 9 / 10;
    let bright = nth_smallest(&v, k);
    (bright * UNLIT_FRACTION).max(1.0)
}

/// Per-pixel median of a few frames (the background). Needs at least one frame.
pub fn median_background<F: std::borrow::Borrow<Frame>>(frames: &[F]) -> Vec<f32> {
    assert!(!frames.is_empty());
    let raws: Vec<&[u16]> = frames.iter().map(|f| f.borrow().as_raw().as_slice()).collect();
    let m = raws.len();
    let network = sorting_network(m);
    let mut out = vec![0f32; raws[0].len()];
    // Pixels are independent: chunks of them in parallel (same values on any thread count).
    // Each chunk is sorted per pixel by a comparator network applied to whole rows of lanes,
    // min and max over many pixels at once, with no data-dependent branch (a background is
    // made of few frames, 9 by default, where a per-pixel sort spends its time mispredicting).
    out.par_chunks_mut(PIXELS_PER_TASK).enumerate().for_each(|(c, chunk)| {
        let mut rows = vec![0u16; m * LANES];
        for (b, block) in chunk.chunks_mut(LANES).enumerate() {
            let start = c * PIXELS_PER_TASK + b * LANES;
            let len = block.len();
            for (r, raw) in raws.iter().enumerate() {
                rows[r * LANES..r * LANES + len].copy_from_slice(&raw[start..start + len]);
            }
            for &(i, j) in &network {
                let (lo, hi) = rows.split_at_mut(j * LANES);
                for (a, b) in lo[i * LANES..(i + 1) * LANES].iter_mut().zip(&mut hi[..LANES]) {
                    let (x, y) = (*a, *b);
                    *a = x.min(y);
                    *b = x.max(y);
                }
            }
            let mid = &rows[(m / 2) * LANES..];
            if m % 2 == 1 {
                block.iter_mut().zip(mid).for_each(|(o, &v)| *o = v as f32);
            } else {
                let below = &rows[(m / 2 - 1) * LANES..];
                block
                    .iter_mut()
                    .zip(mid)
                    .zip(below)
                    .for_each(|((o, &v), &u)| *o = (u as f32 + v as f32) / 2.0);
            }
        }
    });
    out
}

/// Pixels per parallel task in the per-pixel passes over whole frames: large enough that
/// dispatch costs nothing beside the work, small enough that two threads share a frame evenly.
pub(crate) const PIXELS_PER_TASK: usize = 16_384;

/// 2²³: every f32 from it up to 2²⁴ is an integer.
const TWO_23: f32 = 8_388_608.0;

/// Pixels sorted side by side by [`median_background`]'s network.
const LANES: usize = 256;

/// The comparators (i, j), i < j, of Batcher's odd–even merge sort for `m` values, as pairs of
/// rows to put in order: the network for the next power of two with the comparators that touch
/// a row ≥ m left out (those rows would hold +∞, which a comparator never moves).
fn sorting_network(m: usize) -> Vec<(usize, usize)> {
    let n = m.next_power_of_two();
    let mut out = Vec::new();
    let mut p = 1;
    while p < n {
        let mut k = p;
        while k >= 1 {
            let mut j = k % p;
            while j + k < n {
                for i in 0..k.min(n - j - k) {
                    let (a, b) = (i + j, i + j + k);
                    if (a / (2 * p)) == (b / (2 * p)) && b < m {
                        out.push((a, b));
                    }
                }
                j += 2 * k;
            }
            k /= 2;
        }
        p *= 2;
    }
    out
}

/// Robust noise of the relative darkness, from two frames without objects: the MAD of their
/// relative difference, scaled to a standard deviation of one frame.
pub fn relative_noise(a: &Frame, b: &Frame, background: &[f32]) -> f64 {
    let mut d: Vec<f32> = a
        .as_raw()
        .par_iter()
        .zip(b.as_raw())
        .zip(background)
        .filter(|(_, &bg)| bg > 0.0)
        .map(|((&p, &q), &bg)| (p as f32 - q as f32) / bg)
        .collect();
    mad_sigma(&mut d) / std::f64::consts::SQRT_2
}

/// The noise of the difference of two frames without objects in units of √I (shot noise makes
/// the variance of a grey value proportional to it): MAD of (a − b)/√b, as a standard deviation.
pub fn shot_noise_scale(a: &Frame, b: &Frame) -> f32 {
    let mut z: Vec<f32> = a
        .as_raw()
        .par_iter()
        .zip(b.as_raw())
        .map(|(&p, &q)| (p as f32 - q as f32) / (q as f32).max(1.0).sqrt())
        .collect();
    // Never zero: a perfectly clean synthetic frame still has quantisation.
    (1.4826 * median_abs_deviation(&mut z)).max(0.05)
}

/// The plate line in a side view's background: the strongest bright-to-dark step between
/// consecutive rows, located to a fraction of a pixel from the integral of the step. Returns the
/// surface's y (px, pixel-centre convention: a surface on the edge between rows k−1 and k is at
/// k − 0.5) and the relative size of the step, or `None` when the frame is too small.
pub fn find_plate_line(background: &[f32], width: u32, height: u32) -> Option<(f64, f64)> {
    find_plate_line_in(background, width, height, 0, width)
}

/// [`find_plate_line`] over columns `x0..x1` only (a region of interest). Each row's brightness
/// is its median over those columns, so a rough or dusty edge, black pixels or one dark object
/// in a row do not move the line.
pub fn find_plate_line_in(
    background: &[f32],
    width: u32,
    height: u32,
    x0: u32,
    x1: u32,
) -> Option<(f64, f64)> {
    let (w, h) = (width as usize, height as usize);
    let (x0, x1) = (x0.min(width) as usize, x1.min(width) as usize);
    if h < 12 || x1 <= x0 {
        return None;
    }
    let profile: Vec<f64> = (0..h)
        .into_par_iter()
        .map_init(
            || Vec::with_capacity(x1 - x0),
            |row, y| {
                row.clear();
                row.extend_from_slice(&background[y * w + x0..y * w + x1]);
                let m = row.len() / 2;
                *row.select_nth_unstable_by(m, |a, b| a.total_cmp(b)).1 as f64
            },
        )
        .collect();
    let k = (4..h - 5).max_by(|&a, &b| {
        let (da, db) = (profile[a - 1] - profile[a], profile[b - 1] - profile[b]);
        da.total_cmp(&db)
    })?;
    let above = (profile[k - 4] + profile[k - 3]) / 2.0;
    let below = (profile[k + 3] + profile[k + 4]) / 2.0;
    if above <= below || above <= 0.0 {
        return None;
    }
    // The step's integral: rows k−2 .. k+2, each contributing the fraction of it that is above.
    let frac: f64 = (k - 2..=k + 2).map(|y| ((profile[y] - below) / (above - below)).clamp(0.0, 1.0)).sum();
    Some(((k - 2) as f64 - 0.5 + frac, (above - below) / above))
}

/// A run of an enclosed background region.
struct Hole {
    left: usize,
    right: usize,
    run: Run,
    region: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Every network sorts: by the 0–1 principle, all 2^m inputs of zeros and ones for m ≤ 16,
    /// and random values beyond.
    #[test]
    fn sorting_networks_sort() {
        for m in 1..=16usize {
            let net = sorting_network(m);
            for bits in 0u32..(1 << m) {
                let mut v: Vec<u8> = (0..m).map(|i| ((bits >> i) & 1) as u8).collect();
                for &(i, j) in &net {
                    if v[i] > v[j] {
                        v.swap(i, j);
                    }
                }
                assert!(v.windows(2).all(|w| w[0] <= w[1]), "m = {m}, input {bits:b}");
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for m in 17..=70usize {
            let net = sorting_network(m);
            for _ in 0..50 {
                let mut v: Vec<u16> = (0..m).map(|_| rng.random_range(0..40)).collect();
                let mut want = v.clone();
                want.sort();
                for &(i, j) in &net {
                    if v[i] > v[j] {
                        v.swap(i, j);
                    }
                }
                assert_eq!(v, want, "m = {m}");
            }
        }
    }

    /// The median background equals the per-pixel median of a full sort, for odd and even
    /// counts and a frame size that is no multiple of the lanes or the tasks.
    #[test]
    fn median_background_is_the_sorted_median() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (w, h) = (173u32, 131u32);
        for m in [1usize, 2, 3, 8, 9, 10, 31, 40] {
            let frames: Vec<Frame> = (0..m)
                .map(|_| {
                    Frame::from_raw(w, h, (0..w * h).map(|_| rng.random_range(0..4096)).collect()).unwrap()
                })
                .collect();
            let got = median_background(&frames);
            for (i, &g) in got.iter().enumerate() {
                let mut v: Vec<u16> = frames.iter().map(|f| f.as_raw()[i]).collect();
                v.sort();
                let want =
                    if m % 2 == 1 { v[m / 2] as f32 } else { (v[m / 2 - 1] as f32 + v[m / 2] as f32) / 2.0 };
                assert_eq!(g, want, "m = {m}, pixel {i}");
            }
        }
    }

    /// The histogram equals the one a plain loop with f32::round gives, ROI and rows included.
    #[test]
    fn darkness_histogram_matches_the_plain_loop() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (w, h, rows) = (97u32, 61u32, 50u32);
        let bg: Vec<f32> = (0..w * h).map(|_| rng.random_range(500.0..3000.0f32).round()).collect();
        let s = Segmenter::new(w, h, rows, bg.clone(), 0.3, 1).with_roi(Roi { x0: 5, y0: 3, x1: 90, y1: 58 });
        let frame = Frame::from_raw(w, h, (0..w * h).map(|_| rng.random_range(0..4000)).collect()).unwrap();
        let mut got = vec![0u64; DARKNESS_BINS];
        s.add_to_histogram(&frame, &mut got);
        let mut want = vec![0u64; DARKNESS_BINS];
        let n = (w * rows) as usize;
        for ((&c, &b), &v) in s.cutoff[..n].iter().zip(&bg[..n]).zip(&frame.as_raw()[..n]) {
            if c > 0 {
                let d = ((b - v as f32) / b).clamp(0.0, 1.0);
                want[(d * 65535.0).round() as usize] += 1;
            }
        }
        assert_eq!(got, want);
        assert!(want.iter().sum::<u64>() > 1000, "the test covers many pixels");
    }

    fn seg(w: u32, h: u32, rows: u32) -> Segmenter {
        Segmenter::new(w, h, rows, vec![1000.0; (w * h) as usize], 0.5, 1)
    }

    fn frame_from_mask(w: u32, h: u32, mask: &[bool]) -> Frame {
        Frame::from_raw(w, h, mask.iter().map(|&m| if m { 100 } else { 1000 }).collect()).unwrap()
    }

    /// The obviously right reference: flood fill on pixels, 8-connected.
    fn reference_components(w: usize, h: usize, mask: &[bool]) -> Vec<(u64, f64, f64)> {
        let mut seen = vec![false; w * h];
        let mut out = Vec::new();
        for start in 0..w * h {
            if !mask[start] || seen[start] {
                continue;
            }
            let (mut n, mut sx, mut sy) = (0u64, 0f64, 0f64);
            let mut stack = vec![start];
            seen[start] = true;
            while let Some(i) = stack.pop() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                n += 1;
                sx += x as f64;
                sy += y as f64;
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx >= 0 && ny >= 0 && (nx as usize) < w && (ny as usize) < h {
                            let j = ny as usize * w + nx as usize;
                            if mask[j] && !seen[j] {
                                seen[j] = true;
                                stack.push(j);
                            }
                        }
                    }
                }
            }
            out.push((n, sx / n as f64, sy / n as f64));
        }
        out.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
        out
    }

    /// Reference hole filling: background not 4-connected to the frame's edge becomes foreground.
    fn reference_fill(w: usize, h: usize, mask: &[bool]) -> Vec<bool> {
        let mut outside = vec![false; w * h];
        let mut stack: Vec<usize> = (0..w * h)
            .filter(|&i| !mask[i] && (i % w == 0 || i % w == w - 1 || i / w == 0 || i / w == h - 1))
            .collect();
        for &i in &stack {
            outside[i] = true;
        }
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            let mut push = |j: usize| {
                if !mask[j] && !outside[j] {
                    outside[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
        }
        (0..w * h).map(|i| mask[i] || !outside[i]).collect()
    }

    #[test]
    fn components_and_holes_match_a_pixel_flood_fill_on_random_masks() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut holes_seen = 0;
        for trial in 0..60 {
            let (w, h) = (23usize, 17usize);
            let p = 0.2 + 0.05 * (trial % 10) as f64;
            let mask: Vec<bool> = (0..w * h).map(|_| rng.random_bool(p)).collect();
            let filled = reference_fill(w, h, &mask);
            holes_seen += filled.iter().zip(&mask).filter(|(a, b)| **a != **b).count();
            let s = seg(w as u32, h as u32, h as u32);
            let got = s.segment(&frame_from_mask(w as u32, h as u32, &mask));
            let want = reference_components(w, h, &filled);
            let mut got: Vec<_> = got.iter().map(|c| (c.area_px, c.centroid_x_px, c.centroid_y_px)).collect();
            got.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.total_cmp(&b.1)).then(a.2.total_cmp(&b.2)));
            assert_eq!(got.len(), want.len(), "trial {trial}");
            for (g, r) in got.iter().zip(&want) {
                assert_eq!(g.0, r.0, "trial {trial}");
                assert!((g.1 - r.1).abs() < 1e-9 && (g.2 - r.2).abs() < 1e-9);
            }
        }
        assert!(holes_seen > 20, "the random masks should contain holes ({holes_seen} pixels)");
    }

    #[test]
    fn a_ring_has_its_hole_filled_and_an_open_bay_does_not() {
        let (w, h) = (20u32, 20u32);
        let mut mask = vec![false; 400];
        for y in 3..12 {
            for x in 3..12 {
                let ring = !(5..10).contains(&x) || !(5..10).contains(&y);
                mask[y * 20 + x] = ring;
            }
        }
        // A "C" opening to the right: the bay is connected to the outside.
        for y in 13..19 {
            for x in 2..8 {
                mask[y * 20 + x] = x == 2 || y == 13 || y == 18;
            }
        }
        let s = seg(w, h, h);
        let comps = s.segment(&frame_from_mask(w, h, &mask));
        assert_eq!(comps.len(), 2);
        assert_eq!(comps[0].area_px, 81, "the ring with its hole filled");
        assert_eq!(comps[0].runs.len(), 9, "one run a row once the hole is filled");
        assert!((comps[0].centroid_x_px - 7.0).abs() < 1e-12 && (comps[0].centroid_y_px - 7.0).abs() < 1e-12);
        assert_eq!(comps[1].area_px, 6 + 5 + 5, "the C keeps its bay open");
    }

    #[test]
    fn plate_rows_are_not_analysed_and_touching_them_is_reported() {
        let (w, h) = (10u32, 10u32);
        let mut mask = vec![false; 100];
        for y in 4..9 {
            mask[y * 10 + 5] = true;
        }
        let s = seg(w, h, 7);
        let comps = s.segment(&frame_from_mask(w, h, &mask));
        assert_eq!(comps.len(), 1);
        assert_eq!(comps[0].area_px, 3);
        assert!(comps[0].touches_plate && !comps[0].touches_edge);
        let mut high = vec![false; 100];
        high[3 * 10 + 5] = true;
        high[4 * 10 + 5] = true;
        assert!(!s.segment(&frame_from_mask(w, h, &high))[0].touches_plate);
    }

    #[test]
    fn otsu_splits_two_groups_at_full_bit_depth() {
        let mut hist = vec![0u64; DARKNESS_BINS];
        // Two narrow classes far above 255: an 8-bit Otsu could not place this.
        hist[1000..1010].fill(50);
        hist[40_000..40_020].fill(10);
        let t = otsu_level(&hist);
        assert!((1010..=40_000).contains(&t), "{t}");
        // Brute force: the same maximum of between-class variance.
        let var = |k: usize| {
            let (a, b) = hist.split_at(k);
            let w0: f64 = a.iter().map(|&c| c as f64).sum();
            let w1: f64 = b.iter().map(|&c| c as f64).sum();
            if w0 == 0.0 || w1 == 0.0 {
                return 0.0;
            }
            let m0 = a.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum::<f64>() / w0;
            let m1 = b.iter().enumerate().map(|(i, &c)| (i + k) as f64 * c as f64).sum::<f64>() / w1;
            w0 * w1 * (m0 - m1).powi(2)
        };
        let best = (1..DARKNESS_BINS).step_by(97).map(var).fold(0.0, f64::max);
        assert!(var(t) >= best);
    }

    #[test]
    fn plate_line_found_to_a_fraction_of_a_pixel() {
        let (w, h) = (8u32, 40u32);
        for surface in [25.5, 25.2, 24.8] {
            let bg: Vec<f32> = (0..h)
                .flat_map(|y| {
                    let below = (y as f64 + 0.5 - surface).clamp(0.0, 1.0);
                    std::iter::repeat_n((1000.0 * (1.0 - 0.6 * below)) as f32, w as usize)
                })
                .collect();
            let (y, step) = find_plate_line(&bg, w, h).unwrap();
            assert!((y - surface).abs() < 0.01, "{y} vs {surface}");
            assert!((step - 0.6).abs() < 0.01);
        }
    }
}
