//! `splashlab check`: validate a scene and print it resolved.

use super::scene_kind::{self, SceneKind};
use crate::cli::CheckArgs;
use splashlab::config::Override;
use splashlab::materials::Materials;
use splashlab::sim::feasibility::Estimate;
use splashlab::sim::overlap_limits::{beyond_hertz_range, HERTZ_RANGE_OVERLAP_OVER_RADIUS};
use splashlab::sim::scene::load_scene;

pub fn run(a: CheckArgs) -> anyhow::Result<()> {
    let mut overrides = a.set.iter().map(|s| Override::parse(s)).collect::<splashlab::Result<Vec<_>>>()?;
    if a.allow_huge {
        overrides.push(Override::parse("run.allow_huge=true")?);
    }
    let materials = Materials::with_user_file(a.materials.as_deref())?;
    let scene = load_scene(&a.scene, &overrides, &materials)
        .map_err(|e| scene_kind::explain(e.into(), &a.scene, SceneKind::Simulation))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&scene)?);
    } else {
        print!("{}", scene.describe());
    }
    for note in &scene.notes {
        eprintln!("warning: {}", super::naming_flags_in(note));
    }
    let overlap = Estimate::of(&scene).peak_overlap_over_radius;
    if beyond_hertz_range(overlap) {
        eprintln!(
            "warning: contacts will overlap up to {:.0} % of a radius at the closing speed, beyond the {:.0} % up \
             to which the Hertz law holds: the run extrapolates the contact law (a lower speed or a stiffer \
             particle.youngs_modulus_pa keeps it in range)",
            100.0 * overlap,
            100.0 * HERTZ_RANGE_OVERLAP_OVER_RADIUS
        );
    }
    Ok(())
}
