//! Bad recordings through the binary: each gives exit status 2 and a message naming the file
//! and the byte offset or frame, never a panic; a failed conversion leaves nothing behind.

use assert_cmd::Command;
use splashlab::video::{self, Frame, VideoFormat, VideoInfo};
use std::path::{Path, PathBuf};

/// A small valid 16-bit .cine made by the project's writer: 16×8, 3 frames.
fn good_cine(dir: &Path) -> Vec<u8> {
    let mut info = VideoInfo::new("test", "memory", 16, 8, 12);
    info.frame_count = 3;
    info.fps = Some(1000.0);
    let frames = (0..3).map(|k| Frame::from_fn(16, 8, |x, y| image::Luma([(x + y + k) as u16])));
    let p = dir.join("good.cine");
    video::write_video(&p, VideoFormat::Cine16, &info, frames).unwrap();
    std::fs::read(p).unwrap()
}

fn put_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// Run `splashlab ARGS`, expect exit status 2 and every piece of `wanted` in stderr.
fn expect_bad(args: &[&std::ffi::OsStr], wanted: &[&str]) -> String {
    let out = Command::cargo_bin("splashlab").unwrap().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "expected exit 2 for {args:?}; stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for w in wanted {
        assert!(err.contains(w), "stderr lacks {w:?}: {err}");
    }
    err
}

fn info_of(path: &Path, wanted: &[&str]) -> String {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let mut all = vec![name.as_str()];
    all.extend_from_slice(wanted);
    expect_bad(&["info".as_ref(), path.as_os_str()], &all)
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn damaged_cine_headers_name_the_byte() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_cine(dir.path());
    let d = dir.path();

    info_of(&write(d, "short.cine", &good[..30]), &["byte 0", "44-byte header"]);
    let mut b = good.clone();
    b[0] = b'X';
    info_of(&write(d, "magic.cine", &b), &["byte 0", "\"CI\""]);
    let mut b = good.clone();
    put_u32(&mut b, 32, good.len() as u32 + 10);
    info_of(&write(d, "offsets.cine", &b), &["byte 20", "offsets table"]);
    let mut b = good.clone();
    put_u32(&mut b, 28, u32::MAX - 8);
    info_of(&write(d, "setup.cine", &b), &["byte 28", "OffSetup"]);
    let mut b = good.clone();
    put_u32(&mut b, 24, 1 << 30);
    info_of(&write(d, "bitmap.cine", &b), &["byte 24", "OffImageHeader"]);
    let mut b = good.clone();
    put_u32(&mut b, 44 + 4, 100_000);
    info_of(&write(d, "wide.cine", &b), &["byte 48", "biWidth 100000"]);
    let mut b = good.clone();
    put_u32(&mut b, 44 + 4, 60_000);
    put_u32(&mut b, 44 + 8, 60_000);
    info_of(&write(d, "huge.cine", &b), &["byte 48", "more than the whole file"]);
    let mut b = good.clone();
    put_u32(&mut b, 20, 1_000_000);
    info_of(&write(d, "count_big.cine", &b), &["byte 20", "ImageCount 1000000"]);
    let mut b = good.clone();
    put_u32(&mut b, 20, 2);
    info_of(&write(d, "count_small.cine", &b), &["byte 20", "does not match"]);
    let mut b = good.clone();
    b[4] = 1;
    info_of(&write(d, "jpeg.cine", &b), &["byte 4", "JPEG"]);
    let mut b = good.clone();
    b[4] = 2;
    info_of(&write(d, "bayer.cine", &b), &["byte 4", "raw Bayer"]);
    let mut b = good.clone();
    b[44 + 14] = 24;
    info_of(&write(d, "colour.cine", &b), &["byte 58", "colour"]);
    let mut b = good.clone();
    put_u32(&mut b, 84 + 808, 3);
    info_of(&write(d, "cfa.cine", &b), &["byte 892", "CFA 3"]);
    let mut b = good.clone();
    b[84 + 140] = b'X';
    info_of(&write(d, "mark.cine", &b), &["byte 224", "\"ST\""]);
}

