//! The end-to-end demo: the main job on data the project makes itself, written as the comparison
//! report.
//!
//! Stages, in pipeline order. Each one this build cannot run yet is listed on the page as
//! missing, never replaced by made-up numbers:
//! 1. **experiment**: high-speed videos from the synthetic camera ([`crate::video::synth`]) of P2
//!    particles in water at five speeds around the paper's onset (three noise seeds each), and
//!    of P3 in 1055 mPa·s silicone oil bouncing. What happens at the plate is the camera's input,
//!    by a rule stated on the page (splash with probability logistic in We_p around 14; the
//!    bounces' restitution given), so the analysis is checked against a known truth;
//! 2. **analysis** of every video ([`crate::analysis::analyze`]) into an outcomes table;
//! 3. **onsets** from the outcomes ([`crate::fit::onset`]);
//! 4. **simulation** of a few small impacts with the particle simulator (a wet 3D splash with
//!    capillary bridges above its onset, a wet 3D spread, the 2D drop over St at two wall drags β) and a small **sweep** of the wet drop
//!    over impact speed through the sweep mechanism ([`crate::study::demo_sim`]); the splash,
//!    the spread and the 2D drop meant to bounce are **rendered** as high-speed videos and the
//!    films analysed beside the simulation's figures ([`crate::study::demo_film`]); a short
//!    **calibration** of α runs on the simulator ([`crate::study::demo_calibration`]), and when
//!    it refuses (its α range does not bracket the target) the page says so and why;
//! 5. **compare**: the report ([`crate::report`]).
//!
//! Everything is seeded, so the output is the same bits on every run, apart from
//! `timings.json`, the only file that holds wall times (git ignores it in `reports/demo/`).

use crate::analysis::{analyze, Analysis, AnalysisSettings, View};
use crate::error::Result;
use crate::fit::onset::{compute_onsets, onsets_csv, probabilities_csv, OnsetSettings};
use crate::fsutil::{write_atomic, write_json_atomic};
use crate::materials::{Materials, Origin};
use crate::outcomes::{outcomes_csv_with_columns, read_outcomes, Outcome};
use crate::report::{self, Request};
use crate::study::demo_sim::{self, SimResult, SweepResult};
use crate::study::{demo_calibration, demo_film};
use crate::svg::esc;
use crate::video::synth::{BallisticDrop, Ejection, ImpactOutcome, SynthCamera};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Onset of the synthetic experiment's splash rule (We_p), the paper's value.
pub const SYNTHETIC_ONSET_WE_P: f64 = 14.0;
/// Width of the rule's logistic in We_p.
pub const SYNTHETIC_ONSET_WIDTH_WE_P: f64 = 1.5;
/// Seed of the splash draws.
pub const SPLASH_RULE_SEED: u64 = 2026;
/// Impact speeds of the P2-in-water series (m/s): We_p from 7.4 to 24.
pub const SPLASH_SPEEDS_M_S: [f64; 5] = [1.0, 1.2, 1.4, 1.6, 1.8];
/// Noise seeds per speed.
pub const SEEDS_PER_SPEED: u64 = 3;
/// The P3-in-oil bounces: speed (m/s) and the restitution given to the camera.
pub const BOUNCES: [(f64, f64); 2] = [(0.5, 0.35), (1.0, 0.28)];

/// The simulated runs whose h(t) and energy budget the page shows.
pub const SHOWN_RUNS: [&str; 3] = demo_sim::FILMED;

/// Whether a stage ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StageStatus {
    Done,
    Missing,
    /// It ran and declined to give a result, for the reason its detail states.
    Refused,
}

/// One stage of the demo and what it did (or why it did not run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stage {
    pub name: &'static str,
    pub status: StageStatus,
    /// What it did, in a sentence or two (HTML-safe text).
    pub detail: String,
}

