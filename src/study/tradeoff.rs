//! What accuracy costs in time: a ladder of settings, each run and timed, its error measured
//! against a reference (a fine run, or the synthetic camera's truth), and the Pareto front of
//! error against wall time.
//!
//! The analysis ladder varies the analysis stage's choices on synthetic-camera videos whose truth
//! is known: the centre-of-mass method (area or darkness weighted), the number of background
//! frames, and how the impact speed is taken (the sub-pixel free-fall fit over the frames before
//! impact, or the two-frame difference of centroids many scripts use). Every combination runs on
//! the same few videos (different noise seeds), so the errors are means over seeds.

use crate::analysis::{analyze, Analysis, AnalysisSettings, CentroidMode, View};
use crate::error::Result;
use crate::sim::preset::Preset;
use crate::sim::scene::{EffectsChoice, ResolvedScene, SceneFile};
use crate::svg::{self, Axis, Marker, Plot, Point, Scale, Series};
use crate::video::synth::{BallisticDrop, ImpactOutcome, SynthCamera, TruthRow};
use std::fmt::Write as _;
use std::time::Instant;

/// One rung of a ladder with what it cost and how far it is from the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Rung {
    /// A short name (`area/bg5/fit`).
    pub setting: String,
    /// Which part of the ladder it belongs to (one plot series per group).
    pub group: String,
    /// The settings as `name=value` pairs, for the table.
    pub values: Vec<(String, String)>,
    /// Wall time per run (s), mean over the runs of the rung.
    pub wall_time_s: f64,
    /// Errors against the reference, by column name (units in the names).
    pub errors: Vec<(String, f64)>,
    /// Whether no other rung is both faster and at least as accurate in the plotted error.
    pub pareto: bool,
}

/// A whole ladder: its rungs and which error the plot and the front use.
#[derive(Debug, Clone, PartialEq)]
pub struct Ladder {
    /// What was varied, and on what (one line for the table's header comment).
    pub title: String,
    /// The reference the errors are measured against.
    pub reference: String,
    /// The error column the Pareto front is taken on.
    pub front_error: String,
    pub rungs: Vec<Rung>,
}

impl Ladder {
    /// Mark the Pareto front on `front_error`: a rung is on it when no other rung has a smaller
    /// or equal wall time and a strictly smaller error, or a strictly smaller time and equal error.
    pub fn mark_front(&mut self) {
        let key = |r: &Rung| (r.wall_time_s, self.error_of(r));
        let pts: Vec<(f64, f64)> = self.rungs.iter().map(key).collect();
        for (i, r) in self.rungs.iter_mut().enumerate() {
            let (t, e) = pts[i];
            r.pareto = e.is_finite()
                && !pts.iter().enumerate().any(|(j, &(t2, e2))| {
                    j != i && e2.is_finite() && ((t2 <= t && e2 < e) || (t2 < t && e2 <= e))
                });
        }
    }

    fn error_of(&self, r: &Rung) -> f64 {
        r.errors.iter().find(|(n, _)| *n == self.front_error).map(|e| e.1).unwrap_or(f64::NAN)
    }

