//! Reading simulation run folders (`summary.json`, `timeseries.csv`) and analysis run folders
//! (`frames.csv`) for the report.
//!
//! A simulation run folder has `summary.json` (what `splashlab simulate` or a sweep case
//! writes) with `restored_energy_ratio, ejected_count, splashed, bounced`. To place a run in the
//! (St, We_p) plane the report also needs `stokes` and `particle_weber`, and `wall_drag_beta` to
//! tell the restored-energy curves apart; `impact_speed_m_s`, `particle` and `liquid` label it.
//! Where to find each:
//!
//! - `stokes` / `particle_weber` given as `null` mean St = ∞ / We_p = ∞ (no viscosity / no
//!   surface tension: the simulator writes them so); such a run is kept but left out of the
//!   plots on St or We_p axes.
//! - When one is absent but `particle`, `liquid` and `impact_speed_m_s` are present, it is
//!   computed from the shipped materials.
//! - `scene.json` beside the summary (the resolved scene `simulate` writes) gives what the
//!   summary does not: `wall.beta` as `wall_drag_beta`, `particle.name`, `liquid.name`.
//!
//! A sweep folder holds run folders one or two levels down.

use crate::error::{Error, Result};
use crate::materials::{Materials, Origin};
use crate::outcomes::Columns;
use crate::physics;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One simulated impact, as the report uses it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRun {
    pub dir: PathBuf,
    /// A short name: the folder name.
    pub name: String,
    pub particle: Option<String>,
    pub liquid: Option<String>,
    pub stokes: f64,
    /// NaN when the summary neither gives it nor names the materials and speed (a run without
    /// surface tension may leave it out): such a run is left out of the state diagram.
    pub particle_weber: f64,
    pub wall_drag_beta: Option<f64>,
    pub impact_speed_m_s: Option<f64>,
    pub restored_energy_ratio: Option<f64>,
    pub splashed: Option<bool>,
    pub bounced: Option<bool>,
    pub ejected_count: Option<u64>,
    pub dimensions: Option<u64>,
    /// `timeseries.csv` beside the summary, if there is one.
    pub timeseries: Option<Table>,
}

/// A numeric CSV table by column name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub path: PathBuf,
    pub columns: BTreeMap<String, Vec<f64>>,
}

impl Table {
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(|v| v.as_slice())
    }
}

/// Read a numeric CSV with `required` columns; other columns are kept when numeric and ignored
/// when not (empty cells become NaN).
pub fn read_table(path: &Path, required: &[&str]) -> Result<Table> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::input(path, "line 1", format!("cannot read the header: {e}")))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    Columns::new(path, &headers, required)?;
    let mut cols: Vec<Option<Vec<f64>>> = headers.iter().map(|_| Some(vec![])).collect();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            Error::input(path, format!("line {line}"), format!("malformed CSV row: {e}"))
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        for (i, cell) in rec.iter().enumerate() {
            let Some(Some(col)) = cols.get_mut(i) else { continue };
            let cell = cell.trim();
            if cell.is_empty() || cell.eq_ignore_ascii_case("nan") || cell.eq_ignore_ascii_case("null") {
                col.push(f64::NAN);
            } else if let Ok(v) = cell.parse::<f64>() {
                col.push(v);
            } else if cell.eq_ignore_ascii_case("true") || cell.eq_ignore_ascii_case("false") {
                col.push(if cell.eq_ignore_ascii_case("true") { 1.0 } else { 0.0 });
            } else if required.contains(&headers[i].as_str()) {
                return Err(Error::input(
                    path,
                    format!("line {line}, column {}", headers[i]),
                    format!("expected a number, found `{cell}`"),
                ));
            } else {
                cols[i] = None; // a text column: not plotted
            }
        }
    }
    let columns = headers.into_iter().zip(cols).filter_map(|(h, c)| c.map(|c| (h, c))).collect();
    Ok(Table { path: path.to_path_buf(), columns })
}

/// Every run folder under the given paths: a path with `summary.json` is a run; otherwise its
/// sub-folders one and two levels down are searched. A path with none is bad input.
pub fn find_run_dirs(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = vec![];
    for p in paths {
        if !p.is_dir() {
            return Err(Error::input(p, "path", "expected a simulation run folder or a sweep folder"));
        }
        if p.join("summary.json").is_file() {
            out.push(p.clone());
            continue;
        }
        let mut found = vec![];
        for child in sorted_subdirs(p)? {
            if child.join("summary.json").is_file() {
                found.push(child);
            } else {
                for grandchild in sorted_subdirs(&child)? {
                    if grandchild.join("summary.json").is_file() {
                        found.push(grandchild);
                    }
                }
            }
        }
        if found.is_empty() {
            return Err(Error::input(
                p.join("summary.json"),
                "file",
                "missing: the folder has no summary.json, nor has any sub-folder one or two levels down; \
                 expected a `splashlab simulate` output folder or a sweep of them",
            ));
        }
        out.extend(found);
    }
    Ok(out)
}

