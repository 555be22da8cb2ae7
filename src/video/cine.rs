//! Phantom `.cine` reader (Vision Research high-speed cameras).
//!
//! Layout and traps are in `FORMATS.md`; in short: a 44-byte file header, a 40-byte bitmap
//! header, the camera SETUP (whose `Length` says how many of its fields this file really has),
//! tagged blocks (frame times, exposures), a table of 64-bit image offsets, then the images, each
//! behind its own small header. Grey frames only: 8/16-bit unpacked (rows bottom-up), packed
//! 10-bit (linearised to 12 bits through the camera's table) and packed 12-bit. Colour, raw
//! Bayer and JPEG-compressed files are refused with a clear error.
//!
//! Every value read from the header is checked against the file's size before it is used to
//! seek or allocate, so a damaged file gives an [`Error::Input`] naming the byte or frame, never a
//! panic or a huge allocation. Frames are read one at a time by seeking; only the offsets table
//! and the frame times (8 bytes per frame each) stay in memory.

use super::lut::lut_10bit_to_12bit;
use super::{Frame, FrameSource, SharedFrames, VideoInfo};
use crate::error::{Error, Result};
use serde::Serialize;
use std::fs::File;
use std::path::{Path, PathBuf};

/// Size of CINEFILEHEADER.
pub const FILE_HEADER_BYTES: u64 = 44;
/// Size of BITMAPINFOHEADER.
pub const BITMAP_HEADER_BYTES: u64 = 40;
/// SETUP bytes needed to reach its `Length` field (`Mark` at 140, `Length` at 142).
const SETUP_MIN_BYTES: u64 = 144;
/// Tagged block with one TIME64 per frame.
pub const BLOCK_TIME64: u16 = 1002;
/// Tagged block with one exposure (u32, units of 2⁻³² s) per frame.
pub const BLOCK_EXPOSURE: u16 = 1003;
/// Largest frame side accepted: far beyond any camera, small enough that w·h cannot overflow.
const MAX_SIDE: u32 = 1 << 16;

/// SETUP field offsets (bytes from the start of SETUP) used by the reader and the writer.
pub(crate) mod setup {
    pub const FRAME_RATE16: usize = 0;
    pub const MARK: usize = 140;
    pub const LENGTH: usize = 142;
    pub const IM_WIDTH: usize = 737;
    pub const IM_HEIGHT: usize = 739;
    pub const SERIAL: usize = 743;
    pub const FRAME_RATE: usize = 768;
    pub const SHUTTER_US: usize = 772;
    pub const CAMERA_VERSION: usize = 792;
    pub const SOFTWARE_VERSION: usize = 800;
    pub const CFA: usize = 808;
    pub const REAL_BPP: usize = 896;
    pub const DECIMATION: usize = 1556;
    pub const SHUTTER_NS: usize = 1568;
    pub const DESCRIPTION: usize = 1596;
    pub const DESCRIPTION_BYTES: usize = 4096;
    pub const BLACK_LEVEL: usize = 5732;
    pub const WHITE_LEVEL: usize = 5736;
    pub const F_OFFSET: usize = 6008;
    /// The SETUP length the project's writer uses (the one current camera software writes).
    pub const WRITER_LENGTH: usize = 10416;
}

/// How the pixels of each image are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CinePacking {
    /// One byte per pixel, rows bottom-up.
    Unpacked8,
    /// Two little-endian bytes per pixel, rows bottom-up.
    Unpacked16,
    /// Four 10-bit codes in five bytes, MSB first, rows top-down; linearised to 12 bits.
    Packed10,
    /// Two 12-bit values in three bytes, MSB first, rows top-down.
    Packed12,
}

impl CinePacking {
    /// Bytes of one image of `pixels` pixels.
    pub fn image_bytes(self, pixels: u64) -> u64 {
        match self {
            CinePacking::Unpacked8 => pixels,
            CinePacking::Unpacked16 => pixels * 2,
            CinePacking::Packed10 => (pixels * 10).div_ceil(8),
            CinePacking::Packed12 => (pixels * 12).div_ceil(8),
        }
    }
}

