//! `splashlab demo`: the pipeline end to end, written as the comparison report.

use crate::cli::DemoArgs;
use splashlab::fsutil::StagedDir;
use splashlab::study::demo::{run_demo, StageStatus};

pub fn run(a: DemoArgs, quiet: bool) -> anyhow::Result<()> {
    // The demo owns its folder: a re-run replaces it whole (no stale pictures of renamed runs).
    let staged = StagedDir::replacing(&a.out, "stages.json", &[])?;
    let outcome = run_demo(staged.path(), &mut |msg| {
        if !quiet {
            eprintln!("demo: {msg}");
        }
    })?;
    let dest = staged.commit()?;
    if !quiet {
        for s in &outcome.stages {
            let status = match s.status {
                StageStatus::Done => "done",
                StageStatus::Missing => "MISSING",
                StageStatus::Refused => "REFUSED",
            };
            eprintln!("  {:<32} {status}", s.name);
        }
        for (name, t) in &outcome.timings_s {
            eprintln!("  {name:<32} {t:.2} s");
        }
    }
    println!("report: {}", dest.join("index.html").display());
    Ok(())
}
