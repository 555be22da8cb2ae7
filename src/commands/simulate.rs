//! `splashlab simulate`: run a scene into an output folder.

use super::yes_no;
use crate::cli::SimulateArgs;
use splashlab::config::Override;
use splashlab::sim::{end_of_run_block, run_scene_file, RenderOptions, RunOptions};
use splashlab::Error;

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
        splashlab::sim::render::parse_snapshot_times(t, 1.0)?;
    }
    let name = std::path::Path::new(&a.render_file);
    if name.file_name().map(|f| f != name.as_os_str()).unwrap_or(true) {
        return Err(Error::usage("--render-file", "expected a plain file name inside --out").into());
    }
    let render = a.render.map(|view| RenderOptions {
        view,
        fps: a.render_fps,
        um_per_px: a.render_um_per_px,
        file_name: a.render_file.clone(),
        ..RenderOptions::default()
    });
    let options = RunOptions {
        quiet,
        threads: a.threads,
        snapshot_dir: None,
        materials: a.materials.clone(),
        snapshot_times: a.snapshot_times.clone(),
        render,
    };
    let summary = run_scene_file(&a.scene, &overrides, &a.out, &options)?;
    if !quiet {
        eprint!("{}", end_of_run_block(&summary));
    }
    // Shown even with --quiet: the run finished, but not quite as the scene asked.
    for w in &summary.warnings {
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
