//! `splashlab sweep map` on a tiny sweep of the real simulator (2 Stokes numbers × 2 drop sizes ×
//! 4 seeds of short 2D runs): every row of the map checked against what the test computes itself
//! from the cases' own `summary.json`.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

/// The test's own median: sorted, the middle one or the mean of the middle two.
fn median_of(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

struct Expected {
    restored: Vec<f64>,
    bounced: usize,
    splashed: usize,
    ratios: Vec<f64>,
    seeds: Vec<u64>,
}

/// Per (St, drop diameter): the summaries of its cases, read from the case folders directly.
fn expected_from_cases(sweep: &Path) -> BTreeMap<(String, String), Expected> {
    let manifest: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(sweep.join("manifest.json")).unwrap()).unwrap();
    let mut out: BTreeMap<(String, String), Expected> = BTreeMap::new();
    for case in manifest["cases"].as_array().unwrap() {
        let id = case["id"].as_str().unwrap();
        let s: serde_json::Value = serde_json::from_str(
            &fs::read_to_string(sweep.join("cases").join(id).join("summary.json")).unwrap(),
        )
        .unwrap();
        let key = (
            case["values"]["liquid.stokes"].as_f64().unwrap().to_string(),
            case["values"]["drop.diameter_m"].as_f64().unwrap().to_string(),
        );
        let e = out.entry(key).or_insert(Expected {
            restored: vec![],
            bounced: 0,
            splashed: 0,
            ratios: vec![],
            seeds: vec![],
        });
        e.restored.push(s["restored_energy_ratio"].as_f64().unwrap());
        e.bounced += s["bounced"].as_bool().unwrap() as usize;
        e.splashed += s["splashed"].as_bool().unwrap() as usize;
        let d = 2.0 * s["t0_s"].as_f64().unwrap() * s["impact_speed_m_s"].as_f64().unwrap();
        e.ratios.push(s["packing"]["diameter_m"].as_f64().unwrap() / d);
        e.seeds.push(case["seed"].as_u64().unwrap());
    }
    out
}

#[test]
fn the_map_is_the_median_range_and_count_of_its_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = root().join("data/scenes/bounce-2d.toml");
    // St = 0.25 bounces these small discs in most packings, St = 2 in some: the counts differ,
    // and some bounces restore little (1e-3 to 1e-2).
    fs::write(
        tmp.path().join("sweep.toml"),
        format!(
            "scene = {:?}\nmodel = \"simulate\"\nseeds = {{ first = 1, count = 4 }}\n\
             [fixed]\n\"run.duration_t0\" = 20\n\"run.snapshot_interval_t0\" = 0\n\
             [grid]\n\"liquid.stokes\" = [0.25, 2.0]\n\"drop.diameter_m\" = [1.1e-3, 1.8e-3]\n",
            scene.to_str().unwrap()
        ),
    )
    .unwrap();
    let sweep = tmp.path().join("sweep");
    bin()
        .args(["sweep", "plan"])
        .arg(tmp.path().join("sweep.toml"))
        .arg("--out")
        .arg(&sweep)
        .assert()
        .success();
    let out = tmp.path().join("map");
    // Before the cases ran: refused, naming what is missing.
    bin()
        .args(["sweep", "map", "--x", "liquid.stokes", "--out"])
        .arg(&out)
        .arg(&sweep)
        .assert()
        .failure()
        .stderr(predicates::str::contains("16 of 16 cases"));
    bin().args(["sweep", "run", "--jobs", "1"]).arg(&sweep).assert().success();
    // An x that is not swept is a usage error.
    bin()
        .args(["sweep", "map", "--x", "wall.beta", "--out"])
        .arg(&out)
        .arg(&sweep)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("wall.beta"));
    bin()
        .args(["sweep", "map", "--x", "liquid.stokes", "--name", "m", "--out"])
        .arg(&out)
        .arg(&sweep)
        .assert()
        .success();

    let expected = expected_from_cases(&sweep);
    assert_eq!(expected.len(), 4);
    // The check has teeth: the seeds disagree, so a wrong median or range would show.
    assert!(
        expected.values().any(|e| e.restored.iter().any(|&r| r != e.restored[0])),
        "every seed restored the same energy: the median and range are not tested"
    );
    assert!(
        expected.values().any(|e| e.bounced > 0 && e.bounced < e.seeds.len()),
        "no point has both bounced and other runs: the count is not tested"
    );

    let mut r = csv::Reader::from_path(out.join("m.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col =
        |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("{name} in {header:?}"));
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 4, "one row per point");
    let num = |row: &csv::StringRecord, name: &str| row[col(name)].parse::<f64>().unwrap();
    for row in &rows {
        let key = (
            row[col("liquid.stokes")].parse::<f64>().unwrap().to_string(),
            row[col("drop.diameter_m")].parse::<f64>().unwrap().to_string(),
        );
        let e = &expected[&key];
        let lo = e.restored.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = e.restored.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(num(row, "runs"), 4.0);
        assert_eq!(num(row, "bounced_runs"), e.bounced as f64, "{key:?}");
        assert_eq!(num(row, "splashed_runs"), e.splashed as f64, "{key:?}");
        assert_eq!(num(row, "restored_energy_ratio_median"), median_of(e.restored.clone()), "{key:?}");
        assert_eq!(num(row, "restored_energy_ratio_min"), lo, "{key:?}");
        assert_eq!(num(row, "restored_energy_ratio_max"), hi, "{key:?}");
        let ratio = num(row, "drop_to_particle_diameter_ratio");
        assert!((ratio - median_of(e.ratios.clone())).abs() <= 1e-12 * ratio, "{key:?}: {ratio}");
        let seeds: Vec<u64> = row[col("seeds")].split(';').map(|s| s.parse().unwrap()).collect();
        assert_eq!(seeds, e.seeds);
        assert_eq!(num(row, "stokes"), key.0.parse::<f64>().unwrap());
    }
    // The plot: one line per drop size (2 points each) and the threshold.
    let svg = fs::read_to_string(out.join("m.svg")).unwrap();
    assert_eq!(svg.matches("data-origin=\"simulated\"").count(), 2, "two drop sizes");
    assert!(svg.matches("bounced ").count() >= 4, "each point labelled with its count");
}
