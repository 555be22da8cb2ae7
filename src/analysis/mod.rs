//! Impact analysis: from a recording to the numbers the paper plots (centre of mass, h(t),
//! impact speed, E_p/E_k, ejected particles).
//!
//! [`analyze`] runs the whole chain on any [`FrameSource`]:
//! 1. background ([`background`]): the per-pixel median of empty leading frames when the
//!    recording has them, else of the frames in which each pixel is not covered, or what the
//!    user gives; and the noise of one frame against it;
//! 2. the plate line (side views): found in the background, or given (`plate_row`);
//! 3. the threshold: Otsu's method on a 16-bit histogram of relative darkness pooled over up to
//!    24 frames spread over the recording, or given;
//! 4. per frame (in parallel with rayon, each frame read and segmented by one worker:
//!    [`frames`]): components ([`segment`]) inside the region of interest; frames that repeat
//!    the one before exactly are left out;
//! 5. the drop: the large objects linked into tracks ([`track::link_objects`]) and one chosen,
//!    the one that reaches the plate (side) or leaves a footprint (bottom), never swapped for
//!    another object; the other objects as ejecta candidates;
//! 6. impact and impact speed ([`impact`]), the bounce ([`bounce`]), ejected particles
//!    ([`ejecta`]).
//!
//! Pixel convention of every coordinate in the outputs: pixel centres at integers, (0, 0) the
//! centre of the top-left pixel, y pointing down. Heights h are measured up from the plate.

pub mod background;
pub mod batch;
pub mod bounce;
pub mod ejecta;
pub mod frames;
pub mod impact;
pub mod metrics;
pub mod output;
pub mod overlay_labels;
pub mod review;
pub mod segment;
mod select;
pub mod track;

pub use crate::view::View;
pub use track::CentroidMode;

use crate::error::{Error, Result};
use crate::video::{Frame, FrameSource};
use frames::Frames;
use rayon::prelude::*;
pub use segment::Roi;
use segment::{Component, Segmenter};
use serde::{Deserialize, Serialize};

/// The pixel convention, as written into every summary.
pub const PIXEL_CONVENTION: &str =
    "pixel centres at integer coordinates, (0, 0) is the centre of the top-left pixel, y points down";

/// What the analysis needs to know beyond the video, with the defaults a lab would use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AnalysisSettings {
    /// Side or bottom view.
    pub view: View,
    /// Object-space scale (µm per pixel); the file does not carry it.
    pub um_per_px: f64,
    /// Frame rate (frames/s), over the file's; needed when the file has none.
    pub fps: Option<f64>,
    /// Side views: the first image row of the plate (rows above it are analysed; the plate's
    /// surface is at `plate_row − 0.5`). Found from the background when not given.
    pub plate_row: Option<u32>,
    /// Relative darkness threshold T ∈ (0, 1): a pixel is an object where it is at least this
    /// fraction darker than the background. Otsu's when not given.
    pub threshold: Option<f64>,
    /// Where the background comes from. Default: empty leading frames when there are, else the
    /// recording's own frames ([`background`]).
    pub background: background::BackgroundSource,
    /// Most leading frames used for the background. Default 9.
    pub background_frames: usize,
    /// Only this region is analysed (one drop of several in view). Default: the whole frame.
    pub roi: Option<Roi>,
    /// Components smaller than this are specks (px). Default 3 (noise alone never makes a
    /// component at a threshold of many noise σ; this removes hot pixels and the like).
    pub min_object_area_px: u64,
    /// Smallest component taken for the drop when none is tracked yet (px). Default 60.
    pub min_drop_area_px: u64,
    /// How the centre of mass is computed. Default: area-weighted.
    pub centroid: CentroidMode,
    /// Gravity (m/s²).
    pub gravity_m_s2: f64,
    /// Most frames before impact in the free-fall fit. Default 15; at least 3 are needed.
    pub fit_frames: usize,
    /// Smallest upward motion of the centre of mass after impact that counts as a bounce (px).
    /// Default 1.
    pub min_bounce_rise_px: f64,
    /// Bottom views: relative darkness of the wetted footprint (the drop's body through the
    /// glass is lighter). Default 0.75.
    pub footprint_darkness: f64,
    /// Bottom views: footprint pixels needed to call contact. Default 4.
    pub min_footprint_px: u64,
    /// The droplet's material, for its potential energy.
    pub droplet: Option<DropletMaterial>,
    /// Ejecta detection.
    pub ejecta: ejecta::EjectaSettings,
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            view: View::Side,
            um_per_px: 20.0,
            fps: None,
            plate_row: None,
            threshold: None,
            background: background::BackgroundSource::Auto,
            background_frames: 9,
            roi: None,
            min_object_area_px: 3,
            min_drop_area_px: 60,
            centroid: CentroidMode::Area,
            gravity_m_s2: crate::physics::STANDARD_GRAVITY_M_S2,
            fit_frames: 15,
            min_bounce_rise_px: 1.0,
            footprint_darkness: 0.75,
            min_footprint_px: 4,
            droplet: None,
            ejecta: ejecta::EjectaSettings::default(),
        }
    }
}

/// The droplet's make-up, for E_p = V [φ ρ_p + (1 − φ) ρ_l] g h (V the measured volume, or
/// (4/3) π r_d³ when the radius is given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropletMaterial {
    /// Packing fraction φ.
    pub packing_fraction: f64,
    /// Particle density (kg/m³).
    pub particle_density_kg_m3: f64,
    /// Liquid density (kg/m³).
    pub liquid_density_kg_m3: f64,
    /// Drop radius (m), for the mass of a sphere; when not given the mass comes from the measured
    /// volume (side views) or a sphere of the drop's area before impact (bottom views).
    pub radius_m: Option<f64>,
}

