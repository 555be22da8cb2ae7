//! TIFF stacks: every page a frame, 8 or 16-bit grey, little- or big-endian, through the `tiff`
//! crate (the `image` crate decodes only the first page).
//!
//! Two cases the `tiff` crate does not handle are read by hand here:
//! - **palette** files (PhotometricInterpretation 3) whose colour map is grey, which some
//!   high-speed cameras write: the strips are read and mapped through the map (a plain ramp
//!   gives the indices themselves; any other grey map gives its 16-bit values);
//! - **ImageJ stacks over 4 GB**, written as one directory followed by all frames back to back
//!   (the description's `images=N` says how many).
//!
//! Metadata written by the project's own writer (`splashlab.*` lines of the first page's
//! ImageDescription) restores frame rate, first frame number, bit depth and levels; ImageJ's
//! `finterval` gives the frame rate of other stacks; without either, a camera file named like
//! the stack beside it (`run1.cih`, see [`super::camera_files`]) gives it.

use super::camera_files::CameraFiles;
use super::tiff_write::StoredMetadata;
use super::{Frame, FrameSource, VideoInfo};
use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::tags::Tag;
use tiff::{ColorType, TiffError, TiffFormatError};

/// How the pixels of the pages are decoded.
#[derive(Debug, Clone, PartialEq)]
enum Layout {
    /// The `tiff` crate decodes each page.
    Pages { bits: u8 },
    /// Palette pages read by hand: uncompressed 8-bit (or 4-bit) indices through a grey map.
    Palette { bits: u8, map: Vec<u16> },
    /// One directory, then `frames` uncompressed frames back to back (ImageJ > 4 GB).
    ImageJRaw { first_at: u64, frame_bytes: u64, bits: u8, big_endian: bool },
}

/// A reader for a multi-page TIFF.
pub struct TiffReader {
    path: PathBuf,
    decoder: Decoder<BufReader<File>>,
    file_len: u64,
    info: VideoInfo,
    layout: Layout,
    times_s: Option<Vec<f64>>,
}

impl std::fmt::Debug for TiffReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TiffReader").field("path", &self.path).field("info", &self.info).finish()
    }
}

/// Turn a `tiff` crate error into bad input at `location`.
fn tiff_error(path: &Path, location: String, e: TiffError) -> Error {
    match e {
        TiffError::FormatError(
            TiffFormatError::TiffSignatureNotFound | TiffFormatError::TiffSignatureInvalid,
        ) => Error::input(path, "byte 0", "expected a TIFF signature (\"II*\\0\" or \"MM\\0*\")"),
        TiffError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            Error::input(path, location, "the file ends inside this page's data or directory (truncated?)")
        }
        TiffError::IoError(io) => Error::read(path, io),
        other => Error::input(path, location, other.to_string()),
    }
}

