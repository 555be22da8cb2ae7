//! A synthetic stand-in for the simulator with a known splash onset.
//!
//! Sweeps, clusters and the calibration loop must be testable in milliseconds, and the
//! calibration needs an objective whose answer is known. This model draws "splashed" with a
//! probability that rises logistically through a known onset
//!
//! ```text
//! We*(α, s_c, St) = k α √(s_c / 0.3) (1 + q s_c / St)
//! P(splash) = 1 / (1 + exp(−(We_p − We*) / w))
//! ```
//!
//! with the outcome drawn from the case's seed and its We_p (ChaCha8), so a fixed seed gives a
//! fixed outcome, and runs at different We_p are independent (as chaotic impacts are), which the
//! logistic fit's interval assumes. The onset grows with the bridge strength α and reach s_c, and with viscosity, which
//! is the shape the paper describes; the default k = 5, q = 10 are not the paper's numbers, so that
//! a calibration that lands on the right α (14 / 5 = 2.8 at s_c = 0.3, St → ∞) shows the loop
//! works rather than that it was tuned.
//!
//! A scene for it is a small TOML file ([`SyntheticScene`]) with the tables and field names of the
//! simulator's scenes (`particle.radius_m`, `drop.impact_speed_m_s`, `run.seed`, ...).

use crate::config::{self, Checker, Override};
use crate::error::{Error, Result};
use crate::sweep::onset::WeberKnob;
use crate::sweep::runner::{CaseRunner, ImpactScales};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A scene of the synthetic model, in the simulator's tables and field names (`particle`,
/// `liquid`, `drop`, `capillary`, `run`), so that one sweep file's paths mean the same for both.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticScene {
    /// The particles.
    pub particle: SyntheticParticle,
    /// The liquid.
    pub liquid: SyntheticLiquid,
    /// The impact.
    pub drop: SyntheticDrop,
    /// Capillary parameters, named as in the simulator's scenes.
    pub capillary: SyntheticCapillary,
    /// The seed.
    pub run: SyntheticRun,
    /// The model's own constants.
    #[serde(default)]
    pub model: SyntheticConstants,
    /// Fields read under an old name ([`RENAMED_FIELDS`]), one sentence each.
    #[serde(skip)]
    pub notes: Vec<String>,
}

/// Particles of a synthetic scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticParticle {
    /// Particle density (kg/m³).
    pub density_kg_m3: f64,
    /// Particle radius (m).
    pub radius_m: f64,
}

/// Liquid of a synthetic scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticLiquid {
    /// Surface tension (N/m).
    pub surface_tension_n_m: f64,
    /// Viscosity (Pa·s); 0 for the inviscid limit.
    pub viscosity_pa_s: f64,
}

/// The impact of a synthetic scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticDrop {
    /// Impact speed (m/s).
    pub impact_speed_m_s: f64,
}

/// The run of a synthetic scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticRun {
    /// Seed of the outcome draw.
    pub seed: u64,
}

/// Fields of the synthetic scene that had another name (an `[impact]` table and a top-level
/// seed): files and overrides with the old names still load, with a note.
pub const RENAMED_FIELDS: &[config::Renamed] = &[
    config::Renamed { old: "impact.density_kg_m3", new: "particle.density_kg_m3" },
    config::Renamed { old: "impact.radius_m", new: "particle.radius_m" },
    config::Renamed { old: "impact.speed_m_s", new: "drop.impact_speed_m_s" },
    config::Renamed { old: "impact.surface_tension_n_m", new: "liquid.surface_tension_n_m" },
    config::Renamed { old: "impact.viscosity_pa_s", new: "liquid.viscosity_pa_s" },
    config::Renamed { old: "seed", new: "run.seed" },
];

/// Capillary parameters of a synthetic scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SyntheticCapillary {
    /// Bridge strength α.
    pub alpha: f64,
    /// Bridge rupture distance s_c / r_p.
    pub s_c_over_r: f64,
}

/// Constants of the synthetic onset law.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SyntheticConstants {
    /// k in We* = k α √(s_c/0.3) (1 + q s_c/St).
    pub onset_coefficient: f64,
    /// q, the viscous rise of the onset.
    pub stokes_coefficient: f64,
    /// Logistic width w in We_p.
    pub width: f64,
    /// Wall time each case sleeps (s), so tests can kill a run midway.
    pub delay_s: f64,
    /// Make every case fail (testing failure records).
    pub fail: bool,
    /// Append a line `seed impact_speed_m_s alpha` to this file at every run of a case (tests count
    /// how often each case ran).
    pub run_log: Option<std::path::PathBuf>,
}

