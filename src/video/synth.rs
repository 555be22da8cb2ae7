//! A synthetic camera: frames of a droplet impact whose truth is known, rendered the way a
//! high-speed camera sees them.
//!
//! A [`SynthCamera`] holds the optics (view, size, scale, frame rate, bit depth, illumination,
//! blur, noise, a static dust spot, the plate and its glass band); a list of [`SynthFrame`]s holds
//! what is in front of it in each frame (the drop's body as an ellipse, the wetted footprint in
//! bottom views, particles as discs). [`SynthVideo`] renders any frame on demand and is itself a
//! [`FrameSource`], so the analysis can run on it without files; [`SynthVideo::truth`] gives the
//! true centres per frame. [`BallisticDrop`] makes the frames of a simple impact (free fall at a
//! known speed, then a bounce, a sticking spread, or a splash with ejected particles).
//!
//! Conventions: x to the right, y **down**, pixel centres at integer coordinates (the centre of
//! the top-left pixel is (0, 0), its edges at ±0.5). Grey values carry `bit_depth` useful bits.
//!
//! The image model: a backlit shadowgraph. The background brightness B(x, y) has a left-right
//! tilt and vignetting; objects multiply it by their transmission (a dark drop passes about 8 % of
//! the light, a bright specular spot inside it much more). In side views the glass band below
//! the plate line is darker, and the drop's mirror image appears in it. In bottom views the
//! camera looks up through the glass: the drop body is a half-dark disc and the wetted footprint
//! is darker still. The image is blurred with a Gaussian (the lens), then photon shot noise
//! (Poisson, approximated as Gaussian with variance = electrons) and read noise are added, and the
//! result quantised to the bit depth.

use crate::error::{Error, Result};
use crate::video::{Frame, FrameSource, VideoInfo};
use crate::view::View;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A static dust spot on the optics or the sensor: part of every frame, the background included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dust {
    /// Centre x (px).
    pub x_px: f64,
    /// Centre y (px).
    pub y_px: f64,
    /// Radius (px).
    pub radius_px: f64,
    /// Fraction of the light it lets through (0 = black).
    pub transmission: f64,
}

/// The camera and the lighting: everything that stays the same from frame to frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SynthCamera {
    /// Side or bottom view.
    pub view: View,
    /// Frame width (px).
    pub width: u32,
    /// Frame height (px).
    pub height: u32,
    /// Frames per second. Default 6200, the paper's camera.
    pub fps: f64,
    /// Object-space scale (µm per pixel). Default 20, the paper's.
    pub um_per_px: f64,
    /// Useful bits per grey value, 8 to 16. Default 12.
    pub bit_depth: u32,
    /// Seed of the noise; frame `i` uses a stream derived from it, so frames render the same in
    /// any order.
    pub seed: u64,
    /// Background brightness at the centre, as a fraction of full scale. Default 0.7.
    pub background_level: f64,
    /// Relative brightness change from the left edge to the right edge (uneven illumination).
    /// Default 0.3: the right edge is 30 % brighter than the left.
    pub illumination_tilt: f64,
    /// Relative darkening at the frame corners (vignetting). Default 0.2.
    pub vignetting: f64,
    /// Electrons at full scale: sets the photon shot noise (σ/signal = 1/√electrons).
    /// Default 10 000, so a mid-grey background has about 1.2 % noise.
    pub full_well_electrons: f64,
    /// Read noise, as a fraction of full scale. Default 0.002.
    pub read_noise: f64,
    /// Gaussian blur of the lens (px). Default 0.8.
    pub blur_sigma_px: f64,
    /// A static dust spot, or none.
    pub dust: Option<Dust>,
    /// Side view: y of the plate's top surface (px, may be fractional). Default 0.8 × height,
    /// on a pixel edge.
    pub plate_y_px: f64,
    /// Side view: brightness of the glass band below the plate line, relative to the background.
    pub substrate_transmission: f64,
    /// Side view: strength of the drop's reflection in the glass: the reflected drop lets this
    /// fraction of the band's light through.
    pub reflection_transmission: f64,
    /// Transmission of the drop body (side view and bottom view before contact). Default 0.08.
    pub drop_transmission: f64,
    /// Bottom view: transmission of the drop body seen through the glass. Default 0.45.
    pub bottom_drop_transmission: f64,
    /// Bottom view: transmission of the wetted footprint. Default 0.1.
    pub footprint_transmission: f64,
    /// Transmission of a particle. Default 0.1.
    pub particle_transmission: f64,
    /// A bright specular spot inside the drop (radius as a fraction of the drop's): tests hole
    /// filling. 0 for none. Default 0.2.
    pub specular_radius_fraction: f64,
    /// Transmission inside the specular spot. Default 0.85 (almost as bright as the background).
    pub specular_transmission: f64,
}

impl Default for SynthCamera {
    fn default() -> Self {
        SynthCamera {
            view: View::Side,
            width: 256,
            height: 256,
            fps: 6200.0,
            um_per_px: 20.0,
            bit_depth: 12,
            seed: 1,
            background_level: 0.7,
            illumination_tilt: 0.3,
            vignetting: 0.2,
            full_well_electrons: 10_000.0,
            read_noise: 0.002,
            blur_sigma_px: 0.8,
            dust: None,
            plate_y_px: 204.5,
            substrate_transmission: 0.4,
            reflection_transmission: 0.5,
            drop_transmission: 0.08,
            bottom_drop_transmission: 0.45,
            footprint_transmission: 0.1,
            particle_transmission: 0.1,
            specular_radius_fraction: 0.2,
            specular_transmission: 0.85,
        }
    }
}

