//! The restored energy and the bounces of a finished simulator sweep, point by point: each point
//! of the plan (one set of swept values) taken over its seeds as the median and range of
//! `restored_energy_ratio` and the count of runs that `bounced` (and `splashed`), beside the drop
//! to particle size ratio the runs had. `splashlab sweep map` writes it as a table (CSV) and a
//! plot (SVG) against one swept parameter; `reports/bounce-2d/` is made this way.

use crate::error::{Error, Result};
use crate::fsutil;
use crate::sim::observe::BOUNCE_RATIO;
use crate::svg::{self, Axis, Marker, Plot, Point, Scale, Series};
use crate::sweep::collect::Row;
use crate::sweep::manifest::Manifest;
use crate::sweep::plan::describe;
use std::collections::BTreeMap;
use std::path::Path;

/// Restored energies below this are drawn at it on the plot's log axis (a drop that never moves
/// up restores 0); the table keeps the values.
pub const PLOT_FLOOR: f64 = 1e-6;

/// One point of the plan over its seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPoint {
    /// The point's swept values.
    pub values: BTreeMap<String, toml::Value>,
    /// The seeds that ran, in plan order.
    pub seeds: Vec<u64>,
    /// Runs that bounced (`bounced` in their summaries).
    pub bounced: usize,
    /// Runs that splashed.
    pub splashed: usize,
    /// Median of the runs' restored energy (v_up,max / U₀)² (the mean of the middle two for an
    /// even count).
    pub restored_median: f64,
    /// Smallest restored energy.
    pub restored_min: f64,
    /// Largest restored energy.
    pub restored_max: f64,
    /// St of the runs (the first run's; null when μ = 0).
    pub stokes: Option<f64>,
    /// Particle diameter d = 2 r_p = 2 t₀ U₀ (m).
    pub particle_diameter_m: f64,
    /// Median over the seeds of the drop's packed diameter D (`packing.diameter_m`, m).
    pub drop_diameter_m: f64,
    /// Median particle count.
    pub particles_median: f64,
}

impl MapPoint {
    /// Runs at this point.
    pub fn runs(&self) -> usize {
        self.seeds.len()
    }

    /// D/d.
    pub fn size_ratio(&self) -> f64 {
        self.drop_diameter_m / self.particle_diameter_m
    }
}

/// The median of `v` (sorted here; the mean of the middle two for an even count).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// What one run contributes, read from its summary.
struct RunValues {
    restored: f64,
    bounced: bool,
    splashed: bool,
    stokes: Option<f64>,
    particle_diameter_m: f64,
    drop_diameter_m: f64,
    particles: f64,
}

fn run_values(dir: &Path, row: &Row) -> Result<RunValues> {
    let path = Manifest::case_dir(dir, &row.case.id).join("summary.json");
    let s = &row.summary;
    let missing = |field: &str, what: &str| Error::input(&path, field, format!("expected {what}"));
    let number =
        |field: &str| s.get(field).and_then(|v| v.as_f64()).ok_or_else(|| missing(field, "a number"));
    let flag =
        |field: &str| s.get(field).and_then(|v| v.as_bool()).ok_or_else(|| missing(field, "true or false"));
    let drop_diameter_m = s
        .get("packing")
        .and_then(|p| p.get("diameter_m"))
        .and_then(|v| v.as_f64())
        .ok_or_else(|| missing("packing.diameter_m", "a number (the simulator's summary)"))?;
    Ok(RunValues {
        restored: number("restored_energy_ratio")?,
        bounced: flag("bounced")?,
        splashed: flag("splashed")?,
        stokes: s.get("stokes").and_then(|v| v.as_f64()),
        particle_diameter_m: 2.0 * number("t0_s")? * number("impact_speed_m_s")?,
        drop_diameter_m,
        particles: number("particles")?,
    })
}

/// One point's swept values and its runs (seed, values).
type Group = (BTreeMap<String, toml::Value>, Vec<(u64, RunValues)>);

