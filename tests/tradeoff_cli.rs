//! `splashlab tradeoff` through the binary: the analysis ladder on synthetic videos, the
//! simulator ladder on a small wet drop, and bad input.

use assert_cmd::Command;

/// The table's rows, the header first (fields may be quoted: the overrides hold commas).
fn rows(text: &str) -> Vec<Vec<String>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes())
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect()
}

fn col(table: &[Vec<String>], name: &str) -> usize {
    table[0].iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}: {:?}", table[0]))
}

#[test]
fn tradeoff_writes_both_ladders_with_a_front() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/wet-3d.toml");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["tradeoff", "--quiet", scene, "--seeds", "1", "--out"])
        .arg(&out)
        .args([
            "--set",
            "drop.diameter_m=1.2e-3",
            "--set",
            "run.duration_t0=8",
            "--set",
            "run.snapshot_interval_t0=0",
        ])
        .assert()
        .success();

    // Analysis: 2 centroid methods × 4 background counts × 2 speed methods.
    let a = rows(&std::fs::read_to_string(out.join("analysis_tradeoff.csv")).unwrap());
    assert_eq!(a.len(), 1 + 16);
    let (speed, ep, com, front) =
        (col(&a, "impact_speed"), col(&a, "impact_speed_err_rel"), col(&a, "com_rms_px"), col(&a, "pareto"));
    assert!(a[1..].iter().any(|r| r[front] == "true"));
    // The free-fall fit beats the two-frame difference at equal settings, and the area centroid
    // is within 0.1 px of the truth.
    for pair in a[1..].chunks(2) {
        assert_eq!((pair[0][speed].as_str(), pair[1][speed].as_str()), ("fit", "two-frame"));
        let (fit, two): (f64, f64) = (pair[0][ep].parse().unwrap(), pair[1][ep].parse().unwrap());
        assert!(fit < two, "{pair:?}");
    }
    assert!(a[1][com].parse::<f64>().unwrap() < 0.1);
    assert!(std::fs::read_to_string(out.join("analysis_tradeoff.svg"))
        .unwrap()
        .contains("data-series=\"Pareto front\""));

    // Simulator: fourteen numerics rungs, two presets, two particle counts, four surface
    // intervals with capillary bridges, and the two references.
    let s = rows(&std::fs::read_to_string(out.join("tradeoff.csv")).unwrap());
    assert_eq!(s.len(), 1 + 24, "{s:?}");
    let (name, com, bal) = (col(&s, "setting"), col(&s, "com_rms_m"), col(&s, "energy_balance_err_ratio"));
    let get = |n: &str, c: usize| -> f64 {
        s.iter().find(|r| r[name] == n).unwrap_or_else(|| panic!("no rung {n}"))[c].parse().unwrap()
    };
    assert_eq!(get("reference", com), 0.0);
    // Fewer steps per contact: a worse energy balance than the reference's.
    assert!(get("steps_per_contact=10", bal) > get("reference", bal));
    let (parts, refc) = (col(&s, "particles"), col(&s, "reference"));
    let count = |n: &str| -> f64 { s.iter().find(|r| r[name] == n).unwrap()[parts].parse().unwrap() };
    // The same drop with about twice and half the particles (r_p scaled by 2^(∓1/3)).
    let (x2, x05, base) = (count("particles_x2"), count("particles_x0.5"), count("default"));
    assert!(x2 / base > 1.5 && x2 / base < 2.5, "{x2} vs {base}");
    assert!(x05 / base > 0.35 && x05 / base < 0.7, "{x05} vs {base}");
    // The surface-interval rungs against the fine reference with capillary bridges: at the
    // default time step they balance energy worse than it does, and none is the reference. (On
    // this 49-particle drop nearly every particle is surface, so the interval itself barely
    // matters; the committed ladder in reports/tradeoff measures it on 437.)
    for n in ["10", "50", "200", "1000"] {
        let rung = format!("surface_interval_steps={n}");
        let r = s.iter().find(|r| r[name] == rung).unwrap();
        assert_eq!(r[refc], "capillary reference");
        assert!(get(&rung, bal) > get("capillary reference", bal), "{rung}");
        assert!(get(&rung, com) > 0.0, "{rung}");
    }
    assert_eq!(get("capillary reference", com), 0.0);
    // The presets: fewer steps per contact, a worse energy balance.
    assert!(get("preset=fast", bal) > get("default", bal));
    assert!(get("preset=precise", bal) < get("default", bal));
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    for g in splashlab::study::tradeoff::SIM_GROUPS {
        assert!(svg.contains(&format!("data-series=\"{g}\"")), "{g} not on the plot");
    }
    for p in ["preset fast", "preset default", "preset precise"] {
        assert!(svg.contains(&format!("data-series=\"{p}\"")), "{p} not on the plot");
    }
}

#[test]
fn tradeoff_bad_input_is_named_and_leaves_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("t");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/wet-3d.toml");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["tradeoff", "--quiet", scene, "--set", "drop.no_such_field=1", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("no_such_field"));
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["tradeoff", "--quiet", "--set", "oops", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("key=value"));
    assert!(!out.exists());
}
