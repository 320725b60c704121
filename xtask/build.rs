//! Records the commit this binary is built from, so that a run's `provenance.jsonl` names the
//! code that ran even when the binary is copied elsewhere or the work tree moves on.

use std::path::Path;
use std::process::Command;

/// The paths whose changes can change the binary; a change to any reruns this script.
const CODE: [&str; 5] = ["crates", "xtask", "Cargo.toml", "Cargo.lock", ".cargo"];

fn git(root: &Path, args: &[&str]) -> Option<String> {
    Command::new("git")
        .arg("-C")
        .arg(root)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
}

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
    let root = Path::new(&manifest)
        .parent()
        .expect("xtask is inside the workspace");
    for path in CODE {
        println!("cargo:rerun-if-changed={}", root.join(path).display());
    }
    // A commit, a checkout or a staged change moves HEAD, a ref or the index.
    for (dir, files) in [
        ("--git-dir", &["HEAD", "index"][..]),
        ("--git-common-dir", &["refs", "packed-refs"][..]),
    ] {
        if let Some(dir) = git(root, &["rev-parse", dir]) {
            let dir = root.join(dir);
            for file in files {
                if dir.join(file).exists() {
                    println!("cargo:rerun-if-changed={}", dir.join(file).display());
                }
            }
        }
    }
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(CODE);
    let (commit, dirty) = match (git(root, &["rev-parse", "HEAD"]), git(root, &status)) {
        (Some(commit), Some(status)) => (commit, !status.is_empty()),
        _ => ("unknown".to_owned(), true),
    };
    println!("cargo:rustc-env=MEAD_BUILD_COMMIT={commit}");
    println!("cargo:rustc-env=MEAD_BUILD_DIRTY={dirty}");
}
