//! The frame rate (and exposure, first frame, camera) from the files camera software writes
//! beside exported images: Photron `.cih` and `.cihx`, IDT Motion Studio `_config.xsv` and
//! `.mii`, each written here in the shape those programs give them; `--fps` stays the override;
//! `info` says where each value came from and gives no times without a rate.

use assert_cmd::Command;
use splashlab::video::{self, VideoFormat, VideoInfo};
use std::path::{Path, PathBuf};

/// A folder of three 8-bit PNG frames named `{prefix}{n:06}.png`, without the project's
/// `video.json`: what a camera program exports.
fn image_folder(dir: &Path, name: &str, prefix: &str) -> PathBuf {
    let d = dir.join(name);
    std::fs::create_dir_all(&d).unwrap();
    for k in 0..3u8 {
        image::GrayImage::from_fn(8, 6, |x, _| image::Luma([x as u8 * 10 + k]))
            .save(d.join(format!("{prefix}{k:06}.png")))
            .unwrap();
    }
    d
}

/// A PFV-style `.cih`: CRLF lines, `#` section comments, a Shift-JIS comment line.
fn cih(rate: &str) -> Vec<u8> {
    let mut b = Vec::new();
    b.extend_from_slice(b"#Camera Information\r\nDate : 2024/03/05\r\nTime : 14:02:11\r\nCamera Type : FASTCAM SA-Z type 2100K-M-64GB\r\nCamera ID : 11\r\n");
    b.extend_from_slice(b"Comment Text : \x83e\x83X\x83g\r\n"); // "テスト" in Shift-JIS
    b.extend_from_slice(format!("#Record Information\r\nRecord Rate(fps) : {rate}\r\nShutter Speed(s) : 1/40000\r\nTotal Frame : 3\r\nStart Frame : -10\r\nCorrect Trigger Frame : 0\r\nColor Bit : 12\r\nFile Format : png\r\n").as_bytes());
    b.extend_from_slice(b"\r\nEND\r\n");
    b
}

fn open_info(path: &Path) -> VideoInfo {
    video::open(path).unwrap().info().clone()
}

#[test]
fn a_photron_cih_in_the_folder_gives_rate_exposure_start_frame_and_camera() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "C001H001S0001", "C001H001S0001");
    std::fs::write(d.join("C001H001S0001.cih"), cih("20000")).unwrap();
    let src = video::open(&d).unwrap();
    let i = src.info();
    assert_eq!(i.fps, Some(20000.0));
    assert!((i.exposure_s.unwrap() - 25e-6).abs() < 1e-15, "{:?}", i.exposure_s);
    assert_eq!(i.first_frame_number, -10);
    assert_eq!(i.camera.as_deref(), Some("Photron FASTCAM SA-Z type 2100K-M-64GB"));
    assert_eq!(i.source_of("fps"), "Photron .cih file C001H001S0001.cih");
    assert!((src.frame_time_s(0) - -10.0 / 20000.0).abs() < 1e-15);
}

#[test]
fn a_photron_cihx_beside_the_folder_gives_the_rate() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "run7", "run7_");
    let xml = "\u{feff}<?xml version=\"1.0\" encoding=\"UTF-8\"?>\r\n<cih>\r\n <fileInfo><date>2024/03/05</date></fileInfo>\r\n <deviceInfo><deviceName>FASTCAM Nova S12</deviceName></deviceInfo>\r\n <recordInfo>\r\n  <recordRate>12500</recordRate>\r\n  <shutterSpeed>25000</shutterSpeed>\r\n </recordInfo>\r\n</cih>\r\n";
    std::fs::write(dir.path().join("run7.cihx"), xml).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, Some(12500.0));
    assert_eq!(i.camera.as_deref(), Some("Photron FASTCAM Nova S12"));
    // The XML's shutterSpeed is a reciprocal in some versions and seconds in none: left alone.
    assert_eq!(i.exposure_s, None);
    assert_eq!(i.source_of("fps"), "Photron .cihx file run7.cihx");
}

