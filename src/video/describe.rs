//! What a recording says about itself, as `splashlab info --json` prints it and the Python
//! package's `video.info` returns it; and the frame-range syntax both take.

use super::{FrameSource, SOURCED_FIELDS};
use crate::error::{Error, Result};

/// The first and last frame times (s after the trigger), where the file knows them: from its
/// own frame times or its rate. Without either, `frame_time_s` gives frame numbers, which are no
/// seconds.
pub fn time_span_s(src: &dyn FrameSource) -> Option<(f64, f64)> {
    let n = src.len();
    (n > 0 && (src.has_frame_times() || src.info().fps.is_some()))
        .then(|| (src.frame_time_s(0), src.frame_time_s(n - 1)))
}

/// Where a field of the info came from (the file's header block, a camera file beside it, ...).
pub fn source_of(src: &dyn FrameSource, field: &str) -> String {
    let i = src.info();
    if field == "frame_times" && src.has_frame_times() {
        i.sources.get(field).cloned().unwrap_or_else(|| "the file's own frame times".into())
    } else {
        i.source_of(field)
    }
}

/// The reader's metadata, the first and last frame times, the duration, where each value came
/// from (`sources`), and the format's raw header (`header`), as one JSON object.
pub fn info_json(src: &dyn FrameSource) -> serde_json::Value {
    let i = src.info();
    let n = src.len();
    let span = time_span_s(src);
    let mut v = serde_json::to_value(i).unwrap_or_default();
    if let Some(o) = v.as_object_mut() {
        o.insert("first_frame_time_s".into(), span.map(|s| s.0).into());
        o.insert("last_frame_time_s".into(), span.map(|s| s.1).into());
        o.insert("duration_s".into(), i.fps.filter(|f| *f > 0.0).map(|f| n as f64 / f).into());
        o.insert("last_frame_number".into(), (i.first_frame_number + n as i64 - 1).into());
        let sources: serde_json::Map<String, serde_json::Value> =
            SOURCED_FIELDS.iter().map(|f| (f.to_string(), source_of(src, f).into())).collect();
        o.insert("sources".into(), sources.into());
        if let Some(d) = src.details() {
            o.insert("header".into(), d);
        }
    }
    v
}

/// `A..B` (B excluded), `A..=B`, `A..`, `..B` over 0-based frame indices, checked against `n`;
/// `field` names the value in errors (a flag, a manifest column, an argument).
pub fn parse_frame_range(text: &str, n: usize, field: &str) -> Result<std::ops::Range<usize>> {
    let bad = |m: String| Error::usage(field, m);
    let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
        (a, b, true)
    } else if let Some((a, b)) = text.split_once("..") {
        (a, b, false)
    } else {
        return Err(bad(format!("`{text}`: expected A..B, A..=B, A.. or ..B (0-based frame indices)")));
    };
    let num = |s: &str, default: usize| -> Result<usize> {
        if s.trim().is_empty() {
            Ok(default)
        } else {
            s.trim().parse().map_err(|_| bad(format!("`{s}` is not a frame index (0, 1, 2, …)")))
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
    use super::parse_frame_range;

    #[test]
    fn frame_ranges() {
        assert_eq!(parse_frame_range("2..5", 10, "--frames").unwrap(), 2..5);
        assert_eq!(parse_frame_range("2..=5", 10, "--frames").unwrap(), 2..6);
        assert_eq!(parse_frame_range("..3", 10, "--frames").unwrap(), 0..3);
        assert_eq!(parse_frame_range("7..", 10, "--frames").unwrap(), 7..10);
        for bad in ["5..2", "0..11", "x..2", "3"] {
            assert!(parse_frame_range(bad, 10, "--frames").is_err(), "{bad}");
        }
    }
}
