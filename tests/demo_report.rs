//! The committed demo report (`reports/demo/`) is what `splashlab demo` writes, apart from the
//! files git ignores there (`timings.json`, the one file with wall times, and the films), so that
//! running the demo again and again leaves `git status` clean; and it passes the report's browser
//! self-check in headless Chromium (skipped, printing why, when Chromium is absent).

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

mod common;
use common::browser;

/// The films and their truth tables: megabytes each, written by the demo but not committed.
fn is_film(rel: &str) -> bool {
    rel.starts_with("inputs/render/") && (rel.ends_with("/render.cine") || rel.ends_with("/render_truth.csv"))
}

fn committed() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("reports/demo")
}

/// Every file under `dir` by relative path, but those git ignores in `reports/demo/`.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                if rel != "timings.json" && !is_film(&rel) {
                    out.insert(rel, std::fs::read(&p).unwrap());
                }
            }
        }
    }
    out
}

/// `git` with `args` in `dir`; `None` when git cannot be run there.
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["-c", "user.name=splashlab-test", "-c", "user.email=test@splashlab.invalid"])
        .args(args)
        .current_dir(dir)
        .output()
        .ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A git repository in `root` holding what this checkout tracks under `reports/demo/` and its
/// `.gitignore`, committed: the state of a fresh clone, for `git status` to compare against.
/// Why not, when git or the checkout's file list is not at hand.
fn fresh_clone_of_the_report(root: &Path) -> Result<(), String> {
    let crate_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let tracked = git(&crate_dir, &["ls-files", "-z", "reports/demo", ".gitignore"])
        .ok_or("git ls-files failed: no git, or not a git checkout")?;
    for rel in tracked.split('\0').filter(|r| !r.is_empty()) {
        let dest = root.join(rel);
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(crate_dir.join(rel), &dest).unwrap();
    }
    for args in [&["init", "-q"][..], &["add", "-A"], &["commit", "-q", "-m", "report"]] {
        git(root, args).ok_or_else(|| format!("git {} failed in {}", args.join(" "), root.display()))?;
    }
    Ok(())
}

