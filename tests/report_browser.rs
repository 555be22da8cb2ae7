//! The comparison report end to end: built from small fixture data, opened in headless Chromium,
//! and checked for every plot, series and point drawn, no broken image and no script error.
//! Skips (printing why) when Chromium is absent.

mod common;

use assert_cmd::Command;
use common::browser::{self, PAGE_LIMIT};
use common::*;
use std::path::PathBuf;

fn series<'a>(plot: &'a serde_json::Value, name: &str, origin: &str) -> &'a serde_json::Value {
    plot["series"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"].as_str().unwrap().starts_with(name) && s["origin"] == origin)
        .unwrap_or_else(|| panic!("no series {name} [{origin}] in {}", plot["id"]))
}

#[test]
fn report_opens_in_chromium_with_every_plot_series_and_point() {
    let tmp = tempfile::tempdir().unwrap();
    let outcomes = write_outcomes(tmp.path(), OUTCOMES_HEADER);
    let sweep = write_sweep(tmp.path());
    let analysis = write_analysis(tmp.path());
    let calib = tmp.path().join("calibration.json");
    std::fs::write(&calib, r#"{"alpha": 2.9, "s_c_over_r_p": 0.3, "onset_we_p": 14.2}"#).unwrap();
    let out = tmp.path().join("report");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["compare", "--quiet", "--experiment-origin", "synthetic", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sweep)
        .arg("--analysis")
        .arg(&analysis)
        .arg("--calibration")
        .arg(&calib)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    // Origins on the page: synthetic data are never called measured.
    assert!(html.contains("synthetic-camera analysis"));
    assert!(!html.contains("data-origin=\"measured\""), "synthetic rows labelled measured");
    assert!(html.contains("data-origin=\"simulated\""));
    // Every plotted series has its CSV beside it, and no network references.
    for id in ["state_diagram", "restored_energy", "onset_speed_viscosity", "height"] {
        assert!(out.join(format!("{id}.svg")).is_file() && out.join(format!("{id}.csv")).is_file(), "{id}");
    }
    assert!(
        !html.contains("http://")
            || html.matches("http://").all(|_| html.contains("xmlns=\"http://www.w3.org/2000/svg\""))
    );
    assert!(!html.contains("https://"));

    let Some(bin) = browser::chromium_or_skip("the browser part") else { return };
    let dom = browser::dump_dom(&bin, &out.join("index.html"), None, PAGE_LIMIT);
    // The JSON for programs: hidden from the reader, who sees the table beside it.
    let check = browser::pre_json(&dom, "selfcheck");
    assert_eq!(check["errors"].as_array().unwrap().len(), 0, "script errors: {}", check["errors"]);
    assert_eq!(check["broken_images"], 0, "broken images: {}", check["broken"]);
    assert_eq!(check["images"], Expected::PROBABILITY_PLOTS);
    assert_eq!(check["mismatched_series"], 0);
    // Four main plots and one energy budget per run with a timeseries (two).
    assert_eq!(check["plots"], 6, "{}", check["detail"]);
    let plot = |id: &str| check["detail"].as_array().unwrap().iter().find(|p| p["id"] == id).unwrap().clone();
    for p in check["detail"].as_array().unwrap() {
        assert!(
            p["width"].as_f64().unwrap() > 300.0 && p["height"].as_f64().unwrap() > 150.0,
            "{} not laid out",
            p["id"]
        );
    }
    let syn = "synthetic-camera analysis";
    let sd = plot("state_diagram");
    assert_eq!(series(&sd, "splash", syn)["drawn"], Expected::SPLASH);
    assert_eq!(series(&sd, "no splash", syn)["drawn"], Expected::NO_SPLASH);
    assert_eq!(series(&sd, "bounce", syn)["drawn"], Expected::BOUNCE);
    assert_eq!(series(&sd, "onset", syn)["drawn"], Expected::ONSETS);
    assert_eq!(series(&sd, "splash", "simulated")["drawn"], SIM_SPLASH);
    assert_eq!(series(&sd, "no splash", "simulated")["drawn"], SIM_NO_SPLASH);
    assert_eq!(series(&sd, "onset", "simulated")["drawn"], 1);
    assert_eq!(series(&sd, "We_p = 14", "reference")["drawn"], 2);
    assert_eq!(series(&sd, "bounce bound St = 10φ²", "reference")["drawn"], 2);
    assert_eq!(series(&sd, "bounce bound St = 10φ/", "reference")["drawn"], 2);
    assert_eq!(sd["series"].as_array().unwrap().len(), 10);
    let re = plot("restored_energy");
    assert_eq!(series(&re, "P3 in silicone-oil-1055", syn)["drawn"], 2);
    assert_eq!(series(&re, "simulation, β = 0.5", "simulated")["drawn"], SIM_ENERGY_POINTS_PER_BETA);
    assert_eq!(series(&re, "simulation, β = 1", "simulated")["drawn"], SIM_ENERGY_POINTS_PER_BETA);
    let us = plot("onset_speed_viscosity");
    assert_eq!(series(&us, "P2", syn)["drawn"], 2);
    let h = plot("height");
    assert_eq!(h["series"].as_array().unwrap().len(), 3);
    assert_eq!(series(&h, "analysis_run001", syn)["drawn"], ANALYSIS_ROWS);
    assert_eq!(series(&h, "st0.1", "simulated")["drawn"], TIMESERIES_ROWS);
    let e = plot("energy_st0_1");
    assert_eq!(e["series"].as_array().unwrap().len(), 3);
    assert_eq!(series(&e, "kinetic", "simulated")["drawn"], TIMESERIES_ROWS);
    // The agreement table compares both measured points with both curves.
    assert!(dom.contains("id=\"agreement-summary\""));

    // A screenshot for people, kept under target/.
    let shot_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-browser");
    std::fs::create_dir_all(&shot_dir).unwrap();
    let shot = shot_dir.join("report.png");
    browser::screenshot(&bin, &out.join("index.html"), &shot, (1400, 2000), PAGE_LIMIT);
    // Copy the report beside it for a person to open.
    let keep = shot_dir.join("report");
    let _ = std::fs::remove_dir_all(&keep);
    std::fs::create_dir_all(&keep).unwrap();
    for entry in std::fs::read_dir(&out).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), keep.join(entry.file_name())).unwrap();
    }
    eprintln!("screenshot: {}", shot.display());
}
