//! Impacts too fast (or contacts too soft) for the contact law: the time step follows the fastest
//! closing speed the scene can reach (gravity's gain over the drop's fall included) and resolves
//! the Hertz peak overlap of such a fall; a contact beyond Hertz's range (0.1 r_p) is a warning
//! in `summary.json` and on stderr, and a particle passing into its neighbour or through the wall
//! stops the run with an error and nothing written, in `simulate` as in a sweep's case.

use assert_cmd::Command;
use predicates::prelude::*;
use splashlab::physics::{hertz_contact_time_s, hertz_peak_overlap_m, hertz_stiffness, sphere_mass_kg};
use splashlab::sim::overlap_limits::{closing_speed_m_s, drop_height_m, fastest_fall_speed_m_s};
use splashlab::sim::scene::scene_from_toml;
use std::path::Path;

/// A 2D disc of P2 (2 mm, St = 10, no surface tension) at `speed` m/s with gravity `g` (m/s²),
/// E = `youngs` Pa, over `t0` t₀.
fn disc(speed: f64, g: f64, youngs: f64, t0: f64) -> String {
    format!(
        r#"
dimensions = 2
effects = "auto"
gravity_m_s2 = {g}
[particle]
name = "P2"
youngs_modulus_pa = {youngs}
[liquid]
stokes = 10.0
surface_tension_n_m = 0.0
[drop]
shape = "disc"
diameter_m = 2.0e-3
packing_fraction = 0.8
impact_speed_m_s = {speed}
[run]
duration_t0 = {t0}
snapshot_interval_t0 = 0
"#
    )
}

/// One dry P2 sphere (Hertz and gravity only: no dashpot) at 1 m/s, `gap` radii above the wall.
fn falling_sphere(gap: f64) -> String {
    format!(
        r#"
dimensions = 3
effects = ["hertz", "gravity"]
gravity_m_s2 = 9.81
[particle]
name = "P2"
[drop]
shape = "single"
impact_speed_m_s = 1.0
initial_gap_over_radius = {gap}
[run]
duration_t0 = 1
"#
    )
}

/// One dry P2 sphere set down at 3 mm/s on the wall with E = `youngs` Pa, under gravity: at
/// 5 Pa its weight alone presses it 2.2 radii deep, at 100 Pa 0.3 radii, at 2 kPa 0.04 radii. The
/// impact itself is slow enough for `check` (its peak overlap at the closing speed is below the
/// 0.5 r_p refused), so only the run can see the weight push it through.
fn resting_sphere(youngs: f64) -> String {
    format!(
        r#"
dimensions = 3
effects = "auto"
gravity_m_s2 = 9.81
[particle]
name = "P2"
youngs_modulus_pa = {youngs}
[drop]
shape = "single"
impact_speed_m_s = 0.003
initial_gap_over_radius = 0.0
[run]
duration_t0 = 2
snapshot_interval_t0 = 0
"#
    )
}

