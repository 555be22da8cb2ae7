//! `RunOptions::stop`: a run whose flag is set ends early with an error, whether the flag was set
//! before it started or while it steps.

use splashlab::sim::scene::scene_from_toml;
use splashlab::sim::{simulate, RunOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A 2D drop long enough (tens of thousands of steps) that finishing it would take far longer
/// than the stop.
const SCENE: &str = r#"
dimensions = 2
effects = ["hertz", "gravity"]
[particle]
name = "P2"
[drop]
shape = "disc"
particle_count = 100
packing_fraction = 0.7
speed_m_s = 1.0
[run]
duration_t0 = 400
seed = 3
"#;

fn options(stop: &Arc<AtomicBool>) -> RunOptions {
    RunOptions { quiet: true, threads: Some(1), stop: Some(stop.clone()), ..Default::default() }
}

#[test]
fn a_set_flag_stops_the_run_at_once() {
    let scene = scene_from_toml(SCENE, &[]).unwrap();
    let stop = Arc::new(AtomicBool::new(true));
    let err = simulate(&scene, &options(&stop)).err().expect("the run was stopped");
    assert!(err.to_string().contains("stopped at step 256 of"), "{err}");
}

#[test]
fn a_flag_set_during_the_run_stops_it_soon() {
    let scene = scene_from_toml(SCENE, &[]).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let setter = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            stop.store(true, Ordering::Relaxed);
            Instant::now()
        })
    };
    let err = simulate(&scene, &options(&stop)).err().expect("the run was stopped");
    let ended = Instant::now();
    let set_at = setter.join().unwrap();
    assert!(err.to_string().contains("stopped at step"), "{err}");
    let lag = ended.saturating_duration_since(set_at);
    assert!(lag < Duration::from_millis(500), "the run went on for {lag:?} after the flag was set");
}
