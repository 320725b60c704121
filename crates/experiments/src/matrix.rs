//! Ablation matrices: a base experiment file × named axes, expanded into cells, each cell an
//! experiment of its own in `runs/<matrix>/<cell>/<seed>/`.
//!
//! A matrix file names its base experiment, its seeds and its axes; each axis value is a list
//! of `--set` overrides over the base. The cells are every combination of one value per axis,
//! in the file's order (the last axis varies fastest), named by their values joined with `+`
//! (`freeze-wand+count`) and numbered from 0, the index `--cell` and a SLURM array take.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::ExperimentError;
use crate::config::ExperimentConfig;

/// The matrix's report (Markdown), beside its cells.
pub const MATRIX_REPORT_FILE: &str = "report.md";

/// An ablation matrix, as its file describes it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Matrix {
    /// The matrix's name: its cells run in `<out>/<name>/<cell>/<seed>/`.
    pub name: String,
    /// The experiment file every cell starts from (relative to the matrix file).
    pub base: PathBuf,
    /// The seeds of every cell.
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// The overrides `--smoke` adds to every cell: the smoke size CI runs (one seed, a few
    /// thousand frames).
    #[serde(default)]
    pub smoke: Vec<String>,
    /// The axes, in order.
    #[serde(rename = "axis")]
    pub axes: Vec<Axis>,
    /// The resources of one cell on a SLURM cluster.
    #[serde(default)]
    pub slurm: SlurmSection,
}

fn default_seeds() -> Vec<u64> {
    vec![0, 1, 2]
}

/// One axis of a matrix: a name and its values.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// The axis (a column of the report), e.g. "model".
    pub name: String,
    /// Its values, in order.
    pub values: Vec<AxisValue>,
}

/// One value of an axis: a name and the overrides it makes.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisValue {
    /// The value's name, part of the cell's name, e.g. "count".
    pub name: String,
    /// `--set key=value` overrides over the base, e.g. `["agent.model=count"]`.
    #[serde(default)]
    pub set: Vec<String>,
}

/// `[slurm]`: what one array task (one cell, all its seeds) asks of the cluster.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SlurmSection {
    /// CPUs per array task; the cell's seeds run this many at a time.
    pub cpus_per_task: u32,
    /// Wall-clock limit of one array task (SLURM's `--time`).
    pub time: String,
    /// Memory of one array task (SLURM's `--mem`).
    pub mem: String,
    /// The partition (left out: the cluster's default).
    pub partition: Option<String>,
}

impl Default for SlurmSection {
    /// 2 CPUs, 4 hours, 8 GB, the default partition.
    fn default() -> Self {
        Self {
            cpus_per_task: 2,
            time: "04:00:00".into(),
            mem: "8G".into(),
            partition: None,
        }
    }
}

/// One cell of a matrix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cell {
    /// Its index (0-based, the order of [`Matrix::cells`]).
    pub index: usize,
    /// Its name: the values' names joined with `+`.
    pub name: String,
    /// The value's name on each axis, in the axes' order.
    pub values: Vec<String>,
    /// The overrides of its values, in the axes' order.
    pub sets: Vec<String>,
}

fn parse_error(origin: &Path, message: impl Into<String>) -> ExperimentError {
    ExperimentError::Parse {
        origin: origin.display().to_string(),
        message: message.into(),
    }
}

