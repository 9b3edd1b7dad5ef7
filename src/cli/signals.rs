//! SIGINT, SIGTERM and SIGHUP: remove the temporary files of unfinished
//! atomic writes, then exit with 128 + the signal number (130, 143, 129).
//!
//! Every temporary file of [`super::output`] is created, renamed into place
//! and deleted under the lock of one registry of live temporary paths. The
//! handler (a thread of its own, so it may lock and allocate) takes that
//! lock, deletes what is registered and exits while still holding it: a
//! write is then either complete at its destination (renamed before the
//! signal) or absent, and an existing destination keeps its old content.
//! The exit does not wait for computations: rayon's workers simply end with
//! the process. A signal ignored at start (`nohup`, background jobs of a
//! script) stays ignored.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Temporary files not yet renamed into place nor deleted.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Whether `sig` was ignored when the program started (`nohup`, or a
/// background job of a script): it then stays ignored.
#[cfg(unix)]
fn ignored(sig: i32) -> bool {
    // SAFETY: with a null new action sigaction only reads the current one
    // into `old`, a plain C struct for which all-zero bytes are valid.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(sig, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

/// Start the handler thread for the signals not ignored at start. Until
/// then the signals keep their default action (the process ends without
/// cleanup, but no temporary file exists before the command runs).
#[cfg(not(unix))]
pub fn install() -> std::io::Result<()> {
    Ok(())
}

/// Start the handler thread for the signals not ignored at start. Until
/// then the signals keep their default action (the process ends without
/// cleanup, but no temporary file exists before the command runs).
#[cfg(unix)]
pub fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let wanted: Vec<i32> = [SIGINT, SIGTERM, SIGHUP]
        .into_iter()
        .filter(|&s| !ignored(s))
        .collect();
    if wanted.is_empty() {
        return Ok(());
    }
    let mut signals = signal_hook::iterator::Signals::new(wanted)?;
    std::thread::Builder::new()
        .name("gearopt-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let list = live();
                for p in list.iter() {
                    let _ = std::fs::remove_file(p);
                }
                // The guard is kept: no write may start or finish any more.
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

/// A temporary file in the registry; dropping it deletes the file.
pub struct LiveTemp {
    file: Option<tempfile::NamedTempFile>,
}

impl LiveTemp {
    /// Create a temporary file in `dir` and register it, in one step under
    /// the registry's lock.
    pub fn new_in(dir: &Path) -> std::io::Result<Self> {
        let mut list = live();
        let file = tempfile::NamedTempFile::new_in(dir)?;
        list.push(file.path().to_path_buf());
        Ok(Self { file: Some(file) })
    }

    /// The open file.
    pub fn as_file_mut(&mut self) -> &mut std::fs::File {
        self.file
            .as_mut()
            .expect("a live temporary file")
            .as_file_mut()
    }

    /// Rename the file over `path` and unregister it, under the lock.
    pub fn persist(mut self, path: &Path) -> std::io::Result<()> {
        let mut list = live();
        let file = self.file.take().expect("a live temporary file");
        let tmp = file.path().to_path_buf();
        match file.persist(path) {
            Ok(_) => {
                list.retain(|p| *p != tmp);
                Ok(())
            }
            Err(e) => {
                // Dropping the returned file deletes it, still under the lock.
                drop(e.file);
                list.retain(|p| *p != tmp);
                Err(e.error)
            }
        }
    }
}

impl Drop for LiveTemp {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            let mut list = live();
            let tmp = file.path().to_path_buf();
            drop(file);
            list.retain(|p| *p != tmp);
        }
    }
}
