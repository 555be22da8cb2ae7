//! The analysis on films made to fail the way laboratories' and journals' recordings do: the drop
//! in view from frame 0, a drop entering at the top, a black rough plate, a satellite left in
//! view when the drop leaves, a fixed speck and a text label, a film cut after contact, a film
//! played backwards, two drops side by side. Each is the synthetic camera's film, changed.

use splashlab::analysis::{analyze, AnalysisSettings, Roi, View};
use splashlab::video::synth::{
    BallisticDrop, ImpactOutcome, SynthCamera, SynthFrame, SynthParticle, SynthVideo,
};
use splashlab::video::{Frame, FrameSource, MemorySource, VideoInfo};

fn camera(width: u32, height: u32, plate_y_px: f64, seed: u64) -> SynthCamera {
    SynthCamera { fps: 3000.0, seed, plate_y_px, ..SynthCamera::new(View::Side, width, height) }
}

fn settings(cam: &SynthCamera) -> AnalysisSettings {
    AnalysisSettings { view: View::Side, um_per_px: cam.um_per_px, ..AnalysisSettings::default() }
}

fn bounce(frames_before_impact: usize, frames_after_impact: usize, restitution: f64) -> BallisticDrop {
    BallisticDrop {
        drop_radius_px: 20.0,
        impact_speed_m_s: 0.5,
        frames_before_impact,
        frames_after_impact,
        impact_phase: 0.37,
        outcome: ImpactOutcome::Bounce { restitution },
        ..BallisticDrop::default()
    }
}

/// Every frame of a synthetic video, rendered.
fn render(video: &mut SynthVideo) -> Vec<Frame> {
    (0..video.len()).map(|i| video.read_frame(i).unwrap()).collect()
}

/// A source over changed frames, with the camera's rate and depth.
fn source(cam: &SynthCamera, frames: Vec<Frame>) -> MemorySource {
    let mut info = VideoInfo::new("changed-synthetic", "memory", cam.width, cam.height, cam.bit_depth);
    info.fps = Some(cam.fps);
    MemorySource::new(info, frames).unwrap()
}

fn assert_close(what: &str, got: f64, want: f64, rel: f64) {
    println!("{what}: {got:.6} (true {want:.6})");
    assert!((got / want - 1.0).abs() < rel, "{what}: {got} against {want}, more than {rel} apart");
}

#[test]
fn drop_in_view_from_frame_0_needs_no_empty_frame() {
    let cam = camera(120, 240, 204.5, 3);
    // Frame 0 already shows the whole drop, 12 frames (100 px) above the plate.
    let drop = bounce(12, 56, 0.3);
    let mut video = drop.video(&cam);
    let a = analyze(&mut video, &settings(&cam)).unwrap();
    let s = a.summary();
    assert_eq!(s.background_method, "uncovered_median");
    assert_eq!(s.impact_frame, Some(12));
    assert_close("U (m/s)", s.impact_speed_m_s.unwrap(), 0.5, 0.01);
    assert_close("max rise (m)", s.max_rise_m.unwrap(), drop.max_rise_m(), 0.03);
    assert_eq!((s.bounced, s.detached, s.splashed), (Some(true), Some(true), false), "{:?}", s.warnings);
    assert!((s.plate_y_px.unwrap() - cam.plate_y_px).abs() < 0.2);
    assert!(!s.warnings.iter().any(|w| w.contains("accelerates")), "{:?}", s.warnings);
    assert_close("fall acceleration (m/s²)", s.fall_acceleration_m_s2.unwrap(), 9.80665, 0.1);
}