/// The raw header values of a .cine file, as stored (for `splashlab info --json` and tests).
/// SETUP fields the file's `Length` does not reach are `None`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CineHeader {
    pub compression: u16,
    pub version: u16,
    pub first_movie_image: i32,
    pub total_image_count: u32,
    pub first_image_no: i32,
    pub image_count: u32,
    pub off_image_header: u32,
    pub off_setup: u32,
    pub off_image_offsets: u32,
    pub trigger_time_fraction: u32,
    pub trigger_time_seconds: u32,
    pub bi_width: i32,
    pub bi_height: i32,
    pub bi_bit_count: u16,
    pub bi_compression: u32,
    pub bi_size_image: u32,
    pub bi_x_pels_per_meter: i32,
    pub bi_y_pels_per_meter: i32,
    pub setup_length: u16,
    pub frame_rate16: u16,
    pub serial: Option<u32>,
    pub frame_rate: Option<u32>,
    pub shutter_us: Option<u32>,
    pub camera_version: Option<u32>,
    pub software_version: Option<u32>,
    pub cfa: Option<u32>,
    pub real_bpp: Option<u32>,
    pub decimation: Option<u32>,
    pub shutter_ns: Option<u32>,
    pub description: Option<String>,
    pub black_level: Option<i32>,
    pub white_level: Option<i32>,
    /// The software's brightness offset for exports (fraction of full scale).
    pub f_offset: Option<f32>,
    pub packing: CinePacking,
}

/// A reader for one .cine file.
#[derive(Debug)]
pub struct CineReader {
    path: PathBuf,
    file: File,
    file_len: u64,
    info: VideoInfo,
    header: CineHeader,
    offsets: Vec<u64>,
    times_s: Option<Vec<f64>>,
    exposures_s: Option<Vec<f64>>,
    image_bytes: usize,
    bottom_up: bool,
    buf: Vec<u8>,
}

/// Little-endian fields of a byte slice that sits at `base` in `path`.
struct Fields<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    base: u64,
}

impl Fields<'_> {
    fn get<const N: usize>(&self, at: usize) -> Result<[u8; N]> {
        self.bytes.get(at..at + N).and_then(|s| s.try_into().ok()).ok_or_else(|| {
            Error::input(
                self.path,
                format!("byte {}", self.base + at as u64),
                "the file ends inside its header",
            )
        })
    }
    fn u16(&self, at: usize) -> Result<u16> {
        Ok(u16::from_le_bytes(self.get(at)?))
    }
    fn u32(&self, at: usize) -> Result<u32> {
        Ok(u32::from_le_bytes(self.get(at)?))
    }
    fn i32(&self, at: usize) -> Result<i32> {
        Ok(i32::from_le_bytes(self.get(at)?))
    }
    /// A u32 field of SETUP, only when the file's SETUP is long enough to hold it.
    fn opt_u32(&self, at: usize) -> Option<u32> {
        self.u32(at).ok()
    }
    fn opt_i32(&self, at: usize) -> Option<i32> {
        self.i32(at).ok()
    }
}

/// `buf.len()` bytes at `offset`. A positional read, which moves no cursor, so that threads can
/// share the file ([`CineReader`]'s [`SharedFrames`]).
#[cfg(unix)]
fn read_at(file: &File, path: &Path, offset: u64, buf: &mut [u8]) -> Result<()> {
    use std::os::unix::fs::FileExt;
    file.read_exact_at(buf, offset).map_err(|e| Error::read(path, e))
}

/// `buf.len()` bytes at `offset` (where positional reads are not available: through the cursor).
#[cfg(not(unix))]
fn read_at(mut file: &File, path: &Path, offset: u64, buf: &mut [u8]) -> Result<()> {
    file.seek(SeekFrom::Start(offset)).map_err(|e| Error::read(path, e))?;
    file.read_exact(buf).map_err(|e| Error::read(path, e))
}

/// Time (s) of a TIME64 (u32 fraction of a second in units of 2⁻³², u32 seconds) relative to
/// another.
fn time64_diff_s(frac: u32, secs: u32, ref_frac: u32, ref_secs: u32) -> f64 {
    (secs as i64 - ref_secs as i64) as f64 + (frac as i64 - ref_frac as i64) as f64 / 4_294_967_296.0
}

