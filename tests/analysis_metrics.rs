//! The impact metrics (D₀, β(t) and β_max, contact time, restitution, the drop's volume and the
//! potential energy it gives, the ejected objects' sizes) against the synthetic camera's truth:
//! films with shot and read noise, lens blur, uneven light, a dust spot, specular spots and, in
//! side views, the glass band and the drop's reflection. Each test states its tolerance.

use splashlab::analysis::{analyze, Analysis, AnalysisSettings, DropletMaterial, View};
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera, TruthRow};

fn settings(view: View, cam: &SynthCamera) -> AnalysisSettings {
    AnalysisSettings { view, um_per_px: cam.um_per_px, ..AnalysisSettings::default() }
}

/// A side-view rebound at 2000 frames/s: a 0.8 mm drop at 0.5 m/s that spreads to `beta_max`,
/// stays 12 frames on the plate and leaves at e U, its rise to the apex spanning 20 frames.
fn side_rebound(restitution: f64, beta_max: f64, contact_frames: f64) -> (SynthCamera, BallisticDrop) {
    let cam = SynthCamera { fps: 2000.0, seed: 41, ..SynthCamera::new(View::Side, 160, 240) };
    let drop = BallisticDrop {
        drop_radius_px: 20.0,
        impact_speed_m_s: 0.5,
        frames_before_impact: 20,
        frames_after_impact: 50,
        impact_phase: 0.37,
        outcome: ImpactOutcome::Rebound { restitution, beta_max, contact_time_s: contact_frames / cam.fps },
        ..BallisticDrop::default()
    };
    (cam, drop)
}

fn drop_truth(truth: &[TruthRow], frame: usize) -> &TruthRow {
    truth.iter().find(|t| t.frame == frame && t.kind == "drop").expect("truth for the frame")
}

/// β per frame while in contact, against the truth: the largest difference.
fn worst_beta_error(a: &Analysis, truth: &[TruthRow]) -> f64 {
    let mut worst: f64 = 0.0;
    for r in &a.frames {
        let (Some(b), Some(true)) = (a.beta(r), a.in_contact(r)) else { continue };
        let t = drop_truth(truth, r.frame);
        if t.in_contact == Some(true) {
            worst = worst.max((b - t.beta.unwrap()).abs());
        }
    }
    worst
}

