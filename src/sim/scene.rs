//! Scene files: what a simulation holds, read from TOML, checked field by field, and resolved into
//! a [`ResolvedScene`] with the materials filled in, the effects decided and the time step chosen.
//!
//! ```toml
//! dimensions = 3                 # 2 (discs in a plane) or 3
//! effects = "auto"               # or a list: ["hertz", "lubrication", "gravity", ...]
//! gravity_m_s2 = 9.80665
//! [particle]
//! name = "P2"                    # from the materials, or give radius_m, density_kg_m3, youngs_modulus_pa
//! [liquid]                       # leave the table out for a dry drop
//! name = "glycerol-85wt"         # or viscosity_pa_s (or stokes), surface_tension_n_m, density_kg_m3
//! [drop]
//! shape = "sphere"               # sphere | syringe | disc | single
//! diameter_m = 4.7e-3            # or particle_count
//! packing_fraction = 0.59
//! impact_speed_m_s = 1.0
//! [run]
//! duration_t0 = 60               # in t0 = r_p / U0, or duration_s
//! [numerics]                     # optional: every field has a default
//! preset = "default"             # fast | default | precise (measured error and cost: docs/numerics.md)
//! ```
//! Every table and field is listed in the structs below with its meaning, unit and default.

use crate::config::{self, Checker, Override};
use crate::error::Result;
use crate::materials::{Materials, Origin};
use crate::physics::{self, ImpactNumbers};
use crate::sim::effects::capillary::BridgeReform;
use crate::sim::effects::lubrication::Geometry;
use crate::sim::effects::{self, Effect};
use crate::sim::numerics::{Numerics, NumericsFile};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A scene file as written (before materials and defaults are resolved).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// 2 (discs whose centres move in the x–z plane) or 3.
    #[serde(default = "default_dimensions")]
    pub dimensions: u32,
    /// 2D only: the lubrication gap law of the discs, `"cylinder"` (default: the 2D flow between
    /// parallel cylinders, c ∝ (s + R_l)^(-3/2)) or `"sphere"` (the paper's 3D law); see
    /// `sim::effects::lubrication`.
    #[serde(default)]
    pub lubrication_2d: Option<Geometry>,
    /// `"auto"` (derive from the physical inputs) or a list of effect names.
    #[serde(default)]
    pub effects: EffectsChoice,
    /// Gravitational acceleration (m/s², pointing down −z); 0 switches gravity off under `auto`.
    #[serde(default = "default_gravity")]
    pub gravity_m_s2: f64,
    /// The particles.
    pub particle: ParticleSpec,
    /// The suspending liquid; absent for a dry drop.
    #[serde(default)]
    pub liquid: Option<LiquidSpec>,
    /// The drop's shape, size, packing and speed.
    pub drop: DropSpec,
    /// The wall the drop hits (the plane z = 0).
    #[serde(default)]
    pub wall: WallSpec,
    /// The dry limit's collisions.
    #[serde(default)]
    pub dry_limit: DryLimitSpec,
    /// Capillary bridges and surface detection (used by the capillary effect).
    #[serde(default)]
    pub capillary: CapillarySpec,
    /// Numerical settings: a preset and/or fields (see [`NumericsFile`]).
    #[serde(default)]
    pub numerics: NumericsFile,
    /// Duration, outputs and seed.
    #[serde(default)]
    pub run: RunSpec,
}

fn default_dimensions() -> u32 {
    3
}
fn default_gravity() -> f64 {
    physics::STANDARD_GRAVITY_M_S2
}

/// `effects = "auto"` or `effects = ["hertz", ...]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum EffectsChoice {
    /// A word; only `auto` is accepted.
    Word(String),
    /// Effect names.
    List(Vec<String>),
}

impl Default for EffectsChoice {
    fn default() -> Self {
        EffectsChoice::Word("auto".into())
    }
}

/// The particle type: a name from the materials, numbers given directly, or a name with some of
/// its numbers replaced.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    /// Name in the materials (P1, P2, P3 or a user's own).
    pub name: Option<String>,
    /// Mean radius r_p (m).
    pub radius_m: Option<f64>,
    /// Standard spread of the radius (m); radii are drawn from a normal law cut at ±2 spreads.
    pub radius_spread_m: Option<f64>,
    /// Density ρ_p (kg/m³).
    pub density_kg_m3: Option<f64>,
    /// Young's modulus E of the contact law (Pa); default the material's simulation modulus.
    pub youngs_modulus_pa: Option<f64>,
    /// Roughness length R_l / r_p (the paper: 0.01).
    #[serde(default = "default_roughness")]
    pub roughness_over_radius: f64,
}

fn default_roughness() -> f64 {
    physics::PAPER_ROUGHNESS_OVER_RADIUS
}

