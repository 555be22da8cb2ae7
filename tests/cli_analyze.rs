//! `splashlab synth`, `analyze` and `batch` through the binary, in a temporary folder.

use assert_cmd::Command;
use predicates::prelude::*;
use predicates::str::contains;
use splashlab::video::synth::{BallisticDrop, ImpactOutcome, SynthCamera, SynthFrame, SynthVideo};
use splashlab::video::{write_video, FrameSource, VideoFormat};
use splashlab::view::View;
use std::path::Path;

fn bin() -> Command {
    Command::cargo_bin("splashlab").unwrap()
}

fn camera(view: View, seed: u64) -> SynthCamera {
    SynthCamera { fps: 3000.0, seed, ..SynthCamera::new(view, 100, 200) }
}

fn write(video: &SynthVideo, path: &Path) {
    let n = video.frames().len();
    write_video(path, VideoFormat::Tiff, video.info(), (0..n).map(|i| video.render(i))).unwrap();
}

fn bounce() -> BallisticDrop {
    BallisticDrop {
        impact_speed_m_s: 0.5,
        frames_before_impact: 26,
        frames_after_impact: 20,
        outcome: ImpactOutcome::Bounce { restitution: 0.2 },
        ..BallisticDrop::default()
    }
}

#[test]
fn synth_then_analyze_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/synth-bounce-side.toml");
    bin()
        .args(["synth", scene.to_str().unwrap(), "--out"])
        .arg(dir.path().join("s"))
        .args([
            "--set",
            "drop.frames_after_impact=20",
            "--set",
            "camera.height=240",
            "--set",
            "camera.plate_y_px=190.5",
        ])
        .assert()
        .success();
    let truth = std::fs::read_to_string(dir.path().join("s/truth.csv")).unwrap();
    assert!(truth.starts_with("frame,time_s,kind,id,x_px,y_px,radius_x_px,radius_y_px,inside_frame"));
    bin()
        .args(["analyze"])
        .arg(dir.path().join("s/video.tif"))
        .args([
            "--view",
            "side",
            "--scale-um-per-px",
            "20",
            "--particle",
            "P3",
            "--liquid",
            "silicone-oil-1055",
            "--quiet",
            "--out",
        ])
        .arg(dir.path().join("a"))
        .assert()
        .success()
        .stdout(contains("impact frame 34"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a/summary.json")).unwrap()).unwrap();
    assert!((s["impact_speed_m_s"].as_f64().unwrap() - 0.5).abs() < 0.005);
    assert_eq!(s["bounced"], true);
    assert_eq!(s["splashed"], false);
    assert!(s["droplet_ep_max_j"].as_f64().unwrap() > 0.0);
    for f in ["frames.csv", "ejecta.csv", "height.svg", "review.html", "overlays/frame_00034.png"] {
        assert!(dir.path().join("a").join(f).exists(), "{f}");
    }
}

#[test]
fn synth_writes_packed_10_bit_cine_that_reads_back_and_analyses() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/synth-bounce-side.toml");
    bin()
        .args(["synth", scene.to_str().unwrap(), "--format", "cine-packed10", "--out"])
        .arg(dir.path().join("s"))
        .args(["--set", "drop.frames_after_impact=20", "--set", "camera.height=240"])
        .args(["--set", "camera.plate_y_px=190.5"])
        .assert()
        .success();
    let video = dir.path().join("s/video.cine");
    let info = splashlab::video::open(&video).unwrap();
    assert_eq!(info.info().format, "cine");
    assert!(info.len() > 20);
    bin()
        .arg("analyze")
        .arg(&video)
        .args(["--view", "side", "--scale-um-per-px", "20", "--quiet", "--out"])
        .arg(dir.path().join("a"))
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("a/summary.json")).unwrap()).unwrap();
    // Packed 10-bit quantises through the LUT; the free-fall fit must still give U within 1 %.
    assert!((s["impact_speed_m_s"].as_f64().unwrap() - 0.5).abs() < 0.005, "{s}");
}

#[test]
fn a_video_without_a_drop_is_bad_input_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let video = SynthVideo::new(camera(View::Side, 3), vec![SynthFrame::default(); 12], 0.0);
    write(&video, &dir.path().join("empty.tif"));
    bin()
        .arg("analyze")
        .arg(dir.path().join("empty.tif"))
        .args(["--view", "side", "--scale-um-per-px", "20", "--out"])
        .arg(dir.path().join("out"))
        .assert()
        .code(2)
        .stderr(
            contains("empty.tif")
                .and(contains("nothing in the recording moves"))
                .and(contains("no drop is in view")),
        );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn a_drop_that_never_reaches_the_plate_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let drop =
        BallisticDrop { frames_after_impact: 0, frames_before_impact: 22, impact_phase: 0.0, ..bounce() };
    // Stop three frames short of the plate.
    let cam = camera(View::Side, 4);
    let mut frames = drop.frames(&cam).0;
    frames.truncate(19);
    write(&SynthVideo::new(cam, frames, 0.0), &dir.path().join("short.tif"));
    bin()
        .arg("analyze")
        .arg(dir.path().join("short.tif"))
        .args(["--view", "side", "--scale-um-per-px", "20", "--out"])
        .arg(dir.path().join("out"))
        .assert()
        .code(2)
        .stderr(contains("the drop never reaches the plate"));
}