/// An IDT `_config.xsv`: INI sections, the camera's rate under [Acquisition] and an analogue
/// channel with a rate of its own after it.
fn xsv(rate: &str) -> String {
    format!(
        "[General]\r\nVersion=2.16\r\nName=m05q05_001\r\n\r\n[Acquisition]\r\nRate={rate}\r\nExposureNs=62000\r\nFrames=3\r\nImages=3\r\nStartIdx=0\r\nStopIdx=2\r\nStep=1\r\n\r\n[Voltage 1]\r\nEnabled=0\r\nRate=100000\r\nScaleFactor=1\r\nUnits=[V]\r\n"
    )
}

#[test]
fn an_idt_config_xsv_gives_the_acquisition_rate_not_a_channel_rate() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "m05q05_001", "ImgA");
    std::fs::write(d.join("_config.xsv"), xsv("7000")).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, Some(7000.0));
    assert!((i.exposure_s.unwrap() - 62e-6).abs() < 1e-15);
    assert_eq!(i.source_of("fps"), "IDT Motion Studio _config.xsv file _config.xsv");
    // Without an [Acquisition] section the first rate in the file is the camera's.
    std::fs::write(d.join("_config.xsv"), "Rate = 4000\nExposureNs = 1000\n").unwrap();
    assert_eq!(open_info(&d).fps, Some(4000.0));
}

#[test]
fn an_idt_mii_gives_the_film_speed_and_a_second_file_that_disagrees_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "m04q10_002", "ImgA");
    let mii = "Camera name 1 : OS7-S3\r\nFilm speed 1 : 5000\r\nNumber of images 1 : 3\r\nShutter time 1 : 0.000127\r\nAspect ratio of pixels 1 : 1\r\n";
    std::fs::write(d.join("_config.mii"), mii).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, Some(5000.0));
    assert!((i.exposure_s.unwrap() - 127e-6).abs() < 1e-15);
    assert_eq!(i.source_of("fps"), "IDT Motion Studio .mii file _config.mii");
    // A plain "Rate" entry is read too.
    std::fs::write(d.join("_config.mii"), "Rate : 2500 fps\r\n").unwrap();
    assert_eq!(open_info(&d).fps, Some(2500.0));
    // Both IDT files: the acquisition's _config.xsv is preferred, and the disagreement shown.
    std::fs::write(d.join("_config.xsv"), xsv("7000")).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, Some(7000.0));
    let s = i.source_of("fps");
    assert!(
        s.starts_with("IDT Motion Studio _config.xsv file") && s.contains("_config.mii says 2500"),
        "{s}"
    );
}

#[test]
fn the_projects_video_json_and_fps_override_come_first() {
    let dir = tempfile::tempdir().unwrap();
    let mut info = VideoInfo::new("t", "memory", 8, 6, 12);
    info.frame_count = 3;
    info.fps = Some(1000.0);
    let d = dir.path().join("ours");
    let frames = (0..3).map(|k| video::Frame::from_pixel(8, 6, image::Luma([k as u16])));
    video::write_video(&d, VideoFormat::PngFolder, &info, frames).unwrap();
    std::fs::write(d.join("ours.cih"), cih("20000")).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, Some(1000.0), "video.json's rate stands");
    assert_eq!(i.source_of("fps"), "video.json");
    // Values video.json leaves out still come from the camera file.
    assert_eq!(i.camera.as_deref(), Some("Photron FASTCAM SA-Z type 2100K-M-64GB"));
}

#[test]
fn a_rate_that_is_not_a_number_is_set_aside_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "odd", "f");
    std::fs::write(d.join("odd.cih"), cih("fast")).unwrap();
    let i = open_info(&d);
    assert_eq!(i.fps, None);
    let s = i.source_of("fps");
    assert!(s.starts_with("not recorded") && s.contains("odd.cih line 8") && s.contains("fast"), "{s}");
    // Zero and negative rates are no rates either.
    std::fs::write(d.join("odd.cih"), cih("0")).unwrap();
    assert_eq!(open_info(&d).fps, None);
}

