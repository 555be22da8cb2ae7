//! Running one share of a planned sweep.
//!
//! A case is first claimed (`cases/.ID.claim`, see [`super::claim`]), so that two `sweep run`s on
//! one folder split the cases and run each once; a claim of a process that is gone is taken over.
//! The claimant runs the case in a hidden staging folder `cases/.ID.partial-PID/`; when it
//! succeeded, its record `case.json` is written there and the folder is swapped in as `cases/ID/`
//! in one step ([`crate::fsutil::swap_dir`]: a single rename when `cases/ID/` is absent). A case is
//! finished when `cases/ID/case.json` exists, so a process killed at any moment leaves either a
//! finished case or one that the next run does again, never half of one. A failed case (an error
//! or a panic) gets `cases/ID/failed.json` with the message, and the others go on; a rerun tries
//! it again. What killed claimants left of a case (staging folders, nested ones
//! `..ID.partial-PID.partial-PID` included) is removed by the process that claims it next.
//!
//! Cases another running process holds are waited for at the end, and taken over if that process
//! dies, so that a share is finished when `run` returns without failures.

use crate::error::{Error, Result};
use crate::sweep::claim::{self, Attempt, Claim};
use crate::sweep::manifest::{Case, Manifest, CASES_DIR};
use crate::sweep::runner::CaseRunner;
use crate::sweep::shard::Shard;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime};

/// The record of a finished case.
pub const CASE_RECORD: &str = "case.json";
/// The record of a failed case.
pub const FAILED_RECORD: &str = "failed.json";

/// How to run a share.
#[derive(Debug, Clone, Copy)]
pub struct RunSettings {
    /// Which share.
    pub shard: Shard,
    /// Cases at once; `None`: one per core.
    pub jobs: Option<usize>,
}

impl Default for RunSettings {
    fn default() -> Self {
        RunSettings { shard: Shard::ALL, jobs: None }
    }
}

/// What one case's record says.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct CaseRecord {
    /// The case id.
    pub id: String,
    /// The seed.
    pub seed: u64,
    /// The swept values.
    pub values: BTreeMap<String, toml::Value>,
    /// Wall time of the case (s).
    pub wall_time_s: f64,
    /// The share that ran it, as I/N.
    pub shard: String,
    /// The error, for a failed case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// What a share did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunReport {
    /// Cases in this share.
    pub in_share: usize,
    /// Already finished before this run.
    pub skipped: usize,
    /// Run now and finished.
    pub ran: usize,
    /// Finished meanwhile by another process running the same folder.
    pub elsewhere: usize,
    /// Run now and failed (here or in another process meanwhile): id and message.
    pub failed: Vec<(String, String)>,
    /// Wall time of this run (s).
    pub wall_time_s: f64,
}

/// One case's outcome, as passed to the progress callback.
#[derive(Debug, Clone)]
pub enum CaseOutcome {
    /// Finished before this run.
    Skipped,
    /// Ran and finished.
    Finished,
    /// Finished by another process during this run.
    FinishedElsewhere,
    /// Ran and failed, with the message.
    Failed(String),
}

/// Whether the case in `dir` is finished.
pub fn is_finished(dir: &Path, id: &str) -> bool {
    Manifest::case_dir(dir, id).join(CASE_RECORD).is_file()
}

/// How often the cases held by other processes are looked at, at most.
const WAIT_POLL: Duration = Duration::from_millis(500);