impl CineReader {
    /// Open `path` and check its headers, offsets table and tagged blocks against its size.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| Error::read(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::read(path, e))?.len();
        let bad = |at: u64, msg: String| Error::input(path, format!("byte {at}"), msg);

        // ---- CINEFILEHEADER
        if file_len < FILE_HEADER_BYTES {
            return Err(bad(
                0,
                format!("the file is {file_len} bytes; a .cine file starts with a {FILE_HEADER_BYTES}-byte header"),
            ));
        }
        let mut head = [0u8; FILE_HEADER_BYTES as usize];
        read_at(&file, path, 0, &mut head)?;
        let h = Fields { path, bytes: &head, base: 0 };
        if &head[..2] != b"CI" {
            return Err(bad(
                0,
                format!(
                    "found {}; expected the .cine mark \"CI\"",
                    crate::readable::bytes_as_text(&head[..2])
                ),
            ));
        }
        let compression = h.u16(4)?;
        match compression {
            0 => {}
            1 => return Err(bad(4, "Compression 1: JPEG-compressed .cine files are not supported; expected 0 (grey, uncompressed). Export the recording uncompressed or as TIFF".into())),
            2 => return Err(bad(4, "Compression 2: raw Bayer (colour sensor) .cine files are not supported; expected 0 (grey)".into())),
            c => return Err(bad(4, format!("Compression {c} is unknown; expected 0 (grey, uncompressed)"))),
        }
        let version = h.u16(6)?;
        if version > 1 {
            return Err(bad(
                6,
                format!("Version {version}; expected 0 (32-bit image offsets) or 1 (64-bit)"),
            ));
        }
        let first_movie_image = h.i32(8)?;
        let total_image_count = h.u32(12)?;
        let first_image_no = h.i32(16)?;
        let image_count = h.u32(20)?;
        let off_image_header = h.u32(24)?;
        let off_setup = h.u32(28)?;
        let off_image_offsets = h.u32(32)?;
        let trigger_time_fraction = h.u32(36)?;
        let trigger_time_seconds = h.u32(40)?;

        // ---- BITMAPINFOHEADER
        let bih = off_image_header as u64;
        if bih < FILE_HEADER_BYTES || bih + BITMAP_HEADER_BYTES > file_len {
            return Err(bad(
                24,
                format!(
                    "OffImageHeader {bih} puts the {BITMAP_HEADER_BYTES}-byte bitmap header outside the file ({file_len} bytes)"
                ),
            ));
        }
        let mut bmp = [0u8; BITMAP_HEADER_BYTES as usize];
        read_at(&file, path, bih, &mut bmp)?;
        let b = Fields { path, bytes: &bmp, base: bih };
        let bi_width = b.i32(4)?;
        let bi_height = b.i32(8)?;
        let bi_bit_count = b.u16(14)?;
        let bi_compression = b.u32(16)?;
        let bi_size_image = b.u32(20)?;
        let bi_x_pels_per_meter = b.i32(24)?;
        let bi_y_pels_per_meter = b.i32(28)?;
        if bi_width <= 0 || bi_width as u32 > MAX_SIDE {
            return Err(bad(bih + 4, format!("biWidth {bi_width}; expected 1 to {MAX_SIDE} pixels")));
        }
        // A negative height means rows stored top-down (the bitmap convention).
        if bi_height == 0 || bi_height.unsigned_abs() > MAX_SIDE {
            return Err(bad(bih + 8, format!("biHeight {bi_height}; expected 1 to {MAX_SIDE} pixels")));
        }
        let (width, height) = (bi_width as u32, bi_height.unsigned_abs());
        let packing = match (bi_bit_count, bi_compression) {
            (8, 0) => CinePacking::Unpacked8,
            (16, 0) => CinePacking::Unpacked16,
            (_, 256) => CinePacking::Packed10,
            (_, 1024) => CinePacking::Packed12,
            (24 | 48, _) => {
                return Err(bad(
                    bih + 14,
                    format!("biBitCount {bi_bit_count}: colour .cine files are not supported; expected 8 or 16 (grey)"),
                ))
            }
            (8 | 16, c) => {
                return Err(bad(
                    bih + 16,
                    format!("biCompression {c} is unknown; expected 0 (unpacked), 256 (packed 10-bit) or 1024 (packed 12-bit)"),
                ))
            }
            (n, _) => return Err(bad(bih + 14, format!("biBitCount {n}; expected 8 or 16"))),
        };
        let image_bytes = packing.image_bytes(width as u64 * height as u64);
        if image_bytes > file_len {
            return Err(bad(
                bih + 4,
                format!("{width}×{height} pixels need {image_bytes} bytes per frame, more than the whole file ({file_len} bytes)"),
            ));
        }

