//! `review.html`: one page to trust or reject an analysis, and the index of a batch's pages.
//!
//! The page is a single file that opens offline (no scripts, fonts or styles from elsewhere): a
//! scrubber (slider, prev/next buttons, arrow keys) over frames of the recording, each shown with
//! what the analysis saw drawn on top (the drop's outline, its centre of mass, the plate line,
//! the region analysed, every track of other objects up to that frame), beside the h(t) plot
//! with a marker at that frame, the fitted free fall, every warning and the key numbers of
//! `summary.json`.
//!
//! Size is bounded: at most [`MAX_EMBEDDED_FRAMES`] frames are embedded (every k-th, and always
//! the impact, the highest rise and the first frames of ejected tracks), each as an 8-bit grey
//! PNG whose longer side is at most [`MAX_IMAGE_SIDE_PX`]. Overlay coordinates are those of the
//! embedded image: a point (x, y) of the recording (pixel centres at integers) is drawn at
//! ((x + 0.5)·sx, (y + 0.5)·sy), sx and sy the image's size over the recording's.

use super::output::max_rise_frame;
use super::segment::Component;
use super::{Analysis, FallFeature, View};
use crate::error::{Error, Result};
use crate::outcomes::Outcome;
use crate::svg::{esc, Axis, Marker, Plot, Point, Scale, Series};
use crate::video::{Frame, FrameSource};
use base64::Engine as _;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;

/// Most frames whose pictures one page embeds.
pub const MAX_EMBEDDED_FRAMES: usize = 150;
/// Longest side of an embedded picture (px).
pub const MAX_IMAGE_SIDE_PX: u32 = 480;
/// Most vertices of a drop's outline; a drop whose outline needs more is shown by its box.
pub const MAX_OUTLINE_POINTS: usize = 600;

/// The frames a page embeds.
#[derive(Debug, Clone, PartialEq)]
pub struct EmbeddedFrames {
    /// Frame indices, increasing.
    pub frames: Vec<usize>,
    /// Every `every`-th frame from frame 0 is among them.
    pub every: usize,
    /// Frames embedded for what happens in them (impact, highest rise, ejected tracks' first).
    pub events: Vec<usize>,
    /// First frames of ejected tracks left out to keep within the bound.
    pub events_left_out: usize,
}

/// Choose at most `max` of `n` frames: all of `must`, as many of `wanted` as fit in half the
/// bound (spread evenly over them), and every k-th frame with the smallest k that keeps the
/// total within `max`.
pub fn choose_frames(n: usize, must: &[usize], wanted: &[usize], max: usize) -> EmbeddedFrames {
    let clean = |v: &[usize]| {
        let mut v: Vec<usize> = v.iter().copied().filter(|&k| k < n).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let must = clean(must);
    let wanted: Vec<usize> = clean(wanted).into_iter().filter(|k| !must.contains(k)).collect();
    let room = (max / 2).saturating_sub(must.len());
    let kept: Vec<usize> = if wanted.len() <= room {
        wanted.clone()
    } else {
        (0..room).map(|i| wanted[i * wanted.len() / room]).collect()
    };
    let mut events = must;
    events.extend(&kept);
    events.sort_unstable();
    let regular = |k: usize| (0..n).step_by(k).filter(|f| events.binary_search(f).is_err()).count();
    let mut every = n.div_ceil(max.max(1)).max(1);
    while events.len() + regular(every) > max && every < n.max(1) {
        every += 1;
    }
    let mut frames: Vec<usize> = (0..n).step_by(every).chain(events.iter().copied()).collect();
    frames.sort_unstable();
    frames.dedup();
    frames.truncate(max.max(events.len()));
    EmbeddedFrames { frames, every, events, events_left_out: wanted.len() - kept.len() }
}

/// The frames the page of `a` embeds.
pub fn embedded_frames(a: &Analysis) -> EmbeddedFrames {
    let must: Vec<usize> = a.impact_frame.into_iter().chain(max_rise_frame(a)).collect();
    let wanted: Vec<usize> = a.tracks.iter().filter(|t| t.ejected).map(|t| t.points[0].frame).collect();
    choose_frames(a.frames.len(), &must, &wanted, MAX_EMBEDDED_FRAMES)
}

/// Size of the embedded pictures for a `w` × `h` recording: the longer side at most
/// [`MAX_IMAGE_SIDE_PX`], never enlarged.
pub fn image_size(w: u32, h: u32) -> (u32, u32) {
    let s = (MAX_IMAGE_SIDE_PX as f64 / w.max(h).max(1) as f64).min(1.0);
    (((w as f64 * s).round() as u32).max(1), ((h as f64 * s).round() as u32).max(1))
}

/// What the page's script needs about one embedded frame.
#[derive(Debug, Serialize)]
struct FrameView {
    frame: usize,
    time_ms: f64,
    /// The picture, as a data URI.
    image: String,
    drop: Option<DropView>,
    height_mm: Option<f64>,
    rise_mm: Option<f64>,
    /// The h(t) plot's marker (SVG user units), when the frame has a trusted height.
    marker: Option<[f64; 2]>,
    /// The h(t) plot's x of the frame's time.
    time_x: Option<f64>,
    repeated: bool,
}

/// The drop in one frame, in the picture's coordinates.
#[derive(Debug, Serialize)]
struct DropView {
    com: [f64; 2],
    trusted: bool,
    touches_plate: bool,
    touches_edge: bool,
    /// x, y, width, height.
    bbox: [f64; 4],
    /// SVG polygon points, or `None` when the outline is too heavy (the box is drawn instead).
    outline: Option<String>,
    area_px: u64,
}

/// A track of another object: (frame, x, y) per detection, in the picture's coordinates.
#[derive(Debug, Serialize)]
struct TrackView {
    id: usize,
    ejected: bool,
    points: Vec<(usize, f64, f64)>,
}

#[derive(Debug, Serialize)]
struct ReviewData {
    /// Picture size over recording size, x and y.
    scale: [f64; 2],
    /// Half the size of the centre-of-mass cross, in picture px.
    mark: f64,
    frames: Vec<FrameView>,
    tracks: Vec<TrackView>,
}

fn round_to(v: f64, places: i32) -> f64 {
    let k = 10f64.powi(places);
    (v * k).round() / k
}

/// One frame as an 8-bit grey PNG of `size`, as a data URI.
fn frame_data_uri(frame: &Frame, bit_depth: u32, size: (u32, u32)) -> Result<String> {
    use image::codecs::png::{CompressionType, FilterType as PngFilter, PngEncoder};
    use image::ImageEncoder as _;
    let max = ((1u32 << bit_depth.clamp(1, 16)) - 1) as f32;
    let grey = image::GrayImage::from_fn(frame.width(), frame.height(), |x, y| {
        image::Luma([(frame.get_pixel(x, y)[0] as f32 / max * 255.0).round().clamp(0.0, 255.0) as u8])
    });
    let small = if size == grey.dimensions() {
        grey
    } else {
        image::imageops::resize(&grey, size.0, size.1, image::imageops::FilterType::Triangle)
    };
    let mut png = Vec::new();
    // Camera noise does not compress: the fast setting makes files as small as the best, 30× sooner.
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, PngFilter::Adaptive)
        .write_image(small.as_raw(), size.0, size.1, image::ExtendedColorType::L8)
        .map_err(|e| Error::Failed(format!("review page: PNG of a frame: {e}")))?;
    Ok(format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(&png)))
}

