//! Claims: which process is running a case of a sweep now, so that two `sweep run`s on one
//! folder (a resubmitted cluster job beside the first) split the cases instead of running each
//! twice.
//!
//! A claim is the file `cases/.ID.claim` holding the claimant's host, PID and start time. It is
//! made complete under a private name and hard-linked into place, which fails if the claim exists
//! (an atomic test-and-set, also on NFS). A claim is stale, and is taken over, when its process is
//! gone: on this host when its PID runs no process; from another host when it has not been
//! refreshed for [`STALE_AFTER`] (a running claimant touches its claims every [`HEARTBEAT`]).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// How often a running sweep refreshes the claims it holds.
pub const HEARTBEAT: Duration = Duration::from_secs(60);
/// A claim from another host not refreshed for this long is taken over.
pub const STALE_AFTER: Duration = Duration::from_secs(600);

/// Who holds a claim.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Claimant {
    /// The host name.
    pub host: String,
    /// The process id on that host.
    pub pid: u32,
    /// When the claim was made (ns since the Unix epoch): tells two claims of one process apart.
    pub started_unix_ns: u128,
}

impl Claimant {
    fn me() -> Claimant {
        let started_unix_ns =
            SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
        Claimant { host: host_name(), pid: std::process::id(), started_unix_ns }
    }
}

impl std::fmt::Display for Claimant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} pid {}", self.host, self.pid)
    }
}

/// This machine's host name (empty if unknown).
pub fn host_name() -> String {
    #[cfg(unix)]
    {
        let mut buf = [0u8; 256];
        // SAFETY: the buffer is valid for its length; gethostname NUL-terminates within it or
        // truncates, and the last byte is kept 0.
        if unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) } == 0 {
            let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
            return String::from_utf8_lossy(&buf[..end]).into_owned();
        }
    }
    std::env::var("HOSTNAME").unwrap_or_default()
}

/// The claim file of case `id` in `cases_dir`.
pub fn claim_path(cases_dir: &Path, id: &str) -> PathBuf {
    cases_dir.join(format!(".{id}.claim"))
}

/// A claim this process holds; released (the file removed) by [`Claim::release`] or on drop.
#[derive(Debug)]
pub struct Claim {
    path: PathBuf,
    me: Claimant,
}

/// What trying to claim a case gave.
#[derive(Debug)]
pub enum Attempt {
    /// This process holds the case now.
    Claimed(Claim),
    /// Another running process does (`None`: its claim could not be read yet).
    Held(Option<Claimant>),
}

/// Claim case `id`, taking over a stale claim.
pub fn try_claim(cases_dir: &Path, id: &str) -> Result<Attempt> {
    let path = claim_path(cases_dir, id);
    let me = Claimant::me();
    let text = serde_json::to_string(&me).map_err(|e| Error::Failed(e.to_string()))?;
    let tmp = cases_dir.join(format!(".{id}.claim.{}-{}.tmp", sanitize(&me.host), me.pid));
    fs::write(&tmp, &text).map_err(|e| Error::write(&tmp, e))?;
    let result = (|| {
        // A takeover can lose to a third process; two rounds are enough for it to show.
        for _ in 0..3 {
            match fs::hard_link(&tmp, &path) {
                Ok(()) => return Ok(Attempt::Claimed(Claim { path: path.clone(), me: me.clone() })),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(_) => {
                    // No hard links here: an exclusive create, written at once.
                    match fs::OpenOptions::new().write(true).create_new(true).open(&path) {
                        Ok(f) => {
                            use std::io::Write;
                            (&f).write_all(text.as_bytes()).map_err(|e| Error::write(&path, e))?;
                            return Ok(Attempt::Claimed(Claim { path: path.clone(), me: me.clone() }));
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                        Err(e) => return Err(Error::write(&path, e)),
                    }
                }
            }
            let holder = read_claim(&path);
            if !is_stale_held(&path, holder.as_ref()) {
                return Ok(Attempt::Held(holder));
            }
            if !take_over(&path, holder.as_ref(), &me)? {
                return Ok(Attempt::Held(holder));
            }
        }
        Ok(Attempt::Held(read_claim(&path)))
    })();
    let _ = fs::remove_file(&tmp);
    result
}

fn sanitize(host: &str) -> String {
    host.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '_' }).collect()
}

