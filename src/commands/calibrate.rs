//! `splashlab calibrate`: fit α (and s_c) to target splash onsets.

use crate::cli::CalibrateArgs;
use indicatif::{ProgressBar, ProgressStyle};
use splashlab::calibrate::{calibrate, Calibration};
use splashlab::fsutil::StagedDir;
use splashlab::sweep::onset::Executor;
use splashlab::sweep::runner_for;
use splashlab::Error;

pub fn run(a: CalibrateArgs, quiet: bool) -> anyhow::Result<()> {
    let runner = runner_for(splashlab::calibrate::read_file(&a.calibration)?.0.model);
    // Everything is checked here, before any simulation runs.
    let cal = Calibration::load(&a.calibration, &*runner)?;
    for note in &cal.old_names {
        eprintln!("warning: {note}");
    }
    let executor = match a.slurm {
        Some(0) => return Err(Error::usage("--slurm", "expected at least 1 array task").into()),
        Some(tasks) => Executor::Slurm {
            splashlab: std::env::current_exe()?,
            shards: tasks,
            sbatch_args: a.sbatch_args.clone(),
        },
        None => Executor::Local { jobs: a.jobs },
    };
    let staged = StagedDir::merging(&a.out)?;
    let budget = cal.spec.max_evaluations as u64 + 1;
    let bar = if quiet { ProgressBar::hidden() } else { ProgressBar::new(budget) };
    bar.set_style(
        ProgressStyle::with_template(
            "calibrate [{bar:30}] {pos}/{len} evaluations (at most) {msg} ({elapsed})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("{} simulations each", cal.simulations_per_evaluation()));
    let result = calibrate(&cal, &*runner, &executor, staged.path(), &|row| {
        bar.inc(1);
        for notice in &row.notices {
            bar.suspend(|| eprintln!("{notice}"));
        }
        let onsets: Vec<String> = row.onsets.iter().map(|o| format!("{:.2}", o.we_p)).collect();
        bar.set_message(format!(
            "α = {:.4}, s_c/r = {:.3}: We_p* = {}",
            row.alpha,
            row.s_c_over_r,
            onsets.join(", ")
        ));
    })?;
    bar.finish_and_clear();
    let dest = staged.commit()?;
    println!(
        "α = {:.4}, s_c/r_p = {:.4} ({}, {}) after {} evaluations, {} simulations, {:.1} s",
        result.alpha,
        result.s_c_over_r,
        result.method,
        result.termination,
        result.evaluations,
        result.simulations,
        result.wall_time_s
    );
    for t in &result.targets {
        println!(
            "  {}: target We_p* = {}, reached {:.3} (95 % interval {:.3} to {:.3}, fresh seeds){}",
            t.name,
            t.target_we_p,
            t.onset_we_p,
            t.onset_we_p_low,
            t.onset_we_p_high,
            if t.target_within_interval { "" } else { "  <- target outside the interval" }
        );
    }
    if !quiet {
        eprintln!("wrote {}", dest.join("calibration.json").display());
    }
    if result.status == "target_outside_interval" {
        eprintln!(
            "warning: the search converged, but on fresh seeds a target lies outside the onset's 95 % interval: \
             the onset's seed-to-seed noise is larger than alpha_tolerance; more seeds per We_p would settle it"
        );
    }
    if !result.converged {
        return Err(Error::Failed(format!(
            "the calibration did not converge ({}); the best α measured, {:.4}, and its trace are in {}",
            result.termination,
            result.alpha,
            dest.display()
        ))
        .into());
    }
    Ok(())
}
