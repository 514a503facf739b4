//! Atomic file output: data goes to a temporary file in the destination's folder, which is
//! renamed over the destination only when every byte was written and flushed. A failed write
//! removes the temporary file, so a failed run leaves nothing behind.
//!
//! A destination that exists and is not a regular file (`/dev/null`, a FIFO), or is a symbolic
//! link (`/dev/stdout`, a link the user made), is never replaced: the staged bytes are copied
//! into it (through the link) on commit instead. Renaming over `/dev/null` as root would turn
//! the device into a plain file for every other program, and renaming over `/dev/stdout` when
//! stdout is a file replaced the link itself with a plain file.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A file written to a temporary name beside its destination, moved into place by
/// [`Staged::commit`]; dropped uncommitted, the temporary file is deleted.
#[derive(Debug)]
pub struct Staged {
    tmp: PathBuf,
    dest: PathBuf,
    done: bool,
}

impl Staged {
    /// Writes `bytes` to a temporary file beside `dest` (flushed and synced).
    pub fn bytes(dest: &Path, bytes: &[u8]) -> Result<Staged> {
        stage(dest, |w| w.write_all(bytes))
    }

    /// Whether [`Staged::commit`] copies into the destination (stdout, a device or FIFO, a
    /// symbolic link) rather than renaming onto it: a copy can fail half way (a full disk
    /// behind a link), a rename in the same folder hardly.
    fn copies(&self) -> bool {
        let (link, special) = self.link_or_special();
        is_stdout(&self.dest) || link || special
    }

    /// Whether the destination is a symbolic link, and whether it exists and is neither a
    /// regular file nor a folder (a device, a FIFO).
    fn link_or_special(&self) -> (bool, bool) {
        let link = std::fs::symlink_metadata(&self.dest).is_ok_and(|m| m.file_type().is_symlink());
        let special = std::fs::metadata(&self.dest).is_ok_and(|m| !m.file_type().is_file() && !m.is_dir());
        (link, special)
    }

    /// Commits files that belong together (a `.node` with its `.ele` and `.face`): the
    /// copies first, then the renames, so that a copy that fails leaves none of the renamed
    /// files behind (the uncommitted ones are deleted when dropped).
    pub fn commit_all(staged: Vec<Staged>) -> Result<()> {
        let (copies, renames): (Vec<Staged>, Vec<Staged>) = staged.into_iter().partition(Staged::copies);
        for s in copies.into_iter().chain(renames) {
            s.commit()?;
        }
        Ok(())
    }

    /// Moves the temporary file onto its destination: a rename, or for a destination that
    /// exists and is not a regular file (a device or a FIFO) or is a symbolic link, a copy
    /// into it (the link is kept and its target written).
    pub fn commit(mut self) -> Result<()> {
        if is_stdout(&self.dest) {
            // `/dev/stdout` (or any name of the file stdout writes to): through the process's
            // own stdout, so the bytes keep their place among what it prints. Opened anew, a
            // redirected stdout's file would be written from offset 0 and then overwritten.
            let copy = || -> io::Result<()> {
                let bytes = std::fs::read(&self.tmp)?;
                let mut out = io::stdout().lock();
                out.write_all(&bytes)?;
                out.flush()
            };
            copy().map_err(io_err(&self.dest))?;
            let _ = std::fs::remove_file(&self.tmp);
            self.done = true;
            return Ok(());
        }
        let (link, special) = self.link_or_special();
        if special || link {
            let copy = || -> io::Result<()> {
                let mut src = File::open(&self.tmp)?;
                let mut dst = OpenOptions::new()
                    .write(true)
                    .truncate(true)
                    .create(link)
                    .open(&self.dest)?;
                io::copy(&mut src, &mut dst)?;
                dst.flush()
            };
            copy().map_err(io_err(&self.dest))?;
            let _ = std::fs::remove_file(&self.tmp);
        } else {
            std::fs::rename(&self.tmp, &self.dest).map_err(io_err(&self.dest))?;
        }
        self.done = true;
        Ok(())
    }
}

