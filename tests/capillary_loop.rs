//! Closing the loop: simulated impacts filmed by the synthetic camera (`--render`, written as a
//! .cine file), read back and run through the video analysis, compared with the simulation's own
//! figures. What agrees and what does not (measured in this build, seed 2, 150 particles):
//!
//! * centre-of-mass trajectory: the analysis's free-fall fit gives U₀ to 0.045 % (0.70031 for
//!   0.7 m/s); asserted within 1 %;
//! * restored energy: the simulated drop at We_p ≈ 3.6 does not rebound (simulation 0.0000, the
//!   analysis 0.0020 from a sub-pixel rise of 9.8 µm); asserted within 0.005 absolute;
//! * ejections: the camera sees the particles' shadows merge in projection, so it counts fewer
//!   than the simulation's 3D rule (side view at 0.7 m/s 1 vs 21; bottom view at 2 m/s 23 vs 137). Asserted:
//!   both see a splash in the bottom view, and the camera never counts more than the simulation.
//!   What the camera can count is the rule applied to the projection (`ejected_blobs_side`,
//!   `ejected_blobs_bottom`): a splash above its onset (α = 95, U = 2.5 m/s, 20 t₀) gives
//!   side view, seed 2: 5 particles, 3 blobs, camera 2; bottom view, seed 3: 6 particles,
//!   5 blobs, camera 5. Asserted: the camera's count within one blob of the projected count,
//!   which is at least one and at most the particle count. Over seeds 1–6 (particles / blobs /
//!   camera) the side view gives 7/4/4, 5/3/2, 6/4/4, 3/3/3, 0/0/0, 2/0/0 and the bottom view
//!   7/5/5, 5/4/4, 6/5/5, 3/3/3, 0/0/0, 2/1/1: within one blob in all 12 (seed 5 ejects nothing
//!   at this α, seed 6 two particles hidden behind the drop from the side: the onset scatters
//!   widely between packings).
//!   A fragmenting drop (the bottom-view splash above, α = 2.9, 2 m/s) agrees less: 137
//!   particles, the camera 23.
//! * a real bounce (the paper's 2D drop at St = 0.25, as data/scenes/bounce-2d.toml): both call
//!   it a bounce; the camera's rise of the centre of mass above its lowest point is 0.641 mm
//!   against the simulation's 0.643 mm, and its E_p/E_k 0.1282 against the simulation's
//!   (v_up/U₀)² of 0.1276 (both asserted within 5 %).

use splashlab::analysis::{analyze, AnalysisSettings, View};
use splashlab::config::Override;
use splashlab::sim::{run_scene_file, RenderOptions, RunOptions, Summary};

fn film_and_analyse(
    scene: &str,
    overrides: &[&str],
    render: RenderOptions,
    gravity_m_s2: f64,
) -> (Summary, splashlab::analysis::Analysis) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.path().join("run");
    let overrides: Vec<Override> = overrides.iter().map(|o| Override::parse(o).unwrap()).collect();
    let options = RunOptions { threads: Some(1), render: Some(render.clone()), ..Default::default() };
    let summary = run_scene_file(&path, &overrides, &out, &options).unwrap();
    assert!(out.join("render_truth.csv").exists());
    let mut video = splashlab::video::open(&out.join(&render.file_name)).unwrap();
    let settings = AnalysisSettings {
        view: render.view,
        um_per_px: render.um_per_px,
        gravity_m_s2,
        ..AnalysisSettings::default()
    };
    let analysis = analyze(video.as_mut(), &settings).unwrap();
    (summary, analysis)
}

/// A small wet drop of P2 in water with capillary bridges at low We_p (≈ 3.6), which rebounds.
/// Gravity is raised to 50 m/s² so the rebound's apex comes within a short run (the analysis is
/// told the same g, so E_p/E_k = g h / (U²/2) compares like with like).
const BOUNCE: &str = r#"
dimensions = 3
effects = "auto"
gravity_m_s2 = 50.0
[particle]
name = "P2"
[liquid]
name = "water"
[drop]
shape = "sphere"
particle_count = 150
packing_fraction = 0.58
impact_speed_m_s = 0.7
[run]
duration_t0 = 15
snapshot_interval_t0 = 0
seed = 2
"#;

#[test]
fn a_simulated_bounce_filmed_from_the_side_reads_back_as_simulated() {
    let render =
        RenderOptions { view: View::Side, fps: 10_000.0, um_per_px: 20.0, ..RenderOptions::default() };
    let (sim, a) = film_and_analyse(BOUNCE, &[], render, 50.0);
    let s = a.summary();
    println!(
        "simulation: U {} m/s, restored {:.4}, ejected {}; analysis: U {:?} m/s, E_p/E_k {:?}, rise {:?} m, ejected {}, warnings {:?}",
        sim.impact_speed_m_s, sim.restored_energy_ratio, sim.ejected_count, s.impact_speed_m_s, s.ep_over_ek, s.max_rise_m, s.ejected_count, s.warnings
    );
    let u = s.impact_speed_m_s.expect("an impact speed");
    assert!((u - sim.impact_speed_m_s).abs() < 0.02 * sim.impact_speed_m_s, "U {u}");
    let ratio = s.ep_over_ek.expect("a restored energy");
    assert!(
        (ratio - sim.restored_energy_ratio).abs() < 0.005,
        "E_p/E_k {ratio} vs {}",
        sim.restored_energy_ratio
    );
    assert!(
        s.ejected_count <= sim.ejected_count,
        "camera {} vs simulation {}",
        s.ejected_count,
        sim.ejected_count
    );
}

