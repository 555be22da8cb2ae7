//! The background: what the camera sees with no drop in front of it, per pixel, and the noise of
//! one frame against it.
//!
//! A laboratory's recording rarely starts empty: the camera is triggered on the drop, which is in
//! view from frame 0 or enters at the top. So the background comes from whichever of these the
//! recording allows, in this order ([`BackgroundSource::Auto`]):
//!
//! 1. **leading frames**: the per-pixel median of the frames before anything arrives, when at
//!    least two frames differ from frame 0 by no more than noise (the cleanest estimate);
//! 2. **the recording's own frames**: a moving dark drop on a bright backlight covers any one
//!    pixel in only some frames, so over frames spread across the whole recording a high
//!    per-pixel quantile is the light without the drop; the median of the frames in which the
//!    pixel is then not covered refines it (a high quantile alone is biased bright by the
//!    noise). Frames after the drop has left serve as well as frames before it came;
//! 3. or what the user gives: an image file ([`BackgroundSource::File`]) or a range of frames
//!    known to be empty ([`BackgroundSource::Frames`]).
//!
//! A drop that never moves is part of every frame, so no honest background can be made from the
//! recording: when nothing in it changes by more than the noise, [`estimate`] refuses.

use super::frames::Frames;
use crate::error::{Error, Result};
use crate::video::{Frame, FrameSource};
use serde::{Deserialize, Serialize};
use std::borrow::{Borrow, Cow};
use std::path::PathBuf;

use super::segment::{self, PIXELS_PER_TASK};
use super::select::mad_sigma;
use rayon::prelude::*;

/// Where the background comes from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundSource {
    /// Empty leading frames when the recording has them, otherwise its own frames.
    #[default]
    Auto,
    /// An image (or a recording, whose per-pixel median is taken) of the empty scene.
    File(PathBuf),
    /// Frames `start..end` (0-based, end excluded) of the recording itself, known to be empty.
    Frames { start: usize, end: usize },
}

/// How the background was made, as `summary.json` records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BackgroundMethod {
    /// Median of the empty frames at the start.
    LeadingFrames,
    /// Median, per pixel, of the frames in which the pixel is not covered, over frames spread
    /// across the recording.
    UncoveredMedian,
    /// From a file the user gave.
    File,
    /// Median of frames the user gave.
    GivenFrames,
}

impl BackgroundMethod {
    /// The name written in `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            BackgroundMethod::LeadingFrames => "leading_frames",
            BackgroundMethod::UncoveredMedian => "uncovered_median",
            BackgroundMethod::File => "file",
            BackgroundMethod::GivenFrames => "given_frames",
        }
    }
}

/// A background and what it took.
#[derive(Debug, Clone)]
pub struct Background {
    /// Grey level per pixel (row-major).
    pub image: Vec<f32>,
    /// Standard deviation of one frame's relative darkness where nothing is in front of the light.
    pub noise_relative: f64,
    /// How it was made.
    pub method: BackgroundMethod,
    /// Frames it was made from.
    pub frames_used: usize,
    /// Leading empty frames (0 when the recording has fewer than two).
    pub leading_empty_frames: usize,
}

/// Most frames sampled across the recording for [`BackgroundMethod::UncoveredMedian`].
const MAX_SAMPLED_FRAMES: usize = 48;
/// At most this many sampled grey values in memory (128 MB of u16).
const MAX_SAMPLED_VALUES: usize = 64 << 20;
/// The per-pixel quantile taken as the first estimate of the light: high enough to miss a drop
/// that covers the pixel in up to a fifth of the frames, low enough to miss the noise's peaks.
const FIRST_ESTIMATE_QUANTILE: f64 = 0.8;
/// A sampled value is "covered" when it is darker than the first estimate by this many noise σ
/// (and by [`MIN_COVER_DARKNESS`] at least).
const COVER_SIGMAS: f64 = 5.0;
/// Smallest relative darkness that counts as covered, whatever the noise.
const MIN_COVER_DARKNESS: f64 = 0.05;

/// Make the background of `source` (`n` frames of `w` × `h`), as `how` says; `max_leading`
/// bounds the leading frames used and `min_changed_px` is the smallest number of changed pixels
/// that means something arrived.
pub fn estimate(
    source: &mut dyn FrameSource,
    how: &BackgroundSource,
    max_leading: usize,
    min_changed_px: u64,
) -> Result<Background> {
    estimate_from(&Frames::new(source), how, max_leading, min_changed_px)
}