/// A component's boundary as a polygon in the picture's coordinates: per band of rows (one
/// band per picture row when the picture is smaller) the leftmost and rightmost pixel edges,
/// left edges top-down then right edges bottom-up. `None` when it needs more than
/// [`MAX_OUTLINE_POINTS`] vertices.
fn outline_points(c: &Component, sx: f64, sy: f64) -> Option<String> {
    let rows_per_band = ((1.0 / sy).floor() as u32).max(1);
    // (band, top row, last row, left x, right x past the end)
    let mut bands: Vec<(u32, u32, u32, u32, u32)> = Vec::new();
    for r in &c.runs {
        let b = r.y / rows_per_band;
        match bands.last_mut() {
            Some(last) if last.0 == b => {
                last.2 = last.2.max(r.y);
                last.3 = last.3.min(r.x0);
                last.4 = last.4.max(r.x1);
            }
            _ => bands.push((b, r.y, r.y, r.x0, r.x1)),
        }
    }
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(4 * bands.len());
    for &(_, top, last, x0, _) in &bands {
        pts.push((x0 as f64 * sx, top as f64 * sy));
        pts.push((x0 as f64 * sx, (last + 1) as f64 * sy));
    }
    for &(_, top, last, _, x1) in bands.iter().rev() {
        pts.push((x1 as f64 * sx, (last + 1) as f64 * sy));
        pts.push((x1 as f64 * sx, top as f64 * sy));
    }
    let pts: Vec<(f64, f64)> = pts.into_iter().map(|(x, y)| (round_to(x, 1), round_to(y, 1))).collect();
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(pts.len());
    for p in pts {
        if out.last() == Some(&p) {
            continue;
        }
        // A vertex between two on the same vertical or horizontal line adds nothing.
        if out.len() >= 2 {
            let (a, b) = (out[out.len() - 2], out[out.len() - 1]);
            if (a.0 == b.0 && b.0 == p.0) || (a.1 == b.1 && b.1 == p.1) {
                out.pop();
            }
        }
        out.push(p);
    }
    if out.len() > MAX_OUTLINE_POINTS {
        return None;
    }
    Some(out.iter().map(|(x, y)| format!("{x},{y}")).collect::<Vec<_>>().join(" "))
}

/// "yes", "no" or "unknown".
fn yes_no(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "unknown",
    }
}

/// Frame numbers as ranges: `0–37, 40, 45–47`.
fn ranges(v: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        parts.push(if j == i { v[i].to_string() } else { format!("{}–{}", v[i], v[j]) });
        i = j + 1;
    }
    parts.join(", ")
}

