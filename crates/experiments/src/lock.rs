//! A run folder's lock: one process runs a seed at a time, so two runs of the same seed (two
//! launches of one experiment, two matrix or SLURM tasks naming one cell) never append to the
//! same files.
//!
//! The lock is a file in the folder naming the host and the process that holds it; it is
//! removed when the folder is closed. A lock left by a process that died (same host, no such
//! process) is taken over; any other is refused with the holder named.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::ExperimentError;

/// The lock file of a run folder while a process runs it.
pub const LOCK_FILE: &str = "lock";

/// This machine's name, as the lock records it.
fn host() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| fs::read_to_string("/etc/hostname"))
        .map(|h| h.trim().to_owned())
        .unwrap_or_else(|_| "unknown".to_owned())
}

/// Whether process `pid` runs here: listed in `/proc` and not a zombie (killed, not yet
/// reaped).
fn alive(pid: &str) -> bool {
    let Ok(stat) = fs::read_to_string(Path::new("/proc").join(pid).join("stat")) else {
        return false;
    };
    // "pid (name) state ...": the state follows the name's closing parenthesis.
    let state = stat
        .rsplit_once(')')
        .and_then(|(_, rest)| rest.split_whitespace().next());
    state != Some("Z")
}

/// A held lock; dropping it releases it.
#[derive(Debug)]
pub(crate) struct FolderLock {
    path: PathBuf,
}

impl FolderLock {
    /// Takes the lock of `dir` (creating the folder), or refuses, naming the holder.
    pub(crate) fn take(dir: &Path) -> Result<Self, ExperimentError> {
        fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
        let path = dir.join(LOCK_FILE);
        let here = host();
        let me = format!("{here} {}\n", std::process::id());
        for _ in 0..2 {
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut file) => {
                    file.write_all(me.as_bytes())
                        .map_err(|e| ExperimentError::io(&path, e))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    // "<host> <pid>": stale only when that process has died on this host
                    // (known only where `/proc` lists the processes).
                    let holder = fs::read_to_string(&path).unwrap_or_default();
                    let mut words = holder.split_whitespace();
                    let (h, pid) = (words.next().unwrap_or("?"), words.next().unwrap_or("?"));
                    let stale = h == here && Path::new("/proc/self").exists() && !alive(pid);
                    if !stale {
                        return Err(ExperimentError::Exists(format!(
                            "{} is being run by process {pid} on {h} (its {LOCK_FILE} file says so); wait for it, or delete {} if no such run is going on",
                            dir.display(),
                            path.display()
                        )));
                    }
                    // The holder died: take the lock over.
                    fs::remove_file(&path).map_err(|e| ExperimentError::io(&path, e))?;
                }
                Err(e) => return Err(ExperimentError::io(&path, e)),
            }
        }
        Err(ExperimentError::Exists(format!(
            "{}: could not take {LOCK_FILE} (another process keeps taking it)",
            dir.display()
        )))
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_is_refused_and_a_dead_holders_is_taken_over() {
        let dir = std::env::temp_dir().join(format!("mead-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let lock = FolderLock::take(&dir).unwrap();
        let err = FolderLock::take(&dir).unwrap_err().to_string();
        assert!(
            err.contains("is being run by process")
                && err.contains(&std::process::id().to_string()),
            "{err}"
        );
        drop(lock);
        assert!(!dir.join(LOCK_FILE).exists());
        // A lock of another host is refused; one of a dead process here is taken over.
        fs::write(dir.join(LOCK_FILE), "some-other-host 1\n").unwrap();
        assert!(FolderLock::take(&dir).is_err());
        if Path::new("/proc/self").exists() {
            fs::write(dir.join(LOCK_FILE), format!("{} 4000000000\n", host())).unwrap();
            let again = FolderLock::take(&dir).unwrap();
            drop(again);
        }
        fs::remove_dir_all(&dir).unwrap();
    }
}
