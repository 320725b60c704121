//! Crafting task files: a world's spawns with the game and abstraction settings of its task,
//! read from TOML the same way for MEAD's built-in tasks and for a world of your own.
//!
//! A task file is a spawn file (`[[spawn]]` tables, documented in `2-steps.toml`) with an
//! optional `[task]` table:
//!
//! ```toml
//! [task]
//! attributes = "count"          # "presence" (the default) or "count"
//! close_fonts_on_craft = true   # every font vanishes at the first craft (default false)
//! deplete_fonts = false         # fonts hold one use (default false: infinite)
//! max_steps = 100               # the episode is truncated after this many steps
//! success_reward = 5.0          # the reward of the step that reaches the goal
//! ```
//!
//! Its rules come from a recipe file (`recipes.toml`'s shape), by default the canonical one.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mead_abstraction::Goal;
use serde::Deserialize;
use thiserror::Error;

use super::env::CraftingConfig;
use super::map::{AbstractionConfig, AttributeKind};
use super::recipes::{RecipeBook, RecipeError};
use super::task::world_goal;
use super::world::World;

/// The `[task]` table of a task file.
#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct Settings {
    attributes: AttributeKind,
    close_fonts_on_craft: bool,
    deplete_fonts: bool,
    max_steps: u32,
    success_reward: f64,
}

impl Default for Settings {
    fn default() -> Self {
        let game = CraftingConfig::default();
        Self {
            attributes: AttributeKind::Presence,
            close_fonts_on_craft: game.close_fonts_on_craft,
            deplete_fonts: game.deplete_fonts,
            max_steps: game.max_steps,
            success_reward: game.success_reward,
        }
    }
}

/// A crafting task: its world (rules and spawns), its game settings and what its
/// attributes say.
#[derive(Clone, Debug)]
pub struct CraftingWorldTask {
    /// The rules and the spawns.
    pub world: Arc<World>,
    /// The game's settings.
    pub config: CraftingConfig,
    /// Presence attributes, or inventory counts.
    pub attributes: AttributeKind,
}

/// A task file or recipe file that could not be used; the message names the file, the line
/// where it is known, and the key at fault.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TaskFileError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file's contents are wrong.
    #[error("{}{}: {source}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the table or key at fault, where it could be found.
        line: Option<usize>,
        /// What is wrong.
        #[source]
        source: Box<RecipeError>,
    },
}

impl CraftingWorldTask {
    /// Reads a task file's text against `book`.
    pub fn parse(text: &str, book: RecipeBook) -> Result<Self, RecipeError> {
        let table: toml::Table = toml::from_str(text)?;
        let settings: Settings = match table.get("task") {
            None => Settings::default(),
            Some(t) => t
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| RecipeError::Task {
                    problem: e.message().to_owned(),
                })?,
        };
        if settings.max_steps == 0 {
            return Err(RecipeError::Task {
                problem: "`max_steps` must be at least 1".into(),
            });
        }
        if !settings.success_reward.is_finite() {
            return Err(RecipeError::Task {
                problem: "`success_reward` must be a finite number".into(),
            });
        }
        let world = World::with_spawns_toml(book, text)?;
        Ok(Self {
            world: Arc::new(world),
            config: CraftingConfig {
                max_steps: settings.max_steps,
                success_reward: settings.success_reward,
                deplete_fonts: settings.deplete_fonts,
                close_fonts_on_craft: settings.close_fonts_on_craft,
            },
            attributes: settings.attributes,
        })
    }

    /// Reads the task file at `path`, with the rules of the recipe file at `recipes` (the
    /// canonical rules when `None`).
    pub fn load(path: &Path, recipes: Option<&Path>) -> Result<Self, TaskFileError> {
        let read = |path: &Path| {
            std::fs::read_to_string(path).map_err(|source| TaskFileError::Read {
                path: path.to_owned(),
                source,
            })
        };
        let book = match recipes {
            None => RecipeBook::canonical(),
            Some(recipes) => {
                let text = read(recipes)?;
                RecipeBook::from_toml(&text).map_err(|source| TaskFileError::Invalid {
                    path: recipes.to_owned(),
                    line: locate(&text, &source),
                    source: Box::new(source),
                })?
            }
        };
        let text = read(path)?;
        Self::parse(&text, book).map_err(|source| TaskFileError::Invalid {
            path: path.to_owned(),
            line: locate(&text, &source),
            source: Box::new(source),
        })
    }

    /// The goal over abstract states: some spawn's goal items in the inventory.
    pub fn goal(&self) -> Goal {
        world_goal(&self.world, self.attributes)
    }

    /// The abstraction with `behaviour_items` items per behaviour (1 or 2) and this task's
    /// attributes.
    pub fn abstraction(&self, behaviour_items: u8) -> AbstractionConfig {
        AbstractionConfig {
            attributes: self.attributes,
            behaviour_items,
            ..AbstractionConfig::default()
        }
    }
}