fn sorted_subdirs(p: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(p)
        .map_err(|e| Error::read(p, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.')))
        .collect();
    v.sort();
    Ok(v)
}

/// Read one run folder.
pub fn read_sim_run(dir: &Path, materials: &Materials) -> Result<SimRun> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            &path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not valid JSON: {e}"),
        )
    })?;
    let obj = v.as_object().ok_or_else(|| Error::input(&path, "top level", "expected a JSON object"))?;
    let num = |key: &str| -> Result<Option<f64>> {
        match obj.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Number(n)) => Ok(n.as_f64()),
            // JSON has no infinity; writers that need one spell it out.
            Some(Value::String(s))
                if ["inf", "infinity", "+inf"].contains(&s.to_ascii_lowercase().as_str()) =>
            {
                Ok(Some(f64::INFINITY))
            }
            Some(other) => {
                Err(Error::input(&path, format!("field {key}"), format!("expected a number, found {other}")))
            }
        }
    };
    let boolean = |key: &str| -> Result<Option<bool>> {
        match obj.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(*b)),
            Some(other) => Err(Error::input(
                &path,
                format!("field {key}"),
                format!("expected true or false, found {other}"),
            )),
        }
    };
    let scene = read_resolved_scene(dir)?;
    let in_scene =
        |table: &str, key: &str| scene.as_ref().and_then(|s| s.get(table)).and_then(|t| t.get(key));
    let string = |key: &str| {
        obj.get(key)
            .and_then(|v| v.as_str())
            .or_else(|| in_scene(key, "name").and_then(|v| v.as_str()))
            .map(|s| s.to_string())
    };
    let (particle, liquid, speed) = (string("particle"), string("liquid"), num("impact_speed_m_s")?);
    // `null` is how the simulator writes an infinite St or We_p (μ = 0 or σ = 0).
    let infinite_if_null = |key: &str| matches!(obj.get(key), Some(Value::Null)).then_some(f64::INFINITY);
    let from_materials = |which: &str| -> Result<Option<f64>> {
        let (Some(p), Some(l), Some(u)) = (&particle, &liquid, speed) else { return Ok(None) };
        let origin = Origin::Field { file: path.clone(), field: "particle".into() };
        let pm = materials.particle(p, &origin)?;
        let lm = materials.liquid(l, &Origin::Field { file: path.clone(), field: "liquid".into() })?;
        Ok(Some(match which {
            "stokes" => physics::stokes(pm.density_kg_m3, pm.radius_m, u, lm.viscosity_pa_s),
            _ => physics::particle_weber(pm.density_kg_m3, pm.radius_m, u, lm.surface_tension_n_m),
        }))
    };
    let need = |key: &str| -> Result<f64> {
        match num(key)?.or_else(|| infinite_if_null(key)) {
            Some(v) => Ok(v),
            None => from_materials(key)?.ok_or_else(|| {
                Error::input(
                    &path,
                    format!("field {key}"),
                    format!(
                        "missing: the report needs `{key}` in each run's summary (or `particle`, `liquid` and \
                         `impact_speed_m_s` to compute it from the materials)"
                    ),
                )
            }),
        }
    };
    let stokes = need("stokes")?;
    let particle_weber = match num("particle_weber")?.or_else(|| infinite_if_null("particle_weber")) {
        Some(v) => v,
        None => from_materials("particle_weber")?.unwrap_or(f64::NAN),
    };
    let wall_drag_beta = match num("wall_drag_beta")? {
        Some(b) => Some(b),
        None => in_scene("wall", "beta").and_then(|v| v.as_f64()),
    };
    let ts_path = dir.join("timeseries.csv");
    let timeseries = if ts_path.is_file() { Some(read_table(&ts_path, &["time_s"])?) } else { None };
    Ok(SimRun {
        dir: dir.to_path_buf(),
        name: dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        particle,
        liquid,
        stokes,
        particle_weber,
        wall_drag_beta,
        impact_speed_m_s: speed,
        restored_energy_ratio: num("restored_energy_ratio")?,
        splashed: boolean("splashed")?,
        bounced: boolean("bounced")?,
        ejected_count: num("ejected_count")?.map(|v| v as u64),
        dimensions: num("dimensions")?.map(|v| v as u64),
        timeseries,
    })
}

