//! Filming a run through the synthetic camera: the camera sized and placed for the drop, the
//! free-fall lead-in before t = 0, the states at the frame times, and the video written out.

use crate::error::{Error, Result};
use crate::sim::effects::Effect;
use crate::sim::particles::Particles;
use crate::sim::render;
use crate::sim::run::pictures::xyz_of;
use crate::sim::scene::ResolvedScene;
use crate::video::synth::SynthCamera;
use crate::view::View;
use std::path::Path;

/// How to film a run (the `render.*` parameters named in errors; `splashlab simulate --render`). The run is recorded at the
/// video's frame times (positions only); before t = 0 the drop's free fall is continued
/// backwards (every particle moves at −U₀ then, under gravity if it is on), so the video opens
/// with background frames, the drop arriving (side view: falling in from above the frame;
/// bottom view: its shadow appears when it comes within four drop radii of the glass, the
/// synthetic camera's convention) and then the simulated impact.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Side or bottom view.
    pub view: View,
    /// Frames per second (default 6200, the paper's camera).
    pub fps: f64,
    /// µm per pixel (default 20, the paper's).
    pub um_per_px: f64,
    /// Frame size (px); None: from the drop's size (3.5 diameters wide; side views 2.6 high
    /// with the plate at 80 %).
    pub size_px: Option<(u32, u32)>,
    /// Background frames before the drop comes into view (default 12; the analysis uses up to 9).
    pub background_frames: usize,
    /// The video's file name in the output folder: `.cine` (16-bit Phantom), `.tif` (TIFF stack)
    /// or anything else for a folder of PNGs. Default `render.cine`.
    pub file_name: String,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            view: View::Side,
            fps: 6200.0,
            um_per_px: 20.0,
            size_px: None,
            background_frames: 12,
            file_name: "render.cine".into(),
        }
    }
}

/// What a run recorded for its film.
#[derive(Debug, Clone, PartialEq)]
pub struct FilmRecord {
    /// The camera, sized and placed for the run.
    pub settings: render::FilmSettings,
    /// States at the frame times, the free-fall lead-in included.
    pub states: Vec<render::RecordedState>,
    /// Radii (m).
    pub radii: Vec<f64>,
}

impl FilmRecord {
    /// The video as the synthetic camera sees it (a `FrameSource` the analysis reads).
    pub fn video(&self, dimensions: usize) -> Result<crate::video::synth::SynthVideo> {
        render::film(&self.states, &self.radii, dimensions, &self.settings)
    }
}

/// Size and place the camera for a run and record the free-fall lead-in before t = 0.
pub(super) fn start_film(
    scene: &ResolvedScene,
    particles: &Particles,
    r: &RenderOptions,
) -> Result<FilmRecord> {
    if scene.dimensions == 2 && r.view == View::Bottom {
        return Err(Error::usage("render.view", "a 2D run has no bottom view: film it from the side"));
    }
    if !(r.fps.is_finite() && r.fps > 0.0) {
        return Err(Error::usage("render.fps", "expected a positive frame rate"));
    }
    if !(r.um_per_px.is_finite() && r.um_per_px > 0.0) {
        return Err(Error::usage("render.um_per_px", "expected a positive scale"));
    }
    let vertical = render::VERTICAL_AXIS;
    let m_per_px = r.um_per_px * 1e-6;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (x, rad) in particles.position_m.iter().zip(&particles.radius_m) {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k] - rad);
            hi[k] = hi[k].max(x[k] + rad);
        }
    }
    let diameter_m = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let d_px = diameter_m / m_per_px;
    let round16 = |v: f64| ((v / 16.0).ceil() as u32 * 16).clamp(64, 4096);
    let (w, h) = r.size_px.unwrap_or(match r.view {
        View::Side => (round16(3.5 * d_px), round16(2.6 * d_px)),
        View::Bottom => (round16(3.5 * d_px), round16(3.5 * d_px)),
    });
    let mut camera = SynthCamera::new(r.view, w, h);
    camera.fps = r.fps;
    camera.um_per_px = r.um_per_px;
    camera.check(Path::new("render"))?;
    let settings = render::FilmSettings { camera: camera.clone(), centre_x_px: None, centre_y_px: None };
    // Lead-in: how long before t = 0 the drop enters the view, plus the background frames.
    let u0 = scene.drop.impact_speed_m_s;
    let g = if scene.has(Effect::Gravity) { scene.gravity_m_s2 } else { 0.0 };
    let bottom_m = lo[vertical];
    let enter_gap_m = match r.view {
        // The drop's lowest point above the frame's top edge.
        View::Side => camera.plate_y_px * m_per_px - bottom_m,
        View::Bottom => 4.0 * 0.5 * diameter_m,
    }
    .max(0.0);
    // How long before t = 0 the drop was that gap higher: u₀ τ − g τ²/2 = gap.
    let disc = u0 * u0 - 2.0 * g * enter_gap_m;
    if disc < 0.0 {
        return Err(Error::usage(
            "render",
            format!(
                "the drop fell from only U₀²/2g = {:.3e} m above the plate, less than the {:.3e} m the \
                 camera needs to show it arriving: use a smaller frame, a coarser render.um_per_px \
                 or a faster drop",
                u0 * u0 / (2.0 * g),
                enter_gap_m
            ),
        ));
    }
    let t_enter = if g > 0.0 { (u0 - disc.sqrt()) / g } else { enter_gap_m / u0 };
    let frames_before = (t_enter * r.fps).ceil() as u64 + r.background_frames as u64;
    let x0 = xyz_of(particles);
    let mut states = Vec::with_capacity(frames_before as usize + 1);
    for k in (1..=frames_before).rev() {
        let t = -(k as f64) / r.fps;
        // Free fall continued backwards: height z0 − U₀ t − g t²/2 for t < 0.
        let lift = -u0 * t - 0.5 * g * t * t;
        let visible = r.view == View::Side || bottom_m + lift <= enter_gap_m;
        let positions = if visible {
            x0.iter()
                .map(|p| {
                    let mut q = *p;
                    q[vertical] += lift;
                    q
                })
                .collect()
        } else {
            // Out of the bottom camera's depth of view: nothing in front of the lens.
            Vec::new()
        };
        states.push(render::RecordedState { time_s: t, positions });
    }
    states.push(render::RecordedState { time_s: 0.0, positions: x0 });
    Ok(FilmRecord { settings, states, radii: particles.radius_m.clone() })
}

/// Write a run's film: the video at `path` (format from the extension, see
/// [`crate::video::VideoFormat::from_path`]) and its truth table beside it
/// (`<stem>_truth.csv`: every particle's true centre in every frame, in pixels).
pub fn write_film(film: &FilmRecord, dimensions: usize, path: &Path) -> Result<()> {
    use crate::video::FrameSource;
    let video = film.video(dimensions)?;
    let info = video.info().clone();
    let frames = (0..info.frame_count).map(|i| video.render(i));
    crate::video::write_video(path, crate::video::VideoFormat::from_path(path)?, &info, frames)?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "render".into());
    video.write_truth_csv(&path.with_file_name(format!("{stem}_truth.csv")))
}
