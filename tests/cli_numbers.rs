//! `splashlab numbers` driven as a user would, in a temporary folder.

use assert_cmd::Command;
use predicates::str::contains;

fn splashlab(dir: &std::path::Path) -> Command {
    let mut c = Command::cargo_bin("splashlab").unwrap();
    c.current_dir(dir);
    c
}

#[test]
fn numbers_json_gives_the_papers_p2_in_water_values() {
    let tmp = tempfile::tempdir().unwrap();
    let out = splashlab(tmp.path())
        .args([
            "numbers",
            "--particle",
            "P2",
            "--liquid",
            "water",
            "--impact-speed-m-s",
            "1",
            "--beta",
            "0.5",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let we = v["particle_weber"].as_f64().unwrap();
    let st = v["stokes"].as_f64().unwrap();
    let stw = v["wall_stokes"].as_f64().unwrap();
    // docs/model.md: We_p ≈ 7.4, St ≈ 118 for P2 in water at 1 m/s; β = 0.5 doubles St_w.
    assert!((we - 7.36).abs() < 0.01, "We_p = {we}");
    assert!((st - 117.76).abs() < 0.1, "St = {st}");
    assert!((stw - 2.0 * st).abs() < 1e-9);
    let tc = v["hertz_contact_time_s"].as_f64().unwrap();
    assert!((13.0e-6..15.0e-6).contains(&tc), "t_c = {tc}");
    assert_eq!(v["explicit_limiting_effect"], "contact");
    assert!(
        v["bounce_bound_stokes_paper"].as_f64().unwrap()
            < v["bounce_bound_stokes_kozeny_carman"].as_f64().unwrap()
    );
}

#[test]
fn numbers_table_names_what_limits_the_time_step() {
    let tmp = tempfile::tempdir().unwrap();
    splashlab(tmp.path())
        .args(["numbers", "--particle", "P1", "--liquid", "glycerol-99wt", "--impact-speed-m-s", "0.44"])
        .assert()
        .success()
        .stdout(contains("limited by lubrication"))
        .stdout(contains("10 φ²/(1−φ)³"));
}

#[test]
fn numbers_accepts_plain_numbers_instead_of_names() {
    let tmp = tempfile::tempdir().unwrap();
    let out = splashlab(tmp.path())
        .args(["numbers", "--radius-m", "1e-4", "--density-kg-m3", "2500", "--viscosity-pa-s", "0.01"])
        .args(["--surface-tension-n-m", "0.05", "--youngs-pa", "1e8", "--impact-speed-m-s", "2", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 2500 · 1e-4 · 4 / 0.05 = 20.
    assert!((v["particle_weber"].as_f64().unwrap() - 20.0).abs() < 1e-9);
}

#[test]
fn unknown_liquid_is_bad_input_naming_the_option() {
    let tmp = tempfile::tempdir().unwrap();
    splashlab(tmp.path())
        .args(["numbers", "--particle", "P2", "--liquid", "honey", "--impact-speed-m-s", "1"])
        .assert()
        .code(2)
        .stderr(contains("--liquid"))
        .stderr(contains("honey"));
}

#[test]
fn beta_out_of_range_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    splashlab(tmp.path())
        .args([
            "numbers",
            "--particle",
            "P2",
            "--liquid",
            "water",
            "--impact-speed-m-s",
            "1",
            "--beta",
            "1.5",
        ])
        .assert()
        .code(2)
        .stderr(contains("--beta"));
}

#[test]
fn user_materials_file_adds_a_liquid_and_bad_ones_name_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let good = tmp.path().join("mine.toml");
    std::fs::write(
        &good,
        "[liquids.honey]\nviscosity_pa_s = 10.0\nsurface_tension_n_m = 0.05\ndensity_kg_m3 = 1400\n",
    )
    .unwrap();
    splashlab(tmp.path())
        .args([
            "numbers",
            "--particle",
            "P3",
            "--liquid",
            "honey",
            "--impact-speed-m-s",
            "1",
            "--materials",
            "mine.toml",
        ])
        .assert()
        .success();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[liquids.honey]\nviscosity_pa_s = 10.0\nsurface_tension = 0.05\ndensity_kg_m3 = 1400\n",
    )
    .unwrap();
    splashlab(tmp.path())
        .args([
            "numbers",
            "--particle",
            "P3",
            "--liquid",
            "honey",
            "--impact-speed-m-s",
            "1",
            "--materials",
            "bad.toml",
        ])
        .assert()
        .code(2)
        .stderr(contains("bad.toml"))
        .stderr(contains("surface_tension"));
    splashlab(tmp.path())
        .args([
            "numbers",
            "--particle",
            "P3",
            "--liquid",
            "water",
            "--impact-speed-m-s",
            "1",
            "--materials",
            "missing.toml",
        ])
        .assert()
        .code(2)
        .stderr(contains("missing.toml"));
}

#[test]
fn a_flag_clap_does_not_know_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    splashlab(tmp.path()).args(["numbers", "--speed", "1"]).assert().code(2);
}