/// A name and a change to the camera.
type CameraVariant = (&'static str, fn(SynthCamera) -> SynthCamera);

#[test]
fn side_view_rebound_gives_beta_max_contact_time_and_restitution() {
    // Three films: the default camera (noise, blur 0.8 px, reflection), more blur, more noise.
    let variants: [CameraVariant; 3] = [
        ("default camera", |c| c),
        ("blur 1.5 px", |c| SynthCamera { blur_sigma_px: 1.5, seed: 42, ..c }),
        ("4× the shot noise", |c| SynthCamera { full_well_electrons: 625.0, seed: 43, ..c }),
    ];
    for (name, make) in variants {
        let (cam, drop) = side_rebound(0.2, 1.5, 12.0);
        let cam = make(cam);
        let truth_m = drop.truth_metrics(&cam);
        let mut video = drop.video(&cam);
        let truth = video.truth();
        let a = analyze(&mut video, &settings(View::Side, &cam)).unwrap();
        let s = a.summary();
        let m = &s.metrics;
        let frame = 1.0 / cam.fps;

        // D₀ within 1 % of 2R, and within 3 of its errors.
        let (d0, d0_err) = (m.d0_m.unwrap(), m.d0_err_m.unwrap());
        println!("{name}: D0 {:.2} ± {:.2} µm (true {:.2})", d0 * 1e6, d0_err * 1e6, truth_m.d0_m * 1e6);
        assert!((d0 / truth_m.d0_m - 1.0).abs() < 0.01, "{name}: D0 {d0}");
        assert!((d0 - truth_m.d0_m).abs() < 3.0 * d0_err, "{name}: D0 {d0} ± {d0_err}");
        // The volume within 3 % (three times D₀'s relative error).
        let v = m.drop_volume_m3.unwrap();
        assert!((v / truth_m.drop_volume_m3 - 1.0).abs() < 0.03, "{name}: volume {v}");

        // β_max within 2 %, at the right time (within a frame), and β(t) within 0.03 in every
        // contact frame.
        let beta = m.beta_max.unwrap();
        println!(
            "{name}: β_max {beta:.4} ± {:.4} at {:.2} ms (true {} at {:.2} ms)",
            m.beta_max_err.unwrap(),
            m.beta_max_time_s.unwrap() * 1e3,
            truth_m.beta_max,
            truth_m.beta_max_time_s * 1e3
        );
        assert!((beta / truth_m.beta_max - 1.0).abs() < 0.02, "{name}: β_max {beta}");
        assert!((m.beta_max_time_s.unwrap() - truth_m.beta_max_time_s).abs() <= frame, "{name}");
        let worst = worst_beta_error(&a, &truth);
        println!("{name}: β(t) worst error over contact frames {worst:.4}");
        assert!(worst < 0.03, "{name}: β(t) off by {worst}");

        // Contact time within one frame; between the fitted flights within half a frame.
        let tc = m.contact_time_s.unwrap();
        let tc_true = truth_m.contact_time_s.unwrap();
        let ballistic = m.contact_time_ballistic_s.unwrap();
        println!(
            "{name}: contact {:.3} ms, ballistic {:.3} ± {:.3} ms (true {:.3} ms)",
            tc * 1e3,
            ballistic * 1e3,
            m.contact_time_ballistic_err_s.unwrap() * 1e3,
            tc_true * 1e3
        );
        assert!((tc - tc_true).abs() <= frame + 1e-12, "{name}: contact time {tc} vs {tc_true}");
        assert_eq!(m.contact_time_err_s, Some(frame));
        assert!((ballistic - tc_true).abs() <= 0.5 * frame, "{name}: ballistic contact {ballistic}");

        // Restitution within 2 %, from a rise of 20 frames, and within 3 of its errors.
        let (e, e_err) = (m.restitution.unwrap(), m.restitution_err.unwrap());
        let e_true = truth_m.restitution.unwrap();
        println!("{name}: e = {e:.4} ± {e_err:.4} (true {e_true}) over {:?} frames", m.rise_fit_frames);
        assert!(m.rise_fit_frames.unwrap() >= 19, "{name}: {:?}", m.rise_fit_frames);
        assert!((e / e_true - 1.0).abs() < 0.02, "{name}: restitution {e}");
        assert!((e - e_true).abs() < 3.0 * e_err + 0.005, "{name}: restitution {e} ± {e_err}");
        assert!(m.restitution_missing.is_none() && m.contact_time_missing.is_none());
        for key in ["d0_m", "beta_max", "contact_time_s", "restitution", "takeoff_speed_m_s"] {
            assert!(m.uncertainty_methods.contains_key(key), "{name}: no method named for {key}");
        }
    }
}

#[test]
fn bottom_view_rebound_gives_beta_max_contact_time_and_the_footprint() {
    let cam = SynthCamera { fps: 3000.0, seed: 51, ..SynthCamera::new(View::Bottom, 200, 200) };
    let drop = BallisticDrop {
        drop_radius_px: 20.0,
        impact_speed_m_s: 0.5,
        frames_before_impact: 12,
        frames_after_impact: 30,
        outcome: ImpactOutcome::Rebound { restitution: 0.3, beta_max: 1.6, contact_time_s: 15.0 / cam.fps },
        ..BallisticDrop::default()
    };
    let truth_m = drop.truth_metrics(&cam);
    let mut video = drop.video(&cam);
    let truth = video.truth();
    let a = analyze(&mut video, &settings(View::Bottom, &cam)).unwrap();
    let m = a.summary().metrics;
    let frame = 1.0 / cam.fps;
    assert!((m.d0_m.unwrap() / truth_m.d0_m - 1.0).abs() < 0.01, "D0 {:?}", m.d0_m);
    let beta = m.beta_max.unwrap();
    println!("β_max {beta:.4} (true {})", truth_m.beta_max);
    assert!((beta / truth_m.beta_max - 1.0).abs() < 0.02, "β_max {beta}");
    let worst = worst_beta_error(&a, &truth);
    println!("β(t) worst error over contact frames {worst:.4}");
    assert!(worst < 0.03, "β(t) off by {worst}");
    let tc = m.contact_time_s.unwrap();
    println!("contact {:.3} ms (true {:.3} ms)", tc * 1e3, truth_m.contact_time_s.unwrap() * 1e3);
    assert!((tc - truth_m.contact_time_s.unwrap()).abs() <= frame + 1e-12, "contact time {tc}");
    // The footprint disc: its largest diameter within 1 px of the truth's.
    let true_max = truth.iter().filter_map(|t| t.contact_diameter_px).fold(0.0, f64::max);
    let got = m.contact_diameter_max_m.unwrap() / cam.m_per_px();
    println!("widest footprint {got:.2} px (true {true_max:.2} px)");
    assert!((got - true_max).abs() < 1.0, "footprint {got} px vs {true_max} px");
    // No height from below: no restitution, and the reason said.
    assert!(m.restitution.is_none());
    assert!(m.restitution_missing.as_deref().is_some_and(|w| w.contains("bottom view")), "{m:?}");
}

#[test]
fn a_drop_that_stays_on_the_plate_has_no_contact_time_or_restitution_and_says_why() {
    let cam = SynthCamera { fps: 3000.0, seed: 61, ..SynthCamera::new(View::Side, 120, 240) };
    let drop = BallisticDrop {
        impact_speed_m_s: 0.5,
        frames_before_impact: 30,
        frames_after_impact: 30,
        outcome: ImpactOutcome::Stick { final_height_fraction: 0.6, spreading_time_s: 2e-3 },
        ..BallisticDrop::default()
    };
    let truth_m = drop.truth_metrics(&cam);
    let mut video = drop.video(&cam);
    let m = analyze(&mut video, &settings(View::Side, &cam)).unwrap().summary().metrics;
    assert!(m.contact_time_s.is_none() && m.restitution.is_none(), "{m:?}");
    let why = m.contact_time_missing.as_deref().unwrap();
    assert!(why.contains("never lifts off"), "{why}");
    assert!(m.restitution_missing.is_some());
    // Still spreading at the end: β_max is the last frame's, within 2 %.
    let beta = m.beta_max.unwrap();
    println!("sticking drop: β_max {beta:.4} (true {:.4}); {why}", truth_m.beta_max);
    assert!((beta / truth_m.beta_max - 1.0).abs() < 0.02);
}

#[test]
fn a_rise_cut_short_by_the_film_gives_no_restitution_and_says_why() {
    let (cam, mut drop) = side_rebound(0.2, 1.4, 12.0);
    // Two frames of flight after lift-off.
    drop.frames_after_impact = 14;
    let mut video = drop.video(&cam);
    let m = analyze(&mut video, &settings(View::Side, &cam)).unwrap().summary().metrics;
    println!("{:?} / {:?}", m.contact_time_s, m.restitution_missing);
    assert!(m.contact_time_s.is_some(), "lift-off is filmed");
    assert!(m.restitution.is_none());
    assert!(m.restitution_missing.as_deref().is_some_and(|w| w.contains("rising flight spans")), "{m:?}");
}

#[test]
fn potential_energy_uses_the_measured_volume() {
    let (cam, drop) = side_rebound(0.2, 1.5, 12.0);
    let mut video = drop.video(&cam);
    let mut s = settings(View::Side, &cam);
    s.droplet = Some(DropletMaterial {
        packing_fraction: 0.5,
        particle_density_kg_m3: 2500.0,
        liquid_density_kg_m3: 1000.0,
        radius_m: None,
    });
    let sum = analyze(&mut video, &s).unwrap().summary();
    let truth = drop.truth_metrics(&cam);
    let rho = 0.5 * 2500.0 + 0.5 * 1000.0;
    let ep_true = rho * truth.drop_volume_m3 * s.gravity_m_s2 * truth.max_rise_m;
    let ep = sum.droplet_ep_max_j.unwrap();
    // From the measured volume and rise: within 4 % (volume 3 %, rise 2 %).
    println!("E_p {ep:.4e} J (true {ep_true:.4e} J)");
    assert!((ep / ep_true - 1.0).abs() < 0.04, "E_p {ep} vs {ep_true}");
    let from_volume = rho * sum.metrics.drop_volume_m3.unwrap() * s.gravity_m_s2 * sum.max_rise_m.unwrap();
    assert!((ep / from_volume - 1.0).abs() < 1e-12, "E_p is m g h with m from the measured volume");
}

#[test]
fn ejected_objects_sizes_and_speeds_as_a_distribution() {
    let cam = SynthCamera { fps: 3000.0, seed: 13, ..SynthCamera::new(View::Side, 220, 240) };
    let ej = |speed_m_s, angle_deg, radius_px| Ejection { speed_m_s, angle_deg, radius_px };
    let drop = BallisticDrop {
        impact_speed_m_s: 0.5,
        frames_before_impact: 30,
        frames_after_impact: 14,
        outcome: ImpactOutcome::Splash {
            final_height_fraction: 0.6,
            spreading_time_s: 2e-3,
            ejections: vec![ej(0.6, 40.0, 1.5), ej(0.8, 145.0, 2.0), ej(0.5, 100.0, 1.5)],
        },
        ..BallisticDrop::default()
    };
    let truth = drop.truth_metrics(&cam);
    let mut video = drop.video(&cam);
    let s = analyze(&mut video, &settings(View::Side, &cam)).unwrap().summary();
    let m = &s.metrics;
    assert_eq!(s.ejected_count, truth.ejected_count);
    let d = m.ejected_diameter_um.unwrap();
    let v = m.ejected_speed_m_s.unwrap();
    println!("diameters {d:?} µm (true {:?}), speeds {v:?} m/s", truth.ejected_diameters_um);
    // Median diameter (60 µm, 3 px) within 1 px (20 µm); median speed within 15 % of 0.6 m/s
    // (gravity changes a track's speed over its frames).
    assert!((d.median - 60.0).abs() <= 20.0, "{d:?}");
    assert!(d.q1 <= d.median && d.median <= d.q3);
    assert!((v.median / 0.6 - 1.0).abs() < 0.15, "{v:?}");
    let area_true: f64 =
        truth.ejected_diameters_um.iter().map(|d| std::f64::consts::PI * (d * 1e-6 / 2.0).powi(2)).sum();
    let area = m.ejected_total_area_m2.unwrap();
    println!("total ejected area {:.1} µm² (true {:.1})", area * 1e12, area_true * 1e12);
    assert!(area > 0.3 * area_true && area < 3.0 * area_true, "{area} vs {area_true}");
}