/// Walk every directory (IFD) and check that its entries, and the values they point to, lie
/// inside the file, before the `tiff` crate sees it: the crate reserves memory for a tag's
/// declared value count (up to 256 MB) before it checks that count against the file, so a
/// damaged count in a 2 kB file would make it allocate over 100 MB.
fn check_directories(path: &Path, file: &mut File, file_len: u64) -> Result<()> {
    let read = |file: &mut File, at: u64, buf: &mut [u8]| -> Result<()> {
        if at.checked_add(buf.len() as u64).is_none_or(|e| e > file_len) {
            return Err(Error::input(
                path,
                format!("byte {at}"),
                "the file ends inside a TIFF structure here",
            ));
        }
        file.seek(SeekFrom::Start(at)).map_err(|e| Error::read(path, e))?;
        file.read_exact(buf).map_err(|e| Error::read(path, e))
    };
    let mut head = [0u8; 16];
    read(file, 0, &mut head[..8.min(file_len as usize)])?;
    let big_endian = match &head[..2] {
        b"II" => false,
        b"MM" => true,
        _ => {
            return Err(Error::input(path, "byte 0", "expected a TIFF signature (\"II*\\0\" or \"MM\\0*\")"))
        }
    };
    let u16_at = |b: &[u8]| {
        if big_endian {
            u16::from_be_bytes([b[0], b[1]])
        } else {
            u16::from_le_bytes([b[0], b[1]])
        }
    };
    let u32_at = |b: &[u8]| {
        let a = [b[0], b[1], b[2], b[3]];
        if big_endian {
            u32::from_be_bytes(a)
        } else {
            u32::from_le_bytes(a)
        }
    };
    let u64_at = |b: &[u8]| {
        let a: [u8; 8] = b[..8].try_into().expect("8 bytes");
        if big_endian {
            u64::from_be_bytes(a)
        } else {
            u64::from_le_bytes(a)
        }
    };
    let bigtiff = match u16_at(&head[2..4]) {
        42 => false,
        43 => true,
        v => {
            return Err(Error::input(
                path,
                "byte 2",
                format!("TIFF version {v}; expected 42 (or 43 for BigTIFF)"),
            ))
        }
    };
    let (mut ifd, count_bytes, entry_bytes, offset_bytes) = if bigtiff {
        read(file, 0, &mut head)?;
        (u64_at(&head[8..16]), 8u64, 20u64, 8u64)
    } else {
        (u32_at(&head[4..8]) as u64, 2, 12, 4)
    };
    let mut seen = std::collections::HashSet::new();
    let mut page = 0usize;
    while ifd != 0 && seen.insert(ifd) {
        let mut nb = [0u8; 8];
        read(file, ifd, &mut nb[..count_bytes as usize]).map_err(|_| {
            Error::input(
                path,
                format!("frame {page}"),
                format!("directory at byte {ifd} lies past the end of the file ({file_len} bytes)"),
            )
        })?;
        let n = if bigtiff { u64_at(&nb) } else { u16_at(&nb) as u64 };
        let table_len = n
            .checked_mul(entry_bytes)
            .filter(|l| ifd + count_bytes + l + offset_bytes <= file_len)
            .ok_or_else(|| {
                Error::input(
                    path,
                    format!("byte {ifd}"),
                    format!("directory of frame {page} declares {n} entries, more than the file holds"),
                )
            })?;
        let mut table = vec![0u8; (table_len + offset_bytes) as usize];
        read(file, ifd + count_bytes, &mut table)?;
        for (k, e) in table[..table_len as usize].chunks_exact(entry_bytes as usize).enumerate() {
            let (tag, ty) = (u16_at(&e[0..2]), u16_at(&e[2..4]));
            let (count, value) =
                if bigtiff { (u64_at(&e[4..12]), &e[12..20]) } else { (u32_at(&e[4..8]) as u64, &e[8..12]) };
            let size = match ty {
                1 | 2 | 6 | 7 => 1u64,
                3 | 8 => 2,
                4 | 9 | 11 | 13 => 4,
                5 | 10 | 12 | 16 | 17 | 18 => 8,
                _ => continue, // unknown types are skipped by readers
            };
            let entry_at = ifd + count_bytes + k as u64 * entry_bytes;
            let bytes = count.checked_mul(size);
            if bytes.is_some_and(|b| b <= offset_bytes) {
                continue; // stored inline
            }
            let at = if bigtiff { u64_at(value) } else { u32_at(value) as u64 };
            if bytes.and_then(|b| b.checked_add(at)).is_none_or(|end| end > file_len) {
                return Err(Error::input(
                    path,
                    format!("byte {entry_at}"),
                    format!(
                        "tag {tag} of frame {page} holds {count} values at byte {at}, past the end of the file ({file_len} bytes)"
                    ),
                ));
            }
        }
        let next = &table[table_len as usize..];
        ifd = if bigtiff { u64_at(next) } else { u32_at(next) as u64 };
        page += 1;
    }
    Ok(())
}

/// Decoding limits scaled to the file: a frame may decode to at most 64 times the file's size
/// (compressed frames of a plain background compress that well), and never less than 16 MB nor
/// more than the crate's own 256 MB, so a damaged or hostile header cannot make the reader
/// allocate far beyond what the file could hold.
fn limits_for(file_len: u64) -> Limits {
    let frame = (file_len.saturating_mul(64)).clamp(16 << 20, 256 << 20) as usize;
    let mut l = Limits::default();
    l.decoding_buffer_size = frame;
    l.intermediate_buffer_size = frame / 2;
    l.ifd_value_size = (file_len as usize).clamp(4096, 1 << 20);
    l
}

