//! Labels burnt into the overlay PNGs, as Fiji stamps its frames: the frame number and the
//! time relative to impact in the top-left corner, a scale bar of a round length in the
//! bottom-right, each on a black box so it reads on any background. Text is drawn with the
//! 8×8 bitmap font of `font8x8` (no font file shipped), enlarged to 2× on frames 400 px wide
//! or more.

use font8x8::{UnicodeFonts, BASIC_FONTS, LATIN_FONTS};
use image::{Rgb, RgbImage};

/// What is written on a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    /// The frame's number in the video.
    pub frame: usize,
    /// Time since impact (s); `None` when the analysis found no impact (the frame's own time
    /// is written then, and says so).
    pub time_since_impact_s: Option<f64>,
    /// The frame's own time (s), for when there is no impact time.
    pub time_s: f64,
    /// The frame interval (s): times are written to the decimals that resolve it.
    pub frame_interval_s: f64,
    /// The scale (m per pixel); no bar when not finite or not positive.
    pub m_per_px: f64,
}

/// Where the labels went, for tests and callers: each as (x0, y0, width, height) in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Burnt {
    /// The box holding the frame number and the time.
    pub text_box: (u32, u32, u32, u32),
    /// The scale bar's box (bar and its length), when one fits.
    pub bar_box: Option<(u32, u32, u32, u32)>,
    /// The bar itself: its length in metres and in pixels.
    pub bar_m: Option<f64>,
    pub bar_px: Option<u32>,
}

/// Round bar lengths (m): 1, 2, 5 times powers of ten from 1 µm to 1 m.
fn round_lengths() -> impl Iterator<Item = f64> {
    (-6..=0).flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
}

/// The longest round length whose bar spans at most a fifth of a frame `width_px` wide (at
/// least 10 pixels), and its pixel length.
pub fn scale_bar(width_px: u32, m_per_px: f64) -> Option<(f64, u32)> {
    if !(m_per_px.is_finite() && m_per_px > 0.0) {
        return None;
    }
    round_lengths()
        .map(|l| (l, (l / m_per_px).round()))
        .filter(|&(_, px)| px >= 10.0 && px <= width_px as f64 / 5.0)
        .last()
        .map(|(l, px)| (l, px as u32))
}

/// A length as the bar's caption: `500 µm`, `1 mm`, `2 cm`.
pub fn length_text(m: f64) -> String {
    let (v, unit) = if m < 1e-3 {
        (m * 1e6, "µm")
    } else if m < 1e-2 {
        (m * 1e3, "mm")
    } else if m < 1.0 {
        (m * 1e2, "cm")
    } else {
        (m, "m")
    };
    format!("{} {unit}", crate::readable::short(v, 3))
}

/// The lines of the top-left box.
pub fn text_lines(l: &Labels) -> Vec<String> {
    let ms = |t: f64| crate::readable::to_step(t * 1e3, l.frame_interval_s * 1e3);
    let time = match l.time_since_impact_s {
        Some(t) => format!("t = {}{} ms", if t > 0.0 { "+" } else { "" }, ms(t)),
        None => format!("t = {} ms (no impact)", ms(l.time_s)),
    };
    vec![format!("frame {}", l.frame), time]
}

fn glyph(c: char) -> [u8; 8] {
    BASIC_FONTS
        .get(c)
        .or_else(|| LATIN_FONTS.get(c))
        .unwrap_or_else(|| BASIC_FONTS.get('?').unwrap_or([0; 8]))
}

/// The pixel width of `text` at `scale`.
fn text_width(text: &str, scale: u32) -> u32 {
    text.chars().count() as u32 * 8 * scale
}

fn fill(img: &mut RgbImage, (x0, y0, w, h): (u32, u32, u32, u32), colour: Rgb<u8>) {
    for y in y0..(y0 + h).min(img.height()) {
        for x in x0..(x0 + w).min(img.width()) {
            img.put_pixel(x, y, colour);
        }
    }
}

fn draw_text(img: &mut RgbImage, x0: u32, y0: u32, text: &str, scale: u32, colour: Rgb<u8>) {
    for (i, c) in text.chars().enumerate() {
        let rows = glyph(c);
        for (gy, row) in rows.iter().enumerate() {
            for gx in 0..8u32 {
                if row >> gx & 1 == 1 {
                    let (x, y) = (x0 + (i as u32 * 8 + gx) * scale, y0 + gy as u32 * scale);
                    fill(img, (x, y, scale, scale), colour);
                }
            }
        }
    }
}

