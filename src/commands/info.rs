//! `splashlab info VIDEO [--json]`: what a recording says about itself, like ffprobe.

use crate::cli::InfoArgs;
use splashlab::readable::to_step;
use splashlab::video;

pub fn run(a: InfoArgs) -> anyhow::Result<()> {
    let src = video::open(&a.video)?;
    let i = src.info().clone();
    let n = src.len();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&video::info_json(src.as_ref()))?);
        return Ok(());
    }
    let (t_first, t_last) = video::describe::time_span_s(src.as_ref()).unzip();
    let duration_s = i.fps.filter(|f| *f > 0.0).map(|f| n as f64 / f);
    let source = |field: &str| video::describe::source_of(src.as_ref(), field);
    let row = |k: &str, v: String| println!("  {k:<14} {v}");
    let from = |field: &str| format!("(from {})", source(field));
    println!("{}", i.path.display());
    row("format", i.format.clone());
    row("size", format!("{} × {} px", i.width, i.height));
    row(
        "frames",
        format!("{n} (numbers {} to {})", i.first_frame_number, i.first_frame_number + n as i64 - 1),
    );
    row("bit depth", format!("{} bits {}", i.bit_depth, from("bit_depth")));
    match i.fps {
        Some(f) => row("frame rate", format!("{f} frames/s {}", from("fps"))),
        None => row("frame rate", format!("{}: give --fps to analyse", source("fps"))),
    }
    match (t_first, t_last) {
        (Some(a), Some(b)) => {
            // To a tenth of a frame: the times' own precision is finer than anyone reads them.
            let step = i.fps.map_or((b - a) / n.max(2) as f64, |f| 1.0 / f);
            let (a, b) = (to_step(a, step), to_step(b, step));
            row("time span", format!("{a} to {b} s after the trigger {}", from("frame_times")))
        }
        _ => row("time span", "unknown: the file records neither a frame rate nor frame times".into()),
    }
    if let Some(d) = duration_s {
        let step = i.fps.map_or(d / n.max(1) as f64, |f| 1.0 / f);
        row(
            "duration",
            format!("{} s ({n} frames at {} frames/s)", to_step(d, step), i.fps.unwrap_or_default()),
        );
    }
    if let Some(d) = i.playback_delay_s {
        row(
            "playback",
            format!("{:.1} ms per frame: how fast the file plays, not the camera's rate", d * 1e3),
        );
    }
    if let Some(e) = i.exposure_s {
        row("exposure", format!("{:.3} µs {}", e * 1e6, from("exposure_s")));
    }
    if i.black_level.is_some() || i.white_level.is_some() {
        let show = |v: Option<u32>| v.map(|v| v.to_string()).unwrap_or_else(|| "-".into());
        row(
            "black / white",
            format!("{} / {} {}", show(i.black_level), show(i.white_level), from("black_level")),
        );
    }
    if let Some(p) = i.sensor_pitch_um {
        row(
            "sensor pitch",
            format!("{p:.2} µm, the sensor's, not the object scale {}", from("sensor_pitch_um")),
        );
    }
    if let Some(c) = &i.camera {
        row("camera", format!("{c} {}", from("camera")));
    }
    if let Some(t) = i.trigger_time_unix_s {
        row("trigger", utc(t));
    }
    Ok(())
}

/// A Unix time as `YYYY-MM-DD hh:mm:ss.ffffff UTC` (civil-from-days, Howard Hinnant's algorithm,
/// so no date crate is needed for one line of output).
fn utc(t: f64) -> String {
    let secs = t.floor() as i64;
    let micros = ((t - t.floor()) * 1e6).round() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02}.{micros:06} UTC", rem / 3600, rem % 3600 / 60, rem % 60)
}

#[cfg(test)]
mod tests {
    #[test]
    fn utc_formats_known_instants() {
        assert_eq!(super::utc(0.0), "1970-01-01 00:00:00.000000 UTC");
        assert_eq!(super::utc(946_684_800.5), "2000-01-01 00:00:00.500000 UTC");
        assert_eq!(super::utc(1_566_658_412.0), "2019-08-24 14:53:32.000000 UTC");
    }
}
