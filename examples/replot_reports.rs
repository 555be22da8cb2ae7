//! Redraw the committed reports' plots from their tables, without rerunning what made them (the
//! tables keep the measurements, wall times included, that a rerun would change):
//!
//!     cargo run --release --example replot_reports -- tradeoff reports/tradeoff
//!     cargo run --release --example replot_reports -- calibration reports/calibration/run
//!
//! `tradeoff DIR` rebuilds each ladder from `DIR/tradeoff.csv` (and `analysis_tradeoff.csv`),
//! the rungs' groups from the plot tables beside them and the title from the SVG, and writes the
//! SVG and its plot table again. `calibration DIR` redraws `DIR/convergence.svg` from
//! `trace.csv` and `calibration.json`.

use splashlab::calibrate::{convergence_plots, read_convergence_rows};
use splashlab::study::tradeoff::{Ladder, Rung, PRESETS};
use std::path::Path;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.iter().map(|s| s.as_str()).collect::<Vec<_>>().as_slice() {
        ["tradeoff", dir] => {
            for (id, highlights) in [("tradeoff", &PRESETS[..]), ("analysis_tradeoff", &[][..])] {
                if Path::new(dir).join(format!("{id}.csv")).is_file() {
                    replot_ladder(Path::new(dir), id, highlights)?;
                }
            }
            Ok(())
        }
        ["calibration", dir] => replot_convergence(Path::new(dir)),
        _ => Err("usage: replot_reports tradeoff DIR | calibration DIR".into()),
    }
}

fn replot_ladder(dir: &Path, id: &str, highlights: &[(&str, &str)]) -> Res<()> {
    let table = std::fs::read_to_string(dir.join(format!("{id}.csv")))?;
    let plot_table = std::fs::read_to_string(dir.join(format!("{id}_plot.csv")))?;
    let svg = std::fs::read_to_string(dir.join(format!("{id}.svg")))?;
    let title = svg
        .split_once("<title>")
        .and_then(|(_, t)| t.split_once("</title>"))
        .map(|(t, _)| {
            t.replace("&quot;", "\"").replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
        })
        .ok_or("no <title> in the SVG")?;
    // The group of each rung: the first series (in the plot table) that labels a point by it.
    let mut plot = csv::Reader::from_reader(plot_table.as_bytes());
    let front_error = plot.headers()?.get(3).ok_or("plot table: no y column")?.to_string();
    let mut group_of = std::collections::BTreeMap::new();
    for rec in plot.records() {
        let rec = rec?;
        let (series, label) = (rec.get(0).unwrap_or(""), rec.get(8).unwrap_or(""));
        if series != "Pareto front" && !series.starts_with("preset ") {
            group_of.entry(label.to_string()).or_insert(series.to_string());
        }
    }
    let mut rdr = csv::Reader::from_reader(table.as_bytes());
    let head: Vec<String> = rdr.headers()?.iter().map(|h| h.to_string()).collect();
    let wall = head.iter().position(|h| h == "wall_time_s").ok_or("no wall_time_s column")?;
    let pareto = head.iter().position(|h| h == "pareto").ok_or("no pareto column")?;
    let mut rungs = vec![];
    for rec in rdr.records() {
        let rec = rec?;
        let setting = rec.get(0).unwrap_or("").to_string();
        rungs.push(Rung {
            group: group_of.get(&setting).cloned().ok_or(format!("no group for rung {setting}"))?,
            values: (1..wall).map(|i| (head[i].clone(), rec.get(i).unwrap_or("").to_string())).collect(),
            wall_time_s: rec.get(wall).unwrap_or("").parse()?,
            errors: (wall + 1..pareto)
                .map(|i| (head[i].clone(), rec.get(i).unwrap_or("").parse().unwrap_or(f64::NAN)))
                .collect(),
            pareto: rec.get(pareto) == Some("true"),
            setting,
        });
    }
    let ladder = Ladder { title, reference: String::new(), front_error, rungs };
    let p = ladder.plot(id, highlights);
    std::fs::write(dir.join(format!("{id}.svg")), p.to_svg())?;
    std::fs::write(dir.join(format!("{id}_plot.csv")), p.to_csv())?;
    eprintln!("{}", dir.join(format!("{id}.svg")).display());
    Ok(())
}

fn replot_convergence(dir: &Path) -> Res<()> {
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("calibration.json"))?)?;
    let targets: Vec<(String, f64)> = cal["targets"]
        .as_array()
        .ok_or("calibration.json: no targets")?
        .iter()
        .enumerate()
        .map(|(t, v)| {
            let name = v["name"].as_str().map(|s| s.to_string()).unwrap_or(format!("target {t}"));
            // Files written before the rename name We_p `we_p`.
            let target = v.get("target_particle_weber").or_else(|| v.get("target_we_p"));
            (name, target.and_then(|t| t.as_f64()).unwrap_or(f64::NAN))
        })
        .collect();
    let we_p: Vec<f64> = cal
        .get("particle_weber")
        .or_else(|| cal.get("we_p"))
        .and_then(|v| v.as_array())
        .ok_or("calibration.json: no particle_weber")?
        .iter()
        .filter_map(|v| v.as_f64())
        .collect();
    let rows = read_convergence_rows(&dir.join("trace.csv"), targets.len())?;
    let svg = splashlab::svg::stacked(&convergence_plots(&targets, &we_p, &rows));
    std::fs::write(dir.join("convergence.svg"), svg)?;
    eprintln!("{}", dir.join("convergence.svg").display());
    Ok(())
}