/// The line of the text an error is about: the TOML parser's own position, or the `key =`
/// line inside the n-th `[[spawn]]` / `[[rule]]` table, or that table's header.
fn locate(text: &str, error: &RecipeError) -> Option<usize> {
    let (table, number, key) = match error {
        RecipeError::Toml(e) => {
            let start = e.span()?.start;
            return Some(text[..start.min(text.len())].matches('\n').count() + 1);
        }
        RecipeError::Spawn { number, field, .. } => ("[[spawn]]", *number, field.as_str()),
        RecipeError::Rule { number, field, .. } => ("[[rule]]", *number, field.as_str()),
        RecipeError::Task { .. } => ("[task]", 1, ""),
        _ => return None,
    };
    let lines: Vec<&str> = text.lines().collect();
    let header = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(table))
        .nth(number.saturating_sub(1))?
        .0;
    let in_table = lines[header + 1..]
        .iter()
        .take_while(|l| !l.trim_start().starts_with('['))
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| !key.is_empty() && rest.trim_start().starts_with('='))
        });
    Some(in_table.map_or(header, |i| header + 1 + i) + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOLD: &str = "[[spawn]]\ngoal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = [\"Gold Ore Vein\", \"Pickaxe\"]\n";

    #[test]
    fn a_task_file_without_a_task_table_takes_the_defaults() {
        let task = CraftingWorldTask::parse(GOLD, RecipeBook::canonical()).unwrap();
        assert_eq!(task.config, CraftingConfig::default());
        assert_eq!(task.attributes, AttributeKind::Presence);
        let text = format!("[task]\nattributes = \"count\"\nclose_fonts_on_craft = true\n{GOLD}");
        let task = CraftingWorldTask::parse(&text, RecipeBook::canonical()).unwrap();
        assert!(task.config.close_fonts_on_craft);
        assert_eq!(task.attributes, AttributeKind::Count);
    }

    #[test]
    fn errors_name_the_file_the_line_and_the_key() {
        let dir = std::env::temp_dir().join(format!("mead-task-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        let bad = format!(
            "{GOLD}\n[[spawn]]\ngoal = \"Make Gold Ore (Gold Ore=1)\"\nobjects = [\"Gold Ore Vein\", 3]\n"
        );
        std::fs::write(&path, bad).unwrap();
        let err = CraftingWorldTask::load(&path, None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.toml:7:"), "{err}");
        assert!(
            err.contains("spawn #2") && err.contains("`objects`"),
            "{err}"
        );
        std::fs::write(&path, format!("[task]\nattributez = \"count\"\n{GOLD}")).unwrap();
        let err = CraftingWorldTask::load(&path, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("bad.toml:1:") && err.contains("attributez"),
            "{err}"
        );
        std::fs::write(&path, "[[spawn]\n").unwrap();
        let err = CraftingWorldTask::load(&path, None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.toml:1:"), "{err}");
        let err = CraftingWorldTask::load(&dir.join("missing.toml"), None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("cannot read") && err.contains("missing.toml"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