/// The liquid: a name from the materials and/or numbers.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiquidSpec {
    /// Name in the materials (water, glycerol-85wt, silicone-oil-1055, ...).
    pub name: Option<String>,
    /// Dynamic viscosity μ (Pa·s).
    pub viscosity_pa_s: Option<f64>,
    /// Instead of the viscosity: the Stokes number (2/9) ρ_p r_p U / μ to reach at the drop speed.
    pub stokes: Option<f64>,
    /// Surface tension σ (N/m).
    pub surface_tension_n_m: Option<f64>,
    /// Density ρ_l (kg/m³), for the drop's mean density.
    pub density_kg_m3: Option<f64>,
}

/// The shapes a drop may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// A sphere of diameter `diameter_m` (3D).
    Sphere,
    /// The paper's syringe drop: a round bottom and a cylinder of diameter `diameter_m` (4.7 mm)
    /// under a conical pinch-off tip (3D).
    Syringe,
    /// A disc of diameter `diameter_m` in the x–z plane (2D).
    Disc,
    /// One particle (restitution experiments).
    Single,
}

impl Shape {
    /// The shape in words, as `check` prints it.
    pub fn describe(self) -> &'static str {
        match self {
            Shape::Sphere => "a sphere",
            Shape::Syringe => "a syringe drop (round bottom, cylinder, pinch-off tip)",
            Shape::Disc => "a disc",
            Shape::Single => "one particle",
        }
    }
}

/// The drop.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DropSpec {
    /// sphere | syringe | disc | single.
    pub shape: Shape,
    /// Diameter (m); give this or `particle_count`.
    pub diameter_m: Option<f64>,
    /// Number of particles; the size then follows from the packing fraction.
    pub particle_count: Option<usize>,
    /// Packing fraction φ (volume fraction in 3D, area fraction in 2D).
    #[serde(default = "default_phi")]
    pub packing_fraction: f64,
    /// Impact speed U₀ (m/s); every particle starts moving down at it.
    pub impact_speed_m_s: f64,
    /// Syringe only: height of the cylinder above the round bottom (m); default the radius.
    pub cylinder_height_m: Option<f64>,
    /// Syringe only: height of the pinch-off cone (m); default the radius.
    pub tip_height_m: Option<f64>,
    /// Gap between the lowest particle and the wall at t = 0, in units of r_p.
    #[serde(default = "default_gap")]
    pub initial_gap_over_radius: f64,
    /// How the particles are packed: `jammed` (the default: compacted until every particle is
    /// held by touching neighbours, the paper's random close packing) or `loose` (placed at
    /// random and only separated, with gaps; below jamming such a drop has no contact network).
    #[serde(default)]
    pub packing: PackingKind,
}

/// How the initial drop is packed (see `sim::packing`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PackingKind {
    /// Compacted to contact: a force-bearing network of touching particles, not compressed.
    #[default]
    Jammed,
    /// Random placement with overlaps removed: gaps everywhere below close packing.
    Loose,
}

fn default_phi() -> f64 {
    0.59
}
fn default_gap() -> f64 {
    0.05
}

/// The wall.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// β ∈ [0, 1]: lubrication with the wall uses the viscosity β μ.
    #[serde(default = "one")]
    pub beta: f64,
}

impl Default for WallSpec {
    fn default() -> Self {
        WallSpec { beta: 1.0 }
    }
}
fn one() -> f64 {
    1.0
}

/// The dry limit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DryLimitSpec {
    /// Constant coefficient of restitution of a collision (the paper: 0.95).
    #[serde(default = "default_restitution")]
    pub restitution: f64,
}

impl Default for DryLimitSpec {
    fn default() -> Self {
        DryLimitSpec { restitution: default_restitution() }
    }
}
fn default_restitution() -> f64 {
    0.95
}