/// What the demo did.
#[derive(Debug, Clone, Serialize)]
pub struct DemoOutcome {
    pub stages: Vec<Stage>,
    /// Wall time per stage (s): written to `timings.json` only.
    pub timings_s: Vec<(String, f64)>,
    /// The analysed runs: (run id, truth splashed, analysed splashed, truth ejected, analysed ejected).
    pub runs: Vec<RunCheck>,
}

/// An analysed synthetic run beside its truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunCheck {
    pub run_id: String,
    pub impact_speed_true_m_s: f64,
    pub impact_speed_m_s: Option<f64>,
    pub ejected_true: usize,
    pub ejected_count: usize,
    pub ep_over_ek_true: Option<f64>,
    pub ep_over_ek: Option<f64>,
}

/// One synthetic recording: what the camera is given.
struct Recording {
    run_id: String,
    particle: &'static str,
    liquid: &'static str,
    camera: SynthCamera,
    drop: BallisticDrop,
}

/// Frames before impact so that the drop enters the picture after at least 4 empty frames
/// (the background) and is seen whole for several frames before impact.
fn frames_before_impact(cam: &SynthCamera, radius_px: f64, speed_m_s: f64) -> usize {
    let px_per_frame = speed_m_s / cam.fps / cam.m_per_px();
    ((cam.plate_y_px + 2.0 * radius_px) / px_per_frame).ceil() as usize + 4
}

/// The splash rule of the synthetic experiment: P(splash) = 1 / (1 + exp(−(We_p − 14) / 1.5)).
pub fn splash_probability(we_p: f64) -> f64 {
    1.0 / (1.0 + (-(we_p - SYNTHETIC_ONSET_WE_P) / SYNTHETIC_ONSET_WIDTH_WE_P).exp())
}

fn recordings(materials: &Materials) -> Result<Vec<Recording>> {
    let origin = Origin::Option("demo".into());
    let p2 = materials.particle("P2", &origin)?;
    let water = materials.liquid("water", &origin)?;
    let mut rng = ChaCha8Rng::seed_from_u64(SPLASH_RULE_SEED);
    let mut out = vec![];
    let mut seed = 100;
    for &u in &SPLASH_SPEEDS_M_S {
        let we = crate::physics::particle_weber(p2.density_kg_m3, p2.radius_m, u, water.surface_tension_n_m);
        for k in 0..SEEDS_PER_SPEED {
            seed += 1;
            let cam = SynthCamera { seed, ..SynthCamera::new(View::Side, 220, 240) };
            let splash = rng.random::<f64>() < splash_probability(we);
            // One to three particles, launched at 0.3–0.5 U, left and right alternately.
            let n = if splash { rng.random_range(1..=3usize) } else { 0 };
            let ejections = (0..n)
                .map(|j| Ejection {
                    speed_m_s: u * rng.random_range(0.3..0.5),
                    angle_deg: if j % 2 == 0 {
                        rng.random_range(25.0..60.0)
                    } else {
                        rng.random_range(120.0..155.0)
                    },
                    radius_px: 2.0,
                })
                .collect();
            let r = 20.0;
            let drop = BallisticDrop {
                drop_radius_px: r,
                impact_speed_m_s: u,
                frames_before_impact: frames_before_impact(&cam, r, u),
                frames_after_impact: 16,
                impact_phase: 0.2 + 0.3 * k as f64,
                outcome: ImpactOutcome::Splash {
                    final_height_fraction: 0.6,
                    spreading_time_s: 1e-3,
                    ejections,
                },
                ..BallisticDrop::default()
            };
            out.push(Recording {
                run_id: format!("p2-water-u{u:.1}-s{}", k + 1),
                particle: "P2",
                liquid: "water",
                camera: cam,
                drop,
            });
        }
    }
    for &(u, e) in &BOUNCES {
        // Film each bounce to past its apex, in a frame tall enough for the rise (the analysis's
        // E_p/E_k is a lower bound in a film that ends while the drop still rises).
        let g = crate::physics::STANDARD_GRAVITY_M_S2;
        let r = 20.0;
        let apex_s = e * u / g;
        let m_per_px = SynthCamera::new(View::Side, 120, 240).um_per_px * 1e-6;
        let rise_px = (e * u).powi(2) / (2.0 * g) / m_per_px;
        let height_px = (((rise_px + 4.0 * r) / 0.8 / 16.0).ceil() as u32 * 16).max(240);
        for k in 0..2u64 {
            seed += 1;
            let cam = SynthCamera { seed, fps: 3000.0, ..SynthCamera::new(View::Side, 120, height_px) };
            let drop = BallisticDrop {
                drop_radius_px: r,
                impact_speed_m_s: u,
                frames_before_impact: frames_before_impact(&cam, r, u),
                frames_after_impact: (1.3 * apex_s * cam.fps).ceil() as usize,
                impact_phase: 0.15 + 0.15 * k as f64,
                outcome: ImpactOutcome::Bounce { restitution: e },
                ..BallisticDrop::default()
            };
            out.push(Recording {
                run_id: format!("p3-oil1055-u{u:.1}-s{}", k + 1),
                particle: "P3",
                liquid: "silicone-oil-1055",
                camera: cam,
                drop,
            });
        }
    }
    Ok(out)
}

