//! `minihack::nle`: the real MiniHack (NetHack 3.6.6 through NLE), driven through a Python
//! process per game, with the same [`NleObs`] as the lite port.
//!
//! [`NleEnv`] starts `python -u mead_bridge.py` (the script is shipped inside this crate and
//! written to a temporary folder on first use), checks the protocol version, and exchanges
//! one line per request and one binary frame per reply (protocol version 1;
//! `docs/real-minihack.md`, "The bridge"). NetHack is seeded explicitly before every reset
//! (`reset(seed=...)` does not seed it), and terminal steps carry the snapshot the bridge
//! takes at "You die..." or before quitting (NLE's own terminal observation is garbage).
//!
//! Python is found without configuration: [`NleConfig::python`], else `$MEAD_PYTHON`, else the
//! project's `.venv-minihack` (`cargo xtask setup-minihack` makes it) in the current folder or
//! one above it, else `python3`. A missing Python, a missing `nle`, a crash, a hang or another
//! protocol version is a typed [`BridgeError`] naming the cause, within the configured
//! timeouts. A process that dies mid-episode makes `step` (or `reset`) return
//! [`EnvError::Interrupted`]: the episode is lost, and the next `reset` starts a new process.
//! An observation outside the protocol (an `end_status` none of NLE's codes) is a
//! [`BridgeError::UnknownEndStatus`] naming the value, and `step` (or `reset`) returns it as
//! [`EnvError::Backend`].

mod process;

use std::path::PathBuf;
use std::time::Duration;

use mead_abstraction::{Env, EnvError, Step};
use thiserror::Error;

use self::process::{Frame, OBS_ARRAYS, OBS_HEADER, PROTOCOL, Process};
pub use self::process::{PYTHON_ENV, VENV_DIR, find_python};
use super::obs::{EndStatus, NleInfo, NleObs, nul_str};
use super::task::Task;

/// Why the bridge failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BridgeError {
    /// The Python executable could not be started.
    #[error(
        "cannot start Python {python}: {source} (set {PYTHON_ENV}, or run `cargo xtask setup-minihack`)"
    )]
    Spawn {
        /// The executable.
        python: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The bridge scripts could not be written.
    #[error("cannot write the bridge scripts into {dir}: {source}")]
    Install {
        /// The folder.
        dir: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The process stopped answering: it exited or closed its output.
    #[error(
        "the bridge process ({python}) died while {what} (exit status: {status}); its last output:\n{stderr}"
    )]
    Died {
        /// What the bridge was asked.
        what: String,
        /// The Python executable.
        python: PathBuf,
        /// The exit status.
        status: String,
        /// The last lines of its stderr.
        stderr: String,
    },
    /// No reply within the timeout; the process was killed.
    #[error("the bridge did not answer {what} within {seconds:.1} s; the process was killed")]
    Timeout {
        /// What the bridge was asked.
        what: String,
        /// The timeout.
        seconds: f64,
    },
    /// The bridge speaks another protocol version.
    #[error("the bridge speaks protocol {found:?}, this crate needs {expected}")]
    Protocol {
        /// The version this crate speaks.
        expected: u32,
        /// What the bridge said.
        found: String,
    },
    /// `nle` or `minihack` is not importable by that Python.
    #[error(
        "{python} cannot run the real MiniHack: {missing} is not installed (run `cargo xtask setup-minihack`, or `pip install nle==1.3.0 minihack==1.0.2 gymnasium==1.2.0`)"
    )]
    Missing {
        /// The Python executable.
        python: PathBuf,
        /// The missing package.
        missing: String,
    },
    /// Python raised an exception.
    #[error("the bridge failed while {what}:\n{traceback}")]
    Remote {
        /// What the bridge was asked.
        what: String,
        /// The Python traceback.
        traceback: String,
    },
    /// An observation whose `end_status` is none of NLE's codes (-1, 0, 1, 2): a protocol
    /// fault, never read as "running".
    #[error(
        "protocol fault: the bridge sent end_status {code}, which is none of NLE's codes (-1 aborted, 0 running, 1 death, 2 task successful)"
    )]
    UnknownEndStatus {
        /// The code that came back.
        code: i8,
    },
    /// A reply that does not fit the protocol.
    #[error("unexpected reply to {what}: {detail}")]
    Unexpected {
        /// What the bridge was asked.
        what: String,
        /// What came back.
        detail: String,
    },
}