/// Whether the current page is a palette page (which the crate refuses).
fn is_palette(decoder: &mut Decoder<BufReader<File>>) -> bool {
    matches!(decoder.find_tag_unsigned::<u16>(Tag::PhotometricInterpretation), Ok(Some(3)))
}

/// Bits per sample of a page the crate can decode as grey; an error for anything else.
fn grey_bits(path: &Path, page: usize, decoder: &mut Decoder<BufReader<File>>) -> Result<u8> {
    match decoder.colortype().map_err(|e| tiff_error(path, format!("frame {page}"), e))? {
        ColorType::Gray(b @ (8 | 16)) => Ok(b),
        other => Err(Error::input(
            path,
            format!("frame {page}"),
            format!("pixel type {other:?} is not supported; expected 8 or 16-bit grey"),
        )),
    }
}

/// The grey colour map of the current palette page, checked.
fn palette_map(path: &Path, page: usize, decoder: &mut Decoder<BufReader<File>>) -> Result<(u8, Vec<u16>)> {
    let at = format!("frame {page}");
    let bits: u8 = decoder
        .find_tag_unsigned(Tag::BitsPerSample)
        .map_err(|e| tiff_error(path, at.clone(), e))?
        .unwrap_or(1);
    if bits != 8 && bits != 4 {
        return Err(Error::input(path, at, format!("palette TIFF with {bits}-bit indices; expected 4 or 8")));
    }
    let compression: u16 = decoder
        .find_tag_unsigned(Tag::Compression)
        .map_err(|e| tiff_error(path, at.clone(), e))?
        .unwrap_or(1);
    if compression != 1 {
        return Err(Error::input(
            path,
            at,
            format!("compressed palette TIFF (Compression {compression}); expected uncompressed (1)"),
        ));
    }
    let map = decoder.get_tag_u16_vec(Tag::ColorMap).map_err(|e| tiff_error(path, at.clone(), e))?;
    let n = 1usize << bits;
    if map.len() != 3 * n {
        return Err(Error::input(
            path,
            at,
            format!("ColorMap has {} entries; expected {} for {bits}-bit indices", map.len(), 3 * n),
        ));
    }
    let (r, rest) = map.split_at(n);
    let (g, b) = rest.split_at(n);
    if let Some(i) = (0..n).find(|&i| r[i] != g[i] || r[i] != b[i]) {
        return Err(Error::input(
            path,
            at,
            format!(
                "colour palette (entry {i} is R={} G={} B={}); only grey palettes are supported",
                r[i], g[i], b[i]
            ),
        ));
    }
    Ok((bits, r.to_vec()))
}

/// Whether a grey map is the plain ramp i·65535/(n−1), so that the indices are the grey levels.
fn is_ramp(map: &[u16]) -> bool {
    let n = map.len() as u32;
    map.iter().enumerate().all(|(i, &v)| v as u32 == i as u32 * 65535 / (n - 1))
}

