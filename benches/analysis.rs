//! Analysis speed: frames/s for a 512×512 16-bit side view at 1 and 2 threads, beside the same
//! frames through a scikit-image pipeline (threshold_otsu + label + regionprops, in
//! `benches/skimage_pipeline.py`), run when `python3` with scikit-image is present.
//!
//! `cargo bench --bench analysis -- --quick`. The frames are saved as
//! `target/tmp/analysis-bench-frames.npy` for the Python script.

use criterion::{BatchSize, Criterion, Throughput};
use splashlab::analysis::{analyze, AnalysisSettings};
use splashlab::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use splashlab::video::{Frame, FrameSource, MemorySource, VideoInfo};
use splashlab::view::View;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A drop of 60 px radius falling at 1 m/s onto the plate at 6200 frames/s and 20 µm/px, then
/// splashing six particles: 60 frames before impact (the first ones empty), 24 after.
fn scene() -> (VideoInfo, Vec<Frame>) {
    let cam = SynthCamera { bit_depth: 16, fps: 6200.0, seed: 3, ..SynthCamera::new(View::Side, 512, 512) };
    let drop = BallisticDrop {
        drop_radius_px: 60.0,
        impact_speed_m_s: 1.0,
        frames_before_impact: 60,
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

/// Frames/s of the whole analysis (best of `repeats`), on a pool of `threads`.
fn analyze_fps(info: &VideoInfo, frames: &[Frame], threads: usize, repeats: usize) -> f64 {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let mut s = source(info, frames);
        let t0 = Instant::now();
        let a = pool.install(|| analyze(&mut s, &settings()).unwrap());
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(a.summary().ejected_count, 6, "the bench scene's splash is found");
    }
    frames.len() as f64 / best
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

fn skimage_fps(npy: &Path) -> Result<f64, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/skimage_pipeline.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(npy)
        .arg("3")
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
    let (info, frames) = scene();
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c, &info, &frames);
    c.final_summary();

    // The comparison, measured in this one run.
    let one = analyze_fps(&info, &frames, 1, 5);
    let two = analyze_fps(&info, &frames, 2, 5);
    let seg = segment_fps(&info, &frames, 5);
    println!("\nsplashlab, {} frames of 512×512 16-bit side view:", frames.len());
    println!("  analyze, 1 thread : {one:>9.0} frames/s");
    println!("  analyze, 2 threads: {two:>9.0} frames/s  ({:.2}× one thread)", two / one);
    println!("  segmentation only, 1 thread: {seg:>9.0} frames/s");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let npy = dir.join("analysis-bench-frames.npy");
    if let Err(e) = std::fs::create_dir_all(&dir).and_then(|_| save_npy(&npy, &frames)) {
        println!("  (could not save the frames for scikit-image: {e})");
        return;
    }
    match skimage_fps(&npy) {
        Ok(sk) => {
            println!("  scikit-image threshold_otsu + label + regionprops: {sk:>9.0} frames/s");
            println!("  ratio, splashlab analyze (1 thread) / scikit-image: {:.1}×", one / sk);
            println!("  ratio, splashlab analyze (2 threads) / scikit-image: {:.1}×", two / sk);
        }
        Err(e) => println!("  scikit-image comparison skipped: {e}"),
    }
}
