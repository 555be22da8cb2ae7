//! `splashlab sweep plan|run|collect` end to end on the synthetic model, and bad sweep files.

use assert_cmd::Command;
use predicates::prelude::*;
use predicates::str::contains;
use std::fs;
use std::path::{Path, PathBuf};

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

/// A synthetic scene and a sweep file in `dir`; `sweep_body` is appended to the sweep file.
fn setup(dir: &Path, sweep_body: &str) -> PathBuf {
    fs::write(dir.join("scene.toml"), splashlab::sweep::synthetic::example_scene_text(1.0, 0.0, 2.8, 0.3))
        .unwrap();
    let sweep = dir.join("sweep.toml");
    fs::write(&sweep, format!("scene = \"scene.toml\"\nmodel = \"synthetic\"\n{sweep_body}")).unwrap();
    sweep
}

fn manifest_ids(dir: &Path) -> Vec<String> {
    let m: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    m["cases"].as_array().unwrap().iter().map(|c| c["id"].as_str().unwrap().to_string()).collect()
}

const GRID: &str =
    "seeds = [1, 2]\n[grid]\n\"drop.impact_speed_m_s\" = [0.8, 1.2, 1.6]\n\"capillary.alpha\" = [2.0, 3.0]\n";

#[test]
fn plan_run_collect_gives_one_row_per_case_with_the_swept_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path(), GRID);
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    let ids = manifest_ids(&out);
    assert_eq!(ids.len(), 3 * 2 * 2);

    splashlab().args(["sweep", "run"]).arg(&out).assert().success().stderr(contains("12 run now"));
    splashlab().args(["sweep", "collect"]).arg(&out).assert().success();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    for col in ["case_id", "seed", "drop.impact_speed_m_s", "capillary.alpha", "splashed", "particle_weber"] {
        assert!(header.contains(&col.to_string()), "{col} not in {header:?}");
    }
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let mut got: Vec<String> = rows.iter().map(|row| row[0].to_string()).collect();
    got.sort();
    let mut want = ids.clone();
    want.sort();
    assert_eq!(got, want, "every planned case exactly once");
    // The swept speed is the scene's: We_p = ρ r U² / σ.
    let speed_col = header.iter().position(|h| h == "drop.impact_speed_m_s").unwrap();
    let we_col = header.iter().position(|h| h == "particle_weber").unwrap();
    for row in &rows {
        let u: f64 = row[speed_col].parse().unwrap();
        let we: f64 = row[we_col].parse().unwrap();
        assert!((we - 3840.0 * 138e-6 * u * u / 0.072).abs() < 1e-9 * we);
    }

    // A rerun skips every finished case; re-planning gives the same ids.
    splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .assert()
        .success()
        .stderr(contains("0 run now, 12 finished before"));
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    assert_eq!(manifest_ids(&out), ids);
}

#[test]
fn adding_seeds_keeps_finished_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path(), "seeds = [1]\n[grid]\n\"drop.impact_speed_m_s\" = [1.0, 2.0]\n");
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    splashlab().args(["sweep", "run"]).arg(&out).assert().success();
    fs::write(&sweep, fs::read_to_string(&sweep).unwrap().replace("seeds = [1]", "seeds = [1, 2]")).unwrap();
    splashlab()
        .args(["sweep", "plan"])
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(contains("2 already finished"));
    splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .assert()
        .success()
        .stderr(contains("2 run now, 2 finished before"));
}

#[test]
fn a_failed_case_is_recorded_and_the_others_finish() {
    let tmp = tempfile::tempdir().unwrap();
    let body = "seeds = [1]\n[[points]]\n\"drop.impact_speed_m_s\" = 1.0\n[[points]]\n\"drop.impact_speed_m_s\" = 2.0\n\"model.fail\" = true\n[[points]]\n\"drop.impact_speed_m_s\" = 3.0\n";
    let sweep = setup(tmp.path(), body);
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    let ids = manifest_ids(&out);
    splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .assert()
        .code(1)
        .stderr(contains("1 of 3 cases failed"))
        .stderr(contains(ids[1].as_str()));
    assert!(out.join("cases").join(&ids[1]).join("failed.json").is_file());
    for i in [0, 2] {
        assert!(out.join("cases").join(&ids[i]).join("case.json").is_file());
    }
    let failed = splashlab().args(["sweep", "collect"]).arg(&out).assert().code(1);
    failed.stderr(contains(format!("failed: {}", ids[1]))).stderr(contains("asked to fail"));
    // The table still holds the two finished cases.
    assert_eq!(csv::Reader::from_path(out.join("results.csv")).unwrap().records().count(), 2);
}

#[test]
fn collect_names_the_missing_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path(), GRID);
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    splashlab().args(["sweep", "run"]).arg(&out).args(["--shard", "0/3"]).assert().success();
    let ids = manifest_ids(&out);
    let a = splashlab().args(["sweep", "collect"]).arg(&out).assert().code(1).stderr(contains("missing (8)"));
    let text = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    for (i, id) in ids.iter().enumerate() {
        assert_eq!(text.contains(id.as_str()), i % 3 != 0, "case {i} ({id})");
    }
}