/// The h(t) plot of a side view: trusted heights, the fitted free fall, the impact time.
fn height_plot(a: &Analysis) -> Option<Plot> {
    let (plate, _) = a.plate?;
    let pts: Vec<Point> = a
        .frames
        .iter()
        .filter_map(|r| {
            a.height_m(r).map(|h| Point::xy(r.time_s * 1e3, h * 1e3).labelled(format!("frame {}", r.frame)))
        })
        .collect();
    let (t0, t1) = (a.frames.first()?.time_s * 1e3, a.frames.last()?.time_s * 1e3);
    let (t0, t1) = if t1 > t0 { (t0, t1) } else { (t0, t0 + 1.0) };
    let pad_t = (t1 - t0) * 0.02;
    let (h0, h1) = pts.iter().fold((0.0f64, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
    let h1 = if h1.is_finite() && h1 > h0 { h1 } else { h0 + 1.0 };
    let pad_h = (h1 - h0) * 0.05;
    let (h0, h1) = (h0 - pad_h, h1 + pad_h);
    let mut plot = Plot::new(
        "height",
        "centre-of-mass height above the plate",
        Axis::new("time t (ms)", "time_ms", Scale::Linear).with_range(t0 - pad_t, t1 + pad_t),
        Axis::new("height h (mm)", "height_mm", Scale::Linear).with_range(h0, h1),
    );
    plot.width = 760.0;
    plot.height = 440.0;
    plot.series.push(Series::new("h, trusted frames", "analysis", "#0072B2").points(pts));
    if let (Some(fit), Some(k), Some(ti)) = (a.fall, a.impact_frame, a.impact_time_s) {
        let tk = a.frames[k].time_s;
        let start = a.frames.iter().find(|r| r.drop.is_some()).map(|r| r.time_s).unwrap_or(tk);
        let line: Vec<Point> = (0..=60)
            .map(|i| {
                let t = start + (ti - start) * i as f64 / 60.0;
                Point::xy(t * 1e3, (plate - fit.y_px(t - tk)) * a.m_per_px() * 1e3)
            })
            .collect();
        let what = match a.fall_feature {
            Some(FallFeature::LeadingEdge) => "free-fall fit of the leading edge",
            _ => "free-fall fit",
        };
        plot.series.push(Series::new(what, "fit", "#D55E00").marker(Marker::None).line(false).points(line));
        plot.series.push(
            Series::new("impact", "fit", "#777777")
                .marker(Marker::None)
                .line(true)
                .points(vec![Point::xy(ti * 1e3, h0), Point::xy(ti * 1e3, h1)]),
        );
    }
    Some(plot)
}

const STYLE: &str = "body{font-family:Helvetica,Arial,sans-serif;margin:1em auto;max-width:1400px;padding:0 1em;\
color:#222;line-height:1.4}h1{font-size:1.5em;margin-bottom:.2em}h2{font-size:1.2em;margin:1em 0 .4em}\
.panels{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}#viewer{flex:none}#side{flex:1;min-width:420px}.stage{position:relative;line-height:0;\
background:#000}.stage img{image-rendering:pixelated;display:block}.stage svg{position:absolute;left:0;top:0}\
.controls{margin:.6em 0;display:flex;gap:.5em;align-items:center}.controls input{flex:1}\
#frame-label{font-variant-numeric:tabular-nums}#plot svg{max-width:100%;height:auto}\
table{border-collapse:collapse;font-size:.92em}td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}\
th{background:#f3f3f3;font-weight:normal}.warnings li{color:#8a3b00}.key span{display:inline-block;\
margin-right:1em}.sw{display:inline-block;width:1.4em;height:.25em;vertical-align:middle;margin-right:.3em}\
.note{font-size:.9em;color:#444;max-width:60em}";

/// How much the page enlarges a small film's pictures (CSS px per picture px).
fn display_zoom(iw: u32, ih: u32) -> f64 {
    (MAX_IMAGE_SIDE_PX as f64 / iw.max(ih).max(1) as f64).clamp(1.0, 4.0)
}

/// The page's script: show the chosen frame's picture and overlay, move the plot's marker.
const SCRIPT: &str = r#"(function () {
  var $ = function (id) { return document.getElementById(id); };
  var data = JSON.parse($('review-data').textContent);
  var frames = data.frames, slider = $('slider');
  var show = function (i) {
    i = Math.max(0, Math.min(frames.length - 1, i));
    slider.value = String(i);
    var f = frames[i], d = f.drop;
    $('frame-img').src = f.image;
    $('frame-label').textContent = 'frame ' + f.frame + ' (' + (i + 1) + ' of ' + frames.length +
      ' embedded), t = ' + f.time_ms.toFixed(3) + ' ms';
    var com = $('com'), cross = $('com-cross'), box = $('bbox'), outline = $('outline');
    var status;
    if (d) {
      com.setAttribute('cx', d.com[0]);
      com.setAttribute('cy', d.com[1]);
      com.setAttribute('class', d.trusted ? 'trusted' : 'untrusted');
      var m = data.mark;
      cross.setAttribute('d', 'M' + (d.com[0] - m) + ',' + d.com[1] + 'h' + 2 * m + 'M' + d.com[0] + ',' + (d.com[1] - m) + 'v' + 2 * m);
      cross.setAttribute('stroke', d.trusted ? '#ff2020' : '#a0a0a0');
      box.setAttribute('x', d.bbox[0]); box.setAttribute('y', d.bbox[1]);
      box.setAttribute('width', d.bbox[2]); box.setAttribute('height', d.bbox[3]);
      outline.setAttribute('points', d.outline || '');
      com.style.display = cross.style.display = '';
      outline.style.display = d.outline ? '' : 'none';
      box.style.display = d.outline ? 'none' : '';
      status = 'drop: ' + d.area_px + ' px, centre of mass ' + (d.trusted ? 'trusted' : 'not trusted (cut by the frame)') +
        (d.touches_plate ? ', on the plate' : '') + (d.outline ? '' : ', box shown (outline too detailed)');
    } else {
      com.style.display = cross.style.display = outline.style.display = box.style.display = 'none';
      status = f.repeated ? 'a held copy of the frame before: left out' : 'drop: not seen';
    }
    if (f.height_mm !== null) status += '; h = ' + f.height_mm.toFixed(3) + ' mm';
    if (f.rise_mm !== null) status += ', rise ' + f.rise_mm.toFixed(3) + ' mm';
    $('frame-status').textContent = status;
    data.tracks.forEach(function (t) {
      var seen = t.points.filter(function (p) { return p[0] <= f.frame; });
      var line = $('track-' + t.id), now = $('track-now-' + t.id);
      line.setAttribute('points', seen.map(function (p) { return p[1] + ',' + p[2]; }).join(' '));
      line.style.display = seen.length ? '' : 'none';
      var here = t.points.filter(function (p) { return p[0] === f.frame; })[0];
      if (here) { now.setAttribute('cx', here[1]); now.setAttribute('cy', here[2]); }
      now.style.display = here ? '' : 'none';
    });
    var marker = $('plot-marker'), when = $('plot-time');
    if (marker) {
      if (f.marker) { marker.setAttribute('cx', f.marker[0]); marker.setAttribute('cy', f.marker[1]); }
      marker.style.display = f.marker ? '' : 'none';
      if (f.time_x !== null) { when.setAttribute('x1', f.time_x); when.setAttribute('x2', f.time_x); }
    }
    document.body.setAttribute('data-frame', f.frame);
  };
  var step = function (k) { show(Number(slider.value) + k); };
  slider.addEventListener('input', function () { show(Number(slider.value)); });
  $('prev').addEventListener('click', function () { step(-1); });
  $('next').addEventListener('click', function () { step(1); });
  document.addEventListener('keydown', function (e) {
    if (e.target === slider) return;
    if (e.key === 'ArrowLeft') { step(-1); e.preventDefault(); }
    if (e.key === 'ArrowRight') { step(1); e.preventDefault(); }
  });
  show(Number(slider.value));
})();"#;

/// The review page of `a`; `source` is the recording, read again for the embedded frames.
pub fn page(a: &Analysis, source: &mut dyn FrameSource) -> Result<String> {
    let info = source.info().clone();
    let (w, h) = (info.width, info.height);
    let (iw, ih) = image_size(w, h);
    let (sx, sy) = (iw as f64 / w as f64, ih as f64 / h as f64);
    let to_img = |x: f64, y: f64| [round_to((x + 0.5) * sx, 2), round_to((y + 0.5) * sy, 2)];
    let chosen = embedded_frames(a);
    let plot = if a.settings.view == View::Side { height_plot(a) } else { None };
    let mapping = plot.as_ref().map(Plot::mapping);
    let view = |k: usize, frame: &Frame| -> Result<FrameView> {
        let r = &a.frames[k];
        let drop = r.drop.as_ref().map(|d| {
            let comps = a.segment(frame);
            let outline = comps.iter().find(|c| c.bbox == d.bbox).and_then(|c| outline_points(c, sx, sy));
            let [x0, y0, x1, y1] = d.bbox.map(f64::from);
            DropView {
                com: to_img(d.com_x_px, d.com_y_px),
                trusted: d.trusted,
                touches_plate: d.touches_plate && a.settings.view == View::Side,
                touches_edge: d.touches_edge,
                bbox: [
                    round_to(x0 * sx, 2),
                    round_to(y0 * sy, 2),
                    round_to((x1 + 1.0 - x0) * sx, 2),
                    round_to((y1 + 1.0 - y0) * sy, 2),
                ],
                outline,
                area_px: d.area_px,
            }
        });
        let height = a.height_m(r);
        Ok(FrameView {
            frame: k,
            time_ms: r.time_s * 1e3,
            image: frame_data_uri(frame, a.bit_depth, (iw, ih))?,
            drop,
            height_mm: height.map(|v| v * 1e3),
            rise_mm: a.rise_m(r).map(|v| v * 1e3),
            marker: mapping
                .zip(height)
                .map(|(m, h)| [round_to(m.x_px(r.time_s * 1e3), 2), round_to(m.y_px(h * 1e3), 2)]),
            time_x: mapping.map(|m| round_to(m.x_px(r.time_s * 1e3), 2)),
            repeated: r.repeated,
        })
    };
    // Frames read in order, a few at a time, and drawn in parallel.
    let mut frames = Vec::with_capacity(chosen.frames.len());
    for ks in chosen.frames.chunks(4 * rayon::current_num_threads().max(1)) {
        let read: Vec<(usize, Frame)> =
            ks.iter().map(|&k| Ok((k, source.read_frame(k)?))).collect::<Result<_>>()?;
        let drawn: Vec<FrameView> = read.par_iter().map(|(k, f)| view(*k, f)).collect::<Result<_>>()?;
        frames.extend(drawn);
    }
    let tracks: Vec<TrackView> = a
        .tracks
        .iter()
        .map(|t| TrackView {
            id: t.id,
            ejected: t.ejected,
            points: t
                .points
                .iter()
                .map(|p| {
                    let [x, y] = to_img(p.x_px, p.y_px);
                    (p.frame, x, y)
                })
                .collect(),
        })
        .collect();
    let start = chosen.frames.iter().position(|&k| Some(k) == a.impact_frame).unwrap_or(0);
    let zoom = display_zoom(iw, ih);
    let data = ReviewData { scale: [sx, sy], mark: round_to(6.0 / zoom, 3), frames, tracks };
    let json = serde_json::to_string(&data).map_err(|e| Error::Failed(format!("review page data: {e}")))?;
    Ok(compose(a, &chosen, (w, h), (iw, ih), plot.as_ref(), &data, &json, start))
}

