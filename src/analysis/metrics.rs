//! The impact metrics laboratories report, each with its uncertainty and the method that gives
//! it: the pre-impact diameter D₀ and volume, the spreading factor β(t) = D(t)/D₀ and its
//! maximum, the contact time, the restitution coefficient, and the ejected objects' sizes and
//! speeds. `docs/metrics.md` lists every one with its definition, unit and column.
//!
//! Per frame the drop's outline is measured with sub-pixel edges ([`super::segment::Silhouette`]):
//! its horizontal extent D(t), its volume as a body of revolution about the vertical (side
//! views: Σ over rows of π (w/2)² px³), and its wetted width at the plate line (side views: the
//! width of its lowest row while it touches the plate; bottom views: the footprint's
//! area-equivalent disc).

use super::{Analysis, FrameRecord, View};
use serde::Serialize;
use std::collections::BTreeMap;

/// Uncertainty of a sub-pixel edge position, as a share of a pixel: a diameter (two edges) is
/// given half a pixel.
pub const DIAMETER_ERR_PX: f64 = 0.5;
/// Fewest frames of rising flight for the take-off fit (a fit of two free parameters that
/// leaves two degrees of freedom for its error).
pub const MIN_RISE_FRAMES: usize = 4;

/// An end frame of the rise this far (px) off the fit of the others, and ...
pub const END_OUTLIER_PX: f64 = 1.0;
/// ... this many times that fit's residual, is left out.
pub const END_OUTLIER_RMS: f64 = 5.0;

/// The rise is fitted with its acceleration free when that acceleration's standard error is
/// below this fraction of g, else with g.
pub const FREE_ACCELERATION_ERR: f64 = 0.05;

/// A least-squares flight y = c₀ + c₁ t + ½ c₂ t² (px, s), the acceleration c₂ fixed or fitted.
struct Flight {
    c: [f64; 3],
    /// Covariance of (c₀, c₁, c₂); the acceleration's row is zero when it is fixed.
    cov: nalgebra::Matrix3<f64>,
    rms_px: f64,
    free: bool,
}

impl Flight {
    /// Fit (t, y) with the acceleration `fixed_acceleration` (px/s²), or fitted when `None`.
    fn fit(t: &[f64], y: &[f64], fixed_acceleration: Option<f64>) -> Option<Flight> {
        if let Some(g) = fixed_acceleration {
            let f = super::impact::fit_free_fall(t, y, g)?;
            let mut cov = nalgebra::Matrix3::zeros();
            cov[(1, 1)] = f.v_err_px_s * f.v_err_px_s;
            return Some(Flight { c: [f.a_px, f.v_px_s, g], cov, rms_px: f.rms_px, free: false });
        }
        let p = super::impact::fit_parabola(t, y)?;
        let c = p.coefficients;
        Some(Flight {
            c: [c[0], c[1], c[2]],
            cov: p.covariance,
            rms_px: (p.rss / t.len() as f64).sqrt(),
            free: true,
        })
    }

    fn y_px(&self, t: f64) -> f64 {
        self.c[0] + self.c[1] * t + 0.5 * self.c[2] * t * t
    }

    fn v_px_s(&self, t: f64) -> f64 {
        self.c[1] + self.c[2] * t
    }

    fn v_err_px_s(&self, t: f64) -> f64 {
        (self.cov[(1, 1)] + t * t * self.cov[(2, 2)] + 2.0 * t * self.cov[(1, 2)]).max(0.0).sqrt()
    }
}

/// Lower quartile, median and upper quartile of a sample (linear interpolation between order
/// statistics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quartiles {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
}

impl Quartiles {
    /// The quartiles of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Quartiles> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let at = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            if i + 1 < v.len() {
                v[i] + f * (v[i + 1] - v[i])
            } else {
                v[i]
            }
        };
        Some(Quartiles { q1: at(0.25), median: at(0.5), q3: at(0.75) })
    }
}

