//! `splashlab synth`: a synthetic impact video with known truth.

use super::scene_kind::{self, SceneKind};
use crate::cli::SynthArgs;
use serde::{Deserialize, Serialize};
use splashlab::config::{self, Override};
use splashlab::fsutil::{write_atomic, StagedDir};
use splashlab::video::synth::{BallisticDrop, SynthCamera};
use splashlab::video::{write_video, VideoFormat};
use splashlab::Error;

/// A scene file: the camera and the drop.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Scene {
    #[serde(default)]
    camera: SynthCamera,
    #[serde(default)]
    drop: BallisticDrop,
}

pub fn run(a: SynthArgs, quiet: bool) -> anyhow::Result<()> {
    let overrides: Vec<Override> = a.set.iter().map(|s| Override::parse(s)).collect::<Result<_, _>>()?;
    let scene: Scene = config::load(&a.scene, &overrides)
        .map_err(|e| scene_kind::explain(e.into(), &a.scene, SceneKind::Camera))?;
    scene.camera.check(&a.scene)?;
    let (format, name) = match a.format.as_str() {
        "cine" => (VideoFormat::Cine16, "video.cine"),
        "cine-packed10" => (VideoFormat::CinePacked10, "video.cine"),
        "tiff" => (VideoFormat::Tiff, "video.tif"),
        "png" => (VideoFormat::PngFolder, "frames"),
        other => {
            return Err(Error::usage(
                "--format",
                format!("expected cine, cine-packed10, tiff or png, got `{other}`"),
            )
            .into())
        }
    };
    let video = scene.drop.video(&scene.camera);
    let staged = StagedDir::replacing(&a.out, "truth.csv", &[&a.scene])?;
    let n = video.frames().len();
    let pb = super::analyze::progress_bar(n, quiet, "rendering");
    let info = splashlab::video::FrameSource::info(&video).clone();
    write_video(
        &staged.path().join(name),
        format,
        &info,
        (0..n).map(|i| {
            pb.inc(1);
            video.render(i)
        }),
    )?;
    pb.finish_and_clear();
    video.write_truth_csv(&staged.path().join("truth.csv"))?;
    let truth = scene.drop.truth_metrics(&scene.camera);
    splashlab::fsutil::write_json_atomic(&staged.path().join("truth.json"), &truth)?;
    let text = toml::to_string_pretty(&scene).map_err(|e| Error::Failed(format!("scene: {e}")))?;
    write_atomic(&staged.path().join("scene.toml"), text.as_bytes())?;
    let dest = staged.commit()?;
    println!(
        "{}: {n} frames, {}×{} at {} frames/s, impact at frame {} (U = {} m/s, true max rise {:.4} mm, {} ejected, \
         β_max {:.3}, contact time {}, restitution {})",
        dest.join(name).display(),
        scene.camera.width,
        scene.camera.height,
        scene.camera.fps,
        scene.drop.frames_before_impact,
        scene.drop.impact_speed_m_s,
        scene.drop.max_rise_m() * 1e3,
        scene.drop.ejected_count(),
        truth.beta_max,
        truth.contact_time_s.map_or("none (it stays on the plate)".into(), |t| format!("{:.3} ms", t * 1e3)),
        truth.restitution.map_or("none".into(), |e| format!("{e:.3}"))
    );
    Ok(())
}