/// The HTML around the data.
#[allow(clippy::too_many_arguments)]
fn compose(
    a: &Analysis,
    chosen: &EmbeddedFrames,
    (w, h): (u32, u32),
    (iw, ih): (u32, u32),
    plot: Option<&Plot>,
    data: &ReviewData,
    json: &str,
    start: usize,
) -> String {
    let s = a.summary();
    let video = s.video.as_str();
    let mut o = String::new();
    let _ = write!(
        o,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" \
         content=\"width=device-width\"><title>splashlab review: {}</title><style>{STYLE}</style></head><body>",
        esc(video)
    );
    let _ = write!(o, "<h1>Review of the analysis of <code>{}</code></h1>", esc(video));
    let _ = write!(
        o,
        "<p class=\"note\">{} frames at {} frames/s, {} view, {} µm/px. Step through the frames with the slider, the \
         buttons or the arrow keys; compare what is drawn with the picture before trusting the numbers.</p>",
        s.frames,
        esc(&format!("{}", s.fps)),
        esc(&format!("{:?}", s.view).to_lowercase()),
        esc(&format!("{}", s.um_per_px))
    );
    // Small films are shown enlarged; the overlay scales with the picture (its viewBox).
    let zoom = display_zoom(iw, ih);
    let (dw, dh) = ((iw as f64 * zoom).round() as u32, (ih as f64 * zoom).round() as u32);
    let _ = write!(o, "<div class=\"panels\"><div id=\"viewer\" style=\"width:{}px\">", dw.max(400));
    let _ = write!(
        o,
        "<div class=\"stage\" style=\"width:{dw}px;height:{dh}px\"><img id=\"frame-img\" alt=\"frame\" width=\"{dw}\" \
         height=\"{dh}\" src=\"{}\"><svg id=\"overlay\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{dw}\" height=\"{dh}\" \
         viewBox=\"0 0 {iw} {ih}\" data-scale-x=\"{}\" data-scale-y=\"{}\">",
        esc(data.frames.get(start).map(|f| f.image.as_str()).unwrap_or("")),
        data.scale[0],
        data.scale[1]
    );
    let sw = round_to(1.0 / zoom, 3);
    if let Some(roi) = a.settings.roi {
        let (sx, sy) = (data.scale[0], data.scale[1]);
        let _ = write!(
            o,
            "<rect id=\"roi\" x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\" fill=\"none\" stroke=\"#ffd000\" \
             stroke-width=\"{sw}\" stroke-dasharray=\"{:.3} {:.3}\"/>",
            roi.x0 as f64 * sx,
            roi.y0 as f64 * sy,
            (roi.x1 - roi.x0) as f64 * sx,
            (roi.y1 - roi.y0) as f64 * sy,
            4.0 * sw,
            3.0 * sw
        );
    }
    if let (View::Side, Some((py, _))) = (a.settings.view, a.plate) {
        let y = round_to((py + 0.5) * data.scale[1], 2);
        let _ = write!(
            o,
            "<line id=\"plate\" x1=\"0\" y1=\"{y}\" x2=\"{iw}\" y2=\"{y}\" stroke=\"#2878ff\" stroke-width=\"{sw}\"/>"
        );
    }
    for t in &data.tracks {
        let (class, colour, opacity) =
            if t.ejected { ("ejected", "#ff00ff", 1.0) } else { ("other", "#ff8c00", 0.35) };
        let _ = write!(
            o,
            "<polyline id=\"track-{id}\" class=\"track {class}\" data-track=\"{id}\" fill=\"none\" stroke=\"{colour}\" \
             stroke-opacity=\"{opacity}\" stroke-width=\"{:.3}\" points=\"\"/><circle id=\"track-now-{id}\" r=\"{:.3}\" \
             fill=\"none\" stroke=\"{colour}\" stroke-opacity=\"{opacity}\" stroke-width=\"{sw}\"/>",
            1.5 * sw,
            4.0 * sw,
            id = t.id
        );
    }
    let _ = write!(
        o,
        "<polygon id=\"outline\" points=\"\" fill=\"none\" stroke=\"#00e000\" stroke-width=\"{sw}\"/>\
         <rect id=\"bbox\" fill=\"none\" stroke=\"#00e000\" stroke-width=\"{sw}\" stroke-dasharray=\"{:.3} {:.3}\"/>\
         <path id=\"com-cross\" fill=\"none\" stroke-width=\"{:.3}\"/><circle id=\"com\" r=\"{:.3}\" fill=\"none\" \
         stroke=\"none\"/></svg></div>",
        3.0 * sw,
        2.0 * sw,
        1.5 * sw,
        2.0 * sw
    );
    let _ = write!(
        o,
        "<div class=\"controls\"><button id=\"prev\" type=\"button\">◀ prev</button><input id=\"slider\" type=\"range\" \
         min=\"0\" max=\"{}\" step=\"1\" value=\"{start}\" aria-label=\"embedded frame\"><button id=\"next\" \
         type=\"button\">next ▶</button></div><div id=\"frame-label\"></div><div id=\"frame-status\" class=\"note\"></div>",
        data.frames.len().saturating_sub(1)
    );
    // The key names only what this page draws.
    let key = [
        ("#00e000", "drop outline (dashed: its box)", true),
        ("#ff2020", "centre of mass (grey: not trusted)", true),
        ("#2878ff", "plate surface", a.settings.view == View::Side && a.plate.is_some()),
        ("#ffd000", "region analysed", a.settings.roi.is_some()),
        ("#ff00ff", "ejected track", data.tracks.iter().any(|t| t.ejected)),
        ("#ffc680", "other track", data.tracks.iter().any(|t| !t.ejected)),
    ];
    o.push_str("<p class=\"key note\">");
    for (colour, what, _) in key.iter().filter(|k| k.2) {
        let _ = write!(o, "<span><i class=\"sw\" style=\"background:{colour}\"></i>{}</span>", esc(what));
    }
    o.push_str("</p>");
    // Which frames are here.
    let why = {
        let mut parts = vec![if chosen.every == 1 {
            "every frame".to_string()
        } else {
            format!("one frame in {k}: 0, {k}, {}, …", 2 * chosen.every, k = chosen.every)
        }];
        if let Some(k) = a.impact_frame {
            parts.push(format!("the impact frame {k}"));
        }
        if let Some(k) = max_rise_frame(a) {
            parts.push(format!("the frame of the highest rise {k}"));
        }
        let mut ej: Vec<usize> = data
            .tracks
            .iter()
            .filter(|t| t.ejected)
            .filter_map(|t| t.points.first().map(|p| p.0))
            .filter(|k| chosen.frames.binary_search(k).is_ok())
            .collect();
        ej.sort_unstable();
        ej.dedup();
        if !ej.is_empty() {
            parts.push(format!("the first frames of ejected tracks ({})", ranges(&ej)));
        }
        parts.join(", ")
    };
    let left_out = if chosen.events_left_out > 0 {
        format!(
            " The first frames of {} ejected tracks are not embedded, to keep the page within {MAX_EMBEDDED_FRAMES} frames.",
            chosen.events_left_out
        )
    } else {
        String::new()
    };
    let _ = write!(
        o,
        "<p id=\"embedded\" class=\"note\" data-frames=\"{}\">{} of {} frames embedded ({}): {}. Pictures are {iw} × {ih} \
         px (the recording is {w} × {h} px), 8-bit grey; a point (x, y) px of the recording is drawn at \
         ((x + 0.5)·{}, (y + 0.5)·{}).{}</p>",
        esc(&chosen.frames.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(",")),
        chosen.frames.len(),
        a.frames.len(),
        esc(&why),
        esc(&ranges(&chosen.frames)),
        esc(&format!("{:.4}", data.scale[0])),
        esc(&format!("{:.4}", data.scale[1])),
        esc(&left_out)
    );
    o.push_str("</div><div id=\"side\">");
    // The plot, with the marker the script moves.
    o.push_str("<div id=\"plot\">");
    match plot {
        Some(p) => {
            let svg = p.to_svg();
            let body = svg.strip_suffix("</svg>").unwrap_or(&svg);
            let (y_bottom, y_top) = p.mapping().y_ends_px();
            let _ = write!(
                o,
                "{body}<line id=\"plot-time\" x1=\"0\" y1=\"{y_top}\" x2=\"0\" y2=\"{y_bottom}\" stroke=\"#009E73\" \
                 stroke-width=\"1.5\"/><circle id=\"plot-marker\" r=\"7\" fill=\"none\" stroke=\"#009E73\" \
                 stroke-width=\"2.5\"/></svg>"
            );
            o.push_str(
                "<p class=\"note\">Blue: height of the centre of mass above the plate in frames where it is trusted; \
                 red: the free fall fitted before impact (the impact speed U comes from it); grey: the impact time; \
                 green: the frame shown.</p>",
            );
        }
        None => o.push_str("<p class=\"note\">No h(t) plot: heights are measured in side views only.</p>"),
    }
    o.push_str("</div>");
    summary_table(&mut o, a);
    metrics_table(&mut o, &s);
    let _ = write!(
        o,
        "<h2>Warnings ({})</h2><div id=\"warnings\" data-count=\"{}\">",
        s.warnings.len(),
        s.warnings.len()
    );
    if s.warnings.is_empty() {
        o.push_str("<p class=\"note\">None: the analysis raised no warning.</p>");
    } else {
        o.push_str("<ul class=\"warnings\">");
        for w in &s.warnings {
            let _ = write!(o, "<li class=\"warning\">{}</li>", esc(w));
        }
        o.push_str("</ul>");
    }
    o.push_str("</div></div></div>");
    let _ = write!(
        o,
        "<div id=\"review-data\" hidden>{}</div><script>{SCRIPT}</script></body></html>",
        esc(json)
    );
    o
}