impl SynthCamera {
    /// A camera of the given view and size with the other settings at their defaults; the plate
    /// sits at 80 % of the height, on a pixel edge, and a dust spot in the upper left quarter.
    pub fn new(view: View, width: u32, height: u32) -> Self {
        SynthCamera {
            view,
            width,
            height,
            plate_y_px: (0.8 * height as f64).floor() + 0.5,
            dust: Some(Dust {
                x_px: 0.3 * width as f64,
                y_px: 0.35 * height as f64,
                radius_px: 3.0,
                transmission: 0.5,
            }),
            ..SynthCamera::default()
        }
    }

    /// Object-space scale in metres per pixel.
    pub fn m_per_px(&self) -> f64 {
        self.um_per_px * 1e-6
    }

    /// Check the settings (`file` names where they came from, for the message).
    pub fn check(&self, file: &Path) -> Result<()> {
        let c = crate::config::Checker::new(file);
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(c.fail("camera.width", "expected a frame size between 1 and 16384 pixels"));
        }
        if !(8..=16).contains(&self.bit_depth) {
            return Err(c.fail("camera.bit_depth", "expected 8 to 16 bits"));
        }
        c.positive("camera.fps", self.fps)?;
        c.positive("camera.um_per_px", self.um_per_px)?;
        c.strictly_within("camera.background_level", self.background_level, 0.0, 1.0)?;
        c.positive("camera.full_well_electrons", self.full_well_electrons)?;
        c.non_negative("camera.read_noise", self.read_noise)?;
        c.non_negative("camera.blur_sigma_px", self.blur_sigma_px)?;
        for (name, t) in [
            ("substrate_transmission", self.substrate_transmission),
            ("reflection_transmission", self.reflection_transmission),
            ("drop_transmission", self.drop_transmission),
            ("bottom_drop_transmission", self.bottom_drop_transmission),
            ("footprint_transmission", self.footprint_transmission),
            ("particle_transmission", self.particle_transmission),
            ("specular_transmission", self.specular_transmission),
        ] {
            c.within(&format!("camera.{name}"), t, 0.0, 1.0)?;
        }
        c.within("camera.specular_radius_fraction", self.specular_radius_fraction, 0.0, 0.9)?;
        Ok(())
    }

    /// The noiseless, unblurred background brightness (fraction of full scale) of every pixel.
    fn background(&self) -> Vec<f32> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut b = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let u = (x as f64 + 0.5) / w as f64 - 0.5;
                let v = (y as f64 + 0.5) / h as f64 - 0.5;
                let mut level = self.background_level
                    * (1.0 + self.illumination_tilt * u)
                    * (1.0 - self.vignetting * 2.0 * (u * u + v * v));
                if self.view == View::Side {
                    // The part of the pixel below the plate surface sees the glass band.
                    let below = (y as f64 + 0.5 - self.plate_y_px).clamp(0.0, 1.0);
                    level *= 1.0 - (1.0 - self.substrate_transmission) * below;
                }
                b[y * w + x] = level as f32;
            }
        }
        if let Some(d) = self.dust {
            let e = Ellipse { x_px: d.x_px, y_px: d.y_px, rx_px: d.radius_px, ry_px: d.radius_px };
            cover_ellipse(&e, self.width, self.height, None, |i, c| {
                b[i] *= (1.0 - (1.0 - d.transmission) * c) as f32;
            });
        }
        b
    }
}

/// An ellipse with axes along x and y: a drop's body, a footprint, a particle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ellipse {
    /// Centre x (px).
    pub x_px: f64,
    /// Centre y (px).
    pub y_px: f64,
    /// Half-width (px).
    pub rx_px: f64,
    /// Half-height (px).
    pub ry_px: f64,
}

impl Ellipse {
    /// A circle.
    pub fn circle(x_px: f64, y_px: f64, radius_px: f64) -> Self {
        Ellipse { x_px, y_px, rx_px: radius_px, ry_px: radius_px }
    }

    /// Whether the whole ellipse lies inside a `width` × `height` frame (pixel edges at −0.5 and
    /// size − 0.5).
    pub fn inside_frame(&self, width: u32, height: u32) -> bool {
        self.x_px - self.rx_px >= -0.5
            && self.y_px - self.ry_px >= -0.5
            && self.x_px + self.rx_px <= width as f64 - 0.5
            && self.y_px + self.ry_px <= height as f64 - 0.5
    }
}

/// A particle in a frame, with an identity that stays the same across frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SynthParticle {
    /// Identity (the same particle in every frame).
    pub id: usize,
    /// Centre x (px).
    pub x_px: f64,
    /// Centre y (px).
    pub y_px: f64,
    /// Radius (px).
    pub radius_px: f64,
}

/// What is in front of the camera in one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SynthFrame {
    /// The drop's body (its 2D projection), when in view.
    pub drop: Option<Ellipse>,
    /// Bottom view: the wetted footprint, while the drop touches the glass.
    pub footprint: Option<Ellipse>,
    /// Free particles (ejected ones).
    pub particles: Vec<SynthParticle>,
}