/// The step is the contact time at closing × √(U₀² + 2 g H) over the steps per contact, H the
/// farthest a particle falls to the wall (from the lowest point of the drop's highest particle);
/// without gravity U₀ alone.
#[test]
fn time_step_follows_the_fastest_fall_speed() {
    let text = |g: f64| disc(0.05, g, 50e6, 4.0).replace("[run]", "initial_gap_over_radius = 40.0\n[run]");
    let with = scene_from_toml(&text(9.81), &[]).unwrap();
    let without = scene_from_toml(&text(0.0), &[]).unwrap();
    assert_eq!(fastest_fall_speed_m_s(&without), 0.05);
    // The highest particle's lowest point: the 40 radii of 138 µm of the gap plus the 2 mm disc
    // less a particle's diameter, 7.3 mm; at 9.81 m/s² 0.38 m/s, 7.6 times U₀.
    let fall = (0.05f64.powi(2) + 2.0 * 9.81 * (40.0 * 138e-6 + 2.0e-3 - 2.0 * 138e-6)).sqrt();
    let fastest = fastest_fall_speed_m_s(&with);
    assert!((fastest / fall - 1.0).abs() < 1e-12, "fastest {fastest} m/s, the fall gives {fall}");
    let r = with.particle.min_radius_m();
    let m = sphere_mass_kg(r, with.particle.density_kg_m3);
    let v = closing_speed_m_s(&with);
    assert_eq!(v, fastest * with.numerics.closing_speed_over_impact_speed);
    let e = with.particle.youngs_modulus_pa;
    let tc = hertz_contact_time_s(0.5 * m, v, hertz_stiffness(e, 0.5 * r)).min(hertz_contact_time_s(
        m,
        v,
        hertz_stiffness(e, r),
    ));
    let want = tc / with.numerics.steps_per_contact;
    assert!((with.dt_s / want - 1.0).abs() < 1e-12, "dt {} vs {want}", with.dt_s);
    // The contact time scales as v^(-1/5): gravity's gain shortens the step.
    let ratio = without.dt_s / with.dt_s;
    let expected = (fastest / 0.05).powf(0.2);
    assert!((ratio / expected - 1.0).abs() < 1e-9, "ratio {ratio} vs {expected}");
}

/// A drop given by its particle count is as high as one given by the diameter that holds as
/// many: a sphere, a disc and a syringe drop (round bottom, cylinder and tip).
#[test]
fn a_drop_by_count_is_as_high_as_by_diameter() {
    let sphere = "dimensions = 3\n[particle]\nname = \"P2\"\n[drop]\nshape = \"sphere\"\nSIZE\nimpact_speed_m_s = 1.0\n";
    let disc = sphere.replace("3", "2").replace("sphere", "disc");
    let syringe = sphere.replace("sphere", "syringe") + "cylinder_height_m = 3.0e-3\n";
    for (text, diameter, height) in
        [(sphere.to_string(), 2.0e-3, 2.0e-3), (disc, 2.0e-3, 2.0e-3), (syringe, 2.0e-3, 5.0e-3)]
    {
        let by_diameter =
            scene_from_toml(&text.replace("SIZE", &format!("diameter_m = {diameter}")), &[]).unwrap();
        assert!((drop_height_m(&by_diameter) / height - 1.0).abs() < 1e-12, "{text}");
        let n = splashlab::sim::packing::expected_count(&by_diameter);
        let by_count = scene_from_toml(&text.replace("SIZE", &format!("particle_count = {n}")), &[]).unwrap();
        let h = drop_height_m(&by_count);
        // The count is rounded: within a particle's share of the height.
        assert!((h / height - 1.0).abs() < 2e-3, "{n} particles: {h} m against {height} m\n{text}");
    }
}

/// A 1 m/s sphere falling 300 radii (4.1 cm) meets the wall at 1.35 m/s; stepped at the scene's
/// step, its deepest overlap is the Hertz closed form at that speed (MODEL.md, with the weight's
/// work over the overlap) to 0.2 %, while the closed form at U₀ alone is 27 % shallower.
#[test]
fn the_step_resolves_a_fall_with_gravity_to_the_hertz_peak_overlap() {
    let scene = scene_from_toml(&falling_sphere(300.0), &[]).unwrap();
    let (mut sim, _) = splashlab::sim::run::start(&scene).unwrap();
    let r = scene.particle.radius_m;
    let m = sphere_mass_kg(r, scene.particle.density_kg_m3);
    let k = hertz_stiffness(scene.particle.youngs_modulus_pa, r);
    let (g, h) = (9.81, 300.0 * r);
    let v = (1.0f64 + 2.0 * g * h).sqrt();
    assert!((fastest_fall_speed_m_s(&scene) / v - 1.0).abs() < 1e-12);
    // ½ m v² + m g δ = (2/5) K δ^{5/2}, from the weight-free δ by fixed point.
    let mut closed = hertz_peak_overlap_m(m, v, k);
    for _ in 0..20 {
        closed = (2.5 * (0.5 * m * v * v + m * g * closed) / k).powf(0.4);
    }
    let mut deepest = 0.0_f64;
    let mut met_speed = None;
    while sim.steps < 10_000_000 {
        sim.step();
        let z = sim.particles.position_m[0].z;
        if z < r {
            met_speed.get_or_insert(-sim.particles.velocity_m_s[0].z);
            deepest = deepest.max(r - z);
        }
        if sim.particles.velocity_m_s[0].z > 0.0 && z > r {
            break;
        }
    }
    let met = met_speed.expect("the sphere reached the wall");
    assert!((met / v - 1.0).abs() < 2e-3, "met the wall at {met} m/s, the free fall gives {v}");
    let err = deepest / closed - 1.0;
    println!(
        "fall of 300 r_p at 1 m/s: dt = {:.4e} s, peak overlap {:.6e} m = {:.5} r_p, closed form {:.6e} m \
         (error {err:.2e}); at U0 alone {:.6e} m",
        scene.dt_s,
        deepest,
        deepest / r,
        closed,
        hertz_peak_overlap_m(m, 1.0, k)
    );
    assert!(err.abs() < 2e-3, "peak overlap {deepest} m against the closed form {closed} m");
    assert!(deepest > 1.2 * hertz_peak_overlap_m(m, 1.0, k), "the fall's gain is what the test sees");
}