/// The key numbers of `summary.json`.
fn summary_table(o: &mut String, a: &Analysis) {
    let s = a.summary();
    let dash = || "—".to_string();
    let f = |v: Option<f64>, scale: f64, places: usize, unit: &str| {
        v.filter(|v| v.is_finite()).map(|v| format!("{:.*} {unit}", places, v * scale)).unwrap_or_else(dash)
    };
    let lower =
        if s.rising_at_end == Some(true) { " (a lower bound: the film ends while it rises)" } else { "" };
    let rows: Vec<(&str, &str, String)> = vec![
        ("impact_frame", "impact frame", s.impact_frame.map(|k| k.to_string()).unwrap_or_else(dash)),
        ("impact_time_s", "impact time", f(s.impact_time_s, 1e3, 4, "ms")),
        (
            "impact_speed_m_s",
            "impact speed U",
            match (s.impact_speed_m_s, s.impact_speed_err_m_s) {
                (Some(u), Some(e)) => format!("{u:.4} ± {e:.4} m/s"),
                (Some(u), None) => format!("{u:.4} m/s"),
                _ => dash(),
            },
        ),
        (
            "fit_feature",
            "free-fall fit of",
            match s.fit_feature {
                Some(FallFeature::CentreOfMass) => "centre of mass",
                Some(FallFeature::LeadingEdge) => "leading edge",
                None => "—",
            }
            .to_string()
                + &s.fit_frames.map(|n| format!(", {n} frames")).unwrap_or_default()
                + &s.fit_rms_px.map(|r| format!(", rms {r:.3} px")).unwrap_or_default(),
        ),
        ("max_rise_m", "max rise", f(s.max_rise_m, 1e3, 4, "mm") + lower),
        ("ep_over_ek", "E_p/E_k", s.ep_over_ek.map(|v| format!("{v:.4}{lower}")).unwrap_or_else(dash)),
        ("bounced", "bounced", yes_no(s.bounced).to_string()),
        ("detached", "detached", yes_no(s.detached).to_string()),
        ("splashed", "splashed", format!("{} ({} ejected)", yes_no(Some(s.splashed)), s.ejected_count)),
        (
            "background_method",
            "background",
            format!("{} ({} frames)", s.background_method, s.background_frames),
        ),
        (
            "plate_y_px",
            "plate surface",
            s.plate_y_px
                .map(|y| format!("y = {y:.2} px ({})", s.plate_line.unwrap_or("")))
                .unwrap_or_else(dash),
        ),
        (
            "threshold_relative_darkness",
            "threshold",
            format!("{:.3} relative darkness ({})", s.threshold_relative_darkness, s.threshold_source),
        ),
        (
            "roi",
            "region analysed",
            s.roi
                .map(|r| format!("x {}..{}, y {}..{} px", r.x0, r.x1, r.y0, r.y1))
                .unwrap_or("whole frame".into()),
        ),
        (
            "drop_lost_frame",
            "drop lost from frame",
            s.drop_lost_frame.map(|k| k.to_string()).unwrap_or_else(dash),
        ),
        ("other_drops", "other drops in view", s.other_drops.to_string()),
        ("drop_radius_m", "drop radius", f(s.drop_radius_m, 1e3, 4, "mm")),
    ];
    o.push_str("<h2>Summary</h2><table id=\"summary\">");
    for (key, label, value) in rows {
        let _ =
            write!(o, "<tr data-key=\"{}\"><th>{}</th><td>{}</td></tr>", esc(key), esc(label), esc(&value));
    }
    o.push_str("</table>");
}