#[test]
fn bad_flags_and_missing_files_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    bin()
        .args(["analyze", "nope.cine", "--view", "side", "--scale-um-per-px", "20", "--out"])
        .arg(dir.path().join("o"))
        .assert()
        .code(2)
        .stderr(contains("nope.cine"));
    write(&bounce().video(&camera(View::Side, 5)), &dir.path().join("v.tif"));
    bin()
        .arg("analyze")
        .arg(dir.path().join("v.tif"))
        .args(["--view", "side", "--scale-um-per-px", "20", "--threshold", "1.5", "--out"])
        .arg(dir.path().join("o"))
        .assert()
        .code(2)
        .stderr(contains("--threshold"));
    // The region and the background: each bad value named, exit 2, no output folder.
    let small = dir.path().join("small.png");
    image::GrayImage::from_pixel(8, 8, image::Luma([200])).save(&small).unwrap();
    let size_of_frame = format!("{}", camera(View::Side, 5).width);
    for (flag, value, says) in [
        ("--roi", "1,2,3".to_string(), "X0,Y0,X1,Y1"),
        ("--roi", format!("0,0,{}0,10", size_of_frame), "within the"),
        ("--background", dir.path().join("none.png").display().to_string(), "no such file"),
        ("--background", small.display().to_string(), "same scene and size"),
        ("--background-frames", "5..5000".to_string(), "--background-frames"),
    ] {
        bin()
            .arg("analyze")
            .arg(dir.path().join("v.tif"))
            .args(["--view", "side", "--scale-um-per-px", "20", flag, &value, "--out"])
            .arg(dir.path().join("o"))
            .assert()
            .code(2)
            .stderr(contains(says));
        assert!(!dir.path().join("o").exists(), "{flag} {value}: an output was left");
    }
}

