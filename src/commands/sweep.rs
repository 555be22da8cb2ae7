//! `splashlab sweep plan|run|collect|onset`.

use crate::cli::{SweepCollectArgs, SweepCommand, SweepOnsetArgs, SweepPlanArgs, SweepRunArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use splashlab::calibrate::Calibration;
use splashlab::fsutil::{self, StagedDir};
use splashlab::sweep::onset::{self, Executor};
use splashlab::sweep::run::{is_finished, CaseOutcome};
use splashlab::sweep::{self, runner_for, Manifest, RunSettings, Shard};
use splashlab::Error;

pub fn run(c: SweepCommand, quiet: bool) -> anyhow::Result<()> {
    match c {
        SweepCommand::Plan(a) => plan(a, quiet),
        SweepCommand::Run(a) => run_share(a, quiet),
        SweepCommand::Collect(a) => collect(a, quiet),
        SweepCommand::Onset(a) => measure_onset(a, quiet),
    }
}

fn plan(a: SweepPlanArgs, quiet: bool) -> anyhow::Result<()> {
    let manifest = sweep::plan_file(&a.sweep, &runner_for)?;
    // Old field names load; say so once, for the first case (every case shares the scene).
    if let Some(first) = manifest.cases.first() {
        for note in runner_for(manifest.model).old_names(&manifest.scene, &manifest.overrides(first)) {
            eprintln!("warning: {}", super::naming_flags_in(&note));
        }
    }
    // The manifest alone is written (atomically): the folder's finished cases stay for reuse.
    std::fs::create_dir_all(&a.out).map_err(|e| Error::write(&a.out, e))?;
    manifest.write(&a.out)?;
    let dest = a.out.clone();
    let reused = manifest.cases.iter().filter(|c| is_finished(&dest, &c.id)).count();
    if !quiet {
        eprintln!(
            "planned {} cases ({} parameters: {}) in {}{}",
            manifest.cases.len(),
            manifest.parameters.len(),
            manifest.parameters.join(", "),
            dest.join("manifest.json").display(),
            if reused > 0 { format!("; {reused} already finished there") } else { String::new() }
        );
    }
    Ok(())
}

fn run_share(a: SweepRunArgs, quiet: bool) -> anyhow::Result<()> {
    let manifest = Manifest::read(&a.dir)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::from_slurm(|k| std::env::var(k).ok())?.unwrap_or(Shard::ALL),
    };
    if a.jobs == Some(0) {
        return Err(Error::usage("--jobs", "expected at least 1").into());
    }
    let runner = runner_for(manifest.model);
    let in_share = (0..manifest.cases.len()).filter(|&i| shard.owns(i)).count();
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(in_share as u64) };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} cases {msg} ({elapsed}, eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(format!("shard {}/{}", shard.index, shard.count));
    let report =
        sweep::run(&a.dir, &manifest, &*runner, RunSettings { shard, jobs: a.jobs }, &|case, outcome| {
            if let CaseOutcome::Failed(m) = outcome {
                bar.println(format!("case {} failed: {m}", case.id));
            }
            bar.inc(1);
        })?;
    bar.finish_and_clear();
    if !quiet {
        eprintln!(
            "shard {}/{}: {} cases, {} run now, {} finished before, {} by another process meanwhile, {} failed, {:.2} s",
            shard.index,
            shard.count,
            report.in_share,
            report.ran,
            report.skipped,
            report.elsewhere,
            report.failed.len(),
            report.wall_time_s
        );
    }
    if !report.failed.is_empty() {
        let ids: Vec<&str> = report.failed.iter().map(|(id, _)| id.as_str()).collect();
        anyhow::bail!(
            "{} of {} cases failed (recorded in cases/ID/failed.json; a rerun tries them again): {}",
            ids.len(),
            report.in_share,
            ids.join(", ")
        );
    }
    Ok(())
}

fn collect(a: SweepCollectArgs, quiet: bool) -> anyhow::Result<()> {
    let c = sweep::collect(&a.dir)?;
    if !quiet {
        eprintln!(
            "{} of {} cases finished -> {}",
            c.finished,
            c.planned,
            a.dir.join(sweep::collect::RESULTS_FILE).display()
        );
        if !c.unplanned.is_empty() {
            eprintln!(
                "note: cases/ holds {} folders this manifest does not plan: {}",
                c.unplanned.len(),
                c.unplanned.join(", ")
            );
        }
    }
    if !c.is_complete() {
        let mut msg = format!(
            "the sweep is incomplete: {} of {} cases have no result",
            c.planned - c.finished,
            c.planned
        );
        if !c.missing.is_empty() {
            msg.push_str(&format!("\nmissing ({}): {}", c.missing.len(), c.missing.join(", ")));
        }
        for (id, m) in &c.failed {
            msg.push_str(&format!("\nfailed: {id}: {m}"));
        }
        anyhow::bail!(msg);
    }
    Ok(())
}

fn measure_onset(a: SweepOnsetArgs, quiet: bool) -> anyhow::Result<()> {
    // The model is named in the calibration file; read it once to pick the runner.
    let runner = runner_for(splashlab::calibrate::read_file(&a.calibration)?.0.model);
    let cal = Calibration::load(&a.calibration, &*runner)?;
    for note in &cal.old_names {
        eprintln!("warning: {note}");
    }
    if a.target >= cal.spec.target.len() {
        return Err(Error::usage(
            "--target",
            format!("the file has {} targets (0 to {})", cal.spec.target.len(), cal.spec.target.len() - 1),
        )
        .into());
    }
    let s_c = a.s_c_over_r.unwrap_or(cal.spec.s_c_over_r);
    let c = splashlab::config::Checker::new(std::path::Path::new("command line"));
    c.positive("--alpha", a.alpha)?;
    c.positive("--s-c-over-r", s_c)?;
    let request = cal.onset_request(a.target, a.alpha, s_c, &cal.seeds);
    let staged = StagedDir::merging(&a.out)?;
    if !quiet {
        eprintln!(
            "running {} cases ({} We_p × {} seeds) ...",
            cal.we_p.len() * cal.seeds.len(),
            cal.we_p.len(),
            cal.seeds.len()
        );
    }
    let r = onset::measure(
        &staged.path().join("sweep"),
        &request,
        &*runner,
        &Executor::Local { jobs: a.jobs },
        &a.calibration,
    )?;
    for notice in &r.notices {
        eprintln!("{notice}");
    }
    let mut result = serde_json::json!({
        "alpha": a.alpha,
        "s_c_over_r": s_c,
        "onset": r.onset,
        "simulations": r.simulations,
        "points": r.points,
    });
    if !cal.old_names.is_empty() {
        result["old_names"] = serde_json::json!(cal.old_names);
    }
    fsutil::write_json_atomic(&staged.path().join("onset.json"), &result)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["particle_weber", "stokes", "runs", "splashes", "probability"])?;
    for p in &r.points {
        w.write_record([
            p.we_p.to_string(),
            p.stokes.to_string(),
            p.runs.to_string(),
            p.splashes.to_string(),
            p.probability.to_string(),
        ])?;
    }
    fsutil::write_atomic(&staged.path().join("onset.csv"), &w.into_inner().context("csv")?)?;
    staged.commit()?;
    println!(
        "onset We_p* = {:.3} (95 % interval {:.3} to {:.3}, {}) from {} simulations",
        r.onset.we_p, r.onset.we_p_low, r.onset.we_p_high, r.onset.method, r.simulations
    );
    Ok(())
}