/// Settings of the bridge.
#[derive(Clone, Debug)]
pub struct NleConfig {
    /// The Python to run; `None` finds one (see the module docs).
    pub python: Option<PathBuf>,
    /// A bridge script other than the built-in one (for tests and debugging).
    pub script: Option<PathBuf>,
    /// How long starting the process and making the game may take.
    pub start_timeout: Duration,
    /// How long one reset or step may take.
    pub step_timeout: Duration,
}

impl Default for NleConfig {
    fn default() -> Self {
        Self {
            python: None,
            script: None,
            start_timeout: Duration::from_secs(60),
            step_timeout: Duration::from_secs(20),
        }
    }
}

/// The real MiniHack task; see the [module docs](self).
pub struct NleEnv {
    task: Task,
    config: NleConfig,
    process: Option<Process>,
    obs: Box<NleObs>,
    num_actions: usize,
    running: bool,
    reset_once: bool,
    steps: u32,
    restarts: u32,
}

impl std::fmt::Debug for NleEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NleEnv")
            .field("task", &self.task)
            .field("running", &self.running)
            .field("steps", &self.steps)
            .field("restarts", &self.restarts)
            .finish_non_exhaustive()
    }
}

impl NleEnv {
    /// Starts the real game of `task`: fails (with the reason) if the bridge cannot run it.
    pub fn new(task: Task, config: NleConfig) -> Result<Self, BridgeError> {
        let mut env = Self {
            task,
            config,
            process: None,
            obs: Box::default(),
            num_actions: task.actions().len(),
            running: false,
            reset_once: false,
            steps: 0,
            restarts: 0,
        };
        env.start()?;
        Ok(env)
    }

    /// The task.
    pub fn task(&self) -> Task {
        self.task
    }

    /// The bridge process id, while one runs.
    pub fn pid(&self) -> Option<u32> {
        self.process.as_ref().map(Process::pid)
    }

    /// How often a dead process was replaced.
    pub fn restarts(&self) -> u32 {
        self.restarts
    }

    fn start(&mut self) -> Result<(), BridgeError> {
        let (python, _tried) = find_python(self.config.python.as_deref());
        let mut p = Process::start(&python, self.config.script.as_deref())?;
        let timeout = self.config.start_timeout;
        p.send(&format!("HELLO {PROTOCOL}"))?;
        let hello = match p.recv("saying hello", timeout)? {
            Frame::Info(json) => json,
            other => {
                return Err(BridgeError::Unexpected {
                    what: "HELLO".into(),
                    detail: format!("{other:?}"),
                });
            }
        };
        let hello: serde_json::Value =
            serde_json::from_str(&hello).map_err(|e| BridgeError::Unexpected {
                what: "HELLO".into(),
                detail: format!("{e}: {hello}"),
            })?;
        if hello["protocol"].as_u64() != Some(u64::from(PROTOCOL)) {
            p.kill();
            return Err(BridgeError::Protocol {
                expected: PROTOCOL,
                found: hello["protocol"].to_string(),
            });
        }
        for package in ["nle", "minihack"] {
            if !hello[package].is_string() {
                p.kill();
                return Err(BridgeError::Missing {
                    python,
                    missing: package.into(),
                });
            }
        }
        p.send(&format!("MAKE {}", self.task.gym_id()))?;
        match p.recv("making the game", timeout)? {
            Frame::Info(json) => {
                let info: serde_json::Value =
                    serde_json::from_str(&json).map_err(|e| BridgeError::Unexpected {
                        what: "MAKE".into(),
                        detail: format!("{e}: {json}"),
                    })?;
                let n = info["actions"].as_array().map_or(0, Vec::len);
                if n != self.num_actions {
                    return Err(BridgeError::Unexpected {
                        what: "MAKE".into(),
                        detail: format!(
                            "{n} actions where {:?} has {}",
                            self.task, self.num_actions
                        ),
                    });
                }
            }
            other => {
                return Err(BridgeError::Unexpected {
                    what: "MAKE".into(),
                    detail: format!("{other:?}"),
                });
            }
        }
        self.process = Some(p);
        Ok(())
    }