/// Capillary bridges and surface detection, used when σ > 0 and the effects call for capillary
/// (`sim::effects::capillary`, whose docs give the law, the overlap and reform decisions and the
/// energy bookkeeping; `sim::surface` documents the detection).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapillarySpec {
    /// Force amplitude α in F = 2π σ r_p α / (1 + c₁ ŝ + c₂ ŝ²) (the paper's fit: 2.9).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Rupture separation s_c / r_p (the paper's fit: 0.3).
    #[serde(default = "default_sc")]
    pub s_c_over_r: f64,
    /// c₁ of the bridge law (≈ 1.05).
    #[serde(default = "default_c1")]
    pub c1: f64,
    /// c₂ of the bridge law (≈ 2.5).
    #[serde(default = "default_c2")]
    pub c2: f64,
    /// Surface detection: support h of the Wendland C2 kernel of the density field, in mean
    /// radii (default 4; see `sim::surface`).
    #[serde(default = "default_kernel")]
    pub surface_kernel_over_radius: f64,
    /// Surface detection: cut-off on the normalised density gradient g (≈ 0 inside, 1 on a flat
    /// face; see `sim::surface`). Default 0.33, measured on packings against an exact reference.
    #[serde(default = "default_gradient_cutoff")]
    pub surface_gradient_cutoff: f64,
    /// Surface detection: re-flag every this many steps (default 50: a re-flag costs more than 50
    /// steps of bridge forces per particle, and the surface moves a small fraction of r_p in
    /// that time; see `sim::surface`). Not with `bridge_reform = "never"`: then bridges never form
    /// again and the flags of the start are all that is used.
    #[serde(default = "default_surface_interval")]
    pub surface_interval_steps: u64,
    /// Which bridges may form after the start: `within_cutoff` (default: every pair of
    /// neighbouring surface particles closer than s_c is bridged, the paper's rule read as a
    /// state), `on_contact` (only surface particles that touch form a new bridge) or `never`
    /// (only the packed drop's bridges). See `sim::effects::capillary` for what each measured.
    #[serde(default)]
    pub bridge_reform: BridgeReform,
}

fn default_alpha() -> f64 {
    2.9
}
fn default_sc() -> f64 {
    0.3
}
fn default_c1() -> f64 {
    1.05
}
fn default_c2() -> f64 {
    2.5
}
fn default_kernel() -> f64 {
    4.0
}
fn default_gradient_cutoff() -> f64 {
    0.33
}
fn default_surface_interval() -> u64 {
    50
}

impl Default for CapillarySpec {
    fn default() -> Self {
        CapillarySpec {
            alpha: default_alpha(),
            s_c_over_r: default_sc(),
            c1: default_c1(),
            c2: default_c2(),
            surface_kernel_over_radius: default_kernel(),
            surface_gradient_cutoff: default_gradient_cutoff(),
            surface_interval_steps: default_surface_interval(),
            bridge_reform: BridgeReform::default(),
        }
    }
}

/// Duration, output intervals and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Duration in units of t₀ = r_p / U₀ (default 60 when `duration_s` is not given).
    pub duration_t0: Option<f64>,
    /// Duration in seconds (instead of `duration_t0`).
    pub duration_s: Option<f64>,
    /// A timeseries row every this many t₀.
    #[serde(default = "default_output_interval")]
    pub output_interval_t0: f64,
    /// A VTP snapshot every this many t₀ (0: none).
    #[serde(default = "default_snapshot_interval")]
    pub snapshot_interval_t0: f64,
    /// Seed of the packing and the radius draws.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Run a scene larger than this machine seems able to (more memory than it has available,
    /// or more than 30 days of steps at the estimated speed; `sim::feasibility`). The model's
    /// own limits stay.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub allow_huge: bool,
}

fn default_output_interval() -> f64 {
    0.25
}
fn default_snapshot_interval() -> f64 {
    5.0
}
fn default_seed() -> u64 {
    1
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            duration_t0: None,
            duration_s: None,
            output_interval_t0: default_output_interval(),
            snapshot_interval_t0: default_snapshot_interval(),
            seed: default_seed(),
            allow_huge: false,
        }
    }
}

/// The default duration in t₀ when none is given.
pub const DEFAULT_DURATION_T0: f64 = 60.0;

/// Particle properties after the materials are filled in.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedParticle {
    /// Material name, if taken from the materials.
    pub name: Option<String>,
    /// Mean radius (m).
    pub radius_m: f64,
    /// Radius spread (m).
    pub radius_spread_m: f64,
    /// Density (kg/m³).
    pub density_kg_m3: f64,
    /// Contact modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// R_l / r_p.
    pub roughness_over_radius: f64,
}

impl ResolvedParticle {
    /// The smallest radius drawn (the mean less two spreads).
    pub fn min_radius_m(&self) -> f64 {
        self.radius_m - 2.0 * self.radius_spread_m
    }
    /// The largest radius drawn.
    pub fn max_radius_m(&self) -> f64 {
        self.radius_m + 2.0 * self.radius_spread_m
    }
}

/// Liquid properties after the materials are filled in (all zero for a dry drop).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolvedLiquid {
    /// Material name, if taken from the materials.
    pub name: Option<String>,
    /// Whether the scene has a liquid at all.
    pub present: bool,
    /// μ (Pa·s).
    pub viscosity_pa_s: f64,
    /// σ (N/m).
    pub surface_tension_n_m: f64,
    /// ρ_l (kg/m³).
    pub density_kg_m3: f64,
}

/// One effect: on or off, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectDecision {
    /// The effect.
    pub effect: Effect,
    /// Whether it runs.
    pub on: bool,
    /// Why it is on or off.
    pub reason: String,
}

