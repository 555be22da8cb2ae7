//! One module per subcommand: resolve the parsed flags into settings, call the library, print.

use crate::cli::{Cli, Command};

// ---- physics
mod numbers;
// ---- video input
mod convert;
mod info;
// ---- analysis
mod analyze;
mod batch;
mod synth;
// ---- simulation
mod check;
mod simulate;
// ---- fitting
mod onset;
// ---- sweeps and calibration
mod calibrate;
mod sweep;
// ---- reports
mod compare;
// ---- studies and demo
mod demo;
mod tradeoff;

/// Run the parsed command.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    let quiet = cli.quiet;
    match cli.command {
        // ---- physics
        Command::Numbers(a) => numbers::run(a),
        // ---- video input
        Command::Info(a) => info::run(a),
        Command::Convert(a) => convert::run(a, quiet),
        // ---- analysis
        Command::Analyze(a) => analyze::run(a, quiet),
        Command::Batch(a) => batch::run(a, quiet),
        Command::Synth(a) => synth::run(a, quiet),
        // ---- simulation
        Command::Check(a) => check::run(a),
        Command::Simulate(a) => simulate::run(a, quiet),
        // ---- fitting
        Command::Onset(a) => onset::run(a, quiet),
        // ---- sweeps and calibration
        Command::Sweep(c) => sweep::run(c, quiet),
        Command::Calibrate(a) => calibrate::run(a, quiet),
        // ---- reports
        Command::Compare(a) => compare::run(a, quiet),
        // ---- studies and demo
        Command::Tradeoff(a) => tradeoff::run(a, quiet),
        Command::Demo(a) => demo::run(a, quiet),
    }
}

/// `A..B` (B excluded), `A..=B`, `A..`, `..B` over 0-based frame indices, checked against `n`.
pub fn parse_frame_range(
    text: &str,
    n: usize,
    option: &str,
) -> Result<std::ops::Range<usize>, splashlab::Error> {
    use splashlab::Error;
    let bad = |m: String| Error::usage(option, m);
    let (a, b, inclusive) = if let Some((a, b)) = text.split_once("..=") {
        (a, b, true)
    } else if let Some((a, b)) = text.split_once("..") {
        (a, b, false)
    } else {
        return Err(bad(format!("`{text}`: expected A..B, A..=B, A.. or ..B (0-based frame indices)")));
    };
    let num = |s: &str, default: usize| -> Result<usize, Error> {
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

/// A yes/no answer as a word for people.
pub fn yes_no(v: bool) -> &'static str {
    if v {
        "yes"
    } else {
        "no"
    }
}