/// One row of the truth table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthRow {
    /// Frame index.
    pub frame: usize,
    /// Time of the frame (s).
    pub time_s: f64,
    /// `drop` or `particle`.
    pub kind: &'static str,
    /// 0 for the drop; the particle's identity.
    pub id: usize,
    /// True centre of mass x (px, pixel-centre convention).
    pub x_px: f64,
    /// True centre of mass y (px, pixel-centre convention, y down).
    pub y_px: f64,
    /// Half-width (px).
    pub radius_x_px: f64,
    /// Half-height (px).
    pub radius_y_px: f64,
    /// Whether the object lies wholly inside the frame.
    pub inside_frame: bool,
    /// The drop: whether it touches the plate (side: its outline reaches the plate's surface;
    /// bottom: it has a footprint).
    pub in_contact: Option<bool>,
    /// The drop: its wetted diameter (px): side views the chord of its outline half a pixel above
    /// the plate (the centre of the last row above it), bottom views the footprint's; 0 off the
    /// plate.
    pub contact_diameter_px: Option<f64>,
    /// The drop: the spreading factor D/D₀ (its width over its diameter before impact), when the
    /// video knows that diameter.
    pub beta: Option<f64>,
    /// Side views, the drop: the volume of its outline turned about the vertical (px³).
    pub volume_px3: Option<f64>,
}

/// A synthetic recording: a camera and the objects of every frame. Frames are rendered on
/// demand (deterministically from the seed), so memory stays at one frame.
#[derive(Debug, Clone)]
pub struct SynthVideo {
    camera: SynthCamera,
    frames: Vec<SynthFrame>,
    background: Vec<f32>,
    info: VideoInfo,
    /// Time of frame 0 (s); frame i is at `time0_s + i / fps`.
    time0_s: f64,
    /// The drop's radius before impact (px), when known: the truth then gives β.
    drop_radius_px: Option<f64>,
}

impl SynthVideo {
    /// A video of `frames` seen by `camera`; frame 0 is at time `time0_s`.
    pub fn new(camera: SynthCamera, frames: Vec<SynthFrame>, time0_s: f64) -> Self {
        let mut info =
            VideoInfo::new("synthetic", "synthetic", camera.width, camera.height, camera.bit_depth);
        info.frame_count = frames.len();
        info.fps = Some(camera.fps);
        info.camera = Some("splashlab synthetic camera".into());
        info.black_level = Some(0);
        info.white_level = Some((1u32 << camera.bit_depth) - 1);
        let background = camera.background();
        SynthVideo { camera, frames, background, info, time0_s, drop_radius_px: None }
    }

    /// The same video, knowing the drop's radius before impact (px), so that its truth gives the
    /// spreading factor.
    pub fn with_drop_radius(mut self, radius_px: f64) -> Self {
        self.drop_radius_px = Some(radius_px);
        self
    }

    /// The camera.
    pub fn camera(&self) -> &SynthCamera {
        &self.camera
    }

    /// The objects of every frame.
    pub fn frames(&self) -> &[SynthFrame] {
        &self.frames
    }

