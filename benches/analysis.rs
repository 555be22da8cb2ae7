//! Analysis speed: frames/s for 512×512 16-bit side views of 84 and 200 frames at 1 and 2
//! threads, beside the same frames through a scikit-image pipeline (threshold_otsu + label +
//! regionprops, in `benches/skimage_pipeline.py`), run when `python3` with scikit-image is
//! present. The table's configurations take turns over several rounds (the machine's speed
//! drifts), and each figure is the best of its rounds.
//!
//! `cargo bench --bench analysis -- --quick`; the table alone: `cargo bench --bench analysis --
//! nomatch`. The frames are saved as `target/tmp/analysis-bench-frames-N.npy` for the script.

use criterion::{BatchSize, Criterion, Throughput};
use splashlab::analysis::{analyze, AnalysisSettings};
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use splashlab::video::{Frame, FrameSource, MemorySource, VideoInfo};
use splashlab::view::View;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A drop of 60 px radius falling at 1 m/s onto the plate at 6200 frames/s and 20 µm/px, then
/// splashing six particles: `before` frames before impact (the first ones empty), 24 after.
fn scene(before: usize) -> (VideoInfo, Vec<Frame>) {
    let cam = SynthCamera { bit_depth: 16, fps: 6200.0, seed: 3, ..SynthCamera::new(View::Side, 512, 512) };
    let drop = BallisticDrop {
        drop_radius_px: 60.0,
        impact_speed_m_s: 1.0,
        frames_before_impact: before,
        frames_after_impact: 24,
        outcome: ImpactOutcome::Splash {
            final_height_fraction: 0.6,
            spreading_time_s: 2e-3,
            ejections: (0..6)
                .map(|k| Ejection {
                    speed_m_s: 0.8 + 0.1 * k as f64,
                    angle_deg: 20.0 + 25.0 * k as f64,
                    radius_px: 2.5,
                })
                .collect(),
        },
        ..BallisticDrop::default()
    };
    let video = drop.video(&cam);
    let frames = (0..video.frames().len()).map(|i| video.render(i)).collect();
    (video.info().clone(), frames)
}

fn settings() -> AnalysisSettings {
    AnalysisSettings { view: View::Side, um_per_px: 20.0, ..AnalysisSettings::default() }
}

fn source(info: &VideoInfo, frames: &[Frame]) -> MemorySource {
    MemorySource::new(info.clone(), frames.to_vec()).expect("frames match the info")
}

fn bench(c: &mut Criterion, info: &VideoInfo, frames: &[Frame]) {
    let mut g = c.benchmark_group("analysis_512x512_16bit_side");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        g.bench_function(format!("analyze_{threads}_thread"), |b| {
            b.iter_batched(
                || source(info, frames),
                |mut s| pool.install(|| analyze(&mut s, &settings()).unwrap()),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

/// Seconds of one whole analysis on a pool of `threads`.
fn analyze_s(info: &VideoInfo, frames: &[Frame], pool: &rayon::ThreadPool) -> f64 {
    let mut s = source(info, frames);
    let t0 = Instant::now();
    let a = pool.install(|| analyze(&mut s, &settings()).unwrap());
    let t = t0.elapsed().as_secs_f64();
    assert_eq!(a.summary().ejected_count, 6, "the bench scene's splash is found");
    t
}

/// Frames/s of the segmentation alone (threshold, components, holes, statistics) on one thread.
fn segment_fps(info: &VideoInfo, frames: &[Frame], repeats: usize) -> f64 {
    let mut s = source(info, frames);
    let a = analyze(&mut s, &settings()).unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let n: usize = frames.iter().map(|f| a.segment(f).len()).sum();
        best = best.min(t0.elapsed().as_secs_f64());
        assert!(n > 0);
    }
    frames.len() as f64 / best
}

/// Save frames as a NumPy .npy file (uint16, shape (n, h, w)).
fn save_npy(path: &Path, frames: &[Frame]) -> std::io::Result<()> {
    let (w, h) = frames[0].dimensions();
    let mut header =
        format!("{{'descr': '<u2', 'fortran_order': False, 'shape': ({}, {h}, {w}), }}", frames.len());
    // Magic (6) + version (2) + header length (2) + header, padded to a multiple of 64.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend((header.len() as u16).to_le_bytes());
    bytes.extend(header.as_bytes());
    for f in frames {
        for v in f.as_raw() {
            bytes.extend(v.to_le_bytes());
        }
    }
    std::fs::write(path, bytes)
}

/// scikit-image's frames/s over the frames in `npy`, best of `repeats` passes.
fn skimage_fps(npy: &Path, repeats: usize) -> Result<f64, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/skimage_pipeline.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(npy)
        .arg(repeats.to_string())
        .output()
        .map_err(|e| format!("python3 not runnable: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "the scikit-image pipeline did not run (pip install scikit-image): {}",
            String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("")
        ));
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| format!("script output: {e}"))?;
    v["frames_per_s"].as_f64().ok_or_else(|| "script output lacks frames_per_s".to_string())
}

fn main() {
    let scenes = [scene(60), scene(176)];
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c, &scenes[0].0, &scenes[0].1);
    c.final_summary();

    // The table: every configuration once per round, in turn, best of the rounds.
    const ROUNDS: usize = 7;
    let pools: Vec<rayon::ThreadPool> =
        [1, 2].iter().map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap()).collect();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let npys: Vec<Result<PathBuf, String>> = scenes
        .iter()
        .map(|(_, frames)| {
            let npy = dir.join(format!("analysis-bench-frames-{}.npy", frames.len()));
            std::fs::create_dir_all(&dir)
                .and_then(|_| save_npy(&npy, frames))
                .map(|_| npy)
                .map_err(|e| format!("could not save the frames for scikit-image: {e}"))
        })
        .collect();
    // Per scene: splashlab on 1 and 2 threads (s), scikit-image (frames/s, or why not).
    let mut best = [[f64::INFINITY; 2]; 2];
    let mut sk: Vec<Result<f64, String>> = vec![Ok(0.0); scenes.len()];
    for _ in 0..ROUNDS {
        for (k, (info, frames)) in scenes.iter().enumerate() {
            for (t, pool) in pools.iter().enumerate() {
                best[k][t] = best[k][t].min(analyze_s(info, frames, pool));
            }
            if let Ok(so_far) = sk[k] {
                sk[k] = npys[k].clone().and_then(|npy| skimage_fps(&npy, 1)).map(|f| f.max(so_far));
            }
        }
    }
    let seg = segment_fps(&scenes[0].0, &scenes[0].1, 5);
    println!("\nsplashlab analyze on 512×512 16-bit side views (best of {ROUNDS} rounds taking turns):");
    println!("| frames | 1 thread (frames/s) | 2 threads (frames/s) | 2 threads / 1 | scikit-image (frames/s) | splashlab 1 thread / scikit-image |");
    println!("|---|---|---|---|---|---|");
    for (k, (_, frames)) in scenes.iter().enumerate() {
        let n = frames.len() as f64;
        let (one, two) = (n / best[k][0], n / best[k][1]);
        let (sk_cell, ratio_cell) = match &sk[k] {
            Ok(sk) => (format!("{sk:.0}"), format!("{:.1}×", one / sk)),
            Err(e) => (format!("skipped: {e}"), "—".to_string()),
        };
        println!("| {} | {one:.0} | {two:.0} | {:.2}× | {sk_cell} | {ratio_cell} |", frames.len(), two / one);
    }
    println!("segmentation alone (84 frames, 1 thread): {seg:.0} frames/s");
}
