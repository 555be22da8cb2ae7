//! Sweep files and planning: from a base scene, a grid or a list of overrides and seeds to a
//! validated [`Manifest`].
//!
//! ```toml
//! scene = "../scenes/wet-3d.toml"    # relative to this file
//! model = "simulate"                 # or "synthetic"
//! seeds = [1, 2, 3]                  # or seeds = { first = 1, count = 3 }
//! seed_path = "run.seed"             # the scene field of the seed (default: the model's own,
//!                                    # run.seed for the simulator, seed for the synthetic model)
//!
//! [fixed]                            # overrides applied to every case
//! "run.duration_s" = 2e-4
//!
//! [grid]                             # every combination (a Cartesian product) ...
//! "drop.impact_speed_m_s" = [0.5, 1.0, 2.0]
//! "liquid.viscosity_pa_s" = { from = 1e-3, to = 1.0, count = 4, spacing = "log" }
//!
//! [[points]]                         # ... and/or explicit points, each a set of overrides
//! "drop.impact_speed_m_s" = 3.0
//! "liquid.viscosity_pa_s" = 0.5
//! ```
//!
//! Keys are the dotted paths `--set` takes (quoted, since they contain dots). Every case is
//! loaded through the runner's validation (the scene's typed reader, which rejects unknown
//! fields) before the manifest is written, so a misspelt path fails before anything runs.

use crate::config::{self, Checker};
use crate::error::{Error, Result};
use crate::sweep::manifest::{case_id, Case, Manifest};
use crate::sweep::runner::{CaseRunner, Model};
use serde::Deserialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A sweep file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    /// The base scene, relative to the sweep file.
    pub scene: PathBuf,
    /// What runs the cases.
    #[serde(default)]
    pub model: Model,
    /// The seeds; every point of the grid runs once per seed.
    pub seeds: Seeds,
    /// The scene field that takes the seed.
    #[serde(default)]
    pub seed_path: Option<String>,
    /// Overrides for every case.
    #[serde(default)]
    pub fixed: BTreeMap<String, toml::Value>,
    /// Swept values: every combination.
    #[serde(default)]
    pub grid: BTreeMap<String, Values>,
    /// Explicit points, each a set of overrides.
    #[serde(default)]
    pub points: Vec<BTreeMap<String, toml::Value>>,
}

/// Seeds: a list, or a count from a first seed.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Seeds {
    /// The seeds themselves.
    List(Vec<u64>),
    /// `count` seeds from `first` on.
    Range {
        /// First seed.
        #[serde(default)]
        first: u64,
        /// How many.
        count: u64,
    },
}

impl Seeds {
    /// The seeds in order.
    pub fn to_vec(&self) -> Vec<u64> {
        match self {
            Seeds::List(v) => v.clone(),
            Seeds::Range { first, count } => (*first..first.saturating_add(*count)).collect(),
        }
    }
}

/// A grid axis: a list of values, or an evenly spaced range.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Values {
    /// The values themselves (numbers, strings, booleans...).
    List(Vec<toml::Value>),
    /// `count` numbers from `from` to `to` inclusive.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// How many (≥ 1; 1 gives `from`).
        count: usize,
        /// "linear" (default) or "log".
        #[serde(default)]
        spacing: Spacing,
    },
}

/// How a range is spaced.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Spacing {
    /// Equal differences.
    #[default]
    Linear,
    /// Equal ratios (both ends > 0).
    Log,
}

impl Values {
    /// The values, checked; `field` names the axis in errors.
    pub fn resolve(&self, c: &Checker, field: &str) -> Result<Vec<toml::Value>> {
        match self {
            Values::List(v) => Ok(v.clone()),
            Values::Range { from, to, count, spacing } => {
                c.finite(&format!("{field}.from"), *from)?;
                c.finite(&format!("{field}.to"), *to)?;
                if *spacing == Spacing::Log {
                    c.positive(&format!("{field}.from"), *from)?;
                    c.positive(&format!("{field}.to"), *to)?;
                }
                Ok(spaced(*from, *to, *count, *spacing).into_iter().map(toml::Value::Float).collect())
            }
        }
    }
}

/// `count` values from `from` to `to` inclusive.
pub fn spaced(from: f64, to: f64, count: usize, spacing: Spacing) -> Vec<f64> {
    if count == 1 {
        return vec![from];
    }
    (0..count)
        .map(|i| {
            let t = i as f64 / (count - 1) as f64;
            match spacing {
                Spacing::Linear => from + t * (to - from),
                Spacing::Log => (from.ln() + t * (to.ln() - from.ln())).exp(),
            }
        })
        .collect()
}

/// What a plan is made from, once the file has been read: the library's way in for callers that
/// build sweeps in code (the onset and the calibration).
#[derive(Debug, Clone)]
pub struct PlanRequest {
    /// What runs the cases.
    pub model: Model,
    /// The base scene (absolute or relative to the working folder).
    pub scene: PathBuf,
    /// The scene field that takes the seed.
    pub seed_path: String,
    /// Overrides for every case.
    pub fixed: BTreeMap<String, toml::Value>,
    /// The points (each one set of swept values, with tags), each run once per seed.
    pub points: Vec<(BTreeMap<String, toml::Value>, BTreeMap<String, f64>)>,
    /// The seeds.
    pub seeds: Vec<u64>,
}