impl Default for SyntheticConstants {
    fn default() -> Self {
        SyntheticConstants {
            onset_coefficient: 5.0,
            stokes_coefficient: 10.0,
            width: 1.0,
            delay_s: 0.0,
            fail: false,
            run_log: None,
        }
    }
}

impl SyntheticScene {
    /// Read and check a scene with overrides.
    pub fn load(path: &Path, overrides: &[Override]) -> Result<Self> {
        let (mut s, notes): (SyntheticScene, _) = config::load_renamed(path, overrides, RENAMED_FIELDS)?;
        s.notes = notes;
        let c = Checker::new(path);
        c.positive("particle.density_kg_m3", s.particle.density_kg_m3)?;
        c.positive("particle.radius_m", s.particle.radius_m)?;
        c.positive("drop.impact_speed_m_s", s.drop.impact_speed_m_s)?;
        c.positive("liquid.surface_tension_n_m", s.liquid.surface_tension_n_m)?;
        c.non_negative("liquid.viscosity_pa_s", s.liquid.viscosity_pa_s)?;
        c.positive("capillary.alpha", s.capillary.alpha)?;
        c.positive("capillary.s_c_over_r", s.capillary.s_c_over_r)?;
        c.positive("model.onset_coefficient", s.model.onset_coefficient)?;
        c.non_negative("model.stokes_coefficient", s.model.stokes_coefficient)?;
        c.positive("model.width", s.model.width)?;
        c.within("model.delay_s", s.model.delay_s, 0.0, 60.0)?;
        Ok(s)
    }

    /// The scene's impact scales.
    pub fn scales(&self) -> ImpactScales {
        ImpactScales {
            density_kg_m3: self.particle.density_kg_m3,
            radius_m: self.particle.radius_m,
            speed_m_s: self.drop.impact_speed_m_s,
            surface_tension_n_m: self.liquid.surface_tension_n_m,
            viscosity_pa_s: self.liquid.viscosity_pa_s,
        }
    }

    /// The model's true onset We* for this scene.
    pub fn onset_we_p(&self) -> f64 {
        onset_we_p(&self.model, self.capillary.alpha, self.capillary.s_c_over_r, self.scales().stokes())
    }
}

/// We*(α, s_c, St) of the synthetic model.
pub fn onset_we_p(m: &SyntheticConstants, alpha: f64, s_c_over_r: f64, stokes: f64) -> f64 {
    let viscous = if stokes.is_finite() { m.stokes_coefficient * s_c_over_r / stokes } else { 0.0 };
    m.onset_coefficient * alpha * (s_c_over_r / 0.3).sqrt() * (1.0 + viscous)
}

/// Runs [`SyntheticScene`]s.
#[derive(Debug, Clone, Copy, Default)]
pub struct SyntheticRunner;

impl CaseRunner for SyntheticRunner {
    fn validate(&self, scene: &Path, overrides: &[Override]) -> Result<()> {
        SyntheticScene::load(scene, overrides).map(|_| ())
    }

    fn run(&self, scene: &Path, overrides: &[Override], out_dir: &Path) -> Result<()> {
        let s = SyntheticScene::load(scene, overrides)?;
        if let Some(log) = &s.model.run_log {
            use std::io::Write;
            let line = format!("{} {} {}\n", s.run.seed, s.drop.impact_speed_m_s, s.capillary.alpha);
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(log)
                .and_then(|mut f| f.write_all(line.as_bytes()))
                .map_err(|e| Error::write(log, e))?;
        }
        if s.model.delay_s > 0.0 {
            std::thread::sleep(std::time::Duration::from_secs_f64(s.model.delay_s));
        }
        if s.model.fail {
            return Err(Error::Failed(format!("synthetic case with seed {} asked to fail", s.run.seed)));
        }
        let scales = s.scales();
        let we = scales.we_p();
        let onset = s.onset_we_p();
        let p = 1.0 / (1.0 + (-(we - onset) / s.model.width).exp());
        // The draw depends on the seed and We_p only, not on α or s_c: moving α moves the
        // probability past a fixed draw, so the calibration's objective is monotone in α.
        let u: f64 = ChaCha8Rng::seed_from_u64(s.run.seed ^ we.to_bits().rotate_left(17)).random();
        let splashed = u < p;
        let summary = serde_json::json!({
            "model": "synthetic",
            "particle_weber": we,
            "stokes": scales.stokes(),
            "onset_we_p_true": onset,
            "splash_probability": p,
            "splashed": splashed,
            "ejected_count": if splashed { 1 + ((p - u) * 10.0) as u64 } else { 0 },
            "bounced": false,
            "wall_time_s": s.model.delay_s,
        });
        // A plain write: the sweep stages the case folder and moves it into place whole, and a
        // test model's output needs no fsync.
        let path = out_dir.join("summary.json");
        std::fs::write(&path, format!("{summary:#}\n")).map_err(|e| Error::write(&path, e))
    }

