//! The run directory (`--out DIR`): one process writes it at a time, and every result written
//! into it survives a kill at any moment.
//!
//! - **Lock**: [`RunDir::open`] takes an exclusive `flock` on `DIR/.swarmfield.lock` and writes
//!   its pid there; a second process opening the same directory is refused in one line naming
//!   that pid. The kernel drops the lock when the holder exits, a `kill -9` included, so a
//!   crashed run never leaves a stale lock. Within one process the lock is re-entrant: a front
//!   end may hold it for a whole command while the library call it makes opens it again.
//! - **Documents** are written by [`write_atomic`] (temporary file, fsync, rename, fsync of the
//!   directory): a reader sees the old file or the whole new one, never a torn one.
//! - **Logs** (`candidates.csv`, `episodes.bin`, `robustness.csv`) are appended through
//!   [`Appender`]: bytes are buffered and made durable by [`Appender::commit`] at the
//!   boundaries of what a resume can replay (whole candidates, whole cells), so a kill loses
//!   at most the unit in flight and a resume cuts the file back to the last whole unit.
//! - **Fault injection** for the tests: with `SWARMFIELD_KILL_AT_WRITE=k` in the environment
//!   the process kills itself (SIGKILL) at its k-th durable write, after having done half of
//!   it: a document's temporary file is written but not renamed, a log's pending bytes are
//!   written up to half their length. Running a command for every k visits every point where a
//!   real kill could leave the directory.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, Weak};

/// The lock file inside every run directory.
/// How a run opens its directory.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Mode {
    /// Continue the run there (the same settings, checked).
    pub resume: bool,
    /// Replace a run there.
    pub force: bool,
    /// With `resume`: continue a run whose results another backend family produced (its
    /// document then names every backend, in order).
    pub force_backend: bool,
}

/// What decides whether two backends give the same rows: the CPU's thread count does not, the
/// GPU adapter may (f32 arithmetic on other hardware).
pub fn backend_family(name: &str) -> &str {
    if name.starts_with("cpu") {
        "cpu"
    } else {
        name
    }
}

/// The `backend` of a resumed run: the earlier one with its last part replaced by `now` when
/// they are the same family; another family only with `force_backend` (then appended, so the
/// document names every backend in the order they wrote results). The one check of every
/// resumable run (random search, halving, CMA-ES, the robustness study).
pub fn resumed_backend(
    dir: &Path,
    before: &str,
    now: &str,
    has_rows: bool,
    force_backend: bool,
) -> Result<String> {
    if !has_rows || before.is_empty() {
        return Ok(now.to_string());
    }
    let mut parts: Vec<&str> = before.split(" + ").collect();
    let last = parts.last().copied().unwrap_or("");
    if backend_family(last) == backend_family(now) {
        *parts.last_mut().expect("one part") = now;
    } else if force_backend {
        parts.push(now);
    } else {
        return Err(Error::Usage(format!(
            "--resume {}: its rows were written by {last}, this run uses {now}; the backends' rows differ in the last bits, so resume with the same --backend, or give --force-backend to mix them (the run's document then names both)",
            dir.display()
        )));
    }
    Ok(parts.join(" + "))
}

pub const LOCK_FILE: &str = ".swarmfield.lock";

/// The environment variable of the fault-injection hook (see the module doc).
pub const KILL_AT_WRITE_ENV: &str = "SWARMFIELD_KILL_AT_WRITE";

/// An open run directory, locked for this process while any `RunDir` of it lives.
#[derive(Clone)]
pub struct RunDir {
    path: PathBuf,
    _lock: Arc<Lock>,
}

struct Lock {
    key: PathBuf,
    _file: File,
}

impl Drop for Lock {
    fn drop(&mut self) {
        // The fd's close releases the flock; forget the entry so a later open locks afresh.
        if let Ok(mut held) = HELD.lock() {
            held.retain(|(k, w)| k != &self.key && w.strong_count() > 0);
        }
    }
}

/// The run directories this process holds, by canonical path.
static HELD: Mutex<Vec<(PathBuf, Weak<Lock>)>> = Mutex::new(Vec::new());