#[test]
fn a_scale_given_in_the_wrong_unit_is_caught_and_the_right_one_named() {
    let cam = camera(120, 240, 204.5, 19);
    let drop = bounce(30, 56, 0.3);
    // 20 µm/px typed as 0.02 (millimetres): the fall then accelerates at 1/1000 of g.
    let st = AnalysisSettings { um_per_px: 0.02, ..settings(&cam) };
    let s = analyze(&mut drop.video(&cam), &st).unwrap().summary();
    let w =
        s.warnings.iter().find(|w| w.contains("accelerates")).unwrap_or_else(|| panic!("{:?}", s.warnings));
    println!("{w}");
    // The library names the settings (as Python and the batch manifest do); the command, its flags.
    assert!(w.contains("the scale (scale_um_per_px)") && w.contains("the frame rate (fps)"), "{w}");
    assert!(!w.contains("--"), "{w}");
    // The scale it names is the camera's, to 5 %.
    let named: f64 = w.split("a scale of ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert_close("named scale (µm/px)", named, cam.um_per_px, 0.05);
    // A frame rate twice the camera's: the same warning, naming the camera's rate.
    let st = AnalysisSettings { fps: Some(2.0 * cam.fps), ..settings(&cam) };
    let s = analyze(&mut drop.video(&cam), &st).unwrap().summary();
    let w =
        s.warnings.iter().find(|w| w.contains("accelerates")).unwrap_or_else(|| panic!("{:?}", s.warnings));
    let named: f64 = w.split("a rate of ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert_close("named rate (frames/s)", named, cam.fps, 0.05);
}

#[test]
fn drop_entering_at_the_top_is_fitted_by_its_leading_edge() {
    // A short frame: the drop's top is cut by the frame until two frames before contact.
    let cam = camera(120, 96, 80.5, 5);
    let drop = BallisticDrop { drop_radius_px: 30.0, ..bounce(14, 40, 0.2) };
    let mut video = drop.video(&cam);
    let a = analyze(&mut video, &settings(&cam)).unwrap();
    let s = a.summary();
    assert_eq!(s.fit_feature, Some(splashlab::analysis::FallFeature::LeadingEdge), "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("leading")), "{:?}", s.warnings);
    assert_eq!(s.impact_frame, Some(14));
    assert_close("U (m/s)", s.impact_speed_m_s.unwrap(), 0.5, 0.02);
}

#[test]
fn black_rough_plate_is_no_drop_and_its_line_is_found() {
    let cam = camera(160, 240, 204.5, 7);
    let drop = bounce(30, 56, 0.3);
    let mut video = drop.video(&cam);
    let mut frames = render(&mut video);
    // An opaque plate: black from the surface down, with a rough top edge 1–2 px high in
    // places, and extra noise in the band that no shot-noise model predicts.
    for (k, f) in frames.iter_mut().enumerate() {
        for x in 0..cam.width {
            let bump = [0, 0, 1, 2, 1, 0, 0, 0, 2, 1][(x as usize * 7) % 10];
            for y in (205 - bump)..cam.height {
                let noise = ((x * 13 + y * 7 + k as u32 * 29) % 23) as u16;
                f.put_pixel(x, y, image::Luma([if y < 206 { 0 } else { noise }]));
            }
        }
    }
    let a = analyze(&mut source(&cam, frames), &settings(&cam)).unwrap();
    let s = a.summary();
    println!("{s:#?}");
    assert!((s.plate_y_px.unwrap() - cam.plate_y_px).abs() < 2.5, "plate at {:?}", s.plate_y_px);
    assert_eq!(s.impact_frame, Some(30));
    assert_close("U (m/s)", s.impact_speed_m_s.unwrap(), 0.5, 0.01);
    assert_close("max rise (m)", s.max_rise_m.unwrap(), drop.max_rise_m(), 0.05);
    assert!(!s.splashed, "{:#?}", a.tracks.iter().filter(|t| t.ejected).collect::<Vec<_>>());
    // No drop pixel is ever an unlit plate pixel.
    for r in &a.frames {
        if let Some(d) = &r.drop {
            assert!(d.area_px < 2000, "frame {}: the drop took the plate ({} px)", r.frame, d.area_px);
        }
    }
}

#[test]
fn satellite_left_behind_is_never_taken_for_the_drop_that_left() {
    // A strong bounce that carries the drop out at the top; a satellite stays on the plate.
    let cam = camera(120, 160, 140.5, 9);
    let drop = BallisticDrop { impact_phase: 0.9, ..bounce(20, 50, 0.7) };
    let (mut frames, t0) = drop.frames(&cam);
    for f in frames.iter_mut().skip(22) {
        f.particles.push(SynthParticle { id: 1, x_px: 75.0, y_px: 135.0, radius_px: 4.0 });
    }
    let mut video = SynthVideo::new(cam.clone(), frames, t0);
    let a = analyze(&mut video, &settings(&cam)).unwrap();
    let s = a.summary();
    let lost = s.drop_lost_frame.expect("the drop leaves the frame");
    assert!(s.warnings.iter().any(|w| w.contains("not seen after frame")), "{:?}", s.warnings);
    for r in &a.frames[lost..] {
        assert!(r.drop.is_none(), "frame {}: an object taken for the drop after it left", r.frame);
    }
    assert_eq!(s.rising_at_end, Some(true), "the rise is a lower bound");
    assert_eq!(s.bounced, Some(true));
    assert!(!s.splashed, "a satellite at rest is not ejected: {:#?}", a.tracks);
}

#[test]
fn fixed_speck_and_a_text_label_are_neither_drop_nor_ejecta() {
    let cam = camera(160, 240, 204.5, 11);
    let drop = bounce(16, 56, 0.3);
    let mut video = drop.video(&cam);
    let mut frames = render(&mut video);
    let dark = |f: &mut Frame, x0: u32, y0: u32, x1: u32, y1: u32| {
        for y in y0..y1 {
            for x in x0..x1 {
                f.put_pixel(x, y, image::Luma([40]));
            }
        }
    };
    for (k, f) in frames.iter_mut().enumerate() {
        // A label burnt into the first frames, beside the drop's path: "We = 0.2" as blocks.
        if k < 20 {
            for (i, w) in [6u32, 4, 2, 5, 2, 5].iter().enumerate() {
                let x = 8 + 9 * i as u32;
                dark(f, x, 40, x + w, 52);
            }
        }
        // A speck on the plate's edge that appears once the drop has landed, and stays.
        if k >= 30 {
            dark(f, 130, 199, 134, 203);
        }
    }
    let a = analyze(&mut source(&cam, frames), &settings(&cam)).unwrap();
    let s = a.summary();
    assert_eq!(s.impact_frame, Some(16));
    assert_close("U (m/s)", s.impact_speed_m_s.unwrap(), 0.5, 0.01);
    assert!(!s.splashed, "{:#?}", a.tracks.iter().filter(|t| t.ejected).collect::<Vec<_>>());
    // The drop is the falling one, never a label block.
    for r in &a.frames {
        if let Some(d) = &r.drop {
            assert!(d.com_x_px > 60.0, "frame {}: the drop at x = {}", r.frame, d.com_x_px);
        }
    }
}

#[test]
fn film_cut_after_contact_leaves_the_outcome_unknown() {
    let cam = camera(120, 240, 204.5, 13);
    let stick = BallisticDrop {
        outcome: ImpactOutcome::Stick { final_height_fraction: 0.6, spreading_time_s: 2e-3 },
        ..bounce(30, 3, 0.0)
    };
    let mut video = stick.video(&cam);
    let a = analyze(&mut video, &settings(&cam)).unwrap();
    let s = a.summary();
    assert_eq!(s.impact_frame, Some(30));
    assert_eq!(s.bounced, None, "{s:#?}");
    assert_eq!(s.rising_at_end, None);
    assert!(s.warnings.iter().any(|w| w.contains("before the outcome shows")), "{:?}", s.warnings);
    // The same drop filmed long enough: it did not bounce, and says so.
    let long = BallisticDrop { frames_after_impact: 60, ..stick };
    let s = analyze(&mut long.video(&cam), &settings(&cam)).unwrap().summary();
    assert_eq!(s.bounced, Some(false));
}

#[test]
fn film_played_backwards_is_refused() {
    let cam = camera(120, 240, 204.5, 15);
    // Cut near the rebound's apex, so that reversed it starts with the drop in the air.
    let drop = bounce(30, 40, 0.3);
    let mut video = drop.video(&cam);
    let mut frames = render(&mut video);
    frames.reverse();
    let err = analyze(&mut source(&cam, frames), &settings(&cam)).unwrap_err();
    println!("{err}");
    assert!(err.is_bad_input());
    assert!(err.to_string().contains("played backwards"), "{err}");
}

#[test]
fn two_drops_side_by_side_one_followed_and_the_other_by_roi() {
    let cam = camera(240, 240, 204.5, 17);
    let left = BallisticDrop { impact_x_px: Some(60.0), ..bounce(30, 56, 0.3) };
    let (mut frames, t0) = left.frames(&cam);
    // A second drop on the right, falling the same way 6 frames later.
    let right = BallisticDrop { impact_x_px: Some(180.0), frames_before_impact: 36, ..left.clone() };
    let (right_frames, _) = right.frames(&cam);
    for (f, r) in frames.iter_mut().zip(right_frames.iter()) {
        let d = r.drop.expect("the right drop is in every frame it is rendered in");
        if d.inside_frame(cam.width, cam.height) || d.y_px > -d.ry_px {
            f.particles.push(SynthParticle {
                id: 7,
                x_px: d.x_px,
                y_px: d.y_px,
                radius_px: d.rx_px.min(d.ry_px),
            });
        }
    }
    let frames: Vec<SynthFrame> = frames;
    let mut video = SynthVideo::new(cam.clone(), frames.clone(), t0);
    let a = analyze(&mut video, &settings(&cam)).unwrap();
    let s = a.summary();
    assert_eq!(s.other_drops, 1, "{:?}", s.warnings);
    assert!(s.warnings.iter().any(|w| w.contains("X0,Y0,X1,Y1 (roi)")), "{:?}", s.warnings);
    assert!(
        !s.splashed,
        "the other drop is not ejecta: {:#?}",
        a.tracks.iter().filter(|t| t.ejected).collect::<Vec<_>>()
    );
    let followed_x = a.frames.iter().find_map(|r| r.drop.as_ref().map(|d| d.com_x_px)).unwrap();
    let expected_impact = if followed_x < 120.0 { 30 } else { 36 };
    assert_eq!(s.impact_frame, Some(expected_impact));
    // Each drop by its region: its own impact frame and speed.
    for (roi, impact) in
        [(Roi { x0: 0, y0: 0, x1: 120, y1: 240 }, 30), (Roi { x0: 120, y0: 0, x1: 240, y1: 240 }, 36)]
    {
        let mut video = SynthVideo::new(cam.clone(), frames.clone(), t0);
        let st = AnalysisSettings { roi: Some(roi), ..settings(&cam) };
        let s = analyze(&mut video, &st).unwrap().summary();
        assert_eq!(s.impact_frame, Some(impact), "{roi:?}: {s:#?}");
        assert_eq!(s.other_drops, 0);
        assert_close("U (m/s)", s.impact_speed_m_s.unwrap(), 0.5, 0.015);
    }
}
