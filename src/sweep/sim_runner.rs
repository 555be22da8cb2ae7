//! The particle simulator as a sweep's case runner.

use crate::config::Override;
use crate::error::Result;
use crate::materials::Materials;
use crate::sim::run::{run_scene_into, RunOptions};
use crate::sim::scene;
use crate::sweep::onset::WeberKnob;
use crate::sweep::runner::{CaseRunner, ImpactScales};
use std::path::Path;

/// Runs scenes through the particle simulator (`sim::run_scene_file`), one thread per case:
/// a sweep already runs one case per core, so nesting the simulator's own threads would only
/// oversubscribe them.
#[derive(Debug, Clone, Copy, Default)]
pub struct SimRunner;

impl CaseRunner for SimRunner {
    fn validate(&self, scene_path: &Path, overrides: &[Override]) -> Result<()> {
        scene::load_scene(scene_path, overrides, &Materials::builtin()).map(|_| ())
    }

    fn run(&self, scene_path: &Path, overrides: &[Override], out_dir: &Path) -> Result<()> {
        let options = RunOptions { threads: Some(1), ..Default::default() };
        // The sweep stages the case folder itself: write into it directly.
        let scene = scene::load_scene(scene_path, overrides, &Materials::builtin())?;
        run_scene_into(&scene, out_dir, &options).map(|_| ())
    }

    fn impact_scales(&self, scene_path: &Path, overrides: &[Override]) -> Result<ImpactScales> {
        let s = scene::load_scene(scene_path, overrides, &Materials::builtin())?;
        Ok(ImpactScales {
            density_kg_m3: s.particle.density_kg_m3,
            radius_m: s.particle.radius_m,
            speed_m_s: s.drop.impact_speed_m_s,
            surface_tension_n_m: s.liquid.surface_tension_n_m,
            viscosity_pa_s: s.liquid.viscosity_pa_s,
        })
    }

    fn seed_path(&self) -> &'static str {
        "run.seed"
    }

    fn old_names(&self, scene_path: &Path, overrides: &[Override]) -> Vec<String> {
        scene::load_scene(scene_path, overrides, &Materials::builtin()).map(|s| s.notes).unwrap_or_default()
    }

    fn knob_path(&self, knob: WeberKnob) -> Option<String> {
        Some(match knob {
            WeberKnob::Speed => "drop.impact_speed_m_s".into(),
            WeberKnob::SurfaceTension => "liquid.surface_tension_n_m".into(),
        })
    }
}
