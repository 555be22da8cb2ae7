//! Pictures of a simulation: particles coloured by their vertical velocity, as in the paper's
//! snapshot figure (colours clipped at ±0.1 U₀ "to emphasize the velocities after impact").
//!
//! * **Colour map.** ColorBrewer's diverging RdBu (Brewer 2003), nine classes interpolated
//!   linearly: blue for downward, near-white for still, red for upward. Diverging maps with a
//!   light centre are what the field uses for signed quantities, and RdBu stays readable for the
//!   common colour-vision deficiencies.
//! * **Projection.** 2D runs: the plane itself (x across, y up). 3D runs: a side view along +y
//!   (x across, z up), painted far to near with the far particles slightly darker, so the
//!   outline and the near face read as in a photograph.
//! * **Colour bar** at the right with ticks at −clip, 0, +clip in units of U₀, and the time at
//!   the top left. The labels use a small built-in 5×7 pixel font, so rendering needs no font
//!   file on the user's machine (plotters' text needs one).

use crate::error::{Error, Result};
use image::{Rgb, RgbImage};
use std::path::Path;

/// What to draw and how big.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotStyle {
    /// Image width in pixels (the height follows from the view box).
    pub width_px: u32,
    /// Colours saturate at ±`clip_over_u0` · U₀ (paper: 0.1).
    pub clip_over_u0: f64,
    /// The region shown, [horizontal min, max, vertical min, max] in m; None fits the particles
    /// with a margin. Give the same box to every snapshot of a run so they compare.
    pub view_box_m: Option<[f64; 4]>,
}

impl Default for SnapshotStyle {
    fn default() -> Self {
        Self { width_px: 800, clip_over_u0: 0.1, view_box_m: None }
    }
}

/// The particles to draw: centres, radii and velocities (m, m/s), 2 or 3 dimensions. The
/// vertical axis is z in both: the simulator's 2D runs lie in the x–z plane (y = 0).
#[derive(Debug, Clone, Copy)]
pub struct SnapshotInput<'a> {
    /// Centres.
    pub positions: &'a [[f64; 3]],
    /// Radii.
    pub radii: &'a [f64],
    /// Velocities.
    pub velocities: &'a [[f64; 3]],
    /// 2 or 3.
    pub dimensions: usize,
    /// Impact speed U₀ (m/s), the colour scale.
    pub impact_speed_m_s: f64,
    /// Height of the wall (m) to draw as a line, if any.
    pub wall_height_m: Option<f64>,
    /// Label at the top left (e.g. "t/t0 = 2.50").
    pub label: &'a str,
}

/// The vertical axis of positions, z in 2D too: the simulator's 2D runs lie in the x–z plane
/// (y = 0), so one index serves both.
pub const VERTICAL_AXIS: usize = 2;
/// The depth axis of a side view (the camera looks along y).
const DEPTH_AXIS: usize = 1;

/// RdBu (reversed: blue negative), nine ColorBrewer classes.
const RDBU: [[u8; 3]; 9] = [
    [0x21, 0x66, 0xac],
    [0x43, 0x93, 0xc3],
    [0x92, 0xc5, 0xde],
    [0xd1, 0xe5, 0xf0],
    [0xf7, 0xf7, 0xf7],
    [0xfd, 0xdb, 0xc7],
    [0xf4, 0xa5, 0x82],
    [0xd6, 0x60, 0x4d],
    [0xb2, 0x18, 0x2b],
];

/// Colour of a value in [−1, 1] (clipped outside).
pub fn diverging_colour(x: f64) -> Rgb<u8> {
    let x = if x.is_finite() { x.clamp(-1.0, 1.0) } else { 0.0 };
    let f = (x + 1.0) / 2.0 * (RDBU.len() - 1) as f64;
    let i = (f.floor() as usize).min(RDBU.len() - 2);
    let t = f - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (RDBU[i][k] as f64 * (1.0 - t) + RDBU[i + 1][k] as f64 * t).round() as u8;
    }
    Rgb(c)
}

