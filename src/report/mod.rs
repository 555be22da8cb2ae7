//! Reports: plots and the HTML page that puts simulation beside experiment.
//!
//! [`load`] reads every input (outcomes, onsets, simulation and analysis run folders, a
//! calibration) and fails with a message naming the file and the column or field; [`write()`]
//! writes `index.html`, one SVG and one CSV per plot, and the onset probability plots into a
//! folder. The page is self-contained: SVGs inline, the probability plots as `<img>` of files in
//! the same folder, no network. A small script fills `<pre id="selfcheck">` on load with the
//! number of plots, series and points drawn, broken images and script errors, so that a headless
//! browser can check the page.

pub mod calibration_table;
pub mod html;
pub mod metric_plots;
pub mod plots;
pub mod run_details;
pub mod runs;

use crate::error::{Error, Result};
use crate::fit::onset::{compute_onsets, read_onsets, GroupOnset, Onset, OnsetSettings};
use crate::fsutil::write_atomic;
use crate::materials::Materials;
use crate::outcomes::{read_outcomes, Outcome, OutcomeTable};
use runs::{AnalysisRun, SimRun};
use std::path::{Path, PathBuf};

/// The label a series carries for an origin given by a user or a table: `synthetic` (and
/// spellings of it) becomes `synthetic-camera analysis`; `measured` stays; others as given.
pub fn origin_label(s: &str) -> String {
    let l = s.trim().to_ascii_lowercase();
    if l.starts_with("synth") {
        "synthetic-camera analysis".into()
    } else if l.is_empty() || l == "measured" || l == "experiment" {
        "measured".into()
    } else {
        s.trim().to_string()
    }
}

fn row_origin(o: &Outcome, default: &str) -> String {
    o.origin.as_deref().map(origin_label).unwrap_or_else(|| default.to_string())
}

/// The origin label of a particle and liquid's rows: their common origin, or the distinct ones
/// joined with ` + ` (so mixed data are never shown as purely measured).
pub fn group_origin(rows: &[Outcome], particle: &str, liquid: &str, default: &str) -> String {
    let mut v: Vec<String> = rows
        .iter()
        .filter(|r| r.particle.as_deref() == Some(particle) && r.liquid.as_deref() == Some(liquid))
        .map(|r| row_origin(r, default))
        .collect();
    v.sort();
    v.dedup();
    if v.is_empty() {
        default.to_string()
    } else {
        v.join(" + ")
    }
}

/// The origin of an analysis run folder: that of the outcomes row whose `run_id` (or video
/// file stem) is the folder's name; else the one origin every row shares; else the default.
pub fn analysis_origin(run: &AnalysisRun, inputs: &Inputs) -> String {
    let rows = &inputs.outcomes.rows;
    let stem =
        |v: &str| Path::new(v).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if let Some(r) =
        rows.iter().find(|r| r.run_id == run.name || (!r.video.is_empty() && stem(&r.video) == run.name))
    {
        return row_origin(r, &inputs.default_origin);
    }
    let mut all: Vec<String> = rows.iter().map(|r| row_origin(r, &inputs.default_origin)).collect();
    all.sort();
    all.dedup();
    if all.len() == 1 {
        all.remove(0)
    } else {
        inputs.default_origin.clone()
    }
}

/// What the user asked for.
#[derive(Debug, Clone)]
pub struct Request {
    pub experiment: PathBuf,
    pub onsets: Option<PathBuf>,
    pub simulation: Vec<PathBuf>,
    pub calibration: Option<PathBuf>,
    pub analysis: Vec<PathBuf>,
    /// Origin of rows without an `origin` cell (`measured` or `synthetic`).
    pub experiment_origin: String,
    /// Simulated runs to show in h(t) and the energy budget, by folder name.
    pub show: Vec<String>,
    pub packing_fraction: f64,
}