/// The impact metrics (`docs/metrics.md`), each rounded to its uncertainty's two significant
/// digits with the way that uncertainty was found, and "unknown" (or why) where there is none.
fn metrics_table(o: &mut String, s: &super::Summary) {
    use super::metrics::with_error;
    use crate::readable::{sig, to_step};
    let m = &s.metrics;
    let unknown = |why: &Option<String>| match why {
        Some(w) => format!("unknown: {w}"),
        None => "unknown".to_string(),
    };
    let both = |v: Option<f64>, e: Option<f64>, scale: f64, unit: &str| match (v, e) {
        (Some(v), Some(e)) if v.is_finite() && e.is_finite() => {
            Some(format!("{} {unit}", with_error(v, e, scale)))
        }
        (Some(v), None) if v.is_finite() => Some(format!("{} {unit} (error unknown)", sig(v * scale, 3))),
        _ => None,
    };
    let method = |key: &str| m.uncertainty_methods.get(key).copied().unwrap_or("").to_string();
    let px_um = s.um_per_px;
    let frame_ms = if s.fps > 0.0 { 1e3 / s.fps } else { f64::NAN };
    let quartiles = |q: Option<super::metrics::Quartiles>, f: &dyn Fn(f64) -> String, unit: &str| {
        q.map(|q| format!("median {} {unit} (quartiles {}–{})", f(q.median), f(q.q1), f(q.q3)))
    };
    let none_ejected = || {
        if s.ejected_count == 0 {
            "none ejected".to_string()
        } else {
            "unknown".to_string()
        }
    };
    let rows: Vec<(&str, &str, String, String)> = vec![
        (
            "d0_m",
            "pre-impact diameter D₀",
            both(m.d0_m, m.d0_err_m, 1e3, "mm")
                .map(|v| v + &m.d0_frames.map(|n| format!(" (over {n} frames)")).unwrap_or_default())
                .unwrap_or_else(|| "unknown".into()),
            method("d0_m"),
        ),
        (
            "beta_max",
            "maximum spreading β_max (time after contact)",
            match both(m.beta_max, m.beta_max_err, 1.0, "") {
                Some(b) => {
                    b.trim_end().to_string()
                        + &m.beta_max_time_s
                            .map(|t| format!(" at {} ms", to_step(t * 1e3, frame_ms)))
                            .unwrap_or_default()
                }
                None => "unknown".into(),
            },
            method("beta_max"),
        ),
        (
            "contact_time_s",
            "contact time",
            both(m.contact_time_s, m.contact_time_err_s, 1e3, "ms")
                .unwrap_or_else(|| unknown(&m.contact_time_missing)),
            method("contact_time_s"),
        ),
        (
            "restitution",
            "restitution e = v_up/v_down",
            both(m.restitution, m.restitution_err, 1.0, "")
                .map(|e| e.trim_end().to_string())
                .unwrap_or_else(|| unknown(&m.restitution_missing)),
            method("restitution"),
        ),
        (
            "max_rise_m",
            "rise of the centre of mass h_max",
            s.max_rise_m
                .filter(|h| h.is_finite())
                .map(|h| format!("{} mm", to_step(h * 1e3, px_um * 1e-3)))
                .unwrap_or_else(|| "unknown".into()),
            format!("not estimated; shown to the pixel ({} µm)", sig(px_um, 3)),
        ),
        (
            "ejected_diameter_um",
            "ejected objects' diameter",
            quartiles(m.ejected_diameter_um, &|v| to_step(v, px_um), "µm")
                .map(|q| format!("{q}, {} objects", s.ejected_count))
                .unwrap_or_else(none_ejected),
            method("ejected_diameter_um"),
        ),
        (
            "ejected_speed_m_s",
            "ejected objects' speed",
            quartiles(m.ejected_speed_m_s, &|v| sig(v, 2), "m/s").unwrap_or_else(none_ejected),
            method("ejected_speed_m_s"),
        ),
    ];
    o.push_str(
        "<h2>Impact metrics</h2><table id=\"metrics\"><tr><th>metric</th><th>value ± uncertainty</th>\
         <th>uncertainty from</th></tr>",
    );
    for (key, label, value, how) in rows {
        let _ = write!(
            o,
            "<tr data-key=\"{}\"><th>{}</th><td>{}</td><td class=\"note\">{}</td></tr>",
            esc(key),
            esc(label),
            esc(&value),
            esc(&how)
        );
    }
    o.push_str("</table>");
}

/// A path segment with everything but unreserved characters percent-encoded.
fn url_segment(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => (b as char).to_string(),
            _ => format!("%{b:02X}"),
        })
        .collect()
}

