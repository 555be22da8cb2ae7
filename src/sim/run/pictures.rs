//! PNG pictures of a run at chosen times.

use crate::error::{Error, Result};
use crate::sim::particles::Particles;
use crate::sim::render;
use crate::sim::run::Outcome;
use crate::sim::scene::ResolvedScene;
use std::path::Path;

/// A recorded state for a PNG picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureState {
    /// Time (s).
    pub time_s: f64,
    /// Centres (m).
    pub positions: Vec<[f64; 3]>,
    /// Velocities (m/s).
    pub velocities: Vec<[f64; 3]>,
}

/// Write the run's pictures as `dir/t_<t/t0>.png` (coloured by vertical velocity, clipped at
/// ±0.1 U₀, one view box for all so they compare); nothing when none were asked for.
pub fn write_pictures(scene: &ResolvedScene, outcome: &Outcome, dir: &Path) -> Result<()> {
    if outcome.pictures.is_empty() {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let dims = scene.dimensions as usize;
    let radii = &outcome.particles.radius_m;
    // One box around every picture's particles (and the wall).
    let vertical = render::VERTICAL_AXIS;
    let mut b = [f64::INFINITY, f64::NEG_INFINITY, 0.0_f64, f64::NEG_INFINITY];
    for p in &outcome.pictures {
        for (x, r) in p.positions.iter().zip(radii) {
            b[0] = b[0].min(x[0] - r);
            b[1] = b[1].max(x[0] + r);
            b[2] = b[2].min(x[vertical] - r);
            b[3] = b[3].max(x[vertical] + r);
        }
    }
    let margin = 0.05 * (b[1] - b[0]).max(b[3] - b[2]);
    let style = render::SnapshotStyle {
        view_box_m: Some([b[0] - margin, b[1] + margin, b[2] - margin, b[3] + margin]),
        ..render::SnapshotStyle::default()
    };
    for p in &outcome.pictures {
        let label = format!("t/t0 = {:.2}", p.time_s / scene.t0_s);
        let input = render::SnapshotInput {
            positions: &p.positions,
            radii,
            velocities: &p.velocities,
            dimensions: dims,
            impact_speed_m_s: scene.drop.impact_speed_m_s,
            wall_height_m: Some(0.0),
            label: &label,
        };
        let img = render::render_snapshot(&input, &style);
        render::write_png(&dir.join(format!("t_{:08.3}.png", p.time_s / scene.t0_s)), &img)?;
    }
    Ok(())
}

pub(super) fn xyz_of(p: &Particles) -> Vec<[f64; 3]> {
    p.position_m.iter().map(|v| [v.x, v.y, v.z]).collect()
}