    /// Sends a request expecting an observation and decodes it into `self.obs`.
    fn exchange(&mut self, line: &str, what: &str) -> Result<(f32, bool, bool), BridgeError> {
        let timeout = self.config.step_timeout;
        let p = self.process.as_mut().expect("a running process");
        p.send(line)?;
        match p.recv(what, timeout)? {
            Frame::Obs(body) => decode(&body, &mut self.obs),
            other => Err(BridgeError::Unexpected {
                what: what.to_owned(),
                detail: format!("{other:?}"),
            }),
        }
    }

    fn lose_process(&mut self) {
        if let Some(mut p) = self.process.take() {
            p.kill();
        }
        self.running = false;
    }
}

/// Decodes an OBS frame body into `obs`; returns (reward, terminated, truncated), or
/// [`BridgeError::UnknownEndStatus`] (leaving `obs` as it was) for an `end_status` that is
/// none of NLE's codes.
fn decode(body: &[u8], obs: &mut NleObs) -> Result<(f32, bool, bool), BridgeError> {
    let flags = body[0];
    let code = body[1] as i8;
    let end_status = EndStatus::from_code(code).ok_or(BridgeError::UnknownEndStatus { code })?;
    let n_msgs = u16::from_le_bytes([body[2], body[3]]) as usize;
    let reward = f32::from_le_bytes(body[4..8].try_into().expect("4 bytes"));
    let mut at = OBS_HEADER;
    let mut take = |n: usize| {
        let s = &body[at..at + n];
        at += n;
        s
    };
    for (i, chunk) in take(21 * 79 * 2).chunks_exact(2).enumerate() {
        obs.glyphs[i / 79][i % 79] = i16::from_le_bytes([chunk[0], chunk[1]]);
    }
    for (i, chunk) in take(27 * 4).chunks_exact(4).enumerate() {
        obs.blstats[i] = i32::from_le_bytes(chunk.try_into().expect("4 bytes"));
    }
    obs.message.copy_from_slice(take(256));
    for (i, chunk) in take(55 * 2).chunks_exact(2).enumerate() {
        obs.inv_glyphs[i] = i16::from_le_bytes([chunk[0], chunk[1]]);
    }
    obs.inv_letters.copy_from_slice(take(55));
    obs.inv_oclasses.copy_from_slice(take(55));
    for (i, row) in take(55 * 80).chunks_exact(80).enumerate() {
        obs.inv_strs[i].copy_from_slice(row);
    }
    debug_assert_eq!(at, OBS_HEADER + OBS_ARRAYS);
    obs.messages.clear();
    for _ in 0..n_msgs {
        let n = u16::from_le_bytes([body[at], body[at + 1]]) as usize;
        at += 2;
        obs.messages.push(nul_str(&body[at..at + n]).to_owned());
        at += n;
    }
    obs.end_status = end_status;
    obs.snapshot = flags & 4 != 0;
    Ok((reward, flags & 1 != 0, flags & 2 != 0))
}

/// The environment error for a failed reset or step (`doing` says which): a protocol fault
/// is a [`EnvError::Backend`] error (the bridge and this crate disagree, and another episode
/// would not help); anything else loses the episode ([`EnvError::Interrupted`]).
fn env_error(doing: &str, e: BridgeError) -> EnvError {
    match e {
        BridgeError::UnknownEndStatus { .. } => EnvError::Backend {
            context: doing.to_owned(),
            source: Box::new(e),
        },
        e => EnvError::Interrupted {
            reason: format!("{doing}: {e}"),
        },
    }
}