/// Run the cases of `settings.shard` that are not finished, in parallel, calling `progress`
/// after each one (from worker threads).
pub fn run(
    dir: &Path,
    manifest: &Manifest,
    runner: &dyn CaseRunner,
    settings: RunSettings,
    progress: &(dyn Fn(&Case, &CaseOutcome) + Sync),
) -> Result<RunReport> {
    let start = Instant::now();
    let started_at = SystemTime::now();
    let cases_dir = dir.join(CASES_DIR);
    std::fs::create_dir_all(&cases_dir).map_err(|e| Error::write(&cases_dir, e))?;
    let mine: Vec<&Case> =
        manifest.cases.iter().enumerate().filter(|(i, _)| settings.shard.owns(*i)).map(|(_, c)| c).collect();
    let shard_text = format!("{}/{}", settings.shard.index, settings.shard.count);
    let leftovers = Leftovers::scan(&cases_dir);
    leftovers.remove_of_finished(dir);
    let held = Heartbeat::default();
    // One attempt at a case: `None` when another running process holds it.
    let attempt = |case: &Case| -> Option<CaseOutcome> {
        if is_finished(dir, &case.id) {
            return Some(CaseOutcome::Skipped);
        }
        let claim = match claim::try_claim(&cases_dir, &case.id) {
            Ok(Attempt::Claimed(c)) => c,
            Ok(Attempt::Held(_)) => return None,
            Err(e) => return Some(CaseOutcome::Failed(e.to_string())),
        };
        // Finished by the claimant just before: nothing to do.
        if is_finished(dir, &case.id) {
            return Some(CaseOutcome::Skipped);
        }
        held.add(&claim);
        leftovers.remove(&case.id);
        let outcome = match run_case(dir, manifest, case, runner, &shard_text) {
            Ok(true) => CaseOutcome::Finished,
            Ok(false) => CaseOutcome::FinishedElsewhere,
            Err(e) => CaseOutcome::Failed(e.to_string()),
        };
        held.remove(&claim);
        claim.release();
        Some(outcome)
    };
    let work = || -> Vec<Option<CaseOutcome>> {
        mine.par_iter()
            .map(|case| {
                let outcome = attempt(case);
                if let Some(o) = &outcome {
                    progress(case, o);
                }
                outcome
            })
            .collect()
    };
    let pool = match settings.jobs {
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map_err(|e| Error::Failed(format!("cannot start {n} worker threads: {e}")))?,
        ),
        None => None,
    };
    let outcomes = std::thread::scope(|s| {
        let beat = s.spawn(|| held.beat());
        let mut outcomes = match &pool {
            Some(p) => p.install(work),
            None => work(),
        };
        // Cases another process held: wait for them, or take them over if it dies.
        let mut waiting: Vec<usize> = (0..mine.len()).filter(|&i| outcomes[i].is_none()).collect();
        while !waiting.is_empty() {
            std::thread::sleep(WAIT_POLL);
            waiting.retain(|&i| {
                let case = mine[i];
                let outcome = if is_finished(dir, &case.id) {
                    Some(CaseOutcome::FinishedElsewhere)
                } else if claim::claim_path(&cases_dir, &case.id).exists() {
                    // Held still, or taken over here from a process that died.
                    attempt(case)
                } else {
                    match failed_since(dir, &case.id, started_at) {
                        Some(m) => Some(CaseOutcome::Failed(m)),
                        None => attempt(case),
                    }
                };
                match outcome {
                    Some(o) => {
                        progress(case, &o);
                        outcomes[i] = Some(o);
                        false
                    }
                    None => true,
                }
            });
        }
        held.stop();
        let _ = beat.join();
        outcomes
    });
    let mut report = RunReport { in_share: mine.len(), ..Default::default() };
    for (case, outcome) in mine.iter().zip(outcomes) {
        match outcome.expect("every case decided") {
            CaseOutcome::Skipped => report.skipped += 1,
            CaseOutcome::Finished => report.ran += 1,
            CaseOutcome::FinishedElsewhere => report.elsewhere += 1,
            CaseOutcome::Failed(m) => report.failed.push((case.id.clone(), m)),
        }
    }
    report.wall_time_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The message of a failure recorded for case `id` since `since` (by another process).
fn failed_since(dir: &Path, id: &str, since: SystemTime) -> Option<String> {
    let path = Manifest::case_dir(dir, id).join(FAILED_RECORD);
    let modified = std::fs::metadata(&path).and_then(|m| m.modified()).ok()?;
    if modified < since {
        return None;
    }
    let record: CaseRecord = serde_json::from_str(&std::fs::read_to_string(&path).ok()?).ok()?;
    Some(format!("in another process: {}", record.error.unwrap_or_default()))
}

/// The claims this process holds, refreshed every [`claim::HEARTBEAT`] by [`Heartbeat::beat`]
/// until [`Heartbeat::stop`].
#[derive(Default)]
struct Heartbeat {
    held: Mutex<BTreeSet<PathBuf>>,
    stopped: Mutex<bool>,
    wake: std::sync::Condvar,
}