    /// Render frame `index` (no bounds check beyond a clear panic: use [`FrameSource::read_frame`]
    /// for a checked read).
    pub fn render(&self, index: usize) -> Frame {
        let cam = &self.camera;
        let (w, h) = (cam.width, cam.height);
        let mut light = self.background.clone();
        let objects = &self.frames[index];
        let plate = (cam.view == View::Side).then_some(cam.plate_y_px);
        let mut darken = |e: &Ellipse, t: f64, clip: Option<Clip>| {
            cover_ellipse(e, w, h, clip, |i, c| light[i] *= (1.0 - (1.0 - t) * c) as f32);
        };
        let drop_t = match cam.view {
            View::Side => cam.drop_transmission,
            View::Bottom => cam.bottom_drop_transmission,
        };
        if let Some(d) = objects.drop {
            darken(&d, drop_t, plate.map(Clip::Above));
            if let Some(p) = plate {
                darken(&mirror(&d, p), cam.reflection_transmission, Some(Clip::Below(p)));
            }
            if cam.specular_radius_fraction > 0.0 && drop_t > 0.0 {
                // A highlight up and left of the centre, as from a light above the camera.
                let r = cam.specular_radius_fraction * d.rx_px.min(d.ry_px);
                let s = Ellipse::circle(d.x_px - 0.3 * d.rx_px, d.y_px - 0.3 * d.ry_px, r);
                let gain = cam.specular_transmission.max(drop_t) / drop_t;
                // 1 − (1 − gain) c with gain > 1 brightens.
                darken(&s, gain, None);
            }
        }
        if let Some(f) = objects.footprint {
            // The footprint lies inside the body: darken the body's light to the footprint's.
            let t = (cam.footprint_transmission / drop_t.max(1e-9)).min(1.0);
            darken(&f, t, None);
        }
        for p in &objects.particles {
            let e = Ellipse::circle(p.x_px, p.y_px, p.radius_px);
            darken(&e, cam.particle_transmission, plate.map(Clip::Above));
            if let Some(pl) = plate {
                darken(&mirror(&e, pl), cam.reflection_transmission, Some(Clip::Below(pl)));
            }
        }
        let light = gaussian_blur(&light, w as usize, h as usize, cam.blur_sigma_px);
        let max_level = ((1u32 << cam.bit_depth) - 1) as f64;
        let mut rng =
            ChaCha8Rng::seed_from_u64(cam.seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut data = Vec::with_capacity(light.len());
        for &l in &light {
            let electrons = l as f64 * cam.full_well_electrons;
            let shot: f64 = StandardNormal.sample(&mut rng);
            let read: f64 = StandardNormal.sample(&mut rng);
            let signal = (electrons + shot * electrons.max(0.0).sqrt()) / cam.full_well_electrons
                + read * cam.read_noise;
            data.push((signal * max_level).round().clamp(0.0, max_level) as u16);
        }
        Frame::from_raw(w, h, data).expect("buffer of width × height")
    }

    /// The true centres of the drop and the particles in every frame.
    pub fn truth(&self) -> Vec<TruthRow> {
        let mut rows = Vec::new();
        let (w, h) = (self.camera.width, self.camera.height);
        for (i, f) in self.frames.iter().enumerate() {
            let time_s = self.frame_time_s(i);
            if let Some(d) = f.drop {
                let side = self.camera.view == View::Side;
                let plate = self.camera.plate_y_px;
                let in_contact = if side { d.y_px + d.ry_px >= plate - 1e-9 } else { f.footprint.is_some() };
                let contact_diameter_px = match (in_contact, side) {
                    (false, _) => 0.0,
                    (true, true) => {
                        let dy = (plate - 0.5 - d.y_px) / d.ry_px;
                        2.0 * d.rx_px * (1.0 - dy * dy).max(0.0).sqrt()
                    }
                    (true, false) => f.footprint.map_or(0.0, |e| 2.0 * e.rx_px),
                };
                rows.push(TruthRow {
                    frame: i,
                    time_s,
                    kind: "drop",
                    id: 0,
                    x_px: d.x_px,
                    y_px: d.y_px,
                    radius_x_px: d.rx_px,
                    radius_y_px: d.ry_px,
                    inside_frame: d.inside_frame(w, h),
                    in_contact: Some(in_contact),
                    contact_diameter_px: Some(contact_diameter_px),
                    beta: self.drop_radius_px.map(|r| d.rx_px / r),
                    volume_px3: side.then(|| 4.0 / 3.0 * std::f64::consts::PI * d.rx_px * d.rx_px * d.ry_px),
                });
            }
            for p in &f.particles {
                let e = Ellipse::circle(p.x_px, p.y_px, p.radius_px);
                rows.push(TruthRow {
                    frame: i,
                    time_s,
                    kind: "particle",
                    id: p.id,
                    x_px: p.x_px,
                    y_px: p.y_px,
                    radius_x_px: p.radius_px,
                    radius_y_px: p.radius_px,
                    inside_frame: e.inside_frame(w, h),
                    in_contact: None,
                    contact_diameter_px: None,
                    beta: None,
                    volume_px3: None,
                });
            }
        }
        rows
    }

    /// Write the truth table as CSV (`frame,time_s,kind,id,x_px,y_px,radius_x_px,radius_y_px,
    /// inside_frame,in_contact,contact_diameter_px,beta,volume_px3`), atomically.
    pub fn write_truth_csv(&self, path: &Path) -> Result<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        for row in self.truth() {
            w.serialize(&row).map_err(|e| Error::Failed(format!("truth table: {e}")))?;
        }
        let bytes = w.into_inner().map_err(|e| Error::Failed(format!("truth table: {e}")))?;
        crate::fsutil::write_atomic(path, &bytes)
    }
}

impl FrameSource for SynthVideo {
    fn info(&self) -> &VideoInfo {
        &self.info
    }

    fn frame_time_s(&self, index: usize) -> f64 {
        self.time0_s + index as f64 / self.camera.fps
    }

    fn read_frame(&mut self, index: usize) -> Result<Frame> {
        if index >= self.frames.len() {
            return Err(Error::input(
                &self.info.path,
                format!("frame {index}"),
                format!("no such frame: the video has {}", self.frames.len()),
            ));
        }
        Ok(self.render(index))
    }
}

/// Which part of the frame an object may cover (side views: the drop above the plate, its
/// reflection below).
#[derive(Debug, Clone, Copy)]
enum Clip {
    Above(f64),
    Below(f64),
}

fn mirror(e: &Ellipse, plate_y: f64) -> Ellipse {
    Ellipse { y_px: 2.0 * plate_y - e.y_px, ..*e }
}

