//! 16-bit grey TIFF stacks (one page per frame) and folders of 16-bit grey PNGs.
//!
//! A TIFF stack carries its metadata in the first page's ImageDescription, written the way
//! ImageJ writes stacks (`ImageJ=`, `images=`, `finterval=`, `min=`/`max=`), so ImageJ/Fiji opens
//! it as a stack with the right frame interval and display range, plus `splashlab.*` lines that
//! the project's reader uses to restore the frame rate, first frame number, bit depth and levels.
//! A PNG folder carries the same metadata in `video.json` beside the frames.

use super::{Frame, VideoInfo};
use crate::error::{Error, Result};
use crate::fsutil::StagedDir;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use tiff::encoder::{colortype::Gray16, TiffEncoder, TiffKind, TiffKindBig, TiffKindStandard};
use tiff::tags::Tag;

/// Name of the metadata file in a PNG folder.
pub const SEQUENCE_METADATA_FILE: &str = "video.json";

/// Key prefix of the project's own lines in a TIFF ImageDescription.
pub(crate) const DESCRIPTION_PREFIX: &str = "splashlab.";

/// The metadata a TIFF stack or a PNG folder carries, beside what the images say.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredMetadata {
    pub bit_depth: Option<u32>,
    pub fps: Option<f64>,
    pub first_frame_number: Option<i64>,
    pub black_level: Option<u32>,
    pub white_level: Option<u32>,
    pub exposure_s: Option<f64>,
    pub sensor_pitch_um: Option<f64>,
    pub camera: Option<String>,
    pub trigger_time_unix_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub export_offset: Option<f64>,
    /// Per-frame times (s), PNG folders only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_times_s: Option<Vec<f64>>,
}

impl StoredMetadata {
    pub(crate) fn from_info(info: &VideoInfo) -> Self {
        StoredMetadata {
            bit_depth: Some(info.bit_depth),
            fps: info.fps,
            first_frame_number: Some(info.first_frame_number),
            black_level: info.black_level,
            white_level: info.white_level,
            exposure_s: info.exposure_s,
            sensor_pitch_um: info.sensor_pitch_um,
            camera: info.camera.clone(),
            trigger_time_unix_s: info.trigger_time_unix_s,
            export_offset: info.export_offset,
            frame_times_s: None,
        }
    }

    /// The ImageDescription text of a stack.
    pub(crate) fn to_description(&self, frames: usize) -> String {
        let mut d = format!("ImageJ=1.54f\nimages={frames}\nframes={frames}\n");
        if let Some(fps) = self.fps {
            d += &format!("finterval={}\n", 1.0 / fps);
        }
        let max = self.bit_depth.map(|b| if b >= 16 { 65535 } else { (1u32 << b) - 1 });
        if let (Some(lo), Some(hi)) = (self.black_level.or(Some(0)), self.white_level.or(max)) {
            d += &format!("min={lo}\nmax={hi}\n");
        }
        let json = serde_json::to_value(self).expect("metadata serialises");
        for (k, v) in json.as_object().expect("an object") {
            if !v.is_null() {
                d += &format!("{DESCRIPTION_PREFIX}{k}={v}\n");
            }
        }
        d
    }

    /// Read the `splashlab.*` lines (and ImageJ's `finterval`) of an ImageDescription. Lines
    /// that are not the project's are ignored; a malformed value of the project's is an error
    /// message naming the line.
    pub(crate) fn from_description(text: &str) -> std::result::Result<Self, String> {
        let mut obj = serde_json::Map::new();
        let mut finterval = None;
        for (i, line) in text.lines().enumerate() {
            if let Some(rest) = line.strip_prefix(DESCRIPTION_PREFIX) {
                let (k, v) = rest.split_once('=').ok_or(format!("line {}: expected key=value", i + 1))?;
                let v: serde_json::Value =
                    serde_json::from_str(v).map_err(|e| format!("line {} ({k}): {e}", i + 1))?;
                obj.insert(k.to_string(), v);
            } else if let Some(v) = line.strip_prefix("finterval=") {
                finterval = v.trim().parse::<f64>().ok().filter(|f| *f > 0.0 && f.is_finite());
            }
        }
        let mut m: StoredMetadata =
            serde_json::from_value(serde_json::Value::Object(obj)).map_err(|e| e.to_string())?;
        if m.fps.is_none() {
            m.fps = finterval.map(|f| 1.0 / f);
        }
        Ok(m)
    }
}

enum Encoder {
    Standard(TiffEncoder<BufWriter<File>, TiffKindStandard>),
    Big(TiffEncoder<BufWriter<File>, TiffKindBig>),
}

/// Streams frames into a 16-bit TIFF stack (BigTIFF when it would pass 4 GB).
pub(crate) struct TiffWriter {
    dest: PathBuf,
    tmp: PathBuf,
    enc: Option<Encoder>,
    description: String,
    written: usize,
}

