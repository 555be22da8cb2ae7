//! What a person reads: every command run as README shows it, its stdout and stderr scanned for
//! Rust's own formatting (`Some(true)`, `None`, `expected f64`, enum names, byte lists) and for
//! float noise (`117.75999999999999`), which a physicist should never have to decode.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run `splashlab ARGS` in `dir`; its stdout and stderr together, and whether it succeeded.
fn run(dir: &Path, args: &[&str]) -> (String, bool) {
    let o = Command::cargo_bin("splashlab").unwrap().current_dir(dir).args(args).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    (text, o.status.success())
}

/// What Rust's `Debug` and unrounded floats look like in text meant for a person.
fn problems(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for bad in
        ["Some(", "None", "Ok(", "Err(", "f64", "u64", "usize", "Solver converged", "Sphere", "Cylinder {"]
    {
        if text.contains(bad) {
            found.push(format!("`{bad}`"));
        }
    }
    // A byte list as Debug prints it: [68, 65, 6c, 6c].
    let bytes = text.split('[').skip(1).any(|s| {
        let inner = s.split(']').next().unwrap_or("");
        let parts: Vec<&str> = inner.split(", ").collect();
        parts.len() >= 3 && parts.iter().all(|p| p.len() == 2 && p.chars().all(|c| c.is_ascii_hexdigit()))
    });
    if bytes {
        found.push("a Debug byte list".into());
    }
    // Float noise: a run of 9 or more decimals (…999999, …000001) that no quantity is known to.
    for word in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        if let Some((_, decimals)) = word.split_once('.') {
            if decimals.len() >= 9 && (decimals.contains("0000000") || decimals.contains("9999999")) {
                found.push(format!("float noise `{word}`"));
            }
        }
    }
    found
}

fn check(what: &str, text: &str, failures: &mut Vec<String>) {
    let p = problems(text);
    if !p.is_empty() {
        failures.push(format!("{what}: {}\n--- output ---\n{text}", p.join(", ")));
    }
}

#[test]
fn the_scanner_catches_what_it_looks_for() {
    assert!(!problems("bounced Some(true)").is_empty());
    assert!(!problems("found [68, 65, 6c, 6c]").is_empty());
    assert!(!problems("St/U = 117.75999999999999 s/m").is_empty());
    assert!(!problems("alpha 0.010000000009313226").is_empty());
    assert!(problems("bounced yes, U = 0.9988 m/s, frames [0, 12)").is_empty());
}

#[test]
fn no_command_prints_rust_formatting_or_float_noise() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenes = root().join("data/scenes");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let mut failures = Vec::new();
    let mut step = |what: &str, args: &[&str], must_succeed: bool| {
        let (text, ok) = run(d, args);
        assert!(ok || !must_succeed, "{what} failed:\n{text}");
        check(what, &text, &mut failures);
    };

    step("numbers", &["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "1"], true);
    step(
        "numbers at 1000 m/s",
        &["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "1000"],
        true,
    );
    let synth = s(&d.join("film"));
    step(
        "synth",
        &[
            "synth",
            &s(&scenes.join("synth-bounce-side.toml")),
            "--out",
            &synth,
            "--format",
            "cine",
            "--set",
            "drop.frames_after_impact=30",
        ],
        true,
    );
    let video = s(&d.join("film/video.cine"));
    step("info", &["info", &video], true);
    step("convert", &["convert", &video, &s(&d.join("film.tif"))], true);
    step(
        "analyze",
        &["analyze", &video, "--view", "side", "--scale-um-per-px", "20", "--out", &s(&d.join("a"))],
        true,
    );
    let with_materials =
        format!("analyze {video} --view side --scale-um-per-px 20 --particle P3 --liquid silicone-oil-1055");
    let mut args: Vec<&str> = with_materials.split_whitespace().collect();
    let out_a2 = s(&d.join("a2"));
    args.extend(["--out", &out_a2]);
    step("analyze with materials", &args, true);
    // Bad input: the messages too.
    std::fs::write(d.join("hello.cine"), b"hello, this is not a cine file at all").unwrap();
    step("info on a bad file", &["info", "hello.cine"], false);
    step(
        "check a bad type",
        &["check", &s(&scenes.join("dry-3d.toml")), "--set", "drop.diameter_m=\"big\""],
        false,
    );
    for scene in ["dry-3d", "wet-3d", "bounce-2d", "restitution", "onset-water-3d", "onset-p2-water"] {
        step(&format!("check {scene}"), &["check", &s(&scenes.join(format!("{scene}.toml")))], true);
    }
    let sim = s(&d.join("sim"));
    step(
        "simulate",
        &["simulate", &s(&scenes.join("bounce-2d.toml")), "--out", &sim, "--set", "run.duration_t0=3"],
        true,
    );
    let sweep = s(&d.join("sweep"));
    let sweep_file = s(&root().join("data/sweeps/synthetic-speeds.toml"));
    step("sweep plan", &["sweep", "plan", &sweep_file, "--out", &sweep], true);
    step("sweep run", &["sweep", "run", &sweep], true);
    step("sweep collect", &["sweep", "collect", &sweep], true);
    step(
        "calibrate",
        &[
            "calibrate",
            &s(&root().join("data/calibration/synthetic-alpha.toml")),
            "--out",
            &s(&d.join("cal")),
        ],
        false,
    );
    assert!(
        failures.is_empty(),
        "{} command(s) print what a person should not read:\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}