/// `scene.json` beside a run's summary, if there is one: the resolved scene `simulate` writes.
fn read_resolved_scene(dir: &Path) -> Result<Option<serde_json::Map<String, Value>>> {
    let path = dir.join("scene.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
    match serde_json::from_str::<Value>(&text) {
        Ok(Value::Object(o)) => Ok(Some(o)),
        Ok(_) => Err(Error::input(&path, "top level", "expected a JSON object")),
        Err(e) => Err(Error::input(
            &path,
            format!("line {}, column {}", e.line(), e.column()),
            format!("not valid JSON: {e}"),
        )),
    }
}

/// An analysis run folder (from `splashlab analyze`): its `frames.csv` and name.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisRun {
    pub dir: PathBuf,
    pub name: String,
    pub frames: Table,
}

/// Read an analysis run folder's `frames.csv` (needs `time_s` and `height_m`).
pub fn read_analysis_run(dir: &Path) -> Result<AnalysisRun> {
    let frames = read_table(&dir.join("frames.csv"), &["time_s", "height_m"])?;
    Ok(AnalysisRun {
        dir: dir.to_path_buf(),
        name: dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        frames,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_found_one_and_two_levels_down_and_a_folder_without_summary_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let sweep = tmp.path().join("sweep");
        for d in ["a", "b/c"] {
            std::fs::create_dir_all(sweep.join(d)).unwrap();
            std::fs::write(sweep.join(d).join("summary.json"), "{}").unwrap();
        }
        std::fs::create_dir_all(sweep.join("b/c2")).unwrap();
        let found = find_run_dirs(std::slice::from_ref(&sweep)).unwrap();
        assert_eq!(found, vec![sweep.join("a"), sweep.join("b/c")]);
        let empty = tmp.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        let e = find_run_dirs(&[empty]).unwrap_err().to_string();
        assert!(e.contains("empty/summary.json") && e.contains("missing"), "{e}");
    }

    #[test]
    fn summary_keys_are_read_or_computed_or_named_when_missing() {
        let tmp = tempfile::tempdir().unwrap();
        let m = Materials::builtin();
        let d = tmp.path().join("r");
        std::fs::create_dir(&d).unwrap();
        std::fs::write(
            d.join("summary.json"),
            r#"{"particle":"P2","liquid":"water","impact_speed_m_s":1.0,"splashed":false,"bounced":true,"restored_energy_ratio":0.1,"wall_drag_beta":0.5}"#,
        )
        .unwrap();
        let r = read_sim_run(&d, &m).unwrap();
        assert!((r.stokes - 117.76).abs() < 0.01 && (r.particle_weber - 7.36).abs() < 0.01);
        assert_eq!(r.wall_drag_beta, Some(0.5));
        std::fs::write(d.join("summary.json"), r#"{"splashed":false,"stokes":2.0}"#).unwrap();
        assert!(read_sim_run(&d, &m).unwrap().particle_weber.is_nan());
        std::fs::write(d.join("summary.json"), r#"{"particle_weber":3.0}"#).unwrap();
        let e = read_sim_run(&d, &m).unwrap_err().to_string();
        assert!(e.contains("summary.json: field stokes: missing"), "{e}");
        std::fs::write(d.join("summary.json"), r#"{"particle_weber":"inf","stokes":1}"#).unwrap();
        assert!(read_sim_run(&d, &m).unwrap().particle_weber.is_infinite());
        // The simulator's dry drop: St and We_p written as null (infinite), β in scene.json.
        std::fs::write(d.join("summary.json"), r#"{"stokes":null,"particle_weber":null,"splashed":false}"#)
            .unwrap();
        std::fs::write(
            d.join("scene.json"),
            r#"{"wall":{"beta":0.25},"particle":{"name":"P2"},"liquid":{"name":null}}"#,
        )
        .unwrap();
        let r = read_sim_run(&d, &m).unwrap();
        assert!(r.stokes.is_infinite() && r.particle_weber.is_infinite(), "{r:?}");
        assert_eq!(
            (r.wall_drag_beta, r.particle.as_deref(), r.liquid.as_deref()),
            (Some(0.25), Some("P2"), None)
        );
        std::fs::remove_file(d.join("scene.json")).unwrap();
        std::fs::write(d.join("summary.json"), r#"{"stokes":"x"}"#).unwrap();
        let e = read_sim_run(&d, &m).unwrap_err().to_string();
        assert!(e.contains("field stokes: expected a number"), "{e}");
    }
}
