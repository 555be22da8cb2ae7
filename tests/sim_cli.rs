//! `splashlab simulate` end to end in a temporary folder.

use assert_cmd::Command;
use predicates::prelude::*;

/// The small 2D drop the tests simulate.
fn scene_fixture() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scenes/p2-disc-2d.toml")
}

#[test]
fn simulate_writes_summary_timeseries_and_snapshots() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::copy(scene_fixture(), &scene).unwrap();
    let out = dir.path().join("run");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .assert()
        .success()
        .stderr(
            predicate::str::contains("Loop time of")
                .and(predicate::str::contains("Neighbours"))
                .and(predicate::str::contains("Setup time of")),
        );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // The packing's time, apart from the loop's: positive, and not counted in the loop's.
    let setup = summary["setup_wall_time_s"].as_f64().expect("setup_wall_time_s");
    assert!(setup > 0.0, "setup_wall_time_s {setup}");
    for key in [
        "particles",
        "dimensions",
        "effects",
        "steps",
        "dt_s",
        "limiting_effect",
        "wall_time_s",
        "particle_steps_per_s",
        "restored_energy_ratio",
        "ejected_count",
        "splashed",
        "bounced",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["particles"], 60);
    assert_eq!(summary["dimensions"], 2);
    assert_eq!(summary["effects"], serde_json::json!(["hertz", "lubrication", "gravity"]));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "time_s",
        "com_z_m",
        "com_vz_m_s",
        "kinetic_energy_j",
        "elastic_energy_j",
        "dissipated_energy_j",
        "contact_count",
    ] {
        assert!(header.split(',').any(|c| c == col), "timeseries lacks {col}: {header}");
    }
    assert!(csv.lines().count() > 10);
    let pvd = std::fs::read_to_string(out.join("snapshots/snapshots.pvd")).unwrap();
    assert!(pvd.matches("<DataSet").count() >= 2, "{pvd}");
    let first = std::fs::read_dir(out.join("snapshots"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "vtp"));
    assert!(first.count() >= 2);
}

#[test]
fn bad_override_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::copy(scene_fixture(), &scene).unwrap();
    let out = dir.path().join("run");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args([
            "simulate",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "drop.impact_speed_m_s=-1",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("drop.impact_speed_m_s"));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "only the scene file remains");
}

#[test]
fn a_missing_scene_exits_2_naming_the_file_and_the_reason_once() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("no-such-scene.toml");
    let out = dir.path().join("run");
    let assert = Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).into_owned();
    assert!(stderr.contains("no-such-scene.toml"), "{stderr}");
    // The reason once: the chain `main` prints must not repeat the I/O error's text.
    let reason = std::fs::read(&scene).unwrap_err().to_string();
    assert_eq!(stderr.matches(reason.as_str()).count(), 1, "{stderr}");
    assert!(!out.exists());
}

#[test]
fn quiet_prints_no_end_of_run_block() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::copy(scene_fixture(), &scene).unwrap();
    let out = dir.path().join("run");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args([
            "--quiet",
            "simulate",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "run.duration_t0=0.5",
        ])
        .assert()
        .success()
        .stderr(predicate::str::is_empty());
}

#[test]
fn an_unconverged_drag_solve_is_a_warning_in_the_summary_and_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::copy(scene_fixture(), &scene).unwrap();
    let out = dir.path().join("run");
    let run = |extra: &[&str]| {
        Command::cargo_bin("splashlab")
            .unwrap()
            .args(["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
            .args(["--set", "run.duration_t0=1", "--set", "run.snapshot_interval_t0=0"])
            // Every step solves the drag.
            .args(["--set", "numerics.explicit_drag_limit=0", "--set", "numerics.corrected_drag_limit=0"])
            .args(extra)
            .assert()
            .success()
    };
    let summary = || -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    run(&[]).stderr(predicate::str::contains("warning").not());
    let s = summary();
    assert_eq!(s["status"], "ok");
    assert_eq!(s["warnings"].as_array().unwrap().len(), 0);
    assert!(s["solver"]["solves"].as_u64().unwrap() > 0);
    // One iteration cannot reach the tolerance.
    run(&["--set", "numerics.solver_max_iterations=1"])
        .stderr(predicate::str::contains("warning: ").and(predicate::str::contains("drag solves stopped")));
    let s = summary();
    assert_eq!(s["status"], "warnings");
    let unconverged = s["solver"]["unconverged"].as_u64().unwrap();
    assert!(unconverged > 0);
    let w = s["warnings"][0].as_str().unwrap();
    assert!(w.starts_with(&format!("{unconverged} of ")), "{w}");
}

#[test]
fn pictures_asked_for_after_the_run_are_refused_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/bounce-2d.toml");
    let out = dir.path().join("run");
    let o = Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--set", "run.duration_t0=1", "--snapshot-times", "0.5,5"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--snapshot-times") && err.contains("5 t₀ is after the run's end at 1 t₀"), "{err}");
    assert!(!out.exists());
}