impl Heartbeat {
    fn add(&self, c: &Claim) {
        self.held.lock().expect("not poisoned").insert(c.path().to_path_buf());
    }

    fn remove(&self, c: &Claim) {
        self.held.lock().expect("not poisoned").remove(c.path());
    }

    fn beat(&self) {
        let mut stopped = self.stopped.lock().expect("not poisoned");
        while !*stopped {
            let (s, _) = self.wake.wait_timeout(stopped, claim::HEARTBEAT).expect("not poisoned");
            stopped = s;
            if !*stopped {
                for p in self.held.lock().expect("not poisoned").iter() {
                    Claim::touch(p);
                }
            }
        }
    }

    fn stop(&self) {
        *self.stopped.lock().expect("not poisoned") = true;
        self.wake.notify_all();
    }
}

/// What killed processes left in `cases/`, by case id: staging folders `.ID.partial-PID`, nested
/// ones `..ID.partial-PID.partial-PID`, old folders `.ID.old-PID` of an interrupted swap, and
/// claim files under private names. Found in one pass at the start (not one per case); a case's
/// are removed by the process that has just claimed it, which makes them certainly dead ones'.
struct Leftovers {
    by_id: Mutex<BTreeMap<String, Vec<PathBuf>>>,
}

impl Leftovers {
    fn scan(cases_dir: &Path) -> Self {
        let mut by_id: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
        if let Ok(entries) = std::fs::read_dir(cases_dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if let Some(id) = leftover_id(&name) {
                    by_id.entry(id.to_string()).or_default().push(e.path());
                }
            }
        }
        Leftovers { by_id: Mutex::new(by_id) }
    }

    /// Those of finished cases whose process is gone (a run killed after its swap leaves the
    /// old folder; no process claims a finished case again to remove it).
    fn remove_of_finished(&self, dir: &Path) {
        let mut by_id = self.by_id.lock().expect("not poisoned");
        for (id, paths) in by_id.iter_mut() {
            if !is_finished(dir, id) {
                continue;
            }
            paths.retain(|p| {
                let name = p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                let dead = if name.ends_with(".claim") {
                    claim::is_stale(p)
                } else {
                    last_pid(&name).is_some_and(|pid| !crate::fsutil::process_alive(pid))
                };
                if dead {
                    let _ = if p.is_dir() { std::fs::remove_dir_all(p) } else { std::fs::remove_file(p) };
                }
                !dead
            });
        }
    }

    fn remove(&self, id: &str) {
        let paths = self.by_id.lock().expect("not poisoned").remove(id).unwrap_or_default();
        let own = std::process::id().to_string();
        for p in paths {
            if p.to_string_lossy().ends_with(".claim") {
                continue; // this process's claim now
            }
            // This process's own staging of the case is made afresh by `run_case`.
            if p.file_name().is_some_and(|n| n.to_string_lossy().ends_with(&format!(".partial-{own}"))) {
                continue;
            }
            let _ = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
        }
    }
}

/// The PID a leftover's name ends with (`.ID.partial-PID`, `.ID.claim.HOST-PID.tmp`, ...).
fn last_pid(name: &str) -> Option<u32> {
    let name = name.strip_suffix(".tmp").unwrap_or(name);
    let digits = name.rsplit('-').next()?;
    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit())).then(|| digits.parse().ok()).flatten()
}

/// The case id of a leftover's name (see [`Leftovers`]), `None` for anything else.
fn leftover_id(name: &str) -> Option<&str> {
    let rest = name.strip_prefix('.')?;
    let rest = rest.trim_start_matches('.');
    let (id, tail) = rest.split_once('.')?;
    let leftover = tail == "claim"
        || tail.starts_with("partial-")
        || tail.starts_with("old-")
        || (tail.starts_with("claim.") && (tail.ends_with(".tmp") || tail.contains(".stale-")));
    (leftover && !id.is_empty()).then_some(id)
}