impl RunDir {
    /// Creates `dir` (and its parents) if needed and locks it for this process.
    pub fn open(dir: &Path) -> Result<RunDir> {
        crate::output::ensure_dir(dir)?;
        let key = dir
            .canonicalize()
            .map_err(|e| Error::io(dir, format!("cannot open output directory: {e}")))?;
        let mut held = HELD
            .lock()
            .map_err(|_| Error::io(dir, "the run-directory table was poisoned by a panic"))?;
        if let Some(lock) = held
            .iter()
            .find(|(k, _)| k == &key)
            .and_then(|(_, w)| w.upgrade())
        {
            return Ok(RunDir {
                path: dir.to_path_buf(),
                _lock: lock,
            });
        }
        let file = take_lock(dir)?;
        let lock = Arc::new(Lock {
            key: key.clone(),
            _file: file,
        });
        held.retain(|(_, w)| w.strong_count() > 0);
        held.push((key, Arc::downgrade(&lock)));
        Ok(RunDir {
            path: dir.to_path_buf(),
            _lock: lock,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `DIR/name`.
    pub fn join(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Writes the document `DIR/name` atomically ([`write_atomic`]); returns its path.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<PathBuf> {
        let p = self.join(name);
        write_bytes(&p, bytes)?;
        Ok(p)
    }
}

#[cfg(unix)]
fn take_lock(dir: &Path) -> Result<File> {
    use std::io::{Read, Seek};
    use std::os::unix::io::AsRawFd;
    let path = dir.join(LOCK_FILE);
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::io(&path, format!("cannot open the lock file: {e}")))?;
    // SAFETY: flock on a file descriptor this function owns.
    let rc = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc != 0 {
        let err = std::io::Error::last_os_error();
        if err.raw_os_error() == Some(libc::EWOULDBLOCK) {
            let mut text = String::new();
            let _ = f.read_to_string(&mut text);
            let holder = match text.trim().parse::<u32>() {
                Ok(pid) => format!("pid {pid}"),
                Err(_) => "pid unknown".into(),
            };
            return Err(Error::io(
                dir,
                format!("another swarmfield process ({holder}) is writing this directory; wait for it to finish or choose another --out"),
            ));
        }
        return Err(Error::io(&path, format!("cannot lock: {err}")));
    }
    let pid = std::process::id();
    let res = (|| {
        f.set_len(0)?;
        f.seek(std::io::SeekFrom::Start(0))?;
        writeln!(f, "{pid}")?;
        f.flush()
    })();
    res.map_err(|e| Error::io(&path, format!("cannot write the lock file: {e}")))?;
    Ok(f)
}

#[cfg(not(unix))]
fn take_lock(dir: &Path) -> Result<File> {
    let path = dir.join(LOCK_FILE);
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(&path)
        .map_err(|e| Error::io(&path, format!("cannot open the lock file: {e}")))
}

/// Writes `path` through a temporary file in the same directory, fsynced and renamed over
/// `path`, then fsyncs the directory: a reader sees the old file or the whole new one, a full
/// disk leaves no truncated file (the temporary is removed), and a finished rename survives a
/// power cut.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = temporary_name(path);
    let res = (|| {
        let f = File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(f);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        if fault_point() {
            kill_self();
        }
        std::fs::rename(&tmp, path)?;
        sync_parent(path);
        Ok(())
    })();
    res.map_err(|e: std::io::Error| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, format!("cannot write: {e}"))
    })
}

