//! Impact analysis: from a recording to the numbers the paper plots (centre of mass, h(t),
//! impact speed, E_p/E_k, ejected particles).
//!
//! [`analyze`] runs the whole chain on any [`FrameSource`]:
//! 1. background: the per-pixel median of the frames before the drop arrives (the first frames
//!    that differ from frame 0 by no more than noise), and the noise from two of them;
//! 2. the plate line (side views): found in the background, or given (`plate_row`);
//! 3. the threshold: Otsu's method on a 16-bit histogram of relative darkness pooled over up to
//!    24 frames spread over the recording, or given;
//! 4. per frame (in parallel with rayon, frames read in order): components ([`segment`]), the
//!    drop linked from the last frame ([`track`]), the other objects as ejecta candidates;
//! 5. impact and impact speed ([`impact`]), the bounce ([`bounce`]), ejected particles
//!    ([`ejecta`]).
//!
//! Pixel convention of every coordinate in the outputs: pixel centres at integers, (0, 0) the
//! centre of the top-left pixel, y pointing down. Heights h are measured up from the plate.

pub mod batch;
pub mod bounce;
pub mod ejecta;
pub mod impact;
pub mod output;
pub mod segment;
pub mod svg;
pub mod track;

pub use crate::video::synth::View;
pub use track::CentroidMode;

use crate::error::{Error, Result};
use crate::video::{Frame, FrameSource};
use rayon::prelude::*;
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
    /// Most frames used for the background. Default 9.
    pub background_frames: usize,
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
            background_frames: 9,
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

/// The droplet's make-up, for E_p ≈ (4/3) π r_d³ [φ ρ_p + (1 − φ) ρ_l] g h.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropletMaterial {
    /// Packing fraction φ.
    pub packing_fraction: f64,
    /// Particle density (kg/m³).
    pub particle_density_kg_m3: f64,
    /// Liquid density (kg/m³).
    pub liquid_density_kg_m3: f64,
    /// Drop radius (m); measured from the drop's area before impact when not given.
    pub radius_m: Option<f64>,
}

