//! GIF animations as a video: the form in which journals and lab pages publish many recordings.
//!
//! Every frame is decoded when the file is opened (the `image` crate composites each GIF frame
//! over the ones before it, so frame k is the picture a viewer shows, not a patch), converted to
//! grey with the same luma weights as the image-folder reader, and kept as 8-bit values (bit depth
//! 8, values 0–255, like an 8-bit PNG in a folder). GIFs are small, so holding the frames is
//! cheap; a GIF has no frame count in its header, so the reader checks the frames held so far
//! against [`MAX_HELD_BYTES`] before it keeps each new one, and the screen size against the
//! file's size before it decodes anything.
//!
//! The delay stored with each frame is how fast the animation *plays*, not how fast the camera
//! filmed (published movies are slowed down, often by a factor stated only in the caption): it
//! is reported as [`VideoInfo::playback_delay_s`] and never as a frame rate. The frame rate
//! stays unknown unless a camera file beside the GIF records it.

use super::camera_files::CameraFiles;
use super::{Frame, FrameSource, VideoInfo};
use crate::error::{Error, Result};
use image::{AnimationDecoder, ImageDecoder};
use std::io::BufReader;
use std::path::Path;

/// The most the reader holds in memory for the decoded frames (8-bit grey): about 3,900 frames
/// of 640 × 431 pixels.
pub const MAX_HELD_BYTES: u64 = 1 << 30;

/// A reader for a GIF animation.
#[derive(Debug)]
pub struct GifReader {
    info: VideoInfo,
    /// One 8-bit grey picture per frame, rows top-down.
    frames: Vec<Vec<u8>>,
    /// Each frame's playback delay (s), as stored in the file.
    delays_s: Vec<f64>,
    /// How often the animation repeats: `None` for ever.
    loop_count: Option<u32>,
}

/// The largest composited screen (RGBA bytes) a file of `file_len` bytes may ask for: 64 times
/// its size (a GIF of a still background compresses that well), never less than 16 MB nor more
/// than 256 MB, so a damaged header cannot make the reader allocate far beyond what the file
/// could hold.
fn max_screen_bytes(file_len: u64) -> u64 {
    file_len.saturating_mul(64).clamp(16 << 20, 256 << 20)
}

/// An error from the `image` crate at `location`: a failure to read stays a read error, anything
/// else (a bad block, a cut file) is bad input.
fn gif_error(path: &Path, location: String, e: image::ImageError) -> Error {
    match e {
        image::ImageError::IoError(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => Error::read(path, io),
        image::ImageError::Limits(_) => Error::input(
            path,
            location,
            "asks for more memory than its screen size allows (a frame larger than the screen, or a damaged block)",
        ),
        other if ends_early(&other) => {
            let len = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            Error::input(path, location, format!("the file ({len} bytes) ends before this is complete: a cut or unfinished GIF"))
        }
        other => Error::input(path, location, format!("cannot decode the GIF: {other}")),
    }
}

/// Whether the decoder stopped because the file ended.
fn ends_early(e: &image::ImageError) -> bool {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = std::error::Error::source(e);
    while let Some(c) = cause {
        let io_eof = c
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::UnexpectedEof);
        if io_eof || matches!(c.downcast_ref::<gif::DecodingError>(), Some(gif::DecodingError::UnexpectedEof))
        {
            return true;
        }
        cause = c.source();
    }
    false
}

