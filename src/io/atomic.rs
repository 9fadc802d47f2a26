//! Atomic whole-file replacement: write to a temporary sibling, `fsync` it, `rename` it over the
//! target, then `fsync` the folder.
//!
//! The temporary file is `<path>.tmp-<pid>` in the same folder as `path` (so `rename` never
//! crosses a file system). POSIX `rename` replaces the target atomically: a reader, or a run
//! killed at any instant, sees either the complete old file or the complete new one, never a
//! mix. The `fsync` of the file before the rename and of the folder after it make the new
//! content and the new name durable across a power loss too. A writer that fails leaves the old
//! file untouched and removes its temporary file; a process killed mid-write can leave a stale
//! `<path>.tmp-<pid>`, which [`remove_stale_temps`] deletes.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use super::IoError;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary sibling `<path>.tmp-<pid>` used for `path` by this process.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".tmp-{}", std::process::id()));
    path.with_file_name(name)
}

/// Atomically replaces (or creates) `path` with `bytes`.
///
/// Steps: create `<path>.tmp-<pid>`, write all bytes, `fsync` the file, `rename` it onto
/// `path`, `fsync` the parent folder. On any error the temporary file is removed and `path`
/// keeps its previous content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    write_atomic_with(path, |tmp| {
        let mut f = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(tmp)
            .map_err(|e| IoError::new(tmp, format!("cannot create temporary file: {e}")))?;
        f.write_all(bytes).map_err(|e| IoError::new(tmp, format!("write failed: {e}")))
    })
}

/// [`write_atomic`] for a small record that must not be left stale (the run summary): when the
/// atomic replacement fails and `path` exists, `path` is overwritten in place instead. On a full
/// file system the temporary copy gets no blocks, but truncating `path` frees the blocks its
/// new content of about the same size needs. In that case the write is not atomic (a kill
/// during it can leave a torn file), which beats a summary that says `running` for a run that
/// failed. The error returned names both attempts.
pub fn write_atomic_or_in_place(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    match write_atomic(path, bytes) {
        Ok(()) => Ok(()),
        Err(atomic) if path.is_file() => {
            let in_place = OpenOptions::new()
                .write(true)
                .truncate(true)
                .open(path)
                .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()));
            in_place.map_err(|e| IoError::new(path, format!("{atomic}; overwriting it in place failed too: {e}")))
        }
        Err(atomic) => Err(atomic),
    }
}