/// One frame of the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameRecord {
    /// Frame index.
    pub frame: usize,
    /// The frame repeats the one before it exactly (a held still), and is left out.
    pub repeated: bool,
    /// Time (s).
    pub time_s: f64,
    /// The drop, if seen.
    pub drop: Option<track::DropObservation>,
    /// Bottom views: footprint pixels inside the drop.
    pub footprint_px: Option<u64>,
    /// Objects other than the drop.
    pub objects: usize,
}

/// What the free-fall fit before impact follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FallFeature {
    /// The centre of mass, over frames showing the whole drop.
    CentreOfMass,
    /// The drop's lowest point, over frames in which the top of the drop is cut off by the frame.
    LeadingEdge,
}

/// The whole result of [`analyze`].
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The settings used.
    pub settings: AnalysisSettings,
    /// Frame rate used (frames/s).
    pub fps: f64,
    /// The video's path as its source reports it.
    pub video: std::path::PathBuf,
    /// Useful bits per grey value.
    pub bit_depth: u32,
    /// Per frame.
    pub frames: Vec<FrameRecord>,
    /// Frames the background was made from.
    pub background_frames: usize,
    /// How the background was made.
    pub background_method: background::BackgroundMethod,
    /// First frame in which the drop (or anything) appears.
    pub arrival_frame: Option<usize>,
    /// Noise of the relative darkness in one frame.
    pub noise_relative: f64,
    /// Side views: y of the plate's surface (px), and whether it was found or given.
    pub plate: Option<(f64, &'static str)>,
    /// The segmenter (background and threshold), for overlays.
    pub segmenter: Segmenter,
    /// Whether the threshold was Otsu's or given.
    pub threshold_source: &'static str,
    /// Impact frame (first contact).
    pub impact_frame: Option<usize>,
    /// Impact time (s): side views from the free-fall fit, bottom views the impact frame's time.
    pub impact_time_s: Option<f64>,
    /// Side views: the free-fall fit before impact.
    pub fall: Option<impact::FreeFallFit>,
    /// Side views: what the free-fall fit followed.
    pub fall_feature: Option<FallFeature>,
    /// Side views: the fall's own acceleration (m/s², down) and its standard error, from a fit
    /// with the acceleration free (five frames at least).
    pub fall_acceleration_m_s2: Option<(f64, f64)>,
    /// Side views: U (m/s) and its standard error.
    pub impact_speed_m_s: Option<(f64, f64)>,
    /// Side views: the drop's centre of mass above its lowest point at contact (px).
    pub contact_height_px: Option<f64>,
    /// Side views: the bounce.
    pub bounce: Option<bounce::Bounce>,
    /// Drop radius from its area before impact (m).
    pub drop_radius_m: Option<f64>,
    /// The first frame in which the drop is no longer seen, when it is lost (it left the frame)
    /// before the recording ends.
    pub drop_lost_frame: Option<usize>,
    /// Other drops in view beside the one analysed.
    pub other_drops: usize,
    /// Every track of objects other than the drop, ejected or not.
    pub tracks: Vec<ejecta::EjectaTrack>,
    /// The metrics laboratories report (D₀, β_max, contact time, restitution, ejecta sizes).
    pub metrics: metrics::ImpactMetrics,
    /// Things a user should know (a result that is less sure than usual).
    pub warnings: Vec<String>,
}

/// The summary a user reads and scripts parse (`summary.json`). Quantities that do not apply to
/// the view are `null`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub video: String,
    pub view: View,
    pub frames: usize,
    pub fps: f64,
    pub um_per_px: f64,
    pub pixel_convention: &'static str,
    pub impact_frame: Option<usize>,
    pub impact_time_s: Option<f64>,
    pub impact_speed_m_s: Option<f64>,
    pub impact_speed_err_m_s: Option<f64>,
    pub fit_frames: Option<usize>,
    pub fit_rms_px: Option<f64>,
    /// What the free-fall fit followed: `centre_of_mass` or `leading_edge`.
    pub fit_feature: Option<FallFeature>,
    /// The fall's own acceleration (m/s², down positive) and its error, from a fit with the
    /// acceleration free: far from `gravity_m_s2` means a wrong scale or frame rate.
    pub fall_acceleration_m_s2: Option<f64>,
    pub fall_acceleration_err_m_s2: Option<f64>,
    pub max_rise_m: Option<f64>,
    pub max_rise_time_s: Option<f64>,
    pub upward_rise_m: Option<f64>,
    pub ep_over_ek: Option<f64>,
    pub bounced: Option<bool>,
    pub detached: Option<bool>,
    /// The film ended while the drop still rose: max_rise_m and ep_over_ek are lower bounds.
    pub rising_at_end: Option<bool>,
    pub splashed: bool,
    pub ejected_count: usize,
    pub drop_radius_m: Option<f64>,
    /// The droplet's potential energy at its highest rise, m g h_max, with m from the measured
    /// volume before impact (side views) and the suspension's density.
    pub droplet_ep_max_j: Option<f64>,
    /// The impact metrics, each with its error and the error's method.
    #[serde(flatten)]
    pub metrics: metrics::ImpactMetrics,
    pub plate_y_px: Option<f64>,
    pub plate_line: Option<&'static str>,
    pub threshold_relative_darkness: f64,
    pub threshold_source: &'static str,
    pub background_frames: usize,
    /// How the background was made: `leading_frames`, `uncovered_median`, `file`, `given_frames`.
    pub background_method: &'static str,
    /// The region analysed (px, ends excluded), when not the whole frame.
    pub roi: Option<Roi>,
    /// The first frame in which the drop is no longer seen, when it is lost before the end.
    pub drop_lost_frame: Option<usize>,
    /// Other drops in view beside the one analysed.
    pub other_drops: usize,
    pub arrival_frame: Option<usize>,
    pub noise_relative: f64,
    pub centroid: CentroidMode,
    pub gravity_m_s2: f64,
    pub warnings: Vec<String>,
}

