//! `splashlab compare`: the comparison report, experiment beside simulation.

use crate::cli::CompareArgs;
use splashlab::fsutil::StagedDir;
use splashlab::physics::CLOSE_PACKING_3D;
use splashlab::report::{self, Request};
use splashlab::Error;

pub fn run(a: CompareArgs, quiet: bool) -> anyhow::Result<()> {
    if !(a.phi > 0.0 && a.phi < CLOSE_PACKING_3D) {
        return Err(Error::usage(
            "--phi",
            format!("expected a packing fraction in (0, {CLOSE_PACKING_3D}), got {}", a.phi),
        )
        .into());
    }
    let req = Request {
        experiment: a.experiment,
        onsets: a.onsets,
        simulation: a.simulation,
        calibration: a.calibration,
        analysis: a.analysis,
        experiment_origin: a.experiment_origin,
        show: a.show,
        packing_fraction: a.phi,
    };
    let inputs = report::load(&req)?;
    let staged = StagedDir::merging(&a.out)?;
    let drawn = report::write(&inputs, staged.path())?;
    let dest = staged.commit()?;
    if !quiet {
        for (id, series) in &drawn.plots {
            let pts: usize = series.iter().map(|s| s.1).sum();
            eprintln!("  {id}: {} series, {pts} points", series.len());
        }
    }
    println!("{}", dest.join("index.html").display());
    Ok(())
}