impl TiffReader {
    /// Open a TIFF stack and check every page: same size, grey, decodable.
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| Error::read(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::read(path, e))?.len();
        let mut file = file;
        check_directories(path, &mut file, file_len)?;
        file.seek(SeekFrom::Start(0)).map_err(|e| Error::read(path, e))?;
        let decoder =
            Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, "frame 0".into(), e))?;
        let mut decoder = decoder.with_limits(limits_for(file_len));
        let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, "frame 0".into(), e))?;
        let description = decoder.get_tag_ascii_string(Tag::ImageDescription).ok();
        let meta = match &description {
            Some(d) => StoredMetadata::from_description(d)
                .map_err(|m| Error::input(path, "frame 0: ImageDescription", m))?,
            None => StoredMetadata::default(),
        };

        let palette = is_palette(&mut decoder);
        let mut layout = if palette {
            let (bits, map) = palette_map(path, 0, &mut decoder)?;
            Layout::Palette { bits, map }
        } else {
            Layout::Pages { bits: grey_bits(path, 0, &mut decoder)? }
        };
        let first_bytes = Self::page_bytes(path, 0, &mut decoder, width, height, &layout, file_len)?;

        // Walk the directories (not the pixels): every page must match the first.
        let mut pages = 1usize;
        while decoder.more_images() {
            decoder.next_image().map_err(|e| tiff_error(path, format!("frame {pages}"), e))?;
            let dims = decoder.dimensions().map_err(|e| tiff_error(path, format!("frame {pages}"), e))?;
            if dims != (width, height) {
                return Err(Error::input(
                    path,
                    format!("frame {pages}"),
                    format!("is {}×{}; expected {width}×{height} like frame 0", dims.0, dims.1),
                ));
            }
            let same_kind = match &layout {
                Layout::Palette { bits, .. } => {
                    is_palette(&mut decoder) && palette_map(path, pages, &mut decoder)?.0 == *bits
                }
                Layout::Pages { bits } => {
                    !is_palette(&mut decoder) && grey_bits(path, pages, &mut decoder)? == *bits
                }
                Layout::ImageJRaw { .. } => unreachable!("set after the walk"),
            };
            if !same_kind {
                return Err(Error::input(path, format!("frame {pages}"), "pixel type differs from frame 0"));
            }
            Self::page_bytes(path, pages, &mut decoder, width, height, &layout, file_len)?;
            pages += 1;
        }

        // An ImageJ stack over 4 GB: one directory, the frames contiguous after the first.
        let imagej_images = description.as_deref().and_then(|d| {
            d.lines().find_map(|l| l.strip_prefix("images=")).and_then(|v| v.trim().parse::<u64>().ok())
        });
        if let (1, Some(n), Layout::Pages { bits }, Some((first_at, frame_bytes))) =
            (pages, imagej_images, &layout, first_bytes)
        {
            if n > 1 {
                let end = frame_bytes.checked_mul(n).and_then(|b| b.checked_add(first_at));
                if end.is_none_or(|e| e > file_len) {
                    return Err(Error::input(
                        path,
                        "frame 0: ImageDescription",
                        format!(
                            "images={n} frames of {frame_bytes} bytes from byte {first_at} run past the end of the file ({file_len} bytes)"
                        ),
                    ));
                }
                let big_endian = matches!(decoder.byte_order(), tiff::tags::ByteOrder::BigEndian);
                layout = Layout::ImageJRaw { first_at, frame_bytes, bits: *bits, big_endian };
                pages = n as usize;
            }
        }

        let native_bits = match &layout {
            Layout::Pages { bits } | Layout::ImageJRaw { bits, .. } => *bits as u32,
            Layout::Palette { bits, map } => {
                if is_ramp(map) {
                    *bits as u32
                } else {
                    16
                }
            }
        };
        let bit_depth = meta.bit_depth.filter(|b| (1..=native_bits).contains(b)).unwrap_or(native_bits);
        let mut info = VideoInfo::new(path, "tiff", width, height, bit_depth);
        info.frame_count = pages;
        info.fps = meta.fps.filter(|f| f.is_finite() && *f > 0.0);
        info.first_frame_number = meta.first_frame_number.unwrap_or(0);
        info.black_level = meta.black_level;
        info.white_level = meta.white_level;
        info.exposure_s = meta.exposure_s;
        info.sensor_pitch_um = meta.sensor_pitch_um;
        info.camera = meta.camera;
        info.trigger_time_unix_s = meta.trigger_time_unix_s;
        info.export_offset = meta.export_offset;
        let times_s = meta.frame_times_s.filter(|t| t.len() == pages);
        if info.fps.is_some() {
            let own =
                description.as_deref().is_some_and(|d| d.lines().any(|l| l.starts_with("splashlab.fps=")));
            let field = if own { "splashlab.fps" } else { "ImageJ finterval" };
            info.set_source("fps", format!("TIFF ImageDescription, {field}"));
        } else {
            CameraFiles::beside(path)?.fill(&mut info);
        }
        Ok(TiffReader { path: path.to_path_buf(), decoder, file_len, info, layout, times_s })
    }

    /// For uncompressed pages, check that the strips lie inside the file and hold the whole
    /// image; returns (first strip offset, image bytes) when the strips are contiguous.
    fn page_bytes(
        path: &Path,
        page: usize,
        decoder: &mut Decoder<BufReader<File>>,
        width: u32,
        height: u32,
        layout: &Layout,
        file_len: u64,
    ) -> Result<Option<(u64, u64)>> {
        let at = format!("frame {page}");
        let compression: u16 = decoder
            .find_tag_unsigned(Tag::Compression)
            .map_err(|e| tiff_error(path, at.clone(), e))?
            .unwrap_or(1);
        if compression != 1 {
            return Ok(None); // compressed pages are bounded by the crate's decoding limits
        }
        let bits = match layout {
            Layout::Pages { bits } | Layout::Palette { bits, .. } | Layout::ImageJRaw { bits, .. } => {
                *bits as u64
            }
        };
        let need = (width as u64 * bits).div_ceil(8) * height as u64;
        let offsets: Vec<u64> = decoder
            .find_tag_unsigned_vec(Tag::StripOffsets)
            .map_err(|e| tiff_error(path, at.clone(), e))?
            .unwrap_or_default();
        let counts: Vec<u64> = decoder
            .find_tag_unsigned_vec(Tag::StripByteCounts)
            .map_err(|e| tiff_error(path, at.clone(), e))?
            .unwrap_or_default();
        if offsets.is_empty() {
            // Tiled pages: the crate decodes and bounds them.
            return Ok(None);
        }
        if counts.len() != offsets.len() {
            return Err(Error::input(
                path,
                at,
                format!("{} strip offsets but {} strip byte counts", offsets.len(), counts.len()),
            ));
        }
        let mut total = 0u64;
        for (&o, &c) in offsets.iter().zip(&counts) {
            if o.checked_add(c).is_none_or(|e| e > file_len) {
                return Err(Error::input(
                    path,
                    at,
                    format!(
                        "strip at byte {o} of {c} bytes runs past the end of the file ({file_len} bytes)"
                    ),
                ));
            }
            total += c;
        }
        if total < need {
            return Err(Error::input(
                path,
                at,
                format!("strips hold {total} bytes; a {width}×{height} {bits}-bit image needs {need}"),
            ));
        }
        let contiguous = offsets.windows(2).zip(&counts).all(|(w, &c)| w[0] + c == w[1]);
        Ok(contiguous.then_some((offsets[0], need)))
    }

    /// Read page `index` through the palette: strips by hand, indices through the grey map.
    fn read_palette(&mut self, index: usize, bits: u8, map: &[u16], ramp: bool) -> Result<Vec<u16>> {
        let at = format!("frame {index}");
        let path = self.path.clone();
        let offsets: Vec<u64> =
            self.decoder.get_tag_u64_vec(Tag::StripOffsets).map_err(|e| tiff_error(&path, at.clone(), e))?;
        let counts: Vec<u64> = self
            .decoder
            .get_tag_u64_vec(Tag::StripByteCounts)
            .map_err(|e| tiff_error(&path, at.clone(), e))?;
        let (w, h) = (self.info.width as usize, self.info.height as usize);
        let row_bytes = (w * bits as usize).div_ceil(8);
        let mut raw = Vec::with_capacity(row_bytes * h);
        for (&o, &c) in offsets.iter().zip(&counts) {
            let want = (row_bytes * h - raw.len()).min(c as usize);
            if o.checked_add(want as u64).is_none_or(|e| e > self.file_len) {
                return Err(Error::input(
                    &path,
                    at,
                    format!("strip at byte {o} runs past the end of the file"),
                ));
            }
            let r = self.decoder.inner();
            r.seek(SeekFrom::Start(o)).map_err(|e| Error::read(&path, e))?;
            let start = raw.len();
            raw.resize(start + want, 0);
            r.read_exact(&mut raw[start..]).map_err(|e| Error::read(&path, e))?;
            if raw.len() == row_bytes * h {
                break;
            }
        }
        if raw.len() < row_bytes * h {
            return Err(Error::input(&path, at, "the strips hold fewer bytes than the image needs"));
        }
        let mut out = Vec::with_capacity(w * h);
        for row in raw.chunks_exact(row_bytes) {
            for x in 0..w {
                let idx = if bits == 8 {
                    row[x] as usize
                } else {
                    ((row[x / 2] >> (4 * (1 - x % 2))) & 0x0F) as usize
                };
                out.push(if ramp { idx as u16 } else { map[idx] });
            }
        }
        Ok(out)
    }
}

