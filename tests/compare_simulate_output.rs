//! `splashlab compare` takes what `simulate` and `sweep` write: every shipped simulator scene,
//! run for a fraction of t₀, and a sweep folder of the simulator and of the synthetic model.

mod common;

use assert_cmd::Command;
use common::*;
use std::path::{Path, PathBuf};

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The simulator's scenes in data/scenes (the synthetic camera's are `synth-*`).
fn simulator_scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("data/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with("synth-"))
        .collect();
    v.sort();
    v
}

/// Run compare; `simulator`: the runs have a scene.json, which gives β.
fn compare(tmp: &Path, outcomes: &Path, simulation: &Path, name: &str, simulator: bool) {
    let out = tmp.join(format!("report-{name}"));
    let a = splashlab()
        .args(["compare", "--quiet", "--experiment"])
        .arg(outcomes)
        .arg("--simulation")
        .arg(simulation)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(a.status.success(), "compare on {name}: {}", String::from_utf8_lossy(&a.stderr));
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    // scene.json gives β: no simulator run is labelled as lacking it (the synthetic model has no wall).
    assert!(!simulator || !page.contains("β not given"), "compare on {name} says β not given");
}

#[test]
fn compare_takes_the_output_of_every_shipped_scene() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let scenes = simulator_scenes();
    assert!(scenes.len() >= 6, "{scenes:?}");
    for scene in &scenes {
        let name = scene.file_stem().unwrap().to_string_lossy().into_owned();
        let run = tmp.path().join(format!("sim-{name}"));
        splashlab()
            .args(["simulate", "--quiet"])
            .arg(scene)
            .args(["--set", "run.duration_t0=0.2", "--set", "run.snapshot_interval_t0=0", "--out"])
            .arg(&run)
            .assert()
            .success();
        compare(tmp.path(), &outcomes, &run, &name, true);
    }
}

#[test]
fn compare_takes_a_sweep_folder_of_the_simulator_and_of_the_synthetic_model() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let scene = root().join("data/scenes/restitution.toml");
    std::fs::write(
        tmp.path().join("sim-sweep.toml"),
        format!(
            "scene = {:?}\nseeds = [1]\n[grid]\n\"liquid.viscosity_pa_s\" = [0.05, 0.1]\n\"run.duration_t0\" = [0.5]\n",
            scene.to_str().unwrap()
        ),
    )
    .unwrap();
    let synthetic = root().join("data/sweeps/synthetic-speeds.toml");
    for (name, plan) in [("simulator", tmp.path().join("sim-sweep.toml")), ("synthetic", synthetic)] {
        let out = tmp.path().join(format!("sweep-{name}"));
        splashlab().args(["sweep", "plan", "--quiet"]).arg(&plan).arg("--out").arg(&out).assert().success();
        splashlab().args(["sweep", "run", "--quiet"]).arg(&out).assert().success();
        compare(tmp.path(), &outcomes, &out, name, name == "simulator");
    }
}