/// [`estimate`] over frames that worker threads read themselves.
pub(crate) fn estimate_from(
    frames: &Frames,
    how: &BackgroundSource,
    max_leading: usize,
    min_changed_px: u64,
) -> Result<Background> {
    let info = frames.info();
    let path = info.path.clone();
    let n = frames.len();
    let size = (info.width, info.height);
    match how {
        BackgroundSource::File(file) => {
            let images = read_background_file(file, size)?;
            let image = segment::median_background(&images);
            let pair = frames.get_many(&[0, 1.min(n - 1)])?;
            let noise = noise_against(&pair, &image);
            Ok(Background {
                image,
                noise_relative: noise,
                method: BackgroundMethod::File,
                frames_used: images.len(),
                leading_empty_frames: 0,
            })
        }
        &BackgroundSource::Frames { start, end } => {
            if start >= end || end > n || end - start < 1 {
                return Err(Error::usage(
                    "background_frames",
                    format!("expected a range A..B of frames within 0..{n} with A < B, got {start}..{end}"),
                ));
            }
            let given = frames.get_many(&(start..end).collect::<Vec<_>>())?;
            let image = segment::median_background(&given);
            let noise = if given.len() >= 2 {
                segment::relative_noise(&given[0], &given[1], &image)
            } else {
                noise_against(&given, &image)
            };
            Ok(Background {
                image,
                noise_relative: noise,
                method: BackgroundMethod::GivenFrames,
                frames_used: given.len(),
                leading_empty_frames: 0,
            })
        }
        BackgroundSource::Auto => {
            let first = frames.get_many(&(0..(max_leading + 1).min(n)).collect::<Vec<_>>())?;
            let leading = leading_empty_frames(&first, min_changed_px);
            if leading == n {
                return Err(nothing_moves(&path, n));
            }
            let leading = leading.min(max_leading);
            // Unchanged leading frames are empty only if nothing dark in them leaves later: a
            // recording that starts with held frames of a drop in view shows none arriving.
            let median = (leading >= 2).then(|| segment::median_background(&first[..leading]));
            let held_drop = match &median {
                Some(m) => match compare_with_later(frames, m, min_changed_px)? {
                    Later::Unchanged => return Err(nothing_moves(&path, n)),
                    Later::DarkLeaves => true,
                    Later::DarkArrives => false,
                },
                None => false,
            };
            if let (Some(image), false) = (median, held_drop) {
                let noise = segment::relative_noise(&first[0], &first[1], &image);
                return Ok(Background {
                    image,
                    noise_relative: noise,
                    method: BackgroundMethod::LeadingFrames,
                    frames_used: leading,
                    leading_empty_frames: leading,
                });
            }
            drop(first);
            let (w, h) = (size.0 as usize, size.1 as usize);
            let k = MAX_SAMPLED_FRAMES.min(n).min((MAX_SAMPLED_VALUES / (w * h).max(1)).max(3));
            let picks: Vec<usize> = (0..k).map(|j| j * (n - 1) / (k - 1).max(1)).collect();
            let sampled = frames.get_many(&picks)?;
            let (image, noise, moving_px) = uncovered_median(&sampled);
            if moving_px < min_changed_px {
                return Err(nothing_moves(&path, k));
            }
            Ok(Background {
                image,
                noise_relative: noise,
                method: BackgroundMethod::UncoveredMedian,
                frames_used: sampled.len(),
                leading_empty_frames: leading,
            })
        }
    }
}

/// The refusal when no frame differs from another: the drop, if any, is part of every frame.
fn nothing_moves(path: &std::path::Path, frames: usize) -> Error {
    Error::input(
        path,
        "frames",
        format!(
            "nothing in the recording moves (no pixel is covered in some of {frames} frames and clear in others): no \
             drop is in view, or one that never moves is part of every frame, so that no background can be made \
             from the recording itself; give an image of the empty scene (background) or frames without the drop, A..B (background_frames)"
        ),
    )
}

/// Frames sampled across the recording to check that unchanged leading frames are empty.
const LEADING_CHECK_FRAMES: usize = 12;
/// Relative brightening, against the leading frames, that means a dark object there has left.
const LEFT_DARKNESS: f32 = 0.2;