    /// The table: one row per rung. Columns: `setting`, the varied settings, `wall_time_s`, the
    /// errors, `pareto`.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let Some(first) = self.rungs.first() else { return s };
        let mut head = vec!["setting".to_string()];
        head.extend(first.values.iter().map(|v| v.0.clone()));
        head.push("wall_time_s".into());
        head.extend(first.errors.iter().map(|e| e.0.clone()));
        head.push("pareto".into());
        let _ = writeln!(s, "{}", head.join(","));
        for r in &self.rungs {
            let mut row = vec![svg::csv_field(&r.setting)];
            row.extend(r.values.iter().map(|v| svg::csv_field(&v.1)));
            row.push(svg::num_csv(r.wall_time_s));
            row.extend(r.errors.iter().map(|e| svg::num_csv(e.1)));
            row.push(r.pareto.to_string());
            let _ = writeln!(s, "{}", row.join(","));
        }
        s
    }

    /// Error against wall time, log axes, every rung a point, the front a line through its
    /// rungs, and named `highlights` (presets) drawn apart.
    pub fn plot(&self, id: &str, highlights: &[(&str, &str)]) -> Plot {
        let mut p = Plot::new(
            id,
            &self.title,
            Axis::new("wall time per run (s)", "wall_time_s", Scale::Log),
            Axis::new(&format!("error: {}", self.front_error), &self.front_error, Scale::Log),
        );
        // Room for a name beside every rung.
        (p.width, p.height) = (1200.0, 720.0);
        let pt = |r: &Rung| Point::xy(r.wall_time_s, self.error_of(r).max(1e-12)).labelled(r.setting.clone());
        let mut groups: Vec<&str> = vec![];
        for r in &self.rungs {
            if !groups.contains(&r.group.as_str()) {
                groups.push(&r.group);
            }
        }
        let markers = [Marker::Circle, Marker::Triangle, Marker::Cross, Marker::TriangleDown];
        for (k, g) in groups.iter().enumerate() {
            let pts: Vec<Point> = self.rungs.iter().filter(|r| r.group == *g).map(pt).collect();
            let colour = if k == 0 { svg::PALETTE[0] } else { svg::PALETTE[(6 + k) % svg::PALETTE.len()] };
            p.series.push(
                Series::new(*g, "measured cost", colour).marker(markers[k % 4]).annotated().points(pts),
            );
        }
        let mut front: Vec<&Rung> = self.rungs.iter().filter(|r| r.pareto).collect();
        front.sort_by(|a, b| a.wall_time_s.total_cmp(&b.wall_time_s));
        p.series.push(
            Series::new("Pareto front", "measured cost", svg::PALETTE[1])
                .marker(Marker::Diamond)
                .line(false)
                .points(front.into_iter().map(pt).collect()),
        );
        for (k, (name, setting)) in highlights.iter().enumerate() {
            if let Some(r) = self.rungs.iter().find(|r| r.setting == *setting) {
                p.series.push(
                    Series::new(format!("preset {name}"), "measured cost", svg::PALETTE[2 + k % 5])
                        .marker(Marker::Square)
                        .points(vec![pt(r)]),
                );
            }
        }
        p
    }
}

/// How the impact speed is taken from the centre of mass before impact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedMethod {
    /// The analysis's own: free fall with known g fitted to up to 15 frames before impact.
    FreeFallFit,
    /// The centroid difference of the last two frames before impact, times the frame rate.
    TwoFrameDifference,
}

impl SpeedMethod {
    fn name(self) -> &'static str {
        match self {
            SpeedMethod::FreeFallFit => "fit",
            SpeedMethod::TwoFrameDifference => "two-frame",
        }
    }
}

/// The synthetic recordings the analysis ladder runs on: a side-view bounce (restitution 0.3 at
/// 0.5 m/s, the drop entering the frame after 15 empty frames so up to 15 background frames are
/// available) rendered with `seeds` noise seeds.
pub fn analysis_videos(seeds: &[u64]) -> Vec<(SynthCamera, BallisticDrop)> {
    seeds
        .iter()
        .map(|&seed| {
            let cam = SynthCamera { fps: 3000.0, seed, ..SynthCamera::new(View::Side, 120, 240) };
            let drop = BallisticDrop {
                drop_radius_px: 20.0,
                impact_speed_m_s: 0.5,
                frames_before_impact: 45,
                frames_after_impact: 56,
                impact_phase: 0.37,
                outcome: ImpactOutcome::Bounce { restitution: 0.3 },
                ..BallisticDrop::default()
            };
            (cam, drop)
        })
        .collect()
}