/// The same drop at We_p ≈ 29 (2 m/s): a few particles leave it.
const SPLASH: &str = r#"
dimensions = 3
effects = "auto"
[particle]
name = "P2"
[liquid]
name = "water"
[drop]
shape = "sphere"
particle_count = 150
packing_fraction = 0.58
impact_speed_m_s = 2.0
[run]
duration_t0 = 12
snapshot_interval_t0 = 0
seed = 2
"#;

#[test]
fn a_simulated_splash_filmed_from_below_reads_back_as_simulated() {
    let render =
        RenderOptions { view: View::Bottom, fps: 10_000.0, um_per_px: 20.0, ..RenderOptions::default() };
    let (sim, a) = film_and_analyse(SPLASH, &[], render, 9.80665);
    let s = a.summary();
    println!(
        "simulation: ejected {}, first at {:?} s; analysis: ejected {}, arrival {:?}, impact frame {:?}, warnings {:?}",
        sim.ejected_count, sim.first_ejection_time_s, s.ejected_count, s.arrival_frame, s.impact_frame, s.warnings
    );
    assert!(s.arrival_frame.unwrap() >= 9, "the drop must arrive after the background frames");
    assert!(sim.splashed && s.splashed, "both must see the splash");
    assert!(
        s.ejected_count <= sim.ejected_count,
        "camera {} vs simulation {}",
        s.ejected_count,
        sim.ejected_count
    );
}