/// What frames spread across the recording show against the leading frames' median.
enum Later {
    /// Nothing changes by more than [`LEFT_DARKNESS`].
    Unchanged,
    /// Something dark in the leading frames is gone later: they are not empty.
    DarkLeaves,
    /// Only something dark arriving later: the leading frames are empty.
    DarkArrives,
}

/// Compare frames spread across the recording with the leading frames' median `leading`: at
/// least `min_px` pixels much brighter in some frame mean something dark there left.
fn compare_with_later(frames: &Frames, leading: &[f32], min_px: u64) -> Result<Later> {
    let n = frames.len();
    let k = LEADING_CHECK_FRAMES.min(n);
    let later = frames.get_many(&(0..k).map(|j| j * (n - 1) / (k - 1).max(1)).collect::<Vec<_>>())?;
    let raws: Vec<&[u16]> = later.iter().map(|f| f.as_raw().as_slice()).collect();
    // Per pixel, the brightest and darkest over the frames: chunks of pixels in parallel, each
    // chunk read once from every frame.
    let mut brightest: Vec<f32> = leading.to_vec();
    let mut darkest: Vec<f32> = leading.to_vec();
    brightest
        .par_chunks_mut(PIXELS_PER_TASK)
        .zip(darkest.par_chunks_mut(PIXELS_PER_TASK))
        .enumerate()
        .for_each(|(c, (bs, ds))| {
            let (start, len) = (c * PIXELS_PER_TASK, bs.len());
            for raw in &raws {
                for ((b, d), &v) in bs.iter_mut().zip(ds.iter_mut()).zip(&raw[start..start + len]) {
                    *b = b.max(v as f32);
                    *d = d.min(v as f32);
                }
            }
        });
    let floor = segment::lit_floor_of(&brightest);
    // Pixels where something dark left, and where something dark arrived (exact counts, so in
    // any grouping).
    let (left, arrived) = leading
        .par_chunks(PIXELS_PER_TASK)
        .zip(brightest.par_chunks(PIXELS_PER_TASK))
        .zip(darkest.par_chunks(PIXELS_PER_TASK))
        .map(|((ls, bs), ds)| {
            let (mut left, mut arrived) = (0u64, 0u64);
            for ((&l, &b), &d) in ls.iter().zip(bs).zip(ds) {
                if b >= floor {
                    left += (b - l > LEFT_DARKNESS * b) as u64;
                    arrived += (l - d > LEFT_DARKNESS * l) as u64;
                }
            }
            (left, arrived)
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
    if left >= min_px {
        Ok(Later::DarkLeaves)
    } else if arrived >= min_px {
        Ok(Later::DarkArrives)
    } else {
        Ok(Later::Unchanged)
    }
}

/// How many frames from frame 0 on show nothing new: frames whose difference from frame 0 stays
/// within the shot noise at all but fewer than `min_changed_px` pixels.
fn leading_empty_frames(first: &[Cow<Frame>], min_changed_px: u64) -> usize {
    if first.len() < 2 {
        return first.len();
    }
    // Shot noise makes the variance of a grey value proportional to it, so differences from
    // frame 0 are compared in units of √I: one noise scale for bright and dark parts alike.
    let z_noise = segment::shot_noise_scale(&first[0], &first[1]);
    let floor = segment::lit_floor(&first[0]);
    // Every frame's count of changed pixels in one pass over the pixels: chunks in parallel,
    // each pixel's least change that counts worked out once for all frames (exact counts, so
    // the same in any grouping).
    let zero = first[0].as_raw();
    let counts = zero
        .par_chunks(PIXELS_PER_TASK)
        .enumerate()
        .map(|(c, qs)| {
            let start = c * PIXELS_PER_TASK;
            // A change counts where it exceeds both 6 noise σ and 2 % of the light, on lit pixels.
            let least: Vec<f32> = qs
                .iter()
                .map(|&q| {
                    let q = q as f32;
                    if q >= floor {
                        (6.0 * z_noise * q.sqrt()).max(0.02 * q)
                    } else {
                        f32::INFINITY
                    }
                })
                .collect();
            let mut counts = vec![0u64; first.len()];
            for (f, n) in first.iter().zip(counts.iter_mut()).skip(1) {
                let ps = &f.as_raw()[start..start + qs.len()];
                *n = ps.iter().zip(qs).zip(&least).filter(|((&p, &q), &m)| (q as f32 - p as f32) > m).count()
                    as u64;
            }
            counts
        })
        .reduce(
            || vec![0u64; first.len()],
            |mut a, b| {
                a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                a
            },
        );
    (1..first.len()).find(|&i| counts[i] >= min_changed_px).unwrap_or(first.len())
}

/// The per-pixel median over the frames in which the pixel is not covered, the noise of one
/// frame's relative darkness, and the number of pixels covered in some frames and clear in
/// others.
fn uncovered_median<F: Borrow<Frame>>(frames: &[F]) -> (Vec<f32>, f64, u64) {
    let k = frames.len();
    let raws: Vec<&[u16]> = frames.iter().map(|f| f.borrow().as_raw().as_slice()).collect();
    let npx = raws[0].len();
    let rank = ((k - 1) as f64 * FIRST_ESTIMATE_QUANTILE).round() as usize;
    // Pixels are independent: chunks of them in parallel (the same values on any thread count).
    let mut first = vec![0f32; npx];
    first.par_chunks_mut(PIXELS_PER_TASK).enumerate().for_each(|(c, chunk)| {
        let mut vals = Vec::with_capacity(k);
        for (j, o) in chunk.iter_mut().enumerate() {
            let i = c * PIXELS_PER_TASK + j;
            vals.clear();
            vals.extend(raws.iter().map(|r| r[i]));
            vals.select_nth_unstable(rank);
            *o = vals[rank] as f32;
        }
    });
    // The noise from consecutive samples: the drop covers few pixels, so the MAD of the
    // relative differences is the noise's.
    let noise0 = if k >= 2 {
        let mut d: Vec<f32> = Vec::with_capacity(npx);
        for i in (0..npx).step_by(((npx * (k - 1)) / 2_000_000).max(1)) {
            for j in 1..k {
                if first[i] > 0.0 {
                    d.push((raws[j][i] as f32 - raws[j - 1][i] as f32) / first[i]);
                }
            }
        }
        mad_sigma(&mut d) / std::f64::consts::SQRT_2
    } else {
        0.0
    };
    let cover = (COVER_SIGMAS * noise0).max(MIN_COVER_DARKNESS) as f32;
    let stride = ((npx * k) / 2_000_000).max(1);
    let mut image = vec![0f32; npx];
    // Per chunk: the sampled residuals and the count of pixels covered in some frames only.
    let parts: Vec<(Vec<f32>, u64)> = image
        .par_chunks_mut(PIXELS_PER_TASK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut vals = Vec::with_capacity(k);
            let mut residuals = Vec::new();
            let mut moving = 0u64;
            for (j, o) in chunk.iter_mut().enumerate() {
                let i = c * PIXELS_PER_TASK + j;
                let b1 = first[i];
                let cut = b1 * (1.0 - cover);
                vals.clear();
                vals.extend(raws.iter().map(|r| r[i]).filter(|&v| v as f32 >= cut));
                let covered = k - vals.len();
                let b = if vals.is_empty() {
                    b1
                } else {
                    let m = vals.len() / 2;
                    vals.select_nth_unstable(m);
                    vals[m] as f32
                };
                if covered > 0 && !vals.is_empty() && b1 >= 1.0 {
                    moving += 1;
                }
                if i % stride == 0 && b > 0.0 {
                    residuals.extend(vals.iter().map(|&v| (v as f32 - b) / b));
                }
                *o = b;
            }
            (residuals, moving)
        })
        .collect();
    let moving = parts.iter().map(|p| p.1).sum();
    let mut residuals: Vec<f32> = parts.into_iter().flat_map(|p| p.0).collect();
    (image, mad_sigma(&mut residuals), moving)
}

/// The noise of `frames` against a background made elsewhere: the MAD of their relative
/// darkness, a standard deviation.
fn noise_against<F: Borrow<Frame>>(frames: &[F], background: &[f32]) -> f64 {
    let mut d: Vec<f32> = frames
        .iter()
        .flat_map(|f| {
            f.borrow()
                .as_raw()
                .iter()
                .zip(background)
                .filter(|(_, &b)| b > 0.0)
                .map(|(&v, &b)| (b - v as f32) / b)
        })
        .collect();
    mad_sigma(&mut d)
}

/// The frames of a background file: a single image (PNG, TIFF, BMP, JPEG) or any recording the
/// readers take, which must have the video's size.
fn read_background_file(file: &std::path::Path, size: (u32, u32)) -> Result<Vec<Frame>> {
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let frames = if matches!(ext.as_str(), "png" | "bmp" | "jpg" | "jpeg") {
        if !file.exists() {
            return Err(Error::input(file, "file", "no such file (background)"));
        }
        vec![crate::video::sequence::read_image_file(file, "background image")?.0]
    } else {
        let mut src = crate::video::open(file)?;
        (0..src.len()).map(|i| src.read_frame(i)).collect::<Result<Vec<_>>>()?
    };
    if frames.is_empty() {
        return Err(Error::input(file, "frames", "the background file holds no image"));
    }
    let got = (frames[0].width(), frames[0].height());
    if got != size {
        return Err(Error::input(
            file,
            "size",
            format!(
                "the background is {} × {} px, the video {} × {} px: expected an image of the same scene and size",
                got.0, got.1, size.0, size.1
            ),
        ));
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::video::{MemorySource, VideoInfo};

    fn source(frames: Vec<Frame>) -> MemorySource {
        let mut info = VideoInfo::new("test", "memory", 64, 32, 12);
        info.fps = Some(1000.0);
        MemorySource::new(info, frames).unwrap()
    }

    /// Frames of a bright field with noise-free light 1000 and a dark square that moves from
    /// left to right across it, never leaving view.
    fn moving_square(n: usize) -> Vec<Frame> {
        (0..n)
            .map(|k| {
                Frame::from_fn(64, 32, |x, y| {
                    let x0 = 4 + 2 * k as u32;
                    let inside = (x0..x0 + 8).contains(&x) && (10..18).contains(&y);
                    image::Luma([if inside {
                        100
                    } else {
                        1000 + ((x * 7 + y * 13 + k as u32 * 3) % 5) as u16
                    }])
                })
            })
            .collect()
    }

    #[test]
    fn a_drop_in_view_from_frame_0_leaves_a_clean_background() {
        let frames = moving_square(24);
        let mut src = source(frames);
        let bg = estimate(&mut src, &BackgroundSource::Auto, 9, 3).unwrap();
        assert_eq!(bg.method, BackgroundMethod::UncoveredMedian);
        assert_eq!(bg.leading_empty_frames, 1);
        // Everywhere, the square's path included, the light and not the square.
        let worst = bg.image.iter().map(|&b| (b - 1002.0).abs()).fold(0.0f32, f32::max);
        assert!(worst <= 2.5, "background off by {worst}");
    }

    #[test]
    fn a_drop_that_never_moves_is_refused() {
        let still: Vec<Frame> = (0..10).map(|_| moving_square(1).remove(0)).collect();
        let mut src = source(still.clone());
        let err = estimate(&mut src, &BackgroundSource::Auto, 3, 3).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err.to_string().contains("nothing in the recording moves"), "{err}");
        // Noisy frames of a drop that never moves: the same refusal.
        let still: Vec<Frame> = (0..10)
            .map(|k| {
                let mut f = moving_square(1).remove(0);
                f.as_mut().iter_mut().enumerate().for_each(|(i, v)| *v += ((i * 31 + k * 17) % 7) as u16);
                f
            })
            .collect();
        let mut src = source(still);
        let err = estimate(&mut src, &BackgroundSource::Auto, 9, 3).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err.to_string().contains("nothing in the recording moves"), "{err}");
    }

    #[test]
    fn held_frames_of_a_drop_in_view_are_not_taken_for_empty_ones() {
        // Ten identical frames of the square, then it moves: a film that starts on a still.
        let moving = moving_square(24);
        let mut frames: Vec<Frame> = (0..10).map(|_| moving[0].clone()).collect();
        frames.extend(moving.into_iter().skip(1));
        let mut src = source(frames);
        let bg = estimate(&mut src, &BackgroundSource::Auto, 9, 3).unwrap();
        assert_eq!(bg.method, BackgroundMethod::UncoveredMedian);
        assert!(bg.image.iter().all(|&b| b > 900.0));
    }

    #[test]
    fn given_frames_out_of_range_are_a_usage_error() {
        let mut src = source(moving_square(6));
        let err = estimate(&mut src, &BackgroundSource::Frames { start: 4, end: 9 }, 9, 3).unwrap_err();
        assert!(err.is_bad_input());
        assert!(err.to_string().starts_with("background_frames: "), "{err}");
    }
}