/// The per-recording metrics (flattened into `summary.json`). A metric that the view cannot
/// give, or that the film does not show, is `null`, and for the contact time and the
/// restitution a `*_missing` field says why.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct ImpactMetrics {
    /// Pre-impact diameter (m): side views the volume-equivalent diameter (6V/π)^⅓ of the
    /// outline turned about the vertical, bottom views the outline's horizontal extent, averaged
    /// over the free-fall frames.
    pub d0_m: Option<f64>,
    pub d0_err_m: Option<f64>,
    /// Frames D₀ is averaged over.
    pub d0_frames: Option<usize>,
    /// Side views: the drop's volume before impact (m³), the mean over the same frames.
    pub drop_volume_m3: Option<f64>,
    pub drop_volume_err_m3: Option<f64>,
    /// Largest spreading factor D(t)/D₀ while the drop touches the plate, and when.
    pub beta_max: Option<f64>,
    pub beta_max_err: Option<f64>,
    pub beta_max_time_s: Option<f64>,
    pub beta_max_frame: Option<usize>,
    /// Largest wetted (contact) diameter (m).
    pub contact_diameter_max_m: Option<f64>,
    pub contact_diameter_max_err_m: Option<f64>,
    /// First frame after the impact in which the drop is seen off the plate.
    pub liftoff_frame: Option<usize>,
    /// Contact time (s): from the first frame in contact to the first frame off the plate.
    pub contact_time_s: Option<f64>,
    pub contact_time_err_s: Option<f64>,
    /// Why there is no contact time.
    pub contact_time_missing: Option<String>,
    /// Side views: the time between the fitted fall reaching the plate and the fitted rise
    /// leaving it (s).
    pub contact_time_ballistic_s: Option<f64>,
    pub contact_time_ballistic_err_s: Option<f64>,
    /// Side views: the upward speed at lift-off from a free-flight fit (gravity fixed) of the
    /// rise of the outline's volume centre (m/s).
    pub takeoff_speed_m_s: Option<f64>,
    pub takeoff_speed_err_m_s: Option<f64>,
    /// Frames in the rise fit (lift-off to apex, the next contact or the film's end).
    pub rise_fit_frames: Option<usize>,
    pub rise_fit_rms_px: Option<f64>,
    /// The rise's acceleration in its fit (m/s², down): fitted when the rise pins it to 5 % of
    /// g, else g.
    pub rise_acceleration_m_s2: Option<f64>,
    /// End frames left out of the rise fit: off the flight the others follow by more than
    /// 1 px and 5 times the fit's residual.
    pub rise_fit_left_out_frames: Vec<usize>,
    /// Restitution coefficient: take-off speed over impact speed.
    pub restitution: Option<f64>,
    pub restitution_err: Option<f64>,
    /// Why there is no restitution.
    pub restitution_missing: Option<String>,
    /// The ejected objects' area-equivalent diameters (µm) and speeds (m/s), and their total
    /// area (m², each object's mean area over its track).
    pub ejected_diameter_um: Option<Quartiles>,
    pub ejected_speed_m_s: Option<Quartiles>,
    pub ejected_total_area_m2: Option<f64>,
    /// Each number's uncertainty method, by field name.
    pub uncertainty_methods: BTreeMap<&'static str, &'static str>,
    /// D₀ in pixels (for β per frame).
    #[serde(skip)]
    pub d0_px: Option<f64>,
}

/// Methods, as `summary.json` names them.
const M_D0_SIDE: &str = "standard deviation over the free-fall frames ⊕ half a pixel (sub-pixel edges)";
const M_D0_BOTTOM: &str = M_D0_SIDE;
const M_VOLUME: &str = "3 × the relative error of D₀ (V ∝ D₀³)";
const M_BETA: &str = "half a pixel on D(t) ⊕ the error of D₀, relative";
const M_CONTACT_D: &str =
    "half a pixel (side: one row's sub-pixel edges; bottom: the footprint's pixel count)";
const M_CONTACT_T: &str = "one frame: contact starts and ends between frames";
const M_CONTACT_BALLISTIC: &str = "the two fits' residuals over their speeds, in quadrature";
const M_TAKEOFF: &str =
    "standard error of the fitted velocity (least squares, gravity fixed: the rise does not pin its acceleration to 5 % of g)";
const M_TAKEOFF_FREE: &str =
    "standard error of the fitted velocity at lift-off (least squares, the acceleration fitted: the rise pins it to 5 % of g)";
const M_RESTITUTION: &str = "relative errors of the take-off and impact speeds in quadrature";
const M_EJECTA_D: &str =
    "the spread of the objects (quartiles); each diameter ± 1 px (threshold at half contrast)";