/// A time-step limit from one effect.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeStepLimit {
    /// The effect that sets it (`hertz`, ...).
    pub effect: String,
    /// The limit (s).
    pub dt_s: f64,
    /// How it was found.
    pub note: String,
}

/// A scene ready to run: every value known and checked.
#[derive(Debug, Clone, Serialize)]
pub struct ResolvedScene {
    /// The file it came from.
    pub source: PathBuf,
    /// 2 or 3.
    pub dimensions: u32,
    /// The lubrication gap law: sphere in 3D; cylinder or sphere in 2D.
    pub lubrication_geometry: Geometry,
    /// Particle properties.
    pub particle: ResolvedParticle,
    /// Liquid properties.
    pub liquid: ResolvedLiquid,
    /// The drop as written (diameter may be None when particle_count is given).
    pub drop: DropSpec,
    /// The wall.
    pub wall: WallSpec,
    /// g (m/s²).
    pub gravity_m_s2: f64,
    /// The dry limit.
    pub dry_limit: DryLimitSpec,
    /// Capillary settings, passed through.
    pub capillary: CapillarySpec,
    /// Numerics.
    pub numerics: Numerics,
    /// Every effect with its decision.
    pub effects: Vec<EffectDecision>,
    /// The dimensionless numbers at the drop's speed.
    pub numbers: ImpactNumbers,
    /// t₀ = r_p / U₀ (s).
    pub t0_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Timeseries interval (s).
    pub output_interval_s: f64,
    /// Snapshot interval (s), 0 for none.
    pub snapshot_interval_s: f64,
    /// Seed.
    pub seed: u64,
    /// The time step (s).
    pub dt_s: f64,
    /// The effect whose limit sets dt.
    pub limiting_effect: String,
    /// Every limit considered (implicit ones are listed with what they would have asked).
    pub dt_limits: Vec<TimeStepLimit>,
    /// What the reading noticed without refusing, one sentence each: fields given under an old
    /// name ([`RENAMED_FIELDS`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

impl ResolvedScene {
    /// Whether an effect is on.
    pub fn has(&self, effect: Effect) -> bool {
        self.effects.iter().any(|d| d.effect == effect && d.on)
    }

    /// Names of the effects that are on.
    pub fn effects_on(&self) -> Vec<String> {
        self.effects.iter().filter(|d| d.on).map(|d| d.effect.name().to_string()).collect()
    }

    /// Number of steps of the run.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).ceil() as u64
    }
}

/// Fields of the scene file that had another name: files and overrides that use the old name
/// still load, with a note in [`ResolvedScene::notes`].
pub const RENAMED_FIELDS: &[config::Renamed] =
    &[config::Renamed { old: "drop.speed_m_s", new: "drop.impact_speed_m_s" }];

/// Read, override, check and resolve a scene file.
pub fn load_scene(path: &Path, overrides: &[Override], materials: &Materials) -> Result<ResolvedScene> {
    let text = std::fs::read_to_string(path).map_err(|e| crate::Error::read(path, e))?;
    scene_from_text(path, &text, overrides, materials)
}

/// As [`load_scene`], from text already read from `path`.
pub fn scene_from_text(
    path: &Path,
    text: &str,
    overrides: &[Override],
    materials: &Materials,
) -> Result<ResolvedScene> {
    let (file, notes): (SceneFile, _) = config::from_text_renamed(path, text, overrides, RENAMED_FIELDS)?;
    let mut scene = resolve(path, file, materials)?;
    scene.notes = notes;
    Ok(scene)
}