/// The map of a sweep's finished cases `rows` (as [`collect::read`](crate::sweep::collect::read)
/// gives them; `dir` is the sweep folder, named in errors): one [`MapPoint`] per point of the
/// plan that has a finished case, in plan order.
pub fn build(dir: &Path, rows: &[Row]) -> Result<Vec<MapPoint>> {
    let mut order: Vec<String> = Vec::new();
    let mut groups: BTreeMap<String, Group> = BTreeMap::new();
    for row in rows {
        let key = describe(&row.case.values);
        let run = run_values(dir, row)?;
        groups
            .entry(key.clone())
            .or_insert_with(|| {
                order.push(key);
                (row.case.values.clone(), Vec::new())
            })
            .1
            .push((row.case.seed, run));
    }
    Ok(order
        .iter()
        .map(|key| {
            let (values, runs) = &groups[key];
            let restored: Vec<f64> = runs.iter().map(|(_, r)| r.restored).collect();
            MapPoint {
                values: values.clone(),
                seeds: runs.iter().map(|(s, _)| *s).collect(),
                bounced: runs.iter().filter(|(_, r)| r.bounced).count(),
                splashed: runs.iter().filter(|(_, r)| r.splashed).count(),
                restored_median: median(&restored),
                restored_min: restored.iter().copied().fold(f64::INFINITY, f64::min),
                restored_max: restored.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                stokes: runs[0].1.stokes,
                particle_diameter_m: runs[0].1.particle_diameter_m,
                drop_diameter_m: median(&runs.iter().map(|(_, r)| r.drop_diameter_m).collect::<Vec<_>>()),
                particles_median: median(&runs.iter().map(|(_, r)| r.particles).collect::<Vec<_>>()),
            }
        })
        .collect())
}

/// The columns after the swept parameters.
pub const COLUMNS: [&str; 12] = [
    "stokes",
    "particle_diameter_m",
    "drop_diameter_m",
    "drop_to_particle_diameter_ratio",
    "particles_median",
    "runs",
    "bounced_runs",
    "splashed_runs",
    "restored_energy_ratio_median",
    "restored_energy_ratio_min",
    "restored_energy_ratio_max",
    "seeds",
];

/// The map as CSV: the swept parameters (dotted scene paths, their units in their names), then
/// [`COLUMNS`]. `drop_diameter_m` is the packed drop's (the median over seeds), d = 2 r_p.
pub fn to_csv(parameters: &[String], points: &[MapPoint]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| Error::Failed(format!("the map's table: {e}"));
    let mut header: Vec<String> = parameters.to_vec();
    header.extend(COLUMNS.iter().map(|c| c.to_string()));
    w.write_record(&header).map_err(csv_err)?;
    for p in points {
        let mut rec: Vec<String> =
            parameters.iter().map(|k| p.values.get(k).map(value_cell).unwrap_or_default()).collect();
        rec.extend([
            p.stokes.map(svg::num_csv).unwrap_or_default(),
            svg::num_csv(p.particle_diameter_m),
            svg::num_csv(p.drop_diameter_m),
            svg::num_csv(p.size_ratio()),
            svg::num_csv(p.particles_median),
            p.runs().to_string(),
            p.bounced.to_string(),
            p.splashed.to_string(),
            svg::num_csv(p.restored_median),
            svg::num_csv(p.restored_min),
            svg::num_csv(p.restored_max),
            p.seeds.iter().map(|s| s.to_string()).collect::<Vec<_>>().join(";"),
        ]);
        w.write_record(&rec).map_err(csv_err)?;
    }
    w.into_inner().map_err(|e| Error::Failed(e.to_string()))
}

fn value_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn value_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

const COLORS: [&str; 8] =
    ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2"];
const MARKERS: [Marker; 6] =
    [Marker::Circle, Marker::Square, Marker::Triangle, Marker::Diamond, Marker::TriangleDown, Marker::Cross];