/// Draw one snapshot.
pub fn render_snapshot(input: &SnapshotInput, style: &SnapshotStyle) -> RgbImage {
    let (vertical, depth) = (VERTICAL_AXIS, DEPTH_AXIS);
    let n = input.positions.len();
    let [x0, x1, y0, y1] = style.view_box_m.unwrap_or_else(|| fit_box(input, vertical));
    let bar_px = 90u32;
    let plot_w = style.width_px.saturating_sub(bar_px).max(50);
    let scale = plot_w as f64 / (x1 - x0).max(f64::MIN_POSITIVE);
    let plot_h = (((y1 - y0) * scale).ceil() as u32).clamp(60, 4 * style.width_px);
    let height = plot_h.max(220);
    let mut img = RgbImage::from_pixel(plot_w + bar_px, height, Rgb([255, 255, 255]));
    let to_px = |h: f64, v: f64| ((h - x0) * scale, height as f64 - (v - y0) * scale);

    if let Some(w) = input.wall_height_m {
        let (_, wy) = to_px(0.0, w);
        let wy = wy.round() as i64;
        for y in (wy - 1).max(0)..(wy + 2).min(height as i64) {
            for x in 0..plot_w {
                img.put_pixel(x, y as u32, Rgb([90, 90, 90]));
            }
        }
    }

    // Far to near (larger depth coordinate is farther from a camera at −∞ along the depth axis).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| input.positions[b][depth].total_cmp(&input.positions[a][depth]).then(a.cmp(&b)));
    let (dmin, dmax) = input
        .positions
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[depth]), hi.max(p[depth])));
    let u0 = input.impact_speed_m_s.abs().max(f64::MIN_POSITIVE);
    for &i in &order {
        let p = input.positions[i];
        let (cx, cy) = to_px(p[0], p[vertical]);
        let r = (input.radii[i] * scale).max(0.7);
        let colour = diverging_colour(input.velocities[i][vertical] / (style.clip_over_u0 * u0));
        let shade = if input.dimensions == 3 && dmax > dmin {
            1.0 - 0.35 * (p[depth] - dmin) / (dmax - dmin)
        } else {
            1.0
        };
        let fill = Rgb(colour.0.map(|c| (c as f64 * shade).round() as u8));
        let edge = Rgb(colour.0.map(|c| (c as f64 * shade * 0.55).round() as u8));
        fill_disc(&mut img, plot_w, cx, cy, r, fill, edge);
    }
    draw_colour_bar(&mut img, plot_w, style.clip_over_u0);
    draw_text(&mut img, 6, 6, input.label, 2, Rgb([0, 0, 0]));
    img
}

fn fit_box(input: &SnapshotInput, vertical: usize) -> [f64; 4] {
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
    for (p, &r) in input.positions.iter().zip(input.radii) {
        b[0] = b[0].min(p[0] - r);
        b[1] = b[1].max(p[0] + r);
        b[2] = b[2].min(p[vertical] - r);
        b[3] = b[3].max(p[vertical] + r);
    }
    if let Some(w) = input.wall_height_m {
        b[2] = b[2].min(w);
    }
    if !b.iter().all(|v| v.is_finite()) {
        return [-1.0, 1.0, -1.0, 1.0];
    }
    let margin = 0.08 * (b[1] - b[0]).max(b[3] - b[2]).max(f64::MIN_POSITIVE);
    [b[0] - margin, b[1] + margin, b[2] - margin, b[3] + margin]
}

fn fill_disc(img: &mut RgbImage, max_x: u32, cx: f64, cy: f64, r: f64, fill: Rgb<u8>, edge: Rgb<u8>) {
    let (w, h) = (max_x as i64, img.height() as i64);
    let (xa, xb) = (((cx - r).floor() as i64).max(0), ((cx + r).ceil() as i64).min(w - 1));
    let (ya, yb) = (((cy - r).floor() as i64).max(0), ((cy + r).ceil() as i64).min(h - 1));
    let edge_width = (0.15 * r).clamp(0.0, 1.2);
    for y in ya..=yb {
        for x in xa..=xb {
            let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
            if d <= r {
                img.put_pixel(x as u32, y as u32, if d > r - edge_width { edge } else { fill });
            }
        }
    }
}

