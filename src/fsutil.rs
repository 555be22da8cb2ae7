//! Writing results so that a failed or killed run leaves nothing half-written behind.
//!
//! Every output file is written under a temporary name in the same folder and renamed into place
//! once complete (a rename within one filesystem is atomic). A whole output folder is staged the
//! same way: [`StagedDir`] collects the files in a hidden sibling folder `.NAME.partial-PID` and
//! [`swap_dir`] puts it in place of `NAME` in one step, so that at any instant `NAME` holds either
//! the complete earlier result or the complete new one:
//!
//! - on Linux the two folders are exchanged by one `renameat2(RENAME_EXCHANGE)`, and the old
//!   result (now under the staging name) is deleted;
//! - where the filesystem cannot exchange, the old folder is renamed to `.NAME.old-PID`, the new
//!   one to `NAME`, and the old one deleted. A process killed between the two renames leaves
//!   `NAME` missing for a moment; the next run into `NAME` renames the old result back first.
//!
//! Leftovers of killed runs (`.NAME.partial-PID` and `.NAME.old-PID` whose process is gone) are
//! cleaned by the next run into `NAME` ([`remove_leftovers`]).
//!
//! For tests, `SPLASHLAB_TEST_PAUSE=POINT[,POINT...]` (points `before-swap`, `mid-swap`,
//! `after-swap`) makes a process print `splashlab-test: paused at POINT ...` on stderr and sleep
//! there for a minute, so that a test can kill it at that moment; `SPLASHLAB_TEST_SWAP=renames`
//! takes the two-rename path even where the exchange works.

use crate::error::{Error, Result};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_sibling(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(Error::write(path, e));
    }
    Ok(())
}

/// Serialise `value` as pretty JSON (with a final newline) to `path`, atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| Error::Failed(e.to_string()))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// The hidden sibling `.NAME.partial-PID` under which `path` is written before it is renamed.
pub fn temp_sibling(path: &Path) -> PathBuf {
    sibling(path, "partial")
}

fn sibling(path: &Path, kind: &str) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{kind}-{}", std::process::id()))
}

/// Whether the process `pid` is running on this machine. Unknown (not Unix, or a PID that cannot
/// be a process) counts as running, so that nothing of a live process is ever removed.
pub fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(p) = libc::pid_t::try_from(pid) else { return true };
        if p <= 0 {
            return true;
        }
        // Signal 0 checks that the process exists without signalling it.
        // SAFETY: kill with signal 0 has no effect on the target.
        if unsafe { libc::kill(p, 0) } == 0 {
            return true;
        }
        std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// What a leftover sibling of `NAME` is: `.NAME.partial-PID` or `.NAME.old-PID`.
fn leftover_pid(entry: &str, name: &str, kind: &str) -> Option<u32> {
    let rest = entry.strip_prefix('.')?.strip_prefix(name)?.strip_prefix('.')?.strip_prefix(kind)?;
    let digits = rest.strip_prefix('-')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Clean what killed runs left beside `dest`: an old result `.NAME.old-PID` whose process is
/// gone is renamed back to `NAME` when `NAME` is missing (the run was killed between its two
/// renames) and removed otherwise; a staging `.NAME.partial-PID` (folder or file) whose process
/// is gone is removed. Entries of running processes are left alone.
pub fn remove_leftovers(dest: &Path) -> Result<()> {
    let Some(name) = dest.file_name().map(|n| n.to_string_lossy().into_owned()) else { return Ok(()) };
    let parent = parent_of(dest);
    let Ok(entries) = fs::read_dir(&parent) else { return Ok(()) };
    let mut old = Vec::new();
    let mut partial = Vec::new();
    for e in entries.flatten() {
        let entry = e.file_name().to_string_lossy().into_owned();
        if let Some(pid) = leftover_pid(&entry, &name, "old") {
            old.push((pid, e.path()));
        } else if let Some(pid) = leftover_pid(&entry, &name, "partial") {
            partial.push((pid, e.path()));
        }
    }
    for (pid, path) in old {
        if pid == std::process::id() || process_alive(pid) {
            continue;
        }
        if fs::symlink_metadata(dest).is_err() {
            fs::rename(&path, dest).map_err(|e| Error::write(dest, e))?;
        } else {
            remove_any(&path)?;
        }
    }
    for (pid, path) in partial {
        if pid != std::process::id() && !process_alive(pid) {
            remove_any(&path)?;
        }
    }
    Ok(())
}

fn remove_any(path: &Path) -> Result<()> {
    let meta = match fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(_) => return Ok(()),
    };
    let r = if meta.is_dir() { fs::remove_dir_all(path) } else { fs::remove_file(path) };
    match r {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::write(path, e)),
        _ => Ok(()),
    }
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Sleep at a named point when `SPLASHLAB_TEST_PAUSE` lists it (see the module docs).
pub fn test_pause(point: &str, what: &Path) {
    let Ok(points) = std::env::var("SPLASHLAB_TEST_PAUSE") else { return };
    if points.split(',').any(|p| p.trim() == point) {
        eprintln!("splashlab-test: paused at {point} of {} (pid {})", what.display(), std::process::id());
        std::thread::sleep(std::time::Duration::from_secs(60));
    }
}

