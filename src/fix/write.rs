//! In-place writes that never lose the user's file: the new text goes to a temporary file in
//! the same directory (same filesystem, so the rename is atomic), is flushed to disk, takes the
//! original's permissions, and only then replaces it.
//!
//! [`replace_if_unchanged`] adds the checks `fix` needs: a read-only file is refused (even for
//! root, who could write it), and a file whose contents changed since they were read (an
//! editor saved it meanwhile) is left alone, so the user's newer edit is never overwritten
//! with a rewrite of the older text.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Replaces the contents of `path` with `text`. A symbolic link keeps pointing where it did:
/// its target is rewritten.
pub fn write_atomic(path: &Path, text: &str) -> io::Result<()> {
    replace(path, text, None)
}

/// Why [`replace_if_unchanged`] wrote nothing.
pub const READ_ONLY: &str = "the file is read-only";
pub const CHANGED: &str = "the file changed on disk after it was read; run `fix` again";

/// Replaces `path`'s contents with `text` only if they are still `original`, and only if the
/// file is writable by its permissions. Errors name the reason ([`READ_ONLY`], [`CHANGED`] or
/// the I/O error); in every error case the file is as it was.
pub fn replace_if_unchanged(path: &Path, original: &str, text: &str) -> io::Result<()> {
    replace(path, text, Some(original))
}

fn replace(path: &Path, text: &str, original: Option<&str>) -> io::Result<()> {
    let target = fs::canonicalize(path)?;
    let dir = target
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "shader".into());
    let permissions = fs::metadata(&target)?.permissions();
    if original.is_some() && permissions.readonly() {
        return Err(io::Error::new(io::ErrorKind::PermissionDenied, READ_ONLY));
    }
    let tmp = dir.join(format!(
        ".{name}.sdf-normals.{}.{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.set_permissions(permissions)?;
        f.sync_all()?;
        drop(f);
        // Compared as late as possible: the window left is the rename itself.
        if let Some(original) = original {
            if fs::read(&target)? != original.as_bytes() {
                return Err(io::Error::other(CHANGED));
            }
        }
        fs::rename(&tmp, &target)?;
        // The rename itself is durable only once the directory is.
        if let Ok(d) = File::open(&dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn replaces_contents_and_keeps_permissions() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.glsl");
        fs::write(&p, "old").unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, "new\r\n").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "new\r\n");
        assert_eq!(
            fs::metadata(&p).unwrap().permissions().mode() & 0o777,
            0o640
        );
        let leftovers: Vec<_> = fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
    }

    #[test]
    fn writes_through_a_symlink() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.glsl");
        let link = dir.path().join("link.glsl");
        fs::write(&real, "old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, "new").unwrap();
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read_to_string(&real).unwrap(), "new");
    }

    #[test]
    fn a_read_only_file_is_refused_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("ro.glsl");
        fs::write(&p, "old").unwrap();
        fs::set_permissions(&p, fs::Permissions::from_mode(0o444)).unwrap();
        let e = replace_if_unchanged(&p, "old", "new").unwrap_err();
        assert_eq!(e.to_string(), READ_ONLY);
        assert_eq!(fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_file_changed_since_it_was_read_is_not_overwritten() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.glsl");
        fs::write(&p, "as read").unwrap();
        let read = fs::read_to_string(&p).unwrap();
        fs::write(&p, "saved by the editor meanwhile").unwrap();
        let e = replace_if_unchanged(&p, &read, "rewritten").unwrap_err();
        assert_eq!(e.to_string(), CHANGED);
        assert_eq!(
            fs::read_to_string(&p).unwrap(),
            "saved by the editor meanwhile"
        );
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "the temporary file is removed"
        );
        replace_if_unchanged(&p, "saved by the editor meanwhile", "rewritten").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "rewritten");
    }

    #[test]
    fn a_failed_write_leaves_the_original() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("gone.glsl");
        assert!(write_atomic(&p, "x").is_err());
        assert!(!p.exists());
    }
}
