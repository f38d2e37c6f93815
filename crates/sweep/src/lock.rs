//! The advisory lock on an output folder: one writer at a time.
//!
//! The lock is a file [`LOCK_FILE`] in the folder, created exclusively (`O_CREAT | O_EXCL`, so
//! two processes or threads racing for it cannot both win) and holding the owner's process id
//! as decimal text. It is removed when the [`DirLock`] is dropped. A lock file left by a
//! process that no longer runs (killed with SIGKILL, a crashed node) is stale: the next writer
//! checks the recorded pid (on Unix with `kill(pid, 0)`) and takes the lock over. On other
//! platforms a lock file is always taken as live; delete it by hand after a crash.

use crate::error::SweepError;
use std::io::{ErrorKind, Write};
use std::path::{Path, PathBuf};

/// File name of the lock inside an output folder.
pub const LOCK_FILE: &str = "nanopush.lock";

/// How many times a stale lock is replaced before giving up (another writer keeps winning the
/// race for it).
const ATTEMPTS: usize = 8;

/// How many times an empty lock file (its owner between creating it and writing its pid) is
/// read again, 10 ms apart.
const UNWRITTEN_READS: usize = 100;

/// A held lock on an output folder; dropping it removes the lock file.
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock on `dir` (which must exist) for this process.
    ///
    /// Errors: [`SweepError::Locked`] naming the pid of the live writer that holds it, or
    /// [`SweepError::Io`] when the lock file cannot be created or read.
    pub fn acquire(dir: &Path) -> Result<DirLock, SweepError> {
        let path = dir.join(LOCK_FILE);
        let me = std::process::id();
        let mut unwritten = 0;
        let mut attempts = 0;
        while attempts < ATTEMPTS {
            attempts += 1;
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut file) => {
                    let lock = DirLock { path: path.clone() };
                    file.write_all(format!("{me}\n").as_bytes())
                        .and_then(|()| file.sync_all())
                        .map_err(|e| SweepError::io(&path, e))?;
                    return Ok(lock);
                }
                Err(e) if e.kind() == ErrorKind::AlreadyExists => {
                    let text = match std::fs::read_to_string(&path) {
                        Ok(text) => text,
                        // released between our create and our read: try again
                        Err(e) if e.kind() == ErrorKind::NotFound => continue,
                        Err(e) => return Err(SweepError::io(&path, e)),
                    };
                    if text.trim().is_empty() {
                        // not an attempt at the lock: its owner is writing the pid
                        attempts -= 1;
                    }
                    match text.trim().parse::<u32>() {
                        Ok(pid) if pid != me && !alive(pid) => {
                            // stale: its owner is gone
                            unwritten = 0;
                            match std::fs::remove_file(&path) {
                                Ok(()) => continue,
                                Err(e) if e.kind() == ErrorKind::NotFound => continue,
                                Err(e) => return Err(SweepError::io(&path, e)),
                            }
                        }
                        Ok(pid) => {
                            return Err(SweepError::Locked {
                                dir: dir.to_path_buf(),
                                pid: Some(pid),
                                lock: path,
                            });
                        }
                        // created but its pid not yet written: a writer is starting now;
                        // read again shortly, then name it without a pid
                        Err(_) if unwritten < UNWRITTEN_READS => {
                            unwritten += 1;
                            std::thread::sleep(std::time::Duration::from_millis(10));
                            continue;
                        }
                        Err(_) => {
                            return Err(SweepError::Locked {
                                dir: dir.to_path_buf(),
                                pid: None,
                                lock: path,
                            });
                        }
                    }
                }
                Err(e) => return Err(SweepError::io(&path, e)),
            }
        }
        Err(SweepError::io(
            &path,
            std::io::Error::other(format!(
                "could not take the lock after {ATTEMPTS} attempts (other writers keep taking it)"
            )),
        ))
    }

    /// The lock file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // only our own lock: a lock file rewritten by a writer that judged ours stale stays
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| t.trim().parse::<u32>().ok())
            == Some(std::process::id());
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// True when a process with this pid exists (or may exist: the check is conservative).
#[cfg(unix)]
fn alive(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return true;
    };
    // SAFETY: kill with signal 0 sends nothing; it only checks that the process exists.
    if unsafe { libc::kill(pid, 0) } == 0 {
        return true;
    }
    // EPERM: it exists but belongs to another user
    std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// True when a process with this pid exists (or may exist: the check is conservative).
#[cfg(not(unix))]
fn alive(_pid: u32) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_pid_and_released_on_drop() {
        let tmp = tempfile::tempdir().unwrap();
        let first = DirLock::acquire(tmp.path()).unwrap();
        let text = std::fs::read_to_string(first.path()).unwrap();
        assert_eq!(text, format!("{}\n", std::process::id()));
        let err = DirLock::acquire(tmp.path()).unwrap_err();
        let m = err.to_string();
        assert!(
            matches!(err, SweepError::Locked { pid: Some(p), .. } if p == std::process::id()),
            "{m}"
        );
        assert!(
            m.contains(&format!("process {}", std::process::id())),
            "{m}"
        );
        drop(first);
        assert!(!tmp.path().join(LOCK_FILE).exists());
        DirLock::acquire(tmp.path()).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_stale_lock_of_a_dead_process_is_taken_over() {
        let tmp = tempfile::tempdir().unwrap();
        // a child that has exited and been reaped: its pid names no process
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        assert!(!alive(dead));
        std::fs::write(tmp.path().join(LOCK_FILE), format!("{dead}\n")).unwrap();
        let lock = DirLock::acquire(tmp.path()).unwrap();
        let text = std::fs::read_to_string(lock.path()).unwrap();
        assert_eq!(text.trim(), std::process::id().to_string());
    }
}