impl Analysis {
    /// The summary.
    pub fn summary(&self) -> Summary {
        let side = self.settings.view == View::Side;
        let ejected_count = self.tracks.iter().filter(|t| t.ejected).count();
        // The mass: a sphere of the radius given, else the measured volume, else a sphere of the
        // drop's area.
        let droplet_ep_max_j = match (&self.settings.droplet, &self.bounce) {
            (Some(d), Some(b)) => {
                let sphere = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                let volume =
                    d.radius_m.map(sphere).or(self.metrics.drop_volume_m3).or(self.drop_radius_m.map(sphere));
                volume.map(|v| {
                    crate::physics::suspension_density_kg_m3(
                        d.packing_fraction,
                        d.particle_density_kg_m3,
                        d.liquid_density_kg_m3,
                    ) * v
                        * self.settings.gravity_m_s2
                        * b.max_rise_m
                })
            }
            _ => None,
        };
        Summary {
            video: self.video.display().to_string(),
            view: self.settings.view,
            frames: self.frames.len(),
            fps: self.fps,
            um_per_px: self.settings.um_per_px,
            pixel_convention: PIXEL_CONVENTION,
            impact_frame: self.impact_frame,
            impact_time_s: self.impact_time_s,
            impact_speed_m_s: self.impact_speed_m_s.map(|u| u.0),
            impact_speed_err_m_s: self.impact_speed_m_s.map(|u| u.1),
            fit_frames: self.fall.map(|f| f.n),
            fit_rms_px: self.fall.map(|f| f.rms_px),
            fit_feature: self.fall_feature,
            fall_acceleration_m_s2: self.fall_acceleration_m_s2.map(|a| a.0),
            fall_acceleration_err_m_s2: self.fall_acceleration_m_s2.map(|a| a.1),
            max_rise_m: self.bounce.as_ref().map(|b| b.max_rise_m),
            max_rise_time_s: self.bounce.as_ref().and_then(|b| b.max_rise_time_s),
            upward_rise_m: self.bounce.as_ref().map(|b| b.upward_rise_m),
            ep_over_ek: self.bounce.as_ref().map(|b| b.ep_over_ek),
            bounced: self.bounce.as_ref().and_then(|b| b.bounced),
            detached: self.bounce.as_ref().map(|b| b.detached),
            rising_at_end: self.bounce.as_ref().and_then(|b| b.bounced.map(|_| b.rising_at_end)),
            splashed: ejected_count > 0,
            ejected_count,
            drop_radius_m: self.drop_radius_m,
            droplet_ep_max_j,
            metrics: self.metrics.clone(),
            plate_y_px: if side { self.plate.map(|p| p.0) } else { None },
            plate_line: self.plate.map(|p| p.1),
            threshold_relative_darkness: self.segmenter.threshold(),
            threshold_source: self.threshold_source,
            background_frames: self.background_frames,
            background_method: self.background_method.as_str(),
            roi: self.settings.roi,
            drop_lost_frame: self.drop_lost_frame,
            other_drops: self.other_drops,
            arrival_frame: self.arrival_frame,
            noise_relative: self.noise_relative,
            centroid: self.settings.centroid,
            gravity_m_s2: self.settings.gravity_m_s2,
            warnings: self.warnings.clone(),
        }
    }

    /// Metres per pixel.
    pub fn m_per_px(&self) -> f64 {
        self.settings.um_per_px * 1e-6
    }

    /// Side views: the height of the drop's centre of mass above the plate in frame record `r`
    /// (m), when trusted.
    pub fn height_m(&self, r: &FrameRecord) -> Option<f64> {
        let (plate, _) = self.plate?;
        let d = r.drop.as_ref().filter(|d| d.trusted)?;
        Some((plate - d.com_y_px) * self.m_per_px())
    }

    /// Side views: the rise above the contact height (m) of frame record `r`, after impact.
    pub fn rise_m(&self, r: &FrameRecord) -> Option<f64> {
        let contact = self.contact_height_px? * self.m_per_px();
        if r.frame < self.impact_frame? {
            return None;
        }
        Some(self.height_m(r)? - contact)
    }

    /// Segment a frame the way the analysis did (for overlays).
    pub fn segment(&self, frame: &Frame) -> Vec<Component> {
        self.segmenter.segment(frame)
    }
}

/// Analyse a recording. See the module docs for the steps.
pub fn analyze(source: &mut dyn FrameSource, settings: &AnalysisSettings) -> Result<Analysis> {
    analyze_with_progress(source, settings, &mut |_, _| {})
}