impl GifReader {
    /// Decode every frame of the GIF at `path`.
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::read(path, e))?.len();
        let mut decoder = image::codecs::gif::GifDecoder::new(BufReader::new(file))
            .map_err(|e| gif_error(path, "header".into(), e))?;
        let (width, height) = decoder.dimensions();
        if width == 0 || height == 0 {
            return Err(Error::input(
                path,
                "byte 6",
                format!("logical screen is {width}×{height} pixels; expected at least 1×1"),
            ));
        }
        let screen_bytes = width as u64 * height as u64 * 4;
        if screen_bytes > max_screen_bytes(file_len) {
            return Err(Error::input(
                path,
                "byte 6",
                format!(
                    "logical screen of {width}×{height} pixels needs {screen_bytes} bytes per composited frame, more than a {file_len}-byte GIF can justify (at most {})",
                    max_screen_bytes(file_len)
                ),
            ));
        }
        // The screen kept between frames, the frame being decoded and its composite: frames
        // larger than the screen are refused.
        let mut limits = image::Limits::default();
        limits.max_alloc = Some(3 * screen_bytes);
        decoder.set_limits(limits).map_err(|e| gif_error(path, "header".into(), e))?;
        let loop_count = match decoder.loop_count() {
            image::metadata::LoopCount::Infinite => None,
            image::metadata::LoopCount::Finite(n) => Some(n.get()),
        };

        let frame_bytes = width as u64 * height as u64;
        let mut frames = Vec::new();
        let mut delays_s = Vec::new();
        for (k, frame) in decoder.into_frames().enumerate() {
            let at = format!("frame {k}");
            let frame = frame.map_err(|e| gif_error(path, at.clone(), e))?;
            if (k as u64 + 1) * frame_bytes > MAX_HELD_BYTES {
                return Err(Error::input(
                    path,
                    at,
                    format!(
                        "the GIF holds more than {k} frames of {width}×{height} pixels; the reader keeps GIF frames in memory and holds at most {} MB (convert the GIF to a folder of images elsewhere)",
                        MAX_HELD_BYTES >> 20
                    ),
                ));
            }
            let (numer, denom) = frame.delay().numer_denom_ms();
            delays_s.push(numer as f64 / denom.max(1) as f64 * 1e-3);
            let rgba = frame.into_buffer();
            if rgba.dimensions() != (width, height) {
                return Err(Error::input(
                    path,
                    at,
                    format!(
                        "decodes to {}×{}; expected the {width}×{height} screen",
                        rgba.width(),
                        rgba.height()
                    ),
                ));
            }
            frames.push(image::DynamicImage::ImageRgba8(rgba).into_luma8().into_raw());
        }
        if frames.is_empty() {
            return Err(Error::input(path, "frames", "the GIF holds no frames; expected at least one image"));
        }

        let mut info = VideoInfo::new(path, "gif", width, height, 8);
        info.frame_count = frames.len();
        info.playback_delay_s = most_common(&delays_s);
        info.set_source("bit_depth", "GIF palette");
        info.set_source("playback_delay_s", "GIF frame delays");
        CameraFiles::beside(path)?.fill(&mut info);
        Ok(GifReader { info, frames, delays_s, loop_count })
    }

    /// Each frame's playback delay (s), as stored in the file.
    pub fn playback_delays_s(&self) -> &[f64] {
        &self.delays_s
    }
}

/// The value that occurs most often (the first such in order), `None` for no values.
fn most_common(values: &[f64]) -> Option<f64> {
    let mut best: Option<(f64, usize)> = None;
    for &v in values {
        let n = values.iter().filter(|&&w| w == v).count();
        if best.is_none_or(|(_, m)| n > m) {
            best = Some((v, n));
        }
    }
    best.map(|(v, _)| v)
}

impl FrameSource for GifReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        let grey = self.frames.get(index).ok_or_else(|| {
            Error::input(
                &self.info.path,
                format!("frame {index}"),
                format!("the GIF holds {} frames", self.frames.len()),
            )
        })?;
        let px: Vec<u16> = grey.iter().map(|&v| u16::from(v)).collect();
        Ok(Frame::from_raw(self.info.width, self.info.height, px).expect("w×h"))
    }

    fn details(&self) -> Option<serde_json::Value> {
        let min = self.delays_s.iter().copied().fold(f64::INFINITY, f64::min);
        let max = self.delays_s.iter().copied().fold(0.0, f64::max);
        Some(serde_json::json!({
            "playback_delay_min_s": min,
            "playback_delay_max_s": max,
            "loop_count": self.loop_count,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn most_common_picks_the_mode() {
        assert_eq!(most_common(&[0.1, 0.04, 0.04, 0.1, 0.04]), Some(0.04));
        assert_eq!(most_common(&[0.1]), Some(0.1));
        assert_eq!(most_common(&[]), None);
    }

    #[test]
    fn screen_limit_scales_with_the_file() {
        assert_eq!(max_screen_bytes(10), 16 << 20);
        assert_eq!(max_screen_bytes(1 << 20), 64 << 20);
        assert_eq!(max_screen_bytes(u64::MAX), 256 << 20);
    }
}