/// Per frame of a side-view analysis: `frames.csv` as the report reads it (time_s, height_m).
pub(crate) fn frames_csv(a: &Analysis) -> String {
    let mut s = String::from("frame,time_s,height_m,com_x_px,com_y_px,area_px\n");
    for r in &a.frames {
        let Some(d) = r.drop.as_ref() else { continue };
        let h = a.height_m(r).map(|h| format!("{h}")).unwrap_or_default();
        let _ = writeln!(s, "{},{},{},{},{},{}", r.frame, r.time_s, h, d.com_x_px, d.com_y_px, d.area_px);
    }
    s
}

/// The columns of the demo's `inputs/outcomes.csv`: what `onset` and the report read, with the
/// rows' origin.
const DEMO_OUTCOME_COLUMNS: &[&str] = &[
    "run_id",
    "video",
    "particle",
    "liquid",
    "radius_m",
    "particle_density_kg_m3",
    "viscosity_pa_s",
    "surface_tension_n_m",
    "impact_speed_m_s",
    "impact_speed_err_m_s",
    "splashed",
    "ejected_count",
    "bounced",
    "ep_over_ek",
    "max_rise_m",
    "origin",
    "status",
];

/// Run the demo into `dir` (an empty folder, a staging folder in practice): `index.html` and
/// the report's plots at the top, what they were made from under `inputs/`, wall times in
/// `timings.json`. `progress` gets a line per stage.
pub fn run_demo(dir: &Path, progress: &mut dyn FnMut(&str)) -> Result<DemoOutcome> {
    let materials = Materials::builtin();
    let mut stages = vec![];
    let mut timings = vec![];
    let inputs = dir.join("inputs");
    std::fs::create_dir_all(inputs.join("analysis")).map_err(|e| crate::Error::write(&inputs, e))?;

    // 1–2. The synthetic experiment, analysed.
    progress("analysing the synthetic-camera videos");
    let t0 = Instant::now();
    let recs = recordings(&materials)?;
    let mut rows = vec![];
    let mut checks = vec![];
    let mut frames_total = 0;
    let mut h_runs = vec![];
    for rec in &recs {
        let mut video = rec.drop.video(&rec.camera);
        frames_total += rec.drop.frames_before_impact + rec.drop.frames_after_impact;
        let settings = AnalysisSettings {
            view: View::Side,
            um_per_px: rec.camera.um_per_px,
            ..AnalysisSettings::default()
        };
        let a = analyze(&mut video, &settings)
            .map_err(|e| crate::Error::Failed(format!("demo run {}: {e}", rec.run_id)))?;
        let s = a.summary();
        let run_dir = inputs.join("analysis").join(&rec.run_id);
        std::fs::create_dir_all(&run_dir).map_err(|e| crate::Error::write(&run_dir, e))?;
        write_json_atomic(&run_dir.join("summary.json"), &s)?;
        write_atomic(&run_dir.join("frames.csv"), frames_csv(&a).as_bytes())?;
        let origin = Origin::Option("demo".into());
        let p = materials.particle(rec.particle, &origin)?;
        let l = materials.liquid(rec.liquid, &origin)?;
        rows.push(Outcome {
            run_id: rec.run_id.clone(),
            video: format!("synthetic:{}", rec.run_id),
            particle: Some(rec.particle.to_string()),
            liquid: Some(rec.liquid.to_string()),
            radius_m: Some(p.radius_m),
            particle_density_kg_m3: Some(p.density_kg_m3),
            viscosity_pa_s: Some(l.viscosity_pa_s),
            surface_tension_n_m: Some(l.surface_tension_n_m),
            impact_speed_m_s: s.impact_speed_m_s,
            impact_speed_err_m_s: s.impact_speed_err_m_s,
            splashed: Some(s.splashed),
            ejected_count: Some(s.ejected_count),
            bounced: s.bounced,
            ep_over_ek: s.ep_over_ek,
            max_rise_m: s.max_rise_m,
            origin: Some("synthetic".into()),
            status: "ok".into(),
            ..Outcome::default()
        });
        let ep_true = match rec.drop.outcome {
            ImpactOutcome::Bounce { restitution } => Some(restitution * restitution),
            _ => None,
        };
        if ep_true.is_some() && rec.run_id.ends_with("-s1") {
            h_runs.push(run_dir.clone());
        }
        checks.push(RunCheck {
            run_id: rec.run_id.clone(),
            impact_speed_true_m_s: rec.drop.impact_speed_m_s,
            impact_speed_m_s: s.impact_speed_m_s,
            ejected_true: rec.drop.ejected_count(),
            ejected_count: s.ejected_count,
            ep_over_ek_true: ep_true,
            ep_over_ek: s.ep_over_ek,
        });
    }
    let outcomes_path = inputs.join("outcomes.csv");
    write_atomic(&outcomes_path, &outcomes_csv_with_columns(&rows, DEMO_OUTCOME_COLUMNS)?)?;
    let agree = checks.iter().filter(|c| c.ejected_count == c.ejected_true).count();
    let speed_err = checks
        .iter()
        .filter_map(|c| c.impact_speed_m_s.map(|u| (u / c.impact_speed_true_m_s - 1.0).abs()))
        .fold(0.0, f64::max);
    stages.push(Stage {
        name: "experiment (synthetic camera)",
        status: StageStatus::Done,
        detail: format!(
            "{} side-view videos ({frames_total} frames, 12-bit, shot and read noise, blur, uneven light, a dust \
             spot): P2 in water at {:?} m/s × {SEEDS_PER_SPEED} seeds, whose outcome the camera was given by a rule: \
             splash with probability 1/(1 + exp(−(We_p − {SYNTHETIC_ONSET_WE_P})/{SYNTHETIC_ONSET_WIDTH_WE_P})) \
             (seed {SPLASH_RULE_SEED}), 1–3 particles ejected at 0.3–0.5 U, else a spreading drop; and P3 in \
             1055 mPa·s silicone oil bouncing with restitution {} given. These are <b>not measurements</b>: the \
             truth is known, so the analysis can be checked.",
            recs.len(),
            SPLASH_SPEEDS_M_S,
            BOUNCES.iter().map(|(u, e)| format!("{e} at {u} m/s")).collect::<Vec<_>>().join(", ")
        ),
    });
    stages.push(Stage {
        name: "analysis",
        status: StageStatus::Done,
        detail: format!(
            "every video analysed (background, Otsu threshold, drop tracking, free-fall fit of U, bounce, ejecta): \
             ejected count right in {agree} of {} runs, impact speed within {:.2} % of the truth in every run. \
             Outcomes: <code>inputs/outcomes.csv</code>; per run <code>inputs/analysis/RUN/summary.json</code> and \
             <code>frames.csv</code>.",
            checks.len(),
            100.0 * speed_err
        ),
    });
    timings.push(("experiment and analysis".to_string(), t0.elapsed().as_secs_f64()));

    // 3. Onsets.
    progress("estimating onsets");
    let t0 = Instant::now();
    let table = read_outcomes(&outcomes_path)?;
    let onsets = compute_onsets(&table, &OnsetSettings::default());
    std::fs::create_dir_all(inputs.join("onset")).map_err(|e| crate::Error::write(&inputs, e))?;
    write_atomic(&inputs.join("onset").join("onsets.csv"), onsets_csv(&onsets).as_bytes())?;
    write_atomic(&inputs.join("onset").join("probabilities.csv"), probabilities_csv(&onsets).as_bytes())?;
    let f = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "—".into());
    let onset_text: Vec<String> = onsets
        .iter()
        .map(|g| {
            let o = &g.onset;
            format!(
                "{} in {}: U* = {} m/s (bracket {} – {}), logistic U50 = {} m/s [{} – {}]",
                o.particle,
                o.liquid,
                f(o.u_star_m_s),
                f(o.u_low_m_s),
                f(o.u_high_m_s),
                f(o.logistic_u50_m_s),
                f(o.logistic_u50_low_m_s),
                f(o.logistic_u50_high_m_s)
            )
        })
        .collect();
    stages.push(Stage {
        name: "onsets",
        status: StageStatus::Done,
        detail: format!(
            "from the outcomes table: {}. The rule's true onset for P2 in water is We_p = 14, U = {:.3} m/s. \
             <code>inputs/onset/onsets.csv</code>.",
            esc(&onset_text.join("; ")),
            {
                let p2 = materials.particle("P2", &Origin::Option("demo".into()))?;
                let w = materials.liquid("water", &Origin::Option("demo".into()))?;
                (SYNTHETIC_ONSET_WE_P * w.surface_tension_n_m / (p2.density_kg_m3 * p2.radius_m)).sqrt()
            }
        ),
    });
    timings.push(("onsets".to_string(), t0.elapsed().as_secs_f64()));

    // 4. The simulator: a few small impacts, and a small sweep.
    progress("simulating small impacts");
    let t0 = Instant::now();
    let sim_dir = inputs.join("sim");
    let (sims, films) = demo_sim::run_cases(&sim_dir, &inputs.join("render"))?;
    for r in &sims {
        timings.push((format!("  run {}", r.case.name), r.summary.wall_time_s));
    }
    stages.push(Stage { name: "simulation", status: StageStatus::Done, detail: simulation_detail(&sims) });
    timings.push(("simulation".to_string(), t0.elapsed().as_secs_f64()));

    progress("running the sweep");
    let sweep_dir = inputs.join("sweep");
    std::fs::create_dir_all(&sweep_dir).map_err(|e| crate::Error::write(&sweep_dir, e))?;
    let swept = demo_sim::run_sweep(&sweep_dir, dir)?;
    timings.push(("sweep".to_string(), swept.wall_time_s));
    stages.push(Stage { name: "sweep", status: StageStatus::Done, detail: sweep_detail(&swept) });

    let analysed = films.iter().filter(|f| f.analysis.is_ok()).count();
    stages.push(Stage {
        name: "render",
        status: StageStatus::Done,
        detail: format!(
            "the simulated {} filmed from the side through the synthetic camera \
             (<code>RunOptions.render</code>, as <code>simulate --render side</code>), written as 16-bit \
             .cine videos, read back and analysed: {analysed} of {} films analysed; the analysis beside \
             the simulation's figures under <a href=\"#films\">Rendered films, analysed</a>. Per film \
             <code>inputs/render/RUN/summary.json</code> and <code>frames.csv</code>.",
            films.iter().map(|f| format!("<code>{}</code>", esc(&f.name))).collect::<Vec<_>>().join(", "),
            films.len()
        ),
    });
    for f in &films {
        timings.push((format!("  film {} (write, read, analyse)", f.name), f.wall_time_s));
    }

    progress("running the calibration");
    let calibration = demo_calibration::run(&inputs.join("calibration"))?;
    timings.push(("calibration".to_string(), calibration.wall_time_s));
    stages.push(Stage {
        name: "calibration",
        status: if calibration.refused { StageStatus::Refused } else { StageStatus::Done },
        detail: demo_calibration::detail(&calibration),
    });

    // 5. The report.
    progress("writing the report");
    let t0 = Instant::now();
    let req = Request {
        experiment: outcomes_path.clone(),
        onsets: None,
        simulation: vec![sim_dir.clone(), sweep_dir.clone()],
        calibration: None,
        analysis: h_runs.clone(),
        experiment_origin: "synthetic".into(),
        show: SHOWN_RUNS.iter().map(|n| n.to_string()).collect(),
        packing_fraction: crate::physics::CLOSE_PACKING_3D.min(0.59),
    };
    let mut loaded = report::load(&req)?;
    // Paths on the page relative to the report, so the page is the same wherever it is written.
    loaded.request.experiment = PathBuf::from("inputs/outcomes.csv");
    let drawn = report::write(&loaded, dir)?;
    stages.push(Stage {
        name: "compare",
        status: StageStatus::Done,
        detail: format!(
            "this page: {} plots ({} series), {} onset probability image(s).",
            drawn.plots.len(),
            drawn.plots.iter().map(|p| p.1.len()).sum::<usize>(),
            drawn.images
        ),
    });
    let index = dir.join("index.html");
    let page = std::fs::read_to_string(&index).map_err(|e| crate::Error::read(&index, e))?;
    for f in &films {
        let p = demo_film::height_plot(f);
        write_atomic(&dir.join(format!("{}.svg", p.id)), p.to_svg().as_bytes())?;
        write_atomic(&dir.join(format!("{}.csv", p.id)), p.to_csv().as_bytes())?;
    }
    let page = insert_stages(&page, &stages, &demo_film::section(&films));
    // No absolute path of the (staging) folder may remain on the page.
    let page = page.replace(&format!("{}/", dir.display()), "");
    write_atomic(&index, page.as_bytes())?;
    timings.push(("report".to_string(), t0.elapsed().as_secs_f64()));
    // Per-run lines (indented) are part of their stage's time.
    let total: f64 = timings.iter().filter(|t| !t.0.starts_with(' ')).map(|t| t.1).sum();
    timings.push(("total".to_string(), total));
    let outcome = DemoOutcome { stages, timings_s: timings, runs: checks };
    write_json_atomic(&dir.join("stages.json"), &(&outcome.stages, &outcome.runs))?;
    write_json_atomic(&dir.join("timings.json"), &outcome.timings_s)?;
    Ok(outcome)
}