/// [`write_atomic`] of a byte string.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// `DIR/.NAME.tmp`: hidden, and on the same file system as the target so the rename is atomic.
fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Makes a rename in `path`'s directory durable (best effort: not every file system can sync
/// a directory, and the rename itself is already atomic).
fn sync_parent(path: &Path) {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// An append-only log file whose bytes become durable at [`Appender::commit`].
pub struct Appender {
    file: File,
    path: PathBuf,
    pending: Vec<u8>,
}

impl Appender {
    /// A new, empty file (an old one is replaced).
    pub fn create(path: &Path) -> Result<Self> {
        let file =
            File::create(path).map_err(|e| Error::io(path, format!("cannot create: {e}")))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
            pending: Vec::new(),
        })
    }

    /// Opens `path` (created when missing), cuts it to its first `len` bytes (what a resume
    /// could replay) and appends after them.
    pub fn resume(path: &Path, len: u64) -> Result<Self> {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| Error::io(path, format!("cannot open: {e}")))?;
        let mut w = Self {
            file: f,
            path: path.to_path_buf(),
            pending: Vec::new(),
        };
        w.truncate(len)?;
        Ok(w)
    }

    /// Cuts the file to `len` bytes (durably) and appends after them; pending bytes are dropped.
    pub fn truncate(&mut self, len: u64) -> Result<()> {
        use std::io::Seek;
        self.pending.clear();
        let p = &self.path;
        self.file.set_len(len).map_err(|e| Error::io(p, e))?;
        self.file.sync_all().map_err(|e| Error::io(p, e))?;
        self.file
            .seek(std::io::SeekFrom::Start(len))
            .map_err(|e| Error::io(p, e))?;
        Ok(())
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Queues bytes for the next [`Appender::commit`].
    pub fn push(&mut self, bytes: &[u8]) {
        self.pending.extend_from_slice(bytes);
    }

    /// Queues a line of text and its newline.
    pub fn line(&mut self, s: &str) {
        self.pending.extend_from_slice(s.as_bytes());
        self.pending.push(b'\n');
    }

    /// Writes the queued bytes and fsyncs them: after this returns they survive a kill.
    pub fn commit(&mut self) -> Result<()> {
        if self.pending.is_empty() {
            return Ok(());
        }
        let p = &self.path;
        if fault_point() {
            let half = self.pending.len() / 2;
            let _ = self.file.write_all(&self.pending[..half]);
            kill_self();
        }
        self.file
            .write_all(&self.pending)
            .map_err(|e| Error::io(p, format!("cannot write: {e}")))?;
        self.file
            .sync_data()
            .map_err(|e| Error::io(p, format!("cannot write: {e}")))?;
        self.pending.clear();
        Ok(())
    }
}

/// The k of [`KILL_AT_WRITE_ENV`], read once.
fn kill_at() -> Option<u64> {
    static AT: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    *AT.get_or_init(|| {
        std::env::var(KILL_AT_WRITE_ENV)
            .ok()
            .and_then(|v| v.trim().parse().ok())
    })
}

/// Counts one durable write; true when it is the one the hook tears.
fn fault_point() -> bool {
    static COUNT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    match kill_at() {
        None => false,
        Some(k) => COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1 == k,
    }
}

fn kill_self() -> ! {
    #[cfg(unix)]
    // SAFETY: sending SIGKILL to this process; nothing after it runs.
    unsafe {
        libc::kill(libc::getpid(), libc::SIGKILL);
    }
    std::process::abort()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_atomic_write_keeps_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("metrics.json");
        std::fs::write(&p, "old").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_atomic(&p, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn the_lock_is_reentrant_in_a_process_and_released_with_the_last_handle() {
        let t = tempfile::tempdir().unwrap();
        let a = RunDir::open(t.path()).unwrap();
        let b = RunDir::open(t.path()).unwrap();
        let pid: u32 = std::fs::read_to_string(t.path().join(LOCK_FILE))
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert_eq!(pid, std::process::id());
        // Another open file description conflicts, as a second process's would.
        assert!(take_lock(t.path()).is_err());
        drop(a);
        assert!(take_lock(t.path()).is_err(), "b still holds it");
        drop(b);
        let e = take_lock(t.path());
        assert!(e.is_ok(), "released with the last handle");
    }

    #[test]
    fn a_resumed_log_is_cut_to_its_replayable_length_and_commits_whole() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("log");
        std::fs::write(&p, b"row1\nrow2\nro").unwrap();
        let mut a = Appender::resume(&p, 10).unwrap();
        a.line("row3");
        assert_eq!(
            std::fs::read(&p).unwrap(),
            b"row1\nrow2\n",
            "nothing before commit"
        );
        a.commit().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"row1\nrow2\nrow3\n");
    }
}