        // ---- SETUP: trust only the fields inside its own Length.
        let so = off_setup as u64;
        if so < FILE_HEADER_BYTES || so + SETUP_MIN_BYTES > file_len {
            return Err(bad(
                28,
                format!("OffSetup {so} puts the camera setup outside the file ({file_len} bytes)"),
            ));
        }
        let mut setup_head = [0u8; SETUP_MIN_BYTES as usize];
        read_at(&file, path, so, &mut setup_head)?;
        if &setup_head[setup::MARK..setup::MARK + 2] != b"ST" {
            return Err(bad(so + setup::MARK as u64, "expected the setup mark \"ST\"".into()));
        }
        let setup_length = u16::from_le_bytes([setup_head[setup::LENGTH], setup_head[setup::LENGTH + 1]]);
        if (setup_length as u64) < SETUP_MIN_BYTES || so + setup_length as u64 > file_len {
            return Err(bad(
                so + setup::LENGTH as u64,
                format!(
                    "setup Length {setup_length}; expected at least {SETUP_MIN_BYTES} and to end inside the file ({file_len} bytes)"
                ),
            ));
        }
        let mut setup_bytes = vec![0u8; setup_length as usize];
        read_at(&file, path, so, &mut setup_bytes)?;
        let s = Fields { path, bytes: &setup_bytes, base: so };
        let frame_rate16 = s.u16(setup::FRAME_RATE16)?;
        let cfa = s.opt_u32(setup::CFA);
        if let Some(c) = cfa.filter(|&c| c != 0) {
            return Err(bad(
                so + setup::CFA as u64,
                format!("CFA {c}: colour-sensor (Bayer) .cine files are not supported; expected 0 (grey)"),
            ));
        }
        let description =
            setup_bytes.get(setup::DESCRIPTION..setup::DESCRIPTION + setup::DESCRIPTION_BYTES).map(|d| {
                let end = d.iter().position(|&c| c == 0).unwrap_or(d.len());
                String::from_utf8_lossy(&d[..end]).into_owned()
            });
        let header = CineHeader {
            compression,
            version,
            first_movie_image,
            total_image_count,
            first_image_no,
            image_count,
            off_image_header,
            off_setup,
            off_image_offsets,
            trigger_time_fraction,
            trigger_time_seconds,
            bi_width,
            bi_height,
            bi_bit_count,
            bi_compression,
            bi_size_image,
            bi_x_pels_per_meter,
            bi_y_pels_per_meter,
            setup_length,
            frame_rate16,
            serial: s.opt_u32(setup::SERIAL),
            frame_rate: s.opt_u32(setup::FRAME_RATE),
            shutter_us: s.opt_u32(setup::SHUTTER_US),
            camera_version: s.opt_u32(setup::CAMERA_VERSION),
            software_version: s.opt_u32(setup::SOFTWARE_VERSION),
            cfa,
            real_bpp: s.opt_u32(setup::REAL_BPP),
            decimation: s.opt_u32(setup::DECIMATION),
            shutter_ns: s.opt_u32(setup::SHUTTER_NS),
            description,
            black_level: s.opt_i32(setup::BLACK_LEVEL),
            white_level: s.opt_i32(setup::WHITE_LEVEL),
            f_offset: s.opt_u32(setup::F_OFFSET).map(f32::from_bits),
            packing,
        };

