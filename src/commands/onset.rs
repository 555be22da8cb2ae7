//! `splashlab onset`: splash onsets per particle and liquid from an outcomes table.

use crate::cli::OnsetArgs;
use splashlab::fit::onset::{compute_onsets, onsets_csv, probabilities_csv, OnsetSettings};
use splashlab::fsutil::{write_atomic, StagedDir};
use splashlab::outcomes::read_outcomes;
use splashlab::report::metric_plots::{labelled_rows, metric_plots};
use splashlab::report::origin_label;
use splashlab::report::plots::onset_probability_plot;
use splashlab::Error;

pub fn run(a: OnsetArgs, quiet: bool) -> anyhow::Result<()> {
    if !(a.speed_tolerance.is_finite() && (0.0..0.5).contains(&a.speed_tolerance)) {
        return Err(Error::usage(
            "--speed-tolerance",
            format!("expected a fraction in [0, 0.5), got {}", a.speed_tolerance),
        )
        .into());
    }
    let table = read_outcomes(&a.outcomes)?;
    if table.rows.is_empty() {
        return Err(
            Error::input(&a.outcomes, "rows", "no usable rows (every row is missing or failed)").into()
        );
    }
    let default_origin = origin_label(&a.origin);
    let onsets = compute_onsets(&table, &OnsetSettings { speed_tolerance_rel: a.speed_tolerance });
    let staged = StagedDir::merging(&a.out)?;
    write_atomic(&staged.path().join("onsets.csv"), onsets_csv(&onsets).as_bytes())?;
    write_atomic(&staged.path().join("probabilities.csv"), probabilities_csv(&onsets).as_bytes())?;
    for g in onsets.iter().filter(|g| !g.levels.is_empty()) {
        let origin =
            splashlab::report::group_origin(&table.rows, &g.onset.particle, &g.onset.liquid, &default_origin);
        let plot = onset_probability_plot(g, &origin);
        write_atomic(&staged.path().join(format!("{}.svg", plot.id)), plot.to_svg().as_bytes())?;
        write_atomic(&staged.path().join(format!("{}.csv", plot.id)), plot.to_csv().as_bytes())?;
    }
    let rows = labelled_rows(&table.rows, &default_origin);
    for (plot, _) in metric_plots(&rows, &[]) {
        write_atomic(&staged.path().join(format!("{}.svg", plot.id)), plot.to_svg().as_bytes())?;
        write_atomic(&staged.path().join(format!("{}.csv", plot.id)), plot.to_csv().as_bytes())?;
    }
    let dest = staged.commit()?;
    if !quiet {
        for (line, run, err) in &table.failed {
            eprintln!("note: {}: line {line}: run `{run}` failed ({err}): left out", a.outcomes.display());
        }
    }
    for g in &onsets {
        let o = &g.onset;
        let f = |v: Option<f64>| v.map(|v| format!("{v:.3}")).unwrap_or_else(|| "—".into());
        println!(
            "{} in {}: U* = {} m/s [{} – {}], logistic U50 = {} m/s [{} – {}], {} runs{}",
            o.particle,
            o.liquid,
            f(o.u_star_m_s),
            f(o.u_low_m_s),
            f(o.u_high_m_s),
            f(o.logistic_u50_m_s),
            f(o.logistic_u50_low_m_s),
            f(o.logistic_u50_high_m_s),
            o.n_runs,
            if o.note.is_empty() { String::new() } else { format!(" ({})", o.note) }
        );
    }
    if !quiet {
        eprintln!("wrote {}", dest.display());
    }
    Ok(())
}
