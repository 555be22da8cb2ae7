//! Killing a real process at the moment its result is swapped into `--out`: the folder then
//! holds the complete earlier result or the complete new one, never files of both, and the next
//! run leaves nothing of the killed one behind. The process is held at the swap by the test hook
//! `SPLASHLAB_TEST_PAUSE` (`fsutil`) and killed with SIGKILL there; `SPLASHLAB_TEST_SWAP=renames`
//! takes the two-rename path that filesystems without an atomic exchange use.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_splashlab"))
}

/// Run `cmd` to completion, asserting success.
fn run_ok(cmd: &mut Command) {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{cmd:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Start `cmd` with the pause hook at `point`, wait until it says it paused there, kill it with
/// SIGKILL and wait for it.
fn kill_at(cmd: &mut Command, point: &str, by_renames: bool) {
    cmd.env("SPLASHLAB_TEST_PAUSE", point).stdout(Stdio::null()).stderr(Stdio::piped());
    if by_renames {
        cmd.env("SPLASHLAB_TEST_SWAP", "renames");
    }
    let mut child = cmd.spawn().unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut said = String::new();
    for line in BufReader::new(stderr).lines() {
        let line = line.unwrap();
        if line.contains(&format!("splashlab-test: paused at {point}")) {
            child.kill().unwrap();
            let status = child.wait().unwrap();
            assert!(!status.success(), "killed: {status:?}");
            return;
        }
        said.push_str(&line);
        said.push('\n');
    }
    panic!("{cmd:?} ended ({:?}) without pausing at {point}: {said}", child.wait());
}

/// A folder's files: relative path → bytes.
type Files = BTreeMap<String, Vec<u8>>;

/// Every file under `dir`; empty when `dir` is missing.
fn files(dir: &Path) -> Files {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    if dir.exists() {
        walk(dir, dir, &mut out);
    }
    out
}

/// The names beside `out` in its folder (what a killed run may have left), sorted.
fn siblings(out: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{}.", out.file_name().unwrap().to_string_lossy())))
        .collect();
    names.sort();
    names
}

fn names(files: &Files) -> Vec<&str> {
    files.keys().map(|k| k.as_str()).collect()
}

/// The sequence every command's test goes through. `old` and `new` make the two results into
/// the folder given; `is_new` tells whether a folder's files are the new result (compared with
/// a reference run of `new` elsewhere).
fn kill_at_every_point(
    tmp: &Path,
    old: &dyn Fn(&Path) -> Command,
    new: &dyn Fn(&Path) -> Command,
    same_result: &dyn Fn(&Files, &Files) -> bool,
) {
    let out = tmp.join("out");
    run_ok(&mut old(&out));
    let old_files = files(&out);
    assert!(!old_files.is_empty());
    let reference = tmp.join("reference");
    run_ok(&mut new(&reference));
    let new_files = files(&reference);
    assert_ne!(names(&old_files), names(&new_files), "the two results must differ in their files");

    // Killed before the swap: the old result, whole.
    kill_at(&mut new(&out), "before-swap", false);
    assert_eq!(files(&out), old_files, "killed before the swap");

    // Killed between the two renames of the fallback: `out` is missing for that moment, and the
    // next run puts the old result back before anything else.
    kill_at(&mut new(&out), "mid-swap", true);
    assert!(!out.exists(), "between the renames");
    kill_at(&mut new(&out), "before-swap", false);
    assert_eq!(files(&out), old_files, "restored by the next run");

    // Killed after the swap (the old result not yet deleted): the new result, whole.
    kill_at(&mut new(&out), "after-swap", false);
    let after = files(&out);
    assert!(same_result(&after, &new_files), "killed after the swap: {:?}", names(&after));

    // Back to the old result and a kill after the fallback's swap, then a clean run: the new
    // result and nothing of the killed runs beside it.
    run_ok(&mut old(&out));
    kill_at(&mut new(&out), "after-swap", true);
    assert!(same_result(&files(&out), &new_files), "killed after the renames");
    assert!(!siblings(&out).is_empty(), "the killed run's old copy is still there");
    run_ok(&mut new(&out));
    assert!(same_result(&files(&out), &new_files), "a clean run");
    assert_eq!(siblings(&out), Vec::<String>::new(), "leftovers removed");
}

#[test]
fn simulate_killed_at_the_swap_leaves_a_whole_result() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/p2-disc-2d.toml");
    // 40 particles for 2 t₀, a snapshot every 0.5 t₀; `extra` may set the run again.
    let smaller = ["drop.particle_count=40", "run.duration_t0=2", "run.snapshot_interval_t0=0.5"];
    let sim = |out: &Path, extra: &[&str]| {
        let mut c = bin();
        c.arg("simulate").arg(&scene).arg("--out").arg(out).args(["--threads", "1", "--quiet"]);
        for set in smaller {
            c.args(["--set", set]);
        }
        c.args(extra);
        c
    };
    // The old run writes snapshots and pictures; the new one neither, and runs longer.
    let old = |out: &Path| sim(out, &["--snapshot-times", "0.5,1"]);
    let new = |out: &Path| sim(out, &["--set", "run.snapshot_interval_t0=0", "--set", "run.duration_t0=3"]);
    let same = |a: &Files, b: &Files| {
        // The timings in summary.json differ from run to run; the rest is the same bits.
        names(a) == names(b) && a.get("timeseries.csv") == b.get("timeseries.csv")
    };
    kill_at_every_point(tmp.path(), &old, &new, &same);
}

#[test]
fn analyze_killed_at_the_swap_leaves_a_whole_result() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/synth-bounce-side.toml");
    let video_dir = tmp.path().join("synth");
    run_ok(
        bin()
            .arg("synth")
            .arg(&scene)
            .arg("--out")
            .arg(&video_dir)
            .args(["--set", "drop.frames_after_impact=20", "--set", "camera.height=240"])
            .args(["--set", "camera.plate_y_px=190.5", "--quiet"]),
    );
    let video = video_dir.join("video.tif");
    let analyze = |out: &Path, every: &str| {
        let mut c = bin();
        c.arg("analyze")
            .arg(&video)
            .args(["--view", "side", "--scale-um-per-px", "20", "--quiet", "--overlay-every", every])
            .arg("--out")
            .arg(out);
        c
    };
    // The old run writes an overlay every 2 frames, the new one only at the events.
    let old = |out: &Path| analyze(out, "2");
    let new = |out: &Path| analyze(out, "0");
    let same = |a: &Files, b: &Files| names(a) == names(b) && a.get("frames.csv") == b.get("frames.csv");
    kill_at_every_point(tmp.path(), &old, &new, &same);
}