fn splashlab(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("splashlab").unwrap();
    c.current_dir(dir);
    c
}

/// Run `simulate` on `text` into `dir/run`.
fn simulate(dir: &Path, text: &str) -> assert_cmd::assert::Assert {
    let path = dir.join("s.toml");
    std::fs::write(&path, text).unwrap();
    splashlab(dir)
        .args(["simulate", path.to_str().unwrap(), "--out", "run", "--threads", "1", "--quiet"])
        .assert()
}

/// A 50 m/s impact overlaps beyond Hertz's 0.1 r_p (about 0.23 r_p at E = 1 GPa) but not
/// through: the run finishes with `"status": "warnings"`, the overlap named in words on stderr
/// and in `summary.json`, and a rebound that is a rebound.
#[test]
fn overlap_beyond_hertz_range_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let out = simulate(dir.path(), &disc(50.0, 9.81, 1e9, 20.0)).success();
    let stderr = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    println!("{stderr}");
    assert!(
        stderr.contains("warning: a contact overlapped ")
            && stderr.contains("beyond the 10.0 % up to which the Hertz law holds"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("run/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "warnings", "{summary}");
    let warnings = summary["warnings"].as_array().unwrap();
    let w =
        warnings.iter().filter_map(|w| w.as_str()).find(|w| w.contains("Hertz law")).expect("the warning");
    // "a contact overlapped 23.4 % of a radius": between the law's range and a radius.
    let percent: f64 = w["a contact overlapped ".len()..].split(' ').next().unwrap().parse().unwrap();
    assert!(percent > 10.0 && percent < 100.0, "{w}");
    assert!(summary["restored_energy_ratio"].as_f64().unwrap() < 0.5, "{summary}");
}

/// Contacts far softer than the scene's checks assumed (E cut 10⁶-fold past them, the step kept,
/// no wall drag and little liquid) let the discs sink through the wall: the run stops with an
/// error that says so instead of reporting a bounce.
#[test]
fn passing_through_the_wall_is_an_error() {
    let text = disc(5.0, 9.81, 50e6, 10.0).replace("stokes = 10.0", "stokes = 1e4") + "[wall]\nbeta = 0.0\n";
    let mut s = scene_from_toml(&text, &[]).unwrap();
    s.particle.youngs_modulus_pa *= 1e-6;
    s.duration_s *= 3.0;
    let options = splashlab::sim::RunOptions { threads: Some(1), ..Default::default() };
    match splashlab::sim::simulate(&s, &options) {
        Ok(o) => panic!(
            "the run finished: restored {}, largest overlap {}",
            o.summary.restored_energy_ratio,
            o.timeseries.iter().map(|r| r.max_overlap_over_radius).fold(0.0, f64::max)
        ),
        Err(e) => {
            let text = e.to_string();
            println!("{text}");
            assert!(
                text.contains("with the wall overlapped more than a whole radius")
                    && text.contains("through the wall"),
                "{text}"
            );
            assert!(!e.is_bad_input(), "a failure of the run, exit status 1: {text}");
        }
    }
}

/// A sphere too soft to bear its own weight sinks through the wall: `simulate` exits 1 naming
/// the overlap and leaves no output folder (the staged folder is not committed), and an earlier
/// run's folder is left as it was.
#[test]
fn simulate_stops_and_writes_nothing_when_a_particle_passes_through() {
    let dir = tempfile::tempdir().unwrap();
    simulate(dir.path(), &resting_sphere(5.0)).code(1).stderr(
        predicate::str::contains("more than a whole radius").and(predicate::str::contains("with the wall")),
    );
    assert!(!dir.path().join("run").exists(), "a failed run left an output folder");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "s.toml")
        .collect();
    assert!(leftovers.is_empty(), "staging left behind: {leftovers:?}");
    simulate(dir.path(), &resting_sphere(2000.0)).success();
    let before = std::fs::read(dir.path().join("run/summary.json")).unwrap();
    simulate(dir.path(), &resting_sphere(5.0)).code(1);
    assert_eq!(std::fs::read(dir.path().join("run/summary.json")).unwrap(), before);
}

/// A sweep over E with one case that passes through: that case is a failed case with the reason
/// (`cases/ID/failed.json`, and `sweep collect` names it), the others finish (one with the
/// overlap warning), and results.csv holds no row for it, so it counts neither as bounced nor as
/// splashed.
#[test]
fn a_sweep_reports_a_case_that_passed_through_as_failed() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("scene.toml"), resting_sphere(2000.0)).unwrap();
    std::fs::write(
        d.join("sweep.toml"),
        "scene = \"scene.toml\"\nseeds = [1]\n[grid]\n\"particle.youngs_modulus_pa\" = [5.0, 100.0, 2000.0]\n",
    )
    .unwrap();
    splashlab(d).args(["sweep", "plan", "sweep.toml", "--out", "out"]).assert().success();
    let run = splashlab(d).args(["sweep", "run", "out"]).output().unwrap();
    let run_err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(!run.status.success(), "a failed case fails the run's exit status: {run_err}");
    assert!(run_err.contains("1 of 3 cases failed"), "{run_err}");
    let cases = d.join("out/cases");
    let mut failed = Vec::new();
    let mut finished = Vec::new();
    for e in std::fs::read_dir(&cases).unwrap() {
        let case = e.unwrap().path();
        if case.file_name().unwrap().to_string_lossy().starts_with('.') {
            continue;
        }
        if case.join("failed.json").is_file() {
            failed.push(std::fs::read_to_string(case.join("failed.json")).unwrap());
        } else {
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(case.join("summary.json")).unwrap()).unwrap();
            finished.push(s);
        }
    }
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert!(failed[0].contains("more than a whole radius"), "{}", failed[0]);
    assert_eq!(finished.len(), 2);
    let statuses: Vec<&str> = finished.iter().map(|s| s["status"].as_str().unwrap()).collect();
    assert!(statuses.contains(&"warnings") && statuses.contains(&"ok"), "{statuses:?}");
    let collect = splashlab(d).args(["sweep", "collect", "out"]).output().unwrap();
    let collect_err = String::from_utf8_lossy(&collect.stderr).into_owned();
    assert!(!collect.status.success());
    assert!(collect_err.contains("failed: ") && collect_err.contains("through the wall"), "{collect_err}");
    let mut r = csv::Reader::from_path(d.join("out/results.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let e_col = header.iter().position(|h| h == "particle.youngs_modulus_pa").unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let es: Vec<f64> = rows.iter().map(|row| row[e_col].parse().unwrap()).collect();
    assert_eq!(rows.len(), 2, "{es:?}");
    assert!(!es.contains(&5.0), "the failed case has a result row: {es:?}");
}