/// [`analyze`], calling `progress(frames done, frames in all)` as it goes.
pub fn analyze_with_progress(
    source: &mut dyn FrameSource,
    settings: &AnalysisSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Analysis> {
    let info = source.info().clone();
    let path = info.path.clone();
    check_settings(settings)?;
    let fps = match settings.fps.or(info.fps) {
        Some(f) if f > 0.0 && f.is_finite() => f,
        Some(f) => return Err(Error::usage("fps", format!("expected a positive frame rate, got {f}"))),
        None => {
            return Err(Error::usage("fps", format!("{} carries no frame rate: give one", path.display())))
        }
    };
    let n = source.len();
    if n < 4 {
        return Err(Error::input(&path, "frames", format!("{n} frames: the analysis needs at least 4")));
    }
    let (w, h) = (info.width, info.height);
    let mut warnings = Vec::new();
    let times: Vec<f64> = (0..n)
        .map(|i| {
            if info.fps.is_none() || settings.fps.is_some() {
                i as f64 / fps
            } else {
                source.frame_time_s(i)
            }
        })
        .collect();
    // From here on each frame is read by the worker that works on it.
    let frames = Frames::new(source);

    // 1. Background: empty leading frames, the recording's own frames, or what the user gave.
    let bg = background::estimate_from(
        &frames,
        &settings.background,
        settings.background_frames,
        settings.min_object_area_px,
    )?;
    let noise = bg.noise_relative;
    let roi = settings.roi.unwrap_or(Roi { x0: 0, y0: 0, x1: w, y1: h });
    if roi.x1 > w || roi.y1 > h {
        return Err(Error::usage(
            "roi",
            format!(
                "expected a region within the {w} × {h} px frame, got {},{},{},{}",
                roi.x0, roi.y0, roi.x1, roi.y1
            ),
        ));
    }

    // 2. The plate line.
    let plate = match settings.view {
        View::Bottom => None,
        View::Side => match settings.plate_row {
            Some(r) if r == 0 || r >= h => {
                return Err(Error::usage(
                    "plate_row",
                    format!("expected a row between 1 and {}, got {r}", h - 1),
                ))
            }
            Some(r) => Some((r as f64 - 0.5, "given")),
            None => match segment::find_plate_line_in(&bg.image, w, h, roi.x0, roi.x1) {
                Some((y, step)) if step >= 0.1 => Some((y, "found")),
                _ => return Err(Error::input(
                    &path,
                    "background",
                    "no plate line found in the side view (no row where the picture turns clearly darker \
                         going down, as a reflecting or transparent substrate may show): give the plate row (plate_row)",
                )),
            },
        },
    };
    // Rows analysed: those wholly above the surface.
    let rows = match plate {
        Some((y, _)) => ((y - 0.25).floor() + 1.0).clamp(1.0, h as f64) as u32,
        None => h,
    };

    // 3. Threshold.
    let (segmenter, threshold_source) = match settings.threshold {
        Some(t) => {
            (Segmenter::new(w, h, rows, bg.image, t, settings.min_object_area_px).with_roi(roi), "given")
        }
        None => {
            let probe = Segmenter::new(w, h, rows, bg.image, 0.5, 1).with_roi(roi);
            let start = bg.leading_empty_frames.min(n - 1);
            let samples = 24.min(n - start);
            let picks: Vec<usize> = (0..samples).map(|k| start + k * (n - start) / samples).collect();
            // Counts add exactly, so the frames' histograms may be summed in any grouping.
            let hist = frames.fold(
                &picks,
                || vec![0u64; segment::DARKNESS_BINS],
                |h, f| probe.add_to_histogram(f, h),
                |mut a, b| {
                    a.iter_mut().zip(&b).for_each(|(x, y)| *x += y);
                    a
                },
            )?;
            let otsu = segment::otsu_level(&hist) as f64 / 65535.0;
            // Never inside the noise: at least 6 σ, and 5 % in any case.
            let floor = (6.0 * noise).max(0.05);
            if otsu < floor {
                warnings.push(format!(
                    "Otsu's threshold {otsu:.3} lies within the noise; using {floor:.3} (6 σ of the noise)"
                ));
            }
            let threshold = otsu.max(floor).min(0.95);
            (probe.with_threshold(threshold, settings.min_object_area_px), "otsu")
        }
    };
    let threshold = segmenter.threshold();

    // 4. Every frame's objects: frames in parallel, each read and segmented by one worker.
    let objects = |f: &Frame| -> FrameObjects {
        let c = segmenter.segment(f);
        // Per large object, what only its pixels tell: the weighted centre and the footprint.
        let big = |x: &Component| x.area_px >= settings.min_drop_area_px;
        let wc = c
            .iter()
            .map(|x| {
                (big(x) && settings.centroid == CentroidMode::Intensity)
                    .then(|| segmenter.weighted_centroid(f, x))
            })
            .collect();
        let fp = c
            .iter()
            .map(|x| {
                (big(x) && settings.view == View::Bottom)
                    .then(|| segmenter.count_darker(f, x, settings.footprint_darkness))
            })
            .collect();
        let outline = c.iter().map(|x| big(x).then(|| segmenter.silhouette(f, x))).collect();
        (c, wc, fp, outline)
    };
    let mut comps: Vec<Vec<Component>> = Vec::with_capacity(n);
    let mut com_weighted: Vec<Vec<Option<(f64, f64)>>> = Vec::with_capacity(n);
    let mut footprints: Vec<Vec<Option<u64>>> = Vec::with_capacity(n);
    let mut outlines: Vec<Vec<Option<segment::Silhouette>>> = Vec::with_capacity(n);
    // Each frame's sample of pixels: a frame can repeat the one before only where they agree.
    let mut samples: Vec<Vec<u16>> = Vec::with_capacity(n);
    // Chunks of frames between progress reports, large enough that the workers' last frames
    // of a chunk cost little idle time.
    let chunk = 32 * rayon::current_num_threads().max(1);
    for i0 in (0..n).step_by(chunk) {
        let i1 = (i0 + chunk).min(n);
        let done: Vec<Result<(FrameObjects, Vec<u16>)>> = (i0..i1)
            .into_par_iter()
            .map(|i| {
                let f = frames.get(i)?;
                frames.check_size(i, &f)?;
                Ok((objects(&f), repeat_sample(&f)))
            })
            .collect();
        for (o, sample) in frames::first_error(done)? {
            let (c, wc, fp, outline) = o;
            comps.push(c);
            com_weighted.push(wc);
            footprints.push(fp);
            outlines.push(outline);
            samples.push(sample);
        }
        progress(i1, n);
    }
    // A frame identical to the one before is a held copy (animations repeat stills), not a new
    // exposure: no noise-bearing camera frame repeats exactly. Frames whose samples agree are
    // compared whole.
    let mut repeated = vec![false; n];
    for i in 1..n {
        if samples[i] == samples[i - 1] {
            repeated[i] = frames.get(i - 1)?.as_raw() == frames.get(i)?.as_raw();
        }
        if repeated[i] {
            comps[i].clear();
        }
    }
    // 5. The drop: one track of large objects, followed from frame to frame, never swapped.
    let held = repeated.iter().filter(|&&r| r).count();
    if held > 0 {
        warnings.push(format!(
            "{held} frames repeat the frame before them exactly (held stills, as animations have): they are left out"
        ));
    }
    let tracks = track::link_objects(&comps, &repeated, settings.min_drop_area_px);
    let choice = choose_drop(&tracks, &comps, &footprints, settings);
    let Some(choice) = choice else {
        let hint = if bg.method == background::BackgroundMethod::UncoveredMedian {
            " (the background was made from the recording's own frames: a drop that does not move is part of it; \
             give an image of the empty scene (background) or frames without the drop (background_frames))"
        } else {
            ""
        };
        return Err(Error::input(
            &path,
            "frames",
            format!(
                "no drop found in {n} frames (nothing of at least {} px at least {:.0} % darker than the background){hint}",
                settings.min_drop_area_px,
                100.0 * threshold
            ),
        ));
    };
    warnings.extend(choice.warnings.iter().cloned());
    let mut drop_at: Vec<Option<usize>> = vec![None; n];
    for &(f, ci) in &tracks[choice.track] {
        drop_at[f] = Some(ci);
    }
    let mut records = Vec::with_capacity(n);
    let mut ejecta_tracker = ejecta::EjectaTracker::new();
    for i in 0..n {
        let drop_idx = drop_at[i];
        let drop = drop_idx.map(|d| {
            let c = &comps[i][d];
            let com = com_weighted[i][d].unwrap_or((c.centroid_x_px, c.centroid_y_px));
            track::observe(c, com, &outlines[i][d].unwrap_or_default())
        });
        let footprint_px = drop_idx.and_then(|d| footprints[i][d]);
        let dets: Vec<ejecta::Detection> = comps[i]
            .iter()
            .enumerate()
            .filter(|(j, c)| {
                Some(*j) != drop_idx
                    && c.area_px >= settings.ejecta.min_area_px
                    && !c.touches_edge
                    && !choice.other_drops.contains(&(i, *j))
            })
            .map(|(_, c)| ejecta::detection(i, times[i], c, drop.as_ref()))
            .collect();
        // Only objects seen beside a drop can have left it, and only beside the whole drop:
        // while the drop crosses the frame's edge its cut-off pieces are separate objects.
        if drop.as_ref().is_some_and(|d| !d.touches_edge) {
            ejecta_tracker.push(i, &dets, &settings.ejecta);
        }
        records.push(FrameRecord {
            frame: i,
            repeated: repeated[i],
            time_s: times[i],
            objects: comps[i].len() - drop_idx.is_some() as usize,
            drop,
            footprint_px,
        });
    }
    let arrival_frame = records.iter().position(|r| r.drop.is_some() || r.objects > 0);

    let mut a = Analysis {
        settings: settings.clone(),
        fps,
        video: path.clone(),
        bit_depth: info.bit_depth,
        frames: records,
        background_frames: bg.frames_used,
        background_method: bg.method,
        arrival_frame,
        noise_relative: noise,
        plate,
        segmenter,
        threshold_source,
        impact_frame: None,
        impact_time_s: None,
        fall: None,
        fall_feature: None,
        fall_acceleration_m_s2: None,
        impact_speed_m_s: None,
        contact_height_px: None,
        bounce: None,
        drop_radius_m: None,
        drop_lost_frame: choice.lost_frame,
        other_drops: choice.other_drop_count,
        tracks: Vec::new(),
        metrics: metrics::ImpactMetrics::default(),
        warnings,
    };
    match settings.view {
        View::Side => side_impact(&mut a)?,
        View::Bottom => bottom_impact(&mut a),
    }
    a.tracks = ejecta_tracker.finish(n - 1, a.impact_frame, &settings.ejecta, a.m_per_px());
    a.metrics = metrics::measure(&a);
    Ok(a)
}

/// A fall's own acceleration differs from g by more than this many standard errors, and by
/// more than [`G_CHECK_FRACTION`] of g, before the scale or rate is called wrong.
const G_CHECK_SIGMAS: f64 = 4.0;
/// Real drops before contact fall slower than g by air drag, and their centroid wobbles as they
/// oscillate: a 0.4 mm drop at 0.5 m/s falls at 0.7 g (`fixtures/real/low-weber-rebound`). A
/// wrong unit or frame rate is off by a factor of 2 or more in the acceleration.
const G_CHECK_FRACTION: f64 = 0.5;
/// A free-fall fit residual above this (px RMS) is no free fall of a tracked drop.
const MAX_FIT_RMS_PX: f64 = 3.0;

/// Pixels of a frame sampled across it, to tell frames apart without comparing them whole.
fn repeat_sample(f: &Frame) -> Vec<u16> {
    let raw = f.as_raw();
    raw.iter().step_by((raw.len() / REPEAT_SAMPLE_PX).max(1)).copied().collect()
}

/// Pixels in [`repeat_sample`].
const REPEAT_SAMPLE_PX: usize = 256;

/// One frame's components, with each large one's weighted centre and footprint when asked for,
/// and its sub-pixel outline.
type FrameObjects =
    (Vec<Component>, Vec<Option<(f64, f64)>>, Vec<Option<u64>>, Vec<Option<segment::Silhouette>>);

/// The drop chosen among the tracks of large objects.
struct DropChoice {
    /// Index of its track.
    track: usize,
    /// The frame after the last one in which it was seen, when it was lost before the end.
    lost_frame: Option<usize>,
    /// Other drops in view (moving, or reaching the plate, of at least a quarter its diameter).
    other_drop_count: usize,
    /// Their (frame, component) pairs: never candidates for ejecta.
    other_drops: std::collections::HashSet<(usize, usize)>,
    /// What the user should know about the choice.
    warnings: Vec<String>,
}

/// Smallest motion (px) between a track's first and farthest position for it to be a moving
/// object rather than a fixed one (a label, a needle, dust).
const MIN_MOTION_PX: f64 = 3.0;

/// The drop: among the tracks seen in at least two frames, side views prefer one that reaches the
/// plate and bottom views one that leaves a footprint; then moving over fixed, then the longest
/// seen, then the largest.
fn choose_drop(
    tracks: &[Vec<(usize, usize)>],
    comps: &[Vec<Component>],
    footprints: &[Vec<Option<u64>>],
    s: &AnalysisSettings,
) -> Option<DropChoice> {
    struct Stats {
        contact: bool,
        moving: bool,
        frames: usize,
        max_area: u64,
    }
    let stats: Vec<Stats> = tracks
        .iter()
        .map(|t| {
            let c0 = &comps[t[0].0][t[0].1];
            let contact = t.iter().any(|&(f, i)| match s.view {
                View::Side => comps[f][i].touches_plate,
                View::Bottom => footprints[f][i].is_some_and(|n| n >= s.min_footprint_px),
            });
            let motion = t
                .iter()
                .map(|&(f, i)| {
                    let c = &comps[f][i];
                    (c.centroid_x_px - c0.centroid_x_px).hypot(c.centroid_y_px - c0.centroid_y_px)
                })
                .fold(0.0, f64::max);
            Stats {
                contact,
                moving: motion >= MIN_MOTION_PX,
                frames: t.len(),
                max_area: t.iter().map(|&(f, i)| comps[f][i].area_px).max().unwrap_or(0),
            }
        })
        .collect();
    let best = (0..tracks.len())
        .filter(|&k| stats[k].frames >= 2 || tracks.len() == 1)
        .max_by_key(|&k| (stats[k].contact, stats[k].moving, stats[k].frames, stats[k].max_area))?;
    let mut warnings = Vec::new();
    let chosen = &tracks[best];
    // A piece of the drop (a fragment, a satellite) first appears next to it.
    let is_fragment = |t: &[(usize, usize)]| {
        let (f, i) = t[0];
        let c = &comps[f][i];
        f > chosen[0].0
            && chosen.iter().find(|m| m.0 == f || m.0 + 1 == f).is_some_and(|&(df, di)| {
                let d = &comps[df][di];
                let size = (d.bbox[2] - d.bbox[0]).max(d.bbox[3] - d.bbox[1]) as f64 + 1.0;
                (c.centroid_x_px - d.centroid_x_px).hypot(c.centroid_y_px - d.centroid_y_px) < 1.5 * size
            })
    };
    let others: Vec<usize> = (0..tracks.len())
        .filter(|&k| {
            k != best
                && stats[k].frames >= 3
                && (stats[k].moving || stats[k].contact)
                // At least a quarter of its diameter: smaller ones are satellites.
                && stats[k].max_area * 16 >= stats[best].max_area
                && !is_fragment(&tracks[k])
        })
        .collect();
    let x_of = |k: usize| {
        let t = &tracks[k];
        let (f, i) = t[t.len() / 2];
        comps[f][i].centroid_x_px
    };
    if !others.is_empty() {
        let xs: Vec<String> = others.iter().map(|&k| format!("{:.0}", x_of(k))).collect();
        warnings.push(format!(
            "{} other drop{} in view (at x ≈ {} px); the analysis follows the one at x ≈ {:.0} px{}: give \
             a region of interest X0,Y0,X1,Y1 (roi) to analyse another",
            others.len(),
            if others.len() == 1 { "" } else { "s" },
            xs.join(", "),
            x_of(best),
            match s.view {
                View::Side => ", which reaches the plate",
                View::Bottom => "",
            }
        ));
    }
    let n = comps.len();
    let &(last_f, last_i) = chosen.last().expect("tracks are never empty");
    let lost_frame = (last_f + 1 < n).then_some(last_f + 1);
    if lost_frame.is_some() {
        let how =
            if comps[last_f][last_i].touches_edge { "it left the frame" } else { "it was lost from view" };
        warnings.push(format!(
            "the drop is not seen after frame {last_f} ({how}): no other object is taken for it, and what is \
             measured after that frame (the rise among it) is a lower bound"
        ));
    }
    // The tracked object's area jumping several-fold while whole: it merged or split.
    for w in chosen.windows(2) {
        let (a, b) = (&comps[w[0].0][w[0].1], &comps[w[1].0][w[1].1]);
        if !a.touches_edge && !b.touches_edge {
            let ratio = a.area_px.max(b.area_px) as f64 / a.area_px.min(b.area_px).max(1) as f64;
            if ratio >= AREA_JUMP_RATIO {
                warnings.push(format!(
                    "the drop's area jumps from {} px to {} px between frames {} and {}: it may have merged with or \
                     split from another object there",
                    a.area_px, b.area_px, w[0].0, w[1].0
                ));
            }
        }
    }
    let other_drops = others.iter().flat_map(|&k| tracks[k].iter().copied()).collect();
    Some(DropChoice { track: best, lost_frame, other_drop_count: others.len(), other_drops, warnings })
}

/// A change of the tracked drop's area between frames, both whole, that is flagged.
const AREA_JUMP_RATIO: f64 = 2.5;

fn check_settings(s: &AnalysisSettings) -> Result<()> {
    if !(s.um_per_px > 0.0 && s.um_per_px.is_finite()) {
        return Err(Error::usage(
            "scale_um_per_px",
            format!("expected a positive scale, got {}", s.um_per_px),
        ));
    }
    if let Some(t) = s.threshold {
        if !(t > 0.0 && t < 1.0) {
            return Err(Error::usage(
                "threshold",
                format!("expected a relative darkness between 0 and 1, got {t}"),
            ));
        }
    }
    if s.background_frames < 2 {
        return Err(Error::usage("background_frames", "expected at least 2"));
    }
    if s.fit_frames < 3 {
        return Err(Error::usage("fit_frames", "expected at least 3"));
    }
    Ok(())
}

/// Side views: impact = first frame in which the drop reaches the plate after being seen clear of
/// it; U from the free-fall fit before it (of the centre of mass over frames showing the whole
/// drop, or of the leading edge while the drop is cut by the frame's top); the bounce after.
fn side_impact(a: &mut Analysis) -> Result<()> {
    let (plate_y, _) = a.plate.expect("side views have a plate");
    let s = a.m_per_px();
    let g_px = a.settings.gravity_m_s2 / s;
    let k = a.frames.iter().position(|r| r.drop.as_ref().is_some_and(|d| d.touches_plate));
    let Some(k) = k else {
        let lowest = a.frames.iter().filter_map(|r| r.drop.as_ref().map(|d| d.bbox[3])).max().unwrap_or(0);
        return Err(Error::input(
            &a.video,
            "frames",
            format!(
                "the drop never reaches the plate: its lowest point is at row {lowest}, the plate surface at y = {plate_y:.1} \
                 (if the plate line is wrong, give the plate row (plate_row))"
            ),
        ));
    };
    // A drop seen exactly where and as it was in the frame before is a held still (an
    // animation's repeated picture with a label changing over it), not a new moment of the fall.
    // Compared with the nearest frame before or after it that shows the drop (held copies
    // themselves show nothing).
    let seen: Vec<usize> = (0..=k).filter(|&i| a.frames[i].drop.is_some()).collect();
    let mut held = vec![false; k + 1];
    for p in seen.windows(2).filter(|p| a.frames[p[0]].drop == a.frames[p[1]].drop) {
        held[p[0]] = true;
        held[p[1]] = true;
    }
    let falling: Vec<&FrameRecord> = a.frames[..k]
        .iter()
        .filter(|r| r.drop.as_ref().is_some_and(|d| !d.touches_plate) && !held[r.frame])
        .collect();
    if falling.is_empty() {
        return Err(Error::input(
            &a.video,
            format!("frame {k}"),
            format!(
                "the drop touches the plate from the first frame it is seen in (frame {k}): the recording holds no \
                 impact to measure"
            ),
        ));
    }
    let whole: Vec<&FrameRecord> =
        falling.iter().copied().filter(|r| r.drop.as_ref().is_some_and(|d| d.trusted)).collect();
    let whole = &whole[whole.len().saturating_sub(a.settings.fit_frames)..];
    // The leading (lowest) edge is in view while only the top of the drop is cut off.
    let bottom_row = a.segmenter.rows().min(a.segmenter.roi().y1);
    let edge: Vec<&FrameRecord> = falling
        .iter()
        .copied()
        .filter(|r| r.drop.as_ref().is_some_and(|d| d.bbox[3] + 1 < bottom_row))
        .collect();
    let edge = &edge[edge.len().saturating_sub(a.settings.fit_frames)..];
    let tk = a.frames[k].time_s;
    let (feature, pts): (FallFeature, Vec<(f64, f64)>) = if whole.len() >= 3 {
        let p = whole.iter().map(|r| (r.time_s - tk, r.drop.as_ref().unwrap().com_y_px)).collect();
        (FallFeature::CentreOfMass, p)
    } else if edge.len() >= 3 {
        // The lowest point of the drop's pixels lies half a pixel below the lowest row's centre.
        let p = edge.iter().map(|r| (r.time_s - tk, r.drop.as_ref().unwrap().bbox[3] as f64 + 0.5)).collect();
        a.warnings.push(format!(
            "only {} frames show the whole drop before contact: the impact speed comes from a fit of its leading \
             (lowest) edge over {} frames",
            whole.len(),
            edge.len()
        ));
        (FallFeature::LeadingEdge, p)
    } else {
        return Err(Error::input(
            &a.video,
            format!("frame {k}"),
            format!(
                "only {} frames show the drop's leading edge falling before it reaches the plate (frame {k}): the \
                 impact speed needs at least 3",
                edge.len()
            ),
        ));
    };
    // Times relative to the impact frame keep the fit well conditioned.
    let (t, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
    let fit =
        impact::fit_free_fall(&t, &y, g_px).ok_or_else(|| Error::Failed("free-fall fit failed".into()))?;
    // The user's scale and frame rate against gravity: a fall whose own acceleration is far
    // from g says one of them is wrong, and which value would fit.
    a.fall_acceleration_m_s2 = impact::fitted_acceleration(&t, &y).map(|(acc, err)| (acc * s, err * s));
    if let Some((acc, err)) = a.fall_acceleration_m_s2 {
        let g = a.settings.gravity_m_s2;
        if (acc - g).abs() > (G_CHECK_SIGMAS * err).max(G_CHECK_FRACTION * g) {
            let scale_hint = if acc > 0.0 {
                format!(
                    "a scale of {:.3} µm/px (given {}) or a rate of {:.0} frames/s (used {:.0}) would fit",
                    a.settings.um_per_px * g / acc,
                    a.settings.um_per_px,
                    a.fps * (g / acc).sqrt(),
                    a.fps
                )
            } else {
                "the drop is not accelerating downward: is the film upside down or played backwards?"
                    .to_string()
            };
            a.warnings.push(format!(
                "the fall before contact accelerates at {acc:.3} ± {err:.3} m/s², not g = {g:.2} m/s²: the scale \
                 (scale_um_per_px) or the frame rate (fps) is likely wrong; {scale_hint}"
            ));
        }
    }
    if fit.rms_px > MAX_FIT_RMS_PX {
        a.warnings.push(format!(
            "the free-fall fit leaves {:.1} px RMS: the drop does not fall freely over the fitted frames, or the scale \
             or frame rate is wrong",
            fit.rms_px
        ));
    }
    // The drop's centre of mass above its lowest point: from the frames showing it whole, else
    // half its width (a falling drop is round).
    let offset = if !whole.is_empty() {
        let offsets: Vec<f64> = whole
            .iter()
            .map(|r| r.drop.as_ref().map(|d| d.bbox[3] as f64 + 0.5 - d.com_y_px).unwrap())
            .collect();
        offsets.iter().sum::<f64>() / offsets.len() as f64
    } else {
        let d = falling.last().unwrap().drop.as_ref().unwrap();
        a.warnings.push(
            "no frame shows the whole drop before contact: its centre's height at contact is taken as half its width"
                .into(),
        );
        (d.bbox[2] - d.bbox[0] + 1) as f64 / 2.0
    };
    let t_prev = a.frames[k - 1].time_s - tk;
    let lead = match feature {
        FallFeature::CentreOfMass => offset,
        FallFeature::LeadingEdge => 0.0,
    };
    let t_imp = impact::contact_time(&fit, lead, plate_y, t_prev, 0.0);
    let v = fit.v_at_px_s(t_imp);
    if v <= 0.0 {
        a.warnings.push("the drop is not falling before impact".into());
    }
    a.drop_radius_m = Some(if !whole.is_empty() {
        let areas: Vec<f64> = whole.iter().map(|r| r.drop.as_ref().unwrap().area_px as f64).collect();
        (areas.iter().sum::<f64>() / areas.len() as f64 / std::f64::consts::PI).sqrt() * s
    } else {
        offset * s
    });
    a.impact_frame = Some(k);
    a.impact_time_s = Some(tk + t_imp);
    a.impact_speed_m_s = Some((v * s, fit.v_err_px_s * s));
    a.contact_height_px = Some(offset);
    a.fall = Some(fit);
    a.fall_feature = Some(feature);

    // The bounce: trusted frames from the impact on.
    // A drop exactly as in the frame before that showed it is a held copy (an animation holding
    // its last picture), not the drop at rest: left out, or the apex would seem filmed.
    let mut after: Vec<&FrameRecord> = Vec::new();
    for r in a.frames[k..].iter().filter(|r| r.drop.as_ref().is_some_and(|d| d.trusted)) {
        if after.last().is_none_or(|p| p.drop != r.drop) {
            after.push(r);
        }
    }
    let ts: Vec<f64> = after.iter().map(|r| r.time_s).collect();
    let rise: Vec<f64> =
        after.iter().map(|r| (plate_y - r.drop.as_ref().unwrap().com_y_px - offset) * s).collect();
    let touching: Vec<bool> = after.iter().map(|r| r.drop.as_ref().unwrap().touches_plate).collect();
    let lost =
        a.frames[k..].iter().filter(|r| !r.repeated && r.drop.as_ref().is_none_or(|d| !d.trusted)).count();
    if lost > 0 {
        a.warnings.push(format!(
            "{lost} frames after impact have no trusted centre of mass (drop lost or cut by the edge)"
        ));
    }
    let mut b = bounce::measure(
        &ts,
        &rise,
        &touching,
        v * s,
        a.settings.gravity_m_s2,
        a.settings.min_bounce_rise_px * s,
    );
    // Undecided: the drop neither left the plate nor rose, and the film ends before a drop of
    // this size and speed would have shown a rebound (a few of its inertial times D/U).
    let n = a.frames.len();
    let after_s = a.frames[n - 1].time_s - (tk + t_imp);
    let decide_s = (bounce::DECIDE_FRAMES as f64 / a.fps)
        .max(bounce::DECIDE_INERTIAL_TIMES * 2.0 * offset * s / (v * s).max(1e-9));
    if b.bounced == Some(false) && after_s < decide_s {
        b.bounced = None;
        a.warnings.push(format!(
            "the film ends {:.2} ms after contact, before the outcome shows (a rebound of this drop could take {:.2} ms): \
             bounced is unknown",
            after_s * 1e3,
            decide_s * 1e3
        ));
    }
    if b.ep_over_ek > bounce::MAX_PLAUSIBLE_EP_OVER_EK {
        return Err(Error::input(
            &a.video,
            "frames",
            format!(
                "the drop rises after impact higher than its impact speed allows (E_p/E_k = {:.2}, U = {:.3} m/s): \
                 the film may be played backwards, or the scale (scale_um_per_px) or frame rate (fps) be wrong",
                b.ep_over_ek,
                v * s
            ),
        ));
    }
    a.bounce = Some(b);
    Ok(())
}

/// Bottom views: impact = first frame whose drop shows a footprint (pixels darker than the body
/// seen through the glass); no speed or rise from this view.
fn bottom_impact(a: &mut Analysis) {
    let k = a.frames.iter().position(|r| r.footprint_px.is_some_and(|n| n >= a.settings.min_footprint_px));
    a.impact_frame = k;
    a.impact_time_s = k.map(|k| a.frames[k].time_s);
    let areas: Vec<f64> = a.frames[..k.unwrap_or(a.frames.len())]
        .iter()
        .filter_map(|r| r.drop.as_ref().filter(|d| d.trusted).map(|d| d.area_px as f64))
        .collect();
    if !areas.is_empty() {
        a.drop_radius_m = Some(
            (areas.iter().sum::<f64>() / areas.len() as f64 / std::f64::consts::PI).sqrt() * a.m_per_px(),
        );
    }
    if k.is_none() {
        a.warnings.push("no footprint found: the drop never seemed to touch the glass".into());
    }
}
