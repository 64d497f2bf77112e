//! Atomic file writes: whole new content or the old file untouched, never a truncated mix.
//!
//! A model or result file is often the only copy of hours of robot time. Writing it in place
//! (`File::create` truncates first) loses it when the write is interrupted (SIGKILL, a full
//! disk, a file-size limit) — even on the handled error path, and even when the file being
//! written is the input being updated. [`write_atomic`] writes a temporary file in the same
//! directory, flushes it to disk, and renames it over the target, which POSIX makes atomic.
//! [`crate::Decomposed::save`] writes through it; tools use it for their other outputs.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of concurrent writes within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically: either `path` holds all of `bytes` afterwards, or it
/// is exactly as it was (absent or byte-identical), whatever happens during the write.
///
/// The bytes go to a temporary file `.NAME.PID.N.tmp` beside `path` (so the final rename
/// stays on one file system), which is synced to disk and renamed over `path`; the directory
/// is synced too on Unix. An existing target keeps its permissions; a symbolic link is
/// followed, so the file it points to is replaced and the link kept. On an error the
/// temporary file is removed; a process killed mid-write can leave it behind, never a
/// damaged `path`.
///
/// ```
/// let dir = std::env::temp_dir().join(format!("kinedec-atomic-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let path = dir.join("model.json");
/// kinedec_core::atomic::write_atomic(&path, b"{\"old\": true}")?;
/// kinedec_core::atomic::write_atomic(&path, b"{\"new\": true}")?;
/// assert_eq!(std::fs::read(&path)?, b"{\"new\": true}");
/// // A failed write (here: the target is a directory) leaves everything as it was.
/// assert!(kinedec_core::atomic::write_atomic(&dir, b"x").is_err());
/// assert_eq!(std::fs::read_dir(&dir)?.count(), 1);
/// std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
    let target = resolve(path.as_ref())?;
    let file_name = target.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} is not a file path", target.display()),
        )
    })?;
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(
        ".{}.{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = write_then_rename(&tmp, &target, bytes);
    if result.is_err() {
        // Best effort: the error that matters is the write's.
        let _ = fs::remove_file(&tmp);
    }
    result?;
    sync_dir(&dir);
    Ok(())
}

/// The file a write to `path` must replace: a symbolic link's target, else `path`.
fn resolve(path: &Path) -> io::Result<PathBuf> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path),
        _ => Ok(path.to_path_buf()),
    }
}

fn write_then_rename(tmp: &Path, target: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = OpenOptions::new().write(true).create_new(true).open(tmp)?;
    if let Ok(old) = fs::metadata(target)
        && old.is_file()
    {
        file.set_permissions(old.permissions())?;
    }
    file.write_all(bytes)?;
    file.sync_all()?;
    drop(file);
    fs::rename(tmp, target)
}

/// Makes the rename durable (Unix); elsewhere, and if the directory cannot be opened, the
/// rename itself is what we have.
fn sync_dir(dir: &Path) {
    if cfg!(unix)
        && let Ok(d) = File::open(dir)
    {
        let _ = d.sync_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "kinedec-atomic-{name}-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn replaces_content_and_leaves_no_temporary_file() {
        let dir = scratch("replace");
        let path = dir.join("m.json");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second, longer").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second, longer");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary_file() {
        let dir = scratch("fail");
        let path = dir.join("m.json");
        write_atomic(&path, b"good model").unwrap();
        // Writing into a directory that does not exist fails before anything is touched.
        assert!(write_atomic(dir.join("missing/m.json"), b"x").is_err());
        // Renaming a file over a non-empty directory fails after the temporary file exists.
        let sub = dir.join("sub");
        fs::create_dir_all(sub.join("inside")).unwrap();
        assert!(write_atomic(&sub, b"x").is_err());
        assert_eq!(fs::read(&path).unwrap(), b"good model");
        let mut names: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["m.json", "sub"]);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn keeps_permissions_and_follows_symbolic_links() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("link");
        let real = dir.join("real.json");
        fs::write(&real, b"old").unwrap();
        fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).unwrap();
        let link = dir.join("link.json");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&real).unwrap(), b"new");
        let mode = fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        fs::remove_dir_all(&dir).unwrap();
    }
}