/// Call `f(pixel index, coverage)` for every pixel the ellipse covers, with the covered fraction
/// of the pixel from 8 × 8 subsamples on the boundary (exact 0 or 1 away from it).
fn cover_ellipse(e: &Ellipse, w: u32, h: u32, clip: Option<Clip>, mut f: impl FnMut(usize, f64)) {
    const SUB: usize = 8;
    if e.rx_px <= 0.0 || e.ry_px <= 0.0 {
        return;
    }
    let x0 = ((e.x_px - e.rx_px - 1.0).floor().max(0.0)) as i64;
    let x1 = ((e.x_px + e.rx_px + 1.0).ceil()).min(w as f64 - 1.0) as i64;
    let y0 = ((e.y_px - e.ry_px - 1.0).floor().max(0.0)) as i64;
    let y1 = ((e.y_px + e.ry_px + 1.0).ceil()).min(h as f64 - 1.0) as i64;
    let rmin = e.rx_px.min(e.ry_px);
    let inside = |x: f64, y: f64| {
        let (u, v) = ((x - e.x_px) / e.rx_px, (y - e.y_px) / e.ry_px);
        let ok = match clip {
            Some(Clip::Above(p)) => y < p,
            Some(Clip::Below(p)) => y > p,
            None => true,
        };
        ok && u * u + v * v <= 1.0
    };
    for y in y0..=y1 {
        for x in x0..=x1 {
            let (xf, yf) = (x as f64, y as f64);
            let (u, v) = ((xf - e.x_px) / e.rx_px, (yf - e.y_px) / e.ry_px);
            let r = (u * u + v * v).sqrt();
            // Distance to the boundary is at least |r − 1| · min(rx, ry) for concentric scaled
            // ellipses; a pixel's corners are within 0.71 px of its centre.
            let near_clip = match clip {
                Some(Clip::Above(p)) | Some(Clip::Below(p)) => (yf - p).abs() < 1.0,
                None => false,
            };
            let cov = if !near_clip && (r - 1.0) * rmin > 0.75 {
                0.0
            } else if !near_clip && (1.0 - r) * rmin > 0.75 {
                if inside(xf, yf) {
                    1.0
                } else {
                    0.0
                }
            } else {
                let mut n = 0;
                for sy in 0..SUB {
                    for sx in 0..SUB {
                        let px = xf - 0.5 + (sx as f64 + 0.5) / SUB as f64;
                        let py = yf - 0.5 + (sy as f64 + 0.5) / SUB as f64;
                        n += inside(px, py) as usize;
                    }
                }
                n as f64 / (SUB * SUB) as f64
            };
            if cov > 0.0 {
                f(y as usize * w as usize + x as usize, cov);
            }
        }
    }
}

/// Separable Gaussian blur with the edge pixels repeated.
fn gaussian_blur(src: &[f32], w: usize, h: usize, sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return src.to_vec();
    }
    let radius = (3.0 * sigma).ceil() as isize;
    let mut kernel: Vec<f32> =
        (-radius..=radius).map(|i| (-(i as f64).powi(2) / (2.0 * sigma * sigma)).exp() as f32).collect();
    let sum: f32 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= sum);
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        let row = &src[y * w..(y + 1) * w];
        for x in 0..w {
            let mut acc = 0.0;
            for (k, &kv) in kernel.iter().enumerate() {
                let xx = (x as isize + k as isize - radius).clamp(0, w as isize - 1) as usize;
                acc += kv * row[xx];
            }
            tmp[y * w + x] = acc;
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        for (k, &kv) in kernel.iter().enumerate() {
            let yy = (y as isize + k as isize - radius).clamp(0, h as isize - 1) as usize;
            let (src_row, dst_row) = (&tmp[yy * w..(yy + 1) * w], &mut out[y * w..(y + 1) * w]);
            for (d, s) in dst_row.iter_mut().zip(src_row) {
                *d += kv * s;
            }
        }
    }
    out
}

/// What happens at the plate in a [`BallisticDrop`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum ImpactOutcome {
    /// The drop leaves the plate at once, upward at `restitution` × U, as a rigid body; it rises
    /// (restitution · U)² / (2 g) and then rests on the plate where it lands.
    Bounce {
        /// Ratio of rebound speed to impact speed.
        restitution: f64,
    },
    /// The drop squashes and spreads on the plate, then leaves it: from first contact (t = 0) to
    /// lift-off at `contact_time_s` its outline is an oblate spheroid resting on the plate, of
    /// spreading factor β(t) = 1 + (β_max − 1) sin(π t / t_c) (half-width β R, half-height R / β²,
    /// the volume conserved); at t_c it is round again and leaves upward at `restitution` × U,
    /// rises (e U)² / (2 g) and rests where it lands.
    Rebound {
        /// Ratio of the take-off speed to the impact speed.
        restitution: f64,
        /// Largest spreading factor D/D₀ (at t_c / 2).
        beta_max: f64,
        /// Time from first contact to lift-off (s).
        contact_time_s: f64,
    },
    /// The drop sticks and flattens: its half-height relaxes to `final_height_fraction` × R with
    /// time constant `spreading_time_s`, area conserved in the picture.
    Stick {
        /// Final half-height over the drop radius.
        final_height_fraction: f64,
        /// Relaxation time of the spreading (s).
        spreading_time_s: f64,
    },
    /// The drop sticks and spreads as in `Stick`, and particles leave it at impact.
    Splash {
        /// Final half-height over the drop radius.
        final_height_fraction: f64,
        /// Relaxation time of the spreading (s).
        spreading_time_s: f64,
        /// The ejected particles.
        ejections: Vec<Ejection>,
    },
}

/// β(t) of a [`ImpactOutcome::Rebound`]: 1 at contact and at lift-off, `beta_max` half-way.
fn rebound_beta(t: f64, beta_max: f64, contact_time_s: f64) -> f64 {
    1.0 + (beta_max - 1.0) * (std::f64::consts::PI * t / contact_time_s).sin().max(0.0)
}