/// Errors of one analysis against the truth: centre-of-mass RMS (px) over trusted frames, the
/// impact speed (relative), E_p/E_k (absolute), the ejected count (absolute).
fn analysis_errors(a: &Analysis, truth: &[TruthRow], drop: &BallisticDrop, method: SpeedMethod) -> [f64; 4] {
    let (mut sq, mut n) = (0.0, 0usize);
    for r in &a.frames {
        let Some(d) = r.drop.as_ref().filter(|d| d.trusted) else { continue };
        if let Some(t) = truth.iter().find(|t| t.frame == r.frame && t.kind == "drop") {
            sq += (d.com_x_px - t.x_px).powi(2) + (d.com_y_px - t.y_px).powi(2);
            n += 1;
        }
    }
    let com_rms = if n > 0 { (sq / n as f64).sqrt() } else { f64::NAN };
    let s = a.summary();
    let u_fit = s.impact_speed_m_s.unwrap_or(f64::NAN);
    let u = match method {
        SpeedMethod::FreeFallFit => u_fit,
        SpeedMethod::TwoFrameDifference => two_frame_speed(a).unwrap_or(f64::NAN),
    };
    // E_p/E_k = 2 g h / U²: the same rise, the chosen speed.
    let ep = s.max_rise_m.map(|h| 2.0 * a.settings.gravity_m_s2 * h / (u * u)).unwrap_or(f64::NAN);
    let ep_true = match drop.outcome {
        ImpactOutcome::Bounce { restitution } => restitution * restitution,
        _ => 0.0,
    };
    [
        com_rms,
        (u / drop.impact_speed_m_s - 1.0).abs(),
        (ep - ep_true).abs(),
        (s.ejected_count as f64 - drop.ejected_count() as f64).abs(),
    ]
}

/// The two-frame difference: (y[k−1] − y[k−2]) · fps of the centroids just before the impact
/// frame k, in m/s (downward positive). `None` when either frame has no trusted drop clear of
/// the plate.
pub fn two_frame_speed(a: &Analysis) -> Option<f64> {
    let k = a.impact_frame?;
    if k < 2 {
        return None;
    }
    let y =
        |i: usize| a.frames[i].drop.as_ref().filter(|d| d.trusted && !d.touches_plate).map(|d| d.com_y_px);
    Some((y(k - 1)? - y(k - 2)?) * a.fps * a.m_per_px())
}

/// Column names of the analysis ladder's errors.
pub const ANALYSIS_ERRORS: [&str; 4] =
    ["com_rms_px", "impact_speed_err_rel", "ep_over_ek_err_abs", "ejected_count_err"];

/// Run the analysis ladder: every combination of centre-of-mass method, background frames
/// (`background_frames`) and speed method on the videos of [`analysis_videos`]`(seeds)`. The
/// front is taken on the E_p/E_k error, the quantity the paper plots.
pub fn analysis_ladder(seeds: &[u64], background_frames: &[usize]) -> Result<Ladder> {
    let videos = analysis_videos(seeds);
    let mut rungs = Vec::new();
    for centroid in [CentroidMode::Area, CentroidMode::Intensity] {
        for &bg in background_frames {
            // One analysis serves both speed methods (the two-frame difference is read from
            // the same centroids), but each is timed as its own run would be.
            let mut sums = [[0.0; 4]; 2];
            let mut time = 0.0;
            for (cam, drop) in &videos {
                let mut video = drop.video(cam);
                let truth = video.truth();
                let settings = AnalysisSettings {
                    view: View::Side,
                    um_per_px: cam.um_per_px,
                    centroid,
                    background_frames: bg,
                    ..AnalysisSettings::default()
                };
                let t0 = Instant::now();
                let a = analyze(&mut video, &settings)?;
                time += t0.elapsed().as_secs_f64();
                for (m, method) in
                    [SpeedMethod::FreeFallFit, SpeedMethod::TwoFrameDifference].iter().enumerate()
                {
                    let e = analysis_errors(&a, &truth, drop, *method);
                    for (s, v) in sums[m].iter_mut().zip(e) {
                        *s += v;
                    }
                }
            }
            let n = videos.len() as f64;
            for (m, method) in [SpeedMethod::FreeFallFit, SpeedMethod::TwoFrameDifference].iter().enumerate()
            {
                let c = match centroid {
                    CentroidMode::Area => "area",
                    CentroidMode::Intensity => "intensity",
                };
                rungs.push(Rung {
                    setting: format!("{c}/bg{bg}/{}", method.name()),
                    group: "settings".into(),
                    values: vec![
                        ("centroid".into(), c.into()),
                        ("background_frames".into(), bg.to_string()),
                        ("impact_speed".into(), method.name().into()),
                    ],
                    wall_time_s: time / n,
                    errors: ANALYSIS_ERRORS
                        .iter()
                        .zip(sums[m])
                        .map(|(k, s)| (k.to_string(), s / n))
                        .collect(),
                    pareto: false,
                });
            }
        }
    }
    let mut ladder = Ladder {
        title: format!(
            "analysis choices on {} synthetic side-view bounces (U = 0.5 m/s, e = 0.3, seeds {:?})",
            videos.len(),
            seeds
        ),
        reference: "the synthetic camera's truth".into(),
        front_error: "ep_over_ek_err_abs".into(),
        rungs,
    };
    ladder.mark_front();
    Ok(ladder)
}

