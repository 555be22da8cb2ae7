//! Writing results so that a failed run leaves nothing half-written behind.
//!
//! Every output file is written under a temporary name in the same folder and renamed into place
//! once complete (a rename within one filesystem is atomic). A whole output folder is staged the
//! same way: [`StagedDir`] collects the files in a hidden sibling folder and moves them into the
//! destination only when the run succeeded, so an earlier good result is never replaced by a
//! partial one.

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

fn temp_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

/// An output folder filled in a hidden staging folder and moved into place on [`commit`].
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
    /// Replace the destination whole on commit instead of merging into it.
    replace: bool,
}

impl StagedDir {
    /// Start staging output for `dest` (which may or may not exist yet).
    pub fn new(dest: &Path) -> Result<Self> {
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent).map_err(|e| Error::write(&parent, e))?;
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| Error::usage("--out", format!("{} is not a folder name", dest.display())))?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(|e| Error::write(&staging, e))?;
        }
        fs::create_dir_all(&staging).map_err(|e| Error::write(&staging, e))?;
        Ok(StagedDir { dest: dest.to_path_buf(), staging, committed: false, replace: false })
    }

    /// Like [`new`](StagedDir::new), but [`commit`](StagedDir::commit) replaces the destination
    /// whole, so no file of an earlier run survives beside the new ones. To lose nothing of the
    /// user's, the destination must be absent, empty, or hold `marker` (a file this kind of output
    /// always writes); anything else is refused now, before any work is done.
    pub fn new_replacing(dest: &Path, marker: &str) -> Result<Self> {
        if dest.exists() {
            let empty = fs::read_dir(dest).map_err(|e| Error::read(dest, e))?.next().is_none();
            if !empty && !dest.join(marker).is_file() {
                return Err(Error::usage(
                    "--out",
                    format!(
                        "{} exists and is not an earlier output of this command (no {marker} in it): \
                         refusing to replace it; give a new or empty folder",
                        dest.display()
                    ),
                ));
            }
        }
        let mut staged = Self::new(dest)?;
        staged.replace = true;
        Ok(staged)
    }

    /// Where to write the files now.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Where the files will be once committed.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Move every staged entry into the destination, replacing entries of the same name (or, made
    /// by [`new_replacing`](StagedDir::new_replacing), replace the destination whole).
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.replace {
            return self.commit_replacing();
        }
        fs::create_dir_all(&self.dest).map_err(|e| Error::write(&self.dest, e))?;
        let entries = fs::read_dir(&self.staging).map_err(|e| Error::write(&self.staging, e))?;
        for entry in entries {
            let entry = entry.map_err(|e| Error::write(&self.staging, e))?;
            let target = self.dest.join(entry.file_name());
            if target.is_dir() {
                fs::remove_dir_all(&target).map_err(|e| Error::write(&target, e))?;
            }
            fs::rename(entry.path(), &target).map_err(|e| Error::write(&target, e))?;
        }
        let _ = fs::remove_dir_all(&self.staging);
        self.committed = true;
        Ok(self.dest.clone())
    }
}

impl StagedDir {
    /// The old destination is moved aside first and removed only once the new one is in place.
    fn commit_replacing(mut self) -> Result<PathBuf> {
        let aside = self.staging.with_file_name(format!(
            "{}.old",
            self.staging.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
        ));
        let had_old = self.dest.exists();
        if had_old {
            fs::rename(&self.dest, &aside).map_err(|e| Error::write(&self.dest, e))?;
        }
        if let Err(e) = fs::rename(&self.staging, &self.dest) {
            if had_old {
                let _ = fs::rename(&aside, &self.dest);
            }
            return Err(Error::write(&self.dest, e));
        }
        if had_old {
            let _ = fs::remove_dir_all(&aside);
        }
        self.committed = true;
        Ok(self.dest.clone())
    }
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

    #[test]
    fn staged_dir_leaves_nothing_when_dropped() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        {
            let staged = StagedDir::new(&dest).unwrap();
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
        let staged = StagedDir::new_replacing(&dest, "stages.json").unwrap();
        write_atomic(&staged.path().join("stages.json"), b"new").unwrap();
        staged.commit().unwrap();
        assert_eq!(fs::read_to_string(dest.join("stages.json")).unwrap(), "new");
        assert!(!dest.join("stale.svg").exists());
        assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1, "staging and old copy removed");

        let foreign = tmp.path().join("thesis");
        fs::create_dir(&foreign).unwrap();
        fs::write(foreign.join("chapter1.tex"), "mine").unwrap();
        let err = StagedDir::new_replacing(&foreign, "stages.json").unwrap_err();
        assert!(err.to_string().contains("refusing"), "{err}");
        assert_eq!(fs::read_to_string(foreign.join("chapter1.tex")).unwrap(), "mine");
    }

    #[test]
    fn staged_dir_commit_replaces_files() {
        let tmp = tempfile::tempdir().unwrap();
        let dest = tmp.path().join("out");
        fs::create_dir(&dest).unwrap();
        fs::write(dest.join("a.txt"), "old").unwrap();
        fs::write(dest.join("keep.txt"), "kept").unwrap();
        let staged = StagedDir::new(&dest).unwrap();
        write_atomic(&staged.path().join("a.txt"), b"new").unwrap();
        staged.commit().unwrap();
        assert_eq!(fs::read_to_string(dest.join("a.txt")).unwrap(), "new");
        assert_eq!(fs::read_to_string(dest.join("keep.txt")).unwrap(), "kept");
    }
}
