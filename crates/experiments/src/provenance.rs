//! Where a run came from: the commit its code was built at, and whether the work tree had
//! uncommitted changes — one line per process that ran the seed, in `provenance.jsonl`.

use std::path::Path;
use std::process::Command;

use serde::{Deserialize, Serialize};

/// The provenance lines of a run folder, one per process that ran (or resumed) the seed.
pub const PROVENANCE_FILE: &str = "provenance.jsonl";

/// The code a run ran.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The commit (full hash), or "unknown" outside a git work tree.
    pub commit: String,
    /// The work tree had uncommitted changes (tracked or untracked, not ignored).
    pub dirty: bool,
}

impl Provenance {
    /// The commit of the git work tree at `root` and whether it is dirty; "unknown" (and
    /// dirty) when git or the repository is missing.
    pub fn of_git(root: &Path) -> Self {
        let git = |args: &[&str]| {
            Command::new("git")
                .arg("-C")
                .arg(root)
                .args(args)
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        };
        match (git(&["rev-parse", "HEAD"]), git(&["status", "--porcelain"])) {
            (Some(commit), Some(status)) => Self {
                commit,
                dirty: !status.is_empty(),
            },
            _ => Self {
                commit: "unknown".into(),
                dirty: true,
            },
        }
    }

    /// The short form docs cite: 7 hex digits, with "+dirty" for uncommitted changes.
    pub fn short(&self) -> String {
        let commit: String = self.commit.chars().take(7).collect();
        if self.dirty {
            format!("{commit}+dirty")
        } else {
            commit
        }
    }
}

/// The provenance lines of the run folder `dir` (none if it has no file).
pub fn read_provenance(dir: &Path) -> Vec<Provenance> {
    std::fs::read_to_string(dir.join(PROVENANCE_FILE))
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_repository_has_a_commit_and_a_folder_without_one_is_unknown() {
        let here = Provenance::of_git(Path::new(env!("CARGO_MANIFEST_DIR")));
        assert!(
            here.commit == "unknown" || here.commit.len() == 40,
            "{here:?}"
        );
        let nowhere = Provenance::of_git(Path::new("/"));
        assert_eq!(nowhere.commit, "unknown");
        assert_eq!(
            Provenance {
                commit: "0123456789abcdef".into(),
                dirty: true
            }
            .short(),
            "0123456+dirty"
        );
    }
}
