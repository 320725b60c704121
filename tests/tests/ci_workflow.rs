//! The GitHub Actions workflow (`.github/workflows/ci.yml`): it parses, its checks job runs
//! `.ci/run`, and its ablation job's matrix lists exactly the cells of
//! `configs/matrix/paper-ablations.toml`, each run at smoke size with `--cell`.

use std::path::Path;

use mead_experiments::Matrix;
use yaml_rust2::{Yaml, YamlLoader};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn steps_run(job: &Yaml) -> Vec<String> {
    job["steps"]
        .as_vec()
        .expect("a job has steps")
        .iter()
        .filter_map(|s| s["run"].as_str().map(str::to_owned))
        .collect()
}

#[test]
fn the_workflow_runs_the_checks_and_every_ablation_cell() {
    let path = root().join(".github/workflows/ci.yml");
    let text = std::fs::read_to_string(&path).unwrap();
    let docs = YamlLoader::load_from_str(&text).expect("the workflow is YAML");
    let jobs = &docs[0]["jobs"];
    assert!(
        steps_run(&jobs["checks"]).iter().any(|r| r == ".ci/run"),
        "the checks job runs .ci/run"
    );
    let ablations = &jobs["ablations"];
    let listed: Vec<&str> = ablations["strategy"]["matrix"]["cell"]
        .as_vec()
        .expect("the ablations job has a matrix of cells")
        .iter()
        .map(|c| c.as_str().expect("a cell is a name"))
        .collect();
    let matrix = Matrix::load(&root().join("configs/matrix/paper-ablations.toml")).unwrap();
    let cells: Vec<String> = matrix.cells().into_iter().map(|c| c.name).collect();
    assert_eq!(
        listed, cells,
        "the workflow's cells are the matrix file's, in order"
    );
    let run = steps_run(ablations).join("\n");
    assert!(
        run.contains("cargo xtask matrix configs/matrix/paper-ablations.toml --smoke --cell \"${{ matrix.cell }}\""),
        "{run}"
    );
    let report = steps_run(&jobs["report"]).join("\n");
    assert!(report.contains("--smoke --out runs --report"), "{report}");
}
