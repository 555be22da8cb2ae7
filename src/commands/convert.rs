//! `splashlab convert VIDEO OUT [--frames A..B] [--normalize] [--format F]`.

use crate::cli::{ConvertArgs, ConvertFormat};
use splashlab::video::{self, VideoFormat, VideoWriter};
use splashlab::Error;
use std::ops::Range;

pub fn run(a: ConvertArgs, quiet: bool) -> anyhow::Result<()> {
    let mut src = video::open(&a.video)?;
    let n = src.len();
    let range = match &a.frames {
        Some(text) => parse_range(text, n)?,
        None => 0..n,
    };
    if let (Ok(x), Ok(y)) = (std::fs::canonicalize(&a.video), std::fs::canonicalize(&a.out)) {
        if x == y {
            return Err(Error::usage("OUT", "is the input itself; choose another name").into());
        }
        // A folder output is replaced whole, which would delete an input inside it.
        if x.starts_with(&y) {
            return Err(Error::usage(
                "OUT",
                "holds the input, which replacing it would delete; choose another name",
            )
            .into());
        }
    }
    let format = match a.format {
        Some(ConvertFormat::Tiff) => VideoFormat::Tiff,
        Some(ConvertFormat::Png) => VideoFormat::PngFolder,
        Some(ConvertFormat::Cine) => VideoFormat::Cine16,
        Some(ConvertFormat::CinePacked10) => VideoFormat::CinePacked10,
        None => VideoFormat::from_path(&a.out),
    };
    let mut info = src.info().clone();
    info.path = a.out.clone();
    info.frame_count = range.len();
    info.first_frame_number += range.start as i64;
    if a.normalize {
        info.bit_depth = 16;
        info.black_level = Some(0);
        info.white_level = Some(65535);
        info.export_offset = None;
    }
    if info.bit_depth > format.max_bit_depth() {
        return Err(Error::usage(
            "--format",
            format!(
                "{format:?} holds at most {} bits; these frames have {}",
                format.max_bit_depth(),
                info.bit_depth
            ),
        )
        .into());
    }
    let source_info = src.info().clone();
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(range.len() as u64).with_style(
            indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames ({eta})")
                .expect("valid template"),
        )
    };
    bar.set_message("converting");
    let mut w = VideoWriter::create(&a.out, format, &info)?;
    for k in range.clone() {
        let frame = src.read_frame(k)?;
        let frame = if a.normalize { video::normalize_frame(&frame, &source_info) } else { frame };
        w.write_frame_at(&frame, src.frame_time_s(k))?;
        bar.inc(1);
    }
    let out = w.finish()?;
    bar.finish_and_clear();
    if !quiet {
        eprintln!("wrote {} frames ({}..{}) to {}", range.len(), range.start, range.end, out.display());
    }
    Ok(())
}

/// `A..B` (B excluded), `A..=B`, `A..`, `..B` over 0-based frame indices, checked against `n`.
fn parse_range(text: &str, n: usize) -> Result<Range<usize>, Error> {
    let bad = |m: String| Error::usage("--frames", m);
    let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
        (a, b, true)
    } else if let Some((a, b)) = text.split_once("..") {
        (a, b, false)
    } else {
        return Err(bad(format!("{text:?}: expected A..B, A..=B, A.. or ..B (0-based frame indices)")));
    };
    let num = |s: &str, default: usize| -> Result<usize, Error> {
        if s.trim().is_empty() {
            Ok(default)
        } else {
            s.trim().parse().map_err(|_| bad(format!("{s:?} is not a frame index (0, 1, 2, …)")))
        }
    };
    let start = num(a, 0)?;
    let end = if inclusive { num(b, usize::MAX)?.saturating_add(1) } else { num(b, n)? };
    if start >= end || end > n {
        return Err(bad(format!(
            "{text}: the video has frames 0..{n}; expected a non-empty range inside it"
        )));
    }
    Ok(start..end)
}

#[cfg(test)]
mod tests {
    use super::parse_range;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("2..5", 10).unwrap(), 2..5);
        assert_eq!(parse_range("2..=5", 10).unwrap(), 2..6);
        assert_eq!(parse_range("..3", 10).unwrap(), 0..3);
        assert_eq!(parse_range("7..", 10).unwrap(), 7..10);
        assert!(parse_range("5..2", 10).is_err());
        assert!(parse_range("0..11", 10).is_err());
        assert!(parse_range("x..2", 10).is_err());
        assert!(parse_range("3", 10).is_err());
    }
}
