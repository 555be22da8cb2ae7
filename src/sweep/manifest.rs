//! The manifest of a planned sweep: every independent case with a stable id, written once by
//! `sweep plan` and read by `sweep run` and `sweep collect`.

use crate::config::Override;
use crate::error::{Error, Result};
use crate::fsutil;
use crate::sweep::runner::Model;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's file name inside a sweep folder.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The folder, inside a sweep folder, that holds one sub-folder per case.
pub const CASES_DIR: &str = "cases";

/// A planned sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// What runs the cases.
    pub model: Model,
    /// The base scene, as an absolute path, so that `sweep run` works from any folder (and on
    /// any node that shares the file system).
    pub scene: PathBuf,
    /// The dotted scene path that takes the seed.
    pub seed_path: String,
    /// The swept parameters (dotted paths), in column order.
    pub parameters: Vec<String>,
    /// Overrides applied to every case before its own.
    pub fixed: BTreeMap<String, toml::Value>,
    /// The cases, in plan order (shards take every N-th).
    pub cases: Vec<Case>,
}

/// One independent run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Stable id: a hash of the overrides and the seed (see [`case_id`]).
    pub id: String,
    /// This case's values of the swept parameters.
    pub values: BTreeMap<String, toml::Value>,
    /// The seed, set at the manifest's `seed_path`.
    pub seed: u64,
    /// Numbers that label the case without being scene fields (for example the We_p a speed was
    /// chosen for); they become columns of `results.csv`.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub tags: BTreeMap<String, f64>,
}

impl Manifest {
    /// The overrides that make `case` from the base scene: fixed ones, the case's values, the seed.
    pub fn overrides(&self, case: &Case) -> Vec<Override> {
        let mut out: Vec<Override> =
            self.fixed.iter().map(|(p, v)| Override { path: p.clone(), value: v.clone() }).collect();
        out.extend(case.values.iter().map(|(p, v)| Override { path: p.clone(), value: v.clone() }));
        out.push(Override { path: self.seed_path.clone(), value: toml::Value::Integer(case.seed as i64) });
        out
    }

    /// Write `DIR/manifest.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<()> {
        fsutil::write_json_atomic(&dir.join(MANIFEST_FILE), self)
    }

    /// Read `DIR/manifest.json`.
    pub fn read(dir: &Path) -> Result<Self> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| Error::read(&path, e))?;
        serde_json::from_str(&text).map_err(|e| {
            Error::input(&path, format!("line {}, column {}", e.line(), e.column()), e.to_string())
        })
    }

    /// The folder of one case.
    pub fn case_dir(dir: &Path, id: &str) -> PathBuf {
        dir.join(CASES_DIR).join(id)
    }
}

/// The stable id of a case: FNV-1a (64 bit) over a canonical text of its overrides (sorted by
/// path, values in TOML syntax) and its seed, as 16 hex digits. Hand-written because std's hasher
/// is not guaranteed to stay the same between Rust releases, and ids must survive re-planning.
pub fn case_id(
    fixed: &BTreeMap<String, toml::Value>,
    values: &BTreeMap<String, toml::Value>,
    seed: u64,
) -> String {
    let mut all: BTreeMap<&str, &toml::Value> = fixed.iter().map(|(k, v)| (k.as_str(), v)).collect();
    for (k, v) in values {
        all.insert(k.as_str(), v);
    }
    let mut text = String::new();
    for (k, v) in all {
        text.push_str(k);
        text.push('=');
        text.push_str(&canonical_value(v));
        text.push('\n');
    }
    text.push_str(&format!("seed={seed}\n"));
    format!("{:016x}", fnv1a64(text.as_bytes()))
}

/// A value's text, the same for equal values however the file wrote them.
fn canonical_value(v: &toml::Value) -> String {
    match v {
        // `{:?}` of f64 is the shortest round-trip text, so 1.0 and 1.00 hash the same.
        toml::Value::Float(f) => format!("{f:?}"),
        toml::Value::Array(a) => format!("[{}]", a.iter().map(canonical_value).collect::<Vec<_>>().join(",")),
        toml::Value::Table(t) => format!(
            "{{{}}}",
            t.iter().map(|(k, v)| format!("{k}={}", canonical_value(v))).collect::<Vec<_>>().join(",")
        ),
        other => other.to_string(),
    }
}

fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(pairs: &[(&str, toml::Value)]) -> BTreeMap<String, toml::Value> {
        pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
    }

    #[test]
    fn ids_depend_on_values_and_seed_only() {
        let fixed = values(&[("duration_s", toml::Value::Float(1e-4))]);
        let a = values(&[("drop.impact_speed_m_s", toml::Value::Float(1.0))]);
        let b = values(&[("drop.impact_speed_m_s", toml::Value::Float(2.0))]);
        assert_eq!(case_id(&fixed, &a, 1), case_id(&fixed, &a.clone(), 1));
        assert_ne!(case_id(&fixed, &a, 1), case_id(&fixed, &b, 1));
        assert_ne!(case_id(&fixed, &a, 1), case_id(&fixed, &a, 2));
        assert_ne!(case_id(&fixed, &a, 1), case_id(&BTreeMap::new(), &a, 1));
        assert_eq!(case_id(&fixed, &a, 1).len(), 16);
    }

    #[test]
    fn fnv_matches_the_published_test_vectors() {
        // From the FNV reference (draft-eastlake-fnv): "" and "a".
        assert_eq!(fnv1a64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a64(b"a"), 0xaf63dc4c8601ec8c);
    }
}
