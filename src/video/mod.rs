//! Video input: one way to read every kind of high-speed recording, and writers for the formats
//! the project produces.
//!
//! A [`FrameSource`] gives the metadata of a recording and its frames one at a time, as grey
//! images at the camera's full bit depth ([`Frame`], 16 bits per pixel, rows top-down, y
//! pointing down as in every image tool). Readers keep only a few frames in memory, whatever the
//! size of the file: they seek to each frame, and check every header value against the file's
//! size before they allocate anything. GIF animations, small and without an index to seek by,
//! are decoded whole when opened, within a fixed memory limit.
//!
//! - [`open`] picks the reader from the path: [`cine`] (Phantom `.cine`), [`tiff`] (multi-page
//!   TIFF stacks), [`gif`] (GIF animations) or [`sequence`] (a folder of numbered
//!   PNG/TIFF/BMP/JPEG images).
//! - [`MemorySource`] holds frames in memory (tests, the synthetic camera).
//! - [`VideoWriter`] and [`write_video`] write `.cine` (16-bit or packed 10-bit), 16-bit TIFF
//!   stacks and folders of 16-bit PNGs, atomically.

pub mod camera_files;
pub mod cine;
mod cine_write;
pub mod describe;
pub mod gif;
mod lut;
mod memory;
mod normalize;
pub mod sequence;
pub mod tiff;
mod tiff_write;
mod write;

pub use describe::{info_json, parse_frame_range};
pub use lut::{lut_10bit_to_12bit, Packed10Encoder};
pub use memory::MemorySource;
pub use normalize::normalize_frame;
pub use write::{write_video, VideoFormat, VideoWriter};

use crate::error::{Error, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One grey frame at full bit depth: `bit_depth` useful bits in each 16-bit value, row 0 at the
/// top of the picture.
pub type Frame = image::ImageBuffer<image::Luma<u16>, Vec<u16>>;

/// What a recording says about itself.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VideoInfo {
    /// The file or folder read.
    pub path: PathBuf,
    /// The container: `cine`, `tiff`, `gif`, `image-sequence`, `memory`.
    pub format: String,
    /// Frame width (pixels).
    pub width: u32,
    /// Frame height (pixels).
    pub height: u32,
    /// Useful bits per pixel (8, 10, 12, 14, 16) in the frames the reader returns (readers saturate
    /// any stored value above it, so no frame exceeds it). Packed 10-bit
    /// .cine files are linearised to 12 bits on reading, so they report 12.
    pub bit_depth: u32,
    /// Number of frames.
    pub frame_count: usize,
    /// Frames per second, when the file says so.
    pub fps: Option<f64>,
    /// Number of the first frame; negative when the recording starts before the trigger.
    pub first_frame_number: i64,
    /// Sensor pixel pitch (µm), when the file says so. This is the **sensor** pitch, not the
    /// object-space scale, which the user gives with `--scale-um-per-px`.
    pub sensor_pitch_um: Option<f64>,
    /// Camera model or serial, when the file says so.
    pub camera: Option<String>,
    /// Grey level of black (in the units of the frames returned), when the file says so.
    pub black_level: Option<u32>,
    /// Grey level of white (in the units of the frames returned), when the file says so.
    pub white_level: Option<u32>,
    /// Exposure time (s), when the file says so.
    pub exposure_s: Option<f64>,
    /// Trigger time (s since 1970-01-01 UTC), when the file says so.
    pub trigger_time_unix_s: Option<f64>,
    /// Offset (fraction of full scale) the camera software adds to every pixel when it exports
    /// frames (Phantom's `fOffset` image setting), when the file says so. [`normalize_frame`]
    /// applies it, so that a normalised frame matches the software's own TIFF export.
    pub export_offset: Option<f64>,
    /// Delay between frames when the file is played back (s), for animations (GIF) that store
    /// one: how fast the movie plays, not the camera's frame interval (published movies are
    /// slowed down), so it never stands in for `fps`. The most common delay when frames differ.
    pub playback_delay_s: Option<f64>,
    /// Where values came from, by field name (`fps`, `exposure_s`, `frame_times`, ...), where
    /// the reader knows better than "the file": `cine header (FrameRate)`, `Photron .cih file
    /// X`, `video.json`. See [`VideoInfo::source_of`] for the rest.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub sources: BTreeMap<String, String>,
}

