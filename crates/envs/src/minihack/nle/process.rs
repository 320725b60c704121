//! The bridge process: finding Python, starting `mead_bridge.py`, and reading its frames with
//! a deadline, so that a dead or hung process is an error within bounded time, never a hang.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use super::BridgeError;

/// The bridge's protocol version (the `HELLO` exchange).
pub const PROTOCOL: u32 = 1;
/// Every reply starts with this word.
pub const MAGIC: u32 = 0x4D48_424B;

/// The Python side, shipped inside the crate.
const BRIDGE_PY: &str = include_str!("../../../python/mead_bridge.py");
/// The two custom tasks' registration, shipped inside the crate.
const MEAD_ENVS_PY: &str = include_str!("../../../python/mead_envs.py");

/// The environment variable naming the Python to use.
pub const PYTHON_ENV: &str = "MEAD_PYTHON";
/// The project's own environment (`cargo xtask setup-minihack` creates it).
pub const VENV_DIR: &str = ".venv-minihack";

/// One reply frame.
#[derive(Debug)]
pub(crate) enum Frame {
    /// A JSON text.
    Info(String),
    /// An observation: the header and the raw arrays and messages.
    Obs(Vec<u8>),
    /// A Python traceback.
    Error(String),
}

/// The Python to run: `explicit`, else `$MEAD_PYTHON`, else `.venv-minihack/bin/python` in the
/// current folder or one above it, else `python3`. Also lists what was tried.
pub fn find_python(explicit: Option<&Path>) -> (PathBuf, Vec<String>) {
    let mut tried = Vec::new();
    if let Some(p) = explicit {
        return (
            p.to_path_buf(),
            vec![format!("{} (configured)", p.display())],
        );
    }
    if let Some(p) = std::env::var_os(PYTHON_ENV) {
        let p = PathBuf::from(p);
        tried.push(format!("{} (${PYTHON_ENV})", p.display()));
        return (p, tried);
    }
    if let Ok(mut dir) = std::env::current_dir() {
        loop {
            let candidate = dir.join(VENV_DIR).join("bin").join("python");
            tried.push(candidate.display().to_string());
            if candidate.exists() {
                return (candidate, tried);
            }
            if !dir.pop() {
                break;
            }
        }
    }
    tried.push("python3 (PATH)".into());
    (PathBuf::from("python3"), tried)
}

/// Writes the Python files into a folder of their own (named by their content, so versions
/// never mix) and returns it.
fn install_scripts() -> Result<PathBuf, BridgeError> {
    let hash = mead_abstraction::rng::fnv1a64(format!("{BRIDGE_PY}{MEAD_ENVS_PY}").as_bytes());
    let dir = std::env::temp_dir().join(format!("mead-bridge-{hash:016x}"));
    let io = |e: std::io::Error| BridgeError::Install {
        dir: dir.clone(),
        source: e,
    };
    std::fs::create_dir_all(&dir).map_err(io)?;
    for (name, text) in [
        ("mead_bridge.py", BRIDGE_PY),
        ("mead_envs.py", MEAD_ENVS_PY),
    ] {
        let path = dir.join(name);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            // Write then rename, so a concurrent reader never sees half a file.
            let tmp = dir.join(format!("{name}.{}.tmp", std::process::id()));
            std::fs::write(&tmp, text).map_err(io)?;
            std::fs::rename(&tmp, &path).map_err(io)?;
        }
    }
    Ok(dir)
}

/// A running bridge process.
pub(crate) struct Process {
    child: Child,
    stdin: ChildStdin,
    frames: Receiver<Result<Frame, String>>,
    stderr: Arc<Mutex<VecDeque<String>>>,
    python: PathBuf,
}