impl Env for NleEnv {
    type Obs = NleObs;
    type Info = NleInfo;

    fn num_actions(&self) -> usize {
        self.num_actions
    }

    fn reset(&mut self, seed: u64) -> Result<(&NleObs, NleInfo), EnvError> {
        if self.process.is_none() {
            // The first start happened in `new`; a restart that fails (the machine is busy, the
            // new process was killed too) loses this episode like a crash does, and the caller
            // decides how many losses in a row it tolerates.
            self.start().map_err(|e| EnvError::Interrupted {
                reason: format!("restarting the bridge: {e}"),
            })?;
            self.restarts += u32::from(self.reset_once);
        }
        // NetHack's two seeds (core, disp) from the episode seed; they apply to this reset.
        let core = seed & 0x7fff_ffff_ffff_ffff;
        let disp = mead_abstraction::rng::fnv1a64(&seed.to_le_bytes()) & 0x7fff_ffff_ffff_ffff;
        let result = self
            .process
            .as_mut()
            .expect("started")
            .send(&format!("SEED {core} {disp}"))
            .and_then(|()| self.exchange("RESET", "resetting"));
        if let Err(e) = result {
            // The process died or stalled mid-reset: like a lost step, the next reset restarts it.
            self.lose_process();
            return Err(env_error("resetting the real game", e));
        }
        self.running = true;
        self.reset_once = true;
        self.steps = 0;
        Ok((
            &self.obs,
            NleInfo {
                end_status: EndStatus::Running,
            },
        ))
    }

    fn step(&mut self, action: usize) -> Result<Step<'_, NleObs, NleInfo>, EnvError> {
        if action >= self.num_actions {
            return Err(EnvError::ActionOutOfRange {
                action,
                num_actions: self.num_actions,
            });
        }
        if !self.reset_once {
            return Err(EnvError::NotReset);
        }
        if !self.running {
            return Err(EnvError::EpisodeFinished { steps: self.steps });
        }
        match self.exchange(&format!("STEP {action}"), "stepping") {
            Ok((reward, terminated, truncated)) => {
                self.steps += 1;
                if terminated || truncated {
                    self.running = false;
                }
                Ok(Step {
                    obs: &self.obs,
                    // NLE's rewards are multiples of 0.01, sent as f32: undo the rounding.
                    reward: (f64::from(reward) * 1e6).round() / 1e6,
                    terminated,
                    truncated,
                    info: NleInfo {
                        end_status: self.obs.end_status,
                    },
                })
            }
            Err(e) => {
                self.lose_process();
                Err(env_error("stepping the real game", e))
            }
        }
    }

    fn observation(&self) -> &NleObs {
        &self.obs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An OBS frame body (after the 5-byte prefix) with `end_status` and no messages.
    fn body(end_status: i8) -> Vec<u8> {
        let mut body = vec![0; OBS_HEADER + OBS_ARRAYS];
        body[1] = end_status as u8;
        body
    }

    #[test]
    fn an_unknown_end_status_is_a_protocol_fault_naming_it() {
        let mut obs = NleObs::default();
        let err = decode(&body(7), &mut obs).unwrap_err();
        assert!(
            matches!(err, BridgeError::UnknownEndStatus { code: 7 }),
            "{err}"
        );
        assert!(err.to_string().contains("end_status 7"), "{err}");
        // A step that gets it is a backend error naming the value, not a lost episode.
        let err = env_error("stepping the real game", err);
        assert!(matches!(err, EnvError::Backend { .. }), "{err}");
        assert!(err.to_string().contains("end_status 7"), "{err}");
        // NLE's own codes decode.
        for (code, status) in [
            (-1, EndStatus::Aborted),
            (0, EndStatus::Running),
            (1, EndStatus::Death),
            (2, EndStatus::TaskSuccessful),
        ] {
            decode(&body(code), &mut obs).unwrap();
            assert_eq!(obs.end_status, status, "{code}");
        }
    }
}
