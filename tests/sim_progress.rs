//! A run reports its progress to the caller's callback, which can stop it: the run then ends
//! with `Error::Interrupted` and writes nothing.

use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{run_scene_file_with_progress, simulate_with_progress, Progress, RunOptions};
use splashlab::Error;
use std::ops::ControlFlow;

const SCENE: &str = r#"
dimensions = 3
effects = ["hertz", "gravity", "dry_restitution"]
[particle]
name = "P2"
[drop]
shape = "sphere"
particle_count = 60
packing_fraction = 0.55
impact_speed_m_s = 1.0
[run]
duration_t0 = 3
snapshot_interval_t0 = 0.5
seed = 3
"#;

fn options() -> RunOptions {
    RunOptions { threads: Some(1), ..Default::default() }
}

#[test]
fn every_report_in_order_and_the_last_at_the_end() {
    let scene = scene_from_toml(SCENE, &[]).unwrap();
    let mut seen = Vec::new();
    let out = simulate_with_progress(&scene, &options(), &mut |p| {
        seen.push(*p);
        ControlFlow::Continue(())
    })
    .unwrap();
    let steps = out.summary.steps;
    assert!(steps > 256, "the scene should take a few progress intervals: {steps} steps");
    assert!(
        matches!(seen[0], Progress::Packing { expected_particles } if expected_particles > 0),
        "{seen:?}"
    );
    assert_eq!(seen[1], Progress::Stepping { step: 0, steps });
    assert_eq!(*seen.last().unwrap(), Progress::Stepping { step: steps, steps });
    let stepped: Vec<u64> = seen[1..]
        .iter()
        .map(|p| match p {
            Progress::Stepping { step, .. } => *step,
            other => panic!("{other:?} after the set-up"),
        })
        .collect();
    assert!(stepped.windows(2).all(|w| w[0] < w[1]), "{stepped:?}");
}

#[test]
fn a_break_stops_the_run_with_interrupted_and_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(&scene_path, SCENE).unwrap();
    let out = dir.path().join("run");
    for stop_at in [None, Some(0), Some(512)] {
        let mut reports = 0;
        let r = run_scene_file_with_progress(&scene_path, &[], &out, &options(), &mut |p| {
            reports += 1;
            match (p, stop_at) {
                (Progress::Packing { .. }, None) => ControlFlow::Break(()),
                (Progress::Stepping { step, .. }, Some(s)) if *step >= s => ControlFlow::Break(()),
                _ => ControlFlow::Continue(()),
            }
        });
        match r {
            Err(Error::Interrupted { step, steps }) => {
                assert_eq!(step, stop_at.unwrap_or(0), "{stop_at:?}");
                assert!(steps > step);
            }
            other => panic!("stopping at {stop_at:?} gave {other:?}"),
        }
        assert!(reports >= 1);
        assert!(!out.exists(), "stopping at {stop_at:?} left {}", out.display());
        // Nothing staged beside it either.
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["scene.toml"], "stopping at {stop_at:?}");
    }
    // Not stopped, the same call writes the run.
    run_scene_file_with_progress(&scene_path, &[], &out, &options(), &mut |_| ControlFlow::Continue(()))
        .unwrap();
    assert!(out.join("summary.json").exists() && out.join("snapshots").exists());
}