const M_EJECTA_V: &str =
    "the spread of the objects (quartiles); each speed from a straight-line fit of its track";
const M_EJECTA_A: &str = "± 1 px on each object's diameter";

impl Analysis {
    /// The drop's horizontal extent in frame record `r` (px), when seen.
    pub fn extent_px(&self, r: &FrameRecord) -> Option<f64> {
        r.drop.as_ref().map(|d| d.extent_px)
    }

    /// The spreading factor β = D(t)/D₀ in frame record `r`.
    pub fn beta(&self, r: &FrameRecord) -> Option<f64> {
        Some(self.extent_px(r)? / self.metrics.d0_px?)
    }

    /// The wetted diameter in frame record `r` (px): side views the width at the plate line,
    /// bottom views the footprint's area-equivalent disc; 0 when not in contact.
    pub fn contact_diameter_px(&self, r: &FrameRecord) -> Option<f64> {
        let d = r.drop.as_ref()?;
        Some(match self.settings.view {
            View::Side if self.in_contact(r) == Some(true) => d.contact_width_px,
            View::Side => 0.0,
            View::Bottom => match r.footprint_px {
                Some(n) if n >= self.settings.min_footprint_px => {
                    2.0 * (n as f64 / std::f64::consts::PI).sqrt()
                }
                _ => 0.0,
            },
        })
    }

    /// Whether the drop touches the plate in frame record `r`. Side views: its outline fills the
    /// last row above the plate (stricter than [`super::track::DropObservation::touches_plate`],
    /// which also counts a drop one row above it, so that a fast drop is never missed: a slow
    /// one lifting off stays that close for frames); bottom views: it shows a footprint.
    pub fn in_contact(&self, r: &FrameRecord) -> Option<bool> {
        let d = r.drop.as_ref()?;
        Some(match self.settings.view {
            View::Side => d.touches_plate && d.bbox[3] + 1 >= self.segmenter.rows(),
            View::Bottom => r.footprint_px.is_some_and(|n| n >= self.settings.min_footprint_px),
        })
    }

    /// Side views: the height of the drop's top above the plate (m).
    pub fn top_height_m(&self, r: &FrameRecord) -> Option<f64> {
        let (plate, _) = self.plate?;
        let d = r.drop.as_ref()?;
        Some((plate - (d.bbox[1] as f64 - 0.5)) * self.m_per_px())
    }

    /// Side views: the gap between the drop's lowest point and the plate (m), 0 in contact.
    pub fn bottom_height_m(&self, r: &FrameRecord) -> Option<f64> {
        let (plate, _) = self.plate?;
        let d = r.drop.as_ref()?;
        Some(((plate - (d.bbox[3] as f64 + 0.5)) * self.m_per_px()).max(0.0))
    }

    /// Side views: the drop's volume as a body of revolution (m³), when whole.
    pub fn volume_m3(&self, r: &FrameRecord) -> Option<f64> {
        self.plate?;
        let d = r.drop.as_ref().filter(|d| d.trusted)?;
        Some(d.volume_px3 * self.m_per_px().powi(3))
    }
}

