//! The outcomes table: one row per recorded (or simulated) impact, as `splashlab batch` writes it
//! and `onset`, `report` and the demo read it (the demo writes a few of the columns).
//!
//! Columns are found by name, in any order; extra columns are allowed. Units are part of the
//! names (SI): a column with the right quantity in another unit (`impact_speed_mm_s` where
//! `impact_speed_m_s` is expected) is rejected with a message that says so rather than read as
//! missing. Empty cells are "not measured" (a side view has no splash verdict, a bottom view no
//! rise). Rows whose `status` is `failed` are kept aside and reported, not used.

use crate::error::{Error, Result};
use crate::view::View;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// The first columns of `outcomes.csv`, in this order.
pub const OUTCOME_COLUMNS: &[&str] = &[
    "run_id",
    "video",
    "particle",
    "liquid",
    "radius_m",
    "particle_density_kg_m3",
    "viscosity_pa_s",
    "surface_tension_n_m",
    "impact_speed_m_s",
    "impact_speed_err_m_s",
    "particle_weber",
    "stokes",
    "splashed",
    "ejected_count",
    "bounced",
    "ep_over_ek",
    "max_rise_m",
    "status",
    "error",
];

/// Columns every outcomes table must have.
pub const REQUIRED_COLUMNS: [&str; 8] = [
    "particle",
    "liquid",
    "radius_m",
    "particle_density_kg_m3",
    "viscosity_pa_s",
    "surface_tension_n_m",
    "impact_speed_m_s",
    "splashed",
];

/// Unit suffixes the project uses, longest first, to recognise the same quantity in other units.
const UNIT_SUFFIXES: [&str; 7] = ["_kg_m3", "_pa_s", "_m_s", "_n_m", "_j", "_m", "_s"];

/// One impact: a row of `outcomes.csv`, as `batch` writes it and the readers get it back.
///
/// The material numbers and the speed are `None` in a failed run that never learnt them; a row
/// read by [`parse_outcomes`] always has them (they are required columns).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Outcome {
    pub run_id: String,
    pub video: String,
    pub particle: Option<String>,
    pub liquid: Option<String>,
    pub radius_m: Option<f64>,
    pub particle_density_kg_m3: Option<f64>,
    pub viscosity_pa_s: Option<f64>,
    pub surface_tension_n_m: Option<f64>,
    pub impact_speed_m_s: Option<f64>,
    pub impact_speed_err_m_s: Option<f64>,
    pub particle_weber: Option<f64>,
    pub stokes: Option<f64>,
    pub splashed: Option<bool>,
    pub ejected_count: Option<usize>,
    pub bounced: Option<bool>,
    pub ep_over_ek: Option<f64>,
    pub max_rise_m: Option<f64>,
    /// `ok` or `failed`.
    pub status: String,
    pub error: Option<String>,
    // ---- beyond the fixed columns
    pub view: Option<View>,
    /// `measured` (from the free-fall fit) or `manifest`.
    pub impact_speed_source: Option<String>,
    pub detached: Option<bool>,
    pub impact_frame: Option<usize>,
    pub frames: Option<usize>,
    // ---- the impact metrics (`docs/metrics.md`), each with its error
    pub d0_m: Option<f64>,
    pub d0_err_m: Option<f64>,
    pub beta_max: Option<f64>,
    pub beta_max_err: Option<f64>,
    pub beta_max_time_s: Option<f64>,
    pub contact_time_s: Option<f64>,
    pub contact_time_err_s: Option<f64>,
    pub takeoff_speed_m_s: Option<f64>,
    pub takeoff_speed_err_m_s: Option<f64>,
    pub restitution: Option<f64>,
    pub restitution_err: Option<f64>,
    pub ejected_diameter_median_um: Option<f64>,
    pub ejected_diameter_q1_um: Option<f64>,
    pub ejected_diameter_q3_um: Option<f64>,
    pub ejected_speed_median_m_s: Option<f64>,
    pub ejected_speed_q1_m_s: Option<f64>,
    pub ejected_speed_q3_m_s: Option<f64>,
    pub ejected_total_area_m2: Option<f64>,
    // ---- the drop's Weber number We = ρ_susp U² D₀ / σ and what it is made of
    pub liquid_density_kg_m3: Option<f64>,
    /// φ, the particles' volume fraction in the drop.
    pub packing_fraction: Option<f64>,
    /// ρ_susp = φ ρ_p + (1 − φ) ρ_l.
    pub suspension_density_kg_m3: Option<f64>,
    pub drop_weber: Option<f64>,
    /// From the errors of U and D₀ (unknown when either is).
    pub drop_weber_err: Option<f64>,
    /// Line of the manifest (1 is the header).
    pub manifest_line: usize,
    // ---- what only a read table has
    /// Where the row's data come from (`measured`, `synthetic`, ...); `None` when the table has
    /// no `origin` column or the cell is empty. `batch` does not write it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<String>,
    /// 1-based line of the row in the file it was read from, for messages; 0 when not read.
    #[serde(skip)]
    pub line: u64,
}