        // ---- offsets table
        let count = image_count as u64;
        let entry = if version == 0 { 4 } else { 8 };
        let table_at = off_image_offsets as u64;
        let table_end = table_at + count * entry;
        if table_at < FILE_HEADER_BYTES || table_end > file_len {
            return Err(bad(
                20,
                format!(
                    "ImageCount {count} needs a {}-byte offsets table at byte {table_at} (OffImageOffsets), past the end of the file ({file_len} bytes)",
                    count * entry
                ),
            ));
        }
        let mut table = vec![0u8; (count * entry) as usize];
        read_at(&file, path, table_at, &mut table)?;
        let offsets: Vec<u64> = if entry == 8 {
            table.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().unwrap())).collect()
        } else {
            table.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap()) as u64).collect()
        };
        for (i, &off) in offsets.iter().enumerate() {
            if off < table_end {
                return Err(Error::input(
                    path,
                    format!("frame {i}"),
                    format!(
                        "image offset {off} lies inside the headers or the offsets table (which ends at byte {table_end}): ImageCount {count} at byte 20 does not match the offsets table"
                    ),
                ));
            }
            if off.checked_add(8 + image_bytes).is_none_or(|end| end > file_len) {
                return Err(Error::input(
                    path,
                    format!("frame {i}"),
                    format!(
                        "image at byte {off} with {image_bytes} pixel bytes runs past the end of the file ({file_len} bytes)"
                    ),
                ));
            }
        }

        // ---- tagged blocks between SETUP and the offsets table
        let mut times_s = None;
        let mut exposures_s = None;
        let mut pos = so + setup_length as u64;
        while pos + 8 <= table_at {
            let mut bh = [0u8; 8];
            read_at(&file, path, pos, &mut bh)?;
            let size = u32::from_le_bytes(bh[..4].try_into().unwrap()) as u64;
            let kind = u16::from_le_bytes([bh[4], bh[5]]);
            if size < 8 || pos + size > table_at {
                return Err(bad(
                    pos,
                    format!(
                        "tagged block of {size} bytes; expected at least 8 and to end before the offsets table at byte {table_at}"
                    ),
                ));
            }
            let data_len = size - 8;
            let per_frame: Option<u64> = match kind {
                BLOCK_TIME64 => Some(8),
                BLOCK_EXPOSURE => Some(4),
                _ => None,
            };
            if let Some(per_frame) = per_frame {
                let values = data_len / per_frame;
                if values != count {
                    return Err(bad(
                        20,
                        format!(
                            "ImageCount {count} does not match the {values} values in the tagged block {kind} at byte {pos}"
                        ),
                    ));
                }
                let mut data = vec![0u8; (count * per_frame) as usize];
                read_at(&file, path, pos + 8, &mut data)?;
                if kind == BLOCK_TIME64 {
                    times_s = Some(
                        data.chunks_exact(8)
                            .map(|c| {
                                let frac = u32::from_le_bytes(c[..4].try_into().unwrap());
                                let secs = u32::from_le_bytes(c[4..].try_into().unwrap());
                                time64_diff_s(frac, secs, trigger_time_fraction, trigger_time_seconds)
                            })
                            .collect::<Vec<f64>>(),
                    );
                } else {
                    exposures_s = Some(
                        data.chunks_exact(4)
                            .map(|c| u32::from_le_bytes(c.try_into().unwrap()) as f64 / 4_294_967_296.0)
                            .collect::<Vec<f64>>(),
                    );
                }
            }
            pos += size;
        }

        // ---- what a user wants to know, in the units of the frames returned
        let bit_depth = match packing {
            CinePacking::Unpacked8 => 8,
            CinePacking::Unpacked16 => header.real_bpp.filter(|b| (1..=16).contains(b)).unwrap_or(16),
            CinePacking::Packed10 | CinePacking::Packed12 => 12,
        };
        let max = if bit_depth >= 16 { 65535 } else { (1i64 << bit_depth) - 1 };
        let level = |v: Option<i32>| -> Option<u32> {
            let v = v? as i64;
            let v = if packing == CinePacking::Packed10 {
                // Packed 10-bit files give their levels as 10-bit codes.
                (0..1024).contains(&v).then(|| lut_10bit_to_12bit()[v as usize] as i64)?
            } else {
                v
            };
            (0..=max).contains(&v).then_some(v as u32)
        };
        let (mut black_level, mut white_level) = (level(header.black_level), level(header.white_level));
        if let (Some(b), Some(w)) = (black_level, white_level) {
            if w <= b {
                (black_level, white_level) = (None, None);
            }
        }
        let fps = header.frame_rate.filter(|&r| r > 0).or((frame_rate16 > 0).then_some(frame_rate16 as u32));
        let exposure_s = exposures_s
            .as_ref()
            .and_then(|e: &Vec<f64>| e.first().copied())
            .or(header.shutter_ns.filter(|&n| n > 0).map(|n| n as f64 * 1e-9))
            .or(header.shutter_us.filter(|&n| n > 0).map(|n| n as f64 * 1e-6));
        // Files not from a camera (the project's own writer) leave both at 0.
        let camera = match (header.camera_version.filter(|&v| v != 0), header.serial.filter(|&s| s != 0)) {
            (Some(v), Some(s)) => Some(format!("Phantom (camera version {v}), serial {s}")),
            (None, Some(s)) => Some(format!("Phantom, serial {s}")),
            (Some(v), None) => Some(format!("Phantom (camera version {v})")),
            (None, None) => None,
        };
        let mut info = VideoInfo {
            path: path.to_path_buf(),
            format: "cine".into(),
            width,
            height,
            bit_depth,
            frame_count: count as usize,
            fps: fps.map(|f| f as f64),
            first_frame_number: first_image_no as i64,
            sensor_pitch_um: (bi_x_pels_per_meter > 0).then(|| 1e6 / bi_x_pels_per_meter as f64),
            camera,
            black_level,
            white_level,
            exposure_s,
            trigger_time_unix_s: Some(
                trigger_time_seconds as f64 + trigger_time_fraction as f64 / 4_294_967_296.0,
            ),
            export_offset: header.f_offset.filter(|o| o.is_finite() && o.abs() < 1.0).map(|o| o as f64),
            playback_delay_s: None,
            sources: Default::default(),
        };
        if header.frame_rate.is_some_and(|r| r > 0) {
            info.set_source("fps", "cine header, SETUP FrameRate");
        } else if fps.is_some() {
            info.set_source("fps", "cine header, legacy SETUP FrameRate16");
        }
        if times_s.is_some() {
            info.set_source("frame_times", "cine TIME64 block");
        }
        if exposures_s.as_ref().is_some_and(|e| !e.is_empty()) {
            info.set_source("exposure_s", "cine exposure block, frame 0");
        } else if header.shutter_ns.is_some_and(|n| n > 0) {
            info.set_source("exposure_s", "cine header, SETUP ShutterNs");
        } else if info.exposure_s.is_some() {
            info.set_source("exposure_s", "cine header, SETUP Shutter");
        }
        if bit_depth == 12 && matches!(packing, CinePacking::Packed10) {
            info.set_source("bit_depth", "cine packed 10-bit pixels linearised to 12 bits");
        } else if header.real_bpp.is_some() && matches!(packing, CinePacking::Unpacked16) {
            info.set_source("bit_depth", "cine header, SETUP RealBPP");
        }
        if info.sensor_pitch_um.is_some() {
            info.set_source("sensor_pitch_um", "cine bitmap header, biXPelsPerMeter");
        }
        info.set_source("first_frame_number", "cine header, FirstImageNo");
        info.set_source("trigger_time_unix_s", "cine header, TriggerTime");
        let bottom_up = matches!(packing, CinePacking::Unpacked8 | CinePacking::Unpacked16) && bi_height > 0;
        Ok(CineReader {
            path: path.to_path_buf(),
            file,
            file_len,
            info,
            header,
            offsets,
            times_s,
            exposures_s,
            image_bytes: image_bytes as usize,
            bottom_up,
            buf: Vec::new(),
        })
    }

    /// The raw header values.
    pub fn header(&self) -> &CineHeader {
        &self.header
    }

    /// Exposure of frame `index` (s), from the exposure block when the file has one.
    pub fn exposure_s(&self, index: usize) -> Option<f64> {
        match &self.exposures_s {
            Some(e) => e.get(index).copied(),
            None => self.info.exposure_s,
        }
    }

    /// Read frame `index` without linearising or flipping: the stored codes (10-bit codes for
    /// packed 10-bit files), rows in the order the file stores them.
    fn read_stored(&self, index: usize, buf: &mut Vec<u8>) -> Result<()> {
        let off = *self.offsets.get(index).ok_or_else(|| {
            Error::input(
                &self.path,
                format!("frame {index}"),
                format!("the file holds {} frames", self.offsets.len()),
            )
        })?;
        let mut ann = [0u8; 4];
        read_at(&self.file, &self.path, off, &mut ann)?;
        let ann = u32::from_le_bytes(ann) as u64;
        // AnnotationSize counts itself and the ImageSize field that follows the annotation.
        // ImageSize itself is not trusted (it is corrupt in some files): the size comes from
        // the bitmap header.
        if ann < 8 || off + ann + self.image_bytes as u64 > self.file_len {
            return Err(Error::input(
                &self.path,
                format!("frame {index}"),
                format!(
                    "image header at byte {off} gives AnnotationSize {ann}; expected at least 8 with the {} pixel bytes ending inside the file ({} bytes)",
                    self.image_bytes, self.file_len
                ),
            ));
        }
        buf.resize(self.image_bytes, 0);
        read_at(&self.file, &self.path, off + ann, buf)
    }

    /// The frame from its stored bytes.
    fn decode(&self, src: &[u8]) -> Frame {
        let (w, h) = (self.info.width as usize, self.info.height as usize);
        let mut out = vec![0u16; w * h];
        // Unpacked rows are flipped while they are converted (one pass over the pixels).
        let max = self.info.max_value().min(u16::MAX as u32) as u16;
        match self.header.packing {
            CinePacking::Unpacked8 => {
                for (y, row) in src.chunks_exact(w).take(h).enumerate() {
                    let dst = if self.bottom_up { h - 1 - y } else { y };
                    for (o, &s) in out[dst * w..(dst + 1) * w].iter_mut().zip(row) {
                        *o = s as u16;
                    }
                }
            }
            CinePacking::Unpacked16 => {
                for (y, row) in src.chunks_exact(2 * w).take(h).enumerate() {
                    let dst = if self.bottom_up { h - 1 - y } else { y };
                    unpack16(row, &mut out[dst * w..(dst + 1) * w], max);
                }
            }
            CinePacking::Packed10 => unpack10(src, &mut out, lut_10bit_to_12bit()),
            CinePacking::Packed12 => unpack12(src, &mut out),
        }
        Frame::from_raw(w as u32, h as u32, out).expect("buffer sized w×h")
    }
}

