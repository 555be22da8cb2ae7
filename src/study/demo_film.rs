//! The demo's films: the simulated splash, spread and bounce filmed through the synthetic camera
//! (`sim::run::RenderOptions`, as `simulate --render side` does), written as 16-bit `.cine`
//! high-speed videos, read back from the file and run through the video analysis, and set
//! beside the simulation's own figures (centre-of-mass trajectory, restored energy, ejected
//! particles and the blobs they make in the camera's projection).
//!
//! The `.cine` files are large (megabytes each) and not committed with `reports/demo/`; what the
//! analysis made of them is (`inputs/render/RUN/summary.json`, `frames.csv`).

use crate::analysis::{analyze, Analysis, AnalysisSettings, View};
use crate::error::{Error, Result};
use crate::fsutil::write_json_atomic;
use crate::sim::effects::Effect;
use crate::sim::observe::Row;
use crate::sim::run::{write_film, FilmRecord, RenderOptions, Summary};
use crate::sim::scene::ResolvedScene;
use crate::svg::{self, esc, Axis, Marker, Plot, Point, Scale, Series};
use std::fmt::Write as _;
use std::path::Path;

/// Frames the film shows after t = 0 (the frame rate follows from the run's duration).
pub const FRAMES_AFTER_IMPACT: f64 = 40.0;

/// The video file of each film.
pub const FILM_FILE: &str = "render.cine";

/// How a run is filmed: side view at the paper's 20 µm/px, with a frame rate that gives about [`FRAMES_AFTER_IMPACT`] frames over the run (rounded
/// up to whole kHz). The frame is 3.5 drop diameters wide and 1.8 high (the plate at 80 % of
/// the height), so the drop is seen whole over about 0.4 diameters of its fall: some 15 frames
/// for the analysis's free-fall fit, and films of a few megabytes.
pub fn render_options(scene: &ResolvedScene) -> RenderOptions {
    let fps = (FRAMES_AFTER_IMPACT / scene.duration_s / 1000.0).ceil() * 1000.0;
    let um_per_px = 20.0;
    let size_px = scene.drop.diameter_m.map(|d| {
        let d_px = (d + 2.0 * scene.particle.max_radius_m()) / (um_per_px * 1e-6);
        let round16 = |v: f64| ((v / 16.0).ceil() as u32 * 16).max(64);
        (round16(3.5 * d_px), round16(1.8 * d_px))
    });
    RenderOptions {
        view: View::Side,
        fps,
        um_per_px,
        size_px,
        file_name: FILM_FILE.into(),
        ..RenderOptions::default()
    }
}

/// A filmed run: the simulation's figures and what the analysis of its film gave (or why the
/// analysis failed).
#[derive(Debug, Clone)]
pub struct FilmResult {
    pub name: String,
    pub simulated: Summary,
    pub fps: f64,
    pub frames: usize,
    /// Frames before the simulation's t = 0 (background and the drop falling in).
    pub frames_before: usize,
    pub analysis: std::result::Result<crate::analysis::Summary, String>,
    /// (time since t = 0 (s), centre-of-mass height (m)) from the analysis.
    pub analysed_height: Vec<(f64, f64)>,
    /// (time (s), centre-of-mass height (m)) from the simulation.
    pub simulated_height: Vec<(f64, f64)>,
    /// Wall time of writing, reading and analysing the film (s).
    pub wall_time_s: f64,
}

/// Write the film of a run into `dir/render.cine`, read it back, analyse it, and write the
/// analysis's `summary.json` and `frames.csv` into `dir`.
pub fn film_and_analyse(
    name: &str,
    scene: &ResolvedScene,
    film: &FilmRecord,
    summary: &Summary,
    timeseries: &[Row],
    dir: &Path,
) -> Result<FilmResult> {
    let start = std::time::Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let path = dir.join(FILM_FILE);
    write_film(film, scene.dimensions as usize, &path)?;
    let frames_before = film.states.iter().filter(|s| s.time_s < 0.0).count();
    let fps = film.settings.camera.fps;
    let mut video = crate::video::open(&path)?;
    let frames = video.info().frame_count;
    let settings = AnalysisSettings {
        view: View::Side,
        um_per_px: film.settings.camera.um_per_px,
        gravity_m_s2: if scene.has(Effect::Gravity) { scene.gravity_m_s2 } else { 0.0 },
        ..AnalysisSettings::default()
    };
    let (analysis, analysed_height) = match analyze(video.as_mut(), &settings) {
        Ok(a) => {
            let mut s = a.summary();
            // The video by its name in the run folder (the folder may be a staging one).
            s.video = FILM_FILE.into();
            write_json_atomic(&dir.join("summary.json"), &s)?;
            crate::fsutil::write_atomic(&dir.join("frames.csv"), super::demo::frames_csv(&a).as_bytes())?;
            (Ok(s), heights(&a, frames_before, fps))
        }
        Err(e) => (Err(e.to_string()), vec![]),
    };
    Ok(FilmResult {
        name: name.to_string(),
        simulated: summary.clone(),
        fps,
        frames,
        frames_before,
        analysis,
        analysed_height,
        simulated_height: timeseries.iter().map(|r| (r.time_s, r.com_z_m)).collect(),
        wall_time_s: start.elapsed().as_secs_f64(),
    })
}

/// The analysed centre-of-mass height per trusted frame, on the simulation's clock.
fn heights(a: &Analysis, frames_before: usize, fps: f64) -> Vec<(f64, f64)> {
    a.frames
        .iter()
        .filter_map(|r| a.height_m(r).map(|h| ((r.frame as f64 - frames_before as f64) / fps, h)))
        .collect()
}