impl Outcome {
    /// We_p from the row's own material numbers and speed (NaN when one is unknown).
    pub fn we_p(&self) -> f64 {
        crate::physics::particle_weber(
            known(self.particle_density_kg_m3),
            known(self.radius_m),
            known(self.impact_speed_m_s),
            known(self.surface_tension_n_m),
        )
    }

    /// St from the row's own material numbers and speed (NaN when one is unknown).
    pub fn st(&self) -> f64 {
        crate::physics::stokes(
            known(self.particle_density_kg_m3),
            known(self.radius_m),
            known(self.impact_speed_m_s),
            known(self.viscosity_pa_s),
        )
    }

    /// ρ_susp: the column, else φ ρ_p + (1 − φ) ρ_l from the row's numbers (unknown when one is).
    pub fn suspension_density(&self) -> Option<f64> {
        self.suspension_density_kg_m3.or_else(|| {
            Some(crate::physics::suspension_density_kg_m3(
                self.packing_fraction?,
                self.particle_density_kg_m3?,
                self.liquid_density_kg_m3?,
            ))
        })
    }

    /// The drop's Weber number and its error: the columns, else computed from the row's
    /// ρ_susp, U, D₀ and σ ([`drop_weber`]); `None` when a number is unknown.
    pub fn drop_weber_with_err(&self) -> Option<(f64, Option<f64>)> {
        if let Some(we) = self.drop_weber {
            return Some((we, self.drop_weber_err));
        }
        drop_weber(
            self.suspension_density()?,
            self.impact_speed_m_s?,
            self.impact_speed_err_m_s,
            self.d0_m?,
            self.d0_err_m,
            self.surface_tension_n_m?,
        )
    }

    /// The cell of column `name` as plain text (`Display` of the value, empty when unknown), for
    /// tables that write a chosen set of the columns.
    pub fn cell(&self, name: &str) -> Result<String> {
        fn text<T: std::fmt::Display>(v: &Option<T>) -> String {
            v.as_ref().map(|v| v.to_string()).unwrap_or_default()
        }
        Ok(match name {
            "run_id" => self.run_id.clone(),
            "video" => self.video.clone(),
            "particle" => text(&self.particle),
            "liquid" => text(&self.liquid),
            "radius_m" => text(&self.radius_m),
            "particle_density_kg_m3" => text(&self.particle_density_kg_m3),
            "viscosity_pa_s" => text(&self.viscosity_pa_s),
            "surface_tension_n_m" => text(&self.surface_tension_n_m),
            "impact_speed_m_s" => text(&self.impact_speed_m_s),
            "impact_speed_err_m_s" => text(&self.impact_speed_err_m_s),
            "particle_weber" => text(&self.particle_weber),
            "stokes" => text(&self.stokes),
            "splashed" => text(&self.splashed),
            "ejected_count" => text(&self.ejected_count),
            "bounced" => text(&self.bounced),
            "ep_over_ek" => text(&self.ep_over_ek),
            "max_rise_m" => text(&self.max_rise_m),
            "d0_m" => text(&self.d0_m),
            "d0_err_m" => text(&self.d0_err_m),
            "beta_max" => text(&self.beta_max),
            "beta_max_err" => text(&self.beta_max_err),
            "beta_max_time_s" => text(&self.beta_max_time_s),
            "contact_time_s" => text(&self.contact_time_s),
            "contact_time_err_s" => text(&self.contact_time_err_s),
            "takeoff_speed_m_s" => text(&self.takeoff_speed_m_s),
            "takeoff_speed_err_m_s" => text(&self.takeoff_speed_err_m_s),
            "restitution" => text(&self.restitution),
            "restitution_err" => text(&self.restitution_err),
            "liquid_density_kg_m3" => text(&self.liquid_density_kg_m3),
            "packing_fraction" => text(&self.packing_fraction),
            "suspension_density_kg_m3" => text(&self.suspension_density_kg_m3),
            "drop_weber" => text(&self.drop_weber),
            "drop_weber_err" => text(&self.drop_weber_err),
            "origin" => text(&self.origin),
            "status" => self.status.clone(),
            "error" => text(&self.error),
            other => return Err(Error::Failed(format!("outcomes table: no column `{other}` to write"))),
        })
    }
}