/// Resolve a parsed scene (exposed so that tests and sweeps can build scenes in memory).
pub fn resolve(path: &Path, s: SceneFile, materials: &Materials) -> Result<ResolvedScene> {
    let c = Checker::new(path);
    if s.dimensions != 2 && s.dimensions != 3 {
        return Err(c.fail("dimensions", format!("expected 2 or 3, got {}", s.dimensions)));
    }
    let lubrication_geometry = match (s.dimensions, s.lubrication_2d) {
        (2, g) => g.unwrap_or(Geometry::Cylinder),
        (_, None) => Geometry::Sphere,
        (_, Some(_)) => {
            return Err(c.fail("lubrication_2d", "is a 2D setting; remove it or set dimensions = 2"));
        }
    };
    c.non_negative("gravity_m_s2", s.gravity_m_s2)?;

    // Particle.
    let base = materials.particle_if_named(
        s.particle.name.as_deref(),
        &Origin::Field { file: path.into(), field: "particle.name".into() },
    )?;
    let need = |field: &str| c.fail(field, "missing: give particle.name or this number");
    let radius_m =
        s.particle.radius_m.or(base.as_ref().map(|p| p.radius_m)).ok_or_else(|| need("particle.radius_m"))?;
    let radius_spread_m =
        s.particle.radius_spread_m.or(base.as_ref().map(|p| p.radius_spread_m)).unwrap_or(0.0);
    let density = s
        .particle
        .density_kg_m3
        .or(base.as_ref().map(|p| p.density_kg_m3))
        .ok_or_else(|| need("particle.density_kg_m3"))?;
    let youngs = s
        .particle
        .youngs_modulus_pa
        .or(base.as_ref().map(|p| p.simulation_youngs_modulus_pa))
        .ok_or_else(|| need("particle.youngs_modulus_pa"))?;
    c.positive("particle.radius_m", radius_m)?;
    c.non_negative("particle.radius_spread_m", radius_spread_m)?;
    if 2.0 * radius_spread_m >= radius_m {
        return Err(c.fail(
            "particle.radius_spread_m",
            "expected less than half the radius (radii are cut at ±2 spreads)",
        ));
    }
    c.positive("particle.density_kg_m3", density)?;
    if density > MOST_DENSITY_KG_M3 {
        return Err(c.fail(
            "particle.density_kg_m3",
            format!("expected at most {MOST_DENSITY_KG_M3:e} kg/m³ (the densest solids are about 2.3e4), got {density:e}"),
        ));
    }
    c.positive("particle.youngs_modulus_pa", youngs)?;
    if youngs > MOST_YOUNGS_MODULUS_PA {
        return Err(c.fail(
            "particle.youngs_modulus_pa",
            format!("expected at most {MOST_YOUNGS_MODULUS_PA:e} Pa (diamond's is 1.2e12), got {youngs:e}"),
        ));
    }
    c.strictly_within("particle.roughness_over_radius", s.particle.roughness_over_radius, 0.0, 1.0)?;
    let particle = ResolvedParticle {
        name: s.particle.name.clone(),
        radius_m,
        radius_spread_m,
        density_kg_m3: density,
        youngs_modulus_pa: youngs,
        roughness_over_radius: s.particle.roughness_over_radius,
    };

    // Drop (needed before the liquid for a Stokes-number viscosity).
    let d = &s.drop;
    c.positive("drop.impact_speed_m_s", d.impact_speed_m_s)?;
    let close = if s.dimensions == 2 { physics::CLOSE_PACKING_2D } else { physics::CLOSE_PACKING_3D };
    c.strictly_within("drop.packing_fraction", d.packing_fraction, 0.0, close)?;
    c.non_negative("drop.initial_gap_over_radius", d.initial_gap_over_radius)?;
    match (d.shape, s.dimensions) {
        (Shape::Disc, 3) => {
            return Err(c.fail("drop.shape", "a disc is a 2D shape; use sphere or syringe, or dimensions = 2"))
        }
        (Shape::Sphere | Shape::Syringe, 2) => {
            return Err(c.fail("drop.shape", "a 2D drop is a disc (or single); use shape = \"disc\""))
        }
        _ => {}
    }
    match (d.shape, d.diameter_m, d.particle_count) {
        (Shape::Single, None, None) | (Shape::Single, None, Some(1)) => {}
        (Shape::Single, _, _) => {
            return Err(c.fail(
                "drop.diameter_m",
                "a single-particle drop takes neither diameter_m nor particle_count",
            ))
        }
        (_, Some(_), Some(_)) => {
            return Err(
                c.fail("drop.particle_count", "give either drop.diameter_m or drop.particle_count, not both")
            )
        }
        (_, None, None) => {
            return Err(c.fail("drop.diameter_m", "missing: give drop.diameter_m or drop.particle_count"))
        }
        (_, Some(dia), None) => {
            c.positive("drop.diameter_m", dia)?;
            if dia < 4.0 * radius_m {
                return Err(c.fail(
                    "drop.diameter_m",
                    format!("expected at least 4 particle radii ({} m)", 4.0 * radius_m),
                ));
            }
        }
        (_, None, Some(n)) => {
            if n < 2 {
                return Err(
                    c.fail("drop.particle_count", "expected at least 2 (use shape = \"single\" for one)")
                );
            }
        }
    }
    if let Some(h) = d.cylinder_height_m {
        c.non_negative("drop.cylinder_height_m", h)?;
    }
    if let Some(h) = d.tip_height_m {
        c.positive("drop.tip_height_m", h)?;
    }
    if d.shape != Shape::Syringe && (d.cylinder_height_m.is_some() || d.tip_height_m.is_some()) {
        return Err(c.fail(
            "drop.tip_height_m",
            "cylinder_height_m and tip_height_m only apply to shape = \"syringe\"",
        ));
    }

    // Liquid.
    let liquid = match &s.liquid {
        None => ResolvedLiquid {
            name: None,
            present: false,
            viscosity_pa_s: 0.0,
            surface_tension_n_m: 0.0,
            density_kg_m3: 0.0,
        },
        Some(l) => {
            let base = materials.liquid_if_named(
                l.name.as_deref(),
                &Origin::Field { file: path.into(), field: "liquid.name".into() },
            )?;
            let viscosity = match (l.viscosity_pa_s, l.stokes) {
                (Some(_), Some(_)) => {
                    return Err(c.fail(
                        "liquid.stokes",
                        "give either liquid.viscosity_pa_s or liquid.stokes, not both",
                    ))
                }
                (Some(v), None) => c.non_negative("liquid.viscosity_pa_s", v)?,
                (None, Some(st)) => {
                    c.positive("liquid.stokes", st)?;
                    2.0 / 9.0 * density * radius_m * d.impact_speed_m_s / st
                }
                (None, None) => base.as_ref().map(|b| b.viscosity_pa_s).ok_or_else(|| {
                    c.fail("liquid.viscosity_pa_s", "missing: give liquid.name, viscosity_pa_s or stokes")
                })?,
            };
            let sigma =
                l.surface_tension_n_m.or(base.as_ref().map(|b| b.surface_tension_n_m)).ok_or_else(|| {
                    c.fail("liquid.surface_tension_n_m", "missing: give liquid.name or this number")
                })?;
            let rho_l = l.density_kg_m3.or(base.as_ref().map(|b| b.density_kg_m3)).unwrap_or(1000.0);
            c.non_negative("liquid.surface_tension_n_m", sigma)?;
            c.positive("liquid.density_kg_m3", rho_l)?;
            if rho_l > MOST_DENSITY_KG_M3 {
                return Err(c.fail(
                    "liquid.density_kg_m3",
                    format!(
                        "expected at most {MOST_DENSITY_KG_M3:e} kg/m³ (mercury's is 1.35e4), got {rho_l:e}"
                    ),
                ));
            }
            ResolvedLiquid {
                name: l.name.clone(),
                present: true,
                viscosity_pa_s: viscosity,
                surface_tension_n_m: sigma,
                density_kg_m3: rho_l,
            }
        }
    };

    c.within("wall.beta", s.wall.beta, 0.0, 1.0)?;
    c.within("dry_limit.restitution", s.dry_limit.restitution, 0.0, 1.0)?;
    if s.dry_limit.restitution < 0.05 {
        return Err(c.fail(
            "dry_limit.restitution",
            "expected at least 0.05 (below that the damping law is ill-conditioned)",
        ));
    }
    let cap = &s.capillary;
    c.non_negative("capillary.alpha", cap.alpha)?;
    c.positive("capillary.s_c_over_r", cap.s_c_over_r)?;
    c.non_negative("capillary.c1", cap.c1)?;
    c.non_negative("capillary.c2", cap.c2)?;
    c.positive("capillary.surface_kernel_over_radius", cap.surface_kernel_over_radius)?;
    c.positive("capillary.surface_gradient_cutoff", cap.surface_gradient_cutoff)?;
    if cap.surface_interval_steps == 0 {
        return Err(c.fail("capillary.surface_interval_steps", "expected at least 1"));
    }

    let numerics = s.numerics.resolve();
    numerics.check(&c)?;

    let t0_s = radius_m / d.impact_speed_m_s;
    let duration_s = match (s.run.duration_t0, s.run.duration_s) {
        (Some(_), Some(_)) => {
            return Err(c.fail("run.duration_s", "give either run.duration_t0 or run.duration_s, not both"))
        }
        (Some(t), None) => c.positive("run.duration_t0", t)? * t0_s,
        (None, Some(t)) => c.positive("run.duration_s", t)?,
        (None, None) => DEFAULT_DURATION_T0 * t0_s,
    };
    let output_interval_s = c.positive("run.output_interval_t0", s.run.output_interval_t0)? * t0_s;
    let snapshot_interval_s = c.non_negative("run.snapshot_interval_t0", s.run.snapshot_interval_t0)? * t0_s;

    let effects = decide_effects(&c, &s.effects, &liquid, s.gravity_m_s2)?;

    let numbers = ImpactNumbers::compute(
        radius_m,
        density,
        liquid.viscosity_pa_s,
        liquid.surface_tension_n_m,
        d.impact_speed_m_s,
        s.wall.beta,
        d.packing_fraction,
        youngs,
    );

    let mut scene = ResolvedScene {
        source: path.to_path_buf(),
        dimensions: s.dimensions,
        lubrication_geometry,
        particle,
        liquid,
        drop: s.drop.clone(),
        wall: s.wall.clone(),
        gravity_m_s2: s.gravity_m_s2,
        dry_limit: s.dry_limit.clone(),
        capillary: s.capillary.clone(),
        numerics,
        effects,
        numbers,
        t0_s,
        duration_s,
        output_interval_s,
        snapshot_interval_s,
        seed: s.run.seed,
        dt_s: 0.0,
        limiting_effect: String::new(),
        dt_limits: vec![],
        notes: vec![],
    };
    let (dt, limiting, limits) = effects::time_step(&scene);
    scene.dt_s = dt;
    scene.limiting_effect = limiting;
    scene.dt_limits = limits;
    let viscosity_field = match &s.liquid {
        Some(l) if l.stokes.is_some() => "liquid.stokes",
        Some(l) if l.viscosity_pa_s.is_none() && l.name.is_some() => "liquid.name",
        _ => "liquid.viscosity_pa_s",
    };
    crate::sim::feasibility::check(&c, &scene, &s.run, viscosity_field)?;
    Ok(scene)
}

