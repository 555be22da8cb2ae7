//! What `splashlab analyze` writes: `frames.csv`, `ejecta.csv`, `summary.json`, overlay PNGs,
//! the h(t) plot (SVG) and the review page ([`super::review`]).
//!
//! Every coordinate follows [`super::PIXEL_CONVENTION`] (pixel centres at integers, y down),
//! which `summary.json` repeats. Heights are in metres above the plate.

use super::{Analysis, View};
use crate::error::{Error, Result};
use crate::fsutil::{write_atomic, write_json_atomic};
use crate::svg::{Axis, Marker, Plot, Point, Scale, Series, PALETTE};
use crate::video::{Frame, FrameSource};
use image::{Rgb, RgbImage};
use serde::Serialize;
use std::path::Path;

/// One row of `frames.csv`.
#[derive(Debug, Serialize)]
struct FrameRow {
    frame: usize,
    time_s: f64,
    drop_found: bool,
    drop_area_px: Option<u64>,
    com_x_px: Option<f64>,
    com_y_px: Option<f64>,
    com_trusted: Option<bool>,
    bbox_left_px: Option<u32>,
    bbox_top_px: Option<u32>,
    bbox_right_px: Option<u32>,
    bbox_bottom_px: Option<u32>,
    touches_plate: Option<bool>,
    touches_edge: Option<bool>,
    height_m: Option<f64>,
    rise_m: Option<f64>,
    footprint_px: Option<u64>,
    objects: usize,
    repeated: bool,
    in_contact: Option<bool>,
    extent_px: Option<f64>,
    extent_m: Option<f64>,
    contact_diameter_px: Option<f64>,
    contact_diameter_m: Option<f64>,
    beta: Option<f64>,
    top_height_m: Option<f64>,
    bottom_height_m: Option<f64>,
    volume_px3: Option<f64>,
    volume_m3: Option<f64>,
}

/// One row of `ejecta.csv`: a track and the splash rule's verdict on it.
#[derive(Debug, Serialize)]
struct EjectaRow {
    track_id: usize,
    ejected: bool,
    reason: &'static str,
    first_frame: usize,
    last_frame: usize,
    frames_seen: usize,
    first_time_s: f64,
    last_time_s: f64,
    start_x_px: f64,
    start_y_px: f64,
    end_x_px: f64,
    end_y_px: f64,
    mean_area_px: f64,
    equivalent_diameter_px: f64,
    vx_m_s: f64,
    vy_up_m_s: f64,
    speed_m_s: f64,
    direction_deg: f64,
}

fn csv_bytes<T: Serialize>(rows: impl IntoIterator<Item = T>, header: &[&str]) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    w.write_record(header).map_err(|e| Error::Failed(e.to_string()))?;
    for r in rows {
        w.serialize(r).map_err(|e| Error::Failed(e.to_string()))?;
    }
    w.into_inner().map_err(|e| Error::Failed(e.to_string()))
}

/// Column names of `frames.csv`.
pub const FRAMES_COLUMNS: &[&str] = &[
    "frame",
    "time_s",
    "drop_found",
    "drop_area_px",
    "com_x_px",
    "com_y_px",
    "com_trusted",
    "bbox_left_px",
    "bbox_top_px",
    "bbox_right_px",
    "bbox_bottom_px",
    "touches_plate",
    "touches_edge",
    "height_m",
    "rise_m",
    "footprint_px",
    "objects",
    "repeated",
    "in_contact",
    "extent_px",
    "extent_m",
    "contact_diameter_px",
    "contact_diameter_m",
    "beta",
    "top_height_m",
    "bottom_height_m",
    "volume_px3",
    "volume_m3",
];