/// The simulator ladder's title: the scene, its size, the scene fields the caller set (as
/// `path=value`, the settings a sweep or Python takes; not as flags) and `capillary_note`.
fn sim_title(
    scene_path: &std::path::Path,
    particles: usize,
    overrides: &[String],
    capillary_note: &str,
) -> String {
    let set = if overrides.is_empty() { String::new() } else { format!(", with {}", overrides.join(", ")) };
    format!("simulator numerics on {} ({particles} particles){set}{capillary_note}", scene_path.display())
}

/// The simulator's numerics ladder: one setting changed at a time from the scene's own, and the
/// presets other than `default`, each as `--set` overrides (name, overrides).
pub fn sim_ladder_settings() -> Vec<(String, Vec<String>)> {
    let n = |k: &str, v: &str| (format!("{k}={v}"), vec![format!("numerics.{k}={v}")]);
    let mut out = vec![
        ("default".to_string(), vec![]),
        n("steps_per_contact", "10"),
        n("steps_per_contact", "20"),
        n("steps_per_contact", "80"),
        n("neighbour_skin_over_radius", "0.05"),
        n("neighbour_skin_over_radius", "0.5"),
        n("lubrication_cutoff_over_radius", "0.25"),
        n("lubrication_cutoff_over_radius", "1.0"),
        n("solver_tolerance", "1e-4"),
        n("solver_tolerance", "1e-6"),
        // The drag solved on every step (at wet-3d's loads the same as without the corrected
        // scheme: the per-pair drag's limit 0.25 is never met); the corrected scheme alone (to
        // the default 2); the per-pair explicit drag to 1.
        (
            "solved".to_string(),
            vec!["numerics.explicit_drag_limit=0".into(), "numerics.corrected_drag_limit=0".into()],
        ),
        n("explicit_drag_limit", "0"),
        (
            "explicit_drag_limit=1".to_string(),
            vec!["numerics.explicit_drag_limit=1".into(), "numerics.corrected_drag_limit=0".into()],
        ),
        // The drag solved on every step but before the half kick: what taking it after the kick
        // (`drag_after_kick`, the default) gains.
        (
            "solved_before_kick".to_string(),
            vec![
                "numerics.explicit_drag_limit=0".into(),
                "numerics.corrected_drag_limit=0".into(),
                "numerics.drag_after_kick=false".into(),
            ],
        ),
    ];
    for p in Preset::ALL.into_iter().filter(|&p| p != Preset::Default) {
        out.push(n("preset", p.name()));
    }
    out
}

/// The fine reference of the simulator ladder: 160 steps per contact and the drag solved on every
/// step to a 1e-12 tolerance (neither explicit scheme). The lubrication cut-off and the skin stay the scene's, so that each
/// rung's error is that of its own change (the cut-off rungs then measure how much of the
/// lubrication's reach the default leaves out).
pub const SIM_REFERENCE: [&str; 4] = [
    "numerics.steps_per_contact=160",
    "numerics.solver_tolerance=1e-12",
    "numerics.explicit_drag_limit=0",
    "numerics.corrected_drag_limit=0",
];

