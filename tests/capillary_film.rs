//! Closing the loop on the camera path: a run's recorded particle states, filmed by the synthetic
//! camera and read by the video analysis, give back the run's own centre-of-mass motion, restored
//! energy and ejections.
//!
//! Until the simulator core is on main the "run" here is kinematic: a packed drop of P2-sized
//! particles that falls freely, meets the wall at U₀ and leaves it as a rigid body with vertical
//! speed e U₀ under gravity, while one rim particle flies off sideways. Its truth is exact, so the
//! test states the agreement of the camera + analysis path: impact speed within 1 % (measured 0.07 %),
//! restored energy within 0.01 of e² (measured 0.1603 for 0.16), and the ejection count equal to the simulation rule's.

mod capillary_util;

use capillary_util::{dense_packing, Shape};
use splashlab::analysis::{analyze, AnalysisSettings};
use splashlab::sim::ejection::{EjectionRule, EjectionTracker};
use splashlab::sim::render::{film, FilmSettings, RecordedState};
use splashlab::video::synth::SynthCamera;
use splashlab::view::View;

const R: f64 = 138e-6;
const G: f64 = 9.81;

#[test]
fn a_filmed_bounce_with_one_ejected_particle_reads_back_as_simulated() {
    let u0 = 0.5;
    let e = 0.4;
    let p = dense_packing(150, 3, Shape::Round { r: 1.0 }, 0.58, 0.1, 8);
    let radii: Vec<f64> = p.radii.iter().map(|r| r * R).collect();
    let body: Vec<[f64; 3]> = p.positions.iter().map(|x| [x[0] * R, x[1] * R, x[2] * R]).collect();
    let n = body.len();
    let com: [f64; 3] = (0..3)
        .map(|k| body.iter().map(|x| x[k]).sum::<f64>() / n as f64)
        .collect::<Vec<_>>()
        .try_into()
        .unwrap();
    let lowest = body.iter().zip(&radii).map(|(x, r)| x[2] - com[2] - r).fold(f64::INFINITY, f64::min);
    let rim = (0..n).max_by(|&a, &b| body[a][0].total_cmp(&body[b][0])).unwrap();
    let z_contact = -lowest; // centre-of-mass height at contact
    let camera = SynthCamera { fps: 6200.0, um_per_px: 20.0, ..SynthCamera::new(View::Side, 320, 320) };
    let t_start = -0.012; // the drop starts above the frame
    let t_apex = e * u0 / G;
    let t_end = 2.0 * t_apex;
    let mut states = Vec::new();
    let mut tracker = EjectionTracker::new(n, 3, EjectionRule::default());
    let steps = ((t_end - t_start) * camera.fps * 10.0) as usize;
    for k in 0..=steps {
        let t = t_start + k as f64 * (t_end - t_start) / steps as f64;
        let (zc, vz) = if t < 0.0 {
            (z_contact - u0 * t - 0.5 * G * t * t, -u0 - G * t)
        } else {
            (z_contact + e * u0 * t - 0.5 * G * t * t, e * u0 - G * t)
        };
        let mut pos: Vec<[f64; 3]> =
            body.iter().map(|x| [x[0] - com[0], x[1] - com[1], x[2] - com[2] + zc]).collect();
        let mut vel = vec![[0.0, 0.0, vz]; n];
        if t > 0.0 {
            // The rim particle leaves sideways at U₀ from the moment of impact.
            pos[rim][0] += u0 * t;
            pos[rim][2] = body[rim][2] - com[2] + z_contact;
            vel[rim] = [u0, 0.0, 0.0];
        }
        if k % 10 == 0 {
            tracker.observe(t, &pos, &vel, &radii);
        }
        states.push(RecordedState { time_s: t, positions: pos });
    }
    let sim = tracker.summary();
    assert_eq!(sim.ejected_count, 1);

    let settings = FilmSettings { camera: camera.clone(), centre_x_px: Some(120.0), centre_y_px: None };
    let mut video = film(&states, &radii, 3, &settings).unwrap();
    let analysis = analyze(
        &mut video,
        &AnalysisSettings { view: View::Side, um_per_px: 20.0, ..AnalysisSettings::default() },
    )
    .unwrap();
    let s = analysis.summary();
    println!(
        "analysis: U {:?} m/s, E_p/E_k {:?}, ejected {}",
        s.impact_speed_m_s, s.ep_over_ek, s.ejected_count
    );
    let speed = s.impact_speed_m_s.expect("an impact speed");
    assert!((speed - u0).abs() < 0.01 * u0, "impact speed {speed} vs {u0}");
    let ratio = s.ep_over_ek.expect("a restored energy");
    assert!((ratio - e * e).abs() < 0.01, "E_p/E_k {ratio} vs {}", e * e);
    assert_eq!(
        s.ejected_count, sim.ejected_count,
        "ejections: analysis {} vs simulation {}",
        s.ejected_count, sim.ejected_count
    );
}