#[test]
fn committed_demo_report_is_what_the_demo_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let clone = match fresh_clone_of_the_report(tmp.path()) {
        Ok(()) => Some(tmp.path()),
        Err(why) => {
            eprintln!("SKIPPED the git status check: {why}");
            None
        }
    };
    let out = tmp.path().join("reports/demo");
    // Twice into the same folder, as a user reruns it: each run leaves the report as committed.
    let mut got = BTreeMap::new();
    for run in 1..=2 {
        let assert =
            Command::cargo_bin("splashlab").unwrap().args(["demo", "--quiet", "--out"]).arg(&out).assert();
        let stdout = String::from_utf8(assert.success().get_output().stdout.clone()).unwrap();
        assert!(stdout.contains("index.html"), "prints where the report is: {stdout}");
        assert!(out.join("timings.json").is_file());
        let want;
        (got, want) = (files(&out), files(&committed()));
        let names = |m: &BTreeMap<String, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
        assert_eq!(
            names(&got),
            names(&want),
            "run {run}: the demo writes other files than reports/demo holds"
        );
        for (name, bytes) in &got {
            assert!(
                bytes == &want[name],
                "run {run}: {name} differs from the committed reports/demo/{name}: rerun `cargo run --release -- demo` and commit"
            );
        }
        if let Some(clone) = clone {
            let status = git(clone, &["status", "--porcelain", "--", "reports"]).unwrap();
            assert!(status.is_empty(), "run {run} of the demo leaves git status unclean:\n{status}");
        }
    }
    // Missing stages are stated, never faked.
    let html = String::from_utf8(got["index.html"].clone()).unwrap();
    assert!(html.contains("id=\"demo-stages\""));
    for stage in ["analysis", "onsets", "simulation", "sweep", "render", "compare"] {
        assert!(html.contains(&format!("data-stage=\"{stage}\" data-status=\"done\"")), "{stage}");
    }
    // The splash, the spread and the bounce were filmed as .cine videos that the analysis read
    // back: the videos exist (not committed), and their analysis is on the page beside the
    // simulation's figures, one row and one centre-of-mass plot per film.
    for run in splashlab::study::demo_sim::FILMED {
        let film = out.join("inputs/render").join(run).join("render.cine");
        let video = splashlab::video::open(&film).unwrap_or_else(|e| panic!("{run}: {e}"));
        assert!(video.info().frame_count > 50, "{run}: {} frames", video.info().frame_count);
        let analysed: serde_json::Value =
            serde_json::from_slice(&got[&format!("inputs/render/{run}/summary.json")]).unwrap();
        assert!(analysed["impact_speed_m_s"].as_f64().is_some(), "{run}: {analysed}");
        assert!(html.contains(&format!("<tr data-film=\"{run}\">")), "{run} not in the film table");
        assert!(got.contains_key(&format!("film_{}.svg", run.replace('.', "_"))), "{run}: no plot");
    }
    // The calibration ran: either it gave α, or it refused and the page says why.
    let result: serde_json::Value = serde_json::from_slice(&got["inputs/calibration/result.json"]).unwrap();
    assert!(result["evaluations"].as_array().unwrap().len() >= 2, "{result}");
    if result["refused"] == true {
        assert!(html.contains("data-stage=\"calibration\" data-status=\"refused\""));
        assert!(html.contains("The calibration refused") && html.contains("alpha_range"));
    } else {
        assert!(html.contains("data-stage=\"calibration\" data-status=\"done\""));
        assert!(result["alpha"].as_f64().is_some(), "{result}");
    }
    // The simulated runs reach the page: restored energy over St at two wall drags, and the
    // energy budgets of the chosen runs; the sweep's cases each have a summary.
    let restored = String::from_utf8(got["restored_energy.csv"].clone()).unwrap();
    for beta in splashlab::study::demo_sim::BETAS_2D {
        let beta = format!("β = {beta}\"");
        let rows = restored.lines().filter(|l| l.contains(&beta)).count();
        assert_eq!(rows, splashlab::study::demo_sim::STOKES_2D.len(), "{beta}: {restored}");
    }
    for run in splashlab::study::demo::SHOWN_RUNS {
        let run = run.replace('.', "_");
        assert!(got.contains_key(&format!("energy_{run}.svg")), "energy budget of {run}");
    }
    let sweep_cases =
        got.keys().filter(|k| k.starts_with("inputs/sweep/cases/") && k.ends_with("/summary.json"));
    assert_eq!(sweep_cases.count(), 4);
    assert!(got.contains_key("inputs/sweep/results.csv"));
    // No snapshots in the output.
    assert!(!got.keys().any(|k| k.ends_with(".vtp") || k.ends_with(".pvd")));
    assert!(!html.contains(tmp.path().to_str().unwrap()), "an absolute path on the page");
}

#[test]
fn committed_demo_report_passes_the_browser_selfcheck() {
    let index = committed().join("index.html");
    let Some(bin) = browser::chromium_or_skip("the browser self-check") else { return };
    let dom = browser::dump_dom(&bin, &index, None, browser::PAGE_LIMIT);
    // The JSON for programs: hidden from the reader, who sees the table beside it.
    let check = browser::pre_json(&dom, "selfcheck");
    assert_eq!(check["errors"].as_array().unwrap().len(), 0, "script errors: {}", check["errors"]);
    assert_eq!(check["broken_images"], 0, "broken images: {}", check["broken"]);
    assert_eq!(check["mismatched_series"], 0);
    assert!(check["plots"].as_u64().unwrap() >= 4, "{}", check["detail"]);
    for p in check["detail"].as_array().unwrap() {
        assert!(p["width"].as_f64().unwrap() > 300.0, "{} not laid out", p["id"]);
    }
    // The state diagram carries the analysed synthetic runs.
    let sd = check["detail"].as_array().unwrap().iter().find(|p| p["id"] == "state_diagram").unwrap();
    let drawn: u64 = sd["series"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["origin"] == "synthetic-camera analysis")
        .map(|s| s["drawn"].as_u64().unwrap())
        .sum();
    assert!(drawn >= 15, "{}", sd);
}