/// Surface re-flagging of the fine reference with capillary bridges on, in steps: at 160 steps
/// per contact, 10 steps are 2.5 steps of the default time step (the default re-flags every 50).
pub const SURFACE_REFERENCE_INTERVAL_STEPS: u64 = 10;

/// The surface-detection intervals of the capillary rungs (steps; the scene default is 50).
pub const SURFACE_INTERVALS_STEPS: [u64; 4] = [10, 50, 200, 1000];

/// Particle-count factors of the resolution rungs: the same drop with r_p scaled so that it
/// holds about this many times the particles.
pub const PARTICLE_COUNT_FACTORS: [f64; 2] = [0.5, 2.0];

/// The named accuracy presets and the rungs of [`sim_ladder_settings`] that run them
/// (`sim::preset` documents the bundles). Their measured cost and error:
/// `reports/tradeoff/README.md`.
pub const PRESETS: [(&str, &str); 3] =
    [("fast", "preset=fast"), ("default", "default"), ("precise", "preset=precise")];

/// Column names of the simulator ladder's errors.
pub const SIM_ERRORS: [&str; 4] =
    ["com_rms_m", "restored_energy_err_abs", "ejected_count_err", "energy_balance_err_ratio"];

/// Groups of the simulator ladder (the plot's series).
pub const SIM_GROUPS: [&str; 4] =
    ["numerics", "particle count (same drop size)", "surface interval (capillary on)", "reference"];

/// RMS difference of the centre-of-mass height of `rows` from the reference's, the reference
/// interpolated linearly in time (m), over the times both cover.
fn com_rms_m(rows: &[crate::sim::observe::Row], reference: &[crate::sim::observe::Row]) -> f64 {
    let (mut sq, mut n) = (0.0, 0usize);
    for r in rows {
        let k = reference.partition_point(|q| q.time_s < r.time_s);
        if k == 0 || k >= reference.len() {
            continue;
        }
        let (a, b) = (&reference[k - 1], &reference[k]);
        let w = (r.time_s - a.time_s) / (b.time_s - a.time_s);
        let z = a.com_z_m + w * (b.com_z_m - a.com_z_m);
        sq += (r.com_z_m - z).powi(2);
        n += 1;
    }
    if n == 0 {
        f64::NAN
    } else {
        (sq / n as f64).sqrt()
    }
}

/// The overrides that give the same drop with about `factor` times the particles: r_p (and its
/// spread) scaled by factor^(−1/d), and the duration and output interval, which a scene gives in
/// t₀ = r_p/U₀, rescaled so that the run covers the same seconds. A drop given by
/// `particle_count` gets the count scaled instead of keeping its diameter.
fn particle_count_overrides(base: &ResolvedScene, file: &SceneFile, factor: f64) -> Vec<String> {
    let d = base.dimensions as f64;
    let k = factor.powf(1.0 / d);
    let r = base.particle.radius_m / k;
    let t0 = r / base.drop.impact_speed_m_s;
    let mut o = vec![
        format!("particle.radius_m={r:e}"),
        format!("particle.radius_spread_m={:e}", base.particle.radius_spread_m / k),
        format!("run.output_interval_t0={:e}", base.output_interval_s / t0),
    ];
    if file.run.duration_s.is_none() {
        o.push(format!("run.duration_t0={:e}", base.duration_s / t0));
    }
    if let Some(n) = base.drop.particle_count {
        o.push(format!("drop.particle_count={}", ((n as f64) * factor).round().max(2.0) as usize));
    }
    o
}