/// Put the complete folder `staging` in place of `dest` in one step (see the module docs); an
/// earlier `dest` is deleted once the new one is in place. `staging` must be a sibling of `dest`.
pub fn swap_dir(staging: &Path, dest: &Path) -> Result<()> {
    let by_renames = std::env::var("SPLASHLAB_TEST_SWAP").is_ok_and(|v| v == "renames");
    swap(staging, dest, by_renames)
}

fn swap(staging: &Path, dest: &Path, by_renames: bool) -> Result<()> {
    test_pause("before-swap", dest);
    if fs::symlink_metadata(dest).is_err() {
        return fs::rename(staging, dest).map_err(|e| Error::write(dest, e));
    }
    if !by_renames && exchange(staging, dest).map_err(|e| Error::write(dest, e))? {
        test_pause("after-swap", dest);
        // `staging` now holds the old result. The new one is in place whatever happens here:
        // what cannot be removed now is a leftover for the next run.
        let _ = remove_any(staging);
        return Ok(());
    }
    let aside = sibling(dest, "old");
    fs::rename(dest, &aside).map_err(|e| Error::write(dest, e))?;
    test_pause("mid-swap", dest);
    if let Err(e) = fs::rename(staging, dest) {
        let _ = fs::rename(&aside, dest);
        return Err(Error::write(dest, e));
    }
    test_pause("after-swap", dest);
    let _ = remove_any(&aside);
    Ok(())
}

/// Exchange two paths atomically; `Ok(false)` where the system or filesystem cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both paths are NUL-terminated strings that outlive the call.
    let r = unsafe {
        libc::syscall(
            libc::SYS_renameat2,
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if r == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::EINVAL | libc::ENOSYS | libc::ENOTSUP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// What a commit does with the entries of an earlier result that the new run did not write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Policy {
    /// Keep them (report folders hold notes, such as a README, beside the outputs).
    Merge,
    /// Drop them: the folder is one run's result and nothing of an earlier run stays beside it.
    Replace,
}

/// An output folder filled in a hidden staging folder and swapped in whole on [`commit`].
///
/// Dropping it without committing removes the staging folder, so a failed run leaves the
/// destination as it was.
///
/// [`commit`]: StagedDir::commit
#[derive(Debug)]
pub struct StagedDir {
    dest: PathBuf,
    staging: PathBuf,
    committed: bool,
    policy: Policy,
}

impl StagedDir {
    /// Stage a folder that a commit replaces whole, so no file of an earlier run survives beside
    /// the new ones. To lose nothing of the user's, `dest` must be absent, empty, or hold
    /// `marker` (a file this kind of output always writes), must not be or hold the current
    /// folder, and must not hold any of `inputs` (which the swap would delete); anything else
    /// is refused now, before any work is done.
    pub fn replacing(dest: &Path, marker: &str, inputs: &[&Path]) -> Result<Self> {
        let dest = resolve_dest(dest)?;
        if dest.exists() {
            if !dest.is_dir() {
                return Err(Error::usage(
                    "out",
                    format!("{} exists and is not a folder: refusing to replace it", dest.display()),
                ));
            }
            let empty = fs::read_dir(&dest).map_err(|e| Error::read(&dest, e))?.next().is_none();
            if !empty && !dest.join(marker).is_file() {
                return Err(Error::usage(
                    "out",
                    format!(
                        "{} exists and is not an earlier output of this command (no {marker} in it): \
                         refusing to replace it; give a new or empty folder",
                        dest.display()
                    ),
                ));
            }
            refuse_holding(&dest, inputs)?;
        }
        Self::start(dest, Policy::Replace)
    }

    /// Stage a folder whose commit keeps the top-level entries (files and folders) of an earlier
    /// result that this run does not write (a report folder's notes), replacing the rest; still
    /// swapped in one step.
    pub fn merging(dest: &Path) -> Result<Self> {
        let dest = resolve_dest(dest)?;
        if dest.exists() && !dest.is_dir() {
            return Err(Error::usage(
                "out",
                format!("{} exists and is not a folder: refusing to replace it", dest.display()),
            ));
        }
        Self::start(dest, Policy::Merge)
    }

    fn start(dest: PathBuf, policy: Policy) -> Result<Self> {
        let parent = parent_of(&dest);
        fs::create_dir_all(&parent).map_err(|e| Error::write(&parent, e))?;
        remove_leftovers(&dest)?;
        let staging = temp_sibling(&dest);
        remove_any(&staging)?;
        fs::create_dir(&staging).map_err(|e| Error::write(&staging, e))?;
        Ok(StagedDir { dest, staging, committed: false, policy })
    }

    /// Where to write the files now.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the files will be once committed.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Put the staged folder in place of the destination in one step (merged with the entries
    /// of the old one that this run did not write, for [`merging`](StagedDir::merging)).
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.policy == Policy::Merge && self.dest.is_dir() {
            link_missing(&self.dest, &self.staging)?;
        }
        swap_dir(&self.staging, &self.dest)?;
        self.committed = true;
        Ok(self.dest.clone())
    }
}

