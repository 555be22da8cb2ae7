//! The GIF reader: a GIF the test writes with known grey values (and a patch frame that must be
//! composited over the frame before it), and the two published movies in `../shared` when they
//! are there.

use image::codecs::gif::GifEncoder;
use image::{Delay, Frame as AnimationFrame, Rgba, RgbaImage};
use splashlab::video;
use std::path::{Path, PathBuf};

/// Grey value of pixel (x, y) in frame k of the test's own GIF (at most 35 grey levels a frame,
/// so the encoder keeps them exactly).
fn grey(k: u32, x: u32, y: u32) -> u8 {
    (40 * k + 20 * x + 3 * y) as u8
}

/// Write a 7×5 GIF: frames 0 and 2 whole, frame 1 a 2×2 patch of value 250 at (3, 2), every
/// frame shown for 40 ms.
fn write_test_gif(path: &Path) {
    let whole = |k: u32| {
        RgbaImage::from_fn(7, 5, |x, y| {
            let v = grey(k, x, y);
            Rgba([v, v, v, 255])
        })
    };
    let patch = RgbaImage::from_pixel(2, 2, Rgba([250, 250, 250, 255]));
    let delay = Delay::from_numer_denom_ms(40, 1);
    let frames = vec![
        AnimationFrame::from_parts(whole(0), 0, 0, delay),
        AnimationFrame::from_parts(patch, 0, 0, delay),
        AnimationFrame::from_parts(whole(2), 0, 0, delay),
    ];
    let mut bytes = Vec::new();
    GifEncoder::new(&mut bytes).encode_frames(frames).unwrap();
    // The encoder asks for each frame to be cleared after it is shown: make frame 0 stay (its
    // graphic control extension 0x21 0xF9 0x04, disposal method 1 in bits 2-4 of the next byte).
    let gce = bytes.windows(3).position(|w| w == [0x21, 0xF9, 0x04]).expect("frame 0's control block");
    bytes[gce + 3] = (bytes[gce + 3] & !0x1C) | (1 << 2);
    // The encoder writes every frame at (0, 0): move the patch's image descriptor (0x2C, left,
    // top, width 2, height 2) to (3, 2).
    let descriptor = [0x2C, 0, 0, 0, 0, 2, 0, 2, 0];
    let at = bytes.windows(9).position(|w| w == descriptor).expect("the patch's image descriptor");
    bytes[at + 1] = 3;
    bytes[at + 3] = 2;
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn a_written_gif_reads_back_as_8_bit_grey_composited_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("known.gif");
    write_test_gif(&path);
    let mut src = video::open(&path).unwrap();
    let info = src.info().clone();
    assert_eq!(info.format, "gif");
    assert_eq!((info.width, info.height, info.frame_count, info.bit_depth), (7, 5, 3, 8));
    assert_eq!(info.fps, None, "a GIF's delay is the playback speed, not the camera's rate");
    assert_eq!(info.playback_delay_s, Some(0.04));
    for k in [0u32, 2] {
        let f = src.read_frame(k as usize).unwrap();
        for (x, y, p) in f.enumerate_pixels() {
            assert_eq!(p.0[0], grey(k, x, y) as u16, "frame {k} at ({x}, {y})");
        }
    }
    let f = src.read_frame(1).unwrap();
    for (x, y, p) in f.enumerate_pixels() {
        let in_patch = (3..5).contains(&x) && (2..4).contains(&y);
        let want = if in_patch { 250 } else { grey(0, x, y) as u16 };
        assert_eq!(p.0[0], want, "frame 1 (a patch over frame 0) at ({x}, {y})");
    }
    assert!(src.read_frame(3).is_err());
    // No rate: frame times are frame numbers, and nothing pretends they are seconds.
    assert_eq!(src.frame_time_s(2), 2.0);
}