/// The true impact metrics of a [`BallisticDrop`] (`truth.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TruthMetrics {
    /// Diameter before impact (m).
    pub d0_m: f64,
    /// Volume before impact (m³).
    pub drop_volume_m3: f64,
    /// Largest spreading factor D/D₀ while in contact.
    pub beta_max: f64,
    /// When it is reached, after first contact (s).
    pub beta_max_time_s: f64,
    /// First contact to lift-off (s); `null` when the drop never leaves the plate.
    pub contact_time_s: Option<f64>,
    /// Take-off speed over impact speed; `null` when the drop never leaves the plate.
    pub restitution: Option<f64>,
    /// Impact speed (m/s).
    pub impact_speed_m_s: f64,
    /// Largest rise of the centre of mass above its height at contact (m).
    pub max_rise_m: f64,
    /// Ejected particles.
    pub ejected_count: usize,
    /// Their diameters (µm).
    pub ejected_diameters_um: Vec<f64>,
}

/// A particle ejected at impact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ejection {
    /// Launch speed (m/s).
    pub speed_m_s: f64,
    /// Side view: elevation above the horizontal (degrees), 0–180, where above 90 goes left.
    /// Bottom view: azimuth in the picture (degrees, counter-clockwise from +x).
    pub angle_deg: f64,
    /// Particle radius (px).
    pub radius_px: f64,
}

/// A drop falling under gravity at a known speed, hitting the plate, and then doing what
/// `outcome` says: the generator of test videos with known truth.
///
/// Time 0 is the moment of impact; frame `frames_before_impact` is at `impact_phase / fps`
/// after it, so the impact falls between frames as in real footage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BallisticDrop {
    /// Drop radius (px).
    pub drop_radius_px: f64,
    /// Impact speed U (m/s).
    pub impact_speed_m_s: f64,
    /// Gravity (m/s²).
    pub gravity_m_s2: f64,
    /// Frames before the impact.
    pub frames_before_impact: usize,
    /// Frames from the impact on.
    pub frames_after_impact: usize,
    /// Fraction of a frame between the impact and the next frame (0 to 1).
    pub impact_phase: f64,
    /// Where the drop lands: x (px); bottom views also use `impact_y_px`. Default: frame centre.
    pub impact_x_px: Option<f64>,
    /// Bottom view: y of the drop's centre (px). Default: frame centre.
    pub impact_y_px: Option<f64>,
    /// What happens at the plate.
    pub outcome: ImpactOutcome,
}

impl Default for BallisticDrop {
    fn default() -> Self {
        BallisticDrop {
            drop_radius_px: 20.0,
            impact_speed_m_s: 1.0,
            gravity_m_s2: crate::physics::STANDARD_GRAVITY_M_S2,
            frames_before_impact: 30,
            frames_after_impact: 60,
            impact_phase: 0.37,
            impact_x_px: None,
            impact_y_px: None,
            outcome: ImpactOutcome::Bounce { restitution: 0.3 },
        }
    }
}

impl BallisticDrop {
    /// Time of frame `i` relative to the impact (s).
    pub fn frame_time_s(&self, camera: &SynthCamera, i: usize) -> f64 {
        (i as f64 - self.frames_before_impact as f64 + self.impact_phase) / camera.fps
    }

    /// The maximum rise of the centre of mass after impact (m): (e U)² / (2 g) for a bounce,
    /// and a rebound, 0 otherwise (the drop only sinks as it spreads).
    pub fn max_rise_m(&self) -> f64 {
        match self.outcome {
            ImpactOutcome::Bounce { restitution } | ImpactOutcome::Rebound { restitution, .. } => {
                (restitution * self.impact_speed_m_s).powi(2) / (2.0 * self.gravity_m_s2)
            }
            _ => 0.0,
        }
    }

    /// Number of ejected particles.
    pub fn ejected_count(&self) -> usize {
        match &self.outcome {
            ImpactOutcome::Splash { ejections, .. } => ejections.len(),
            _ => 0,
        }
    }

    /// The objects of every frame, and the time of frame 0 (s, impact at 0).
    pub fn frames(&self, camera: &SynthCamera) -> (Vec<SynthFrame>, f64) {
        let n = self.frames_before_impact + self.frames_after_impact;
        let frames = (0..n).map(|i| self.frame_at(camera, self.frame_time_s(camera, i))).collect();
        (frames, self.frame_time_s(camera, 0))
    }

    /// The whole video.
    pub fn video(&self, camera: &SynthCamera) -> SynthVideo {
        let (frames, t0) = self.frames(camera);
        SynthVideo::new(camera.clone(), frames, t0).with_drop_radius(self.drop_radius_px)
    }

    /// Bottom views: the wetted footprint's radius (px) at time `t` in contact, the body's
    /// half-width being `rx`: it grows from a point like √t and stays inside the body; a
    /// rebounding drop's shrinks back to a point at lift-off, like √(sin(π t / t_c)).
    pub fn footprint_radius_px(&self, t: f64, rx: f64) -> f64 {
        match &self.outcome {
            ImpactOutcome::Stick { spreading_time_s: tau, .. }
            | ImpactOutcome::Splash { spreading_time_s: tau, .. } => {
                (0.9 * rx * (t / tau).sqrt().min(1.0)).max(1.0)
            }
            ImpactOutcome::Rebound { contact_time_s: tc, .. } => {
                0.9 * rx * (std::f64::consts::PI * t / tc).sin().max(0.0).sqrt()
            }
            ImpactOutcome::Bounce { .. } => 0.0,
        }
    }