/// Column names of `ejecta.csv`.
pub const EJECTA_COLUMNS: &[&str] = &[
    "track_id",
    "ejected",
    "reason",
    "first_frame",
    "last_frame",
    "frames_seen",
    "first_time_s",
    "last_time_s",
    "start_x_px",
    "start_y_px",
    "end_x_px",
    "end_y_px",
    "mean_area_px",
    "equivalent_diameter_px",
    "vx_m_s",
    "vy_up_m_s",
    "speed_m_s",
    "direction_deg",
];

/// `frames.csv`: one row per frame.
pub fn frames_csv(a: &Analysis) -> Result<Vec<u8>> {
    let rows = a.frames.iter().map(|r| {
        let d = r.drop.as_ref();
        // Side views: the outline's extent, contact width, heights and volume; bottom views the
        // extent and the footprint's disc.
        FrameRow {
            frame: r.frame,
            time_s: r.time_s,
            drop_found: d.is_some(),
            drop_area_px: d.map(|d| d.area_px),
            com_x_px: d.map(|d| d.com_x_px),
            com_y_px: d.map(|d| d.com_y_px),
            com_trusted: d.map(|d| d.trusted),
            bbox_left_px: d.map(|d| d.bbox[0]),
            bbox_top_px: d.map(|d| d.bbox[1]),
            bbox_right_px: d.map(|d| d.bbox[2]),
            bbox_bottom_px: d.map(|d| d.bbox[3]),
            touches_plate: d.filter(|_| a.settings.view == View::Side).map(|d| d.touches_plate),
            touches_edge: d.map(|d| d.touches_edge),
            height_m: a.height_m(r),
            rise_m: a.rise_m(r),
            footprint_px: r.footprint_px,
            objects: r.objects,
            repeated: r.repeated,
            in_contact: a.in_contact(r),
            extent_px: a.extent_px(r),
            extent_m: a.extent_px(r).map(|x| x * a.m_per_px()),
            contact_diameter_px: a.contact_diameter_px(r),
            contact_diameter_m: a.contact_diameter_px(r).map(|x| x * a.m_per_px()),
            beta: a.beta(r),
            top_height_m: a.top_height_m(r),
            bottom_height_m: a.bottom_height_m(r),
            volume_px3: a.volume_m3(r).and(d.map(|d| d.volume_px3)),
            volume_m3: a.volume_m3(r),
        }
    });
    csv_bytes(rows, FRAMES_COLUMNS)
}

/// `ejecta.csv`: one row per track of objects other than the drop.
pub fn ejecta_csv(a: &Analysis) -> Result<Vec<u8>> {
    let rows = a.tracks.iter().map(|t| {
        let (f, l) = (t.points[0], t.points[t.points.len() - 1]);
        let mean_area = t.points.iter().map(|p| p.area_px as f64).sum::<f64>() / t.points.len() as f64;
        EjectaRow {
            track_id: t.id,
            ejected: t.ejected,
            reason: t.reason,
            first_frame: f.frame,
            last_frame: l.frame,
            frames_seen: t.points.len(),
            first_time_s: f.time_s,
            last_time_s: l.time_s,
            start_x_px: f.x_px,
            start_y_px: f.y_px,
            end_x_px: l.x_px,
            end_y_px: l.y_px,
            mean_area_px: mean_area,
            equivalent_diameter_px: 2.0 * (mean_area / std::f64::consts::PI).sqrt(),
            vx_m_s: t.vx_m_s,
            vy_up_m_s: t.vy_up_m_s,
            speed_m_s: t.speed_m_s,
            direction_deg: t.direction_deg,
        }
    });
    csv_bytes(rows, EJECTA_COLUMNS)
}

/// The frames worth an overlay: every `every`-th, the impact, the highest rise, and the first
/// frame of each ejected track.
pub fn overlay_frames(a: &Analysis, every: usize) -> Vec<usize> {
    let n = a.frames.len();
    let mut v: Vec<usize> = if every > 0 { (0..n).step_by(every).collect() } else { Vec::new() };
    v.extend(a.impact_frame);
    v.extend(max_rise_frame(a));
    v.extend(a.tracks.iter().filter(|t| t.ejected).map(|t| t.points[0].frame));
    v.sort_unstable();
    v.dedup();
    v
}

