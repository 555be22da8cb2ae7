//! A folder of numbered images (PNG, TIFF, BMP, JPEG) as a video.
//!
//! Frames are ordered by the number in each file name (the last run of digits in the stem, so
//! `drop_9.png` comes before `drop_10.png`), not by the names' alphabetical order. A
//! `video.json` beside the images (the project's PNG writer makes one) gives the frame rate,
//! first frame number, bit depth, levels and frame times. What it does not give is taken from
//! the camera software's files in the folder or beside it ([`super::camera_files`]: Photron
//! `.cih`/`.cihx`, IDT `_config.xsv`/`.mii`), so a folder exported by the camera knows its rate. Images are decoded one at a time, when
//! read; a frame that cannot be decoded or differs in size gives an error naming the file and
//! the frame.

use super::camera_files::CameraFiles;
use super::tiff_write::{StoredMetadata, SEQUENCE_METADATA_FILE};
use super::{Frame, FrameSource, SharedFrames, VideoInfo};
use crate::error::{Error, Result};
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// File extensions read as frames (lower case).
pub const IMAGE_EXTENSIONS: &[&str] = &["png", "tif", "tiff", "bmp", "jpg", "jpeg"];

/// A reader for a folder of numbered images.
#[derive(Debug)]
pub struct SequenceReader {
    files: Vec<PathBuf>,
    info: VideoInfo,
    times_s: Option<Vec<f64>>,
}

/// The frame number in a file name: the last run of digits in its stem.
pub fn frame_number(name: &str) -> Option<u64> {
    let stem = name.rsplit_once('.').map(|(s, _)| s).unwrap_or(name);
    let end = stem.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = stem[..end].rfind(|c: char| !c.is_ascii_digit()).map(|i| i + 1).unwrap_or(0);
    stem[start..end].parse().ok()
}

/// Decode one image file into a frame at its own bit depth (8-bit images keep values 0–255).
/// Colour images are converted to grey (luma); images with alpha lose it.
pub fn read_image_file(path: &Path, location: &str) -> Result<(Frame, u32)> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if ext == "tif" || ext == "tiff" {
        return super::tiff::read_first_page(path).map_err(|e| match e {
            Error::Input { file, location: l, message } => {
                Error::Input { file, location: format!("{location} ({l})"), message }
            }
            other => other,
        });
    }
    let reader = image::ImageReader::open(path).map_err(|e| Error::read(path, e))?;
    let reader = reader.with_guessed_format().map_err(|e| Error::read(path, e))?;
    let img = reader.decode().map_err(|e| match e {
        image::ImageError::IoError(io) if io.kind() != std::io::ErrorKind::UnexpectedEof => {
            Error::read(path, io)
        }
        other => Error::input(path, location, format!("cannot decode the image: {other}")),
    })?;
    let eight_bit = img.color().bytes_per_pixel() / img.color().channel_count() == 1;
    let (w, h) = (img.width(), img.height());
    if eight_bit {
        let px: Vec<u16> = img.into_luma8().into_raw().into_iter().map(u16::from).collect();
        Ok((Frame::from_raw(w, h, px).expect("w×h"), 8))
    } else {
        Ok((img.into_luma16(), 16))
    }
}