#[test]
fn convert_to_a_folder_killed_at_the_swap_leaves_a_whole_result() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/scenes/synth-bounce-side.toml");
    let video_dir = tmp.path().join("synth");
    run_ok(
        bin()
            .arg("synth")
            .arg(&scene)
            .arg("--out")
            .arg(&video_dir)
            .args(["--set", "drop.frames_after_impact=6", "--set", "drop.frames_before_impact=6"])
            .arg("--quiet"),
    );
    let video = video_dir.join("video.tif");
    let convert = |out: &Path, frames: &str| {
        let mut c = bin();
        c.arg("convert").arg(&video).arg(out).args(["--format", "png", "--frames", frames, "--quiet"]);
        c
    };
    let old = |out: &Path| convert(out, "0..");
    let new = |out: &Path| convert(out, "2..7");
    let same = |a: &Files, b: &Files| a == b;
    kill_at_every_point(tmp.path(), &old, &new, &same);
    assert_eq!(files(&tmp.path().join("out")).len(), 6, "five frames and video.json");
}

/// A synthetic sweep of `cases` cases whose runs are logged to `log`.
fn plan_sweep(tmp: &Path, cases: usize, delay_s: f64, log: &Path) -> PathBuf {
    let scene = tmp.join("scene.toml");
    std::fs::write(
        &scene,
        format!(
            "[run]\nseed = 1\n[particle]\ndensity_kg_m3 = 3840.0\nradius_m = 138e-6\n[drop]\nimpact_speed_m_s = 1.0\n\
             [liquid]\nsurface_tension_n_m = 0.072\nviscosity_pa_s = 0.0\n[capillary]\nalpha = 2.9\ns_c_over_r = 0.3\n\
             [model]\ndelay_s = {delay_s}\nrun_log = {log:?}\n"
        ),
    )
    .unwrap();
    let sweep = tmp.join("sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "scene = \"scene.toml\"\nmodel = \"synthetic\"\nseeds = {{ first = 1, count = {cases} }}\n\
             [grid]\n\"drop.impact_speed_m_s\" = [1.5]\n"
        ),
    )
    .unwrap();
    let dir = tmp.join("sweep");
    run_ok(bin().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&dir).arg("--quiet"));
    dir
}