/// The fields whose origin `splashlab info` reports, in its order.
pub const SOURCED_FIELDS: &[&str] = &[
    "fps",
    "frame_times",
    "first_frame_number",
    "bit_depth",
    "black_level",
    "white_level",
    "exposure_s",
    "sensor_pitch_um",
    "camera",
    "trigger_time_unix_s",
    "export_offset",
    "playback_delay_s",
];

impl VideoInfo {
    /// Metadata with only the essentials; every optional field empty, first frame number 0.
    /// Set the other fields directly (they are public).
    pub fn new(path: impl Into<PathBuf>, format: &str, width: u32, height: u32, bit_depth: u32) -> Self {
        VideoInfo {
            path: path.into(),
            format: format.to_string(),
            width,
            height,
            bit_depth,
            frame_count: 0,
            fps: None,
            first_frame_number: 0,
            sensor_pitch_um: None,
            camera: None,
            black_level: None,
            white_level: None,
            exposure_s: None,
            trigger_time_unix_s: None,
            export_offset: None,
            playback_delay_s: None,
            sources: BTreeMap::new(),
        }
    }

    /// Record where `field` came from.
    pub fn set_source(&mut self, field: &str, source: impl Into<String>) {
        self.sources.insert(field.to_string(), source.into());
    }

    /// Where `field` (one of [`SOURCED_FIELDS`]) came from: what the reader recorded, else the
    /// file itself when the value is there, else `not recorded`. `frame_times` is answered from
    /// the frame rate; a reader whose file carries its own times records their source.
    pub fn source_of(&self, field: &str) -> String {
        if let Some(s) = self.sources.get(field) {
            return s.clone();
        }
        let present = match field {
            "fps" => self.fps.is_some(),
            "frame_times" => {
                return match self.fps {
                    Some(_) => format!("frame number / rate, the rate from {}", self.source_of("fps")),
                    None => "not recorded".into(),
                }
            }
            "first_frame_number" | "bit_depth" => true,
            "black_level" => self.black_level.is_some(),
            "white_level" => self.white_level.is_some(),
            "exposure_s" => self.exposure_s.is_some(),
            "sensor_pitch_um" => self.sensor_pitch_um.is_some(),
            "camera" => self.camera.is_some(),
            "trigger_time_unix_s" => self.trigger_time_unix_s.is_some(),
            "export_offset" => self.export_offset.is_some(),
            "playback_delay_s" => self.playback_delay_s.is_some(),
            _ => false,
        };
        if !present {
            return "not recorded".into();
        }
        match self.format.as_str() {
            "cine" => "cine header".into(),
            "tiff" => "TIFF tags and ImageDescription".into(),
            "gif" => "GIF file".into(),
            "image-sequence" => "the images and video.json".into(),
            other => format!("the {other} source"),
        }
    }

    /// The largest value a pixel can hold at this bit depth.
    pub fn max_value(&self) -> u32 {
        if self.bit_depth >= 16 {
            u16::MAX as u32
        } else {
            (1u32 << self.bit_depth.max(1)) - 1
        }
    }

    /// Time of frame `index` when the file carries no frame times:
    /// `(first_frame_number + index) / fps`, or the frame number itself without a rate.
    pub fn nominal_time_s(&self, index: usize) -> f64 {
        let n = self.first_frame_number as f64 + index as f64;
        match self.fps {
            Some(fps) if fps > 0.0 => n / fps,
            _ => n,
        }
    }

    /// Time of frame `index`: the file's own time for it when there is one, else the nominal time.
    pub fn time_or_nominal_s(&self, times_s: Option<&[f64]>, index: usize) -> f64 {
        match times_s {
            Some(t) if index < t.len() => t[index],
            _ => self.nominal_time_s(index),
        }
    }
}

/// A recording that can be read frame by frame.
pub trait FrameSource: Send {
    /// The recording's metadata.
    fn info(&self) -> &VideoInfo;