    /// The true values of the impact metrics of this drop seen by `camera` (what
    /// `splashlab synth` writes to `truth.json`).
    pub fn truth_metrics(&self, camera: &SynthCamera) -> TruthMetrics {
        let s = camera.m_per_px();
        let d0_m = 2.0 * self.drop_radius_px * s;
        let n = self.frames_before_impact + self.frames_after_impact;
        let last_t = self.frame_time_s(camera, n.saturating_sub(1));
        let (beta_max, beta_max_time_s, contact_time_s, restitution) = match &self.outcome {
            ImpactOutcome::Bounce { restitution } => (1.0, 0.0, Some(0.0), Some(*restitution)),
            ImpactOutcome::Rebound { restitution, beta_max, contact_time_s } => {
                (*beta_max, 0.5 * contact_time_s, Some(*contact_time_s), Some(*restitution))
            }
            ImpactOutcome::Stick { final_height_fraction: f, spreading_time_s: tau }
            | ImpactOutcome::Splash { final_height_fraction: f, spreading_time_s: tau, .. } => {
                // Still spreading at the film's end: the largest β is the last frame's.
                let ry = 1.0 - (1.0 - f) * (1.0 - (-last_t.max(0.0) / tau).exp());
                (1.0 / ry, last_t.max(0.0), None, None)
            }
        };
        TruthMetrics {
            d0_m,
            drop_volume_m3: std::f64::consts::PI / 6.0 * d0_m.powi(3),
            beta_max,
            beta_max_time_s,
            contact_time_s,
            restitution,
            impact_speed_m_s: self.impact_speed_m_s,
            max_rise_m: self.max_rise_m(),
            ejected_count: self.ejected_count(),
            ejected_diameters_um: match &self.outcome {
                ImpactOutcome::Splash { ejections, .. } => {
                    ejections.iter().map(|e| 2.0 * e.radius_px * s * 1e6).collect()
                }
                _ => Vec::new(),
            },
        }
    }