/// The destination as given, or where it points when it is a symbolic link (the swap then
/// replaces the folder it points to, not the link). Its name must be a plain folder name.
fn resolve_dest(dest: &Path) -> Result<PathBuf> {
    let dest = match fs::symlink_metadata(dest) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(dest).map_err(|e| Error::read(dest, e))?,
        _ => dest.to_path_buf(),
    };
    if dest.file_name().is_none() {
        return Err(Error::usage("out", format!("{} is not a folder name", dest.display())));
    }
    Ok(dest)
}

/// Refuse a destination that is or holds the current folder or one of `inputs`.
fn refuse_holding(dest: &Path, inputs: &[&Path]) -> Result<()> {
    let Ok(real) = fs::canonicalize(dest) else { return Ok(()) };
    if std::env::current_dir().and_then(fs::canonicalize).is_ok_and(|cwd| cwd.starts_with(&real)) {
        return Err(Error::usage(
            "out",
            format!(
                "{} is or holds the current folder, which the run would replace: give another",
                dest.display()
            ),
        ));
    }
    for input in inputs {
        if fs::canonicalize(input).is_ok_and(|p| p.starts_with(&real)) {
            return Err(Error::usage(
                "out",
                format!(
                    "{} holds the input {}, which replacing the folder would delete: choose another output folder (out) \
                     or move the input out of it",
                    dest.display(),
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Hard-link (or, where links fail, copy) every entry of `from` that `to` lacks into `to`,
/// folders recursively. The old folder is left whole, so a kill meanwhile loses nothing.
fn link_missing(from: &Path, to: &Path) -> Result<()> {
    for e in fs::read_dir(from).map_err(|e| Error::read(from, e))? {
        let e = e.map_err(|err| Error::read(from, err))?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        let kind = e.file_type().map_err(|err| Error::read(&src, err))?;
        if kind.is_dir() {
            if dst.is_dir() {
                continue;
            }
            if fs::symlink_metadata(&dst).is_err() {
                fs::create_dir(&dst).map_err(|err| Error::write(&dst, err))?;
                link_missing(&src, &dst)?;
            }
        } else if fs::symlink_metadata(&dst).is_err() {
            let linked = if kind.is_symlink() {
                fs::read_link(&src).and_then(|t| symlink(&t, &dst))
            } else {
                fs::hard_link(&src, &dst).or_else(|_| fs::copy(&src, &dst).map(|_| ()))
            };
            linked.map_err(|err| Error::write(&dst, err))?;
        }
    }
    Ok(())
}

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

#[cfg(not(unix))]
fn symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    fs::copy(target, link).map(|_| ())
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PID that was a process of this machine and has exited.
    fn dead_pid() -> u32 {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id();
        child.wait().unwrap();
        assert!(!process_alive(pid));
        pid
    }

    #[test]
    fn staged_dir_leaves_nothing_when_dropped() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        {
            let staged = StagedDir::replacing(&dest, "a.txt", &[]).unwrap();
            write_atomic(&staged.path().join("a.txt"), b"half").unwrap();
        }
        assert!(!dest.exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 0);
    }

    #[test]
    fn replacing_commit_leaves_no_stale_file_and_refuses_a_foreign_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        fs::create_dir(&dest).unwrap();
        fs::write(dest.join("stages.json"), "{}").unwrap();
        fs::write(dest.join("stale.svg"), "old").unwrap();
        let staged = StagedDir::replacing(&dest, "stages.json", &[]).unwrap();
        write_atomic(&staged.path().join("stages.json"), b"new").unwrap();
        staged.commit().unwrap();
        assert_eq!(fs::read_to_string(dest.join("stages.json")).unwrap(), "new");
        assert!(!dest.join("stale.svg").exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1, "staging and old copy removed");

        let foreign = tmp.path().join("thesis");
        fs::create_dir(&foreign).unwrap();
        fs::write(foreign.join("chapter1.tex"), "mine").unwrap();
        let err = StagedDir::replacing(&foreign, "stages.json", &[]).unwrap_err();
        assert!(err.to_string().contains("refusing"), "{err}");
        assert_eq!(fs::read_to_string(foreign.join("chapter1.tex")).unwrap(), "mine");
    }

    #[test]
    fn replacing_refuses_a_folder_holding_an_input() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        fs::create_dir(&dest).unwrap();
        fs::write(dest.join("summary.json"), "{}").unwrap();
        fs::write(dest.join("video.cine"), "frames").unwrap();
        let err = StagedDir::replacing(&dest, "summary.json", &[&dest.join("video.cine")]).unwrap_err();
        assert!(err.to_string().contains("holds the input"), "{err}");
        assert!(err.is_bad_input());
        assert!(dest.join("video.cine").exists());
    }

    #[test]
    fn merging_commit_keeps_notes_and_replaces_outputs() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        fs::create_dir_all(dest.join("notes")).unwrap();
        fs::write(dest.join("a.txt"), "old").unwrap();
        fs::write(dest.join("README.md"), "kept").unwrap();
        fs::write(dest.join("notes/n.txt"), "kept too").unwrap();
        let staged = StagedDir::merging(&dest).unwrap();
        write_atomic(&staged.path().join("a.txt"), b"new").unwrap();
        staged.commit().unwrap();
        assert_eq!(fs::read_to_string(dest.join("a.txt")).unwrap(), "new");
        assert_eq!(fs::read_to_string(dest.join("README.md")).unwrap(), "kept");
        assert_eq!(fs::read_to_string(dest.join("notes/n.txt")).unwrap(), "kept too");
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn both_swaps_give_the_new_folder_and_remove_the_old() {
        for by_renames in [false, true] {
            let tmp = tempfile::tempdir().unwrap();
            let dest = tmp.path().join("out");
            fs::create_dir(&dest).unwrap();
            fs::write(dest.join("old.txt"), "old").unwrap();
            let staging = temp_sibling(&dest);
            fs::create_dir(&staging).unwrap();
            fs::write(staging.join("new.txt"), "new").unwrap();
            swap(&staging, &dest, by_renames).unwrap();
            assert!(dest.join("new.txt").exists() && !dest.join("old.txt").exists(), "{by_renames}");
            assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1, "{by_renames}");
        }
    }

    #[test]
    fn leftovers_of_dead_processes_are_restored_or_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        let pid = dead_pid();
        // Killed between the two renames: NAME missing, the old result aside, the new staged.
        let old = tmp.path().join(format!(".out.old-{pid}"));
        fs::create_dir(&old).unwrap();
        fs::write(old.join("summary.json"), "old").unwrap();
        let partial = tmp.path().join(format!(".out.partial-{pid}"));
        fs::create_dir(&partial).unwrap();
        fs::write(partial.join("summary.json"), "new").unwrap();
        // This process's own staging and an unrelated hidden folder stay.
        let live = tmp.path().join(format!(".out.partial-{}", std::process::id()));
        fs::create_dir(&live).unwrap();
        let other = tmp.path().join(format!(".outer.partial-{pid}"));
        fs::create_dir(&other).unwrap();
        remove_leftovers(&dest).unwrap();
        assert_eq!(fs::read_to_string(dest.join("summary.json")).unwrap(), "old");
        assert!(!old.exists() && !partial.exists());
        assert!(other.exists() && live.exists());

        // With NAME present, an old copy is only removed.
        fs::create_dir(&old).unwrap();
        remove_leftovers(&dest).unwrap();
        assert!(!old.exists());
        assert_eq!(fs::read_to_string(dest.join("summary.json")).unwrap(), "old");
    }

    #[test]
    fn leftover_names_are_matched_exactly() {
        assert_eq!(leftover_pid(".out.partial-12", "out", "partial"), Some(12));
        assert_eq!(leftover_pid(".out.old-12", "out", "old"), Some(12));
        assert_eq!(leftover_pid(".out.partial-12.partial-13", "out", "partial"), None);
        assert_eq!(leftover_pid(".out.partial-", "out", "partial"), None);
        assert_eq!(leftover_pid(".outx.partial-1", "out", "partial"), None);
        assert_eq!(leftover_pid("out.partial-1", "out", "partial"), None);
    }
}