#[test]
fn an_overlap_beyond_the_hertz_range_is_warned_of_in_numbers_and_check() {
    let dir = tempfile::tempdir().unwrap();
    // 1 m/s: 3.4 % of r_p, no warning; 10 m/s: 21 %, beyond the law's 10 %.
    let quiet = splashlab(dir.path())
        .args(["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "1"])
        .output()
        .unwrap();
    assert!(quiet.status.success());
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("warning"));
    let fast = splashlab(dir.path())
        .args(["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "10"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&fast.stderr);
    assert!(fast.status.success());
    assert!(err.contains("warning: the peak overlap is 21 % of r_p") && err.contains("Hertz law"), "{err}");
    let json = splashlab(dir.path())
        .args(["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "10", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1, "{v}");
    let slow: serde_json::Value = serde_json::from_slice(
        &splashlab(dir.path())
            .args(["numbers", "--particle", "P2", "--liquid", "water", "--impact-speed-m-s", "1", "--json"])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    assert_eq!(slow["warnings"], serde_json::json!([]));

    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/dry-3d.toml");
    let check = |speed: &str| {
        let o = splashlab(dir.path())
            .args(["check", scene.to_str().unwrap(), "--set", &format!("drop.impact_speed_m_s={speed}")])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    assert!(!check("1").contains("warning"));
    let err = check("10");
    assert!(err.contains("warning: contacts will overlap up to 43 % of a radius"), "{err}");
}

#[test]
fn the_old_speed_flag_still_works_with_a_warning_naming_the_new_one() {
    let tmp = tempfile::tempdir().unwrap();
    let p2_in_water = |speed: &[&str]| {
        splashlab(tmp.path())
            .args(["numbers", "--particle", "P2", "--liquid", "water", "--json"])
            .args(speed)
            .output()
            .unwrap()
    };
    let new = p2_in_water(&["--impact-speed-m-s", "1"]);
    assert!(new.status.success() && new.stderr.is_empty(), "{}", String::from_utf8_lossy(&new.stderr));
    let old = p2_in_water(&["--speed-m-s", "1"]);
    let err = String::from_utf8_lossy(&old.stderr);
    assert!(old.status.success(), "{err}");
    assert!(err.contains("warning: --speed-m-s is an old name: read as --impact-speed-m-s"), "{err}");
    assert_eq!(old.stdout, new.stdout, "the same numbers under either name");
    // Both names: refused as a usage error. Neither: the new name is asked for.
    let both: &[&str] = &["--speed-m-s", "1", "--impact-speed-m-s", "1"];
    for (speed, named) in [(both, "--speed-m-s"), (&[][..], "--impact-speed-m-s")] {
        let o = p2_in_water(speed);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && err.contains(named), "{speed:?}: {err}");
    }
}
