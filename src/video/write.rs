//! Writing videos: the formats the project produces, behind one streaming writer.

use super::cine::CinePacking;
use super::cine_write::{packing_bit_depth, CineWriter};
use super::tiff_write::{PngFolderWriter, TiffWriter};
use super::{Frame, VideoInfo};
use crate::error::{Error, Result};
use crate::fsutil::temp_sibling;
use std::path::{Path, PathBuf};

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// Phantom .cine, 8-bit unpacked (frames must be at most 8 bits).
    Cine8,
    /// Phantom .cine, 16-bit unpacked: every value round-trips exactly.
    Cine16,
    /// Phantom .cine, packed 10-bit through the camera's linearisation table. Frames hold 12-bit
    /// linear values (as the reader returns them); values in the table's image round-trip
    /// exactly, others come back as the nearest table value (see [`super::Packed10Encoder`]).
    CinePacked10,
    /// Phantom .cine, packed 12-bit (frames must be at most 12 bits).
    CinePacked12,
    /// A multi-page 16-bit grey TIFF stack (BigTIFF past 4 GB).
    Tiff,
    /// A folder of 16-bit grey PNGs `frame_000000.png`, … with `video.json`.
    PngFolder,
}

impl VideoFormat {
    /// The format's name for people (`16-bit .cine`, `TIFF stack`, ...).
    pub fn name(self) -> &'static str {
        match self {
            VideoFormat::Cine8 => "8-bit .cine",
            VideoFormat::Cine16 => "16-bit .cine",
            VideoFormat::CinePacked10 => "packed 10-bit .cine",
            VideoFormat::CinePacked12 => "packed 12-bit .cine",
            VideoFormat::Tiff => "16-bit TIFF stack",
            VideoFormat::PngFolder => "folder of 16-bit PNGs",
        }
    }

    /// The format a path's extension asks for: `.cine` → 16-bit .cine, `.tif`/`.tiff` → TIFF
    /// stack, no extension → a folder of PNGs. Any other extension (`.avi`, `.mp4`, `.png`) is
    /// refused rather than guessed: a folder named `x.avi` full of PNGs is not what was asked for.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
        match ext.as_deref().map(str::to_ascii_lowercase).as_deref() {
            Some("cine") => Ok(VideoFormat::Cine16),
            Some("tif" | "tiff") => Ok(VideoFormat::Tiff),
            None => Ok(VideoFormat::PngFolder),
            Some(other) => Err(Error::input(
                path,
                "file name",
                format!(
                    "splashlab writes a Phantom .cine, a .tif/.tiff stack or a folder of PNGs (a name without \
                     an extension), not .{other}; give one of those names or say which format (format)"
                ),
            )),
        }
    }

    /// The largest bit depth the format stores without loss of range.
    pub fn max_bit_depth(self) -> u32 {
        match self {
            VideoFormat::Cine8 => 8,
            VideoFormat::CinePacked10 | VideoFormat::CinePacked12 => 12,
            _ => 16,
        }
    }

    fn packing(self) -> Option<CinePacking> {
        match self {
            VideoFormat::Cine8 => Some(CinePacking::Unpacked8),
            VideoFormat::Cine16 => Some(CinePacking::Unpacked16),
            VideoFormat::CinePacked10 => Some(CinePacking::Packed10),
            VideoFormat::CinePacked12 => Some(CinePacking::Packed12),
            _ => None,
        }
    }
}

enum Inner {
    Cine(CineWriter),
    Tiff(TiffWriter),
    Png(PngFolderWriter),
}

/// A video being written, one frame at a time. The output appears at its path only when
/// [`finish`](VideoWriter::finish) succeeds; dropped earlier, it leaves nothing behind.
///
/// ```no_run
/// # use splashlab::video::{VideoWriter, VideoFormat, VideoInfo, Frame};
/// # fn main() -> splashlab::Result<()> {
/// let mut info = VideoInfo::new("synthetic", "memory", 64, 48, 12);
/// info.frame_count = 10;
/// info.fps = Some(6200.0);
/// let mut w = VideoWriter::create(std::path::Path::new("drop.cine"), VideoFormat::Cine16, &info)?;
/// for _ in 0..10 {
///     w.write_frame(&Frame::new(64, 48))?;
/// }
/// w.finish()?;
/// # Ok(()) }
/// ```
pub struct VideoWriter {
    inner: Inner,
    dest: PathBuf,
    width: u32,
    height: u32,
    max_value: u16,
    expected: usize,
    written: usize,
    first_frame_number: i64,
    fps: Option<f64>,
}