/// Whether `dest` is the file this process's stdout writes to (same device and inode).
#[cfg(unix)]
fn is_stdout(dest: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(dest), std::fs::metadata("/proc/self/fd/1")) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn is_stdout(_dest: &Path) -> bool {
    false
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The folder a destination's temporary file goes to.
fn folder_of(dest: &Path) -> PathBuf {
    match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `dest` can be an output file: it is not a folder, the folder it goes in exists,
/// and that folder accepts a new file (probed by creating and removing an empty temporary file:
/// permissions alone do not tell, `/proc` refuses files even to root). `dest` itself is never
/// touched. Run before a long computation, this turns the failure that would come at the very
/// end into an immediate one; every writer checks it again before staging, so a multi-file
/// output never commits one file and then fails on the next.
pub fn check_output_path(dest: &Path) -> Result<()> {
    let refuse = |kind: io::ErrorKind, why: String| Error::Io {
        path: dest.to_path_buf(),
        source: io::Error::new(kind, why),
    };
    if std::fs::metadata(dest).is_ok_and(|m| m.is_dir()) {
        return Err(refuse(
            io::ErrorKind::IsADirectory,
            "is a folder, expected a file name".into(),
        ));
    }
    let dir = folder_of(dest);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {
            let (tmp, file) = create_temp(dest, "probe")?;
            drop(file);
            let _ = std::fs::remove_file(&tmp);
            Ok(())
        }
        Ok(_) => Err(refuse(
            io::ErrorKind::NotADirectory,
            format!("cannot create the file: {} is not a folder", dir.display()),
        )),
        Err(e) => Err(refuse(
            e.kind(),
            format!("cannot create the file: folder {} does not exist", dir.display()),
        )),
    }
}

/// Creates a fresh, empty temporary file `.NAME.PID.N.SUFFIX` beside `dest`. A folder that
/// refuses it is reported on `dest`, naming the folder (the bare OS message, e.g. "No such
/// file or directory" for `/proc`, would not say which part failed).
fn create_temp(dest: &Path, suffix: &str) -> Result<(PathBuf, File)> {
    let dir = folder_of(dest);
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{}.{n}.{suffix}", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => {
                return Err(Error::Io {
                    path: dest.to_path_buf(),
                    source: io::Error::new(
                        e.kind(),
                        format!("cannot create a file in {}: {e}", dir.display()),
                    ),
                })
            }
        }
    }
}