    /// The objects at time `t` (s, impact at 0).
    pub fn frame_at(&self, camera: &SynthCamera, t: f64) -> SynthFrame {
        let s = camera.m_per_px();
        let g = self.gravity_m_s2;
        let r = self.drop_radius_px;
        let r_m = r * s;
        let u = self.impact_speed_m_s;
        let cx = self.impact_x_px.unwrap_or(camera.width as f64 / 2.0 - 0.5);
        let cy = self.impact_y_px.unwrap_or(camera.height as f64 / 2.0 - 0.5);
        // Half-width and half-height of the body after impact.
        let spread = |t: f64, frac: f64, tau: f64| {
            let ry = r * (1.0 - (1.0 - frac) * (1.0 - (-t / tau).exp()));
            (r * r / ry, ry)
        };
        let mut frame = SynthFrame::default();
        match camera.view {
            View::Side => {
                let plate = camera.plate_y_px;
                // Height of the centre of mass above the plate (m).
                let (z_m, rx, ry) = if t <= 0.0 {
                    (r_m - u * t - 0.5 * g * t * t, r, r)
                } else {
                    match &self.outcome {
                        ImpactOutcome::Bounce { restitution } => {
                            let v = restitution * u;
                            ((r_m + v * t - 0.5 * g * t * t).max(r_m), r, r)
                        }
                        ImpactOutcome::Rebound { restitution, beta_max, contact_time_s: tc } => {
                            if t < *tc {
                                let b = rebound_beta(t, *beta_max, *tc);
                                let ry = r / (b * b);
                                (ry * s, r * b, ry)
                            } else {
                                let (v, tf) = (restitution * u, t - tc);
                                ((r_m + v * tf - 0.5 * g * tf * tf).max(r_m), r, r)
                            }
                        }
                        ImpactOutcome::Stick { final_height_fraction: f, spreading_time_s: tau }
                        | ImpactOutcome::Splash { final_height_fraction: f, spreading_time_s: tau, .. } => {
                            let (rx, ry) = spread(t, *f, *tau);
                            (ry * s, rx, ry)
                        }
                    }
                };
                frame.drop = Some(Ellipse { x_px: cx, y_px: plate - z_m / s, rx_px: rx, ry_px: ry });
                if let (ImpactOutcome::Splash { ejections, .. }, true) = (&self.outcome, t > 0.0) {
                    for (id, e) in ejections.iter().enumerate() {
                        let a = e.angle_deg.to_radians();
                        let (vx, vz) = (e.speed_m_s * a.cos(), e.speed_m_s * a.sin());
                        // Launched from the drop's side, just touching it, a third of R up.
                        let side = if vx >= 0.0 { 1.0 } else { -1.0 };
                        let x0 = cx + side * (r + e.radius_px);
                        let z0 = 0.3 * r_m + e.radius_px * s;
                        let x = x0 + vx * t / s;
                        let z = (z0 + vz * t - 0.5 * g * t * t).max(e.radius_px * s);
                        frame.particles.push(SynthParticle {
                            id: id + 1,
                            x_px: x,
                            y_px: plate - z / s,
                            radius_px: e.radius_px,
                        });
                    }
                }
            }
            View::Bottom => {
                // The drop's shadow enters the picture when it comes within four radii of the
                // glass (the depth the backlight and lens resolve), so early frames are empty.
                let gap_m = -u * t - 0.5 * g * t * t;
                if t <= 0.0 && gap_m > 4.0 * r_m {
                    return frame;
                }
                let (rx, contact) = if t <= 0.0 {
                    (r, false)
                } else {
                    match &self.outcome {
                        ImpactOutcome::Bounce { .. } => (r, false),
                        ImpactOutcome::Rebound { beta_max, contact_time_s: tc, .. } => {
                            if t < *tc {
                                (r * rebound_beta(t, *beta_max, *tc), true)
                            } else {
                                (r, false)
                            }
                        }
                        ImpactOutcome::Stick { final_height_fraction: f, spreading_time_s: tau }
                        | ImpactOutcome::Splash { final_height_fraction: f, spreading_time_s: tau, .. } => {
                            (spread(t, *f, *tau).0, true)
                        }
                    }
                };
                frame.drop = Some(Ellipse::circle(cx, cy, rx));
                if contact {
                    frame.footprint = Some(Ellipse::circle(cx, cy, self.footprint_radius_px(t, rx)));
                }
                if let (ImpactOutcome::Splash { ejections, .. }, true) = (&self.outcome, t > 0.0) {
                    for (id, e) in ejections.iter().enumerate() {
                        let a = e.angle_deg.to_radians();
                        let d = r + e.radius_px + e.speed_m_s * t / s;
                        // y down in the picture: counter-clockwise azimuth means −sin.
                        frame.particles.push(SynthParticle {
                            id: id + 1,
                            x_px: cx + d * a.cos(),
                            y_px: cy - d * a.sin(),
                            radius_px: e.radius_px,
                        });
                    }
                }
            }
        }
        frame
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> SynthCamera {
        SynthCamera { full_well_electrons: 1e12, read_noise: 0.0, ..SynthCamera::new(View::Side, 64, 64) }
    }

    #[test]
    fn coverage_of_a_disc_sums_to_its_area() {
        let e = Ellipse { x_px: 20.3, y_px: 17.8, rx_px: 9.0, ry_px: 6.5 };
        let mut area = 0.0;
        let (mut sx, mut sy) = (0.0, 0.0);
        cover_ellipse(&e, 64, 64, None, |i, c| {
            area += c;
            sx += c * (i % 64) as f64;
            sy += c * (i / 64) as f64;
        });
        let exact = std::f64::consts::PI * 9.0 * 6.5;
        assert!((area - exact).abs() / exact < 2e-3, "area {area} vs {exact}");
        assert!((sx / area - 20.3).abs() < 0.01 && (sy / area - 17.8).abs() < 0.01);
    }

    #[test]
    fn same_seed_same_frame_and_noise_has_the_set_size() {
        let cam =
            SynthCamera { full_well_electrons: 10_000.0, dust: None, ..SynthCamera::new(View::Side, 64, 64) };
        let v = SynthVideo::new(cam.clone(), vec![SynthFrame::default(); 2], 0.0);
        assert_eq!(v.render(1), v.render(1));
        assert_ne!(v.render(0), v.render(1));
        // Shot noise: variance of the difference of two frames = 2 × electrons (in grey²).
        let (a, b) = (v.render(0), v.render(1));
        let max = 4095.0;
        let (mut s, mut s2, mut n) = (0.0, 0.0, 0.0);
        for (p, q) in a.as_raw().iter().zip(b.as_raw()).take(64 * 40) {
            let d = *p as f64 - *q as f64;
            s += d;
            s2 += d * d;
            n += 1.0;
        }
        let var = s2 / n - (s / n).powi(2);
        let mean_level = a.as_raw().iter().take(64 * 40).map(|&p| p as f64).sum::<f64>() / n / max;
        let expected = 2.0 * (mean_level / cam.full_well_electrons + cam.read_noise.powi(2)) * max * max;
        assert!((var / expected - 1.0).abs() < 0.15, "variance {var}, expected {expected}");
    }

    #[test]
    fn side_view_shows_plate_band_drop_and_reflection() {
        let cam = camera();
        let drop = Ellipse::circle(32.0, 40.0, 8.0);
        let v =
            SynthVideo::new(cam.clone(), vec![SynthFrame { drop: Some(drop), ..Default::default() }], 0.0);
        let f = v.render(0);
        let plate_row = cam.plate_y_px.ceil() as u32; // first row below the plate
        let bg = f.get_pixel(5, 20)[0] as f64;
        let band = f.get_pixel(5, plate_row + 3)[0] as f64;
        let dropc = f.get_pixel(36, 44)[0] as f64; // inside the drop, away from the highlight
        let refl = f.get_pixel(32, (2.0 * cam.plate_y_px - 40.0) as u32)[0] as f64;
        assert!(band < 0.6 * bg, "band {band} vs background {bg}");
        assert!(dropc < 0.2 * bg);
        assert!(refl < 0.8 * band && refl > 0.2 * band, "reflection {refl} vs band {band}");
    }

    #[test]
    fn ballistic_drop_falls_at_the_given_speed() {
        let cam = camera();
        let b = BallisticDrop::default();
        let s = cam.m_per_px();
        let a = b.frame_at(&cam, -1e-3).drop.unwrap();
        let c = b.frame_at(&cam, -1e-3 + 1e-6).drop.unwrap();
        let speed = (c.y_px - a.y_px) * s / 1e-6;
        let expected = b.impact_speed_m_s - b.gravity_m_s2 * 1e-3;
        assert!((speed - expected).abs() < 1e-3, "{speed} vs {expected}");
        let at_impact = b.frame_at(&cam, 0.0).drop.unwrap();
        assert!((at_impact.y_px + at_impact.ry_px - cam.plate_y_px).abs() < 1e-9);
    }
}
