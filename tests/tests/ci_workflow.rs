//! The GitHub Actions workflow (`.github/workflows/ci.yml`): it parses, its checks job runs
//! `.ci/run`, and its ablation job's matrix lists exactly the cells of every matrix file in
//! `configs/matrix/`, each run at smoke size with `--cell`, then every matrix's report.

use std::path::Path;

use mead_experiments::Matrix;
use yaml_rust2::{Yaml, YamlLoader};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn steps_run(job: &Yaml) -> String {
    job["steps"]
        .as_vec()
        .expect("a job has steps")
        .iter()
        .filter_map(|s| s["run"].as_str())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_workflow_runs_the_checks_and_every_ablation_cell() {
    let path = root().join(".github/workflows/ci.yml");
    let text = std::fs::read_to_string(&path).unwrap();
    let docs = YamlLoader::load_from_str(&text).expect("the workflow is YAML");
    let jobs = &docs[0]["jobs"];
    assert!(
        steps_run(&jobs["checks"]).lines().any(|r| r == ".ci/run"),
        "the checks job runs .ci/run"
    );
    let ablations = &jobs["ablations"];
    let listed: Vec<(String, String)> = ablations["strategy"]["matrix"]["include"]
        .as_vec()
        .expect("the ablations job has a matrix of (matrix, cell) entries")
        .iter()
        .map(|e| {
            let field = |k: &str| e[k].as_str().expect("matrix and cell are names").to_owned();
            (field("matrix"), field("cell"))
        })
        .collect();
    let mut files: Vec<_> = std::fs::read_dir(root().join("configs/matrix"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let mut cells = Vec::new();
    for file in &files {
        let stem = file.file_stem().unwrap().to_string_lossy().into_owned();
        let matrix = Matrix::load(file).unwrap();
        assert_eq!(
            matrix.name,
            stem,
            "{}: the name is the file's",
            file.display()
        );
        cells.extend(matrix.cells().into_iter().map(|c| (stem.clone(), c.name)));
    }
    assert_eq!(
        listed, cells,
        "the workflow's cells are the matrix files', in order"
    );
    let run = steps_run(ablations);
    assert!(
        run.contains(
            "cargo xtask matrix \"configs/matrix/${{ matrix.matrix }}.toml\" --smoke --cell \"${{ matrix.cell }}\""
        ),
        "{run}"
    );
    let report = steps_run(&jobs["report"]);
    assert!(
        report.contains("for matrix in configs/matrix/*.toml")
            && report.contains("--smoke --out runs --report"),
        "{report}"
    );
}