#[test]
fn batch_keeps_the_good_runs_reports_the_bad_and_skips_unchanged_runs_on_rerun() {
    let dir = tempfile::tempdir().unwrap();
    let vids = dir.path().join("videos");
    std::fs::create_dir(&vids).unwrap();
    write(&bounce().video(&camera(View::Side, 6)), &vids.join("bounce.tif"));
    let stick = BallisticDrop {
        outcome: ImpactOutcome::Stick { final_height_fraction: 0.6, spreading_time_s: 2e-3 },
        ..bounce()
    };
    write(&stick.video(&camera(View::Side, 7)), &vids.join("stick.tif"));
    let manifest = dir.path().join("manifest.csv");
    let good = "run_id,video,view,scale_um_per_px,particle,liquid\n\
         b1,videos/bounce.tif,side,20,P3,silicone-oil-1055\n\
         s1,videos/stick.tif,side,20,P2,water\n";
    // A missing recording and an unknown liquid: refused whole before any run, both named.
    std::fs::write(
        &manifest,
        format!("{good}gone,videos/missing.tif,side,20,P2,water\nhoney,videos/bounce.tif,side,20,P2,honey\n"),
    )
    .unwrap();
    let out = dir.path().join("out");
    bin().args(["batch", manifest.to_str().unwrap(), "--quiet", "--out"]).arg(&out).assert().code(2).stderr(
        contains("2 of 4 rows cannot be analysed, so nothing was run")
            .and(contains("line 4, column video: no such file"))
            .and(contains("missing.tif"))
            .and(contains("line 5, column liquid"))
            .and(contains("unknown liquid `honey`")),
    );
    assert!(!out.exists(), "a refused batch writes nothing");
    // A recording that exists but cannot be read fails its run; the others go on.
    std::fs::write(vids.join("broken.tif"), b"not a tiff").unwrap();
    std::fs::write(&manifest, format!("{good}broken,videos/broken.tif,side,20,P2,water\n")).unwrap();
    bin()
        .args(["batch", manifest.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("1 of 3 runs failed"));
    let text = std::fs::read_to_string(out.join("outcomes.csv")).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.starts_with(
        "run_id,video,particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,\
         impact_speed_m_s,impact_speed_err_m_s,particle_weber,stokes,splashed,ejected_count,bounced,ep_over_ek,\
         max_rise_m,status,error"
    ));
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers = rdr.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 3);
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (status, error, bounced, we) = (col("status"), col("error"), col("bounced"), col("particle_weber"));
    assert_eq!(&rows[0][status], "ok");
    assert_eq!(&rows[0][bounced], "true");
    assert_eq!(&rows[1][status], "ok");
    assert_eq!(&rows[1][bounced], "false");
    // We_p = ρ r U² / σ for P2 in water at the measured U ≈ 0.5 m/s.
    let we_p: f64 = rows[1][we].parse().unwrap();
    assert!((we_p / (3840.0 * 138e-6 * 0.25 / 0.072) - 1.0).abs() < 0.03, "{we_p}");
    // The drop's We = ρ_susp U² D₀ / σ, ρ_susp = φ ρ_p + (1 − φ) ρ_l with water's 998 kg/m³ and
    // the default φ = 0.59; its error from U's and D₀'s.
    let f = |name: &str| -> f64 { rows[1][col(name)].parse().unwrap_or_else(|_| panic!("{name}")) };
    assert_eq!((f("liquid_density_kg_m3"), f("packing_fraction")), (998.0, 0.59));
    let rho = 0.59 * 3840.0 + 0.41 * 998.0;
    assert!((f("suspension_density_kg_m3") - rho).abs() < 1e-9);
    let (u, du, d0, dd) = (f("impact_speed_m_s"), f("impact_speed_err_m_s"), f("d0_m"), f("d0_err_m"));
    let we_d = rho * u * u * d0 / 0.072;
    assert!((f("drop_weber") / we_d - 1.0).abs() < 1e-12, "{} against {we_d}", f("drop_weber"));
    let err = we_d * ((2.0 * du / u).powi(2) + (dd / d0).powi(2)).sqrt();
    assert!((f("drop_weber_err") / err - 1.0).abs() < 1e-9);
    assert_eq!(&rows[2][status], "failed");
    assert!(rows[2][error].contains("broken.tif"), "{}", &rows[2][error]);
    assert!(out.join("runs/b1/summary.json").exists());
    // index.html: every run with its status, the good ones linked to their review pages.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    for id in ["b1", "s1"] {
        assert!(index.contains(&format!("<a href=\"runs/{id}/review.html\">{id}</a>")), "{id} not linked");
        assert!(out.join("runs").join(id).join("review.html").is_file(), "{id}: no review.html");
        assert!(index.contains(&format!("<tr data-run=\"{id}\" data-status=\"ok\">")));
    }
    assert!(index.contains("<tr data-run=\"broken\" data-status=\"failed\">"));
    assert!(!index.contains("runs/broken/"), "broken has no page to link");

    // Rerun: both good runs come from the cache; touching one video reanalyses it.
    bin()
        .args(["batch", manifest.to_str().unwrap(), "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stdout(contains("2 unchanged"));
    std::fs::write(
        &manifest,
        std::fs::read_to_string(&manifest)
            .unwrap()
            .replace("s1,videos/stick.tif,side,20,P2", "s1,videos/stick.tif,side,20,P1"),
    )
    .unwrap();
    bin()
        .args(["batch", manifest.to_str().unwrap(), "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stdout(contains("1 unchanged"));
}

#[test]
fn a_dry_drop_needs_no_liquid_and_a_liquid_drop_no_particle() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("v.tif");
    write(&bounce().video(&camera(View::Side, 3)), &video);
    let ep = |materials: &[&str], name: &str| -> f64 {
        let out = dir.path().join(name);
        bin()
            .arg("analyze")
            .arg(&video)
            .args(["--view", "side", "--scale-um-per-px", "20", "--quiet", "--out"])
            .arg(&out)
            .args(materials)
            .assert()
            .success();
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        s["droplet_ep_max_j"].as_f64().unwrap_or_else(|| panic!("{name}: no droplet_ep_max_j in {s}"))
    };
    let wet = ep(&["--particle", "P3", "--liquid", "silicone-oil-1055"], "wet");
    let dry = ep(&["--particle", "P3"], "dry");
    let oil = ep(&["--liquid", "silicone-oil-1055"], "oil");
    // The same drop and rise: E_p scales with the drop's mean density, air filling a dry drop's pores.
    let m = splashlab::materials::Materials::builtin();
    let origin = splashlab::materials::Origin::Option("test".into());
    let rho_p = m.particle("P3", &origin).unwrap().density_kg_m3;
    let rho_l = m.liquid("silicone-oil-1055", &origin).unwrap().density_kg_m3;
    let phi = 0.59;
    let mix = phi * rho_p + (1.0 - phi) * rho_l;
    let air = splashlab::physics::AIR_DENSITY_KG_M3;
    assert!((dry / wet - (phi * rho_p + (1.0 - phi) * air) / mix).abs() < 1e-9, "{dry} {wet}");
    assert!((oil / wet - rho_l / mix).abs() < 1e-9, "{oil} {wet}");
}

#[test]
fn a_wrong_scale_is_named_by_its_setting_in_the_summary_and_by_its_flag_on_the_console() {
    let dir = tempfile::tempdir().unwrap();
    let video = dir.path().join("v.tif");
    write(&bounce().video(&camera(View::Side, 5)), &video);
    let out = dir.path().join("out");
    // 20 µm/px typed in millimetres.
    let run = bin()
        .arg("analyze")
        .arg(&video)
        .args(["--view", "side", "--scale-um-per-px", "0.02", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("the scale (--scale-um-per-px) or the frame rate (--fps)"), "{stderr}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let w: Vec<&str> = s["warnings"].as_array().unwrap().iter().filter_map(|w| w.as_str()).collect();
    assert!(w.iter().any(|w| w.contains("the scale (scale_um_per_px) or the frame rate (fps)")), "{w:?}");
    assert!(w.iter().all(|w| !w.contains("--")), "a flag in the library's words: {w:?}");
}