#[test]
fn a_gif_and_a_tiff_stack_take_the_rate_from_a_camera_file_named_like_them() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("movie.gif");
    let frames = (0..3u8).map(|k| {
        image::Frame::new(image::RgbaImage::from_pixel(4, 4, image::Rgba([k * 50, k * 50, k * 50, 255])))
    });
    let mut bytes = Vec::new();
    image::codecs::gif::GifEncoder::new(&mut bytes).encode_frames(frames).unwrap();
    std::fs::write(&gif, bytes).unwrap();
    assert_eq!(open_info(&gif).fps, None);
    std::fs::write(dir.path().join("movie.cih"), cih("5333")).unwrap();
    let i = open_info(&gif);
    assert_eq!(i.fps, Some(5333.0));
    assert!(i.playback_delay_s.is_some(), "the playback delay is still reported beside the rate");

    // A stack whose description has no rate (a writer other than the project's).
    let stack = dir.path().join("stack.tif");
    let mut enc = tiff::encoder::TiffEncoder::new(std::fs::File::create(&stack).unwrap()).unwrap();
    for k in 0..3u16 {
        enc.write_image::<tiff::encoder::colortype::Gray16>(4, 4, &[k; 16]).unwrap();
    }
    drop(enc);
    assert_eq!(open_info(&stack).fps, None);
    std::fs::write(dir.path().join("stack.mii"), "Film speed 1 : 8000\r\n").unwrap();
    assert_eq!(open_info(&stack).fps, Some(8000.0));
    assert_eq!(open_info(&stack).source_of("fps"), "IDT Motion Studio .mii file stack.mii");
}

fn bin() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = bin().args(["info".as_ref(), "--json".as_ref(), path.as_os_str()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn info_says_where_values_came_from_and_gives_no_times_without_a_rate() {
    let dir = tempfile::tempdir().unwrap();
    let d = image_folder(dir.path(), "plain", "f");
    // No rate anywhere: no times, no duration, and the human output prints no seconds.
    let v = info_json(&d);
    assert_eq!(v["fps"], serde_json::Value::Null);
    assert_eq!(v["first_frame_time_s"], serde_json::Value::Null);
    assert_eq!(v["last_frame_time_s"], serde_json::Value::Null);
    assert_eq!(v["duration_s"], serde_json::Value::Null);
    assert_eq!(v["sources"]["fps"], "not recorded");
    assert_eq!(v["sources"]["frame_times"], "not recorded");
    let out = bin().arg("info").arg(&d).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("not recorded") && !text.contains(" s after") && !text.contains("duration"),
        "{text}"
    );

    // With a camera file: times and duration, and the file named as the source.
    std::fs::write(d.join("plain.cih"), cih("4000")).unwrap();
    let v = info_json(&d);
    assert_eq!(v["fps"], 4000.0);
    assert_eq!(v["sources"]["fps"], "Photron .cih file plain.cih");
    assert_eq!(v["first_frame_time_s"], -10.0 / 4000.0);
    assert_eq!(v["last_frame_time_s"], -8.0 / 4000.0);
    assert_eq!(v["duration_s"], 3.0 / 4000.0);
    let out = bin().arg("info").arg(&d).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("4000 frames/s (from Photron .cih file plain.cih)"), "{text}");
}

#[test]
fn analyze_takes_the_rate_from_a_cih_and_fps_overrides_it() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/synth-bounce-side.toml");
    let s = dir.path().join("s");
    bin()
        .args(["synth", scene.to_str().unwrap(), "--format", "png", "--out"])
        .arg(&s)
        .args(["--set", "drop.frames_after_impact=20", "--set", "camera.height=240"])
        .args(["--set", "camera.plate_y_px=190.5", "--set", "camera.fps=3000"])
        .assert()
        .success();
    // As a camera program would leave it: the images and its own file, no video.json.
    std::fs::remove_file(s.join("frames/video.json")).unwrap();
    std::fs::write(s.join("frames.cih"), "Record Rate(fps) : 3000\r\n").unwrap();
    let speed = |extra: &[&str], out: &str| -> f64 {
        bin()
            .arg("analyze")
            .arg(s.join("frames"))
            .args(["--view", "side", "--scale-um-per-px", "20", "--quiet"])
            .args(extra)
            .arg("--out")
            .arg(dir.path().join(out))
            .assert()
            .success();
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(out).join("summary.json")).unwrap(),
        )
        .unwrap();
        j["impact_speed_m_s"].as_f64().unwrap()
    };
    let from_cih = speed(&[], "a");
    assert!((from_cih - 0.5).abs() < 0.005, "U = {from_cih} m/s at the .cih's 3000 frames/s");
    // Twice the rate: the drop covers the same pixels in half the time.
    let overridden = speed(&["--fps", "6000"], "b");
    assert!((1.8..2.05).contains(&(overridden / from_cih)), "U = {overridden} m/s with --fps 6000");
}