/// Side views: the frame of the highest rise after impact, when there is one.
pub fn max_rise_frame(a: &Analysis) -> Option<usize> {
    let t = a.bounce.as_ref()?.max_rise_time_s?;
    let t0 = a.frames.first()?.time_s;
    let n = a.frames.len();
    Some(((t - t0) * a.fps).round().clamp(0.0, (n - 1) as f64) as usize)
}

/// Draw what the analysis saw on a frame: the drop's contour (green), its centre of mass (red
/// cross, grey when not trusted), the plate line (blue), ejected particles (yellow circles) and
/// other objects (orange dots).
pub fn overlay(a: &Analysis, frame: &Frame, index: usize) -> RgbImage {
    use imageproc::drawing::{draw_cross_mut, draw_hollow_circle_mut, draw_line_segment_mut};
    let (w, h) = (frame.width(), frame.height());
    let max = ((1u32 << a.bit_depth.clamp(1, 16)) - 1) as f32;
    let mut img = RgbImage::from_fn(w, h, |x, y| {
        let v = (frame.get_pixel(x, y)[0] as f32 / max * 255.0).clamp(0.0, 255.0) as u8;
        Rgb([v, v, v])
    });
    if let Some((py, _)) = a.plate {
        draw_line_segment_mut(&mut img, (0.0, py as f32), (w as f32 - 1.0, py as f32), Rgb([40, 120, 255]));
    }
    let comps = a.segment(frame);
    let record = &a.frames[index];
    if let Some(d) = &record.drop {
        // The component whose centroid is the drop's (area mode) or that holds it.
        let c = comps.iter().find(|c| c.bbox == d.bbox);
        if let Some(c) = c {
            for r in &c.runs {
                for x in r.x0..r.x1 {
                    let edge = x == r.x0
                        || x + 1 == r.x1
                        || r.y == 0
                        || !c.contains(x, r.y - 1)
                        || !c.contains(x, r.y + 1);
                    if edge {
                        img.put_pixel(x, r.y, Rgb([0, 230, 0]));
                    }
                }
            }
        }
        let colour = if d.trusted { Rgb([255, 30, 30]) } else { Rgb([160, 160, 160]) };
        draw_cross_mut(&mut img, colour, d.com_x_px.round() as i32, d.com_y_px.round() as i32);
    }
    for c in &comps {
        if record.drop.as_ref().is_some_and(|d| d.bbox == c.bbox) {
            continue;
        }
        let (x, y) = (c.centroid_x_px.round() as i32, c.centroid_y_px.round() as i32);
        let ejected = a.tracks.iter().filter(|t| t.ejected).flat_map(|t| t.points.iter()).any(|p| {
            p.frame == index
                && (p.x_px - c.centroid_x_px).abs() < 0.5
                && (p.y_px - c.centroid_y_px).abs() < 0.5
        });
        if ejected {
            draw_hollow_circle_mut(&mut img, (x, y), 5, Rgb([255, 230, 0]));
        } else if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
            img.put_pixel(x as u32, y as u32, Rgb([255, 140, 0]));
        }
    }
    img
}

/// What an overlay PNG of frame `index` carries burnt in: its number, the time since impact,
/// and the scale.
pub fn overlay_labels(a: &Analysis, index: usize) -> super::overlay_labels::Labels {
    let r = &a.frames[index];
    super::overlay_labels::Labels {
        frame: r.frame,
        time_since_impact_s: a.impact_time_s.map(|t| r.time_s - t),
        time_s: r.time_s,
        frame_interval_s: 1.0 / a.fps,
        m_per_px: a.m_per_px(),
    }
}

