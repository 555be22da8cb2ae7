//! What runs one case of a sweep.

use crate::config::Override;
use crate::error::Result;
use crate::sweep::onset::WeberKnob;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Which model runs the cases of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// The particle simulator (`splashlab simulate`).
    #[default]
    Simulate,
    /// A cheap stand-in with a known splash onset ([`crate::sweep::synthetic`]), for testing
    /// sweeps, clusters and the calibration loop in milliseconds.
    Synthetic,
}

/// The physical scales of a scene that turn a particle Weber number into an impact speed or a
/// surface tension: We_p = ρ_p r_p U² / σ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactScales {
    /// Particle density ρ_p (kg/m³).
    pub density_kg_m3: f64,
    /// Particle radius r_p (m).
    pub radius_m: f64,
    /// Impact speed U (m/s).
    pub speed_m_s: f64,
    /// Surface tension σ (N/m).
    pub surface_tension_n_m: f64,
    /// Liquid viscosity μ (Pa·s).
    pub viscosity_pa_s: f64,
}

impl ImpactScales {
    /// The particle Weber number of these scales.
    pub fn we_p(&self) -> f64 {
        crate::physics::particle_weber(
            self.density_kg_m3,
            self.radius_m,
            self.speed_m_s,
            self.surface_tension_n_m,
        )
    }

    /// The Stokes number St = (2/9) ρ_p r_p U / μ (infinite without viscosity).
    pub fn stokes(&self) -> f64 {
        crate::physics::stokes(self.density_kg_m3, self.radius_m, self.speed_m_s, self.viscosity_pa_s)
    }
}

/// Runs one case: a base scene with overrides, its output in a folder.
///
/// `Sync` because a sweep runs its cases on all cores at once.
pub trait CaseRunner: Sync {
    /// Check that the scene with these overrides is valid (every path names a field, every value
    /// passes the scene's checks) without running anything. Bad input is an [`crate::Error::Input`].
    fn validate(&self, scene: &Path, overrides: &[Override]) -> Result<()>;

    /// Run the case, writing at least `summary.json` into `out_dir` (which exists and is empty).
    fn run(&self, scene: &Path, overrides: &[Override], out_dir: &Path) -> Result<()>;

    /// The scene's impact scales, for setting We_p through the speed or σ.
    fn impact_scales(&self, scene: &Path, overrides: &[Override]) -> Result<ImpactScales>;

    /// The scene field that sets the speed or the surface tension, if the model has one.
    fn knob_path(&self, knob: WeberKnob) -> Option<String>;

    /// The scene field that takes the seed.
    fn seed_path(&self) -> &'static str;

    /// Fields the scene or the overrides give under an old name, one sentence each naming the
    /// new name (they load all the same); none when the model has no renamed fields.
    fn old_names(&self, _scene: &Path, _overrides: &[Override]) -> Vec<String> {
        vec![]
    }
}

/// The runner for a model.
pub fn runner_for(model: Model) -> Box<dyn CaseRunner> {
    match model {
        Model::Simulate => Box::new(crate::sweep::sim_runner::SimRunner),
        Model::Synthetic => Box::new(crate::sweep::synthetic::SyntheticRunner),
    }
}
