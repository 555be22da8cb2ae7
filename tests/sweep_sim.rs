//! A sweep of the real particle simulator: a drop of 30 P2 particles at two speeds.

use assert_cmd::Command;
use std::fs;

#[test]
fn a_sweep_of_the_simulator_collects_its_summaries() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(
        tmp.path().join("scene.toml"),
        "dimensions = 3\neffects = \"auto\"\n[particle]\nname = \"P2\"\n[liquid]\nname = \"water\"\n\
         [drop]\nshape = \"sphere\"\nparticle_count = 30\npacking_fraction = 0.55\nimpact_speed_m_s = 1.0\n\
         [run]\nduration_t0 = 10\nsnapshot_interval_t0 = 0\nseed = 1\n",
    )
    .unwrap();
    // No model named: the simulator, with its seed at run.seed.
    fs::write(
        tmp.path().join("sweep.toml"),
        "scene = \"scene.toml\"\nseeds = [1, 2]\n[grid]\n\"drop.impact_speed_m_s\" = [0.5, 2.0]\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let bin = || Command::cargo_bin("splashlab").unwrap();
    bin()
        .args(["sweep", "plan"])
        .arg(tmp.path().join("sweep.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    bin().args(["sweep", "run"]).arg(&out).assert().success();
    bin().args(["sweep", "collect"]).arg(&out).assert().success();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.iter().filter(|h| *h == "seed").count(), 1, "{header:?}");
    let col =
        |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name} in {header:?}"));
    let (speed, impact, particles) =
        (col("drop.impact_speed_m_s"), col("impact_speed_m_s"), col("particles"));
    col("splashed");
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 4);
    // Flat columns: the summary's nested timing as timing.*, no JSON in any cell.
    col("timing.forces_s");
    for row in &rows {
        for cell in row.iter() {
            assert!(!cell.starts_with('{') && !cell.starts_with('['), "a JSON cell in results.csv: {cell}");
        }
    }
    for row in rows {
        assert_eq!(&row[particles], "30");
        // The override reached the simulator.
        assert_eq!(row[speed].parse::<f64>().unwrap(), row[impact].parse::<f64>().unwrap());
    }
    // A misspelt scene field is refused before anything runs.
    fs::write(
        tmp.path().join("bad.toml"),
        "scene = \"scene.toml\"\nseeds = [1]\n[grid]\n\"drop.sped_m_s\" = [1.0]\n",
    )
    .unwrap();
    bin()
        .args(["sweep", "plan"])
        .arg(tmp.path().join("bad.toml"))
        .arg("--out")
        .arg(tmp.path().join("bad"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("sped_m_s"));
}