/// The drop's Weber number We = ρ_susp U² D₀ / σ, with its error from those of U and D₀ in
/// quadrature (δWe/We = √((2 δU/U)² + (δD₀/D₀)²); `None` when either error is unknown). `None`
/// when σ is 0 or a number is not finite and positive.
pub fn drop_weber(
    suspension_density_kg_m3: f64,
    impact_speed_m_s: f64,
    impact_speed_err_m_s: Option<f64>,
    d0_m: f64,
    d0_err_m: Option<f64>,
    surface_tension_n_m: f64,
) -> Option<(f64, Option<f64>)> {
    let positive = |v: f64| v > 0.0 && v.is_finite();
    if ![suspension_density_kg_m3, impact_speed_m_s, d0_m, surface_tension_n_m].into_iter().all(positive) {
        return None;
    }
    let we = suspension_density_kg_m3 * impact_speed_m_s * impact_speed_m_s * d0_m / surface_tension_n_m;
    let err = match (impact_speed_err_m_s, d0_err_m) {
        (Some(du), Some(dd)) if du >= 0.0 && dd >= 0.0 => {
            Some(we * ((2.0 * du / impact_speed_m_s).powi(2) + (dd / d0_m).powi(2)).sqrt())
        }
        _ => None,
    };
    Some((we, err))
}

/// A number a row may lack, NaN when it does (a row as read always has the required ones).
pub fn known(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// `outcomes.csv` as `batch` writes it: every field of [`Outcome`], [`OUTCOME_COLUMNS`] first.
pub fn outcomes_csv(outcomes: &[Outcome]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for o in outcomes {
        w.serialize(o).map_err(|e| Error::Failed(e.to_string()))?;
    }
    w.into_inner().map_err(|e| Error::Failed(e.to_string()))
}

/// An outcomes table with only `columns`, in that order, each cell as [`Outcome::cell`] gives it.
pub fn outcomes_csv_with_columns(outcomes: &[Outcome], columns: &[&str]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(columns).map_err(|e| Error::Failed(e.to_string()))?;
    for o in outcomes {
        let cells = columns.iter().map(|c| o.cell(c)).collect::<Result<Vec<String>>>()?;
        w.write_record(&cells).map_err(|e| Error::Failed(e.to_string()))?;
    }
    w.into_inner().map_err(|e| Error::Failed(e.to_string()))
}

/// A table as read: the good rows and what was left out.
#[derive(Debug, Clone, Default)]
pub struct OutcomeTable {
    pub rows: Vec<Outcome>,
    /// Rows with `status = failed`: (line, run_id, error text).
    pub failed: Vec<(u64, String, String)>,
}

/// Read an outcomes CSV.
pub fn read_outcomes(path: &Path) -> Result<OutcomeTable> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_outcomes(path, &text)
}