/// The override that turns capillary bridges on, or why the scene cannot have them (σ = 0, or
/// `effects = "auto"` already decided). `None` and no reason: they are on already.
fn capillary_on(base: &ResolvedScene, file: &SceneFile) -> std::result::Result<Option<String>, String> {
    use crate::sim::effects::Effect;
    if base.has(Effect::Capillary) {
        return Ok(None);
    }
    if base.liquid.surface_tension_n_m <= 0.0 {
        return Err("the scene has no surface tension".into());
    }
    match &file.effects {
        EffectsChoice::List(list) => {
            let mut names: Vec<String> = list.iter().map(|e| format!("\"{e}\"")).collect();
            names.push("\"capillary\"".into());
            Ok(Some(format!("effects=[{}]", names.join(","))))
        }
        EffectsChoice::Word(_) => Err("effects = \"auto\" leaves capillary bridges off".into()),
    }
}

/// One finished run's errors against a reference run.
fn errors_against(out: &crate::sim::Outcome, reference: &crate::sim::Outcome) -> Vec<(String, f64)> {
    let (s, r) = (&out.summary, &reference.summary);
    vec![
        (SIM_ERRORS[0].into(), com_rms_m(&out.timeseries, &reference.timeseries)),
        (SIM_ERRORS[1].into(), (s.restored_energy_ratio - r.restored_energy_ratio).abs()),
        (SIM_ERRORS[2].into(), (s.ejected_count as f64 - r.ejected_count as f64).abs()),
        (SIM_ERRORS[3].into(), s.energy.max_balance_error_ratio),
    ]
}

