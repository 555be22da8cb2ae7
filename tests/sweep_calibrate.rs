//! `splashlab calibrate` and `splashlab sweep onset` on the synthetic model, whose onset law is
//! known (We_p* = 5 α √(s_c/0.3) (1 + 10 s_c/St): α = 2.8 at s_c = 0.3 r_p gives 14), and bad
//! calibration files.

use assert_cmd::Command;
use predicates::str::contains;
use std::fs;
use std::path::{Path, PathBuf};

fn splashlab() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn write(dir: &Path, body: &str) -> PathBuf {
    fs::write(dir.join("scene.toml"), splashlab::sweep::synthetic::example_scene_text(1.0, 0.0, 2.9, 0.3))
        .unwrap();
    let cal = dir.join("cal.toml");
    fs::write(&cal, format!("scene = \"scene.toml\"\nmodel = \"synthetic\"\n{body}")).unwrap();
    cal
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn alpha_alone_lands_on_the_known_answer() {
    let tmp = tempfile::tempdir().unwrap();
    let cal = write(
        tmp.path(),
        "particle_weber = { from = 8.0, to = 20.0, count = 9 }\nseeds = { first = 1, count = 10 }\nalpha_range = [1.0, 6.0]\n",
    );
    let out = tmp.path().join("cal");
    splashlab()
        .arg("calibrate")
        .arg(&cal)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(contains("brent_root"));
    let r = json(&out.join("calibration.json"));
    let alpha = r["alpha"].as_f64().unwrap();
    // The onset is known to ±0.5 or so from 90 runs; α = We*/5, so ±0.1 in α.
    assert!((alpha - 2.8).abs() < 0.15, "α = {alpha}");
    assert_eq!(r["converged"], true);
    assert_eq!(r["termination"], "converged");
    assert_eq!(r["s_c_over_r"], 0.3);
    assert_eq!(r["s_c_fitted"], false);
    let evaluations = r["evaluations"].as_u64().unwrap();
    assert!((3..=20).contains(&evaluations), "{evaluations}");
    assert_eq!(r["simulations"].as_u64().unwrap(), (evaluations + 1) * 90);
    let t = &r["targets"][0];
    assert_eq!(t["target_particle_weber"], 14.0);
    let (lo, hi) =
        (t["onset_particle_weber_low"].as_f64().unwrap(), t["onset_particle_weber_high"].as_f64().unwrap());
    assert!(lo < hi && lo > 8.0 && hi < 20.0, "{t}");
    // trace.csv: one row per evaluation and the fresh-seed one; the last is the best α again.
    assert_eq!(r["particle_weber"].as_array().map(|w| w.len()), Some(9), "{r}");
    assert!(r.get("we_p").is_none() && t.get("onset_we_p").is_none(), "{r}");
    let mut trace = csv::Reader::from_path(out.join("trace.csv")).unwrap();
    let header = trace.headers().unwrap().clone();
    for col in ["t0_target_particle_weber", "t0_onset_particle_weber", "t0_onset_particle_weber_low"] {
        assert!(header.iter().any(|h| h == col), "{col} not in {header:?}");
    }
    let rows: Vec<csv::StringRecord> = trace.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len() as u64, evaluations + 1);
    assert_eq!(&rows.last().unwrap()[1], "fresh_seeds");
    assert_eq!(rows.last().unwrap()[2].parse::<f64>().unwrap(), alpha);
    // The bracket ends were measured first, α's interval ends.
    assert_eq!(rows[0][2].parse::<f64>().unwrap(), 1.0);
    assert_eq!(rows[1][2].parse::<f64>().unwrap(), 6.0);
    let svg = fs::read_to_string(out.join("convergence.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.matches("class=\"point\"").count() >= 2 * rows.len(),
        "{}",
        &svg[..200]
    );
    // Each evaluation is an ordinary sweep folder.
    assert!(out.join("evaluations/001-t0/manifest.json").is_file());
    assert!(out.join("evaluations/001-t0/results.csv").is_file());
}

#[test]
fn alpha_and_s_c_together_reduce_the_misfit_of_two_targets() {
    let tmp = tempfile::tempdir().unwrap();
    let cal = write(
        tmp.path(),
        "particle_weber = { from = 8.0, to = 32.0, count = 9 }\nseeds = { count = 6 }\nalpha_range = [1.0, 6.0]\n\
         s_c_over_r = 0.2\ns_c_range = [0.05, 0.8]\nalpha_start = 2.0\nmax_evaluations = 8\n\
         [[target]]\nparticle_weber = 14.0\n[[target]]\nparticle_weber = 22.4\nset = { \"liquid.viscosity_pa_s\" = 0.02355 }\n",
    );
    let out = tmp.path().join("cal");
    splashlab()
        .arg("calibrate")
        .arg(&cal)
        .arg("--out")
        .arg(&out)
        .assert()
        // Eight evaluations do not settle a simplex: the command says so, after writing its best.
        .code(1)
        .stderr(contains("did not converge"))
        .stdout(contains("nelder_mead"));
    let r = json(&out.join("calibration.json"));
    assert_eq!(r["status"], "not_converged");
    assert_eq!(r["converged"], false);
    assert_eq!(r["s_c_fitted"], true);
    assert!(r["evaluations"].as_u64().unwrap() <= 8);
    assert_eq!(r["targets"].as_array().unwrap().len(), 2);
    let mut trace = csv::Reader::from_path(out.join("trace.csv")).unwrap();
    let objective: Vec<f64> = trace.records().map(|x| x.unwrap()[4].parse().unwrap()).collect();
    let best = objective[..objective.len() - 1].iter().copied().fold(f64::INFINITY, f64::min);
    assert!(best < objective[0] / 4.0, "misfit {objective:?}");
}