impl Process {
    /// Starts the bridge with `python` (or the `script` given instead of the built-in one).
    pub(crate) fn start(python: &Path, script: Option<&Path>) -> Result<Self, BridgeError> {
        let (script, folder) = match script {
            Some(s) => (
                s.to_path_buf(),
                s.parent().map(Path::to_path_buf).unwrap_or_default(),
            ),
            None => {
                let dir = install_scripts()?;
                (dir.join("mead_bridge.py"), dir)
            }
        };
        let mut child = Command::new(python)
            .arg("-u")
            .arg(&script)
            .env("PYTHONPATH", &folder)
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| BridgeError::Spawn {
                python: python.to_path_buf(),
                source,
            })?;
        let stdin = child.stdin.take().expect("piped stdin");
        let stdout = child.stdout.take().expect("piped stdout");
        let stderr_pipe = child.stderr.take().expect("piped stderr");
        let stderr = Arc::new(Mutex::new(VecDeque::new()));
        let tail = Arc::clone(&stderr);
        thread::spawn(move || {
            for line in BufReader::new(stderr_pipe).lines().map_while(Result::ok) {
                let mut t = tail.lock().expect("stderr lock");
                t.push_back(line);
                if t.len() > 20 {
                    t.pop_front();
                }
            }
        });
        let (tx, frames) = mpsc::channel();
        thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            loop {
                let frame = read_frame(&mut reader);
                let end = frame.is_err();
                if tx.send(frame).is_err() || end {
                    return;
                }
            }
        });
        Ok(Self {
            child,
            stdin,
            frames,
            stderr,
            python: python.to_path_buf(),
        })
    }

    /// The process id (tests kill it to check the recovery).
    pub(crate) fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Sends one request line.
    pub(crate) fn send(&mut self, line: &str) -> Result<(), BridgeError> {
        writeln!(self.stdin, "{line}")
            .and_then(|()| self.stdin.flush())
            .map_err(|_| self.died("writing a request"))
    }

    /// Waits at most `timeout` for the next frame.
    pub(crate) fn recv(&mut self, what: &str, timeout: Duration) -> Result<Frame, BridgeError> {
        match self.frames.recv_timeout(timeout) {
            Ok(Ok(Frame::Error(traceback))) => Err(BridgeError::Remote {
                what: what.to_owned(),
                traceback,
            }),
            Ok(Ok(frame)) => Ok(frame),
            Ok(Err(_)) | Err(RecvTimeoutError::Disconnected) => Err(self.died(what)),
            Err(RecvTimeoutError::Timeout) => {
                self.kill();
                Err(BridgeError::Timeout {
                    what: what.to_owned(),
                    seconds: timeout.as_secs_f64(),
                })
            }
        }
    }

    /// The error for a process that stopped answering: its exit status and last stderr lines.
    fn died(&mut self, what: &str) -> BridgeError {
        // Give the process a moment to exit so its status and last words are known.
        let mut status = None;
        for _ in 0..50 {
            if let Ok(Some(s)) = self.child.try_wait() {
                status = Some(s);
                break;
            }
            thread::sleep(Duration::from_millis(10));
        }
        if status.is_none() {
            self.kill();
        }
        let stderr = self
            .stderr
            .lock()
            .map(|t| t.iter().cloned().collect::<Vec<_>>().join("\n"))
            .unwrap_or_default();
        BridgeError::Died {
            what: what.to_owned(),
            python: self.python.clone(),
            status: status.map_or_else(|| "killed".to_owned(), |s| s.to_string()),
            stderr,
        }
    }

    /// Kills the process (idempotent).
    pub(crate) fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        let _ = writeln!(self.stdin, "CLOSE");
        let _ = self.stdin.flush();
        for _ in 0..20 {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            thread::sleep(Duration::from_millis(5));
        }
        self.kill();
    }
}

/// The size of an OBS frame's fixed part after the 5-byte prefix: 8-byte header + arrays.
pub(crate) const OBS_HEADER: usize = 8;
/// The arrays of an OBS frame (`docs/real-minihack.md`, "Frames"): 8302 bytes.
pub(crate) const OBS_ARRAYS: usize = 21 * 79 * 2 + 27 * 4 + 256 + 55 * 2 + 55 + 55 + 55 * 80;

fn read_exact(r: &mut impl Read, n: usize) -> Result<Vec<u8>, String> {
    let mut buf = vec![0; n];
    r.read_exact(&mut buf).map_err(|e| e.to_string())?;
    Ok(buf)
}

fn read_frame(r: &mut impl Read) -> Result<Frame, String> {
    let prefix = read_exact(r, 5)?;
    let magic = u32::from_le_bytes(prefix[..4].try_into().expect("4 bytes"));
    if magic != MAGIC {
        return Err(format!("bad magic {magic:#010x}"));
    }
    match prefix[4] {
        kind @ (1 | 3) => {
            let len = u32::from_le_bytes(read_exact(r, 4)?.try_into().expect("4 bytes")) as usize;
            let text = String::from_utf8_lossy(&read_exact(r, len)?).into_owned();
            Ok(if kind == 1 {
                Frame::Info(text)
            } else {
                Frame::Error(text)
            })
        }
        2 => {
            let mut body = read_exact(r, OBS_HEADER + OBS_ARRAYS)?;
            let n_msgs = u16::from_le_bytes([body[2], body[3]]);
            for _ in 0..n_msgs {
                let len = read_exact(r, 2)?;
                let n = u16::from_le_bytes([len[0], len[1]]) as usize;
                body.extend_from_slice(&len);
                body.extend(read_exact(r, n)?);
            }
            Ok(Frame::Obs(body))
        }
        other => Err(format!("unknown frame kind {other}")),
    }
}