impl VideoWriter {
    /// Start writing `info.frame_count` frames of `info.width × info.height` to `path`.
    /// `info` supplies the metadata written (frame rate, first frame number, levels, exposure,
    /// bit depth, sensor pitch).
    pub fn create(path: &Path, format: VideoFormat, info: &VideoInfo) -> Result<Self> {
        if info.width == 0 || info.height == 0 {
            return Err(Error::Failed(format!(
                "{}: cannot write {}×{} frames",
                path.display(),
                info.width,
                info.height
            )));
        }
        if info.bit_depth > format.max_bit_depth() {
            return Err(Error::Failed(format!(
                "{}: {:?} holds at most {} bits; the frames have {} (use a 16-bit format)",
                path.display(),
                format,
                format.max_bit_depth(),
                info.bit_depth
            )));
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| Error::write(parent, e))?;
        }
        // A file is written under `.NAME.partial-PID` and renamed; a folder is staged and swapped
        // (`fsutil`): either way what a killed run left beside `path` is cleaned first.
        crate::fsutil::remove_leftovers(path)?;
        let inner = match (format, format.packing()) {
            (_, Some(p)) => Inner::Cine(CineWriter::create(path, temp_sibling(path), p, info)?),
            (VideoFormat::Tiff, None) => Inner::Tiff(TiffWriter::create(path, temp_sibling(path), info)?),
            _ => Inner::Png(PngFolderWriter::create(path, info)?),
        };
        let max_bits = format.packing().map(packing_bit_depth).unwrap_or(16).min(info.bit_depth.max(1));
        Ok(VideoWriter {
            inner,
            dest: path.to_path_buf(),
            width: info.width,
            height: info.height,
            max_value: if max_bits >= 16 { u16::MAX } else { ((1u32 << max_bits) - 1) as u16 },
            expected: info.frame_count,
            written: 0,
            first_frame_number: info.first_frame_number,
            fps: info.fps,
        })
    }

    /// Append the next frame at its nominal time `(first_frame_number + index) / fps`.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<()> {
        self.write(frame, None)
    }

    /// Append the next frame, taken at `time_s` after the trigger (stored in .cine files and
    /// PNG folders; TIFF stacks keep only the frame rate). Give times only where they are
    /// known: a source without a rate or frame times has frame numbers, not times.
    pub fn write_frame_at(&mut self, frame: &Frame, time_s: f64) -> Result<()> {
        self.write(frame, Some(time_s))
    }

    fn write(&mut self, frame: &Frame, time_s: Option<f64>) -> Result<()> {
        let i = self.written;
        if i >= self.expected {
            return Err(Error::Failed(format!(
                "{}: frame {i} is more than the {} announced in the video's frame_count",
                self.dest.display(),
                self.expected
            )));
        }
        if frame.dimensions() != (self.width, self.height) {
            return Err(Error::Failed(format!(
                "{}: frame {i} is {}×{}; the video is {}×{}",
                self.dest.display(),
                frame.width(),
                frame.height(),
                self.width,
                self.height
            )));
        }
        if let Some(v) = frame.as_raw().iter().find(|&&v| v > self.max_value) {
            return Err(Error::Failed(format!(
                "{}: frame {i} holds the value {v}, above the {} this video's bit depth allows",
                self.dest.display(),
                self.max_value
            )));
        }
        // Without a rate a frame's nominal time is its number, which a PNG folder does not
        // store as a time.
        let n = (self.first_frame_number + i as i64) as f64;
        let nominal = self.fps.filter(|f| *f > 0.0).map(|f| n / f);
        match &mut self.inner {
            Inner::Cine(w) => w.write_frame(frame, time_s)?,
            Inner::Tiff(w) => w.write_frame(frame)?,
            Inner::Png(w) => w.write_frame(frame, time_s.or(nominal))?,
        }
        self.written += 1;
        Ok(())
    }

    /// Number of frames written so far.
    pub fn frames_written(&self) -> usize {
        self.written
    }

    /// Complete the file (or folder) and move it into place. Fails if fewer frames were written
    /// than announced.
    pub fn finish(self) -> Result<PathBuf> {
        if self.written != self.expected {
            return Err(Error::Failed(format!(
                "{}: {} frames written, {} announced in the video's frame_count",
                self.dest.display(),
                self.written,
                self.expected
            )));
        }
        match self.inner {
            Inner::Cine(w) => w.finish(),
            Inner::Tiff(w) => w.finish(),
            Inner::Png(w) => w.finish(),
        }
    }
}

/// Write a whole video: `frames` must yield `info.frame_count` frames.
pub fn write_video(
    path: &Path,
    format: VideoFormat,
    info: &VideoInfo,
    frames: impl IntoIterator<Item = Frame>,
) -> Result<PathBuf> {
    let mut w = VideoWriter::create(path, format, info)?;
    for f in frames {
        w.write_frame(&f)?;
    }
    w.finish()
}