/// Read a sweep file and plan it (validating every case with `runner`).
pub fn plan_file(path: &Path, runner_of: &dyn Fn(Model) -> Box<dyn CaseRunner>) -> Result<Manifest> {
    let file: SweepFile = config::load(path, &[])?;
    let c = Checker::new(path);
    let base = path.parent().unwrap_or(Path::new("."));
    let scene = base.join(&file.scene);
    if !scene.is_file() {
        return Err(c.fail(
            "scene",
            format!("{} is not a file (the path is relative to the sweep file)", scene.display()),
        ));
    }
    let seeds = file.seeds.to_vec();
    if seeds.is_empty() {
        return Err(c.fail("seeds", "no seeds: give at least one (seeds = [1] or seeds = { count = 1 })"));
    }
    if file.grid.is_empty() && file.points.is_empty() {
        return Err(c.fail("grid", "nothing to sweep: give a [grid] of values or [[points]]"));
    }
    let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for (path_key, values) in &file.grid {
        let field = format!("grid.\"{path_key}\"");
        if let Values::Range { count: 0, .. } = values {
            return Err(c.fail(&format!("{field}.count"), "expected a count ≥ 1, got 0"));
        }
        let v = values.resolve(&c, &field)?;
        if v.is_empty() {
            return Err(c.fail(&field, "empty list of values: give at least one"));
        }
        axes.push((path_key.clone(), v));
    }
    let mut points: Vec<BTreeMap<String, toml::Value>> = Vec::new();
    if !axes.is_empty() {
        points = vec![BTreeMap::new()];
        for (key, values) in &axes {
            points = points
                .into_iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.insert(key.clone(), v.clone());
                        q
                    })
                })
                .collect();
        }
    }
    for (i, p) in file.points.iter().enumerate() {
        if p.is_empty() {
            return Err(c.fail(&format!("points[{i}]"), "an empty point: give at least one override"));
        }
        points.push(p.clone());
    }
    let runner = runner_of(file.model);
    let request = PlanRequest {
        model: file.model,
        scene,
        seed_path: file.seed_path.unwrap_or_else(|| runner.seed_path().to_string()),
        fixed: file.fixed,
        points: points.into_iter().map(|p| (p, BTreeMap::new())).collect(),
        seeds,
    };
    plan(&request, &*runner, path)
}

/// Plan a sweep: build the cases, give them ids, validate each against the scene through
/// `runner`. `origin` names the file errors point at.
pub fn plan(request: &PlanRequest, runner: &dyn CaseRunner, origin: &Path) -> Result<Manifest> {
    let scene = std::fs::canonicalize(&request.scene).map_err(|e| Error::read(&request.scene, e))?;
    let mut parameters: BTreeSet<String> = BTreeSet::new();
    for (p, _) in &request.points {
        parameters.extend(p.keys().cloned());
    }
    let mut manifest = Manifest {
        model: request.model,
        scene,
        seed_path: request.seed_path.clone(),
        parameters: parameters.into_iter().collect(),
        fixed: request.fixed.clone(),
        cases: Vec::new(),
    };
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for (values, tags) in &request.points {
        for &seed in &request.seeds {
            let case = Case {
                id: case_id(&manifest.fixed, values, seed),
                values: values.clone(),
                seed,
                tags: tags.clone(),
            };
            if let Some(first) = seen.insert(case.id.clone(), manifest.cases.len()) {
                return Err(Error::input(
                    origin,
                    "points",
                    format!(
                        "cases {} and {} are the same ({}, seed {seed}): remove the repeated point or seed",
                        first + 1,
                        manifest.cases.len() + 1,
                        describe(values)
                    ),
                ));
            }
            manifest.cases.push(case);
        }
    }
    // Validate each distinct point once (the seed only changes a number, which the seed path's
    // check on the first seed covers).
    for (values, _) in &request.points {
        let case =
            Case { id: String::new(), values: values.clone(), seed: request.seeds[0], tags: BTreeMap::new() };
        runner.validate(&manifest.scene, &manifest.overrides(&case)).map_err(|e| {
            Error::input(origin, describe(values), format!("this case is not a valid scene: {e}"))
        })?;
    }
    Ok(manifest)
}

/// `a=1, b=2` for messages.
pub fn describe(values: &BTreeMap<String, toml::Value>) -> String {
    values.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spacing_hits_both_ends() {
        let v = spaced(1e-3, 1.0, 4, Spacing::Log);
        assert!((v[0] - 1e-3).abs() < 1e-15 && (v[3] - 1.0).abs() < 1e-12);
        assert!((v[1] - 1e-2).abs() < 1e-12);
        assert_eq!(spaced(2.0, 4.0, 3, Spacing::Linear), vec![2.0, 3.0, 4.0]);
        assert_eq!(spaced(2.0, 4.0, 1, Spacing::Linear), vec![2.0]);
    }
}