/// A name usable as a folder and on a command line: letters, digits, `-`, `_` and `.`.
fn plain_name(name: &str) -> bool {
    !name.is_empty()
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

impl Matrix {
    /// The matrix file at `path`; the base path is made relative to the current folder, and
    /// names, axes and the base are checked (not yet each cell's config: see
    /// [`cell_config`](Self::cell_config)).
    pub fn load(path: &Path) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        let mut matrix: Matrix =
            toml::from_str(&text).map_err(|e| parse_error(path, e.to_string()))?;
        if !plain_name(&matrix.name) {
            return Err(parse_error(
                path,
                format!(
                    "`name` {:?}: use letters, digits, '-', '_' and '.'",
                    matrix.name
                ),
            ));
        }
        if matrix.axes.is_empty() {
            return Err(parse_error(
                path,
                "no [[axis]]: a matrix needs at least one axis",
            ));
        }
        for axis in &matrix.axes {
            if axis.values.is_empty() {
                return Err(parse_error(
                    path,
                    format!("axis {:?} has no values", axis.name),
                ));
            }
            for (i, value) in axis.values.iter().enumerate() {
                if !plain_name(&value.name) {
                    return Err(parse_error(
                        path,
                        format!(
                            "axis {:?}: value name {:?}: use letters, digits, '-', '_' and '.'",
                            axis.name, value.name
                        ),
                    ));
                }
                if axis.values[..i].iter().any(|v| v.name == value.name) {
                    return Err(parse_error(
                        path,
                        format!(
                            "axis {:?} names the value {:?} twice",
                            axis.name, value.name
                        ),
                    ));
                }
            }
        }
        if let Some(i) = (1..matrix.axes.len()).find(|&i| {
            matrix.axes[..i]
                .iter()
                .any(|a| a.name == matrix.axes[i].name)
        }) {
            return Err(parse_error(
                path,
                format!("two axes are named {:?}", matrix.axes[i].name),
            ));
        }
        if matrix.slurm.cpus_per_task == 0 {
            return Err(parse_error(
                path,
                "`slurm.cpus_per_task` must be at least 1",
            ));
        }
        if matrix.base.is_relative() {
            matrix.base = path.parent().unwrap_or(Path::new("")).join(&matrix.base);
        }
        if !matrix.base.is_file() {
            return Err(parse_error(
                path,
                format!("`base` {}: no such experiment file", matrix.base.display()),
            ));
        }
        Ok(matrix)
    }

    /// Every cell, in order: one value per axis, the last axis varying fastest.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells = vec![Cell {
            index: 0,
            name: String::new(),
            values: Vec::new(),
            sets: Vec::new(),
        }];
        for axis in &self.axes {
            cells = cells
                .into_iter()
                .flat_map(|cell| {
                    axis.values.iter().map(move |value| {
                        let mut next = cell.clone();
                        next.values.push(value.name.clone());
                        next.sets.extend(value.set.iter().cloned());
                        next
                    })
                })
                .collect();
        }
        for (index, cell) in cells.iter_mut().enumerate() {
            cell.index = index;
            cell.name = cell.values.join("+");
        }
        cells
    }

    /// The cell `selector` names: its index, or its name.
    pub fn cell(&self, selector: &str) -> Result<Cell, ExperimentError> {
        let cells = self.cells();
        let found = match selector.parse::<usize>() {
            Ok(i) => cells.get(i).cloned(),
            Err(_) => cells.iter().find(|c| c.name == selector).cloned(),
        };
        found.ok_or_else(|| {
            ExperimentError::Matrix(format!(
                "matrix {}: no cell {selector:?} (cells 0 to {}: {})",
                self.name,
                cells.len() - 1,
                cells
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
    }

    /// The overrides that make `cell`'s experiment from the base file: the matrix's seeds,
    /// the cell's values, `extra` (e.g. the smoke overrides, then the command line's), and
    /// the cell's name.
    pub fn cell_sets(&self, cell: &Cell, extra: &[String]) -> Vec<String> {
        let seeds: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
        let mut sets = vec![format!("seeds=[{}]", seeds.join(","))];
        sets.extend(cell.sets.iter().cloned());
        sets.extend(extra.iter().cloned());
        sets.push(format!("name={}", cell.name));
        sets
    }

    /// The resolved experiment of `cell` (see [`cell_sets`](Self::cell_sets)); a bad value is
    /// refused naming the cell.
    pub fn cell_config(
        &self,
        cell: &Cell,
        extra: &[String],
    ) -> Result<ExperimentConfig, ExperimentError> {
        ExperimentConfig::load(&self.base, &self.cell_sets(cell, extra)).map_err(|e| {
            ExperimentError::Matrix(format!(
                "matrix {} cell {} ({}): {e}",
                self.name, cell.index, cell.name
            ))
        })
    }

    /// The folder of the matrix's cells under `out`: `<out>/<name>`.
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join(&self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("mead-matrix-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/smoke.toml");
        let path = dir.join("m.toml");
        std::fs::write(&path, text.replace("BASE", &base.display().to_string())).unwrap();
        path
    }

    const TWO_AXES: &str = r#"
name = "m"
base = "BASE"
seeds = [4, 5]
[[axis]]
name = "task"
values = [{ name = "potion" }, { name = "wand", set = ["task=minihack/freeze-wand"] }]
[[axis]]
name = "model"
values = [{ name = "attention" }, { name = "count", set = ["agent.model=count"] }, { name = "rnd", set = ["agent.kind=random_explore"] }]
"#;

    #[test]
    fn cells_are_every_combination_the_last_axis_fastest() {
        let m = Matrix::load(&write("cells", TWO_AXES)).unwrap();
        let cells = m.cells();
        let names: Vec<&str> = cells.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "potion+attention",
                "potion+count",
                "potion+rnd",
                "wand+attention",
                "wand+count",
                "wand+rnd"
            ]
        );
        assert_eq!(m.cell("4").unwrap(), cells[4]);
        assert_eq!(m.cell("wand+count").unwrap().index, 4);
        let err = m.cell("6").unwrap_err().to_string();
        assert!(
            err.contains("no cell \"6\"") && err.contains("cells 0 to 5"),
            "{err}"
        );
        let config = m.cell_config(&cells[4], &["agent.k=4".into()]).unwrap();
        assert_eq!(config.name, "wand+count");
        assert_eq!(config.task, "minihack/freeze-wand");
        assert_eq!(config.agents.agent.model, "count");
        assert_eq!(config.agents.agent.k, 4);
        assert_eq!(config.seeds, [4, 5]);
    }

    #[test]
    fn a_bad_matrix_is_refused_with_what_is_wrong() {
        let cases = [
            (TWO_AXES.replace("name = \"m\"", "name = \"a/b\""), "`name`"),
            (
                TWO_AXES.replace("name = \"rnd\"", "name = \"count\""),
                "twice",
            ),
            (
                TWO_AXES.replace("name = \"model\"", "name = \"task\""),
                "two axes",
            ),
            (
                TWO_AXES.replace("BASE", "/nonexistent.toml"),
                "no such experiment file",
            ),
            (TWO_AXES.replace("seeds", "sedes"), "unknown field"),
        ];
        for (i, (text, expected)) in cases.iter().enumerate() {
            let err = Matrix::load(&write(&format!("bad{i}"), text))
                .unwrap_err()
                .to_string();
            assert!(err.contains(expected), "case {i}: {err}");
        }
        let m = Matrix::load(&write(
            "badcell",
            &TWO_AXES.replace("agent.model=count", "agent.model=counts"),
        ))
        .unwrap();
        let err = m.cell_config(&m.cells()[1], &[]).unwrap_err().to_string();
        assert!(
            err.contains("cell 1 (potion+count)") && err.contains("agent.model"),
            "{err}"
        );
    }
}