/// The first page of a TIFF as a frame (for image folders), with its bit depth.
pub fn read_first_page(path: &Path) -> Result<(Frame, u32)> {
    let mut r = TiffReader::open(path)?;
    let depth = r.info.bit_depth;
    Ok((r.read_frame(0)?, depth))
}

impl FrameSource for TiffReader {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn own_frame_times_s(&self) -> Option<&[f64]> {
        self.times_s.as_deref()
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        let at = format!("frame {index}");
        if index >= self.info.frame_count {
            return Err(Error::input(
                &self.path,
                at,
                format!("the stack holds {} frames", self.info.frame_count),
            ));
        }
        let (w, h) = (self.info.width, self.info.height);
        let path = self.path.clone();
        let px: Vec<u16> = match self.layout.clone() {
            Layout::ImageJRaw { first_at, frame_bytes, bits, big_endian } => {
                let r = self.decoder.inner();
                r.seek(SeekFrom::Start(first_at + index as u64 * frame_bytes))
                    .map_err(|e| Error::read(&path, e))?;
                let mut raw = vec![0u8; frame_bytes as usize];
                r.read_exact(&mut raw).map_err(|e| Error::read(&path, e))?;
                if bits == 8 {
                    raw.into_iter().map(u16::from).collect()
                } else if big_endian {
                    raw.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]])).collect()
                } else {
                    raw.chunks_exact(2).map(|c| u16::from_le_bytes([c[0], c[1]])).collect()
                }
            }
            Layout::Palette { bits, map } => {
                self.decoder.seek_to_image(index).map_err(|e| tiff_error(&path, at.clone(), e))?;
                let (_, map_now) = palette_map(&path, index, &mut self.decoder)?;
                let ramp = is_ramp(&map) && self.info.bit_depth <= bits as u32;
                self.read_palette(index, bits, &map_now, ramp)?
            }
            Layout::Pages { .. } => {
                self.decoder.seek_to_image(index).map_err(|e| tiff_error(&path, at.clone(), e))?;
                match self.decoder.read_image().map_err(|e| tiff_error(&path, at.clone(), e))? {
                    DecodingResult::U8(v) => v.into_iter().map(u16::from).collect(),
                    DecodingResult::U16(v) => v,
                    _ => return Err(Error::input(&path, at, "expected 8 or 16-bit grey samples")),
                }
            }
        };
        let mut px = px;
        super::clamp_to(&mut px, self.info.max_value());
        if px.len() != w as usize * h as usize {
            return Err(Error::input(
                &path,
                at,
                format!("decoded {} samples; expected {}×{} = {}", px.len(), w, h, w as u64 * h as u64),
            ));
        }
        Ok(Frame::from_raw(w, h, px).expect("length checked"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tiff::TiffUnsupportedError;

    #[test]
    fn ramp_detection() {
        let ramp: Vec<u16> = (0..256u32).map(|i| (i * 257) as u16).collect();
        assert!(is_ramp(&ramp));
        let mut not = ramp.clone();
        not[3] += 1;
        assert!(!is_ramp(&not));
        let ramp4: Vec<u16> = (0..16u32).map(|i| (i * 4369) as u16).collect();
        assert!(is_ramp(&ramp4));
    }

    #[test]
    fn unsupported_error_kinds_stay_input_errors() {
        let e = tiff_error(
            Path::new("x.tif"),
            "frame 2".into(),
            TiffError::UnsupportedError(TiffUnsupportedError::UnknownInterpretation),
        );
        assert!(e.is_bad_input());
        assert!(e.to_string().contains("frame 2"));
    }
}