/// The densest particle or liquid a scene may have (kg/m³): well above any solid's.
pub const MOST_DENSITY_KG_M3: f64 = 1e5;
/// The stiffest particle a scene may have (Pa): well above diamond's.
pub const MOST_YOUNGS_MODULUS_PA: f64 = 1e13;

fn decide_effects(
    c: &Checker,
    choice: &EffectsChoice,
    liquid: &ResolvedLiquid,
    gravity: f64,
) -> Result<Vec<EffectDecision>> {
    let mu = liquid.viscosity_pa_s;
    let sigma = liquid.surface_tension_n_m;
    let auto = |e: Effect| -> (bool, String) {
        match e {
            Effect::Hertz => (true, "particles touch: always on".into()),
            Effect::DryRestitution if !liquid.present => (true, "no liquid: the dry limit".into()),
            Effect::DryRestitution => (false, "a liquid is present: it dissipates instead".into()),
            Effect::Lubrication if mu > 0.0 => (true, format!("μ = {mu:.4e} Pa·s > 0")),
            Effect::Lubrication if liquid.present => (false, "μ = 0: no viscous drag".into()),
            Effect::Lubrication => (false, "no liquid".into()),
            Effect::Gravity if gravity > 0.0 => (true, format!("g = {gravity} m/s²")),
            Effect::Gravity => (false, "gravity_m_s2 = 0".into()),
            Effect::Capillary if sigma > 0.0 => (true, format!("σ = {sigma:.4e} N/m > 0")),
            Effect::Capillary if liquid.present => (false, "σ = 0: We_p = ∞".into()),
            Effect::Capillary => (false, "no liquid".into()),
        }
    };
    match choice {
        EffectsChoice::Word(w) if w == "auto" => Ok(Effect::ALL
            .iter()
            .map(|&e| {
                let (on, reason) = auto(e);
                EffectDecision { effect: e, on, reason: format!("auto: {reason}") }
            })
            .collect()),
        EffectsChoice::Word(w) => Err(c.fail(
            "effects",
            format!("expected \"auto\" or a list of effects ({}), got \"{w}\"", Effect::names()),
        )),
        EffectsChoice::List(names) => {
            let mut chosen = Vec::new();
            for (i, n) in names.iter().enumerate() {
                let e = Effect::from_name(n).ok_or_else(|| {
                    c.fail(
                        &format!("effects[{i}]"),
                        format!("unknown effect `{n}`; known: {}", Effect::names()),
                    )
                })?;
                if chosen.contains(&e) {
                    return Err(c.fail(&format!("effects[{i}]"), format!("`{n}` is listed twice")));
                }
                let problem = match e {
                    Effect::Lubrication if mu <= 0.0 => Some("lubrication needs liquid.viscosity_pa_s > 0"),
                    Effect::Capillary if sigma <= 0.0 => {
                        Some("capillary needs liquid.surface_tension_n_m > 0")
                    }
                    Effect::Gravity if gravity <= 0.0 => Some("gravity needs gravity_m_s2 > 0"),
                    _ => None,
                };
                if let Some(p) = problem {
                    return Err(c.fail(&format!("effects[{i}]"), p));
                }
                chosen.push(e);
            }
            if !chosen.contains(&Effect::Hertz) {
                return Err(c.fail(
                    "effects",
                    "the list must contain \"hertz\": particles and the wall need a contact law",
                ));
            }
            Ok(Effect::ALL
                .iter()
                .map(|&e| EffectDecision {
                    effect: e,
                    on: chosen.contains(&e),
                    reason: if chosen.contains(&e) {
                        "listed in effects".into()
                    } else {
                        "not listed in effects".into()
                    },
                })
                .collect())
        }
    }
}

