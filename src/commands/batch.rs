//! `splashlab batch`: many recordings, in parallel, into outcomes.csv and index.html.

use crate::cli::BatchArgs;
use splashlab::analysis::batch::{check_manifest, run_batch};
use splashlab::materials::Materials;
use splashlab::Error;

pub fn run(a: BatchArgs, quiet: bool) -> anyhow::Result<()> {
    let materials = Materials::with_user_file(a.materials.as_deref())?;
    if a.threads == Some(0) {
        return Err(Error::usage("--threads", "expected at least 1").into());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::Failed(format!("thread pool: {e}")))?;
    // The whole manifest before any run: bad rows are refused, and what later stages will lack
    // is said now rather than at `onset`.
    let checked = check_manifest(&a.manifest, &materials)?;
    for w in &checked.warnings {
        eprintln!("warning: {w}");
    }
    let pb = super::analyze::progress_bar(checked.runs, quiet, "runs");
    let report = pool.install(|| {
        run_batch(&a.manifest, &a.out, &materials, &|o| {
            pb.inc(1);
            if o.status != "ok" {
                pb.suspend(|| eprintln!("failed: {}: {}", o.run_id, o.error.as_deref().unwrap_or("")));
            }
        })
    })?;
    pb.finish_and_clear();
    let failed = report.failed();
    println!(
        "{} runs: {} ok ({} unchanged, reused), {} failed; wrote {}",
        report.outcomes.len(),
        report.outcomes.len() - failed,
        report.reused,
        failed,
        a.out.join("outcomes.csv").display()
    );
    if failed > 0 {
        // The good runs are written; the exit status still says that not all went through.
        return Err(Error::input(
            &a.manifest,
            "runs",
            format!(
                "{failed} of {} runs failed (status `failed` in outcomes.csv, with the reason)",
                report.outcomes.len()
            ),
        )
        .into());
    }
    Ok(())
}
