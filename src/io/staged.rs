//! Staging and the atomic commit: every output of a job is written to a temporary file
//! beside its target and renamed into place only when all of them were written, so a
//! failure leaves no half-written output. The CLI and embedders share it ("correct this
//! file safely").

use super::reason as io_reason;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why staged outputs could not be written. Every message names the target and says
/// whether anything was written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StagedError {
    /// The target is a folder, or has no file name.
    #[error("cannot write {}: it is a folder, not a file; name a file (nothing was written)", .path.display())]
    Folder {
        /// The target.
        path: PathBuf,
    },
    /// Two outputs name one file.
    #[error("cannot write {}: it is named twice among the outputs (also as {}); give every output its own file (nothing was written)", .path.display(), .first.display())]
    NamedTwice {
        /// The second target.
        path: PathBuf,
        /// The first.
        first: PathBuf,
    },
    /// No temporary file can be made beside the target.
    #[error("cannot write {}: cannot create a file in {}: {} (nothing was written)", .path.display(), .dir.display(), io_reason(.source))]
    Create {
        /// The target.
        path: PathBuf,
        /// Its folder.
        dir: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing the temporary file failed.
    #[error("cannot write {}: {} (nothing was written)", .path.display(), io_reason(.source))]
    Write {
        /// The target.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file a target replaces cannot be kept for a roll-back.
    #[error("cannot write {}: cannot keep the file it replaces: {} (nothing was written)", .path.display(), io_reason(.source))]
    Keep {
        /// The target.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A rename into place failed; the targets renamed before it were put back, except
    /// those in `lost`.
    #[error("cannot write {}: {}{}", .path.display(), io_reason(.source), rename_tail(*.renamed, .lost))]
    Rename {
        /// The target.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
        /// Other targets were renamed (and put back) before.
        renamed: bool,
        /// The targets that could not be put back, each with why.
        lost: Vec<String>,
    },
    /// Writing into a device or pipe target failed, after the regular files were
    /// committed.
    #[error("cannot write {}: {}{}", .path.display(), io_reason(.source), special_tail(.written))]
    Special {
        /// The target.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
        /// The outputs that were written.
        written: Vec<PathBuf>,
    },
}

fn rename_tail(renamed: bool, lost: &[String]) -> String {
    if !lost.is_empty() {
        return format!(
            "; these could not be put back as they were: {}",
            lost.join("; ")
        );
    }
    if renamed {
        " (nothing was written; the files already renamed were put back)".to_string()
    } else {
        " (nothing was written)".to_string()
    }
}

fn special_tail(written: &[PathBuf]) -> String {
    if written.is_empty() {
        " (nothing else was written)".to_string()
    } else {
        format!(
            " (the other outputs were written: {})",
            written
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

/// The folder a target is staged in: its parent, or `.` for a bare file name.
pub(crate) fn dir_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What a target path names, to tell two spellings of one file apart from two files:
/// the canonical folder and the file name.
pub fn identity(path: &Path) -> PathBuf {
    let dir = dir_of(path);
    std::fs::canonicalize(&dir)
        .unwrap_or(dir)
        .join(path.file_name().unwrap_or_default())
}

/// Keeps the file a target replaces under a temporary name in the same folder (a hard
/// link, or a copy where links are not possible), so a failed commit can put it back.
fn keep_old(path: &Path) -> std::io::Result<tempfile::TempPath> {
    let kept = tempfile::Builder::new()
        .prefix(".holecomp-old-")
        .make_in(dir_of(path), |p| {
            std::fs::hard_link(path, p).or_else(|_| {
                let mut from = std::fs::File::open(path)?;
                let mut to = std::fs::OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(p)?;
                std::io::copy(&mut from, &mut to)?;
                to.sync_all()
            })
        })?;
    Ok(kept.into_temp_path())
}

/// Files staged in temporary files beside their targets, renamed only when every one
/// was written: nothing half-done reaches the disk.
///
/// [`Staged::commit`] renames them one by one; should a rename fail, the targets already
/// renamed are put back as they were (the old file restored, a new one removed), so a
/// failed commit leaves every target as it found it. Only a crash of the machine in the
/// middle of the renames can leave some targets new and others old.
///
/// A target that exists and is no regular file (`/dev/null`, a named pipe, a terminal) is
/// never renamed over: that would replace the device node (as root, `/dev/null` itself).
/// Its bytes are written into it after every regular file is in place.
#[derive(Default)]
pub struct Staged {
    files: Vec<(tempfile::NamedTempFile, PathBuf)>,
    special: Vec<(PathBuf, Vec<u8>)>,
    /// Targets opened with [`Staged::open`] and not finished yet.
    open: Vec<PathBuf>,
}

/// One output being written into its temporary file ([`Staged::open`]): a writer that
/// can read back what it holds, handed to [`Staged::finish`] when it is complete, or
/// dropped (which removes the temporary file). Its write errors name the target.
pub struct Stage {
    path: PathBuf,
    to: StageTo,
    /// The sync to the disk that [`Write::flush`] started in the background (while the
    /// job reads its output back or renders its reports); [`Staged::finish`] waits for
    /// it.
    syncing: Option<std::thread::JoinHandle<std::io::Result<()>>>,
    /// Written since that sync started (or none started): [`Staged::finish`] syncs then.
    dirty: bool,
}

enum StageTo {
    File(std::io::BufWriter<tempfile::NamedTempFile>),
    /// A device or pipe target: its bytes wait in memory for the commit.
    Memory(Vec<u8>),
}

impl Stage {
    /// The target.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn failed(&self, source: std::io::Error) -> std::io::Error {
        std::io::Error::other(StagedError::Write {
            path: self.path.clone(),
            source,
        })
    }

    /// Everything written so far, read back from the temporary file.
    pub(crate) fn read_back(&mut self) -> std::io::Result<Vec<u8>> {
        use std::io::{Read, Seek, SeekFrom};
        let r = match &mut self.to {
            StageTo::Memory(v) => return Ok(v.clone()),
            StageTo::File(w) => w.flush().and_then(|_| {
                let f = w.get_mut().as_file_mut();
                let mut back = Vec::with_capacity(f.metadata()?.len() as usize);
                f.seek(SeekFrom::Start(0))?;
                f.read_to_end(&mut back)?;
                f.seek(SeekFrom::End(0))?;
                Ok(back)
            }),
        };
        r.map_err(|e| self.failed(e))
    }
}

impl Write for Stage {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.dirty = true;
        let r = match &mut self.to {
            StageTo::File(w) => w.write(buf),
            StageTo::Memory(v) => v.write(buf),
        };
        r.map_err(|e| self.failed(e))
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.dirty = true;
        let r = match &mut self.to {
            StageTo::File(w) => w.write_all(buf),
            StageTo::Memory(v) => v.write_all(buf),
        };
        r.map_err(|e| self.failed(e))
    }

    /// Hands everything written to the system and, the first time, starts syncing the
    /// file to the disk in the background, so that [`Staged::finish`] (which waits for
    /// it, and syncs again what was written after) need not wait for all of it.
    fn flush(&mut self) -> std::io::Result<()> {
        let r = match &mut self.to {
            StageTo::File(w) => w.flush().map(|_| {
                if self.syncing.is_none() {
                    // Without a second handle or a thread, finish syncs it all.
                    let file = w.get_ref().as_file().try_clone().ok();
                    self.syncing = file.and_then(|f| {
                        std::thread::Builder::new()
                            .name("holecomp-sync".into())
                            .spawn(move || f.sync_all())
                            .ok()
                    });
                    self.dirty = self.syncing.is_none();
                }
            }),
            StageTo::Memory(_) => Ok(()),
        };
        r.map_err(|e| self.failed(e))
    }
}

/// A stage is the job's output sink: written during the walk, read back for the
/// read-back before anything is committed.
impl crate::correct::Output for Stage {
    fn writer(&mut self) -> &mut dyn Write {
        self
    }

    fn written(&mut self) -> std::io::Result<std::borrow::Cow<'_, [u8]>> {
        self.read_back().map(std::borrow::Cow::Owned)
    }
}

/// The [`StagedError`] a [`Stage`]'s write error carries, if it is one.
pub fn staged_error(e: &std::io::Error) -> Option<&StagedError> {
    e.get_ref()?.downcast_ref::<StagedError>()
}

/// Whether `path` exists and is not a regular file or folder: a device, a named pipe or
/// a socket, written into rather than replaced.
fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

impl Staged {
    /// An empty set.
    pub fn new() -> Staged {
        Staged::default()
    }

    /// Writes `bytes` to a temporary file in `path`'s folder. Refuses a folder, and a
    /// target already staged (it would silently replace the first one's contents).
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> Result<(), StagedError> {
        self.add_with(path, |w| w.write_all(bytes))
    }

    /// [`Staged::add`], the bytes written by `write` as they are produced (through a
    /// buffer, straight into the temporary file), so an output need not be held in
    /// memory whole. A device or pipe target gets them after the commit, so they are
    /// kept in memory for it. An error of `write` stages nothing.
    pub(crate) fn add_with(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), StagedError> {
        let mut stage = self.open(path)?;
        match write(&mut stage) {
            Ok(()) => self.finish(stage),
            Err(source) => {
                self.open.retain(|p| p.as_path() != stage.path());
                Err(StagedError::Write {
                    path: path.to_path_buf(),
                    source,
                })
            }
        }
    }

    /// Starts the output `path`: its temporary file is made beside it now, and written
    /// as the returned [`Stage`] is; [`Staged::finish`] adds it to the set. Refuses a
    /// folder, and a target already staged or open.
    pub fn open(&mut self, path: &Path) -> Result<Stage, StagedError> {
        let target = || path.to_path_buf();
        if path.file_name().is_none() || path.is_dir() {
            return Err(StagedError::Folder { path: target() });
        }
        let id = identity(path);
        if let Some(first) = self
            .files
            .iter()
            .map(|(_, p)| p)
            .chain(self.special.iter().map(|(p, _)| p))
            .chain(self.open.iter())
            .find(|p| identity(p) == id)
        {
            return Err(StagedError::NamedTwice {
                path: target(),
                first: first.clone(),
            });
        }
        let to = if is_special(path) {
            StageTo::Memory(Vec::new())
        } else {
            // 0o666 before the umask, as for any new file (tempfile's default is 0o600).
            let mut builder = tempfile::Builder::new();
            builder.prefix(".holecomp-");
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                builder.permissions(std::fs::Permissions::from_mode(0o666));
            }
            // The temporary file's name is never shown: the user knows only the target.
            // On failure it is dropped, which removes the partial temporary file.
            let tmp = builder
                .tempfile_in(dir_of(path))
                .map_err(|source| StagedError::Create {
                    path: target(),
                    dir: dir_of(path),
                    source,
                })?;
            StageTo::File(std::io::BufWriter::with_capacity(1 << 16, tmp))
        };
        self.open.push(path.to_path_buf());
        Ok(Stage {
            path: path.to_path_buf(),
            to,
            syncing: None,
            dirty: true,
        })
    }

    /// Adds a complete [`Stage`] to the set (its file reaches the disk now).
    pub fn finish(&mut self, stage: Stage) -> Result<(), StagedError> {
        self.open.retain(|p| p.as_path() != stage.path);
        let Stage {
            path,
            to,
            syncing,
            dirty,
        } = stage;
        match to {
            StageTo::Memory(bytes) => self.special.push((path, bytes)),
            StageTo::File(out) => {
                // The sync a flush started first (its error is the file's), then one for
                // whatever was written after it started.
                let started = syncing.map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(std::io::Error::other("the sync to the disk stopped"))
                    })
                });
                let tmp = out
                    .into_inner()
                    .map_err(|e| e.into_error())
                    .and_then(|tmp| match started {
                        Some(Err(e)) => Err(e),
                        Some(Ok(())) if !dirty => Ok(tmp),
                        _ => tmp.as_file().sync_all().map(|_| tmp),
                    })
                    .map_err(|source| StagedError::Write {
                        path: path.clone(),
                        source,
                    })?;
                self.files.push((tmp, path));
            }
        }
        Ok(())
    }

    /// Renames every staged file into place: all of them, or (on failure) none.
    pub fn commit(self) -> Result<(), StagedError> {
        // Keep every file about to be replaced first: nothing visible changes yet.
        let mut kept: Vec<Option<tempfile::TempPath>> = Vec::with_capacity(self.files.len());
        for (_, path) in &self.files {
            if std::fs::symlink_metadata(path).is_ok() {
                kept.push(Some(keep_old(path).map_err(|source| {
                    StagedError::Keep {
                        path: path.clone(),
                        source,
                    }
                })?));
            } else {
                kept.push(None);
            }
        }
        let mut done: Vec<PathBuf> = Vec::new();
        for (tmp, path) in self.files {
            if let Err(e) = tmp.persist(&path) {
                let mut lost = Vec::new();
                for (i, p) in done.iter().enumerate().rev() {
                    let undone = match kept[i].take() {
                        Some(old) => old.persist(p).map_err(|e| e.error),
                        None => std::fs::remove_file(p),
                    };
                    if let Err(e) = undone {
                        lost.push(format!("{}: {}", p.display(), io_reason(&e)));
                    }
                }
                return Err(StagedError::Rename {
                    path,
                    source: e.error,
                    renamed: !done.is_empty(),
                    lost,
                });
            }
            done.push(path);
        }
        // The renames reach the disk with their folders (each folder once).
        let mut dirs: Vec<PathBuf> = done.iter().map(|p| dir_of(p)).collect();
        dirs.sort();
        dirs.dedup();
        for dir in dirs {
            if let Ok(d) = std::fs::File::open(dir) {
                let _ = d.sync_all();
            }
        }
        drop(kept);
        for (path, bytes) in &self.special {
            let written = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .and_then(|mut f| f.write_all(bytes).and_then(|_| f.flush()));
            if let Err(source) = written {
                return Err(StagedError::Special {
                    path: path.clone(),
                    source,
                    written: done,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Staged;
    use std::fs;

    /// A rename that fails after another one succeeded puts the first target back: the
    /// old file where one existed, no file where none did.
    #[test]
    fn regression_commit_puts_back_earlier_renames_when_a_later_one_fails() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("old.nc");
        let new = dir.path().join("new.nc");
        let third = dir.path().join("third.md");
        fs::write(&old, b"the old program\n").unwrap();
        let mut s = Staged::new();
        s.add(&old, b"corrected\n").unwrap();
        s.add(&new, b"also corrected\n").unwrap();
        s.add(&third, b"report\n").unwrap();
        // The last rename fails: its temporary file vanished.
        fs::remove_file(s.files[2].0.path()).unwrap();
        let err = s.commit().expect_err("the commit must fail").to_string();
        assert!(
            err.contains("third.md") && err.contains("put back"),
            "{err}"
        );
        assert_eq!(fs::read(&old).unwrap(), b"the old program\n");
        assert!(!new.exists());
        assert!(!third.exists());
        let left: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(left, ["old.nc"], "no temporary file may remain");
    }

    /// A flush starts the sync in the background; bytes written after it still reach
    /// the committed file, and a stage that is never flushed is synced by `finish`.
    #[test]
    fn a_stage_flushed_early_or_never_commits_everything_written() {
        use std::io::Write;
        let dir = tempfile::tempdir().unwrap();
        let (a, b, c) = (
            dir.path().join("a.nc"),
            dir.path().join("b.diff"),
            dir.path().join("c.nc"),
        );
        let mut s = Staged::new();
        let mut sa = s.open(&a).unwrap();
        sa.write_all(b"first half, ").unwrap();
        sa.flush().unwrap();
        assert!(sa.syncing.is_some() && !sa.dirty);
        sa.write_all(b"second half\n").unwrap();
        sa.flush().unwrap();
        assert!(sa.dirty, "written after the sync started");
        assert_eq!(sa.read_back().unwrap(), b"first half, second half\n");
        let mut sb = s.open(&b).unwrap();
        sb.write_all(b"all before the flush\n").unwrap();
        sb.flush().unwrap();
        let mut sc = s.open(&c).unwrap();
        sc.write_all(b"never flushed\n").unwrap();
        s.finish(sa).unwrap();
        s.finish(sb).unwrap();
        s.finish(sc).unwrap();
        s.commit().unwrap_or_else(|f| panic!("{f}"));
        assert_eq!(fs::read(&a).unwrap(), b"first half, second half\n");
        assert_eq!(fs::read(&b).unwrap(), b"all before the flush\n");
        assert_eq!(fs::read(&c).unwrap(), b"never flushed\n");
    }

    #[test]
    fn commit_replaces_existing_files_and_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.nc");
        fs::write(&a, b"old").unwrap();
        let mut s = Staged::new();
        s.add(&a, b"new").unwrap();
        s.add(&dir.path().join("b.json"), b"{}").unwrap();
        s.commit().unwrap_or_else(|f| panic!("{f}"));
        assert_eq!(fs::read(&a).unwrap(), b"new");
        let mut left: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["a.nc", "b.json"]);
    }

    #[test]
    fn a_target_named_twice_is_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.nc");
        let mut s = Staged::new();
        s.add(&a, b"program").unwrap();
        let again = dir.path().join(".").join("a.nc");
        let err = s.add(&again, b"report").expect_err("refused").to_string();
        assert!(err.contains("named twice"), "{err}");
    }

    #[cfg(unix)]
    #[test]
    fn staged_files_get_the_usual_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.nc");
        let mut s = Staged::new();
        s.add(&a, b"x").unwrap_or_else(|f| panic!("{f}"));
        s.commit().unwrap_or_else(|f| panic!("{f}"));
        let mode = fs::metadata(&a).unwrap().permissions().mode() & 0o777;
        // The same as any new file under the current umask, not tempfile's 0o600.
        let plain = dir.path().join("plain");
        fs::write(&plain, b"x").unwrap();
        let want = fs::metadata(&plain).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, want, "{mode:o} vs {want:o}");
    }

    #[test]
    fn add_with_streams_into_the_staged_file_and_a_failed_writer_stages_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.nc");
        let b = dir.path().join("b.diff");
        let mut s = Staged::new();
        s.add_with(&a, |w| {
            for i in 0..100_000 {
                writeln!(w, "X{i}.")?;
            }
            Ok(())
        })
        .unwrap_or_else(|f| panic!("{f}"));
        let err = s
            .add_with(&b, |w| {
                w.write_all(b"half")?;
                Err(std::io::Error::other("the renderer failed"))
            })
            .expect_err("refused");
        assert!(matches!(err, super::StagedError::Write { .. }), "{err}");
        assert!(err.to_string().contains("nothing was written"), "{err}");
        s.commit().unwrap_or_else(|f| panic!("{f}"));
        let text = fs::read_to_string(&a).unwrap();
        assert_eq!(text.lines().count(), 100_000);
        assert!(text.ends_with("X99999.\n"));
        let mut left: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(
            left,
            ["a.nc"],
            "no temporary file of the failed output may remain"
        );
    }
}