impl ResolvedScene {
    /// A human-readable account of the resolved scene (what `splashlab check` prints).
    pub fn describe(&self) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let p = &self.particle;
        let l = &self.liquid;
        let n = &self.numbers;
        let _ = writeln!(o, "scene {}  ({}D)", self.source.display(), self.dimensions);
        if self.dimensions == 2 {
            let law = match self.lubrication_geometry {
                Geometry::Cylinder => "cylinder (2D flow, c ∝ (s + R_l)^-3/2)",
                Geometry::Sphere => "sphere (the 3D law, c ∝ (s + R_l)^-1)",
            };
            let _ = writeln!(o, "  discs      lubrication_2d = {law}");
        }
        let _ = writeln!(
            o,
            "  particle   {}: r_p = {:.1} ± {:.1} µm, ρ_p = {} kg/m³, E = {:.3e} Pa, R_l = {} r_p",
            p.name.as_deref().unwrap_or("(given)"),
            p.radius_m * 1e6,
            p.radius_spread_m * 1e6,
            p.density_kg_m3,
            p.youngs_modulus_pa,
            p.roughness_over_radius
        );
        if l.present {
            let _ = writeln!(
                o,
                "  liquid     {}: μ = {:.4} Pa·s, σ = {} N/m, ρ_l = {} kg/m³",
                l.name.as_deref().unwrap_or("(given)"),
                l.viscosity_pa_s,
                l.surface_tension_n_m,
                l.density_kg_m3
            );
        } else {
            let _ = writeln!(o, "  liquid     none (dry drop)");
        }
        let d = &self.drop;
        let size = match (d.diameter_m, d.particle_count) {
            (Some(dia), _) => format!("diameter {:.3} mm", dia * 1e3),
            (None, Some(c)) => format!("{c} particles"),
            _ => "one particle".into(),
        };
        let _ = writeln!(
            o,
            "  drop       {}, {size}, φ = {}, U₀ = {} m/s, about {} particles",
            d.shape.describe(),
            d.packing_fraction,
            d.impact_speed_m_s,
            crate::sim::packing::expected_count(self)
        );
        let _ = writeln!(o, "  wall       β = {}", self.wall.beta);
        let _ = writeln!(
            o,
            "  numbers    We_p = {:.4}  St = {:.4}  St_w = {:.4}",
            n.particle_weber, n.stokes, n.wall_stokes
        );
        let _ = writeln!(
            o,
            "             bounce bound St ≲ {:.1} (paper, 10φ²/(1−φ)³) or {:.1} (Kozeny–Carman, 10φ/(1−φ)³)",
            n.bounce_bound_stokes_paper, n.bounce_bound_stokes_kozeny_carman
        );
        let _ = writeln!(o, "  effects");
        for e in &self.effects {
            let _ = writeln!(
                o,
                "    {:<16} {:<4} {}",
                e.effect.name(),
                if e.on { "on" } else { "off" },
                e.reason
            );
        }
        let nm = &self.numerics;
        let _ = writeln!(
            o,
            "  numerics   preset {}: {} steps per contact, solver tolerance {:e}, skin {} r_p, lubrication cut-off {} r_p",
            nm.preset.name(),
            nm.steps_per_contact,
            nm.solver_tolerance,
            nm.neighbour_skin_over_radius,
            nm.lubrication_cutoff_over_radius
        );
        if self.has(Effect::Lubrication) {
            let _ = writeln!(
                o,
                "             drag: each pair's own to load {}, corrected to {}, solved above; {} the half kick",
                nm.explicit_drag_limit,
                nm.corrected_drag_limit,
                if nm.drag_after_kick { "after" } else { "before" }
            );
        }
        let _ = writeln!(o, "  time step  dt = {:.4e} s, limited by {}", self.dt_s, self.limiting_effect);
        for lim in &self.dt_limits {
            let _ = writeln!(o, "    {:<16} {:.4e} s  {}", lim.effect, lim.dt_s, lim.note);
        }
        let _ = writeln!(
            o,
            "  run        t₀ = {:.4e} s, duration {:.4e} s ({:.1} t₀), {} steps, seed {}",
            self.t0_s,
            self.duration_s,
            self.duration_s / self.t0_s,
            self.steps(),
            self.seed
        );
        let e = crate::sim::feasibility::Estimate::of(self);
        let _ = writeln!(o, "  cost       {}", e.describe());
        let _ = writeln!(
            o,
            "             peak contact overlap {:.3} r_p at the closing speed{}",
            e.peak_overlap_over_radius,
            if e.drag_load > 0.0 {
                format!(", drag load at contact {:.3e}", e.drag_load)
            } else {
                String::new()
            }
        );
        o
    }
}

/// Wrap the resolution in a context-free error if a caller has no file (tests).
pub fn scene_from_toml(text: &str, overrides: &[Override]) -> Result<ResolvedScene> {
    scene_from_text(Path::new("(in memory)"), text, overrides, &Materials::builtin())
}