    fn impact_scales(&self, scene: &Path, overrides: &[Override]) -> Result<ImpactScales> {
        Ok(SyntheticScene::load(scene, overrides)?.scales())
    }

    fn seed_path(&self) -> &'static str {
        "run.seed"
    }

    fn old_names(&self, scene: &Path, overrides: &[Override]) -> Vec<String> {
        SyntheticScene::load(scene, overrides).map(|s| s.notes).unwrap_or_default()
    }

    fn knob_path(&self, knob: WeberKnob) -> Option<String> {
        Some(match knob {
            WeberKnob::Speed => "drop.impact_speed_m_s".into(),
            WeberKnob::SurfaceTension => "liquid.surface_tension_n_m".into(),
        })
    }
}

/// The text of a synthetic scene with the given impact, for tests and examples.
pub fn example_scene_text(speed_m_s: f64, viscosity_pa_s: f64, alpha: f64, s_c_over_r: f64) -> String {
    format!(
        "# Synthetic stand-in scene (see splashlab::sweep::synthetic): P2-like particles.\n\
         [particle]\ndensity_kg_m3 = 3840.0\nradius_m = 138e-6\n\n\
         [liquid]\nsurface_tension_n_m = 0.072\nviscosity_pa_s = {viscosity_pa_s:?}\n\n\
         [drop]\nimpact_speed_m_s = {speed_m_s:?}\n\n\
         [capillary]\nalpha = {alpha:?}\ns_c_over_r = {s_c_over_r:?}\n\n[run]\nseed = 1\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn onset_has_the_documented_answer() {
        let m = SyntheticConstants::default();
        assert!((onset_we_p(&m, 2.8, 0.3, f64::INFINITY) - 14.0).abs() < 1e-12);
        assert!((onset_we_p(&m, 2.8, 0.3, 5.0) - 14.0 * 1.6).abs() < 1e-12);
    }

    #[test]
    fn the_old_impact_table_and_seed_load_with_notes_naming_the_new_fields() {
        let tmp = tempfile::tempdir().unwrap();
        let old = tmp.path().join("old.toml");
        std::fs::write(
            &old,
            "seed = 3\n[impact]\ndensity_kg_m3 = 3840.0\nradius_m = 138e-6\nspeed_m_s = 1.5\n\
             surface_tension_n_m = 0.072\nviscosity_pa_s = 0.0\n[capillary]\nalpha = 2.9\ns_c_over_r = 0.3\n",
        )
        .unwrap();
        let s = SyntheticScene::load(&old, &[Override::parse("impact.speed_m_s=2").unwrap()]).unwrap();
        assert_eq!((s.run.seed, s.drop.impact_speed_m_s, s.particle.radius_m), (3, 2.0, 138e-6));
        assert_eq!(s.notes.len(), 7, "{:?}", s.notes);
        assert!(s
            .notes
            .iter()
            .any(|n| n.contains("impact.speed_m_s is an old name: read as drop.impact_speed_m_s")));
        let new = tmp.path().join("new.toml");
        std::fs::write(&new, example_scene_text(1.5, 0.0, 2.9, 0.3)).unwrap();
        assert!(SyntheticScene::load(&new, &[]).unwrap().notes.is_empty());
    }

    #[test]
    fn splash_frequency_follows_the_logistic() {
        let tmp = tempfile::tempdir().unwrap();
        let scene = tmp.path().join("s.toml");
        std::fs::write(&scene, example_scene_text(1.0, 0.0, 2.8, 0.3)).unwrap();
        let scales = SyntheticScene::load(&scene, &[]).unwrap().scales();
        // Choose the speed that puts We_p at the onset: P = 1/2.
        let speed = (14.0 * scales.surface_tension_n_m / (scales.density_kg_m3 * scales.radius_m)).sqrt();
        let mut splashes = 0;
        let n = 400;
        for seed in 0..n {
            let out = tmp.path().join(format!("c{seed}"));
            std::fs::create_dir(&out).unwrap();
            let o = vec![
                Override::parse(&format!("drop.impact_speed_m_s={speed}")).unwrap(),
                Override::parse(&format!("run.seed={seed}")).unwrap(),
            ];
            SyntheticRunner.run(&scene, &o, &out).unwrap();
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
            assert!((v["particle_weber"].as_f64().unwrap() - 14.0).abs() < 1e-9);
            splashes += v["splashed"].as_bool().unwrap() as u32;
        }
        // Binomial(400, 1/2): 3.5 standard deviations is ±35.
        assert!((165..=235).contains(&splashes), "{splashes} of {n}");
    }
}