/// Parse outcomes CSV text; `path` names the file in messages.
pub fn parse_outcomes(path: &Path, text: &str) -> Result<OutcomeTable> {
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let headers: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::input(path, "line 1", format!("cannot read the header: {e}")))?
        .iter()
        .map(|h| h.to_string())
        .collect();
    let cols = Columns::new(path, &headers, &REQUIRED_COLUMNS)?;
    let mut table = OutcomeTable::default();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            Error::input(path, format!("line {line}"), format!("malformed CSV row: {e}"))
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let cell = |name: &str| cols.get(&rec, name);
        let status = cell("status").unwrap_or("ok").to_ascii_lowercase();
        let run_id = cell("run_id").unwrap_or("").to_string();
        match status.as_str() {
            "" | "ok" => {}
            "failed" => {
                table.failed.push((line, run_id, cell("error").unwrap_or("").to_string()));
                continue;
            }
            other => {
                return Err(Error::input(
                    path,
                    format!("line {line}, column status"),
                    format!("expected `ok` or `failed`, found `{other}`"),
                ))
            }
        }
        let req_str = |name: &str| -> Result<String> {
            match cell(name) {
                Some(s) if !s.is_empty() => Ok(s.to_string()),
                _ => Err(Error::input(
                    path,
                    format!("line {line}, column {name}"),
                    "empty: a value is required",
                )),
            }
        };
        let num = |name: &str| -> Result<Option<f64>> {
            match cell(name) {
                None | Some("") => Ok(None),
                Some(s) if s.eq_ignore_ascii_case("nan") || s.eq_ignore_ascii_case("null") => Ok(None),
                Some(s) => s.parse::<f64>().map(Some).map_err(|_| {
                    Error::input(
                        path,
                        format!("line {line}, column {name}"),
                        format!("expected a number, found `{s}`"),
                    )
                }),
            }
        };
        let positive = |name: &str| -> Result<f64> {
            match num(name)? {
                Some(v) if v > 0.0 && v.is_finite() => Ok(v),
                Some(v) => Err(Error::input(
                    path,
                    format!("line {line}, column {name}"),
                    format!("expected a positive number, found {v}"),
                )),
                None => Err(Error::input(
                    path,
                    format!("line {line}, column {name}"),
                    "empty: a value is required",
                )),
            }
        };
        let boolean = |name: &str| -> Result<Option<bool>> {
            match cell(name).map(|s| s.to_ascii_lowercase()) {
                None => Ok(None),
                Some(s) => match s.as_str() {
                    "" | "null" | "na" => Ok(None),
                    "true" | "1" | "yes" => Ok(Some(true)),
                    "false" | "0" | "no" => Ok(Some(false)),
                    _ => Err(Error::input(
                        path,
                        format!("line {line}, column {name}"),
                        format!("expected true or false, found `{s}`"),
                    )),
                },
            }
        };
        let ejected_count = match num("ejected_count")? {
            Some(v) if v >= 0.0 && v.fract() == 0.0 => Some(v as usize),
            Some(v) => {
                return Err(Error::input(
                    path,
                    format!("line {line}, column ejected_count"),
                    format!("expected a whole number ≥ 0, found {v}"),
                ))
            }
            None => None,
        };
        let surface_tension = num("surface_tension_n_m")?.ok_or_else(|| {
            Error::input(
                path,
                format!("line {line}, column surface_tension_n_m"),
                "empty: a value is required",
            )
        })?;
        if surface_tension.is_nan() || surface_tension < 0.0 {
            return Err(Error::input(
                path,
                format!("line {line}, column surface_tension_n_m"),
                format!("expected a number ≥ 0, found {surface_tension}"),
            ));
        }
        let whole = |name: &str| -> Result<Option<usize>> {
            match num(name)? {
                Some(v) if v >= 0.0 && v.fract() == 0.0 => Ok(Some(v as usize)),
                Some(v) => Err(Error::input(
                    path,
                    format!("line {line}, column {name}"),
                    format!("expected a whole number ≥ 0, found {v}"),
                )),
                None => Ok(None),
            }
        };
        let view = match cell("view").map(|s| s.to_ascii_lowercase()) {
            None => None,
            Some(s) => match s.as_str() {
                "" => None,
                "side" => Some(View::Side),
                "bottom" => Some(View::Bottom),
                _ => {
                    return Err(Error::input(
                        path,
                        format!("line {line}, column view"),
                        format!("expected `side` or `bottom`, found `{s}`"),
                    ))
                }
            },
        };
        let text = |name: &str| cell(name).filter(|s| !s.is_empty()).map(String::from);
        table.rows.push(Outcome {
            view,
            impact_speed_source: text("impact_speed_source"),
            detached: boolean("detached")?,
            impact_frame: whole("impact_frame")?,
            frames: whole("frames")?,
            d0_m: num("d0_m")?,
            d0_err_m: num("d0_err_m")?,
            beta_max: num("beta_max")?,
            beta_max_err: num("beta_max_err")?,
            beta_max_time_s: num("beta_max_time_s")?,
            contact_time_s: num("contact_time_s")?,
            contact_time_err_s: num("contact_time_err_s")?,
            takeoff_speed_m_s: num("takeoff_speed_m_s")?,
            takeoff_speed_err_m_s: num("takeoff_speed_err_m_s")?,
            restitution: num("restitution")?,
            restitution_err: num("restitution_err")?,
            ejected_diameter_median_um: num("ejected_diameter_median_um")?,
            ejected_diameter_q1_um: num("ejected_diameter_q1_um")?,
            ejected_diameter_q3_um: num("ejected_diameter_q3_um")?,
            ejected_speed_median_m_s: num("ejected_speed_median_m_s")?,
            ejected_speed_q1_m_s: num("ejected_speed_q1_m_s")?,
            ejected_speed_q3_m_s: num("ejected_speed_q3_m_s")?,
            ejected_total_area_m2: num("ejected_total_area_m2")?,
            liquid_density_kg_m3: num("liquid_density_kg_m3")?,
            packing_fraction: num("packing_fraction")?,
            suspension_density_kg_m3: num("suspension_density_kg_m3")?,
            drop_weber: num("drop_weber")?,
            drop_weber_err: num("drop_weber_err")?,
            manifest_line: whole("manifest_line")?.unwrap_or(0),
            line,
            video: cell("video").unwrap_or("").to_string(),
            particle: Some(req_str("particle")?),
            liquid: Some(req_str("liquid")?),
            radius_m: Some(positive("radius_m")?),
            particle_density_kg_m3: Some(positive("particle_density_kg_m3")?),
            viscosity_pa_s: Some(positive("viscosity_pa_s")?),
            surface_tension_n_m: Some(surface_tension),
            impact_speed_m_s: Some(positive("impact_speed_m_s")?),
            impact_speed_err_m_s: num("impact_speed_err_m_s")?,
            // Written by `batch`, not required and not checked: the readers compute their own.
            particle_weber: cell("particle_weber").and_then(|s| s.parse().ok()),
            stokes: cell("stokes").and_then(|s| s.parse().ok()),
            splashed: boolean("splashed")?,
            ejected_count,
            bounced: boolean("bounced")?,
            ep_over_ek: num("ep_over_ek")?,
            max_rise_m: num("max_rise_m")?,
            status: "ok".into(),
            origin: cell("origin").filter(|s| !s.is_empty()).map(|s| s.to_string()),
            run_id,
            ..Outcome::default()
        });
    }
    Ok(table)
}