/// The stage list, placed right under the page's title.
fn insert_stages(page: &str, stages: &[Stage], after: &str) -> String {
    let mut s = String::from(
        "<div class=\"origin\" id=\"demo-stages\"><p><b>splashlab demo</b>: the pipeline end to end on data the \
         project makes itself. Stages:</p><ol>",
    );
    for st in stages {
        let _ = write!(
            s,
            "<li data-stage=\"{}\" data-status=\"{}\"><b>{}</b> ({}): {}</li>",
            esc(st.name),
            match st.status {
                StageStatus::Done => "done",
                StageStatus::Missing => "missing",
                StageStatus::Refused => "refused",
            },
            esc(st.name),
            match st.status {
                StageStatus::Done => "done",
                StageStatus::Missing => "<span class=\"warn\">missing</span>",
                StageStatus::Refused => "<span class=\"warn\">refused</span>",
            },
            st.detail
        );
    }
    s.push_str("</ol></div>");
    s.push_str(after);
    match page.find("</h1>") {
        Some(i) => format!("{}{}{}", &page[..i + 5], s, &page[i + 5..]),
        None => format!("{s}{page}"),
    }
}

/// The simulation stage's sentence: what ran and what came out, the 2D bounce plainly.
fn simulation_detail(sims: &[SimResult]) -> String {
    let mut s = format!(
        "the particle simulator (<code>splashlab::sim</code>), seed 1 (the splash: seed {}, α = {}, the \
         8-seed calibration in <code>reports/calibration</code>), no snapshots; runs and scenes in \
         <code>inputs/sim/</code>: ",
        demo_sim::SPLASH_SEED,
        demo_sim::SPLASH_ALPHA
    );
    let runs: Vec<String> = sims
        .iter()
        .map(|r| {
            let m = &r.summary;
            format!(
                "<code>{}</code> ({}D, {} particles, {:.0} t₀, U = {} m/s{}): restored energy {:.3}, {} ejected \
                 ({} blobs from the side), {}",
                esc(&r.case.name),
                m.dimensions,
                m.particles,
                m.duration_s / m.t0_s,
                m.impact_speed_m_s,
                m.stokes.map(|st| format!(", St = {st:.3}")).unwrap_or_else(|| ", dry".into()),
                m.restored_energy_ratio,
                m.ejected_count,
                m.ejected_blobs_side,
                if m.bounced {
                    "bounced"
                } else if m.splashed {
                    "splashed"
                } else {
                    "did not bounce"
                }
            )
        })
        .collect();
    s.push_str(&runs.join("; "));
    s.push('.');
    let bounces_2d = sims.iter().filter(|r| r.case.scene == "bounce-2d" && r.summary.bounced).count();
    let total_2d = sims.iter().filter(|r| r.case.scene == "bounce-2d").count();
    if bounces_2d == 0 {
        let _ = write!(
            s,
            " <b>Finding: none of the {total_2d} simulated 2D drops bounces in this build</b> (St = {:?}, β = {:?}: \
             the centre of mass never moves upward, restored energy 0), unlike the paper's St = 0.25 bounce \
             (its Fig. 10); the simulated restored-energy curves lie at zero.",
            demo_sim::STOKES_2D,
            demo_sim::BETAS_2D
        );
    } else {
        let bouncing: Vec<String> = sims
            .iter()
            .filter(|r| r.case.scene == "bounce-2d" && r.summary.bounced)
            .map(|r| format!("{} (restored energy {:.1e})", r.case.name, r.summary.restored_energy_ratio))
            .collect();
        let _ = write!(
            s,
            " {bounces_2d} of the {total_2d} simulated 2D drops bounce: {} (2 mm discs, cylinder lubrication; \
             the paper's 2D figure: St = 0.25 bounces, St = 2 dissipates everything).",
            bouncing.join(", ")
        );
    }
    s
}

/// The sweep stage's sentence.
fn sweep_detail(swept: &SweepResult) -> String {
    let c = &swept.collected;
    let rows: Vec<String> = c
        .rows
        .iter()
        .map(|r| {
            let f = |k: &str| r.summary.get(k).cloned().unwrap_or(serde_json::Value::Null);
            format!(
                "U = {} m/s: {} ejected, {}",
                f("impact_speed_m_s"),
                f("ejected_count"),
                if r.splashed() == Some(true) { "splashed" } else { "no splash" }
            )
        })
        .collect();
    format!(
        "the sweep mechanism (<code>splashlab::sweep</code> plan, run, collect) over impact speed {:?} m/s for \
         the small wet drop (wet-3d, {} mm, 10 t₀, seed 1): {} of {} cases finished; {}. \
         <code>inputs/sweep/</code> (sweep.toml, manifest.json, results.csv, cases/); its points are on the \
         state diagram.",
        demo_sim::SWEEP_SPEEDS_M_S,
        demo_sim::DROP_3D_DIAMETER_M * 1e3,
        c.finished,
        c.planned,
        rows.join("; ")
    )
}
