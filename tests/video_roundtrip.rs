//! Frames written by the project's writers read back identically, with their metadata.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use splashlab::video::{self, lut_10bit_to_12bit, Frame, VideoFormat, VideoInfo, VideoWriter};
use std::path::Path;

fn info(w: u32, h: u32, bits: u32, n: usize) -> VideoInfo {
    let mut i = VideoInfo::new("synthetic", "memory", w, h, bits);
    i.frame_count = n;
    i.fps = Some(6200.0);
    i.first_frame_number = -3;
    i.black_level = Some(if bits > 8 { 64 } else { 4 });
    i.white_level = Some(if bits > 8 { 4064 } else { 250 });
    i.exposure_s = Some(50e-6);
    i.sensor_pitch_um = Some(20.0);
    i
}

/// Seeded random frames; `pick` turns a random u16 into an allowed value.
fn frames(w: u32, h: u32, n: usize, seed: u64, pick: impl Fn(u16) -> u16) -> Vec<Frame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| Frame::from_fn(w, h, |_, _| image::Luma([pick(rng.random())]))).collect()
}

fn read_all(path: &Path) -> (VideoInfo, Vec<Frame>, Vec<f64>) {
    let mut src = video::open(path).unwrap();
    let info = src.info().clone();
    let frames: Vec<Frame> = (0..src.len()).map(|i| src.read_frame(i).unwrap()).collect();
    let times = (0..src.len()).map(|i| src.frame_time_s(i)).collect();
    // Readers that serve frames to several threads at once serve the same frames, in any order.
    if let Some(shared) = src.shared_frames() {
        let again: Vec<Frame> = std::thread::scope(|s| {
            let reads: Vec<_> = (0..frames.len())
                .rev()
                .map(|i| s.spawn(move || shared.frame_at(i).unwrap().into_owned()))
                .collect();
            reads.into_iter().rev().map(|r| r.join().unwrap()).collect()
        });
        assert!(again == frames, "{}: frames through shared_frames differ from read_frame's", path.display());
    }
    (info, frames, times)
}

fn check(format: VideoFormat, file: &str, bits: u32, pick: impl Fn(u16) -> u16) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(file);
    // Odd sizes exercise partial packing groups and row flips.
    let (w, h, n) = (37, 23, 5);
    let meta = info(w, h, bits, n);
    let want = frames(w, h, n, 7, pick);
    video::write_video(&path, format, &meta, want.clone()).unwrap();
    let (got_info, got, times) = read_all(&path);
    // Files read positionally, and folders of images (a file per frame), serve frames to
    // several threads at once; TIFF stacks are read through one decoder.
    let shared = match format {
        VideoFormat::Tiff => false,
        VideoFormat::PngFolder => true,
        _ => cfg!(unix),
    };
    assert_eq!(video::open(&path).unwrap().shared_frames().is_some(), shared, "{format:?}");
    assert_eq!(got.len(), n, "{format:?}");
    for (i, (a, b)) in got.iter().zip(&want).enumerate() {
        assert!(a == b, "{format:?}: frame {i} differs");
    }
    assert_eq!((got_info.width, got_info.height, got_info.frame_count), (w, h, n));
    assert_eq!(got_info.bit_depth, bits, "{format:?}");
    assert_eq!(got_info.fps, Some(6200.0), "{format:?}");
    assert_eq!(got_info.first_frame_number, -3, "{format:?}");
    assert_eq!(got_info.black_level, meta.black_level, "{format:?}");
    assert_eq!(got_info.white_level, meta.white_level, "{format:?}");
    for (i, t) in times.iter().enumerate() {
        let nominal = (i as f64 - 3.0) / 6200.0;
        assert!((t - nominal).abs() < 1e-9, "{format:?}: frame {i} at {t} s, expected {nominal}");
    }
    // Nothing but the result is left in the folder.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn cine16_round_trips_every_value() {
    check(VideoFormat::Cine16, "a.cine", 16, |v| v);
}

#[test]
fn cine8_round_trips() {
    check(VideoFormat::Cine8, "a.cine", 8, |v| v & 0xFF);
}

#[test]
fn cine_packed12_round_trips() {
    check(VideoFormat::CinePacked12, "a.cine", 12, |v| v & 0x0FFF);
}

#[test]
fn cine_packed10_round_trips_values_in_the_table() {
    let lut = lut_10bit_to_12bit();
    check(VideoFormat::CinePacked10, "a.cine", 12, |v| lut[(v & 0x03FF) as usize]);
}

#[test]
fn tiff_stack_round_trips() {
    check(VideoFormat::Tiff, "a.tif", 16, |v| v);
}

#[test]
fn png_folder_round_trips() {
    check(VideoFormat::PngFolder, "frames", 12, |v| v & 0x0FFF);
}

#[test]
fn cine_keeps_given_frame_times() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.cine");
    let meta = info(8, 4, 12, 3);
    let times = [-1e-3, 0.0, 2.5e-4];
    let mut w = VideoWriter::create(&path, VideoFormat::Cine16, &meta).unwrap();
    for &t in &times {
        w.write_frame_at(&Frame::new(8, 4), t).unwrap();
    }
    w.finish().unwrap();
    let (_, _, got) = read_all(&path);
    for (a, b) in got.iter().zip(times) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
}

#[test]
fn packed10_maps_other_values_to_the_nearest_table_value() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.cine");
    let lut = lut_10bit_to_12bit();
    let meta = info(64, 64, 12, 1);
    let all: Vec<u16> = (0..4096).collect();
    let f = Frame::from_raw(64, 64, all.clone()).unwrap();
    video::write_video(&path, VideoFormat::CinePacked10, &meta, [f]).unwrap();
    let (_, got, _) = read_all(&path);
    for (&v, &g) in all.iter().zip(got[0].as_raw()) {
        let best = lut.iter().map(|&l| (l as i32 - v as i32).abs()).min().unwrap();
        assert_eq!((g as i32 - v as i32).abs(), best, "value {v} came back as {g}");
    }
}

#[test]
fn unfinished_writer_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for (format, name) in
        [(VideoFormat::Cine16, "a.cine"), (VideoFormat::Tiff, "a.tif"), (VideoFormat::PngFolder, "f")]
    {
        let meta = info(8, 4, 12, 3);
        let mut w = VideoWriter::create(&dir.path().join(name), format, &meta).unwrap();
        w.write_frame(&Frame::new(8, 4)).unwrap();
        assert!(w.finish().is_err(), "{format:?}: finish with 1 of 3 frames must fail");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn info_json_reports_what_was_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("i.cine");
    let meta = info(16, 8, 12, 4);
    video::write_video(&path, VideoFormat::CinePacked10, &meta, (0..4).map(|_| Frame::new(16, 8))).unwrap();
    let out = assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args(["info", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["frame_count"], 4);
    assert_eq!(v["width"], 16);
    assert_eq!(v["bit_depth"], 12);
    assert_eq!(v["fps"], 6200.0);
    assert_eq!(v["first_frame_number"], -3);
    assert_eq!(v["last_frame_number"], 0);
    assert_eq!(v["black_level"], 64);
    assert_eq!(v["header"]["packing"], "packed10");
    assert_eq!(v["header"]["bi_compression"], 256);
    let t0 = v["first_frame_time_s"].as_f64().unwrap();
    assert!((t0 + 3.0 / 6200.0).abs() < 1e-9);
}