/// Column lookup by name for a CSV file, with the checks every table reader in the crate wants.
#[derive(Debug, Clone)]
pub struct Columns {
    index: HashMap<String, usize>,
}

impl Columns {
    /// Index `headers`, failing with a message naming `path` and the column when a required one
    /// is missing or present in another unit.
    pub fn new(path: &Path, headers: &[String], required: &[&str]) -> Result<Self> {
        let index: HashMap<String, usize> =
            headers.iter().enumerate().map(|(i, h)| (h.trim().to_string(), i)).collect();
        for name in required {
            if index.contains_key(*name) {
                continue;
            }
            if let Some(other) = same_quantity_other_unit(name, headers) {
                return Err(Error::input(
                    path,
                    format!("column {other}"),
                    format!(
                        "expected `{name}` (SI units: {}); `{other}` holds the same quantity in other units: \
                         convert it to SI and rename the column",
                        unit_words(name)
                    ),
                ));
            }
            return Err(Error::input(
                path,
                format!("column {name}"),
                format!("missing required column `{name}` (the header has: {})", headers.join(", ")),
            ));
        }
        Ok(Columns { index })
    }

    /// The trimmed cell of `name` in `rec`, or `None` when the table has no such column.
    pub fn get<'r>(&self, rec: &'r csv::StringRecord, name: &str) -> Option<&'r str> {
        self.index.get(name).and_then(|&i| rec.get(i)).map(|s| s.trim())
    }

    /// Whether the table has the column.
    pub fn has(&self, name: &str) -> bool {
        self.index.contains_key(name)
    }
}

