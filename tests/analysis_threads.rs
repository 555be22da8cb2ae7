//! The analysis gives the same bits on any thread count and however the frames are read: its
//! per-pixel passes run over pixel chunks, each frame is read and segmented by one worker (frames
//! in memory lent to all workers at once, a reader with a cursor read under a lock), and every
//! sum is exact or taken in a fixed order. Two films: one whose first frames are empty (the background from
//! the leading frames) and one with the drop in view from frame 0 (the background from the
//! film's own frames, as laboratory recordings start).

use splashlab::analysis::{analyze, output, AnalysisSettings};
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use splashlab::video::{Frame, FrameSource, MemorySource, VideoInfo};
use splashlab::view::View;

fn film(frames_before_impact: usize) -> MemorySource {
    let cam = SynthCamera { bit_depth: 16, fps: 6200.0, seed: 7, ..SynthCamera::new(View::Side, 320, 256) };
    let drop = BallisticDrop {
        drop_radius_px: 30.0,
        impact_speed_m_s: 1.0,
        frames_before_impact,
        frames_after_impact: 30,
        outcome: ImpactOutcome::Splash {
            final_height_fraction: 0.6,
            spreading_time_s: 2e-3,
            ejections: (0..4)
                .map(|k| Ejection {
                    speed_m_s: 0.8 + 0.1 * k as f64,
                    angle_deg: 25.0 + 35.0 * k as f64,
                    radius_px: 2.0,
                })
                .collect(),
        },
        ..BallisticDrop::default()
    };
    let video = drop.video(&cam);
    let frames: Vec<Frame> = (0..video.frames().len()).map(|i| video.render(i)).collect();
    MemorySource::new(video.info().clone(), frames).unwrap()
}

/// The same frames through `read_frame` only, as a file reader with a cursor serves them.
struct OneAtATime(MemorySource);

impl FrameSource for OneAtATime {
    fn info(&self) -> &VideoInfo {
        self.0.info()
    }

    fn read_frame(&mut self, index: usize) -> splashlab::error::Result<Frame> {
        self.0.read_frame(index)
    }
}

/// summary.json, frames.csv and ejecta.csv of one analysis on `threads` threads.
fn outputs(source: &MemorySource, threads: usize) -> (String, String, Vec<u8>, Vec<u8>) {
    outputs_of(&mut source.clone(), threads)
}

fn outputs_of(s: &mut dyn FrameSource, threads: usize) -> (String, String, Vec<u8>, Vec<u8>) {
    let settings = AnalysisSettings { view: View::Side, um_per_px: 20.0, ..AnalysisSettings::default() };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let a = pool.install(|| analyze(s, &settings)).unwrap();
    let summary = a.summary();
    (
        serde_json::to_string(&summary).unwrap(),
        summary.background_method.to_string(),
        output::frames_csv(&a).unwrap(),
        output::ejecta_csv(&a).unwrap(),
    )
}

#[test]
fn same_outputs_on_one_two_and_three_threads() {
    for (before, method) in [(40, "leading_frames"), (10, "uncovered_median")] {
        let source = film(before);
        assert!(source.len() > 30);
        let one = outputs(&source, 1);
        assert_eq!(one.1, method, "the film exercises the {method} background");
        assert!(one.0.contains("\"bounced\""), "an analysis with an impact: {}", one.0);
        for threads in [2, 3] {
            let other = outputs(&source, threads);
            assert_eq!(one.0, other.0, "summary.json, {method}, {threads} threads");
            assert!(one.2 == other.2, "frames.csv differs, {method}, {threads} threads");
            assert!(one.3 == other.3, "ejecta.csv differs, {method}, {threads} threads");
        }
    }
}

/// Frames read one at a time under a lock give what frames lent from memory give, held stills
/// (frames repeating the one before exactly) found the same way.
#[test]
fn same_outputs_from_a_reader_with_a_cursor_and_with_held_frames() {
    let film = film(40);
    let mut frames = film.frames().to_vec();
    // Frames 50 and 51 held: each repeats the one before it.
    frames[50] = frames[49].clone();
    frames[51] = frames[49].clone();
    let held = MemorySource::new(film.info().clone(), frames).unwrap();
    let lent = outputs(&held, 1);
    assert!(lent.0.contains("2 frames repeat the frame before them exactly"), "{}", lent.0);
    for threads in [1, 2] {
        let read = outputs_of(&mut OneAtATime(held.clone()), threads);
        assert_eq!(lent.0, read.0, "summary.json, {threads} threads");
        assert!(lent.2 == read.2, "frames.csv differs, {threads} threads");
        assert!(lent.3 == read.3, "ejecta.csv differs, {threads} threads");
    }
}