/// Run the simulator ladder on a scene file with the user's `overrides` under every setting:
/// the numerics rungs and presets of [`sim_ladder_settings`] and the particle-count rungs of
/// [`PARTICLE_COUNT_FACTORS`] against the fine reference [`SIM_REFERENCE`]; and, with capillary
/// bridges on (turned on when the scene lists its effects and has σ > 0), the surface-detection
/// intervals of [`SURFACE_INTERVALS_STEPS`] against a fine reference with bridges. `progress(name)`
/// is called before each run. The front is taken on the centre-of-mass RMS over every rung but the
/// references.
pub fn sim_ladder(
    scene_path: &std::path::Path,
    overrides: &[String],
    progress: &mut dyn FnMut(&str),
) -> Result<Ladder> {
    use crate::config::Override;
    use crate::sim::{load_scene, simulate, RunOptions};
    let materials = crate::materials::Materials::builtin();
    let parse = |extra: &[String]| -> Result<Vec<Override>> {
        overrides.iter().chain(extra).map(|e| Override::parse(e)).collect()
    };
    let run = |extra: &[String]| -> Result<crate::sim::Outcome> {
        let scene = load_scene(scene_path, &parse(extra)?, &materials)?;
        simulate(&scene, &RunOptions::default())
    };
    let base = load_scene(scene_path, &parse(&[])?, &materials)?;
    let file: SceneFile = crate::config::load(scene_path, &parse(&[])?)?;
    let rung =
        |group: usize, name: &str, extra: &[String], reference: &str, out: &crate::sim::Outcome, errors| {
            Rung {
                setting: name.to_string(),
                group: SIM_GROUPS[group].into(),
                values: vec![
                    ("overrides".into(), extra.join(" ")),
                    ("reference".into(), reference.into()),
                    ("particles".into(), out.summary.particles.to_string()),
                ],
                wall_time_s: out.summary.wall_time_s,
                errors,
                pareto: false,
            }
        };
    let zero_errors = |out: &crate::sim::Outcome| -> Vec<(String, f64)> {
        let mut e: Vec<(String, f64)> = SIM_ERRORS[..3].iter().map(|k| (k.to_string(), 0.0)).collect();
        e.push((SIM_ERRORS[3].into(), out.summary.energy.max_balance_error_ratio));
        e
    };

    progress("reference");
    let fine: Vec<String> = SIM_REFERENCE.map(String::from).to_vec();
    let reference = run(&fine)?;
    let mut rungs = vec![];
    for (name, extra) in sim_ladder_settings() {
        progress(&name);
        let out = run(&extra)?;
        rungs.push(rung(0, &name, &extra, "reference", &out, errors_against(&out, &reference)));
    }
    for &factor in &PARTICLE_COUNT_FACTORS {
        let name = format!("particles_x{factor}");
        progress(&name);
        let extra = particle_count_overrides(&base, &file, factor);
        let out = run(&extra)?;
        rungs.push(rung(1, &name, &extra, "reference", &out, errors_against(&out, &reference)));
    }
    let mut refs = vec![rung(3, "reference", &fine, "reference", &reference, zero_errors(&reference))];
    let capillary_note = match capillary_on(&base, &file) {
        Err(why) => format!("; no surface-interval rungs: {why}"),
        Ok(switch) => {
            let on: Vec<String> = switch.into_iter().collect();
            let interval = |n: u64| format!("capillary.surface_interval_steps={n}");
            let mut extra = on.clone();
            extra.extend(fine.iter().cloned());
            extra.push(interval(SURFACE_REFERENCE_INTERVAL_STEPS));
            progress("capillary reference");
            let cap_ref = run(&extra)?;
            for &n in &SURFACE_INTERVALS_STEPS {
                let name = format!("surface_interval_steps={n}");
                progress(&name);
                let mut e = on.clone();
                e.push(interval(n));
                let out = run(&e)?;
                rungs.push(rung(2, &name, &e, "capillary reference", &out, errors_against(&out, &cap_ref)));
            }
            refs.push(rung(
                3,
                "capillary reference",
                &extra,
                "capillary reference",
                &cap_ref,
                zero_errors(&cap_ref),
            ));
            if on.is_empty() {
                String::new()
            } else {
                format!("; capillary rungs with {}", on.join(", "))
            }
        }
    };
    let mut ladder = Ladder {
        title: sim_title(scene_path, reference.summary.particles, overrides, &capillary_note),
        reference: format!(
            "a fine run ({}; with capillary bridges also capillary.surface_interval_steps={})",
            SIM_REFERENCE.join(", "),
            SURFACE_REFERENCE_INTERVAL_STEPS
        ),
        front_error: SIM_ERRORS[0].into(),
        rungs,
    };
    // The references are on the front by construction (zero error): keep them off the front so
    // the front shows what the cheaper settings buy.
    ladder.mark_front();
    ladder.rungs.extend(refs);
    Ok(ladder)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rung(name: &str, t: f64, e: f64) -> Rung {
        Rung {
            setting: name.into(),
            group: "settings".into(),
            values: vec![],
            wall_time_s: t,
            errors: vec![("err".into(), e)],
            pareto: false,
        }
    }

    #[test]
    fn the_simulator_title_names_the_scene_fields_set_not_flags() {
        let set = ["drop.impact_speed_m_s=2".to_string(), "run.seed=3".to_string()];
        let t = sim_title(
            std::path::Path::new("s.toml"),
            120,
            &set,
            "; capillary rungs with effects.capillary=true",
        );
        assert_eq!(
            t,
            "simulator numerics on s.toml (120 particles), with drop.impact_speed_m_s=2, run.seed=3; \
             capillary rungs with effects.capillary=true"
        );
        assert_eq!(
            sim_title(std::path::Path::new("s.toml"), 120, &[], ""),
            "simulator numerics on s.toml (120 particles)"
        );
    }

    #[test]
    fn pareto_front_keeps_only_undominated_rungs() {
        let mut l = Ladder {
            title: "t".into(),
            reference: "r".into(),
            front_error: "err".into(),
            rungs: vec![rung("a", 1.0, 0.5), rung("b", 2.0, 0.1), rung("c", 3.0, 0.2), rung("d", 1.0, 0.6)],
        };
        l.mark_front();
        let on: Vec<&str> = l.rungs.iter().filter(|r| r.pareto).map(|r| r.setting.as_str()).collect();
        assert_eq!(on, ["a", "b"]);
        let csv = l.to_csv();
        assert!(csv.starts_with("setting,wall_time_s,err,pareto\n"), "{csv}");
        assert_eq!(csv.lines().count(), 5);
    }
}