fn unit_suffix(name: &str) -> Option<&'static str> {
    UNIT_SUFFIXES.iter().copied().find(|s| name.ends_with(s) && name.len() > s.len())
}

fn unit_words(name: &str) -> &'static str {
    match unit_suffix(name) {
        Some("_kg_m3") => "kg/m³",
        Some("_pa_s") => "Pa·s",
        Some("_m_s") => "m/s",
        Some("_n_m") => "N/m",
        Some("_j") => "J",
        Some("_m") => "m",
        Some("_s") => "s",
        _ => "as named",
    }
}

/// A header that names the quantity of `expected` with a different unit suffix: same stem, then
/// an underscore and something else (`impact_speed_mm_s` for `impact_speed_m_s`, `radius_um`
/// for `radius_m`).
fn same_quantity_other_unit(expected: &str, headers: &[String]) -> Option<String> {
    let suffix = unit_suffix(expected)?;
    let stem = &expected[..expected.len() - suffix.len()];
    headers
        .iter()
        .map(|h| h.trim())
        .find(|h| {
            *h != expected
                && h.starts_with(stem)
                && h[stem.len()..].starts_with('_')
                && !h[stem.len() + 1..].contains("err")
                // What follows must look like a unit (mm_s, um, mpa_s, g_cm3), not another
                // quantity of the same stem (radius_spread_m).
                && h[stem.len() + 1..].split('_').all(|t| !t.is_empty() && t.len() <= 4)
        })
        .map(|h| h.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "run_id,video,particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,\
surface_tension_n_m,impact_speed_m_s,impact_speed_err_m_s,particle_weber,stokes,splashed,ejected_count,\
bounced,ep_over_ek,max_rise_m,status,error";

    #[test]
    fn reads_rows_in_any_column_order_and_skips_failed_ones() {
        let text = format!(
            "{HEADER}\nr1,a.cine,P2,water,138e-6,3840,1e-3,0.072,1.2,0.01,,,true,3,false,,,ok,\n\
             r2,b.cine,P2,water,138e-6,3840,1e-3,0.072,1.0,,,,,,,,,failed,no drop found\n"
        );
        let t = parse_outcomes(Path::new("o.csv"), &text).unwrap();
        assert_eq!(t.rows.len(), 1);
        assert_eq!(t.rows[0].splashed, Some(true));
        assert_eq!(t.rows[0].ejected_count, Some(3));
        assert_eq!(t.failed, vec![(3, "r2".to_string(), "no drop found".to_string())]);
        let reordered = "splashed,impact_speed_m_s,liquid,particle,extra,surface_tension_n_m,viscosity_pa_s,\
radius_m,particle_density_kg_m3\n0,0.5,water,P1,x,0.072,0.001,76e-6,2520\n";
        let t = parse_outcomes(Path::new("o.csv"), reordered).unwrap();
        assert_eq!(t.rows[0].particle.as_deref(), Some("P1"));
        assert_eq!(t.rows[0].splashed, Some(false));
        assert_eq!(t.rows[0].impact_speed_m_s, Some(0.5));
    }

    #[test]
    fn a_table_of_chosen_columns_reads_back_as_written() {
        let row = Outcome {
            run_id: "r1".into(),
            video: "synthetic:r1".into(),
            particle: Some("P2".into()),
            liquid: Some("water".into()),
            radius_m: Some(138e-6),
            particle_density_kg_m3: Some(3840.0),
            viscosity_pa_s: Some(1e-3),
            surface_tension_n_m: Some(0.072),
            impact_speed_m_s: Some(1.25),
            splashed: Some(true),
            ejected_count: Some(2),
            origin: Some("synthetic".into()),
            status: "ok".into(),
            ..Outcome::default()
        };
        let columns = ["run_id", "video", "particle", "liquid", "radius_m", "particle_density_kg_m3"]
            .into_iter()
            .chain(["viscosity_pa_s", "surface_tension_n_m", "impact_speed_m_s", "bounced", "splashed"])
            .chain(["ejected_count", "origin", "status"])
            .collect::<Vec<_>>();
        let text =
            String::from_utf8(outcomes_csv_with_columns(std::slice::from_ref(&row), &columns).unwrap())
                .unwrap();
        assert_eq!(
            text.lines().nth(1),
            Some("r1,synthetic:r1,P2,water,0.000138,3840,0.001,0.072,1.25,,true,2,synthetic,ok")
        );
        let back = parse_outcomes(Path::new("o.csv"), &text).unwrap();
        assert_eq!(back.rows, vec![Outcome { line: 2, ..row }]);
        assert!(outcomes_csv_with_columns(&[], &["no_such_column"]).is_ok());
        assert!(Outcome::default().cell("no_such_column").is_err());
    }

    #[test]
    fn batch_writes_the_fixed_columns_then_the_run_fields_and_no_read_only_ones() {
        let text = String::from_utf8(outcomes_csv(&[Outcome::default()]).unwrap()).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        assert_eq!(header[..OUTCOME_COLUMNS.len()], OUTCOME_COLUMNS[..]);
        assert_eq!(header.last(), Some(&"manifest_line"));
        assert!(!header.contains(&"origin") && !header.contains(&"line"), "{header:?}");
    }

    /// A row with every field `batch` writes set.
    fn full_row() -> Outcome {
        Outcome {
            run_id: "r7".into(),
            video: "films/r7.cine".into(),
            particle: Some("P2".into()),
            liquid: Some("water".into()),
            radius_m: Some(138e-6),
            particle_density_kg_m3: Some(3840.0),
            viscosity_pa_s: Some(1e-3),
            surface_tension_n_m: Some(0.072),
            impact_speed_m_s: Some(1.234),
            impact_speed_err_m_s: Some(0.011),
            particle_weber: Some(11.2),
            stokes: Some(145.3),
            splashed: Some(false),
            ejected_count: Some(2),
            bounced: Some(true),
            ep_over_ek: Some(0.081),
            max_rise_m: Some(6.3e-3),
            status: "ok".into(),
            error: None,
            view: Some(View::Side),
            impact_speed_source: Some("measured".into()),
            detached: Some(true),
            impact_frame: Some(41),
            frames: Some(300),
            d0_m: Some(2.61e-3),
            d0_err_m: Some(0.013e-3),
            beta_max: Some(1.42),
            beta_max_err: Some(0.011),
            beta_max_time_s: Some(1.5e-3),
            contact_time_s: Some(4.2e-3),
            contact_time_err_s: Some(1.0 / 3000.0),
            takeoff_speed_m_s: Some(0.37),
            takeoff_speed_err_m_s: Some(0.004),
            restitution: Some(0.2998),
            restitution_err: Some(0.0041),
            ejected_diameter_median_um: Some(310.0),
            ejected_diameter_q1_um: Some(280.0),
            ejected_diameter_q3_um: Some(330.0),
            ejected_speed_median_m_s: Some(0.8),
            ejected_speed_q1_m_s: Some(0.7),
            ejected_speed_q3_m_s: Some(0.95),
            ejected_total_area_m2: Some(1.6e-7),
            liquid_density_kg_m3: Some(998.0),
            packing_fraction: Some(0.59),
            suspension_density_kg_m3: Some(0.59 * 3840.0 + 0.41 * 998.0),
            drop_weber: Some(123.4),
            drop_weber_err: Some(2.5),
            manifest_line: 8,
            origin: None,
            line: 0,
        }
    }

    #[test]
    fn a_batch_table_reads_back_whole_with_the_drop_weber_columns() {
        let row = full_row();
        let text = String::from_utf8(outcomes_csv(std::slice::from_ref(&row)).unwrap()).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        for c in [
            "liquid_density_kg_m3",
            "packing_fraction",
            "suspension_density_kg_m3",
            "drop_weber",
            "drop_weber_err",
        ] {
            assert!(header.contains(&c), "{c} not in {header:?}");
        }
        let back = parse_outcomes(Path::new("o.csv"), &text).unwrap();
        assert_eq!(back.rows, vec![Outcome { line: 2, ..row.clone() }]);
        // The written columns win over a recomputation; without them We comes from the row.
        assert_eq!(row.drop_weber_with_err(), Some((123.4, Some(2.5))));
        let bare = Outcome { drop_weber: None, drop_weber_err: None, suspension_density_kg_m3: None, ..row };
        let rho = 0.59 * 3840.0 + (1.0 - 0.59) * 998.0;
        let we = rho * 1.234 * 1.234 * 2.61e-3 / 0.072;
        let err = we * ((2.0 * 0.011 / 1.234f64).powi(2) + (0.013f64 / 2.61).powi(2)).sqrt();
        let (w, e) = bare.drop_weber_with_err().unwrap();
        assert!((w - we).abs() < 1e-9 * we && (e.unwrap() - err).abs() < 1e-9 * err, "{w} ± {e:?}");
        // No error of U (a speed from the manifest): We known, its error unknown.
        let no_err = Outcome { impact_speed_err_m_s: None, ..bare.clone() };
        assert_eq!(no_err.drop_weber_with_err().map(|w| w.1), Some(None));
        // No liquid density: unknown.
        assert_eq!(Outcome { liquid_density_kg_m3: None, ..bare }.drop_weber_with_err(), None);
    }

    #[test]
    fn a_table_written_before_the_metrics_reads_them_as_unknown() {
        let text =
            format!("{HEADER}\nr1,a.cine,P2,water,138e-6,3840,1e-3,0.072,1.2,0.01,,,true,3,false,,,ok,\n");
        let t = parse_outcomes(Path::new("o.csv"), &text).unwrap();
        let r = &t.rows[0];
        assert_eq!((r.d0_m, r.beta_max, r.restitution), (None, None, None));
        assert_eq!(
            (r.liquid_density_kg_m3, r.packing_fraction, r.suspension_density_kg_m3),
            (None, None, None)
        );
        assert_eq!((r.drop_weber, r.drop_weber_err, r.drop_weber_with_err()), (None, None, None));
        let bad = format!("{HEADER},drop_weber\nr1,a.cine,P2,water,138e-6,3840,1e-3,0.072,1.2,0.01,,,true,3,false,,,ok,,big\n");
        let e = parse_outcomes(Path::new("o.csv"), &bad).unwrap_err().to_string();
        assert!(e.contains("line 2, column drop_weber: expected a number, found `big`"), "{e}");
    }

    #[test]
    fn another_unit_is_named_as_such() {
        let text = HEADER
            .replace("impact_speed_m_s,impact_speed_err_m_s", "impact_speed_mm_s,impact_speed_err_mm_s");
        let e = parse_outcomes(Path::new("o.csv"), &format!("{text}\n")).unwrap_err().to_string();
        assert!(e.contains("o.csv: column impact_speed_mm_s: expected `impact_speed_m_s`"), "{e}");
        let text = HEADER.replace("radius_m,", "radius_spread_m,");
        let e = parse_outcomes(Path::new("o.csv"), &format!("{text}\n")).unwrap_err().to_string();
        assert!(e.contains("column radius_m: missing required column"), "{e}");
        let text = HEADER.replace("radius_m", "radius_um");
        let e = parse_outcomes(Path::new("o.csv"), &format!("{text}\n")).unwrap_err().to_string();
        assert!(e.contains("column radius_um"), "{e}");
    }

    #[test]
    fn missing_columns_and_bad_cells_are_named() {
        let text = HEADER.replace("viscosity_pa_s,", "");
        let e = parse_outcomes(Path::new("o.csv"), &format!("{text}\n")).unwrap_err().to_string();
        assert!(e.contains("column viscosity_pa_s: missing required column"), "{e}");
        let text = format!("{HEADER}\nr1,a,P2,water,138e-6,3840,1e-3,0.072,fast,,,,true,,,,,ok,\n");
        let e = parse_outcomes(Path::new("o.csv"), &text).unwrap_err().to_string();
        assert!(e.contains("line 2, column impact_speed_m_s: expected a number, found `fast`"), "{e}");
        let text = format!("{HEADER}\nr1,a,P2,water,138e-6,3840,1e-3,0.072,1,,,,maybe,,,,,ok,\n");
        let e = parse_outcomes(Path::new("o.csv"), &text).unwrap_err().to_string();
        assert!(e.contains("column splashed: expected true or false"), "{e}");
    }
}