/// Atomically replaces (or creates) `path` with a file produced by `writer`.
///
/// `writer` receives the temporary path `<path>.tmp-<pid>` (which does not exist yet) and must
/// create and fully write and close the file there, e.g. an HDF5 file created with
/// `hdf5::File::create(tmp)` and dropped before returning. Then the temporary file is
/// `fsync`ed, renamed onto `path`, and the parent folder is `fsync`ed. If `writer` returns an
/// error (its `Display` becomes the reason) or any later step fails, the temporary file is
/// removed and `path` is left as it was.
pub fn write_atomic_with<F, E>(path: &Path, writer: F) -> Result<(), IoError>
where
    F: FnOnce(&Path) -> Result<(), E>,
    E: std::fmt::Display,
{
    let tmp = temp_path(path);
    let result = (|| {
        writer(&tmp).map_err(|e| IoError::new(path, e))?;
        sync_file(&tmp)?;
        fs::rename(&tmp, path)
            .map_err(|e| IoError::new(path, format!("cannot rename {} onto it: {e}", tmp.display())))?;
        sync_parent(path)
    })();
    if result.is_err() && tmp.exists() {
        // Best effort: the error already returned is the one that matters.
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Removes every `<path>.tmp-<pid>` left by killed processes next to `path` (any pid,
/// including this process's own); returns how many were removed.
pub fn remove_stale_temps(path: &Path) -> Result<usize, IoError> {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return Ok(0);
    };
    let prefix = format!("{name}.tmp-");
    let dir = parent_dir(path);
    let entries = fs::read_dir(&dir).map_err(|e| IoError::new(&dir, format!("cannot list folder: {e}")))?;
    let mut removed = 0;
    for entry in entries.flatten() {
        let entry_name = entry.file_name();
        let Some(s) = entry_name.to_str() else {
            continue;
        };
        if let Some(pid) = s.strip_prefix(&prefix) {
            if !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()) {
                fs::remove_file(entry.path())
                    .map_err(|e| IoError::new(&entry.path(), format!("cannot remove: {e}")))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn sync_file(path: &Path) -> Result<(), IoError> {
    let f = File::open(path).map_err(|e| IoError::new(path, format!("writer left no file to commit: {e}")))?;
    f.sync_all().map_err(|e| IoError::new(path, format!("fsync failed: {e}")))
}

fn sync_parent(path: &Path) -> Result<(), IoError> {
    let dir = parent_dir(path);
    let d = File::open(&dir).map_err(|e| IoError::new(&dir, format!("cannot open folder: {e}")))?;
    d.sync_all().map_err(|e| IoError::new(&dir, format!("fsync of folder failed: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fvpm-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        d
    }

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .map(|r| r.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect())
            .unwrap_or_default();
        v.sort();
        v
    }

    #[test]
    fn a_record_that_cannot_be_replaced_atomically_is_overwritten_in_place() {
        let d = scratch("in-place");
        let p = d.join("summary.json");
        // A folder where the temporary file would go makes the atomic path fail, as a full
        // file system does (no blocks for the temporary copy).
        fs::create_dir_all(temp_path(&p)).unwrap_or_else(|e| panic!("{e}"));
        assert!(write_atomic(&p, b"x").is_err());
        assert!(write_atomic_or_in_place(&p, b"x").is_err(), "nothing to overwrite: the error stands");
        assert!(!p.exists());
        fs::write(&p, b"status: running, a longer old record").unwrap_or_else(|e| panic!("{e}"));
        write_atomic_or_in_place(&p, b"status: failed").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(fs::read(&p).ok().as_deref(), Some(&b"status: failed"[..]));
    }

    #[test]
    fn successful_write_leaves_only_the_final_file() {
        let d = scratch("ok");
        let p = d.join("summary.json");
        write_atomic(&p, b"first").unwrap_or_else(|e| panic!("{e}"));
        write_atomic(&p, b"second, longer").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(fs::read(&p).ok().as_deref(), Some(&b"second, longer"[..]));
        assert_eq!(listing(&d), vec!["summary.json".to_string()]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn failing_writer_keeps_the_old_file_and_removes_its_temp() {
        let d = scratch("fail");
        let p = d.join("checkpoint.h5");
        write_atomic(&p, b"old content").unwrap_or_else(|e| panic!("{e}"));
        let err = write_atomic_with(&p, |tmp| {
            fs::write(tmp, b"half a new fi").map_err(|e| e.to_string())?;
            Err::<(), _>("simulated failure".to_string())
        })
        .err()
        .unwrap_or_else(|| panic!("a failing writer must give an error"));
        assert!(err.to_string().contains("checkpoint.h5"), "error names the file: {err}");
        assert!(err.to_string().contains("simulated failure"), "error keeps the reason: {err}");
        assert_eq!(fs::read(&p).ok().as_deref(), Some(&b"old content"[..]));
        assert_eq!(listing(&d), vec!["checkpoint.h5".to_string()]);
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn writer_that_creates_nothing_is_an_error_and_keeps_the_old_file() {
        let d = scratch("nothing");
        let p = d.join("a.bin");
        write_atomic(&p, b"keep").unwrap_or_else(|e| panic!("{e}"));
        let r = write_atomic_with(&p, |_tmp| Ok::<(), String>(()));
        assert!(r.is_err());
        assert_eq!(fs::read(&p).ok().as_deref(), Some(&b"keep"[..]));
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn missing_folder_is_an_error_naming_the_path() {
        let d = scratch("nofolder");
        let p = d.join("no/such/folder/x.json");
        let err = write_atomic(&p, b"x").err().unwrap_or_else(|| panic!("must fail"));
        assert!(err.to_string().contains("no/such/folder"), "{err}");
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn stale_temps_are_removed_and_others_kept() {
        let d = scratch("stale");
        let p = d.join("checkpoint.h5");
        for n in ["checkpoint.h5", "checkpoint.h5.tmp-123", "checkpoint.h5.tmp-9", "checkpoint.h5.tmp-x", "other.tmp-1"]
        {
            fs::write(d.join(n), b"x").unwrap_or_else(|e| panic!("{e}"));
        }
        assert_eq!(remove_stale_temps(&p).ok(), Some(2));
        assert_eq!(listing(&d), vec!["checkpoint.h5", "checkpoint.h5.tmp-x", "other.tmp-1"]);
        let _ = fs::remove_dir_all(&d);
    }
}
