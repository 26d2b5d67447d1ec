//! Reading and writing the files `dps` is given, safely.
//!
//! Every file a user names (a scenario, its imports, a memory, `yarp.conf`) is read through
//! [`read_bounded`]: only a regular file, and never more than a limit, whatever `stat` says
//! (devices and FIFOs report a size of 0 and never end). Every file `dps` writes whole (a
//! memory) goes through [`write_atomic`]: a temporary file with a unique name, created
//! exclusively in the target's folder (so a planted symlink is never followed), synced, then
//! renamed over the target, so a reader sees the old file or the new one, never half of one.

use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

/// Why a file could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadError {
    NotFound,
    Denied,
    /// It exists but is not a regular file (`what` says what it is: a folder, a device, …).
    NotRegular {
        what: &'static str,
    },
    /// It is longer than the limit (bytes).
    TooBig {
        limit: u64,
    },
    Io(String),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::NotFound => write!(f, "no such file"),
            ReadError::Denied => write!(f, "permission denied"),
            ReadError::NotRegular { what } => write!(f, "it is {what}, not a regular file"),
            ReadError::TooBig { limit } => write!(f, "it is longer than {limit} bytes"),
            ReadError::Io(e) => write!(f, "{e}"),
        }
    }
}

fn io_error(e: &io::Error) -> ReadError {
    match e.kind() {
        io::ErrorKind::NotFound => ReadError::NotFound,
        io::ErrorKind::PermissionDenied => ReadError::Denied,
        _ => ReadError::Io(e.to_string().to_lowercase()),
    }
}

/// What a file that is not a regular file is, in words.
fn kind_words(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() { "a folder" } else { "not a file" }
}

/// Open `path` for reading without blocking on a FIFO (it is refused right after).
fn open_for_reading(path: &Path) -> io::Result<File> {
    let mut o = OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    o.open(path)
}

/// The bytes of the regular file at `path` (symlinks to one are followed), at most `limit`.
/// Anything else — a folder, a device, a FIFO, a socket — is refused without reading it, and a
/// file that turns out longer than `limit` is refused after reading `limit + 1` bytes, whatever
/// its reported size.
pub fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let meta = std::fs::metadata(path).map_err(|e| io_error(&e))?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular {
            what: kind_words(meta.file_type()),
        });
    }
    if meta.len() > limit {
        return Err(ReadError::TooBig { limit });
    }
    let file = open_for_reading(path).map_err(|e| io_error(&e))?;
    // The path may have been swapped between the two looks: what was opened counts.
    let opened = file.metadata().map_err(|e| io_error(&e))?;
    if !opened.is_file() {
        return Err(ReadError::NotRegular {
            what: kind_words(opened.file_type()),
        });
    }
    let mut bytes = Vec::with_capacity(opened.len().min(limit) as usize);
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(&e))?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooBig { limit });
    }
    Ok(bytes)
}

/// As [`read_bounded`], as UTF-8 text (`Err(None)` from the inner result: not UTF-8, with the
/// offset of the first invalid byte).
pub fn read_text_bounded(path: &Path, limit: u64) -> Result<Result<String, usize>, ReadError> {
    let bytes = read_bounded(path, limit)?;
    Ok(String::from_utf8(bytes).map_err(|e| e.utf8_error().valid_up_to()))
}

/// Replace the file at `path` with `bytes`, atomically: written to a new temporary file in the
/// same folder (a unique name, created with `O_EXCL`, so nothing planted there is followed and
/// concurrent writers never share one), synced to disk, then renamed over `path`. On any error
/// the temporary file is removed and `path` is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = format!(
        ".{}.",
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "dps".into())
    );
    let mut tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(".dps-tmp")
        .tempfile_in(&dir)?;
    // the new file keeps the old one's permissions; a new one is readable as `std::fs::write`
    // would make it (the temporary file was created private)
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode() & 0o7777)
            .unwrap_or(0o644);
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(mode))?;
    }
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    // `persist` renames; on failure the temporary file is dropped, which removes it.
    tmp.persist(path).map_err(|e| e.error)?;
    // The rename is durable once the folder is synced (best effort: not every system can).
    if let Ok(d) = File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// A new file with a unique, unpredictable name in the system's temporary folder, created
/// exclusively, holding `bytes`; its path. For saving what must not be lost when the place the
/// user asked for cannot be written.
pub fn write_new_temp(prefix: &str, suffix: &str, bytes: &[u8]) -> io::Result<PathBuf> {
    let mut tmp = tempfile::Builder::new()
        .prefix(prefix)
        .suffix(suffix)
        .tempfile()?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    let (_, path) = tmp.keep().map_err(|e| e.error)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn devices_and_folders_are_refused_unread() {
        assert_eq!(
            read_bounded(Path::new("/dev/zero"), 10),
            Err(ReadError::NotRegular { what: "a device" })
        );
        assert_eq!(
            read_bounded(Path::new("/"), 10),
            Err(ReadError::NotRegular { what: "a folder" })
        );
    }

    #[test]
    fn a_file_longer_than_the_limit_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a");
        std::fs::write(&f, b"12345").unwrap();
        assert_eq!(read_bounded(&f, 5).unwrap(), b"12345");
        assert_eq!(read_bounded(&f, 4), Err(ReadError::TooBig { limit: 4 }));
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_planted_at_the_old_temporary_name_is_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, b"precious").unwrap();
        let target = dir.path().join("m.json");
        std::os::unix::fs::symlink(&victim, dir.path().join("m.dps-tmp")).unwrap();
        write_atomic(&target, b"new").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        // nothing but the target, the victim and the planted link is left
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }

    #[test]
    fn a_failed_write_leaves_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        // renaming a file over a folder fails
        let target = dir.path().join("taken");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("x"), b"x").unwrap();
        assert!(write_atomic(&target, b"new").is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn concurrent_writers_never_share_a_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("m.json");
        let handles: Vec<_> = (0..8)
            .map(|i| {
                let t = target.clone();
                std::thread::spawn(move || {
                    let body = vec![b'0' + i as u8; 100_000];
                    write_atomic(&t, &body).unwrap();
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
        let got = std::fs::read(&target).unwrap();
        assert_eq!(got.len(), 100_000);
        assert!(got.iter().all(|&b| b == got[0]), "a mixed file");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