#[cfg(unix)]
impl SharedFrames for CineReader {
    /// Read with positional reads into a buffer of its own: any number of threads at once.
    fn frame_at(&self, index: usize) -> Result<std::borrow::Cow<'_, Frame>> {
        let mut buf = Vec::new();
        self.read_stored(index, &mut buf)?;
        Ok(std::borrow::Cow::Owned(self.decode(&buf)))
    }
}

impl FrameSource for CineReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn own_frame_times_s(&self) -> Option<&[f64]> {
        self.times_s.as_deref()
    }

    fn details(&self) -> Option<serde_json::Value> {
        serde_json::to_value(&self.header).ok()
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        let mut buf = std::mem::take(&mut self.buf);
        let read = self.read_stored(index, &mut buf);
        let frame = read.map(|_| self.decode(&buf));
        self.buf = buf;
        frame
    }

    #[cfg(unix)]
    fn shared_frames(&self) -> Option<&dyn SharedFrames> {
        Some(self)
    }
}

/// Little-endian 16-bit values, saturated at `max` (the declared bit depth).
fn unpack16(src: &[u8], out: &mut [u16], max: u16) {
    for (o, s) in out.iter_mut().zip(src.chunks_exact(2)) {
        *o = u16::from_le_bytes([s[0], s[1]]).min(max);
    }
}

