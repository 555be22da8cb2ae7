//! `splashlab simulate`: run a scene into an output folder.

use super::scene_kind::{self, SceneKind};
use super::yes_no;
use crate::cli::SimulateArgs;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use splashlab::config::Override;
use splashlab::sim::{end_of_run_block, run_scene_file_with_progress, Progress, RenderOptions, RunOptions};
use splashlab::Error;
use std::ops::ControlFlow;

/// The command-line flag for a run parameter named in a library error.
fn flag_for(parameter: &str) -> Option<&'static str> {
    Some(match parameter {
        "snapshot_times" => "--snapshot-times",
        "render" | "render.view" => "--render",
        "render.fps" => "--render-fps",
        "render.um_per_px" => "--render-um-per-px",
        _ => return None,
    })
}

/// A library error about a run parameter, reworded with the flag that sets it.
fn with_flags(e: Error) -> Error {
    match e {
        Error::Usage { option, message } => {
            let message = ["render.um_per_px", "render.fps"]
                .iter()
                .fold(message, |m, p| m.replace(p, flag_for(p).unwrap_or(p)));
            Error::Usage { option: flag_for(&option).map_or(option, str::to_string), message }
        }
        Error::Input { file, location, message } if file.as_os_str() == "render" => {
            Error::Input { file: "--render".into(), location, message }
        }
        e => e,
    }
}

/// Draws a run's progress on stderr: a spinner while the drop is packed (minutes for a large
/// one), then a bar over the steps; nothing with `--quiet`.
struct ProgressDisplay {
    quiet: bool,
    bar: Option<ProgressBar>,
}

impl ProgressDisplay {
    fn show(&mut self, p: &Progress) -> ControlFlow<()> {
        if self.quiet {
            return ControlFlow::Continue(());
        }
        match *p {
            Progress::Packing { expected_particles } => {
                let spinner = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
                spinner.set_message(format!("packing about {expected_particles} particles"));
                spinner.enable_steady_tick(std::time::Duration::from_millis(200));
                self.finish();
                self.bar = Some(spinner);
            }
            Progress::Stepping { step: 0, steps } => {
                let bar = ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stderr());
                bar.set_style(
                    ProgressStyle::with_template(
                        "{spinner} simulate [{bar:40}] {pos}/{len} steps {per_sec} eta {eta}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                self.finish();
                self.bar = Some(bar);
            }
            Progress::Stepping { step, .. } => {
                if let Some(bar) = &self.bar {
                    bar.set_position(step);
                }
            }
        }
        ControlFlow::Continue(())
    }

    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

pub fn run(a: SimulateArgs, quiet: bool) -> anyhow::Result<()> {
    let mut overrides = a.set.iter().map(|s| Override::parse(s)).collect::<splashlab::Result<Vec<_>>>()?;
    if a.allow_huge {
        overrides.push(Override::parse("run.allow_huge=true")?);
    }
    if a.threads == Some(0) {
        return Err(Error::usage("--threads", "expected at least 1").into());
    }
    if let Some(t) = &a.snapshot_times {
        // Check the syntax before the run (t₀ is only known once the scene is read).
        splashlab::sim::render::parse_snapshot_times(t, 1.0).map_err(with_flags)?;
    }
    let name = std::path::Path::new(&a.render_file);
    if name.file_name().map(|f| f != name.as_os_str()).unwrap_or(true) {
        return Err(Error::usage("--render-file", "expected a plain file name inside --out").into());
    }
    // The film's format comes from its name: refuse one it cannot be before the run, not after.
    splashlab::video::VideoFormat::from_path(name)
        .map_err(|e| Error::usage("--render-file", e.to_string()))?;
    let render = a.render.map(|view| RenderOptions {
        view,
        fps: a.render_fps,
        um_per_px: a.render_um_per_px,
        file_name: a.render_file.clone(),
        ..RenderOptions::default()
    });
    let options = RunOptions {
        threads: a.threads,
        snapshot_dir: None,
        materials: a.materials.clone(),
        snapshot_times: a.snapshot_times.clone(),
        render,
    };
    let mut display = ProgressDisplay { quiet, bar: None };
    let run = run_scene_file_with_progress(&a.scene, &overrides, &a.out, &options, &mut |p| display.show(p));
    display.finish();
    let summary =
        run.map_err(|e| scene_kind::explain(with_flags(e).into(), &a.scene, SceneKind::Simulation))?;
    if !quiet {
        for note in &summary.notes {
            eprintln!("note: {note}");
        }
        eprint!("{}", end_of_run_block(&summary));
    }
    // Shown even with --quiet: the run finished, but not quite as the scene asked, or the
    // scene is written with names that may not be read in later versions.
    for w in
        summary.old_names.iter().map(|n| super::naming_flags_in(n)).chain(summary.warnings.iter().cloned())
    {
        eprintln!("warning: {w}");
    }
    println!(
        "{}: {} particles, {} steps; restored energy {:.4}, ejected {}, splashed {}, bounced {}",
        a.out.display(),
        summary.particles,
        summary.steps,
        summary.restored_energy_ratio,
        summary.ejected_count,
        yes_no(summary.splashed),
        yes_no(summary.bounced)
    );
    Ok(())
}