fn page<K: TiffKind>(
    enc: &mut TiffEncoder<BufWriter<File>, K>,
    frame: &Frame,
    description: Option<&str>,
) -> tiff::TiffResult<()> {
    let mut image = enc.new_image::<Gray16>(frame.width(), frame.height())?;
    if let Some(d) = description {
        image.encoder().write_tag(Tag::ImageDescription, d)?;
    }
    image.write_data(frame.as_raw())
}

fn tiff_err(dest: &Path, e: tiff::TiffError) -> Error {
    match e {
        tiff::TiffError::IoError(io) => Error::write(dest, io),
        other => Error::Failed(format!("{}: cannot write TIFF: {other}", dest.display())),
    }
}

impl TiffWriter {
    pub(crate) fn create(dest: &Path, tmp: PathBuf, info: &VideoInfo) -> Result<Self> {
        let file = File::create(&tmp).map_err(|e| Error::write(dest, e))?;
        let out = BufWriter::with_capacity(1 << 20, file);
        let bytes = info.width as u64 * info.height as u64 * 2 * info.frame_count as u64;
        // Leave room for the directories: switch to BigTIFF well before the 4 GB limit.
        let enc = if bytes > 3_900_000_000 {
            Encoder::Big(TiffEncoder::new_big(out).map_err(|e| tiff_err(dest, e))?)
        } else {
            Encoder::Standard(TiffEncoder::new(out).map_err(|e| tiff_err(dest, e))?)
        };
        Ok(TiffWriter {
            dest: dest.to_path_buf(),
            tmp,
            enc: Some(enc),
            description: StoredMetadata::from_info(info).to_description(info.frame_count),
            written: 0,
        })
    }

    pub(crate) fn write_frame(&mut self, frame: &Frame) -> Result<()> {
        let d = (self.written == 0).then_some(self.description.as_str());
        let r = match self.enc.as_mut().expect("open until finish") {
            Encoder::Standard(e) => page(e, frame, d),
            Encoder::Big(e) => page(e, frame, d),
        };
        r.map_err(|e| tiff_err(&self.dest, e))?;
        self.written += 1;
        Ok(())
    }

    pub(crate) fn finish(mut self) -> Result<PathBuf> {
        drop(self.enc.take()); // flushes the BufWriter
        let result = File::open(&self.tmp)
            .and_then(|f| f.sync_all())
            .and_then(|_| std::fs::rename(&self.tmp, &self.dest));
        if let Err(e) = result {
            let _ = std::fs::remove_file(&self.tmp);
            return Err(Error::write(&self.dest, e));
        }
        Ok(self.dest.clone())
    }
}

impl Drop for TiffWriter {
    fn drop(&mut self) {
        if self.enc.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes a folder of `frame_NNNNNN.png` (16-bit grey) and `video.json`, staged and moved into
/// place on finish.
pub(crate) struct PngFolderWriter {
    staged: Option<StagedDir>,
    digits: usize,
    meta: StoredMetadata,
    /// Each frame's time, when known (a frame number is no time: without a rate or the
    /// source's own times, none is stored).
    times: Vec<Option<f64>>,
    written: usize,
}

impl PngFolderWriter {
    pub(crate) fn create(dest: &Path, info: &VideoInfo) -> Result<Self> {
        let staged = StagedDir::replacing(dest, SEQUENCE_METADATA_FILE, &[])?;
        let digits = (info.frame_count.max(1) - 1).to_string().len().max(6);
        Ok(PngFolderWriter {
            staged: Some(staged),
            digits,
            meta: StoredMetadata::from_info(info),
            times: Vec::new(),
            written: 0,
        })
    }

    /// File name of frame `index`.
    pub(crate) fn frame_name(digits: usize, index: usize) -> String {
        format!("frame_{index:0digits$}.png")
    }

    pub(crate) fn write_frame(&mut self, frame: &Frame, time_s: Option<f64>) -> Result<()> {
        let staged = self.staged.as_ref().expect("open until finish");
        let path = staged.path().join(Self::frame_name(self.digits, self.written));
        let file = File::create(&path).map_err(|e| Error::write(&path, e))?;
        let mut out = BufWriter::new(file);
        frame.write_to(&mut out, image::ImageFormat::Png).map_err(|e| match e {
            image::ImageError::IoError(io) => Error::write(&path, io),
            other => Error::Failed(format!("{}: cannot write PNG: {other}", path.display())),
        })?;
        self.times.push(time_s);
        self.written += 1;
        Ok(())
    }

    pub(crate) fn finish(mut self) -> Result<PathBuf> {
        let staged = self.staged.take().expect("open until finish");
        let mut meta = self.meta.clone();
        meta.frame_times_s = std::mem::take(&mut self.times).into_iter().collect();
        crate::fsutil::write_json_atomic(&staged.path().join(SEQUENCE_METADATA_FILE), &meta)?;
        // The folder is replaced whole: no frame of an earlier, longer video stays to be read
        // as part of this one.
        staged.commit()
    }
}
