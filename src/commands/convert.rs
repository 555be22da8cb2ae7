//! `splashlab convert VIDEO OUT [--frames A..B] [--normalize] [--format F]`.

use crate::cli::{ConvertArgs, ConvertFormat};
use splashlab::video::{self, VideoFormat, VideoWriter};
use splashlab::Error;

pub fn run(a: ConvertArgs, quiet: bool) -> anyhow::Result<()> {
    let mut src = video::open(&a.video)?;
    let n = src.len();
    let range = match &a.frames {
        Some(text) => super::parse_frame_range(text, n, "--frames")?,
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
        None => VideoFormat::from_path(&a.out)?,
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
                "{} holds at most {} bits; these frames have {}",
                format.name(),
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
        if src.has_frame_times() || source_info.fps.is_some() {
            w.write_frame_at(&frame, src.frame_time_s(k))?;
        } else {
            w.write_frame(&frame)?; // no rate, no times: frame numbers only
        }
        bar.inc(1);
    }
    let out = w.finish()?;
    bar.finish_and_clear();
    if !quiet {
        eprintln!("wrote {} frames ({}..{}) to {}", range.len(), range.start, range.end, out.display());
    }
    Ok(())
}