/// The plot of one film: centre-of-mass height against time, simulated and analysed.
pub fn height_plot(f: &FilmResult) -> Plot {
    let mut p = Plot::new(
        &format!("film_{}", f.name.replace('.', "_")),
        &format!("{}: centre-of-mass height, simulation and the analysis of its film", f.name),
        Axis::new("time since t = 0 (s)", "time_s", Scale::Linear),
        Axis::new("centre-of-mass height above the plate (m)", "height_m", Scale::Linear),
    );
    let pts = |v: &[(f64, f64)]| v.iter().map(|&(t, h)| Point::xy(t, h)).collect::<Vec<_>>();
    p.series.push(
        Series::new("simulation (timeseries.csv com_z_m)", "particle simulator", svg::PALETTE[0])
            .marker(Marker::None)
            .line(false)
            .points(pts(&f.simulated_height)),
    );
    p.series.push(
        Series::new(
            "analysis of the rendered film",
            "synthetic-camera film of the simulation",
            svg::PALETTE[1],
        )
        .marker(Marker::Circle)
        .hollow()
        .points(pts(&f.analysed_height)),
    );
    p
}

/// The page's section: per film, the plot and the simulation's figures beside the analysis's.
pub fn section(films: &[FilmResult]) -> String {
    let mut s = String::from(
        "<h2 id=\"films\">Rendered films, analysed</h2><p>Each simulated impact filmed from the side through the \
         synthetic camera (as <code>splashlab simulate --render side</code>: 12-bit noise, blur, uneven light; \
         20 µm/px, 40 for the 2D drop), written as a 16-bit <code>.cine</code> video (<code>inputs/render/RUN/render.cine</code>, not \
         committed: megabytes each), read back and analysed like a recording. The table sets the analysis beside \
         the simulation's own figures.</p><table><tr><th>run</th><th>film</th><th>U₀ simulated / analysed \
         (m/s)</th><th>restored energy: simulated (v_up/U₀)² / analysed E_p/E_k</th><th>ejected: simulated \
         particles / simulated blobs in the side view / analysed blobs</th><th>outcome: simulated / \
         analysed</th></tr>",
    );
    let f3 = |v: Option<f64>| v.map(|v| format!("{v:.4}")).unwrap_or_else(|| "—".into());
    for f in films {
        let m = &f.simulated;
        let sim_outcome = if m.splashed {
            "splash"
        } else if m.bounced {
            "bounce"
        } else {
            "neither"
        };
        let film = format!("{} frames at {} frames/s ({} before t = 0)", f.frames, f.fps, f.frames_before);
        match &f.analysis {
            Ok(a) => {
                let outcome = if a.splashed {
                    "splash"
                } else if a.bounced == Some(true) {
                    "bounce"
                } else {
                    "neither"
                };
                let _ = write!(
                    s,
                    "<tr data-film=\"{}\"><td><code>{}</code></td><td>{film}</td><td>{} / {}</td><td>{:.4} / {}</td>\
                     <td>{} / {} / {}</td><td>{sim_outcome} / {outcome}</td></tr>",
                    esc(&f.name),
                    esc(&f.name),
                    m.impact_speed_m_s,
                    f3(a.impact_speed_m_s),
                    m.restored_energy_ratio,
                    if a.rising_at_end == Some(true) {
                        format!("≥ {} (still rising when the film ends)", f3(a.ep_over_ek))
                    } else {
                        f3(a.ep_over_ek)
                    },
                    m.ejected_count,
                    m.ejected_blobs_side,
                    a.ejected_count
                );
            }
            Err(e) => {
                let _ = write!(
                    s,
                    "<tr data-film=\"{}\"><td><code>{}</code></td><td>{film}</td><td colspan=\"4\" class=\"warn\">the \
                     analysis refused the film: {}</td></tr>",
                    esc(&f.name),
                    esc(&f.name),
                    esc(e)
                );
            }
        }
    }
    s.push_str(
        "</table><p>Where they differ, and why: the camera sees the particles' shadows in projection, so ejected \
         particles in front of or behind the drop merge with it, and ejected particles that overlap in the \
         picture are one blob: the film counts blobs, fewer than the simulation's particles. The simulation's \
         blob count (<code>ejected_blobs_side</code> in its <code>summary.json</code>) is the same splash rule \
         applied to the particles' projection along the camera's line of sight, by blobs; it is what the camera \
         can count, and the analysis's count is held to it within one blob (<code>tests/capillary_loop.rs</code>: \
         a blob that separates in the last frames is the simulation's and not yet the camera's). The analysis's \
         E_p/E_k is g h_max/(U²/2) from the rise of the projected centroid above its contact height, the \
         simulation's figure (v_up/U₀)² from the largest upward centre-of-mass speed after impact: the two \
         agree once the drop has reached its apex (<code>tests/capillary_loop.rs</code>: 0.1282 against \
         0.1276 for this 2D bounce filmed to its apex under raised gravity); a film that ends while the drop \
         still rises gives only a lower bound, marked ≥.</p>",
    );
    for f in films {
        let p = height_plot(f);
        let _ = write!(s, "<h3 id=\"{}\">{}</h3><figure>", esc(&p.id), esc(&p.title));
        s.push_str(&p.to_svg());
        let _ = write!(
            s,
            "<figcaption>Simulation: the centre of mass of every particle (m above the wall). Analysis: the \
             projected centroid's height above the detected plate line, per trusted frame, on the simulation's \
             clock (frame − {} frames, at {} frames/s).</figcaption><p class=\"files\"><a href=\"{id}.svg\">{id}.svg</a>\
             <a href=\"{id}.csv\">{id}.csv</a></p></figure>",
            f.frames_before,
            f.fps,
            id = esc(&p.id)
        );
    }
    s
}