/// Burn the labels into `img`; pixels outside the returned boxes are left as they were.
pub fn burn_in(img: &mut RgbImage, l: &Labels) -> Burnt {
    let (w, h) = img.dimensions();
    let scale = if w >= 400 { 2 } else { 1 };
    let (pad, line) = (2 * scale, 10 * scale);
    let white = Rgb([255, 255, 255]);
    let black = Rgb([0, 0, 0]);
    let lines = text_lines(l);
    let text_w = lines.iter().map(|t| text_width(t, scale)).max().unwrap_or(0);
    let text_box = (0, 0, (text_w + 2 * pad).min(w), (line * lines.len() as u32 + 2 * pad).min(h));
    fill(img, text_box, black);
    for (i, t) in lines.iter().enumerate() {
        draw_text(img, pad, pad + i as u32 * line, t, scale, white);
    }
    let mut burnt = Burnt { text_box, bar_box: None, bar_m: None, bar_px: None };
    if let Some((m, px)) = scale_bar(w, l.m_per_px) {
        let caption = length_text(m);
        let bar_h = 3 * scale;
        let box_w = px.max(text_width(&caption, scale)) + 2 * pad;
        let box_h = line + bar_h + 3 * pad;
        if box_w + 2 < w && box_h + text_box.3 + 2 < h {
            let (bx, by) = (w - box_w - 2, h - box_h - 2);
            fill(img, (bx, by, box_w, box_h), black);
            // The caption centred above the bar, the bar at the box's bottom.
            let cx = bx + (box_w - text_width(&caption, scale)) / 2;
            draw_text(img, cx, by + pad, &caption, scale, white);
            fill(img, (bx + (box_w - px) / 2, by + box_h - pad - bar_h, px, bar_h), white);
            burnt.bar_box = Some((bx, by, box_w, box_h));
            burnt.bar_m = Some(m);
            burnt.bar_px = Some(px);
        }
    }
    burnt
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels() -> Labels {
        Labels {
            frame: 37,
            time_since_impact_s: Some(0.000_483_870_967_7),
            time_s: 0.006,
            frame_interval_s: 1.0 / 6200.0,
            m_per_px: 20e-6,
        }
    }

    fn inside((x0, y0, w, h): (u32, u32, u32, u32), x: u32, y: u32) -> bool {
        x >= x0 && x < x0 + w && y >= y0 && y < y0 + h
    }

    #[test]
    fn frame_time_and_a_round_scale_bar_are_burnt_in_and_nothing_else_changes() {
        let grey = Rgb([90, 90, 90]);
        let mut img = RgbImage::from_pixel(320, 200, grey);
        let before = img.clone();
        let b = burn_in(&mut img, &labels());
        assert_eq!(text_lines(&labels()), vec!["frame 37".to_string(), "t = +0.48 ms".into()]);
        // 320 px at 20 µm/px is 6.4 mm: the bar is 1 mm (at most a fifth), 50 px.
        assert_eq!(b.bar_m, Some(1e-3));
        assert_eq!(b.bar_px, Some((1e-3f64 / 20e-6).round() as u32));
        let bar_box = b.bar_box.unwrap();
        // The bar: the longest white run on one row of its box is the bar's length.
        let longest_run = (bar_box.1..bar_box.1 + bar_box.3)
            .map(|y| {
                let (mut best, mut run) = (0, 0);
                for x in bar_box.0..bar_box.0 + bar_box.2 {
                    run = if img.get_pixel(x, y) == &Rgb([255, 255, 255]) { run + 1 } else { 0 };
                    best = best.max(run);
                }
                best
            })
            .max()
            .unwrap();
        assert_eq!(longest_run, 50);
        // The text: white pixels in the top-left corner, on black.
        let (tx, ty, tw, th) = b.text_box;
        assert!(tx == 0 && ty == 0 && tw < 160 && th < 40, "{:?}", b.text_box);
        let white = (0..th)
            .flat_map(|y| (0..tw).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y)[0] == 255);
        assert!(white.count() > 50);
        // Every other pixel is as it was.
        for (x, y, p) in img.enumerate_pixels() {
            if !inside(b.text_box, x, y) && !inside(bar_box, x, y) {
                assert_eq!(p, before.get_pixel(x, y), "({x}, {y}) changed");
            }
        }
    }

    #[test]
    fn no_impact_and_no_scale_say_so_and_draw_no_bar() {
        let mut l = labels();
        l.time_since_impact_s = None;
        l.m_per_px = f64::NAN;
        assert_eq!(text_lines(&l)[1], "t = 6.00 ms (no impact)");
        let mut img = RgbImage::new(100, 60);
        assert_eq!(burn_in(&mut img, &l).bar_box, None);
        assert_eq!(scale_bar(1000, 20e-6), Some((2e-3, 100)));
        assert_eq!(length_text(5e-4), "500 µm");
        assert_eq!(length_text(2e-3), "2 mm");
    }
}