#[test]
fn colour_gif_pixels_become_luma_like_the_image_folder_reader() {
    let dir = tempfile::tempdir().unwrap();
    let colours = [[255u8, 0, 0], [0, 255, 0], [0, 0, 255], [200, 120, 40]];
    let img = RgbaImage::from_fn(4, 1, |x, _| {
        let [r, g, b] = colours[x as usize];
        Rgba([r, g, b, 255])
    });
    let gif = dir.path().join("colour.gif");
    let mut bytes = Vec::new();
    GifEncoder::new(&mut bytes).encode_frames([AnimationFrame::new(img.clone())]).unwrap();
    std::fs::write(&gif, bytes).unwrap();
    // The same picture as a PNG in a folder, through the folder reader.
    let folder = dir.path().join("png");
    std::fs::create_dir(&folder).unwrap();
    img.save(folder.join("f_0.png")).unwrap();
    let from_gif = video::open(&gif).unwrap().read_frame(0).unwrap();
    let from_png = video::open(&folder).unwrap().read_frame(0).unwrap();
    assert_eq!(from_gif.as_raw(), from_png.as_raw());
    // Rec. 709 weights: pure red is dark, pure green bright.
    assert!(from_gif.as_raw()[0] < 60 && from_gif.as_raw()[1] > 170, "{:?}", from_gif.as_raw());
}

fn shared_movie(name: &str) -> Option<PathBuf> {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real/low-weber-rebound").join(name);
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipped: {} is absent", p.display());
        None
    }
}

/// Mean grey of a frame (the reader's 0..255 values).
fn mean(f: &video::Frame) -> f64 {
    f.as_raw().iter().map(|&v| v as f64).sum::<f64>() / f.as_raw().len() as f64
}

#[test]
fn the_published_movies_read_with_their_frame_counts_and_no_rate() {
    // Means of frames 0 and 35 measured independently with Pillow 13 (frames composited to
    // RGBA, grey = (2126 R + 7152 G + 722 B) / 10000 rounded to the nearest integer; frame 0 of
    // movie 5 agrees pixel for pixel).
    let cases =
        [("movie5.gif", 71, 640, 336, 231.6826, 232.6715), ("movie7.gif", 119, 640, 431, 220.3771, 221.1949)];
    for (name, frames, w, h, mean0, mean35) in cases {
        let Some(path) = shared_movie(name) else { continue };
        let mut src = video::open(&path).unwrap();
        let info = src.info().clone();
        assert_eq!((info.frame_count, info.width, info.height, info.bit_depth), (frames, w, h, 8), "{name}");
        assert_eq!(info.fps, None, "{name}: the GIF records no camera rate");
        assert_eq!(info.playback_delay_s, Some(0.1), "{name}");
        let f0 = src.read_frame(0).unwrap();
        let f35 = src.read_frame(35).unwrap();
        let last = src.read_frame(frames - 1).unwrap();
        assert!(f0.as_raw().iter().all(|&v| v <= 255));
        assert!((mean(&f0) - mean0).abs() < 1e-3, "{name}: frame 0 mean {} against {mean0}", mean(&f0));
        assert!((mean(&f35) - mean35).abs() < 1e-3, "{name}: frame 35 mean {} against {mean35}", mean(&f35));
        assert_ne!(f0.as_raw(), last.as_raw(), "{name}: the drops move");
    }
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args(["info".as_ref(), "--json".as_ref(), path.as_os_str()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn info_and_convert_give_a_gif_no_times_and_keep_its_playback_delay_apart() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("known.gif");
    write_test_gif(&path);
    let v = info_json(&path);
    assert_eq!(v["format"], "gif");
    assert_eq!(v["fps"], serde_json::Value::Null);
    assert_eq!(v["playback_delay_s"], 0.04);
    assert_eq!(v["first_frame_time_s"], serde_json::Value::Null);
    assert_eq!(v["duration_s"], serde_json::Value::Null);
    assert_eq!(v["sources"]["fps"], "not recorded");
    assert_eq!(v["sources"]["playback_delay_s"], "GIF frame delays");
    // Converted to a folder of PNGs, the frame numbers are not stored as times.
    let out = dir.path().join("frames");
    assert_cmd::Command::cargo_bin("splashlab")
        .unwrap()
        .args([
            "convert".as_ref(),
            path.as_os_str(),
            out.as_os_str(),
            "--format".as_ref(),
            "png".as_ref(),
            "-q".as_ref(),
        ])
        .assert()
        .success();
    let v = info_json(&out);
    assert_eq!((v["frame_count"].as_u64(), v["bit_depth"].as_u64()), (Some(3), Some(8)));
    assert_eq!(v["last_frame_time_s"], serde_json::Value::Null);
    assert_eq!(v["sources"]["frame_times"], "not recorded");
}