impl SequenceReader {
    /// List the images of `dir` in frame order and read the first to learn the frame size.
    pub fn open(dir: &Path) -> Result<Self> {
        let entries = std::fs::read_dir(dir).map_err(|e| Error::read(dir, e))?;
        let mut found: Vec<(Option<u64>, String, PathBuf)> = Vec::new();
        for entry in entries {
            let entry = entry.map_err(|e| Error::read(dir, e))?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let ext = Path::new(&name).extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
            if name.starts_with('.') || !ext.is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.as_str())) {
                continue;
            }
            if !entry.file_type().map_err(|e| Error::read(entry.path(), e))?.is_file() {
                continue;
            }
            found.push((frame_number(&name), name, entry.path()));
        }
        if found.is_empty() {
            return Err(Error::input(
                dir,
                "folder",
                format!("holds no images; expected numbered {} files", IMAGE_EXTENSIONS.join("/")),
            ));
        }
        let numbered = found.iter().filter(|f| f.0.is_some()).count();
        if numbered != 0 && numbered != found.len() {
            let odd = found.iter().find(|f| f.0.is_none()).expect("one is unnumbered");
            return Err(Error::input(
                &odd.2,
                "file name",
                "carries no frame number while the other images do; expected a number in every name",
            ));
        }
        found.sort_by(|a, b| (a.0, &a.1).cmp(&(b.0, &b.1)));
        if let Some(w) = found.windows(2).find(|w| w[0].0.is_some() && w[0].0 == w[1].0) {
            return Err(Error::input(
                &w[1].2,
                "file name",
                format!("has the same frame number {} as {}", w[1].0.unwrap_or(0), w[0].1),
            ));
        }
        let files: Vec<PathBuf> = found.into_iter().map(|f| f.2).collect();

        let meta_path = dir.join(SEQUENCE_METADATA_FILE);
        let meta: StoredMetadata = if meta_path.is_file() {
            let text = std::fs::read_to_string(&meta_path).map_err(|e| Error::read(&meta_path, e))?;
            serde_json::from_str(&text).map_err(|e| {
                Error::input(&meta_path, format!("line {}, column {}", e.line(), e.column()), e.to_string())
            })?
        } else {
            StoredMetadata::default()
        };

        let (first, native_bits) = read_image_file(&files[0], "frame 0")?;
        let bit_depth = meta.bit_depth.filter(|b| (1..=native_bits).contains(b)).unwrap_or(native_bits);
        let mut info = VideoInfo::new(dir, "image-sequence", first.width(), first.height(), bit_depth);
        info.frame_count = files.len();
        info.fps = meta.fps.filter(|f| f.is_finite() && *f > 0.0);
        info.first_frame_number = meta.first_frame_number.unwrap_or(0);
        info.black_level = meta.black_level;
        info.white_level = meta.white_level;
        info.exposure_s = meta.exposure_s;
        info.sensor_pitch_um = meta.sensor_pitch_um;
        info.camera = meta.camera;
        info.trigger_time_unix_s = meta.trigger_time_unix_s;
        info.export_offset = meta.export_offset;
        let from_json = [
            ("fps", info.fps.is_some()),
            ("first_frame_number", meta.first_frame_number.is_some()),
            ("bit_depth", meta.bit_depth.is_some_and(|b| b == bit_depth)),
            ("black_level", meta.black_level.is_some()),
            ("white_level", meta.white_level.is_some()),
            ("exposure_s", meta.exposure_s.is_some()),
            ("sensor_pitch_um", meta.sensor_pitch_um.is_some()),
            ("camera", info.camera.is_some()),
            ("trigger_time_unix_s", meta.trigger_time_unix_s.is_some()),
            ("export_offset", meta.export_offset.is_some()),
            ("frame_times", meta.frame_times_s.is_some()),
        ];
        for (field, given) in from_json {
            if given {
                info.set_source(field, SEQUENCE_METADATA_FILE);
            }
        }
        if !info.sources.contains_key("bit_depth") {
            info.set_source("bit_depth", format!("the images, {native_bits}-bit"));
        }
        let first_name = files[0].file_name().map(|n| n.to_string_lossy().into_owned());
        CameraFiles::for_folder(dir, first_name.as_deref())?.fill(&mut info);
        if let Some(t) = &meta.frame_times_s {
            if t.len() != files.len() {
                return Err(Error::input(
                    &meta_path,
                    "frame_times_s",
                    format!("holds {} times for the {} images in the folder", t.len(), files.len()),
                ));
            }
        }
        Ok(SequenceReader { files, info, times_s: meta.frame_times_s })
    }

    /// The image files, in frame order.
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

impl FrameSource for SequenceReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn own_frame_times_s(&self) -> Option<&[f64]> {
        self.times_s.as_deref()
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        self.frame_at(index).map(Cow::into_owned)
    }

    fn shared_frames(&self) -> Option<&dyn SharedFrames> {
        Some(self)
    }
}

impl SharedFrames for SequenceReader {
    /// Each frame its own file: any number of threads read and decode at once.
    fn frame_at(&self, index: usize) -> Result<Cow<'_, Frame>> {
        let at = format!("frame {index}");
        let path = self.files.get(index).ok_or_else(|| {
            Error::input(&self.info.path, at.clone(), format!("the folder holds {} images", self.files.len()))
        })?;
        let (mut frame, _) = read_image_file(path, &at)?;
        let max = self.info.max_value();
        super::clamp_to(&mut frame, max);
        if frame.dimensions() != (self.info.width, self.info.height) {
            return Err(Error::input(
                path,
                at,
                format!(
                    "is {}×{}; expected {}×{} like frame 0",
                    frame.width(),
                    frame.height(),
                    self.info.width,
                    self.info.height
                ),
            ));
        }
        Ok(Cow::Owned(frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_come_from_the_last_digits() {
        assert_eq!(frame_number("drop_0009.png"), Some(9));
        assert_eq!(frame_number("run2_frame10.tif"), Some(10));
        assert_eq!(frame_number("img.png"), None);
        assert_eq!(frame_number("42"), Some(42));
    }
}