/// The h(t) plot (SVG): height of the centre of mass above the plate against time, the impact
/// marked, the fitted free fall drawn through the frames before it.
pub fn height_plot_svg(a: &Analysis) -> Result<String> {
    let pts: Vec<(f64, f64)> =
        a.frames.iter().filter_map(|r| a.height_m(r).map(|h| (r.time_s * 1e3, h * 1e3))).collect();
    let (t0, t1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (h0, h1) = pts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let (t0, t1) = if t0.is_finite() && t1 > t0 { (t0, t1) } else { (0.0, 1.0) };
    // The plate (h = 0) stays in view, with a margin of 5 % of the heights (at least 1 µm).
    let pad = ((h1 - h0) * 0.05).max(1e-3);
    let (h0, h1) = if h0.is_finite() && h1 >= h0 { (h0.min(0.0) - pad, h1 + pad) } else { (0.0, 1.0) };
    let mut plot = Plot::new(
        "height",
        "Centre-of-mass height above the plate",
        Axis::new("time (ms)", "time_ms", Scale::Linear).with_range(t0, t1),
        Axis::new("h (mm)", "height_mm", Scale::Linear).with_range(h0, h1),
    );
    plot.series.push(
        Series::new("centre of mass", "analysis", PALETTE[0])
            .points(pts.iter().map(|&(t, h)| Point::xy(t, h)).collect()),
    );
    if let (Some(fit), Some((plate, _)), Some(k)) = (a.fall, a.plate, a.impact_frame) {
        let tk = a.frames[k].time_s;
        let s = a.m_per_px();
        const FIT_SAMPLES: usize = 50;
        let line = (0..=FIT_SAMPLES)
            .map(|i| {
                let t = t0 / 1e3 + (a.impact_time_s.unwrap_or(tk) - t0 / 1e3) * i as f64 / FIT_SAMPLES as f64;
                Point::xy(t * 1e3, (plate - fit.y_px(t - tk)) * s * 1e3)
            })
            .collect();
        plot.series.push(
            Series::new("free-fall fit", "fit", PALETTE[1]).marker(Marker::None).line(false).points(line),
        );
    }
    if let Some(ti) = a.impact_time_s {
        plot.series.push(
            Series::new("impact", "analysis", "#888888")
                .marker(Marker::None)
                .line(true)
                .points(vec![Point::xy(ti * 1e3, h0), Point::xy(ti * 1e3, h1)]),
        );
    }
    Ok(plot.to_svg())
}

/// Write everything into `dir`: `frames.csv`, `ejecta.csv`, `summary.json`, `review.html`,
/// `overlays/*.png` (every `overlay_every`-th frame and the events; none when 0 and no events),
/// and in side views `height.svg`. `source` is read again for the review page and the overlays.
pub fn write_all(a: &Analysis, source: &mut dyn FrameSource, dir: &Path, overlay_every: usize) -> Result<()> {
    write_atomic(&dir.join("frames.csv"), &frames_csv(a)?)?;
    write_atomic(&dir.join("ejecta.csv"), &ejecta_csv(a)?)?;
    write_json_atomic(&dir.join("summary.json"), &a.summary())?;
    if a.settings.view == View::Side {
        write_atomic(&dir.join("height.svg"), height_plot_svg(a)?.as_bytes())?;
    }
    write_atomic(&dir.join("review.html"), super::review::page(a, source)?.as_bytes())?;
    let frames = overlay_frames(a, overlay_every);
    if !frames.is_empty() {
        let odir = dir.join("overlays");
        std::fs::create_dir_all(&odir).map_err(|e| Error::write(&odir, e))?;
        for k in frames {
            let mut img = overlay(a, &source.read_frame(k)?, k);
            super::overlay_labels::burn_in(&mut img, &overlay_labels(a, k));
            let path = odir.join(format!("frame_{k:05}.png"));
            img.save(&path).map_err(|e| Error::write(&path, std::io::Error::other(e.to_string())))?;
        }
    }
    Ok(())
}
