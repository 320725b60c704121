//! `cargo xtask matrix` end to end on a smoke-sized matrix: the SLURM script's array task I
//! runs the same cell as `--cell I`; a matrix stopped part-way (one cell finished, one cut
//! mid-round) goes on without redoing the finished cell and resumes the other to the same
//! results; a changed matrix is refused before any work.

use std::path::{Path, PathBuf};
use std::process::Command;

const XTASK: &str = env!("CARGO_BIN_EXE_xtask");

/// A temporary folder with a two-cell matrix on the smoke config (count model; MEAD and
/// random exploration).
fn setup(name: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("mead-matrix-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/smoke.toml");
    let file = dir.join("m.toml");
    std::fs::write(
        &file,
        format!(
            r#"name = "m"
base = "{}"
seeds = [0]
[[axis]]
name = "model"
values = [{{ name = "count", set = ["agent.model=count"] }}]
[[axis]]
name = "explorer"
values = [{{ name = "mcts" }}, {{ name = "random", set = ["agent.kind=random_explore"] }}]
"#,
            base.display()
        ),
    )
    .unwrap();
    (dir, file)
}

fn xtask(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(XTASK)
        .current_dir(dir)
        .env_remove("RUST_BACKTRACE")
        .args(args)
        .output()
        .unwrap()
}

fn ok(out: std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_slurm_array_task_runs_the_cell_of_its_index() {
    let (dir, file) = setup("slurm");
    let file = file.to_str().unwrap();
    let listed = ok(xtask(&dir, &["matrix", file, "--list"]));
    let names: Vec<&str> = listed
        .lines()
        .map(|l| l.split_whitespace().nth(1).unwrap())
        .collect();
    assert_eq!(names, ["count+mcts", "count+random"]);
    ok(xtask(
        &dir,
        &["matrix", file, "--emit", "slurm", "--out", "out"],
    ));
    let script = dir.join("out/m/matrix.slurm");
    let text = read(&script);
    assert!(text.contains("#SBATCH --array=0-1"), "{text}");
    assert!(text.contains("--cell \"$SLURM_ARRAY_TASK_ID\""), "{text}");
    let status = Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .env("SLURM_CPUS_PER_TASK", "1")
        .env_remove("RUST_BACKTRACE")
        .status()
        .unwrap();
    assert!(status.success());
    let cell = dir.join("out/m/count+random/0");
    assert!(cell.join("done").exists());
    assert!(read(&cell.join("config.toml")).contains("kind = \"random_explore\""));
    assert!(!dir.join("out/m/count+mcts").exists(), "only cell 1 ran");
    // The same cell by `--cell 1` elsewhere writes the same results.
    ok(xtask(
        &dir,
        &["matrix", file, "--cell", "1", "--out", "again"],
    ));
    assert_eq!(
        read(&cell.join("metrics.jsonl")),
        read(&dir.join("again/m/count+random/0/metrics.jsonl"))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_stopped_matrix_goes_on_without_redoing_finished_cells() {
    let (dir, file) = setup("resume");
    let file = file.to_str().unwrap();
    // The uninterrupted results of cell 1, to compare the resumed run with.
    ok(xtask(
        &dir,
        &["matrix", file, "--cell", "1", "--out", "whole"],
    ));
    let whole = read(&dir.join("whole/m/count+random/0/metrics.jsonl"));
    // A matrix stopped part-way: cell 0 finished, cell 1 stopped in its second round (its
    // `done` gone and a cut line after its first round, as a kill leaves it).
    ok(xtask(
        &dir,
        &["matrix", file, "--cell", "0", "--out", "out"],
    ));
    ok(xtask(
        &dir,
        &["matrix", file, "--cell", "1", "--out", "out"],
    ));
    let cell0 = dir.join("out/m/count+mcts/0");
    let cell1 = dir.join("out/m/count+random/0");
    std::fs::remove_file(cell1.join("done")).unwrap();
    let first = whole.lines().next().unwrap();
    std::fs::write(
        cell1.join("metrics.jsonl"),
        format!("{first}\n{{\"round\":2,\"fra"),
    )
    .unwrap();
    let timing0 = read(&cell0.join("timing.jsonl"));
    // A changed matrix is refused, naming the cell, before anything is touched.
    let refused = xtask(
        &dir,
        &["matrix", file, "--out", "out", "--set", "agent.k=4"],
    );
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && err.contains("cell 0 (count+mcts)"),
        "{err}"
    );
    assert!(!cell1.join("done").exists());
    let report = ok(xtask(&dir, &["matrix", file, "--out", "out"]));
    assert_eq!(
        read(&cell0.join("timing.jsonl")),
        timing0,
        "cell 0 was not redone"
    );
    assert_eq!(read(&cell0.join("provenance.jsonl")).lines().count(), 1);
    let runs: Vec<String> = read(&cell1.join("provenance.jsonl"))
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    assert!(runs[1].contains("\"rounds_before\":1"), "{runs:?}");
    assert_eq!(read(&cell1.join("metrics.jsonl")), whole);
    assert!(cell1.join("done").exists());
    assert!(report.contains("| 1 | count | random |"), "{report}");
    assert!(dir.join("out/m/report.md").exists());
    assert!(dir.join("out/m/minihack-levitate-potion.svg").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