#[test]
fn a_path_that_is_not_in_the_scene_fails_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path(), "seeds = [1]\n[grid]\n\"capillary.alpah\" = [2.0, 3.0]\n");
    let out = tmp.path().join("run");
    splashlab()
        .args(["sweep", "plan"])
        .arg(&sweep)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("sweep.toml"))
        .stderr(contains("alpah"));
    assert!(!out.exists());
}

#[test]
fn empty_grids_seeds_and_scenes_are_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("seeds = [1]\n[grid]\n\"drop.impact_speed_m_s\" = []\n", "empty list of values"),
        ("seeds = [1]\n", "nothing to sweep"),
        ("seeds = []\n[grid]\n\"drop.impact_speed_m_s\" = [1.0]\n", "no seeds"),
        ("seeds = [1]\n[grid]\n\"drop.impact_speed_m_s\" = { from = 1.0, to = 2.0, count = 0 }\n", "count"),
        ("seeds = [1]\n[grid]\n\"drop.impact_speed_m_s\" = [-1.0]\n", "drop.impact_speed_m_s"),
        ("seeds = [1, 1]\n[grid]\n\"drop.impact_speed_m_s\" = [1.0]\n", "are the same"),
        ("seeds = [1]\ncolour = 3\n[grid]\n\"drop.impact_speed_m_s\" = [1.0]\n", "colour"),
    ];
    for (body, expect) in cases {
        let sweep = setup(tmp.path(), body);
        let out = tmp.path().join("run");
        splashlab()
            .args(["sweep", "plan"])
            .arg(&sweep)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(contains(expect));
        assert!(!out.exists(), "{body}");
    }
    let sweep = tmp.path().join("s.toml");
    fs::write(&sweep, "scene = \"nowhere.toml\"\nseeds = [1]\n[grid]\n\"a\" = [1]\n").unwrap();
    splashlab()
        .args(["sweep", "plan"])
        .arg(&sweep)
        .arg("--out")
        .arg(tmp.path().join("x"))
        .assert()
        .code(2)
        .stderr(contains("nowhere.toml"));
}

#[test]
fn bad_shards_and_folders_are_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = setup(tmp.path(), GRID);
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success();
    splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .args(["--shard", "3/3"])
        .assert()
        .code(2)
        .stderr(contains("--shard"));
    splashlab()
        .args(["sweep", "run"])
        .arg(tmp.path().join("nothing"))
        .assert()
        .code(2)
        .stderr(contains("manifest.json"));
    splashlab()
        .args(["sweep", "run"])
        .arg(&out)
        .env("SLURM_ARRAY_TASK_ID", "7")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .env("SLURM_ARRAY_TASK_MIN", "0")
        .assert()
        .code(2)
        .stderr(contains("SLURM_ARRAY_TASK_ID"));
}

#[test]
fn a_synthetic_scene_and_sweep_in_the_old_names_still_run_with_warnings_naming_the_new() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(
        tmp.path().join("scene.toml"),
        "seed = 1\n[impact]\ndensity_kg_m3 = 3840.0\nradius_m = 138e-6\nspeed_m_s = 1.0\n\
         surface_tension_n_m = 0.072\nviscosity_pa_s = 0.0\n[capillary]\nalpha = 2.8\ns_c_over_r = 0.3\n",
    )
    .unwrap();
    let sweep = tmp.path().join("sweep.toml");
    fs::write(
        &sweep,
        "scene = \"scene.toml\"\nmodel = \"synthetic\"\nseeds = [1, 2]\n[grid]\n\"impact.speed_m_s\" = [0.8, 1.6]\n",
    )
    .unwrap();
    let out = tmp.path().join("run");
    splashlab().args(["sweep", "plan"]).arg(&sweep).arg("--out").arg(&out).assert().success().stderr(
        contains("scene.toml: impact.speed_m_s is an old name: read as drop.impact_speed_m_s")
            .and(contains("seed is an old name: read as run.seed"))
            .and(contains("--set impact.speed_m_s is an old name")),
    );
    splashlab().args(["sweep", "run", "--quiet"]).arg(&out).assert().success();
    splashlab().args(["sweep", "collect", "--quiet"]).arg(&out).assert().success();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let (u, we) = (
        h.iter().position(|c| c == "impact.speed_m_s").unwrap(),
        h.iter().position(|c| c == "particle_weber").unwrap(),
    );
    for row in r.records() {
        let row = row.unwrap();
        // The old path reached the speed: We_p = ρ r U² / σ.
        let (u, we): (f64, f64) = (row[u].parse().unwrap(), row[we].parse().unwrap());
        assert!((we / (3840.0 * 138e-6 * u * u / 0.072) - 1.0).abs() < 1e-9, "{u} {we}");
    }
}
