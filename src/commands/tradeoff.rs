//! `splashlab tradeoff`: what accuracy costs in time.

use crate::cli::TradeoffArgs;
use splashlab::fsutil::{write_atomic, StagedDir};
use splashlab::study::tradeoff::{analysis_ladder, sim_ladder, Ladder, PRESETS};
use splashlab::Error;

/// Background-frame counts of the analysis ladder: from the fewest the analysis accepts to more
/// than the default 9.
const BACKGROUND_FRAMES: [usize; 4] = [2, 3, 5, 9];

pub fn run(a: TradeoffArgs, quiet: bool) -> anyhow::Result<()> {
    if a.seeds.is_empty() {
        return Err(Error::usage("--seeds", "expected at least one seed").into());
    }
    for s in &a.set {
        splashlab::config::Override::parse(s)?;
    }
    let staged = StagedDir::merging(&a.out)?;
    if let Some(scene) = &a.scene {
        let ladder = sim_ladder(scene, &a.set, &mut |name| {
            if !quiet {
                eprintln!("simulator ladder: {name}");
            }
        })?;
        write_atomic(&staged.path().join("tradeoff.csv"), ladder.to_csv().as_bytes())?;
        let plot = ladder.plot("tradeoff", &PRESETS);
        write_atomic(&staged.path().join("tradeoff.svg"), plot.to_svg().as_bytes())?;
        write_atomic(&staged.path().join("tradeoff_plot.csv"), plot.to_csv().as_bytes())?;
        print_ladder(&ladder);
    }
    if !quiet {
        eprintln!(
            "analysis ladder: {} settings on {} synthetic videos",
            4 * BACKGROUND_FRAMES.len(),
            a.seeds.len()
        );
    }
    let ladder = analysis_ladder(&a.seeds, &BACKGROUND_FRAMES)?;
    write_atomic(&staged.path().join("analysis_tradeoff.csv"), ladder.to_csv().as_bytes())?;
    let plot = ladder.plot("analysis_tradeoff", &[]);
    write_atomic(&staged.path().join("analysis_tradeoff.svg"), plot.to_svg().as_bytes())?;
    write_atomic(&staged.path().join("analysis_tradeoff_plot.csv"), plot.to_csv().as_bytes())?;
    let dest = staged.commit()?;
    print_ladder(&ladder);
    println!("{}", dest.display());
    Ok(())
}

/// The table on stdout: setting, wall time, each error, and `*` on the front.
fn print_ladder(ladder: &Ladder) {
    println!("{}: against {}", ladder.title, ladder.reference);
    let Some(first) = ladder.rungs.first() else { return };
    print!("{:<44} {:>12}", "setting", "wall_time_s");
    for (k, _) in &first.errors {
        print!(" {k:>24}");
    }
    println!("  front");
    for r in &ladder.rungs {
        print!("{:<44} {:>12.4}", r.setting, r.wall_time_s);
        for (_, v) in &r.errors {
            print!(" {v:>24.4e}");
        }
        println!("  {}", if r.pareto { "*" } else { "" });
    }
}