/// Everything read, ready to draw.
#[derive(Debug, Clone)]
pub struct Inputs {
    pub request: Request,
    pub outcomes: OutcomeTable,
    pub default_origin: String,
    /// Onsets with the origin of the runs behind them.
    pub onsets: Vec<(Onset, String)>,
    /// The per-speed probabilities, when the onsets were computed here.
    pub onset_groups: Vec<GroupOnset>,
    pub sim: Vec<SimRun>,
    pub analysis: Vec<AnalysisRun>,
    pub calibration: Option<serde_json::Value>,
}

/// Read every input.
pub fn load(req: &Request) -> Result<Inputs> {
    let outcomes = read_outcomes(&req.experiment)?;
    let default_origin = origin_label(&req.experiment_origin);
    let groups = compute_onsets(&outcomes, &OnsetSettings::default());
    let onsets: Vec<(Onset, String)> = match &req.onsets {
        Some(p) => read_onsets(p)?
            .into_iter()
            .map(|o| {
                let origin = group_origin(&outcomes.rows, &o.particle, &o.liquid, &default_origin);
                (o, origin)
            })
            .collect(),
        None => groups
            .iter()
            .map(|g| {
                let origin =
                    group_origin(&outcomes.rows, &g.onset.particle, &g.onset.liquid, &default_origin);
                (g.onset.clone(), origin)
            })
            .collect(),
    };
    let materials = Materials::builtin();
    let sim = runs::find_run_dirs(&req.simulation)?
        .iter()
        .map(|d| runs::read_sim_run(d, &materials))
        .collect::<Result<Vec<_>>>()?;
    let analysis = req.analysis.iter().map(|d| runs::read_analysis_run(d)).collect::<Result<Vec<_>>>()?;
    for name in &req.show {
        if !sim.iter().any(|r| &r.name == name) {
            return Err(Error::usage(
                "show",
                format!(
                    "no simulated run named `{name}`; known: {}",
                    sim.iter().map(|r| r.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
    }
    let calibration = match &req.calibration {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::read(p, e))?;
            Some(serde_json::from_str(&text).map_err(|e| {
                Error::input(
                    p,
                    format!("line {}, column {}", e.line(), e.column()),
                    format!("not valid JSON: {e}"),
                )
            })?)
        }
        None => None,
    };
    Ok(Inputs {
        request: req.clone(),
        outcomes,
        default_origin,
        onsets,
        onset_groups: if req.onsets.is_none() { groups } else { vec![] },
        sim,
        analysis,
        calibration,
    })
}

/// What was drawn: per plot, its id and the points of each series.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Drawn {
    pub plots: Vec<(String, Vec<(String, usize)>)>,
    pub images: usize,
}

/// The simulated runs to show in h(t) and the energy budget: those named, else up to three
/// with a timeseries, at the lowest, middle and highest St.
pub fn chosen_runs(inputs: &Inputs) -> Vec<&SimRun> {
    if !inputs.request.show.is_empty() {
        return inputs.request.show.iter().filter_map(|n| inputs.sim.iter().find(|r| &r.name == n)).collect();
    }
    let mut with: Vec<&SimRun> = inputs.sim.iter().filter(|r| r.timeseries.is_some()).collect();
    with.sort_by(|a, b| a.stokes.total_cmp(&b.stokes));
    if with.len() <= 3 {
        return with;
    }
    let n = with.len();
    vec![with[0], with[n / 2], with[n - 1]]
}

/// Write the report into `dir` (which exists and is empty: a staging folder).
pub fn write(inputs: &Inputs, dir: &Path) -> Result<Drawn> {
    let outcomes: Vec<(&Outcome, String)> =
        inputs.outcomes.rows.iter().map(|o| (o, row_origin(o, &inputs.default_origin))).collect();
    let figures = plots::Figures {
        outcomes,
        onsets: inputs.onsets.clone(),
        sim: inputs.sim.iter().collect(),
        analysis_runs: inputs.analysis.iter().collect(),
        packing_fraction: inputs.request.packing_fraction,
        chosen: chosen_runs(inputs),
    };
    let analysis_origins: Vec<String> = inputs.analysis.iter().map(|a| analysis_origin(a, inputs)).collect();
    let mut main_plots = vec![
        (plots::state_diagram(&figures), html::STATE_CAPTION.to_string()),
        (plots::restored_energy_plot(&figures), html::ENERGY_CAPTION.to_string()),
        (plots::onset_speed_plot(&figures), html::ONSET_SPEED_CAPTION.to_string()),
        (plots::height_plot(&figures, &analysis_origins), html::HEIGHT_CAPTION.to_string()),
    ];
    for r in &figures.chosen {
        if let Some(p) = plots::energy_plot(r) {
            main_plots.push((p, html::ENERGY_BUDGET_CAPTION.to_string()));
        }
    }
    let sim_metrics = metric_plots::read_sim_metrics(&figures.sim)?;
    main_plots.extend(metric_plots::metric_plots(&figures.outcomes, &sim_metrics));
    let mut images = vec![];
    // A combination without splash verdicts (side views only) has nothing to plot.
    for g in inputs.onset_groups.iter().filter(|g| !g.levels.is_empty()) {
        let origin =
            group_origin(&inputs.outcomes.rows, &g.onset.particle, &g.onset.liquid, &inputs.default_origin);
        let p = plots::onset_probability_plot(g, &origin);
        write_atomic(&dir.join(format!("{}.svg", p.id)), p.to_svg().as_bytes())?;
        write_atomic(&dir.join(format!("{}.csv", p.id)), p.to_csv().as_bytes())?;
        images.push((p.id.clone(), p.title.clone()));
    }
    for (p, _) in &main_plots {
        write_atomic(&dir.join(format!("{}.svg", p.id)), p.to_svg().as_bytes())?;
        write_atomic(&dir.join(format!("{}.csv", p.id)), p.to_csv().as_bytes())?;
    }
    let agreement = plots::energy_agreement(&figures);
    let sim_onsets = plots::simulated_onsets(&figures.sim);
    let onset_agreement = plots::onset_agreement(&figures);
    let page = html::page(&html::Page {
        inputs,
        figures: &figures,
        plots: &main_plots,
        images: &images,
        agreement: &agreement,
        sim_onsets: &sim_onsets,
        onset_agreement: &onset_agreement,
    });
    write_atomic(&dir.join("index.html"), page.as_bytes())?;
    Ok(Drawn {
        plots: main_plots
            .iter()
            .map(|(p, _)| {
                (p.id.clone(), p.series.iter().map(|s| s.name.clone()).zip(p.drawn_points()).collect())
            })
            .collect(),
        images: images.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outcomes::parse_outcomes;

    #[test]
    fn origins_are_labelled_and_mixed_groups_say_so() {
        assert_eq!(origin_label("synthetic"), "synthetic-camera analysis");
        assert_eq!(origin_label("Synthetic-camera"), "synthetic-camera analysis");
        assert_eq!(origin_label(""), "measured");
        assert_eq!(origin_label("literature"), "literature");
        let text = "particle,liquid,radius_m,particle_density_kg_m3,viscosity_pa_s,surface_tension_n_m,impact_speed_m_s,splashed,origin\n\
                    P2,water,138e-6,3840,1e-3,0.072,1.0,false,measured\n\
                    P2,water,138e-6,3840,1e-3,0.072,1.5,true,synthetic\n\
                    P1,water,76e-6,2520,1e-3,0.072,1.5,true,\n";
        let t = parse_outcomes(Path::new("o.csv"), text).unwrap();
        assert_eq!(group_origin(&t.rows, "P2", "water", "measured"), "measured + synthetic-camera analysis");
        // An empty cell takes the default, which the user may set to synthetic.
        assert_eq!(
            group_origin(&t.rows, "P1", "water", "synthetic-camera analysis"),
            "synthetic-camera analysis"
        );
    }
}