/// The plot of the median restored energy (bars: the range over seeds) against the swept
/// parameter `x`, one line per combination of the other parameters, labelled with its D/d; the
/// bounce threshold as a dashed line. `x` must be a numeric swept parameter.
pub fn plot(parameters: &[String], points: &[MapPoint], x: &str, title: &str) -> Result<Plot> {
    if !parameters.iter().any(|p| p == x) {
        return Err(Error::usage(
            "x",
            format!("{x} is not a swept parameter of this sweep (it sweeps {})", parameters.join(", ")),
        ));
    }
    let mut xs: Vec<f64> = Vec::new();
    for p in points {
        let v = p.values.get(x).and_then(value_number).ok_or_else(|| {
            Error::usage("x", format!("{x} takes a value that is not a number at {}", describe(&p.values)))
        })?;
        xs.push(v);
    }
    let x_scale = if xs.iter().all(|&v| v > 0.0) { Scale::Log } else { Scale::Linear };
    let mut plot = Plot::new(
        "bounce_map",
        title,
        Axis::new(x, x, x_scale),
        Axis::new(
            "restored energy (v_up,max / U₀)²: median, bars the range over seeds",
            "restored_energy_ratio_median",
            Scale::Log,
        ),
    );
    // One line per combination of the other parameters, in plan order.
    let mut lines: Vec<(String, Vec<(f64, &MapPoint)>)> = Vec::new();
    for (p, &xv) in points.iter().zip(&xs) {
        let mut others = p.values.clone();
        others.remove(x);
        let key = describe(&others);
        match lines.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push((xv, p)),
            None => lines.push((key, vec![(xv, p)])),
        }
    }
    let floor = |v: f64| v.max(PLOT_FLOOR);
    for (i, (key, mut pts)) in lines.into_iter().enumerate() {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let ratio = median(&pts.iter().map(|(_, p)| p.size_ratio()).collect::<Vec<_>>());
        let particles = median(&pts.iter().map(|(_, p)| p.particles_median).collect::<Vec<_>>());
        let name = format!(
            "D/d = {ratio:.1} ({particles:.0} particles){}",
            if key.is_empty() { String::new() } else { format!(": {key}") }
        );
        let series = Series::new(name, "simulated", COLORS[i % COLORS.len()])
            .marker(MARKERS[i % MARKERS.len()])
            .line(false)
            .points(
                pts.iter()
                    .map(|(xv, p)| {
                        Point {
                            y_err: Some((floor(p.restored_min), floor(p.restored_max))),
                            ..Point::xy(*xv, floor(p.restored_median))
                        }
                        .labelled(format!("bounced {} of {}", p.bounced, p.runs()))
                    })
                    .collect(),
            );
        plot.series.push(series);
    }
    if let (Some(lo), Some(hi)) = (xs.iter().copied().reduce(f64::min), xs.iter().copied().reduce(f64::max)) {
        plot.series.push(
            Series::new("bounce threshold (bounced at or above)", "reference", "#555555")
                .marker(Marker::None)
                .line(true)
                .points(vec![Point::xy(lo, BOUNCE_RATIO), Point::xy(hi, BOUNCE_RATIO)]),
        );
    }
    Ok(plot)
}

/// Write `OUT/NAME.csv` (the table) and `OUT/NAME.svg` (the plot against `x`), each atomically.
pub fn write(
    out: &Path,
    name: &str,
    parameters: &[String],
    points: &[MapPoint],
    x: &str,
    title: &str,
) -> Result<()> {
    let plot = plot(parameters, points, x, title)?;
    std::fs::create_dir_all(out).map_err(|e| Error::write(out, e))?;
    fsutil::write_atomic(&out.join(format!("{name}.csv")), &to_csv(parameters, points)?)?;
    fsutil::write_atomic(&out.join(format!("{name}.svg")), plot.to_svg().as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}