#[test]
fn a_target_outside_the_simulated_range_fails_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cal = write(
        tmp.path(),
        "particle_weber = [2.0, 4.0, 6.0, 8.0]\nseeds = [1]\n[[target]]\nparticle_weber = 14.0\n",
    );
    let out = tmp.path().join("cal");
    splashlab()
        .arg("calibrate")
        .arg(&cal)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("target[0].particle_weber"))
        .stderr(contains("outside the simulated range"));
    assert!(!out.exists());
    assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 2, "nothing written beside the inputs");
}

#[test]
fn bad_calibration_files_are_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = [1]\nalpha_path = \"capillary.alfa\"\n", "alfa"),
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = [1]\nalpha_range = [3.0, 2.0]\n", "alpha_range"),
        ("particle_weber = [8.0, 20.0]\nseeds = [1]\n", "at least 3"),
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = []\n", "no seeds"),
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = [1, 2]\nfresh_seeds = [2]\n", "fresh seeds must be new"),
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = [1]\n[[target]]\nparticle_weber = 14.0\nset = { \"impact.colour\" = 1 }\n", "colour"),
        ("particle_weber = [8.0, 14.0, 20.0]\nseeds = [1]\ntolerance = 1\n", "tolerance"),
    ];
    for (body, expect) in cases {
        let cal = write(tmp.path(), body);
        let out = tmp.path().join("cal");
        splashlab()
            .arg("calibrate")
            .arg(&cal)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(contains(expect));
        assert!(!out.exists(), "{body}");
    }
}

#[test]
fn an_alpha_range_that_does_not_bracket_the_target_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    // α from 4 to 6 puts the onset at 20 to 30: above 14 everywhere.
    let cal = write(
        tmp.path(),
        "particle_weber = { from = 8.0, to = 32.0, count = 7 }\nseeds = [1, 2]\nalpha_range = [4.0, 6.0]\n",
    );
    let out = tmp.path().join("cal");
    splashlab()
        .arg("calibrate")
        .arg(&cal)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("alpha_range"))
        .stderr(contains("widen"));
    assert!(!out.exists());
}

#[test]
fn sweep_onset_measures_one_point() {
    let tmp = tempfile::tempdir().unwrap();
    let cal =
        write(tmp.path(), "particle_weber = { from = 8.0, to = 20.0, count = 9 }\nseeds = { count = 10 }\n");
    let out = tmp.path().join("onset");
    splashlab()
        .args(["sweep", "onset"])
        .arg(&cal)
        .args(["--alpha", "2.0"])
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(contains("onset We_p*"));
    let r = json(&out.join("onset.json"));
    // α = 2 gives We* = 10.
    let (lo, hi) = (
        r["onset"]["particle_weber_low"].as_f64().unwrap(),
        r["onset"]["particle_weber_high"].as_f64().unwrap(),
    );
    assert!(lo < 10.0 && 10.0 < hi, "{r}");
    assert_eq!(r["simulations"], 90);
    let mut points = csv::Reader::from_path(out.join("onset.csv")).unwrap();
    assert_eq!(
        points.headers().unwrap().iter().collect::<Vec<_>>(),
        ["particle_weber", "stokes", "runs", "splashes", "probability"]
    );
    assert_eq!(points.records().count(), 9);
    assert_eq!(r["points"][0]["particle_weber"], 8.0, "{r}");
    assert!(r.get("old_names").is_none(), "{r}");
}

#[test]
fn a_calibration_file_in_the_old_names_still_runs_with_warnings_naming_the_new() {
    let tmp = tempfile::tempdir().unwrap();
    let cal = write(
        tmp.path(),
        "we_p_via = \"surface_tension\"\nwe_p = { from = 8.0, to = 20.0, count = 5 }\nseeds = { count = 4 }\n\
         [[target]]\nwe_p = 14.0\n",
    );
    let out = tmp.path().join("onset");
    splashlab()
        .args(["sweep", "onset"])
        .arg(&cal)
        .args(["--alpha", "2.0"])
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(contains("warning: "))
        .stderr(contains("we_p is an old name: read as particle_weber"))
        .stderr(contains("we_p_via is an old name: read as particle_weber_via"))
        .stderr(contains("target[0].we_p is an old name: read as target[0].particle_weber"));
    let r = json(&out.join("onset.json"));
    assert_eq!(r["old_names"].as_array().map(|n| n.len()), Some(3), "{r}");
    assert_eq!(r["simulations"], 20);
    // One field under both names: refused before any run, naming both.
    let both =
        write(tmp.path(), "we_p = [8.0, 14.0, 20.0]\nparticle_weber = [8.0, 14.0, 20.0]\nseeds = [1]\n");
    let out = tmp.path().join("both");
    for command in [&["sweep", "onset", "--alpha", "2.0"][..], &["calibrate"][..]] {
        splashlab()
            .args(command)
            .arg(&both)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(contains("we_p: is the old name of particle_weber, which the file also gives"));
        assert!(!out.exists());
    }
}

#[test]
fn a_search_that_runs_out_of_evaluations_says_so_and_exits_non_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let cal = write(
        tmp.path(),
        "particle_weber = { from = 8.0, to = 20.0, count = 7 }\nseeds = { first = 1, count = 4 }\nalpha_range = [1.0, 6.0]\n\
         max_evaluations = 3\nalpha_tolerance = 0.0001\n",
    );
    let out = tmp.path().join("cal");
    splashlab()
        .arg("calibrate")
        .arg(&cal)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(1)
        .stderr(contains("did not converge"))
        .stdout(contains("before convergence"));
    let r = json(&out.join("calibration.json"));
    assert_eq!(r["status"], "not_converged");
    assert!(r["alpha"].as_f64().unwrap().is_finite(), "the best α so far is kept: {r}");
}
