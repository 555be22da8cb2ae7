//! Merging the finished cases of a sweep into one table.

use crate::error::{Error, Result};
use crate::fsutil;
use crate::sweep::manifest::{Case, Manifest, CASES_DIR};
use crate::sweep::run::{CaseRecord, CASE_RECORD, FAILED_RECORD};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The merged table's file name inside a sweep folder.
pub const RESULTS_FILE: &str = "results.csv";
/// The collection's own record (counts, missing and failed cases).
pub const COLLECT_FILE: &str = "collect.json";

/// One finished case and its summary.
#[derive(Debug, Clone)]
pub struct Row {
    /// The planned case.
    pub case: Case,
    /// Its `summary.json`.
    pub summary: serde_json::Map<String, serde_json::Value>,
}

impl Row {
    /// The summary's `splashed`, if it has one.
    pub fn splashed(&self) -> Option<bool> {
        self.summary.get("splashed").and_then(|v| v.as_bool())
    }
}

/// What a sweep folder holds.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Collected {
    /// Cases planned.
    pub planned: usize,
    /// Finished cases, in plan order.
    #[serde(skip)]
    pub rows: Vec<Row>,
    /// Finished cases.
    pub finished: usize,
    /// Cases with no result yet (ids).
    pub missing: Vec<String>,
    /// Failed cases: id and message.
    pub failed: Vec<(String, String)>,
    /// Folders under `cases/` that the manifest does not plan (from an earlier plan, say).
    pub unplanned: Vec<String>,
}

impl Collected {
    /// Every planned case finished.
    pub fn is_complete(&self) -> bool {
        self.missing.is_empty() && self.failed.is_empty()
    }
}

/// Read every case's result; does not write anything.
pub fn read(dir: &Path, manifest: &Manifest) -> Result<Collected> {
    let mut out = Collected { planned: manifest.cases.len(), ..Default::default() };
    for case in &manifest.cases {
        let case_dir = Manifest::case_dir(dir, &case.id);
        if case_dir.join(CASE_RECORD).is_file() {
            let path = case_dir.join("summary.json");
            let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
            let summary: serde_json::Map<String, serde_json::Value> =
                serde_json::from_str(&text).map_err(|e| {
                    Error::input(&path, format!("line {}, column {}", e.line(), e.column()), e.to_string())
                })?;
            out.rows.push(Row { case: case.clone(), summary });
        } else if case_dir.join(FAILED_RECORD).is_file() {
            let path = case_dir.join(FAILED_RECORD);
            let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
            let msg = serde_json::from_str::<CaseRecord>(&text)
                .ok()
                .and_then(|r| r.error)
                .unwrap_or_else(|| "failed (unreadable record)".into());
            out.failed.push((case.id.clone(), msg));
        } else {
            out.missing.push(case.id.clone());
        }
    }
    out.finished = out.rows.len();
    let planned: BTreeSet<&str> = manifest.cases.iter().map(|c| c.id.as_str()).collect();
    if let Ok(entries) = std::fs::read_dir(dir.join(CASES_DIR)) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if !name.starts_with('.') && !planned.contains(name.as_str()) {
                out.unplanned.push(name);
            }
        }
    }
    out.unplanned.sort();
    Ok(out)
}

/// Read every case's result and write `results.csv` (the finished cases, the swept parameters
/// and tags as columns, then every scalar of the summaries) and `collect.json`.
pub fn collect(dir: &Path) -> Result<Collected> {
    let manifest = Manifest::read(dir)?;
    let collected = read(dir, &manifest)?;
    write_table(&dir.join(RESULTS_FILE), &manifest, &collected.rows)?;
    fsutil::write_json_atomic(&dir.join(COLLECT_FILE), &collected)?;
    Ok(collected)
}

/// The table of `rows`: `case_id`, `seed`, parameters, tags, then the summaries' values as flat
/// columns (sorted): a nested object's fields as `key.field` (`timing.forces_s`), an array of
/// numbers or words joined with `;`, an array of objects as `key.0.field`, ... A spreadsheet or
/// pandas reads every cell as one value; no cell holds JSON.
pub fn write_table(path: &Path, manifest: &Manifest, rows: &[Row]) -> Result<()> {
    let flat: Vec<BTreeMap<String, String>> = rows
        .iter()
        .map(|r| {
            let mut cells = BTreeMap::new();
            for (k, v) in &r.summary {
                flatten(k, v, &mut cells);
            }
            cells
        })
        .collect();
    let tags: BTreeSet<&str> = rows.iter().flat_map(|r| r.case.tags.keys().map(|k| k.as_str())).collect();
    let mut keys: BTreeSet<&str> = flat.iter().flat_map(|c| c.keys().map(|k| k.as_str())).collect();
    // A summary key named like one of the case's own columns (the simulator's `seed`) repeats it.
    for own in ["case_id", "seed"]
        .iter()
        .copied()
        .chain(manifest.parameters.iter().map(|p| p.as_str()))
        .chain(tags.iter().copied())
    {
        keys.remove(own);
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = vec!["case_id".into(), "seed".into()];
    header.extend(manifest.parameters.iter().cloned());
    header.extend(tags.iter().map(|t| t.to_string()));
    header.extend(keys.iter().map(|k| k.to_string()));
    let csv_err = |e: csv::Error| Error::Failed(format!("{}: {e}", path.display()));
    w.write_record(&header).map_err(csv_err)?;
    for (r, cells) in rows.iter().zip(&flat) {
        let mut rec: Vec<String> = vec![r.case.id.clone(), r.case.seed.to_string()];
        for p in &manifest.parameters {
            rec.push(r.case.values.get(p).map(toml_cell).unwrap_or_default());
        }
        for t in &tags {
            rec.push(r.case.tags.get(*t).map(|v| v.to_string()).unwrap_or_default());
        }
        for k in &keys {
            rec.push(cells.get(*k).cloned().unwrap_or_default());
        }
        w.write_record(&rec).map_err(csv_err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::Failed(e.to_string()))?;
    fsutil::write_atomic(path, &bytes)
}

/// A summary value as flat cells under `name`: objects by `name.field`, arrays of objects by
/// `name.index.field`, arrays of scalars joined with `;`, null as an empty cell.
fn flatten(name: &str, v: &serde_json::Value, cells: &mut BTreeMap<String, String>) {
    use serde_json::Value;
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                flatten(&format!("{name}.{k}"), x, cells);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{name}.{i}"), x, cells);
            }
        }
        Value::Array(a) => {
            cells.insert(name.to_string(), a.iter().map(scalar_cell).collect::<Vec<_>>().join(";"));
        }
        scalar => {
            cells.insert(name.to_string(), scalar_cell(scalar));
        }
    }
}

fn toml_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn scalar_cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}