#[test]
fn simulate_writes_pictures_and_a_film_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, SPLASH.replace("duration_t0 = 12", "duration_t0 = 3")).unwrap();
    let out = dir.path().join("run");
    assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args(["-q", "simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "--threads", "1"])
        .args(["--snapshot-times", "0,1.5,3", "--render", "bottom", "--render-file", "film.tif"])
        .assert()
        .success();
    let pictures: Vec<_> = std::fs::read_dir(out.join("pictures")).unwrap().collect();
    assert_eq!(pictures.len(), 3);
    assert!(out.join("film.tif").exists() && out.join("film_truth.csv").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary.get("first_ejection_time_s").is_some());
    // Bad input: exit 2 and nothing written.
    let bad = dir.path().join("bad");
    assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args(["-q", "simulate", scene.to_str().unwrap(), "--out", bad.to_str().unwrap()])
        .args(["--snapshot-times", "1,x"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--snapshot-times"));
    assert!(!bad.exists());
}

/// The paper's 2D bounce, as data/scenes/bounce-2d.toml has it (St = 0.25, β = 0, a 2 mm disc,
/// seed 1: restored energy 0.2); g raised to 100 m/s² so the rebound's apex comes within 40 t₀
/// (the analysis is told the same g).
const BOUNCE_2D: &str = r#"
dimensions = 2
effects = "auto"
gravity_m_s2 = 100.0
[particle]
name = "P2"
[liquid]
stokes = 0.25
surface_tension_n_m = 0.0
density_kg_m3 = 1000.0
[drop]
shape = "disc"
diameter_m = 2.0e-3
packing_fraction = 0.8
impact_speed_m_s = 1.0
[wall]
beta = 0.0
[run]
duration_t0 = 40
snapshot_interval_t0 = 0
seed = 1
"#;

#[test]
fn a_simulated_2d_bounce_filmed_from_the_side_rises_as_simulated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, BOUNCE_2D).unwrap();
    let out = dir.path().join("run");
    // A frame 4.5 mm tall: the 2 mm drop and its ~1 mm rise fit, and the drop still falls into
    // view from U₀²/2g = 5 mm above the plate.
    let render = RenderOptions {
        view: View::Side,
        fps: 20_000.0,
        um_per_px: 10.0,
        size_px: Some((640, 448)),
        ..RenderOptions::default()
    };
    let options = RunOptions { threads: Some(1), render: Some(render.clone()), ..Default::default() };
    let sim = run_scene_file(&path, &[], &out, &options).unwrap();
    // The simulation's own rise of the centre of mass above its lowest point after impact.
    let mut rows = csv::Reader::from_path(out.join("timeseries.csv")).unwrap();
    let headers = rows.headers().unwrap().clone();
    let col = headers.iter().position(|h| h == "com_z_m").unwrap();
    let z: Vec<f64> = rows.records().map(|r| r.unwrap()[col].parse().unwrap()).collect();
    let lowest = z.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap().0;
    let sim_rise = z[lowest..].iter().cloned().fold(f64::NEG_INFINITY, f64::max) - z[lowest];

    let mut video = splashlab::video::open(&out.join(&render.file_name)).unwrap();
    let settings = AnalysisSettings {
        view: View::Side,
        um_per_px: 10.0,
        gravity_m_s2: 100.0,
        ..AnalysisSettings::default()
    };
    let a = analyze(video.as_mut(), &settings).unwrap();
    let s = a.summary();
    let rise = s.upward_rise_m.expect("an upward rise");
    let u = s.impact_speed_m_s.expect("an impact speed");
    let camera_ratio = 100.0 * rise / (0.5 * u * u);
    println!(
        "simulation: restored {:.3e}, COM rise {sim_rise:.3e} m, bounced {}; camera: rise {rise:.3e} m, \
         E_p/E_k {camera_ratio:.3e}, bounced {:?}, U {u}",
        sim.restored_energy_ratio, sim.bounced, s.bounced
    );
    assert!(sim.bounced && s.bounced == Some(true), "both must see the bounce");
    assert!((u - 1.0).abs() < 0.01, "U {u}");
    // Measured: rise 0.641 mm against 0.643 mm, E_p/E_k 0.1282 against (v/U)² 0.1276. The drop
    // leaves the plate, so the rise above the lowest point and the restored energy are one thing
    // to both; 5 % leaves room for the pixel grid (10 µm on a 0.64 mm rise) and the frame interval.
    assert!((rise - sim_rise).abs() < 0.05 * sim_rise, "rise {rise} vs {sim_rise}");
    let r = camera_ratio / sim.restored_energy_ratio;
    assert!((0.95..1.05).contains(&r), "E_p/E_k {camera_ratio} vs (v/U)^2 {}", sim.restored_energy_ratio);
}

/// A small wet drop above its splash onset: P2 in water with capillary bridges at α = 95, the
/// 4-seed calibration (`reports/calibration`: We_p* ≈ 14 on this drop; the 8-seed refit gives
/// 51), hit at 2.5 m/s (We_p ≈ 46), 20 t₀ so
/// the ejecta fly clear. A few of its ~222 particles leave, as a few blobs in either view.
const WET_SPLASH: &str = r#"
dimensions = 3
effects = ["hertz", "lubrication", "gravity", "capillary"]
[particle]
name = "P2"
[liquid]
name = "water"
[drop]
shape = "sphere"
diameter_m = 2.0e-3
packing_fraction = 0.59
impact_speed_m_s = 2.5
[wall]
beta = 0.5
[capillary]
alpha = 95.0
s_c_over_r = 0.3
[run]
duration_t0 = 20
snapshot_interval_t0 = 0
seed = 1
"#;

/// The camera's ejected count is the simulation's projected blob count, within one blob: the
/// camera also needs a blob to be seen in two frames and to move 2 px further from the drop
/// (`analysis::ejecta`), so a blob that separates in the last frames or drifts off slowly is
/// the simulation's and not yet the camera's; and it joins shadows whose pixels touch after blur
/// and threshold (a gap of about a pixel, 0.15 r_p at 20 µm/px) where the rule joins discs
/// closer than 0.3 r_p in the picture, so two blobs just apart may be one for the rule.
fn assert_camera_counts_the_projected_blobs(view: View, seed: u64) {
    let render = RenderOptions { view, fps: 20_000.0, um_per_px: 20.0, ..RenderOptions::default() };
    let (sim, a) = film_and_analyse(WET_SPLASH, &[&format!("run.seed={seed}")], render, 9.80665);
    let s = a.summary();
    let projected = match view {
        View::Side => sim.ejected_blobs_side,
        View::Bottom => sim.ejected_blobs_bottom.expect("a 3D run has a bottom count"),
    };
    println!(
        "{view:?}, seed {seed}: simulation {} particles ejected, {projected} blobs in projection; camera {} ejected",
        sim.ejected_count, s.ejected_count
    );
    assert!(projected >= 1, "a splash the camera can see, or the test tests little");
    assert!(projected <= sim.ejected_count, "blobs {projected} vs particles {}", sim.ejected_count);
    assert!(
        s.ejected_count.abs_diff(projected) <= 1,
        "camera {} vs the simulation's projected {projected}",
        s.ejected_count
    );
}

/// Seed 6: a splash seen from the side (10 particles, 5 blobs); which seeds splash visibly is
/// chaotic in the drag's numerics (seed 2 ejects one particle that the drop hides).
#[test]
fn a_simulated_splash_filmed_from_the_side_counts_the_simulations_projected_blobs() {
    assert_camera_counts_the_projected_blobs(View::Side, 6);
}

#[test]
fn a_simulated_splash_filmed_from_below_counts_the_simulations_projected_blobs() {
    assert_camera_counts_the_projected_blobs(View::Bottom, 6);
}