/// Four 10-bit codes in five bytes, MSB first, each mapped through the linearisation table.
fn unpack10(src: &[u8], out: &mut [u16], lut: &[u16; 1024]) {
    let groups = out.len() / 4;
    let (whole, rest) = out.split_at_mut(groups * 4);
    for (o, b) in whole.chunks_exact_mut(4).zip(src.chunks_exact(5)) {
        let (b0, b1, b2, b3, b4) =
            (b[0] as usize, b[1] as usize, b[2] as usize, b[3] as usize, b[4] as usize);
        // The masks keep every index below 1024, so the look-ups need no bounds checks.
        o[0] = lut[((b0 << 2) | (b1 >> 6)) & 0x3FF];
        o[1] = lut[(((b1 & 0x3F) << 4) | (b2 >> 4)) & 0x3FF];
        o[2] = lut[(((b2 & 0x0F) << 6) | (b3 >> 2)) & 0x3FF];
        o[3] = lut[(((b3 & 0x03) << 8) | b4) & 0x3FF];
    }
    // A last partial group (pixel counts that are not a multiple of 4).
    if !rest.is_empty() {
        let b = src.get(groups * 5..).unwrap_or(&[]);
        let g = |i: usize| b.get(i).copied().unwrap_or(0) as usize;
        let codes = [
            (g(0) << 2) | (g(1) >> 6),
            ((g(1) & 0x3F) << 4) | (g(2) >> 4),
            ((g(2) & 0x0F) << 6) | (g(3) >> 2),
            ((g(3) & 0x03) << 8) | g(4),
        ];
        for (o, c) in rest.iter_mut().zip(codes) {
            *o = lut[c & 0x3FF];
        }
    }
}

