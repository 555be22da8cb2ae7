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
mod scene_kind;
mod tradeoff;

/// The library's setting names (in `Error::Usage`) and the flags that give them on the command line.
const FLAGS: &[(&str, &str)] = &[
    ("out", "--out"),
    ("set", "--set"),
    ("shard", "--shard"),
    ("roi", "--roi"),
    ("plate_row", "--plate-row"),
    ("background_frames", "--background-frames"),
    ("scale_um_per_px", "--scale-um-per-px"),
    ("threshold", "--threshold"),
    ("show", "--show"),
    ("x", "--x"),
];

/// How the library names a setting in a message (the name Python and the batch manifest use,
/// in parentheses), and how the command line says it.
const SETTINGS_IN_TEXT: &[(&str, &str)] = &[
    ("(scale_um_per_px)", "(--scale-um-per-px)"),
    ("(fps)", "(--fps)"),
    ("(roi)", "(--roi)"),
    ("(plate_row)", "(--plate-row)"),
    ("(background)", "(--background)"),
    ("(background_frames)", "(--background-frames)"),
    ("(out)", "(--out)"),
    ("(format)", "(--format)"),
    ("(allow_huge)", "(or give --allow-huge)"),
    ("(given as an override)", "(given with --set)"),
    ("with the overrides ", "with --set "),
    ("the override ", "--set "),
];

/// A library message (an error, a warning) with the settings it names given as this command's
/// flags: `the scale (scale_um_per_px)` becomes `the scale (--scale-um-per-px)`.
pub fn naming_flags_in(text: &str) -> String {
    SETTINGS_IN_TEXT.iter().fold(text.to_string(), |t, (setting, flag)| t.replace(setting, flag))
}

/// Run the parsed command; a bad setting is named by its flag.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    run_command(cli).map_err(|mut e| {
        if let Some(inner) = e.downcast_mut::<splashlab::Error>() {
            let taken = std::mem::replace(inner, splashlab::Error::Failed(String::new()));
            *inner = match taken.naming_flags(FLAGS) {
                splashlab::Error::Usage { option, message } => {
                    splashlab::Error::Usage { option, message: naming_flags_in(&message) }
                }
                splashlab::Error::Input { file, location, message } => {
                    splashlab::Error::Input { file, location, message: naming_flags_in(&message) }
                }
                other => other,
            };
        }
        e
    })
}

fn run_command(cli: Cli) -> anyhow::Result<()> {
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

pub use splashlab::video::parse_frame_range;
/// A yes/no answer as a word for people.
pub fn yes_no(v: bool) -> &'static str {
    if v {
        "yes"
    } else {
        "no"
    }
}