/// Measure the metrics of an analysis whose impact and bounce are known.
pub fn measure(a: &Analysis) -> ImpactMetrics {
    let mut m = ImpactMetrics::default();
    let s = a.m_per_px();
    let side = a.settings.view == View::Side;
    let Some(k) = a.impact_frame else {
        m.contact_time_missing = Some("no impact found".into());
        m.restitution_missing = Some("no impact found".into());
        ejecta(a, &mut m);
        return m;
    };
    // D₀ and the volume: the whole drop in free fall before contact.
    let pre: Vec<&FrameRecord> = a.frames[..k]
        .iter()
        .filter(|r| {
            !r.repeated && r.drop.as_ref().is_some_and(|d| d.trusted) && a.in_contact(r) == Some(false)
        })
        .collect();
    let diameters: Vec<f64> = pre
        .iter()
        .map(|r| {
            let d = r.drop.as_ref().unwrap();
            if side {
                (6.0 * d.volume_px3 / std::f64::consts::PI).cbrt()
            } else {
                d.extent_px
            }
        })
        .collect();
    if !diameters.is_empty() {
        let n = diameters.len() as f64;
        let mean = diameters.iter().sum::<f64>() / n;
        let sd = if diameters.len() > 1 {
            (diameters.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let err = sd.hypot(DIAMETER_ERR_PX);
        m.d0_px = Some(mean);
        m.d0_m = Some(mean * s);
        m.d0_err_m = Some(err * s);
        m.d0_frames = Some(diameters.len());
        m.uncertainty_methods.insert("d0_m", if side { M_D0_SIDE } else { M_D0_BOTTOM });
        if side {
            let v = std::f64::consts::PI * mean.powi(3) / 6.0 * s.powi(3);
            m.drop_volume_m3 = Some(v);
            m.drop_volume_err_m3 = Some(3.0 * err / mean * v);
            m.uncertainty_methods.insert("drop_volume_m3", M_VOLUME);
        }
    }

    // Contact: from the first frame in contact (the impact frame, or the next one when the drop
    // there is one row short of the plate) to lift-off, the first frame after it that shows the
    // drop off the plate.
    let first =
        a.frames[k..].iter().take(3).find(|r| !r.repeated && a.in_contact(r) == Some(true)).map(|r| r.frame);
    let mut liftoff = None;
    let mut missing = None;
    if first.is_none() {
        missing = Some(format!(
            "the drop's outline does not fill the row above the plate in the frames after impact (frame {k})"
        ));
    }
    let kc = first.unwrap_or(k);
    for r in a.frames[kc + 1..].iter().filter(|_| first.is_some()) {
        if r.repeated {
            continue;
        }
        match a.in_contact(r) {
            Some(false) => {
                liftoff = Some(r.frame);
                break;
            }
            Some(true) => {}
            None => {
                missing =
                    Some(format!("the drop is lost from view at frame {} before it lifts off", r.frame));
                break;
            }
        }
    }
    let last = a.frames.len() - 1;
    match liftoff {
        Some(l) => {
            m.liftoff_frame = Some(l);
            m.contact_time_s = Some(a.frames[l].time_s - a.frames[kc].time_s);
            m.contact_time_err_s = Some(1.0 / a.fps);
            m.uncertainty_methods.insert("contact_time_s", M_CONTACT_T);
        }
        None => {
            m.contact_time_missing = Some(missing.unwrap_or_else(|| {
                format!(
                    "the drop never lifts off: it still touches the plate when the film ends (frame {last}, {:.2} ms \
                     after contact)",
                    (a.frames[last].time_s - a.frames[k].time_s) * 1e3
                )
            }));
        }
    }

    // β(t) while in contact: from the impact to the lift-off (or the film's end).
    if let Some(d0) = m.d0_px {
        let end = liftoff.unwrap_or(a.frames.len());
        let best = a.frames[k..end]
            .iter()
            .filter(|r| !r.repeated && r.drop.as_ref().is_some_and(|d| d.trusted))
            .max_by(|x, y| x.drop.as_ref().unwrap().extent_px.total_cmp(&y.drop.as_ref().unwrap().extent_px));
        if let Some(r) = best {
            let dmax = r.drop.as_ref().unwrap().extent_px;
            let beta = dmax / d0;
            let rel = (DIAMETER_ERR_PX / dmax).hypot(m.d0_err_m.unwrap() / s / d0);
            m.beta_max = Some(beta);
            m.beta_max_err = Some(beta * rel);
            m.beta_max_time_s = Some(r.time_s - a.impact_time_s.unwrap_or(a.frames[k].time_s));
            m.beta_max_frame = Some(r.frame);
            m.uncertainty_methods.insert("beta_max", M_BETA);
        }
        let cmax = a.frames[k..end].iter().filter_map(|r| a.contact_diameter_px(r)).fold(0.0, f64::max);
        if cmax > 0.0 {
            m.contact_diameter_max_m = Some(cmax * s);
            m.contact_diameter_max_err_m = Some(DIAMETER_ERR_PX * s);
            m.uncertainty_methods.insert("contact_diameter_max_m", M_CONTACT_D);
        }
    }

    // Restitution: the rising free flight against the fall.
    if !side {
        m.restitution_missing = Some("a bottom view shows no height: restitution needs a side view".into());
    } else if let Some(l) = liftoff {
        rise(a, l, &mut m);
    } else {
        m.restitution_missing = m.contact_time_missing.clone();
    }
    ejecta(a, &mut m);
    m
}

/// The take-off speed from a free-flight fit of the centre of mass from lift-off frame `l` to
/// the apex (or the next contact, or the film's end), and the restitution and ballistic contact
/// time from it.
fn rise(a: &Analysis, l: usize, m: &mut ImpactMetrics) {
    let s = a.m_per_px();
    let (plate, _) = a.plate.expect("side views have a plate");
    let mut flight: Vec<&FrameRecord> = Vec::new();
    for r in &a.frames[l..] {
        if r.repeated {
            continue;
        }
        match r.drop.as_ref() {
            // Still within a row of the plate just after lift-off: not yet free.
            Some(d) if flight.is_empty() && d.touches_plate => continue,
            Some(d) if d.trusted && !d.touches_plate => {
                // A held picture (the same drop as the frame before) is no new moment.
                if flight.last().is_some_and(|p| p.drop == r.drop) {
                    continue;
                }
                flight.push(r)
            }
            _ => break,
        }
    }
    // Up to the apex: the highest centre of mass, that of the outline as a body of revolution
    // (an oscillating drop's area centroid wobbles about it).
    let apex = flight
        .iter()
        .enumerate()
        .min_by(|x, y| {
            x.1.drop
                .as_ref()
                .unwrap()
                .volume_centre_y_px
                .total_cmp(&y.1.drop.as_ref().unwrap().volume_centre_y_px)
        })
        .map(|(i, _)| i);
    let Some(apex) = apex else {
        m.restitution_missing = Some(format!("no whole drop is seen in flight after lift-off (frame {l})"));
        return;
    };
    let rising = &flight[..=apex];
    if rising.len() < MIN_RISE_FRAMES {
        m.restitution_missing = Some(format!(
            "the rising flight spans {} frame{} (frames {} to {}): the take-off fit needs at least {MIN_RISE_FRAMES}",
            rising.len(),
            if rising.len() == 1 { "" } else { "s" },
            rising[0].frame,
            rising[rising.len() - 1].frame
        ));
        return;
    }
    let tl = a.frames[l].time_s;
    let mut rising: Vec<&FrameRecord> = rising.to_vec();
    let g_px = a.settings.gravity_m_s2 / s;
    let fit_of = |rs: &[&FrameRecord], fixed: Option<f64>| {
        let t: Vec<f64> = rs.iter().map(|r| r.time_s - tl).collect();
        let y: Vec<f64> = rs.iter().map(|r| r.drop.as_ref().unwrap().volume_centre_y_px).collect();
        Flight::fit(&t, &y, fixed)
    };
    // An end frame far off the flight the others follow is no moment of it (an animation's last
    // frame shown off the frame grid, a drop half-merged with the plate): left out, and named.
    for _ in 0..2 {
        if rising.len() <= MIN_RISE_FRAMES {
            break;
        }
        let Some(all) = fit_of(&rising, Some(g_px)) else { break };
        let residual =
            |r: &FrameRecord| (r.drop.as_ref().unwrap().volume_centre_y_px - all.y_px(r.time_s - tl)).abs();
        let (first, last) = (residual(rising[0]), residual(rising[rising.len() - 1]));
        let end = if first > last { 0 } else { rising.len() - 1 };
        let mut rest = rising.clone();
        let out = rest.remove(end);
        let Some(without) = fit_of(&rest, Some(g_px)) else { break };
        let off = (out.drop.as_ref().unwrap().volume_centre_y_px - without.y_px(out.time_s - tl)).abs();
        if off > END_OUTLIER_PX && off > END_OUTLIER_RMS * without.rms_px {
            m.rise_fit_left_out_frames.push(out.frame);
            rising = rest;
        } else {
            break;
        }
    }
    // The acceleration fitted when the rise pins it (drag, and a scale or rate a few per cent
    // off, bend a long arc away from g), else g.
    let free = fit_of(&rising, None).filter(|f| f.cov[(2, 2)].sqrt() < FREE_ACCELERATION_ERR * g_px);
    let Some(fit) = free.or_else(|| fit_of(&rising, Some(g_px))) else {
        m.restitution_missing = Some("the rise fit failed".into());
        return;
    };
    // The lowest point's offset below the centre of mass over the rise.
    let offset = rising
        .iter()
        .map(|r| r.drop.as_ref().unwrap().bbox[3] as f64 + 0.5 - r.drop.as_ref().unwrap().volume_centre_y_px)
        .sum::<f64>()
        / rising.len() as f64;
    // Lift-off: the earlier root of a + v t + ½ g t² + offset = plate (the lowest point leaving
    // the plate on the way up); between the last contact frame and the first flight frame when
    // the parabola does not reach the plate.
    let (qa, qb, qc) = (0.5 * fit.c[2], fit.c[1], fit.c[0] + offset - plate);
    let disc = qb * qb - 4.0 * qa * qc;
    let t_lift = if disc >= 0.0 && qa > 0.0 { (-qb - disc.sqrt()) / (2.0 * qa) } else { -0.5 / a.fps };
    let v_up = -fit.v_px_s(t_lift) * s;
    let v_err = fit.v_err_px_s(t_lift) * s;
    m.takeoff_speed_m_s = Some(v_up);
    m.takeoff_speed_err_m_s = Some(v_err);
    m.rise_fit_frames = Some(rising.len());
    m.rise_fit_rms_px = Some(fit.rms_px);
    m.rise_acceleration_m_s2 = Some(fit.c[2] * s);
    m.uncertainty_methods.insert("takeoff_speed_m_s", if fit.free { M_TAKEOFF_FREE } else { M_TAKEOFF });
    if let (Some((u, u_err)), Some(fall), Some(t_imp)) = (a.impact_speed_m_s, a.fall, a.impact_time_s) {
        if u > 0.0 && v_up > 0.0 {
            let e = v_up / u;
            m.restitution = Some(e);
            m.restitution_err = Some(e * (v_err / v_up).hypot(u_err / u));
            m.uncertainty_methods.insert("restitution", M_RESTITUTION);
        } else {
            m.restitution_missing = Some(format!(
                "the fitted speeds do not make a rebound (impact {u:.4} m/s, take-off {v_up:.4} m/s)"
            ));
        }
        let ballistic = tl + t_lift - t_imp;
        if ballistic > 0.0 {
            let dt_fall = fall.rms_px / (u / s).max(1e-12);
            let dt_rise = fit.rms_px / (v_up / s).max(1e-12);
            m.contact_time_ballistic_s = Some(ballistic);
            m.contact_time_ballistic_err_s = Some(dt_fall.hypot(dt_rise));
            m.uncertainty_methods.insert("contact_time_ballistic_s", M_CONTACT_BALLISTIC);
        }
    }
}

/// The ejected objects: their diameters, speeds and total area.
fn ejecta(a: &Analysis, m: &mut ImpactMetrics) {
    let s = a.m_per_px();
    let ejected: Vec<&super::ejecta::EjectaTrack> = a.tracks.iter().filter(|t| t.ejected).collect();
    if ejected.is_empty() {
        return;
    }
    let mean_area = |t: &super::ejecta::EjectaTrack| {
        t.points.iter().map(|p| p.area_px as f64).sum::<f64>() / t.points.len() as f64
    };
    let d_um: Vec<f64> =
        ejected.iter().map(|t| 2.0 * (mean_area(t) / std::f64::consts::PI).sqrt() * s * 1e6).collect();
    let v: Vec<f64> = ejected.iter().map(|t| t.speed_m_s).collect();
    m.ejected_diameter_um = Quartiles::of(&d_um);
    m.ejected_speed_m_s = Quartiles::of(&v);
    m.ejected_total_area_m2 = Some(ejected.iter().map(|t| mean_area(t)).sum::<f64>() * s * s);
    m.uncertainty_methods.insert("ejected_diameter_um", M_EJECTA_D);
    m.uncertainty_methods.insert("ejected_speed_m_s", M_EJECTA_V);
    m.uncertainty_methods.insert("ejected_total_area_m2", M_EJECTA_A);
}

/// `value ± err` rounded to the error's two significant digits, scaled by `scale` (units).
pub fn with_error(value: f64, err: f64, scale: f64) -> String {
    let (v, e) = (value * scale, err * scale);
    let d = decimals(e);
    format!("{v:.d$} ± {e:.d$}")
}

/// Decimal places that show `err` to two significant digits.
fn decimals(err: f64) -> usize {
    if err > 0.0 && err.is_finite() {
        (1 - err.log10().floor() as i64).clamp(0, 12) as usize
    } else {
        4
    }
}

/// The metrics as lines for a person (the `analyze` command prints them).
pub fn human_lines(s: &super::Summary) -> Vec<String> {
    let m = &s.metrics;
    let mut out = Vec::new();
    let both = |v: Option<f64>, e: Option<f64>, scale: f64| match (v, e) {
        (Some(v), Some(e)) => Some(with_error(v, e, scale)),
        _ => None,
    };
    if let Some(d0) = both(m.d0_m, m.d0_err_m, 1e3) {
        let how = match s.view {
            View::Side => "volume-equivalent",
            View::Bottom => "width from below",
        };
        let vol = both(m.drop_volume_m3, m.drop_volume_err_m3, 1e9)
            .map(|v| format!(", volume {v} mm³"))
            .unwrap_or_default();
        out.push(format!("D₀ {d0} mm ({how}, {} frames){vol}", m.d0_frames.unwrap_or(0)));
    }
    if let Some(b) = both(m.beta_max, m.beta_max_err, 1.0) {
        let when = m.beta_max_time_s.map(|t| format!(" {:.2} ms after contact", t * 1e3)).unwrap_or_default();
        let frame = m.beta_max_frame.map(|f| format!(" (frame {f})")).unwrap_or_default();
        let contact = both(m.contact_diameter_max_m, m.contact_diameter_max_err_m, 1e3)
            .map(|c| format!("; widest wetted diameter {c} mm"))
            .unwrap_or_default();
        out.push(format!("β_max {b},{when}{frame}{contact}"));
    }
    match (both(m.contact_time_s, m.contact_time_err_s, 1e3), &m.contact_time_missing) {
        (Some(t), _) => {
            let ballistic = both(m.contact_time_ballistic_s, m.contact_time_ballistic_err_s, 1e3)
                .map(|b| format!("; between the fitted flights {b} ms"))
                .unwrap_or_default();
            out.push(format!(
                "contact time {t} ms (frames {} to {}){ballistic}",
                s.impact_frame.unwrap_or(0),
                m.liftoff_frame.unwrap_or(0)
            ));
        }
        (None, Some(why)) => out.push(format!("contact time: none ({why})")),
        (None, None) => {}
    }
    match (both(m.restitution, m.restitution_err, 1.0), &m.restitution_missing) {
        (Some(e), _) => out.push(format!(
            "restitution {e} (take-off {} m/s, fitted over {} frames)",
            both(m.takeoff_speed_m_s, m.takeoff_speed_err_m_s, 1.0).unwrap_or_default(),
            m.rise_fit_frames.unwrap_or(0)
        )),
        (None, Some(why)) => out.push(format!("restitution: none ({why})")),
        (None, None) => {}
    }
    if let (Some(d), Some(v), Some(area)) =
        (m.ejected_diameter_um, m.ejected_speed_m_s, m.ejected_total_area_m2)
    {
        out.push(format!(
            "ejected: {} objects, diameter {:.0} µm (quartiles {:.0}–{:.0}), speed {:.2} m/s ({:.2}–{:.2}), total area {:.4} mm²",
            s.ejected_count,
            d.median,
            d.q1,
            d.q3,
            v.median,
            v.q1,
            v.q3,
            area * 1e6
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_interpolate_between_order_statistics() {
        let q = Quartiles::of(&[4.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
        assert_eq!((q.q1, q.median, q.q3), (2.0, 3.0, 4.0));
        let q = Quartiles::of(&[1.0, 2.0]).unwrap();
        assert_eq!((q.q1, q.median, q.q3), (1.25, 1.5, 1.75));
        assert!(Quartiles::of(&[]).is_none());
    }

    #[test]
    fn values_are_rounded_to_their_error() {
        assert_eq!(with_error(0.301234, 0.00312, 1.0), "0.3012 ± 0.0031");
        assert_eq!(with_error(1.52e-3, 0.021e-3, 1e3), "1.520 ± 0.021");
        assert_eq!(with_error(412.7, 7.5, 1.0), "412.7 ± 7.5");
        assert_eq!(with_error(1234.0, 56.0, 1.0), "1234 ± 56");
    }
}