/// A batch's `index.html`: each run's status and key numbers, linking its `runs/RUN_ID/review.html`
/// where `has_page(run_id)` says it exists.
pub fn batch_index(outcomes: &[Outcome], has_page: &dyn Fn(&str) -> bool) -> String {
    let mut o = String::new();
    let ok = outcomes.iter().filter(|r| r.status == "ok").count();
    let _ = write!(
        o,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>splashlab batch: {} runs</title>\
         <style>{STYLE}</style></head><body><h1>Batch: {} runs, {ok} ok, {} failed</h1><p class=\"note\">Each run's \
         page shows its frames with what the analysis saw, its h(t) and its warnings. The numbers are those of \
         <code>outcomes.csv</code>.</p><table id=\"runs\"><tr><th>run</th><th>status</th><th>video</th><th>impact frame</th>\
         <th>U (m/s)</th><th>bounced</th><th>splashed</th><th>E_p/E_k</th><th>max rise (mm)</th><th>error</th></tr>",
        outcomes.len(),
        outcomes.len(),
        outcomes.len() - ok
    );
    let opt =
        |v: Option<f64>, scale: f64| v.map(|v| format!("{:.4}", v * scale)).unwrap_or_else(|| "—".into());
    for r in outcomes {
        let run = if r.status == "ok" && has_page(&r.run_id) {
            format!("<a href=\"runs/{}/review.html\">{}</a>", esc(&url_segment(&r.run_id)), esc(&r.run_id))
        } else {
            esc(&r.run_id)
        };
        let u = match (r.impact_speed_m_s, r.impact_speed_err_m_s) {
            (Some(u), Some(e)) => format!("{u:.4} ± {e:.4}"),
            (u, _) => opt(u, 1.0),
        };
        let splashed = match r.splashed {
            Some(s) => format!("{} ({})", yes_no(Some(s)), r.ejected_count.unwrap_or(0)),
            None => "—".into(),
        };
        let _ = write!(
            o,
            "<tr data-run=\"{}\" data-status=\"{}\"><td>{run}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.run_id),
            esc(&r.status),
            esc(&r.status),
            esc(&r.video),
            r.impact_frame.map(|k| k.to_string()).unwrap_or_else(|| "—".into()),
            esc(&u),
            if r.status == "ok" { yes_no(r.bounced) } else { "—" },
            esc(&splashed),
            opt(r.ep_over_ek, 1.0),
            opt(r.max_rise_m, 1e3),
            esc(r.error.as_deref().unwrap_or(""))
        );
    }
    o.push_str("</table></body></html>");
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::segment::Run;
    use crate::analysis::{analyze, AnalysisSettings};
    use crate::video::synth::{BallisticDrop, ImpactOutcome, SynthCamera};

    /// Tags open and close in order (void elements aside, script text skipped); ids are unique.
    fn assert_well_formed(html: &str) {
        const VOID: &[&str] = &["meta", "img", "input", "br", "hr", "link"];
        let mut stack: Vec<String> = Vec::new();
        let mut ids = std::collections::HashSet::new();
        let mut rest = html.strip_prefix("<!DOCTYPE html>").expect("a doctype first");
        while let Some(i) = rest.find('<') {
            rest = &rest[i + 1..];
            let end = rest.find('>').expect("every tag ends");
            let tag = &rest[..end];
            rest = &rest[end + 1..];
            let name: String =
                tag.trim_start_matches('/').chars().take_while(|c| c.is_ascii_alphanumeric()).collect();
            if let Some(at) = tag.find(" id=\"") {
                let id = &tag[at + 5..];
                assert!(ids.insert(id[..id.find('"').unwrap()].to_string()), "id repeated: {tag}");
            }
            if tag.starts_with('/') {
                assert_eq!(stack.pop().as_deref(), Some(name.as_str()), "</{name}> closes something else");
            } else if !tag.ends_with('/') && !VOID.contains(&name.as_str()) {
                if name == "script" || name == "style" {
                    let close = format!("</{name}>");
                    rest = &rest[rest.find(&close).expect("script and style close")..];
                }
                stack.push(name);
            }
        }
        assert!(stack.is_empty(), "left open: {stack:?}");
    }

    fn long_bounce() -> (Analysis, crate::video::synth::SynthVideo) {
        let cam = SynthCamera { fps: 3000.0, seed: 31, ..SynthCamera::new(View::Side, 100, 200) };
        let drop = BallisticDrop {
            impact_speed_m_s: 0.5,
            frames_before_impact: 26,
            frames_after_impact: 300,
            outcome: ImpactOutcome::Bounce { restitution: 0.3 },
            ..BallisticDrop::default()
        };
        let mut video = drop.video(&cam);
        let settings = AnalysisSettings { um_per_px: cam.um_per_px, ..AnalysisSettings::default() };
        (analyze(&mut video, &settings).unwrap(), video)
    }

    #[test]
    fn frame_choice_stays_within_the_bound_and_keeps_the_events() {
        let all = choose_frames(40, &[12], &[13, 20], 150);
        assert_eq!((all.frames, all.every), ((0..40).collect::<Vec<_>>(), 1));
        let wanted: Vec<usize> = (0..300).map(|i| 1000 + 7 * i).collect();
        let c = choose_frames(10_000, &[5000, 9_999], &wanted, 150);
        assert!(c.frames.len() <= 150, "{} frames", c.frames.len());
        assert!(c.frames.contains(&5000) && c.frames.contains(&9_999));
        let kept = wanted.iter().filter(|k| c.events.contains(k)).count();
        assert!(c.events.iter().all(|k| c.frames.contains(k)));
        assert_eq!(kept + c.events_left_out, wanted.len());
        assert!(kept >= 70, "{kept} of the ejected tracks' first frames kept");
        assert!(c.frames.windows(2).all(|w| w[0] < w[1]));
        assert!((0..10_000).step_by(c.every).all(|k| c.frames.contains(&k)));
        assert_eq!(image_size(560, 300), (480, 257));
        assert_eq!(image_size(100, 200), (100, 200));
    }

    #[test]
    fn outline_follows_the_rows_ends() {
        let runs =
            vec![Run { y: 10, x0: 2, x1: 5 }, Run { y: 11, x0: 1, x1: 6 }, Run { y: 12, x0: 2, x1: 5 }];
        let c = Component {
            area_px: 11,
            centroid_x_px: 3.0,
            centroid_y_px: 11.0,
            bbox: [1, 10, 5, 12],
            touches_edge: false,
            touches_plate: false,
            runs,
        };
        assert_eq!(
            outline_points(&c, 1.0, 1.0).unwrap(),
            "2,10 2,11 1,11 1,12 2,12 2,13 5,13 5,12 6,12 6,11 5,11 5,10"
        );
        // Halved: two rows a band, the picture's coordinates.
        assert_eq!(outline_points(&c, 0.5, 0.5).unwrap(), "0.5,5 0.5,6 1,6 1,6.5 2.5,6.5 2.5,6 3,6 3,5");
    }

    #[test]
    fn page_is_well_formed_escaped_and_bounded() {
        let (mut a, mut video) = long_bounce();
        let n = a.frames.len();
        assert!(n > MAX_EMBEDDED_FRAMES, "{n} frames");
        a.warnings.push("a <script>alert(1)</script> & \"quoted\" warning".into());
        a.video = "films/<b>drop</b> & co.tif".into();
        let html = page(&a, &mut video).unwrap();
        assert_well_formed(&html);
        assert!(!html.contains("<script>alert") && !html.contains("<b>drop"));
        assert!(html.contains("<li class=\"warning\">a &lt;script&gt;alert(1)&lt;/script&gt; &amp; &quot;quoted&quot; warning</li>"));
        assert!(html.contains("<title>splashlab review: films/&lt;b&gt;drop&lt;/b&gt; &amp; co.tif</title>"));
        assert_eq!(html.matches("<input ").count(), 1);
        assert!(html.contains("type=\"range\""));
        // Frames: within the bound, the events among them, each picture once (and the first shown).
        let listed = html.split("data-frames=\"").nth(1).unwrap();
        let frames: Vec<usize> =
            listed[..listed.find('"').unwrap()].split(',').map(|k| k.parse().unwrap()).collect();
        assert!(
            frames.len() <= MAX_EMBEDDED_FRAMES && frames.len() >= MAX_EMBEDDED_FRAMES / 2,
            "{}",
            frames.len()
        );
        assert_eq!(frames, embedded_frames(&a).frames);
        assert!(frames.contains(&a.impact_frame.unwrap()));
        assert!(frames.contains(&max_rise_frame(&a).unwrap()));
        assert_eq!(html.matches("data:image/png;base64,").count(), frames.len() + 1);
        assert!(html.contains(&format!("{} of {n} frames embedded", frames.len())));
        // The data the script reads: one record per embedded frame, centres scaled (here 1:1).
        let start =
            html.find("<div id=\"review-data\" hidden>").unwrap() + "<div id=\"review-data\" hidden>".len();
        let text = &html[start..start + html[start..].find("</div>").unwrap()];
        let data: serde_json::Value = serde_json::from_str(
            &text.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&"),
        )
        .unwrap();
        assert_eq!(data["frames"].as_array().unwrap().len(), frames.len());
        let k = a.impact_frame.unwrap();
        let at = frames.iter().position(|&f| f == k).unwrap();
        let d = a.frames[k].drop.as_ref().unwrap();
        let com = &data["frames"][at]["drop"]["com"];
        assert!((com[0].as_f64().unwrap() - (d.com_x_px + 0.5)).abs() < 0.01, "{com}");
        assert!((com[1].as_f64().unwrap() - (d.com_y_px + 0.5)).abs() < 0.01, "{com}");
        assert!(data["frames"][at]["drop"]["outline"].is_string());
        assert!(data["frames"][at]["marker"].is_array());
        // Everything a user checks is stated.
        for key in [
            "impact_frame",
            "impact_speed_m_s",
            "max_rise_m",
            "ep_over_ek",
            "bounced",
            "detached",
            "splashed",
            "background_method",
            "fit_feature",
        ] {
            assert!(html.contains(&format!("<tr data-key=\"{key}\">")), "{key}");
        }
        println!("{} frames: {} bytes, {} embedded", n, html.len(), frames.len());
    }

    /// The text of the `<td>` cells of the metrics table's row `key`.
    fn metrics_cells(html: &str, key: &str) -> Vec<String> {
        let table = &html[html.find("<table id=\"metrics\">").expect("the metrics table")..];
        let table = &table[..table.find("</table>").unwrap()];
        let row =
            &table[table.find(&format!("<tr data-key=\"{key}\">")).unwrap_or_else(|| panic!("{key}"))..];
        let row = &row[..row.find("</tr>").unwrap()];
        row.split("<td")
            .skip(1)
            .map(|c| c[c.find('>').unwrap() + 1..c.find("</td>").unwrap()].to_string())
            .collect()
    }

    #[test]
    fn page_shows_the_impact_metrics_rounded_to_their_errors_and_why_one_is_missing() {
        // A side-view rebound (squash, spread, lift-off at e U) that gives every metric of a side view.
        let cam = SynthCamera { fps: 2000.0, seed: 41, ..SynthCamera::new(View::Side, 160, 240) };
        let drop = BallisticDrop {
            drop_radius_px: 20.0,
            impact_speed_m_s: 0.5,
            frames_before_impact: 20,
            frames_after_impact: 50,
            impact_phase: 0.37,
            outcome: ImpactOutcome::Rebound {
                restitution: 0.3,
                beta_max: 1.5,
                contact_time_s: 12.0 / cam.fps,
            },
            ..BallisticDrop::default()
        };
        let mut video = drop.video(&cam);
        let settings = AnalysisSettings { um_per_px: cam.um_per_px, ..AnalysisSettings::default() };
        let mut a = analyze(&mut video, &settings).unwrap();
        let s = a.summary();
        let m = &s.metrics;
        let html = page(&a, &mut video).unwrap();
        assert_well_formed(&html);
        let mm = |v: Option<f64>, e: Option<f64>, scale: f64| {
            super::super::metrics::with_error(v.unwrap(), e.unwrap(), scale)
        };
        assert_eq!(
            metrics_cells(&html, "d0_m")[0],
            format!("{} mm (over {} frames)", mm(m.d0_m, m.d0_err_m, 1e3), m.d0_frames.unwrap())
        );
        assert!(metrics_cells(&html, "d0_m")[1].contains("standard deviation over the free-fall frames"));
        assert!(metrics_cells(&html, "beta_max")[0]
            .starts_with(&format!("{} at ", mm(m.beta_max, m.beta_max_err, 1.0))));
        assert_eq!(
            metrics_cells(&html, "contact_time_s")[0],
            format!("{} ms", mm(m.contact_time_s, m.contact_time_err_s, 1e3))
        );
        let e = metrics_cells(&html, "restitution");
        assert_eq!(e[0], mm(m.restitution, m.restitution_err, 1.0));
        assert!((m.restitution.unwrap() - 0.3).abs() < 0.02, "{:?}", m.restitution);
        assert!(e[1].contains("in quadrature"), "{e:?}");
        let h = metrics_cells(&html, "max_rise_m");
        assert!(h[0].ends_with(" mm") && h[1].contains("not estimated"), "{h:?}");
        assert_eq!(metrics_cells(&html, "ejected_diameter_um")[0], "none ejected");
        // No float noise where a person reads.
        let table = &html[html.find("<table id=\"metrics\">").unwrap()..];
        let table = &table[..table.find("</table>").unwrap()];
        assert!(!table.contains("000000") && !table.contains("99999") && !table.contains("NaN"), "{table}");
        println!("{}", table.replace("</tr>", "</tr>\n"));
        // A metric the film does not give says so, with the reason.
        a.metrics.restitution = None;
        a.metrics.restitution_err = None;
        a.metrics.restitution_missing = Some("the drop never lifts off".into());
        a.metrics.d0_m = None;
        let html = page(&a, &mut video).unwrap();
        assert_eq!(metrics_cells(&html, "restitution")[0], "unknown: the drop never lifts off");
        assert_eq!(metrics_cells(&html, "d0_m")[0], "unknown");
    }

    #[test]
    fn batch_index_links_pages_and_escapes() {
        let row = |id: &str, status: &str, error: Option<&str>| Outcome {
            run_id: id.into(),
            video: "v/<x>.tif".into(),
            particle: None,
            liquid: None,
            radius_m: None,
            particle_density_kg_m3: None,
            viscosity_pa_s: None,
            surface_tension_n_m: None,
            impact_speed_m_s: (status == "ok").then_some(0.5),
            impact_speed_err_m_s: (status == "ok").then_some(0.001),
            particle_weber: None,
            stokes: None,
            splashed: (status == "ok").then_some(true),
            ejected_count: (status == "ok").then_some(3),
            bounced: None,
            ep_over_ek: None,
            max_rise_m: None,
            status: status.into(),
            error: error.map(String::from),
            view: None,
            impact_speed_source: None,
            detached: None,
            impact_frame: (status == "ok").then_some(34),
            frames: None,
            manifest_line: 2,
            ..Outcome::default()
        };
        let runs =
            [row("a b&c", "ok", None), row("gone", "failed", Some("no <file>")), row("nopage", "ok", None)];
        let html = batch_index(&runs, &|id| id != "nopage");
        assert_well_formed(&html);
        assert!(html.contains("<a href=\"runs/a%20b%26c/review.html\">a b&amp;c</a>"), "{html}");
        assert!(!html.contains("runs/gone/") && !html.contains("runs/nopage/"));
        assert!(html.contains("no &lt;file&gt;") && html.contains("v/&lt;x&gt;.tif"));
        assert!(html.contains("0.5000 ± 0.0010") && html.contains("yes (3)") && html.contains("unknown"));
        assert!(html.contains("3 runs, 2 ok, 1 failed"));
    }
}