/// Writes `body` into a fresh temporary file beside `dest`; returns it uncommitted.
pub(crate) fn stage(dest: &Path, body: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<Staged> {
    check_output_path(dest)?;
    let (tmp, file) = create_temp(dest, "tmp")?;
    let staged = Staged {
        tmp,
        dest: dest.to_path_buf(),
        done: false,
    };
    let mut w = BufWriter::new(file);
    body(&mut w).map_err(io_err(dest))?;
    let file: File = w.into_inner().map_err(|e| Error::Io {
        path: dest.to_path_buf(),
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io_err(dest))?;
    Ok(staged)
}

/// Writes one file atomically.
pub(crate) fn write_atomic(dest: &Path, body: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
    stage(dest, body)?.commit()
}

/// Reads a whole file, mapping the error to [`Error::Io`] (a folder is refused as such).
pub(crate) fn read_all(path: &Path) -> Result<Vec<u8>> {
    check_input_file(path)?;
    std::fs::read(path).map_err(io_err(path))
}

/// Refuses a folder where an input file is expected, with a message that says so (the OS says
/// "Is a directory (os error 21)", and a folder without an extension would otherwise be
/// reported as an unsupported format). A missing file passes: reading it says so.
pub fn check_input_file(path: &Path) -> Result<()> {
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(Error::Io {
            path: path.to_path_buf(),
            source: io::Error::new(io::ErrorKind::IsADirectory, "is a folder, expected a file"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.mesh");
        let r = write_atomic(&dest, |w| {
            w.write_all(b"partial")?;
            Err(io::Error::other("boom"))
        });
        assert!(matches!(r, Err(Error::Io { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn successful_write_replaces_destination() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.txt");
        std::fs::write(&dest, "old").unwrap();
        write_atomic(&dest, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    #[cfg(unix)]
    fn device_destination_is_written_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let null = Path::new("/dev/null");
        let before = std::fs::metadata(null).unwrap().file_type();
        if !before.is_char_device() {
            return; // the sandbox has no real /dev/null: nothing to protect
        }
        write_atomic(null, |w| w.write_all(b"discarded")).unwrap();
        assert!(std::fs::metadata(null).unwrap().file_type().is_char_device());
        assert!(std::fs::read(null).unwrap().is_empty());
    }

    /// A symbolic link as destination is written through, never replaced: `--stats-json
    /// /dev/stdout` with stdout redirected to a file used to replace the `/dev/stdout` link
    /// with a plain file (for every program on the machine, as root).
    #[test]
    #[cfg(unix)]
    fn symlink_destination_is_written_through() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.json");
        std::fs::write(&target, "old, and longer than the new bytes").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomic(&link, |w| w.write_all(b"new")).unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        // A dangling link: its target is created.
        std::fs::remove_file(&target).unwrap();
        write_atomic(&link, |w| w.write_all(b"again")).unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "again");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no temporary file left"
        );
    }

    #[test]
    fn staged_bytes_appear_only_on_commit() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("stats.json");
        let staged = Staged::bytes(&dest, b"{}").unwrap();
        assert!(!dest.exists());
        staged.commit().unwrap();
        assert_eq!(std::fs::read(&dest).unwrap(), b"{}");
        drop(Staged::bytes(&dest, b"lost").unwrap());
        assert_eq!(std::fs::read(&dest).unwrap(), b"{}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn missing_folder_is_an_io_error() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("no/such/dir/out.txt");
        let r = write_atomic(&dest, |w| w.write_all(b"x"));
        assert!(matches!(&r, Err(Error::Io { path, .. }) if *path == dest));
        let msg = r.unwrap_err().to_string();
        assert!(msg.contains("folder") && msg.contains("does not exist"), "{msg}");
    }

    /// A folder that exists but refuses new files is found by the check, before any work; the
    /// message names the folder, and no probe file is left behind.
    #[test]
    #[cfg(target_os = "linux")]
    fn folder_that_refuses_files_fails_the_check() {
        let proc_dir = Path::new("/proc");
        if !proc_dir.is_dir() || std::fs::write(proc_dir.join("cvdt-probe"), "x").is_ok() {
            return; // no read-only /proc here: nothing to test against
        }
        let e = check_output_path(&proc_dir.join("x.mesh")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with("/proc/x.mesh: cannot create a file in /proc"),
            "{msg}"
        );
        let dir = tempfile::tempdir().unwrap();
        check_output_path(&dir.path().join("ok.mesh")).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "probe removed");
    }

    /// A folder given as an input file is refused as a folder.
    #[test]
    fn folder_input_is_named_a_folder() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_all(dir.path()).unwrap_err();
        assert!(
            matches!(&e, Error::Io { path, .. } if path == dir.path()),
            "{e:?}"
        );
        assert!(e.to_string().ends_with(": is a folder, expected a file"), "{e}");
        assert!(check_input_file(&dir.path().join("missing.mesh")).is_ok());
    }

    /// A folder as destination fails when staging, before anything is committed: the CLI
    /// stages its stats file before writing the mesh, and relies on this to write nothing.
    #[test]
    fn folder_destination_fails_before_commit() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("stats.json");
        std::fs::create_dir(&dest).unwrap();
        let e = Staged::bytes(&dest, b"{}").unwrap_err();
        assert!(matches!(&e, Error::Io { path, .. } if *path == dest), "{e:?}");
        assert!(e.to_string().contains("is a folder"), "{e}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary file left"
        );
        let file = dir.path().join("file");
        std::fs::write(&file, "x").unwrap();
        let e = check_output_path(&file.join("out.mesh")).unwrap_err();
        assert!(e.to_string().contains("is not a folder"), "{e}");
        assert!(check_output_path(&dir.path().join("new.mesh")).is_ok());
        assert!(
            check_output_path(&file).is_ok(),
            "an existing file may be replaced"
        );
    }
}
