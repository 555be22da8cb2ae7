//! What the report's titles and time axes need from a run folder beyond [`super::runs`]: the
//! impact time (to put every h(t) on one clock, zero at impact), the seed, and for a sweep's
//! case (a folder named by its hash) the sweep's scene and the values the case sets, so that a
//! plot is titled by the scene and its parameters, never by a hash.

use super::runs::{AnalysisRun, SimRun};
use crate::materials::{Materials, Origin};
use crate::readable::short;
use serde_json::Value;
use std::path::Path;

/// Details of a simulated run, each `None` when its files do not say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimDetails {
    /// `impact_time_s` of `summary.json`: when the drop first touches the wall.
    pub impact_time_s: Option<f64>,
    pub seed: Option<u64>,
    /// The sweep's scene (file stem of `manifest.json`'s `scene`), for a sweep's case.
    pub sweep_scene: Option<String>,
    /// The values the case sets (`case.json`'s `values`), as `key = value`.
    pub case_values: Vec<String>,
}

fn json(path: &Path) -> Option<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

/// A folder named as a sweep names its cases: 16 hexadecimal digits.
pub fn is_hash(name: &str) -> bool {
    name.len() == 16 && name.chars().all(|c| c.is_ascii_hexdigit())
}

/// Read the details of a simulated run folder.
pub fn sim_details(run: &SimRun) -> SimDetails {
    let summary = json(&run.dir.join("summary.json"));
    let case = json(&run.dir.join("case.json"));
    let get = |v: &Option<Value>, k: &str| v.as_ref().and_then(|v| v.get(k)).cloned();
    let case_values = get(&case, "values")
        .and_then(|v| v.as_object().cloned())
        .map(|o| {
            o.iter()
                .map(|(k, v)| match v.as_f64() {
                    Some(x) => format!("{k} = {}", short(x, 6)),
                    None => format!("{k} = {v}"),
                })
                .collect()
        })
        .unwrap_or_default();
    // A sweep: SWEEP/cases/ID/ with SWEEP/manifest.json naming the scene.
    let sweep_scene = run
        .dir
        .parent()
        .and_then(|p| p.parent())
        .and_then(|p| json(&p.join("manifest.json")))
        .and_then(|m| m.get("scene").and_then(|s| s.as_str()).map(|s| s.to_string()))
        .and_then(|s| Path::new(&s).file_stem().map(|n| n.to_string_lossy().into_owned()));
    SimDetails {
        impact_time_s: get(&summary, "impact_time_s").and_then(|v| v.as_f64()),
        seed: get(&summary, "seed").or_else(|| get(&case, "seed")).and_then(|v| v.as_u64()),
        sweep_scene,
        case_values,
    }
}

/// The impact time of an analysed recording (`summary.json`'s `impact_time_s`, on the frames'
/// clock), when the analysis found one.
pub fn analysis_impact_time_s(run: &AnalysisRun) -> Option<f64> {
    json(&run.dir.join("summary.json"))?.get("impact_time_s")?.as_f64()
}

/// The run's name for a title: its folder name, or for a sweep's case the sweep's scene and
/// what the case sets.
pub fn run_name(run: &SimRun, d: &SimDetails) -> String {
    if !is_hash(&run.name) {
        return run.name.clone();
    }
    let scene = d.sweep_scene.clone().unwrap_or_else(|| "sweep".into());
    if d.case_values.is_empty() {
        format!("{scene} (sweep case)")
    } else {
        format!("{scene}, {}", d.case_values.join(", "))
    }
}

/// A viscosity as a person reads it: mPa·s below 0.1 Pa·s, Pa·s above.
fn viscosity(mu: f64) -> String {
    if mu < 0.1 {
        format!("μ = {} mPa·s", short(mu * 1e3, 3))
    } else {
        format!("μ = {} Pa·s", short(mu, 3))
    }
}

/// The physics of a run in a line: materials, speed and the numbers that place it (St, We_p,
/// μ, β, seed).
pub fn parameters(run: &SimRun, d: &SimDetails) -> String {
    let mut parts = vec![];
    if let (Some(p), Some(l)) = (&run.particle, &run.liquid) {
        parts.push(format!("{p} in {l}"));
    }
    if let Some(u) = run.impact_speed_m_s {
        parts.push(format!("U = {} m/s", short(u, 4)));
    }
    if run.stokes.is_finite() {
        parts.push(format!("St = {}", short(run.stokes, 3)));
    }
    if run.particle_weber.is_finite() {
        parts.push(format!("We_p = {}", short(run.particle_weber, 3)));
    }
    let mu = run.liquid.as_deref().and_then(|l| {
        Materials::builtin()
            .liquid(l, &Origin::Field { file: run.dir.join("summary.json"), field: "liquid".into() })
            .ok()
            .map(|m| m.viscosity_pa_s)
    });
    if let Some(mu) = mu {
        parts.push(viscosity(mu));
    }
    if let Some(b) = run.wall_drag_beta {
        parts.push(format!("β = {}", short(b, 3)));
    }
    if let Some(s) = d.seed {
        parts.push(format!("seed {s}"));
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweep_case_is_named_by_its_scene_and_values() {
        let tmp = tempfile::tempdir().unwrap();
        let case = tmp.path().join("sweep/cases/0dbfffbbd459afea");
        std::fs::create_dir_all(&case).unwrap();
        std::fs::write(tmp.path().join("sweep/manifest.json"), r#"{"scene": "inputs/wet-3d.toml"}"#).unwrap();
        std::fs::write(
            case.join("case.json"),
            r#"{"seed": 3, "values": {"drop.impact_speed_m_s": 2.0000000001}}"#,
        )
        .unwrap();
        std::fs::write(
            case.join("summary.json"),
            r#"{"impact_time_s": 3.9e-6, "particle": "P2", "liquid": "water", "impact_speed_m_s": 2.0,
                "stokes": 235.51999999999998, "particle_weber": 29.439999999999998, "wall_drag_beta": 0.5}"#,
        )
        .unwrap();
        let run = super::super::runs::read_sim_run(&case, &Materials::builtin()).unwrap();
        let d = sim_details(&run);
        assert_eq!(d.impact_time_s, Some(3.9e-6));
        assert_eq!(d.seed, Some(3));
        assert_eq!(run_name(&run, &d), "wet-3d, drop.impact_speed_m_s = 2");
        assert_eq!(
            parameters(&run, &d),
            "P2 in water, U = 2 m/s, St = 236, We_p = 29.4, μ = 1 mPa·s, β = 0.5, seed 3"
        );
    }
}
