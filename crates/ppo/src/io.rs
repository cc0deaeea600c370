//! Files written so that a crash never leaves a half-written result and nobody can
//! redirect the write: a temporary file with an unpredictable name, created exclusively
//! (`O_EXCL`, so a planted symlink is never followed) in the target's directory, flushed
//! to disk, then renamed over the target (the `tempfile` crate's `persist`).

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct WriteError {
    /// The target.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` atomically; the previous content (if any) stays until the
/// new one is complete on disk. An existing directory at `path` is an error.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source: std::io::Error| WriteError {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| {
        err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a file path",
        ))
    })?;
    if path.is_dir() {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "a directory is in the way",
        )));
    }
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // tempfile makes private (0600) files; results are meant to be shared and served
    // like any file the user writes (0644 before the umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let mut tmp = builder.tempfile_in(dir).map_err(err)?;
    tmp.write_all(bytes).map_err(err)?;
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    #[test]
    fn replaces_content_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
        let err = write_atomic(&dir.path().join("missing/x.json"), b"x").unwrap_err();
        assert!(err.to_string().contains("missing"), "{err}");
    }

    /// Issue 9, item 2: the temp file name was predictable and opened without
    /// `O_EXCL`, so a symlink planted there redirected the write to its target.
    #[cfg(unix)]
    #[test]
    fn regression_writes_follow_no_planted_symlink() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        fs::write(&victim, b"precious").unwrap();
        let target = dir.path().join("eval.json");
        // Plant links under every name the old scheme could use, and at the target itself.
        for pid in [std::process::id(), 1, 2] {
            let link = dir.path().join(format!(".eval.json.tmp{pid}"));
            std::os::unix::fs::symlink(&victim, &link).unwrap();
        }
        write_atomic(&target, b"{}").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert_eq!(fs::read(&target).unwrap(), b"{}");
        // A symlink at the target is replaced, not written through.
        let t2 = dir.path().join("report.md");
        std::os::unix::fs::symlink(&victim, &t2).unwrap();
        write_atomic(&t2, b"new").unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"precious");
        assert!(!fs::symlink_metadata(&t2).unwrap().file_type().is_symlink());
    }
}