/// One frame of the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameRecord {
    /// Frame index.
    pub frame: usize,
    /// Time (s).
    pub time_s: f64,
    /// The drop, if seen.
    pub drop: Option<track::DropObservation>,
    /// Bottom views: footprint pixels inside the drop.
    pub footprint_px: Option<u64>,
    /// Objects other than the drop.
    pub objects: usize,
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
    /// Frames averaged for the background.
    pub background_frames: usize,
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
    /// Side views: U (m/s) and its standard error.
    pub impact_speed_m_s: Option<(f64, f64)>,
    /// Side views: the drop's centre of mass above its lowest point at contact (px).
    pub contact_height_px: Option<f64>,
    /// Side views: the bounce.
    pub bounce: Option<bounce::Bounce>,
    /// Drop radius from its area before impact (m).
    pub drop_radius_m: Option<f64>,
    /// Every track of objects other than the drop, ejected or not.
    pub tracks: Vec<ejecta::EjectaTrack>,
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
    pub max_rise_m: Option<f64>,
    pub max_rise_time_s: Option<f64>,
    pub upward_rise_m: Option<f64>,
    pub ep_over_ek: Option<f64>,
    pub bounced: Option<bool>,
    pub detached: Option<bool>,
    pub splashed: bool,
    pub ejected_count: usize,
    pub drop_radius_m: Option<f64>,
    pub droplet_ep_max_j: Option<f64>,
    pub plate_y_px: Option<f64>,
    pub plate_line: Option<&'static str>,
    pub threshold_relative_darkness: f64,
    pub threshold_source: &'static str,
    pub background_frames: usize,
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
        let droplet_ep_max_j = match (&self.settings.droplet, &self.bounce) {
            (Some(d), Some(b)) => d.radius_m.or(self.drop_radius_m).map(|r| {
                crate::physics::droplet_potential_energy_j(
                    r,
                    d.packing_fraction,
                    d.particle_density_kg_m3,
                    d.liquid_density_kg_m3,
                    b.max_rise_m,
                    self.settings.gravity_m_s2,
                )
            }),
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
            max_rise_m: self.bounce.as_ref().map(|b| b.max_rise_m),
            max_rise_time_s: self.bounce.as_ref().and_then(|b| b.max_rise_time_s),
            upward_rise_m: self.bounce.as_ref().map(|b| b.upward_rise_m),
            ep_over_ek: self.bounce.as_ref().map(|b| b.ep_over_ek),
            bounced: self.bounce.as_ref().map(|b| b.bounced),
            detached: self.bounce.as_ref().map(|b| b.detached),
            splashed: ejected_count > 0,
            ejected_count,
            drop_radius_m: self.drop_radius_m,
            droplet_ep_max_j,
            plate_y_px: if side { self.plate.map(|p| p.0) } else { None },
            plate_line: self.plate.map(|p| p.1),
            threshold_relative_darkness: self.segmenter.threshold(),
            threshold_source: self.threshold_source,
            background_frames: self.background_frames,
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
        Some(f) => return Err(Error::usage("--fps", format!("expected a positive frame rate, got {f}"))),
        None => {
            return Err(Error::usage(
                "--fps",
                format!("{} carries no frame rate: give --fps", path.display()),
            ))
        }
    };
    let n = source.len();
    if n < 4 {
        return Err(Error::input(&path, "frames", format!("{n} frames: the analysis needs at least 4")));
    }
    let (w, h) = (info.width, info.height);
    let mut warnings = Vec::new();

    // 1. Background: frames before anything arrives.
    let first: Vec<Frame> =
        (0..(settings.background_frames + 1).min(n)).map(|i| source.read_frame(i)).collect::<Result<_>>()?;
    // Shot noise makes the variance of a grey value proportional to it, so differences from
    // frame 0 are compared in units of √I: one noise scale for bright and dark parts alike.
    let z_noise = segment::shot_noise_scale(&first[0], &first[1]);
    let changed = |f: &Frame| -> u64 {
        f.as_raw()
            .iter()
            .zip(first[0].as_raw())
            .filter(|(&p, &q)| {
                let (p, q) = (p as f32, q as f32);
                q > 0.0 && (q - p) > 6.0 * z_noise * q.sqrt() && (q - p) > 0.02 * q
            })
            .count() as u64
    };
    let arrival_in_first = (1..first.len()).find(|&i| changed(&first[i]) >= settings.min_object_area_px);
    let bg_count = arrival_in_first.unwrap_or(first.len()).min(settings.background_frames);
    if bg_count < 2 {
        return Err(Error::input(
            &path,
            "frame 1",
            "the picture changes from the first frame on: the analysis needs at least two frames before the \
             drop arrives to make the background",
        ));
    }
    let background = segment::median_background(&first[..bg_count]);
    let noise = segment::relative_noise(&first[0], &first[1], &background);

    // 2. The plate line.
    let plate = match settings.view {
        View::Bottom => None,
        View::Side => match settings.plate_row {
            Some(r) if r == 0 || r >= h => {
                return Err(Error::usage(
                    "--plate-row",
                    format!("expected a row between 1 and {}, got {r}", h - 1),
                ))
            }
            Some(r) => Some((r as f64 - 0.5, "given")),
            None => match segment::find_plate_line(&background, w, h) {
                Some((y, step)) if step >= 0.1 => Some((y, "found")),
                _ => return Err(Error::input(
                    &path,
                    "background",
                    "no plate line found in the side view (no row where the picture turns clearly darker \
                         going down): give --plate-row",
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
    let (threshold, threshold_source) = match settings.threshold {
        Some(t) => (t, "given"),
        None => {
            let probe = Segmenter::new(w, h, rows, background.clone(), 0.5, 1);
            let mut hist = vec![0u64; segment::DARKNESS_BINS];
            let start = bg_count;
            let samples = 24.min(n - start);
            for k in 0..samples {
                let i = start + k * (n - start) / samples;
                probe.add_to_histogram(&source.read_frame(i)?, &mut hist);
            }
            let otsu = segment::otsu_level(&hist) as f64 / 65535.0;
            // Never inside the noise: at least 6 σ, and 5 % in any case.
            let floor = (6.0 * noise).max(0.05);
            if otsu < floor {
                warnings.push(format!(
                    "Otsu's threshold {otsu:.3} lies within the noise; using {floor:.3} (6 σ of the noise)"
                ));
            }
            (otsu.max(floor).min(0.95), "otsu")
        }
    };
    let segmenter = Segmenter::new(w, h, rows, background, threshold, settings.min_object_area_px);

    // 4. Per frame: segmentation in parallel, tracking in order.
    let mut tracker = track::DropTracker::new(settings.min_drop_area_px);
    let mut ejecta_tracker = ejecta::EjectaTracker::new();
    let mut records = Vec::with_capacity(n);
    let chunk = 4 * rayon::current_num_threads().max(1);
    let mut i0 = 0;
    while i0 < n {
        let i1 = (i0 + chunk).min(n);
        let frames: Vec<Frame> = (i0..i1).map(|i| source.read_frame(i)).collect::<Result<_>>()?;
        for f in &frames {
            if (f.width(), f.height()) != (w, h) {
                return Err(Error::input(
                    &path,
                    format!("frame {i0}"),
                    "frame size differs from the first frame's",
                ));
            }
        }
        let segs: Vec<Vec<Component>> = frames.par_iter().map(|f| segmenter.segment(f)).collect();
        for (k, (frame, comps)) in frames.iter().zip(segs).enumerate() {
            let i = i0 + k;
            let time_s = source.frame_time_s(i);
            let time_s = if info.fps.is_none() || settings.fps.is_some() { i as f64 / fps } else { time_s };
            let drop_idx = tracker.pick(i, &comps);
            let drop = drop_idx.map(|d| {
                let c = &comps[d];
                let com = match settings.centroid {
                    CentroidMode::Area => (c.centroid_x_px, c.centroid_y_px),
                    CentroidMode::Intensity => segmenter.weighted_centroid(frame, c),
                };
                track::observe(c, com)
            });
            let footprint_px = match (settings.view, drop_idx) {
                (View::Bottom, Some(d)) => {
                    Some(segmenter.count_darker(frame, &comps[d], settings.footprint_darkness))
                }
                _ => None,
            };
            let dets: Vec<ejecta::Detection> = comps
                .iter()
                .enumerate()
                .filter(|(j, c)| {
                    Some(*j) != drop_idx && c.area_px >= settings.ejecta.min_area_px && !c.touches_edge
                })
                .map(|(_, c)| {
                    let (dist, gap) = match &drop {
                        Some(d) => {
                            let b = d.bbox;
                            let dx = (b[0] as f64 - 0.5 - c.centroid_x_px)
                                .max(c.centroid_x_px - b[2] as f64 - 0.5)
                                .max(0.0);
                            let dy = (b[1] as f64 - 0.5 - c.centroid_y_px)
                                .max(c.centroid_y_px - b[3] as f64 - 0.5)
                                .max(0.0);
                            ((c.centroid_x_px - d.com_x_px).hypot(c.centroid_y_px - d.com_y_px), dx.hypot(dy))
                        }
                        None => (f64::NAN, f64::NAN),
                    };
                    ejecta::Detection {
                        frame: i,
                        time_s,
                        x_px: c.centroid_x_px,
                        y_px: c.centroid_y_px,
                        area_px: c.area_px,
                        distance_px: dist,
                        gap_px: gap,
                    }
                })
                .collect();
            // Only objects seen beside a drop can have left it, and only beside the whole drop:
            // while the drop crosses the frame's edge its cut-off pieces are separate objects.
            if drop.as_ref().is_some_and(|d| !d.touches_edge) {
                ejecta_tracker.push(i, &dets, &settings.ejecta);
            }
            records.push(FrameRecord {
                frame: i,
                time_s,
                objects: comps.len() - drop_idx.is_some() as usize,
                drop,
                footprint_px,
            });
        }
        i0 = i1;
        progress(i0, n);
    }
    let arrival_frame = records.iter().position(|r| r.drop.is_some() || r.objects > 0);
    if records.iter().all(|r| r.drop.is_none()) {
        return Err(Error::input(
            &path,
            "frames",
            format!(
                "no drop found in {n} frames (nothing of at least {} px at least {:.0} % darker than the background)",
                settings.min_drop_area_px,
                100.0 * threshold
            ),
        ));
    }

    let mut a = Analysis {
        settings: settings.clone(),
        fps,
        video: path.clone(),
        bit_depth: info.bit_depth,
        frames: records,
        background_frames: bg_count,
        arrival_frame,
        noise_relative: noise,
        plate,
        segmenter,
        threshold_source,
        impact_frame: None,
        impact_time_s: None,
        fall: None,
        impact_speed_m_s: None,
        contact_height_px: None,
        bounce: None,
        drop_radius_m: None,
        tracks: Vec::new(),
        warnings,
    };
    match settings.view {
        View::Side => side_impact(&mut a)?,
        View::Bottom => bottom_impact(&mut a),
    }
    a.tracks = ejecta_tracker.finish(n - 1, &settings.ejecta, a.m_per_px());
    Ok(a)
}

fn check_settings(s: &AnalysisSettings) -> Result<()> {
    if !(s.um_per_px > 0.0 && s.um_per_px.is_finite()) {
        return Err(Error::usage(
            "--scale-um-per-px",
            format!("expected a positive scale, got {}", s.um_per_px),
        ));
    }
    if let Some(t) = s.threshold {
        if !(t > 0.0 && t < 1.0) {
            return Err(Error::usage(
                "--threshold",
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
/// it; U from the free-fall fit over the trusted frames before; the bounce after.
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
                 (if the plate line is wrong, give --plate-row)"
            ),
        ));
    };
    let before: Vec<&FrameRecord> = a.frames[..k]
        .iter()
        .filter(|r| r.drop.as_ref().is_some_and(|d| d.trusted && !d.touches_plate))
        .collect();
    let before = &before[before.len().saturating_sub(a.settings.fit_frames)..];
    if before.len() < 3 {
        return Err(Error::input(
            &a.video,
            format!("frame {k}"),
            format!(
                "only {} frames show the whole drop falling before it reaches the plate: the impact speed needs at least 3",
                before.len()
            ),
        ));
    }
    // Times relative to the impact frame keep the fit well conditioned.
    let tk = a.frames[k].time_s;
    let t: Vec<f64> = before.iter().map(|r| r.time_s - tk).collect();
    let y: Vec<f64> = before.iter().map(|r| r.drop.as_ref().unwrap().com_y_px).collect();
    let fit =
        impact::fit_free_fall(&t, &y, g_px).ok_or_else(|| Error::Failed("free-fall fit failed".into()))?;
    // The lowest point of the drop's pixels lies half a pixel below the lowest row's centre.
    let offsets: Vec<f64> = before
        .iter()
        .map(|r| r.drop.as_ref().map(|d| d.bbox[3] as f64 + 0.5 - d.com_y_px).unwrap())
        .collect();
    let offset = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let t_prev = a.frames[k - 1].time_s - tk;
    let t_imp = impact::contact_time(&fit, offset, plate_y, t_prev, 0.0);
    let v = fit.v_at_px_s(t_imp);
    if v <= 0.0 {
        a.warnings.push("the drop is not falling before impact".into());
    }
    let areas: Vec<f64> = before.iter().map(|r| r.drop.as_ref().unwrap().area_px as f64).collect();
    a.drop_radius_m =
        Some((areas.iter().sum::<f64>() / areas.len() as f64 / std::f64::consts::PI).sqrt() * s);
    a.impact_frame = Some(k);
    a.impact_time_s = Some(tk + t_imp);
    a.impact_speed_m_s = Some((v * s, fit.v_err_px_s * s));
    a.contact_height_px = Some(offset);
    a.fall = Some(fit);

    // The bounce: trusted frames from the impact on.
    let after: Vec<&FrameRecord> =
        a.frames[k..].iter().filter(|r| r.drop.as_ref().is_some_and(|d| d.trusted)).collect();
    let ts: Vec<f64> = after.iter().map(|r| r.time_s).collect();
    let rise: Vec<f64> =
        after.iter().map(|r| (plate_y - r.drop.as_ref().unwrap().com_y_px - offset) * s).collect();
    let touching: Vec<bool> = after.iter().map(|r| r.drop.as_ref().unwrap().touches_plate).collect();
    let lost = a.frames[k..].iter().filter(|r| r.drop.as_ref().is_none_or(|d| !d.trusted)).count();
    if lost > 0 {
        a.warnings.push(format!(
            "{lost} frames after impact have no trusted centre of mass (drop lost or cut by the edge)"
        ));
    }
    a.bounce = Some(bounce::measure(
        &ts,
        &rise,
        &touching,
        v * s,
        a.settings.gravity_m_s2,
        a.settings.min_bounce_rise_px * s,
    ));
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
