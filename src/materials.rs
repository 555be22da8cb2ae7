//! Particles and liquids: the paper's, shipped in `data/materials.toml`, plus a user's own file.

use crate::config::{self, Checker};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The shipped materials, embedded so the binary works from any folder.
pub const BUILTIN_MATERIALS_TOML: &str = include_str!("../data/materials.toml");

/// A particle type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particle {
    /// What the beads are made of.
    pub material: String,
    /// Mean radius (m).
    pub radius_m: f64,
    /// Standard spread of the radius (m); the simulator draws radii from it.
    #[serde(default)]
    pub radius_spread_m: f64,
    /// Mean density (kg/m³).
    pub density_kg_m3: f64,
    /// Spread of the density (kg/m³).
    #[serde(default)]
    pub density_spread_kg_m3: f64,
    /// The real material's Young's modulus (Pa).
    pub youngs_modulus_pa: f64,
    /// The softened modulus the simulations use (Pa); the paper takes 30 to 100 MPa.
    pub simulation_youngs_modulus_pa: f64,
    /// Where the numbers come from.
    #[serde(default)]
    pub source: String,
}

/// A suspending liquid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Liquid {
    /// Dynamic viscosity (Pa·s).
    pub viscosity_pa_s: f64,
    /// Surface tension against air (N/m).
    pub surface_tension_n_m: f64,
    /// Density (kg/m³).
    pub density_kg_m3: f64,
    /// Where the numbers come from.
    #[serde(default)]
    pub source: String,
}

/// A materials file: particles and liquids by name.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Materials {
    /// Particle types by name (P1, P2, P3, ...).
    #[serde(default)]
    pub particles: BTreeMap<String, Particle>,
    /// Liquids by name (water, glycerol-85wt, silicone-oil-1055, ...).
    #[serde(default)]
    pub liquids: BTreeMap<String, Liquid>,
}

impl Materials {
    /// The shipped materials.
    pub fn builtin() -> Self {
        Self::parse(Path::new("data/materials.toml (built in)"), BUILTIN_MATERIALS_TOML)
            .expect("the shipped materials file is valid (tested)")
    }

    /// The shipped materials with a user's file laid over them (same names replace).
    pub fn with_user_file(path: Option<&Path>) -> Result<Self> {
        let mut m = Self::builtin();
        if let Some(path) = path {
            let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
            let user = Self::parse(path, &text)?;
            m.particles.extend(user.particles);
            m.liquids.extend(user.liquids);
        }
        Ok(m)
    }

    /// Parse and check a materials file.
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let m: Materials = config::from_text(path, text, &[])?;
        m.check(path)?;
        Ok(m)
    }

    fn check(&self, path: &Path) -> Result<()> {
        let c = Checker::new(path);
        for (name, p) in &self.particles {
            let f = |field: &str| format!("particles.{name}.{field}");
            c.positive(&f("radius_m"), p.radius_m)?;
            c.non_negative(&f("radius_spread_m"), p.radius_spread_m)?;
            if p.radius_spread_m >= p.radius_m {
                return Err(c.fail(&f("radius_spread_m"), "expected a spread smaller than the radius"));
            }
            c.positive(&f("density_kg_m3"), p.density_kg_m3)?;
            c.non_negative(&f("density_spread_kg_m3"), p.density_spread_kg_m3)?;
            c.positive(&f("youngs_modulus_pa"), p.youngs_modulus_pa)?;
            c.positive(&f("simulation_youngs_modulus_pa"), p.simulation_youngs_modulus_pa)?;
        }
        for (name, l) in &self.liquids {
            let f = |field: &str| format!("liquids.{name}.{field}");
            c.non_negative(&f("viscosity_pa_s"), l.viscosity_pa_s)?;
            c.non_negative(&f("surface_tension_n_m"), l.surface_tension_n_m)?;
            c.positive(&f("density_kg_m3"), l.density_kg_m3)?;
        }
        Ok(())
    }

    /// A particle by name, or an error listing the known ones. `origin` says where the name came
    /// from (a file and field, or a command-line option).
    pub fn particle(&self, name: &str, origin: &Origin) -> Result<&Particle> {
        self.particles.get(name).ok_or_else(|| {
            origin.error(format!("unknown particle `{name}`; known: {}", join_keys(&self.particles)))
        })
    }

    /// A liquid by name, or an error listing the known ones.
    pub fn liquid(&self, name: &str, origin: &Origin) -> Result<&Liquid> {
        self.liquids.get(name).ok_or_else(|| {
            origin.error(format!("unknown liquid `{name}`; known: {}", join_keys(&self.liquids)))
        })
    }

    /// The particle a user names beside (or instead of) its numbers: `None` when no name is
    /// given, and the numbers given are then the user's own. A number given beside a name
    /// stands before the name's (the caller's `given.or(named.map(...))`).
    pub fn particle_if_named(&self, name: Option<&str>, origin: &Origin) -> Result<Option<Particle>> {
        name.map(|n| self.particle(n, origin).cloned()).transpose()
    }

    /// The liquid a user names, as [`Materials::particle_if_named`] does for particles.
    pub fn liquid_if_named(&self, name: Option<&str>, origin: &Origin) -> Result<Option<Liquid>> {
        name.map(|n| self.liquid(n, origin).cloned()).transpose()
    }
}

/// Where a material name came from, so that an unknown name is reported at its source.
#[derive(Debug, Clone)]
pub enum Origin {
    /// A command-line option such as `--particle`.
    Option(String),
    /// A field of a file.
    Field { file: PathBuf, field: String },
}

impl Origin {
    fn error(&self, message: String) -> Error {
        match self {
            Origin::Option(o) => Error::usage(o.clone(), message),
            Origin::Field { file, field } => Error::input(file, field.clone(), message),
        }
    }
}

fn join_keys<V>(m: &BTreeMap<String, V>) -> String {
    m.keys().cloned().collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_has_the_papers_particles_and_liquids() {
        let m = Materials::builtin();
        let p2 = &m.particles["P2"];
        assert_eq!((p2.radius_m, p2.density_kg_m3), (138e-6, 3840.0));
        assert_eq!(m.particles["P1"].radius_spread_m, 13e-6);
        assert_eq!(m.particles["P3"].density_kg_m3, 3930.0);
        assert_eq!(m.liquids["water"].surface_tension_n_m, 0.072);
        assert_eq!(m.liquids["glycerol-99wt"].viscosity_pa_s, 1.090);
        assert_eq!(m.liquids["silicone-oil-1055"].viscosity_pa_s, 1.055);
        for l in m.liquids.values() {
            assert!((0.019..0.073).contains(&l.surface_tension_n_m));
        }
    }

    #[test]
    fn user_entry_with_bad_number_is_rejected_naming_the_field() {
        let text = "[liquids.mine]\nviscosity_pa_s = -1.0\nsurface_tension_n_m = 0.02\ndensity_kg_m3 = 900\n";
        let e = Materials::parse(Path::new("mine.toml"), text).unwrap_err().to_string();
        assert!(e.contains("mine.toml") && e.contains("liquids.mine.viscosity_pa_s"), "{e}");
    }

    #[test]
    fn unknown_name_lists_the_known_ones() {
        let m = Materials::builtin();
        let e = m.liquid("honey", &Origin::Option("--liquid".into())).unwrap_err().to_string();
        assert!(e.contains("--liquid") && e.contains("honey") && e.contains("water"), "{e}");
    }
}
