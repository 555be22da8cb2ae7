//! The force laws, one file per law, and the rules that decide the time step from the effects
//! that are on.
//!
//! Built-in effects run inside the simulator's own loops (so an effect that is off costs no pass
//! and no memory): their per-pair and per-particle kernels are here beside their laws
//! (`hertz::touching_force`, `hertz::wall_contact`, `gravity::wall_and_weight`), the passes
//! that apply them in `sim::integrate` (`contacts.rs`, `explicit_drag.rs`). Effects that live in their own module with their own state, such as the
//! capillary bridges, plug in through [`ForceHook`].
//!
//! **2D.** A 2D scene is a monolayer: spheres whose centres move in the x–z plane. Masses, time
//! scales, the Hertz contact and the dry-limit dashpot are the 3D ones (so St, We_p and the contact
//! time mean the same in both), and the packing fraction is the discs' area fraction. Lubrication
//! is the exception: by default (`lubrication_2d = "cylinder"`) discs follow the gap law of two
//! parallel cylinders, whose liquid can leave the gap only in the plane (c ∝ (s + R_l)^(-3/2), see
//! `lubrication.rs`); `lubrication_2d = "sphere"` keeps the 3D law.

pub mod capillary;
pub mod dry_restitution;
pub mod gravity;
pub mod hertz;
pub mod lubrication;

use crate::sim::neighbours::NeighbourList;
use crate::sim::particles::Particles;
use crate::sim::scene::{ResolvedScene, TimeStepLimit};
use nalgebra::Vector3;
use serde::Serialize;

/// The effects a scene may switch on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Effect {
    /// Hertz contacts between particles and with the wall.
    Hertz,
    /// Lubrication drag between particles and with the wall (β μ), solved implicitly.
    Lubrication,
    /// Gravity along −z.
    Gravity,
    /// The dry limit: a Hertzian dashpot giving a constant restitution.
    DryRestitution,
    /// Capillary bridges between surface particles.
    Capillary,
}

impl Effect {
    /// Every effect, in the order they are reported.
    pub const ALL: [Effect; 5] =
        [Effect::Hertz, Effect::Lubrication, Effect::Gravity, Effect::DryRestitution, Effect::Capillary];

    /// The name used in scene files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Effect::Hertz => "hertz",
            Effect::Lubrication => "lubrication",
            Effect::Gravity => "gravity",
            Effect::DryRestitution => "dry_restitution",
            Effect::Capillary => "capillary",
        }
    }

    /// Parse a name.
    pub fn from_name(name: &str) -> Option<Effect> {
        Effect::ALL.iter().copied().find(|e| e.name() == name)
    }

    /// All names, comma-separated (for messages).
    pub fn names() -> String {
        Effect::ALL.iter().map(|e| e.name()).collect::<Vec<_>>().join(", ")
    }
}

/// A force law with its own state, added to the simulator's force loop (the capillary bridges
/// come in this way). Forces must be gathered per particle (each particle sums over
/// its own neighbours) so that results do not depend on the thread count.
pub trait ForceHook: Send + Sync {
    /// The effect's name in outputs.
    fn name(&self) -> &'static str;
    /// The largest surface gap (m) at which it acts; the neighbour list covers it.
    fn range_m(&self) -> f64;
    /// The time-step limit it needs (s), if any.
    fn dt_limit_s(&self) -> Option<f64> {
        None
    }
    /// Called once per step before forces, with the current neighbour list (state updates such as
    /// surface detection or bridge rupture go here).
    fn prepare(&mut self, particles: &Particles, neighbours: &NeighbourList, step: u64);
    /// Add this effect's force on each particle to `force`.
    fn add_forces(&self, particles: &Particles, neighbours: &NeighbourList, force: &mut [Vector3<f64>]);
    /// Potential energy stored by the effect (J), for the energy budget.
    fn energy_j(&self, _particles: &Particles, _neighbours: &NeighbourList) -> f64 {
        0.0
    }
    /// Energy the effect has dissipated so far (J), for the energy budget (the capillary effect:
    /// the surface energy released when a bridge forms).
    fn dissipated_j(&self) -> f64 {
        0.0
    }
    /// Extra timeseries columns (name with unit, value).
    fn columns(&self, _particles: &Particles) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// The surface flags and bridges of a capillary effect (for the escape diagnostic,
    /// `sim::escapes`); None for effects without bridges.
    fn bridge_view(&self) -> Option<BridgeView<'_>> {
        None
    }
}