    /// Each frame's own time (s after the trigger), when the file carries them (a .cine TIME64
    /// block, frame times in `video.json`).
    fn own_frame_times_s(&self) -> Option<&[f64]> {
        None
    }

    /// Time of frame `index` (s), relative to the trigger when the file carries frame times,
    /// else `(first_frame_number + index) / fps`, else the index itself when no rate is known.
    fn frame_time_s(&self, index: usize) -> f64 {
        self.info().time_or_nominal_s(self.own_frame_times_s(), index)
    }

    /// Read frame `index` (0-based, from the first frame in the file).
    fn read_frame(&mut self, index: usize) -> Result<Frame>;

    /// The frames for readers on several threads at once, when the source serves them without a
    /// cursor (frames held in memory, positional reads of a file); `None` when they are read one
    /// at a time through [`FrameSource::read_frame`].
    fn shared_frames(&self) -> Option<&dyn SharedFrames> {
        None
    }

    /// Whether the file carries each frame's own time, so that frame times are known even
    /// where the rate is not.
    fn has_frame_times(&self) -> bool {
        self.own_frame_times_s().is_some()
    }

    /// Format-specific raw header values (for `splashlab info --json`), when the reader has any.
    fn details(&self) -> Option<serde_json::Value> {
        None
    }

    /// Number of frames.
    fn len(&self) -> usize {
        self.info().frame_count
    }

    /// Whether there are no frames.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Frames read through a shared reference, from any number of threads at once.
pub trait SharedFrames: Sync {
    /// Frame `index`, borrowed where the source holds it in memory: the same frame
    /// [`FrameSource::read_frame`] returns.
    fn frame_at(&self, index: usize) -> Result<std::borrow::Cow<'_, Frame>>;
}

/// Saturate values above `max`: readers promise frames within their bit depth, and a file whose
/// data exceed the depth it declares (damaged, or a wrong RealBPP) must not break that promise.
pub(crate) fn clamp_to(px: &mut [u16], max: u32) {
    if max < u16::MAX as u32 {
        let max = max as u16;
        for v in px.iter_mut() {
            *v = (*v).min(max);
        }
    }
}

impl std::fmt::Debug for dyn FrameSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameSource").field("info", self.info()).finish()
    }
}

/// Open any supported recording, chosen by what `path` is: a `.cine` file, a `.tif`/`.tiff`
/// stack, a `.gif` animation, or a folder of numbered images. The file's first bytes decide over its extension, so a
/// misnamed file still gets the right reader (or a clear error).
pub fn open(path: &Path) -> Result<Box<dyn FrameSource>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::read(path, e))?;
    if meta.is_dir() {
        return Ok(Box::new(sequence::SequenceReader::open(path)?));
    }
    let mut magic = [0u8; 4];
    {
        use std::io::Read;
        let mut f = std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
        let mut got = 0;
        while got < 4 {
            match f.read(&mut magic[got..]) {
                Ok(0) => break,
                Ok(n) => got += n,
                Err(e) => return Err(Error::read(path, e)),
            }
        }
    }
    if &magic[..2] == b"CI" {
        return Ok(Box::new(cine::CineReader::open(path)?));
    }
    if &magic == b"II*\0" || &magic == b"MM\0*" || &magic == b"II+\0" || &magic == b"MM\0+" {
        return Ok(Box::new(tiff::TiffReader::open(path)?));
    }
    if &magic == b"GIF8" {
        return Ok(Box::new(gif::GifReader::open(path)?));
    }
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let expected = match ext.as_str() {
        "cine" => "a Phantom .cine file starting with \"CI\"",
        "tif" | "tiff" => "a TIFF file starting with \"II*\\0\" or \"MM\\0*\"",
        "gif" => "a GIF file starting with \"GIF87a\" or \"GIF89a\"",
        _ => "a .cine file, a TIFF stack, a GIF animation or a folder of numbered images",
    };
    Err(Error::input(
        path,
        "byte 0",
        format!("found {}; expected {expected}", crate::readable::bytes_as_text(&magic)),
    ))
}

// ---- the synthetic camera (analysis helper)
pub mod synth;