/// Run one case into `cases/ID/`: `Ok(true)` when this run's result was put in place,
/// `Ok(false)` when another process finished the case first. An error here is the case's
/// failure, already recorded in `failed.json` when it could be written.
fn run_case(
    dir: &Path,
    manifest: &Manifest,
    case: &Case,
    runner: &dyn CaseRunner,
    shard: &str,
) -> Result<bool> {
    let dest = Manifest::case_dir(dir, &case.id);
    let start = Instant::now();
    let staging = crate::fsutil::temp_sibling(&dest);
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| Error::write(&staging, e))?;
    }
    std::fs::create_dir(&staging).map_err(|e| Error::write(&staging, e))?;
    let overrides = manifest.overrides(case);
    // A panicking model must not take the other cases down with it.
    let result =
        std::panic::catch_unwind(AssertUnwindSafe(|| runner.run(&manifest.scene, &overrides, &staging)))
            .unwrap_or_else(|p| {
                let msg = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                Err(Error::Failed(format!("the model panicked: {msg}")))
            })
            .and_then(|()| {
                let summary = staging.join("summary.json");
                if summary.is_file() {
                    Ok(())
                } else {
                    Err(Error::Failed("the model finished without writing summary.json".into()))
                }
            });
    let mut record = CaseRecord {
        id: case.id.clone(),
        seed: case.seed,
        values: case.values.clone(),
        wall_time_s: start.elapsed().as_secs_f64(),
        shard: shard.to_string(),
        error: None,
    };
    match result {
        Ok(()) => {
            write_record(&staging.join(CASE_RECORD), &record)?;
            if is_finished(dir, &case.id) {
                let _ = std::fs::remove_dir_all(&staging);
                return Ok(false);
            }
            // A failed attempt before this one left its record: the folder is replaced whole.
            let swapped = crate::fsutil::swap_dir(&staging, &dest);
            if swapped.is_err() {
                let _ = std::fs::remove_dir_all(&staging);
                if is_finished(dir, &case.id) {
                    return Ok(false);
                }
            }
            swapped.map(|()| true)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staging);
            // Another process finished the case meanwhile (its takeover of a claim judged
            // stale removed this staging): its result stands.
            if is_finished(dir, &case.id) {
                return Ok(false);
            }
            record.error = Some(e.to_string());
            std::fs::create_dir_all(&dest).map_err(|e| Error::write(&dest, e))?;
            write_record(&dest.join(FAILED_RECORD), &record)?;
            Err(e)
        }
    }
}

/// Write a case record atomically (temporary name, then rename) but without `fsync`: a killed
/// process cannot leave half a record either way, and a sweep of thousands of short cases on a
/// busy disk spent most of its time waiting for one `fsync` per case (15 ms each measured here
/// under load, against 0.1 ms for the case itself). After a power loss a rerun redoes any case
/// whose record did not reach the disk.
fn write_record(path: &Path, record: &CaseRecord) -> Result<()> {
    let mut text = serde_json::to_string_pretty(record).map_err(|e| Error::Failed(e.to_string()))?;
    text.push('\n');
    let tmp = path.with_extension(format!("json.partial-{}", std::process::id()));
    std::fs::write(&tmp, text).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::write(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::leftover_id;

    #[test]
    fn leftovers_are_known_by_their_case_id() {
        assert_eq!(leftover_id(".0123abcd.partial-17"), Some("0123abcd"));
        assert_eq!(leftover_id("..0123abcd.partial-17.partial-18"), Some("0123abcd"));
        assert_eq!(leftover_id(".0123abcd.old-17"), Some("0123abcd"));
        assert_eq!(leftover_id(".0123abcd.claim.node1-17.tmp"), Some("0123abcd"));
        assert_eq!(leftover_id(".0123abcd.claim.stale-node1-17"), Some("0123abcd"));
        assert_eq!(leftover_id(".0123abcd.claim"), Some("0123abcd"));
        assert_eq!(leftover_id("0123abcd"), None);
        assert_eq!(leftover_id(".results.csv.partial-3"), None);
        assert_eq!(super::last_pid("..0123abcd.partial-17.partial-18"), Some(18));
        assert_eq!(super::last_pid(".0123abcd.claim.node-1-17.tmp"), Some(17));
        assert_eq!(super::last_pid(".0123abcd.claim.stale-node1-17"), Some(17));
    }
}