#[test]
fn damaged_cine_images_name_the_frame() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_cine(dir.path());
    let d = dir.path();
    // Cut into the last image.
    info_of(&write(d, "truncated.cine", &good[..good.len() - 10]), &["frame 2", "past the end"]);
    // Point frame 1's offset past the end of the file.
    let table = u32::from_le_bytes(good[32..36].try_into().unwrap()) as usize;
    let mut b = good.clone();
    b[table + 8..table + 16].copy_from_slice(&(good.len() as u64 * 3).to_le_bytes());
    info_of(&write(d, "offset_past.cine", &b), &["frame 1", "past the end"]);
    // Frame 0's offset inside the headers.
    let mut b = good.clone();
    b[table..table + 8].copy_from_slice(&100u64.to_le_bytes());
    info_of(&write(d, "offset_inside.cine", &b), &["frame 0", "offsets table"]);
    // A huge AnnotationSize is found when the frame is read: convert names the frame and
    // leaves no output.
    let first_image = u64::from_le_bytes(good[table + 16..table + 24].try_into().unwrap()) as usize;
    let mut b = good.clone();
    put_u32(&mut b, first_image, 1 << 30);
    let p = write(d, "annotation.cine", &b);
    let out = d.join("out.tif");
    expect_bad(
        &["convert".as_ref(), p.as_os_str(), out.as_os_str(), "-q".as_ref()],
        &["annotation.cine", "frame 2", "AnnotationSize"],
    );
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(d)
            .unwrap()
            .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(".out"))
            .count(),
        0
    );
}

#[test]
fn damaged_tiffs_and_folders_name_the_file_and_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut info = VideoInfo::new("test", "memory", 16, 8, 16);
    info.frame_count = 3;
    let frames: Vec<Frame> =
        (0..3).map(|k| Frame::from_fn(16, 8, |x, _| image::Luma([x as u16 * 100 + k]))).collect();
    let stack = d.join("stack.tif");
    video::write_video(&stack, VideoFormat::Tiff, &info, frames.clone()).unwrap();
    let bytes = std::fs::read(&stack).unwrap();

    info_of(&write(d, "not_a.tif", b"hello, this is not a TIFF"), &["byte 0"]);
    info_of(&write(d, "cut.tif", &bytes[..bytes.len() / 2]), &["frame"]);
    info_of(&write(d, "empty.cine", b""), &["byte 0"]);

    // A folder whose second image is garbage: info reads frame 0 only; convert names the file.
    let seq = d.join("seq");
    video::write_video(&seq, VideoFormat::PngFolder, &info, frames.clone()).unwrap();
    std::fs::write(seq.join("frame_000001.png"), b"\x89PNG\r\n\x1a\n garbage").unwrap();
    let out = d.join("out_frames");
    expect_bad(
        &["convert".as_ref(), seq.as_os_str(), out.as_os_str(), "-q".as_ref()],
        &["frame_000001.png", "frame 1"],
    );
    assert!(!out.exists(), "a failed conversion leaves nothing");

    // A folder whose images differ in size.
    let seq2 = d.join("seq2");
    video::write_video(&seq2, VideoFormat::PngFolder, &info, frames).unwrap();
    Frame::new(5, 5).save(seq2.join("frame_000002.png")).unwrap();
    expect_bad(
        &["convert".as_ref(), seq2.as_os_str(), out.as_os_str(), "-q".as_ref()],
        &["frame_000002.png", "frame 2", "5×5"],
    );

    // An empty folder, a missing path, an unknown file.
    let empty = d.join("empty");
    std::fs::create_dir(&empty).unwrap();
    info_of(&empty, &["no images"]);
    info_of(&d.join("missing.cine"), &[]);
    info_of(&write(d, "notes.txt", b"some text"), &["byte 0"]);
}

/// A small valid GIF made with the `image` crate's encoder: 16×8, 3 frames.
fn good_gif() -> Vec<u8> {
    use image::codecs::gif::GifEncoder;
    let frames = (0..3u32).map(|k| {
        image::Frame::new(image::RgbaImage::from_fn(16, 8, |x, y| {
            let v = (10 * x + 5 * y + 40 * k) as u8;
            image::Rgba([v, v, v, 255])
        }))
    });
    let mut bytes = Vec::new();
    GifEncoder::new(&mut bytes).encode_frames(frames).unwrap();
    bytes
}