/// The claimant a claim file names, if it can be read.
pub fn read_claim(path: &Path) -> Option<Claimant> {
    fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok())
}

/// Whether the claim at `path` belongs to a process that is gone.
pub fn is_stale(path: &Path) -> bool {
    path.exists() && is_stale_held(path, read_claim(path).as_ref())
}

/// Whether the claim at `path`, naming `holder`, belongs to a process that is gone.
fn is_stale_held(path: &Path, holder: Option<&Claimant>) -> bool {
    let age = fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| SystemTime::now().duration_since(t).ok())
        .unwrap_or(Duration::ZERO);
    match holder {
        Some(h) if h.host == host_name() => !crate::fsutil::process_alive(h.pid),
        // Another host's, or one that cannot be read (its claimant died while writing it).
        _ => age > STALE_AFTER,
    }
}

/// Move a stale claim out of the way. The claim is first renamed to a private name, and only
/// removed if it is the one judged stale: had another process taken it over in between, its
/// fresh claim is put back (if nothing else has claimed the case meanwhile).
fn take_over(path: &Path, stale: Option<&Claimant>, me: &Claimant) -> Result<bool> {
    let aside = path.with_file_name(format!(
        "{}.stale-{}-{}",
        path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(),
        sanitize(&me.host),
        me.pid
    ));
    match fs::rename(path, &aside) {
        Ok(()) => {}
        // Someone else moved it first: try to claim again.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(true),
        Err(e) => return Err(Error::write(path, e)),
    }
    let moved = read_claim(&aside);
    if moved.as_ref() == stale {
        let _ = fs::remove_file(&aside);
        return Ok(true);
    }
    let _ = fs::hard_link(&aside, path);
    let _ = fs::remove_file(&aside);
    Ok(false)
}

impl Claim {
    /// The claim file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Refresh the claim's time, so that other hosts see its process is alive.
    pub fn touch(path: &Path) {
        if let Ok(f) = fs::OpenOptions::new().append(true).open(path) {
            let _ = f.set_modified(SystemTime::now());
        }
    }

    /// Give the case up (after its result or failure is recorded).
    pub fn release(self) {}
}

impl Drop for Claim {
    fn drop(&mut self) {
        // Only this process's own claim: a takeover by another (after a missed heartbeat) stays.
        if read_claim(&self.path).as_ref() == Some(&self.me) {
            let _ = fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_claim_is_exclusive_until_released() {
        let tmp = tempfile::tempdir().unwrap();
        let Attempt::Claimed(c) = try_claim(tmp.path(), "abc").unwrap() else { panic!("first claim") };
        match try_claim(tmp.path(), "abc").unwrap() {
            Attempt::Held(Some(h)) => assert_eq!(h.pid, std::process::id()),
            other => panic!("second claim: {other:?}"),
        }
        c.release();
        assert!(!claim_path(tmp.path(), "abc").exists());
        assert!(matches!(try_claim(tmp.path(), "abc").unwrap(), Attempt::Claimed(_)));
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0, "nothing left");
    }

    #[test]
    fn a_dead_process_claim_is_taken_over() {
        let tmp = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        let dead = Claimant { host: host_name(), pid, started_unix_ns: 1 };
        fs::write(claim_path(tmp.path(), "abc"), serde_json::to_string(&dead).unwrap()).unwrap();
        let Attempt::Claimed(c) = try_claim(tmp.path(), "abc").unwrap() else { panic!("takeover") };
        assert_eq!(read_claim(c.path()).unwrap().pid, std::process::id());
    }

    #[test]
    fn another_host_claim_is_taken_over_only_when_not_refreshed() {
        let tmp = tempfile::tempdir().unwrap();
        let path = claim_path(tmp.path(), "abc");
        let other = Claimant { host: "elsewhere-node".into(), pid: 1, started_unix_ns: 1 };
        fs::write(&path, serde_json::to_string(&other).unwrap()).unwrap();
        assert!(matches!(try_claim(tmp.path(), "abc").unwrap(), Attempt::Held(Some(_))));
        let old = SystemTime::now() - STALE_AFTER - Duration::from_secs(5);
        fs::OpenOptions::new().append(true).open(&path).unwrap().set_modified(old).unwrap();
        assert!(matches!(try_claim(tmp.path(), "abc").unwrap(), Attempt::Claimed(_)));
    }
}