fn draw_colour_bar(img: &mut RgbImage, x_start: u32, clip: f64) {
    let h = img.height();
    let (top, bottom) = (40u32, h.saturating_sub(40).max(60));
    let (bx0, bx1) = (x_start + 12, x_start + 32);
    for y in top..=bottom {
        let v = 1.0 - 2.0 * (y - top) as f64 / (bottom - top) as f64;
        let c = diverging_colour(v);
        for x in bx0..bx1 {
            img.put_pixel(x, y, c);
        }
    }
    let black = Rgb([0, 0, 0]);
    for (v, text) in [(1.0, format!("+{clip}")), (0.0, "0".to_string()), (-1.0, format!("-{clip}"))] {
        let y = top as f64 + (1.0 - v) / 2.0 * (bottom - top) as f64;
        for x in bx1..bx1 + 4 {
            img.put_pixel(x, y.round() as u32, black);
        }
        draw_text(img, bx1 + 6, (y.round() as u32).saturating_sub(3), &text, 1, black);
    }
    draw_text(img, x_start + 8, top.saturating_sub(22), "vz/U0", 2, black);
}

/// 5×7 glyphs, one row per byte (low 5 bits, most significant bit on the left).
fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e],
        '1' => [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e],
        '2' => [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f],
        '3' => [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e],
        '4' => [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02],
        '5' => [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e],
        '6' => [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e],
        '7' => [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e],
        '9' => [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c],
        '-' => [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00],
        '=' => [0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00],
        '/' => [0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10],
        'e' => [0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e],
        'm' => [0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11],
        's' => [0x00, 0x00, 0x0e, 0x10, 0x0e, 0x01, 0x1e],
        't' => [0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06],
        'u' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d],
        'v' => [0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04],
        'z' => [0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e],
        _ => [0; 7],
    }
}

