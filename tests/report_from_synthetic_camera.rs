//! The chain the report is for, on the synthetic camera: videos with known truth → the analysis
//! library → an outcomes table (origin `synthetic`) → `splashlab compare`. Checks that the page
//! never calls these data measured, and that the onset and the restored energy it shows are the
//! synthetic truth's. The simulated side is the small fixture sweep of `common` (there is no
//! `simulate` command on this branch yet).

mod common;

use assert_cmd::Command;
use splashlab::analysis::{analyze, AnalysisSettings, View};
use splashlab::materials::Materials;
use splashlab::physics;
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use std::fmt::Write as _;

fn camera(width: u32, seed: u64) -> SynthCamera {
    SynthCamera { fps: 3000.0, seed, ..SynthCamera::new(View::Side, width, 240) }
}

#[test]
fn report_from_analysed_synthetic_videos_shows_their_truth_labelled_synthetic() {
    let tmp = tempfile::tempdir().unwrap();
    let m = Materials::builtin();
    let mut csv = String::from(common::OUTCOMES_HEADER);
    csv.push_str(",origin\n");
    let mut seed = 100;
    let mut add_run = |particle: &str,
                       liquid: &str,
                       drop: BallisticDrop,
                       width: u32,
                       keep_frames: bool|
     -> f64 {
        seed += 1;
        let cam = camera(width, seed);
        let mut video = drop.video(&cam);
        let settings =
            AnalysisSettings { view: View::Side, um_per_px: cam.um_per_px, ..AnalysisSettings::default() };
        let a = analyze(&mut video, &settings).unwrap();
        let s = a.summary();
        let (p, l) = (m.particles[particle].clone(), m.liquids[liquid].clone());
        let u = s.impact_speed_m_s.expect("a side view measures U");
        let f = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
        let _ = writeln!(
            csv,
            "syn{seed},syn{seed}.tif,{particle},{liquid},{},{},{},{},{u},{},{},{},{},{},{},{},{},ok,,synthetic",
            p.radius_m,
            p.density_kg_m3,
            l.viscosity_pa_s,
            l.surface_tension_n_m,
            f(s.impact_speed_err_m_s),
            physics::particle_weber(p.density_kg_m3, p.radius_m, u, l.surface_tension_n_m),
            physics::stokes(p.density_kg_m3, p.radius_m, u, l.viscosity_pa_s),
            s.splashed,
            s.ejected_count,
            s.bounced.map(|b| b.to_string()).unwrap_or_default(),
            f(s.ep_over_ek),
            f(s.max_rise_m),
        );
        if keep_frames {
            let dir = tmp.path().join(format!("syn{seed}"));
            std::fs::create_dir_all(&dir).unwrap();
            let mut t = String::from("time_s,height_m\n");
            for r in &a.frames {
                if let Some(h) = a.height_m(r) {
                    let _ = writeln!(t, "{},{h}", r.time_s);
                }
            }
            std::fs::write(dir.join("frames.csv"), t).unwrap();
            // As `analyze` writes it: the report puts the run's h(t) on its impact's clock.
            std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
        }
        u
    };
    // Bounces of P3 in 1055 mPa·s oil at 0.5 m/s: E_p/E_k = e², so 0.09 and 0.1225.
    let bounce = |e: f64| BallisticDrop {
        impact_speed_m_s: 0.5,
        frames_after_impact: 56,
        outcome: ImpactOutcome::Bounce { restitution: e },
        ..BallisticDrop::default()
    };
    add_run("P3", "silicone-oil-1055", bounce(0.3), 120, true);
    add_run("P3", "silicone-oil-1055", bounce(0.35), 120, false);
    // P2 in water: no splash at 1.0 m/s, mixed at 1.3, always at 1.6.
    let stick = |u: f64| BallisticDrop {
        impact_speed_m_s: u,
        frames_after_impact: 14,
        outcome: ImpactOutcome::Stick { final_height_fraction: 0.6, spreading_time_s: 2e-3 },
        ..BallisticDrop::default()
    };
    let splash = |u: f64| BallisticDrop {
        outcome: ImpactOutcome::Splash {
            final_height_fraction: 0.6,
            spreading_time_s: 2e-3,
            ejections: vec![
                Ejection { speed_m_s: 0.6, angle_deg: 40.0, radius_px: 1.5 },
                Ejection { speed_m_s: 0.8, angle_deg: 145.0, radius_px: 2.0 },
            ],
        },
        ..stick(u)
    };
    let mut speeds = vec![];
    for d in [stick(1.0), stick(1.0), stick(1.3), splash(1.3), splash(1.6), splash(1.6)] {
        speeds.push(add_run("P2", "water", d, 220, false));
    }
    let outcomes = tmp.path().join("outcomes.csv");
    std::fs::write(&outcomes, &csv).unwrap();
    let sweep = common::write_sweep(tmp.path());
    let analysis_dir = tmp.path().join("syn101");
    let out = tmp.path().join("report");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["compare", "--quiet", "--experiment"])
        .arg(&outcomes)
        .arg("--simulation")
        .arg(&sweep)
        .arg("--analysis")
        .arg(&analysis_dir)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("synthetic-camera analysis"));
    assert!(!html.contains("data-origin=\"measured\""), "synthetic data shown as measured");
    // The onset bracket: from the slowest never-splashing level to the fastest always-splashing.
    let state = std::fs::read_to_string(out.join("state_diagram.csv")).unwrap();
    let onset = state.lines().find(|l| l.starts_with("onset (bracket),synthetic-camera analysis")).unwrap();
    let cells: Vec<f64> = onset.split(',').skip(2).take(6).map(|c| c.parse().unwrap()).collect();
    let p2 = &m.particles["P2"];
    let we = |u: f64| physics::particle_weber(p2.density_kg_m3, p2.radius_m, u, 0.072);
    let (u_lo, u_hi) = ((speeds[0] + speeds[1]) / 2.0, (speeds[4] + speeds[5]) / 2.0);
    assert!((cells[4] / we(u_lo) - 1.0).abs() < 1e-9, "{onset} vs U_low {u_lo}");
    assert!((cells[5] / we(u_hi) - 1.0).abs() < 1e-9, "{onset} vs U_high {u_hi}");
    assert!((u_lo / 1.0 - 1.0).abs() < 0.01 && (u_hi / 1.6 - 1.0).abs() < 0.01);
    // The restored energy shown is the truth's mean, within the analysis's accuracy.
    let mut rdr = csv::Reader::from_path(out.join("restored_energy.csv")).unwrap();
    let row = rdr
        .records()
        .map(|r| r.unwrap())
        .find(|r| r[0].starts_with("P3 in silicone-oil-1055"))
        .expect("the P3 restored-energy series");
    assert_eq!(&row[1], "synthetic-camera analysis");
    let mean: f64 = row[3].parse().unwrap();
    let truth = (0.09 + 0.1225) / 2.0;
    assert!((mean / truth - 1.0).abs() < 0.05, "E_p/E_k {mean} vs {truth}: {row:?}");
    // h(t) of the analysed run is drawn, labelled synthetic.
    let height = std::fs::read_to_string(out.join("height.csv")).unwrap();
    let rows: Vec<&str> =
        height.lines().filter(|l| l.starts_with("syn101,synthetic-camera analysis,")).collect();
    assert!(!rows.is_empty(), "the analysed run's h(t), on its impact's clock: {height}");
    // Frames before the impact come before the clock's zero.
    assert!(rows.iter().any(|l| l
        .split(',')
        .nth(2)
        .and_then(|t| t.parse::<f64>().ok())
        .is_some_and(|t| t < 0.0)));
}
