//! Every experiment config shipped under `configs/` loads and validates, every matrix under
//! `configs/matrix/` resolves every cell (at full and at smoke size), and every crafting task
//! file under a `worlds/` folder loads, so a typo or an out-of-range value in one is caught by
//! the tests rather than at the start of a long run.

use std::path::{Path, PathBuf};

use mead_experiments::{ExperimentConfig, Matrix};

/// The `.toml` files under `dir`, recursively, in name order.
fn tomls(dir: &Path) -> Vec<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a readable directory entry").path())
        .collect();
    entries.sort();
    entries
        .into_iter()
        .flat_map(|path| {
            if path.is_dir() {
                tomls(&path)
            } else if path.extension().is_some_and(|ext| ext == "toml") {
                vec![path]
            } else {
                Vec::new()
            }
        })
        .collect()
}

/// Whether `path` is a crafting task file (in a `worlds/` folder), not an experiment config.
fn is_world(path: &Path) -> bool {
    path.components().any(|c| c.as_os_str() == "worlds")
}

/// Whether `path` is an ablation matrix (in the `matrix/` folder).
fn is_matrix(path: &Path) -> bool {
    path.components().any(|c| c.as_os_str() == "matrix")
}

#[test]
fn every_shipped_matrix_resolves_every_cell() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let matrices: Vec<PathBuf> = tomls(&root).into_iter().filter(|p| is_matrix(p)).collect();
    assert!(!matrices.is_empty(), "no matrix under configs/matrix/");
    for path in matrices {
        let matrix = Matrix::load(&path).unwrap_or_else(|e| panic!("{e}"));
        for cell in matrix.cells() {
            for extra in [&[][..], &matrix.smoke[..]] {
                if let Err(e) = matrix.cell_config(&cell, extra) {
                    panic!("{}: {e}", path.display());
                }
            }
        }
    }
}

#[test]
fn every_shipped_config_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let configs: Vec<PathBuf> = tomls(&root)
        .into_iter()
        .filter(|path| path.file_name().is_some_and(|name| name != "defaults.toml"))
        .filter(|path| !is_world(path) && !is_matrix(path))
        .collect();
    assert!(configs.len() >= 20, "found only {configs:?}");
    let failures: Vec<String> = configs
        .iter()
        // Load errors name the file they come from.
        .filter_map(|path| {
            ExperimentConfig::load(path, &[])
                .err()
                .map(|e| e.to_string())
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_shipped_world_loads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let worlds: Vec<PathBuf> = tomls(&root).into_iter().filter(|p| is_world(p)).collect();
    assert!(!worlds.is_empty(), "no task file under configs/**/worlds/");
    for path in worlds {
        if let Err(e) = mead_envs::crafting::CraftingWorldTask::load(&path, None) {
            panic!("{e}");
        }
    }
}