/// The lines of a run log, counted.
fn runs_per_case(log: &Path) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for line in std::fs::read_to_string(log).unwrap_or_default().lines() {
        *out.entry(line.to_string()).or_insert(0) += 1;
    }
    out
}

/// The hidden entries of `cases/` (staging, claims, old copies).
fn hidden_in_cases(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

#[test]
fn sweep_run_killed_at_a_case_swap_loses_and_repeats_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("runs.log");
    let dir = plan_sweep(tmp.path(), 6, 0.0, &log);
    let run = || {
        let mut c = bin();
        c.args(["sweep", "run"]).arg(&dir).args(["--jobs", "1", "--quiet"]);
        c
    };
    let whole = |point: &str| {
        // Every case folder is a whole one: a finished case has its summary and record, a
        // failed one its failure record.
        for e in std::fs::read_dir(dir.join("cases")).unwrap().flatten() {
            let (name, p) = (e.file_name().to_string_lossy().into_owned(), e.path());
            if !name.starts_with('.') {
                let finished = p.join("case.json").is_file() && p.join("summary.json").is_file();
                let failed = p.join("failed.json").is_file() && files(&p).len() == 1;
                assert!(finished || failed, "{point}: {name} holds {:?}", names(&files(&p)));
            }
        }
    };
    kill_at(&mut run(), "before-swap", false);
    whole("before-swap");
    // Cases that failed before: their folders exist, so the swap replaces one.
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    for case in manifest["cases"].as_array().unwrap() {
        let case_dir = dir.join("cases").join(case["id"].as_str().unwrap());
        if !case_dir.join("case.json").exists() {
            std::fs::create_dir_all(&case_dir).unwrap();
            std::fs::write(case_dir.join("failed.json"), "{\"error\": \"an earlier failure\"}\n").unwrap();
        }
    }
    kill_at(&mut run(), "mid-swap", true);
    whole("mid-swap");
    kill_at(&mut run(), "after-swap", false);
    whole("after-swap");
    // Nested staging folders that a case run through a staged simulator output leaves when
    // killed, of a process that is gone: cleaned like the others.
    let mut child = Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    for case in manifest["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let nested = dir.join("cases").join(format!("..{id}.partial-{dead}.partial-{dead}"));
        std::fs::create_dir_all(nested.join("snapshots")).unwrap();
    }
    let out = run().output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let finished =
        std::fs::read_dir(dir.join("cases")).unwrap().flatten().filter(|e| e.path().is_dir()).count();
    assert_eq!(finished, 6);
    assert_eq!(hidden_in_cases(&dir), Vec::<String>::new(), "no staging or claim left");
    // A case killed before or between the renames runs again; at most those three ran twice.
    let runs = runs_per_case(&log);
    assert_eq!(runs.len(), 6);
    assert!(runs.values().sum::<usize>() <= 6 + 2, "{runs:?}");
}

#[test]
fn two_sweep_runs_at_once_split_the_cases_and_report_no_failure() {
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("runs.log");
    let cases = 24;
    let dir = plan_sweep(tmp.path(), cases, 0.05, &log);
    let start = || {
        bin().args(["sweep", "run"]).arg(&dir).args(["--jobs", "2"]).stderr(Stdio::piped()).spawn().unwrap()
    };
    let (a, b) = (start(), start());
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let said = format!("{}\n{}", String::from_utf8_lossy(&a.stderr), String::from_utf8_lossy(&b.stderr));
    assert!(a.status.success() && b.status.success(), "{said}");
    assert!(!said.contains("failed:"), "{said}");
    let runs = runs_per_case(&log);
    assert_eq!(runs.len(), cases, "{runs:?}");
    assert!(runs.values().all(|&n| n == 1), "a case ran twice: {runs:?}");
    assert_eq!(hidden_in_cases(&dir), Vec::<String>::new(), "no staging or claim left");
    for e in std::fs::read_dir(dir.join("cases")).unwrap().flatten() {
        assert!(e.path().join("case.json").is_file() && !e.path().join("failed.json").exists());
    }
    // Both processes did part of the work, and together all of it.
    let ran = |stderr: &[u8]| -> usize {
        let text = String::from_utf8_lossy(stderr);
        let (_, rest) = text.split_once("cases, ").expect("the run's report line");
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    let (ran_a, ran_b) = (ran(&a.stderr), ran(&b.stderr));
    assert_eq!(ran_a + ran_b, cases, "{said}");
    assert!(ran_a > 0 && ran_b > 0, "one process did everything: {said}");
    run_ok(bin().args(["sweep", "collect"]).arg(&dir).arg("--quiet"));
}