/// What the capillary effect knows about each particle now.
#[derive(Debug, Clone, Copy)]
pub struct BridgeView<'a> {
    /// Surface flags from the last re-flag.
    pub is_surface: &'a [bool],
    /// The bridges.
    pub bridges: &'a capillary::Bridges,
}

/// The time step from the effects that are on: the Hertz contact time of the smallest particle at
/// the fastest closing speed the scene can reach (pair or wall, whichever is shorter) divided by
/// `numerics.steps_per_contact`. That speed is `numerics.closing_speed_over_impact_speed` times
/// the speed the drop meets the wall at, gravity's gain over its fall included
/// (`sim::overlap_limits::closing_speed_m_s`). Implicit lubrication is listed with the explicit
/// limit it avoids.
pub fn time_step(scene: &ResolvedScene) -> (f64, String, Vec<TimeStepLimit>) {
    let p = &scene.particle;
    let n = &scene.numerics;
    let r = p.min_radius_m();
    let m = crate::physics::sphere_mass_kg(r, p.density_kg_m3);
    let v = crate::sim::overlap_limits::closing_speed_m_s(scene);
    let tc_pair = hertz::contact_time_s(0.5 * m, 0.5 * r, p.youngs_modulus_pa, v);
    let tc_wall = hertz::contact_time_s(m, r, p.youngs_modulus_pa, v);
    let tc = tc_pair.min(tc_wall);
    let mut limits = vec![TimeStepLimit {
        effect: "hertz".into(),
        dt_s: tc / n.steps_per_contact,
        note: format!(
            "contact time {:.4e} s (smallest particle, closing at {:.3} m/s) / {} steps",
            tc, v, n.steps_per_contact
        ),
    }];
    if scene.has(Effect::Lubrication) {
        // Forward Euler needs dt < m / (Z c) with c the pair's dashpot at contact (MODEL.md).
        let at_contact = lubrication::Law::pair(
            scene.lubrication_geometry,
            scene.liquid.viscosity_pa_s,
            0.5 * r,
            p.roughness_over_radius,
            n.lubrication_cutoff_over_radius,
        )
        .coefficient(0.0);
        let explicit = m / (crate::physics::CLOSE_NEIGHBOURS * at_contact);
        limits.push(TimeStepLimit {
            effect: "lubrication".into(),
            dt_s: f64::INFINITY,
            note: format!("implicit: no limit (an explicit scheme would need dt < {explicit:.4e} s)"),
        });
    }
    if scene.has(Effect::DryRestitution) {
        limits.push(TimeStepLimit {
            effect: "dry_restitution".into(),
            dt_s: f64::INFINITY,
            note: "the dashpot is resolved by the contact's own step".into(),
        });
    }
    if scene.has(Effect::Capillary) {
        limits.push(TimeStepLimit {
            effect: "capillary".into(),
            dt_s: f64::INFINITY,
            note: "explicit; a bridge is softer than the Hertz contact it pulls against".into(),
        });
    }
    let best = limits.iter().min_by(|a, b| a.dt_s.total_cmp(&b.dt_s)).expect("hertz is always listed");
    (best.dt_s, best.effect.clone(), limits)
}

/// The bound dt·Z·c/m of the drag's load on a particle held by [`crate::physics::CLOSE_NEIGHBOURS`]
/// lubricated pairs at contact (the smallest particle, the scene's step): the ratio of the drag
/// to the inertia in the solve's matrix M + dt C.
pub fn drag_load_at_contact(scene: &ResolvedScene) -> f64 {
    let p = &scene.particle;
    let r = p.min_radius_m();
    let m = crate::physics::sphere_mass_kg(r, p.density_kg_m3);
    let at_contact = lubrication::Law::pair(
        scene.lubrication_geometry,
        scene.liquid.viscosity_pa_s,
        0.5 * r,
        p.roughness_over_radius,
        scene.numerics.lubrication_cutoff_over_radius,
    )
    .coefficient(0.0);
    scene.dt_s * crate::physics::CLOSE_NEIGHBOURS * at_contact / m
}

/// The plug-in effects a scene needs, built for its particles: the capillary bridges when
/// `scene.has(Effect::Capillary)` (σ > 0 and the effects call for it). Without it nothing is
/// built: no surface detection runs and no bridge state exists.
pub fn hooks_for(scene: &ResolvedScene, particles: &Particles) -> Vec<Box<dyn ForceHook>> {
    let mut hooks: Vec<Box<dyn ForceHook>> = Vec::new();
    if scene.has(Effect::Capillary) && scene.liquid.surface_tension_n_m > 0.0 {
        hooks.push(Box::new(capillary::CapillaryHook::for_scene(scene, particles)));
    }
    hooks
}