fn draw_text(img: &mut RgbImage, x: u32, y: u32, text: &str, scale: u32, colour: Rgb<u8>) {
    for (n, c) in text.chars().enumerate() {
        let g = glyph(c);
        let gx = x + n as u32 * 6 * scale;
        for (row, bits) in g.iter().enumerate() {
            for col in 0..5u32 {
                if bits & (0x10 >> col) != 0 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (px, py) = (gx + col * scale + dx, y + row as u32 * scale + dy);
                            if px < img.width() && py < img.height() {
                                img.put_pixel(px, py, colour);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Write an image as PNG, atomically.
pub fn write_png(path: &Path, img: &RgbImage) -> Result<()> {
    let mut bytes = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)
        .map_err(|e| Error::Failed(format!("encoding {}: {e}", path.display())))?;
    crate::fsutil::write_atomic(path, &bytes)
}

/// Parse a list of picture times (`RunOptions::snapshot_times`, named `snapshot_times` in
/// errors): a comma-separated list of times, each either a number in units of
/// t₀ = r_p / U₀ (`0.5,1,2.5`) or a number with an `s` suffix in seconds (`2e-5s`). Returns
/// seconds, sorted, given t₀ in seconds.
pub fn parse_snapshot_times(text: &str, t0_s: f64) -> Result<Vec<f64>> {
    let mut times = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (number, in_seconds) = match item.strip_suffix('s') {
            Some(n) => (n.trim(), true),
            None => (item, false),
        };
        let v: f64 = number.parse().map_err(|_| {
            Error::usage(
                "snapshot_times",
                format!("`{item}`: expected a time in t/t0 (e.g. 2.5) or in seconds with an s suffix (e.g. 2e-5s)"),
            )
        })?;
        if !v.is_finite() || v < 0.0 {
            return Err(Error::usage(
                "snapshot_times",
                format!("`{item}`: times must be finite and not negative"),
            ));
        }
        times.push(if in_seconds { v } else { v * t0_s });
    }
    if times.is_empty() {
        return Err(Error::usage("snapshot_times", "no times given"));
    }
    times.sort_by(f64::total_cmp);
    times.dedup();
    Ok(times)
}

/// How a run is filmed by the synthetic camera.
#[derive(Debug, Clone, PartialEq)]
pub struct FilmSettings {
    /// The camera: view, frame size, fps, µm per pixel, noise. Side view: the wall is the plate
    /// line; bottom view: looking up through the wall, x across and y down the frame.
    pub camera: crate::video::synth::SynthCamera,
    /// Where the drop's first centre of mass lands in the frame horizontally (px); None = middle.
    pub centre_x_px: Option<f64>,
    /// Bottom view: where the centre of mass lands vertically (px); None = middle.
    pub centre_y_px: Option<f64>,
}

/// One recorded state of a run: the time and every particle's centre (m). The wall is the plane
/// at height 0 (y in 2D, z in 3D).
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedState {
    /// Time (s).
    pub time_s: f64,
    /// Centres (m).
    pub positions: Vec<[f64; 3]>,
}

/// The frames a camera would record of a run: every particle drawn as a dark disc of its radius
/// (a drop is then the dark union of its particles, as in a shadowgraph of a dense suspension).
/// `states` must be in time order (a state with no positions is an empty frame: nothing in view);
/// frame i shows the latest state at or before
/// time0 + i / fps (the run's own output interval should be finer than the frame interval).
/// Returns the video (a `FrameSource` the analysis reads) whose frame 0 is at `states[0]`.
pub fn film(
    states: &[RecordedState],
    radii: &[f64],
    dimensions: usize,
    settings: &FilmSettings,
) -> Result<crate::video::synth::SynthVideo> {
    use crate::video::synth::{SynthFrame, SynthParticle, SynthVideo};
    use crate::view::View;
    let cam = &settings.camera;
    if dimensions == 2 && cam.view == View::Bottom {
        return Err(Error::usage("render.view", "a 2D run has no bottom view: film it from the side"));
    }
    let first = states.first().ok_or_else(|| Error::Failed("no recorded states to film".into()))?;
    let last = states.last().map(|s| s.time_s).unwrap_or(first.time_s);
    let m_per_px = cam.m_per_px();
    let vertical = VERTICAL_AXIS;
    let n = radii.len();
    // Centre on the first state that shows the drop (a film may open with empty frames).
    let shown = states.iter().find(|s| !s.positions.is_empty()).unwrap_or(first);
    let com0 = {
        let mut c = [0.0; 3];
        for p in &shown.positions {
            for k in 0..3 {
                c[k] += p[k] / n.max(1) as f64;
            }
        }
        c
    };
    let cx = settings.centre_x_px.unwrap_or(0.5 * cam.width as f64);
    let cy = settings.centre_y_px.unwrap_or(0.5 * cam.height as f64);
    let count = ((last - first.time_s) * cam.fps).floor() as usize + 1;
    let mut frames = Vec::with_capacity(count);
    let mut s = 0;
    for i in 0..count {
        let t = first.time_s + i as f64 / cam.fps;
        while s + 1 < states.len() && states[s + 1].time_s <= t + 1e-12 {
            s += 1;
        }
        let particles = states[s]
            .positions
            .iter()
            .zip(radii)
            .enumerate()
            .map(|(id, (p, &r))| {
                let x_px = cx + (p[0] - com0[0]) / m_per_px;
                let y_px = match cam.view {
                    View::Side => cam.plate_y_px - p[vertical] / m_per_px,
                    View::Bottom => cy + (p[1] - com0[1]) / m_per_px,
                };
                SynthParticle { id, x_px, y_px, radius_px: r / m_per_px }
            })
            .collect();
        frames.push(SynthFrame { drop: None, footprint: None, particles });
    }
    Ok(SynthVideo::new(cam.clone(), frames, first.time_s))
}