#[test]
fn damaged_gifs_name_the_file_and_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = good_gif();
    // The file as written reads.
    let ok = write(d, "good.gif", &good);
    let out =
        Command::cargo_bin("splashlab").unwrap().args(["info".as_ref(), ok.as_os_str()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // Cut inside the last frame, cut inside the first, only the signature.
    info_of(&write(d, "cut_late.gif", &good[..good.len() - 20]), &["frame 2", "ends before"]);
    info_of(&write(d, "cut_early.gif", &good[..good.len() / 4]), &["frame 0", "ends before"]);
    info_of(&write(d, "signature.gif", b"GIF89a"), &["header", "ends before"]);
    // A valid header and screen descriptor, then bytes that are no GIF block.
    let mut b = good[..13].to_vec();
    b.extend_from_slice(b"this is not a GIF block, only text after the header");
    info_of(&write(d, "garbage.gif", &b), &["frame 0", "cannot decode"]);
    // The screen descriptor: 0 pixels wide, and a screen far larger than the file could fill.
    let mut b = good.clone();
    b[6..8].copy_from_slice(&0u16.to_le_bytes());
    info_of(&write(d, "zero.gif", &b), &["byte 6", "0×8"]);
    let mut b = good.clone();
    b[6..10].copy_from_slice(&[0xFF, 0xFF, 0xFF, 0xFF]);
    info_of(&write(d, "huge.gif", &b), &["byte 6", "65535×65535", "more than"]);
    // A file named .gif that is not one.
    info_of(&write(d, "notes.gif", b"plain text, no GIF"), &["byte 0", "GIF89a"]);
    // convert names the file and leaves nothing behind.
    let cut = d.join("cut_late.gif");
    let out = d.join("from_gif.tif");
    expect_bad(&["convert".as_ref(), cut.as_os_str(), out.as_os_str(), "-q".as_ref()], &["cut_late.gif"]);
    assert!(!out.exists());
}

#[test]
fn bad_convert_options_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    good_cine(dir.path());
    let p = dir.path().join("good.cine");
    let out = dir.path().join("o.tif");
    expect_bad(
        &["convert".as_ref(), p.as_os_str(), out.as_os_str(), "--frames".as_ref(), "2..9".as_ref()],
        &["--frames", "0..3"],
    );
    expect_bad(&["convert".as_ref(), p.as_os_str(), p.as_os_str()], &["OUT"]);
    assert!(!out.exists());
}

#[test]
fn an_output_name_of_a_format_not_written_is_refused_not_guessed() {
    let dir = tempfile::tempdir().unwrap();
    good_cine(dir.path());
    let p = dir.path().join("good.cine");
    for name in ["x.avi", "x.mp4", "x.png"] {
        let out = dir.path().join(name);
        let ext = name.rsplit('.').next().unwrap();
        let err = expect_bad(
            &["convert".as_ref(), p.as_os_str(), out.as_os_str()],
            &[name, &format!("not .{ext}"), ".cine"],
        );
        assert!(!out.exists(), "{name} written: {err}");
    }
    // With --format saying what to write, the name is the user's choice.
    let out = dir.path().join("frames.d");
    let st = Command::cargo_bin("splashlab")
        .unwrap()
        .args([
            "convert".as_ref(),
            p.as_os_str(),
            out.as_os_str(),
            "--format".as_ref(),
            "png".as_ref(),
            "-q".as_ref(),
        ])
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    assert!(out.join("frame_000000.png").exists());
    // A film name simulate could not write is refused before the run.
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/bounce-2d.toml");
    let run = dir.path().join("run");
    expect_bad(
        &[
            "simulate".as_ref(),
            scene.as_os_str(),
            "--out".as_ref(),
            run.as_os_str(),
            "--render".as_ref(),
            "side".as_ref(),
            "--render-file".as_ref(),
            "film.avi".as_ref(),
        ],
        &["--render-file", "not .avi"],
    );
    assert!(!run.exists());
}