/// Two 12-bit values in three bytes, MSB first.
fn unpack12(src: &[u8], out: &mut [u16]) {
    for (o, b) in out.chunks_mut(2).zip(src.chunks(3)) {
        let g = |i: usize| b.get(i).copied().unwrap_or(0) as u16;
        let vals = [(g(0) << 4) | (g(1) >> 4), ((g(1) & 0x0F) << 8) | g(2)];
        for (o, v) in o.iter_mut().zip(vals) {
            *o = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed10_unpacks_msb_first() {
        // Codes 1, 2, 3, 4 in 10 bits each: 0000000001 0000000010 0000000011 0000000100.
        let bits = [0b0000_0000, 0b0100_0000, 0b0010_0000, 0b0000_1100, 0b0000_0100];
        let identity: Vec<u16> = (0..1024).collect();
        let mut out = [0u16; 4];
        unpack10(&bits, &mut out, identity.as_slice().try_into().unwrap());
        assert_eq!(out, [1, 2, 3, 4]);
    }

    /// The fast unpacker against reading the bit stream one bit at a time, on seeded random
    /// bytes and every remainder of a group.
    #[test]
    fn packed10_matches_a_bit_by_bit_reference() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let identity: Vec<u16> = (0..1024).collect();
        let lut: &[u16; 1024] = identity.as_slice().try_into().unwrap();
        for pixels in [1usize, 2, 3, 4, 5, 63, 64, 1001] {
            let bytes: Vec<u8> = (0..(pixels * 10).div_ceil(8)).map(|_| rng.random()).collect();
            let bit = |i: usize| (bytes[i / 8] >> (7 - i % 8)) & 1;
            let want: Vec<u16> = (0..pixels)
                .map(|p| (0..10).fold(0u16, |acc, k| (acc << 1) | bit(p * 10 + k) as u16))
                .collect();
            let mut got = vec![0u16; pixels];
            unpack10(&bytes, &mut got, lut);
            assert_eq!(got, want, "{pixels} pixels");
        }
    }

    #[test]
    fn packed12_unpacks_msb_first() {
        let mut out = [0u16; 2];
        unpack12(&[0xAB, 0xCD, 0xEF], &mut out);
        assert_eq!(out, [0xABC, 0xDEF]);
    }
}
