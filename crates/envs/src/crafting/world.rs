//! Worlds: a recipe book plus the spawns a reset draws from (the spawn format and the goal
//! text are described in `docs/crafting.md`, "Rule, spawn and task files").

use serde::Deserialize;

use super::recipes::{
    Context, KEY_NAME, NameId, NameKind, RecipeBook, RecipeError, Rule, check_fields, check_name,
    string_field, type_name,
};

/// The most named objects a spawn may place: 25 cells less 4 Blocks, the Door and the gate.
pub const MAX_SPAWN_OBJECTS: usize = 19;

/// The fields a `[[spawn]]` table may have.
pub const SPAWN_FIELDS: [&str; 3] = ["goal", "count", "objects"];

/// A spawn as a user writes it (a `[[spawn]]` table), before validation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpawnSpec {
    /// The goal text, `"Make <Item> (<Item>=<n>)"`.
    pub goal: String,
    /// The task depth (AYH `count`), the first number of the flat observation.
    pub count: u32,
    /// The named objects to place: fonts, stations and ground items, each on its own cell.
    pub objects: Vec<String>,
}

/// One validated spawn: what a reset places and what ends the episode.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Spawn {
    /// The goal text, as written.
    pub goal_text: String,
    /// The goal item (the text between the first `(` and `=`).
    pub goal: NameId,
    /// The goal count: the episode succeeds when the inventory holds exactly this many.
    pub goal_count: u32,
    /// Further goal items with their counts, all needed at once: a goal text may list
    /// several, `"Make A and B (A=1, B=1)"` (this port's extension, for
    /// `crafting/stairs-and-door`; AYH's goals name one item).
    pub also: Vec<(NameId, u32)>,
    /// The task depth (AYH `count`).
    pub count: u32,
    /// The objects to place, in placement order: stations, then fonts, then ground items
    /// (each group in the order written, as the original places them).
    pub objects: Vec<NameId>,
}

impl Spawn {
    /// Every goal item with its count: the first, then [`also`](Self::also).
    pub fn goals(&self) -> impl Iterator<Item = (NameId, u32)> + '_ {
        std::iter::once((self.goal, self.goal_count)).chain(self.also.iter().copied())
    }
}

/// A recipe book with its spawns: everything a [`CraftingEnv`](super::CraftingEnv) needs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct World {
    book: RecipeBook,
    spawns: Vec<Spawn>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    #[serde(default)]
    rule: Vec<toml::Table>,
    #[serde(default)]
    spawn: Vec<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpawns {
    #[serde(default)]
    spawn: Vec<toml::Table>,
    /// A task file's settings (read by [`CraftingWorldTask`](super::CraftingWorldTask)).
    #[serde(default)]
    #[allow(dead_code)]
    task: Option<toml::Table>,
}

struct SpawnCtx<'a> {
    number: usize,
    goal: &'a str,
}

impl Context for SpawnCtx<'_> {
    fn error(&self, field: &str, problem: String) -> RecipeError {
        RecipeError::Spawn {
            number: self.number,
            goal: self.goal.to_owned(),
            field: field.to_owned(),
            problem,
        }
    }
}

/// Reads the goal of a goal text as the original game does: the text between the first `(`
/// and the first `)`, split at `=` into an item name and a count. The name is trimmed.
/// For a text listing several goals ([`parse_goals`]) this is the first.
pub fn parse_goal(text: &str) -> Result<(String, u32), String> {
    parse_goals(text).map(|mut goals| goals.swap_remove(0))
}

/// Every goal of a goal text: the text between the first `(` and the first `)`, split at
/// `,` into `<Item>=<n>` goals (one for every AYH goal), each read as [`parse_goal`] does.
pub fn parse_goals(text: &str) -> Result<Vec<(String, u32)>, String> {
    let shape = "expected \"Make <Item> (<Item>=<n>)\"";
    let open = text
        .find('(')
        .ok_or_else(|| format!("no \"(\" in the goal text; {shape}"))?;
    let close = text
        .find(')')
        .ok_or_else(|| format!("no \")\" in the goal text; {shape}"))?;
    if close < open {
        return Err(format!("\")\" comes before \"(\"; {shape}"));
    }
    text[open + 1..close]
        .split(',')
        .map(|inner| {
            let (item, value) = inner
                .split_once('=')
                .ok_or_else(|| format!("no \"=\" between the parentheses; {shape}"))?;
            let item = item.trim();
            check_name(item)?;
            let value = value
                .trim()
                .parse::<u32>()
                .map_err(|_| format!("the goal count {:?} is not a whole number", value.trim()))?;
            Ok((item.to_owned(), value))
        })
        .collect()
}

fn parse_spawn(number: usize, table: &toml::Table) -> Result<SpawnSpec, RecipeError> {
    let goal_value = table.get("goal").and_then(toml::Value::as_str);
    let ctx = SpawnCtx {
        number,
        goal: goal_value.unwrap_or("(no goal)"),
    };
    check_fields(table, &SPAWN_FIELDS, &ctx)?;
    let goal = string_field(table, "goal", true, &ctx)?.unwrap_or_default();
    let count = match table.get("count") {
        None => 0,
        Some(toml::Value::Integer(n)) => u32::try_from(*n).map_err(|_| {
            ctx.error(
                "count",
                format!("the depth is a whole number ≥ 0, found {n}"),
            )
        })?,
        Some(v) => {
            return Err(ctx.error(
                "count",
                format!("expected an integer, found {}", type_name(v)),
            ));
        }
    };
    let objects = match table.get("objects") {
        None => return Err(ctx.error("objects", "the field is missing".to_owned())),
        Some(toml::Value::Array(items)) => items
            .iter()
            .enumerate()
            .map(|(i, v)| match v {
                toml::Value::String(s) => Ok(s.clone()),
                v => Err(ctx.error(
                    "objects",
                    format!(
                        "entry {} should be an object name (a string), found {}",
                        i + 1,
                        type_name(v)
                    ),
                )),
            })
            .collect::<Result<Vec<_>, _>>()?,
        Some(v) => {
            return Err(ctx.error(
                "objects",
                format!(
                    "expected an array of names such as [\"Tree\", \"Axe\"], found {}",
                    type_name(v)
                ),
            ));
        }
    };
    Ok(SpawnSpec {
        goal,
        count,
        objects,
    })
}

fn parse_spawn_tables(tables: &[toml::Table]) -> Result<Vec<SpawnSpec>, RecipeError> {
    tables
        .iter()
        .enumerate()
        .map(|(i, t)| parse_spawn(i + 1, t))
        .collect()
}

impl World {
    /// Validates `spawns` against `book`. Object names no rule mentions become ground items.
    pub fn new(mut book: RecipeBook, spawns: &[SpawnSpec]) -> Result<World, RecipeError> {
        if spawns.is_empty() {
            return Err(RecipeError::NoSpawns);
        }
        let mut out = Vec::with_capacity(spawns.len());
        for (i, spec) in spawns.iter().enumerate() {
            let ctx = SpawnCtx {
                number: i + 1,
                goal: &spec.goal,
            };
            let goals = parse_goals(&spec.goal).map_err(|p| ctx.error("goal", p))?;
            if spec.objects.len() > MAX_SPAWN_OBJECTS {
                return Err(ctx.error(
                    "objects",
                    format!(
                        "{} objects do not fit: at most {MAX_SPAWN_OBJECTS} cells are free beside the wall, the door and the gate",
                        spec.objects.len()
                    ),
                ));
            }
            let mut objects = Vec::with_capacity(spec.objects.len());
            for name in &spec.objects {
                check_name(name).map_err(|p| ctx.error("objects", p))?;
                if name == KEY_NAME {
                    return Err(ctx.error(
                        "objects",
                        format!(
                            "{KEY_NAME:?} is the door key, which every episode places itself (or a switch)"
                        ),
                    ));
                }
                let id = book
                    .intern(name, NameKind::Item)
                    .map_err(|p| ctx.error("objects", p))?;
                objects.push(id);
            }
            let by_kind = |k: NameKind, book: &RecipeBook| {
                objects
                    .iter()
                    .copied()
                    .filter(move |&o| book.kind(o) == k)
                    .collect::<Vec<_>>()
            };
            let mut ordered = by_kind(NameKind::Station, &book);
            ordered.extend(by_kind(NameKind::Font, &book));
            ordered.extend(by_kind(NameKind::Item, &book));
            let mut resolved = Vec::with_capacity(goals.len());
            for (goal_name, goal_count) in goals {
                let goal = match book.lookup(&goal_name) {
                    Some(g) if book.kind(g) != NameKind::Item => {
                        return Err(ctx.error(
                            "goal",
                            format!(
                                "the goal {goal_name:?} is a font or station, which never enters the inventory"
                            ),
                        ));
                    }
                    Some(g) if !book.producers(g).is_empty() || objects.contains(&g) => g,
                    _ => {
                        return Err(ctx.error(
                            "goal",
                            format!(
                                "the goal item {goal_name:?} is neither created by any rule nor placed by this spawn"
                            ),
                        ));
                    }
                };
                if resolved.iter().any(|&(g, _)| g == goal) {
                    return Err(
                        ctx.error("goal", format!("the goal {goal_name:?} is listed twice"))
                    );
                }
                resolved.push((goal, goal_count));
            }
            let (goal, goal_count) = resolved.remove(0);
            out.push(Spawn {
                goal_text: spec.goal.clone(),
                goal,
                goal_count,
                also: resolved,
                count: spec.count,
                objects: ordered,
            });
        }
        Ok(World { book, spawns: out })
    }

    /// Reads a complete world file: `[[rule]]` tables (as in `recipes.toml`) and `[[spawn]]`
    /// tables (as in `2-steps.toml`), in one document.
    pub fn from_toml(text: &str) -> Result<World, RecipeError> {
        let raw: RawWorld = toml::from_str(text)?;
        let book = RecipeBook::from_tables(&raw.rule)?;
        let spawns = parse_spawn_tables(&raw.spawn)?;
        World::new(book, &spawns)
    }

    /// Reads a spawn file (`[[spawn]]` tables, and a task file's optional `[task]` table,
    /// which this ignores) against an existing recipe book.
    pub fn with_spawns_toml(book: RecipeBook, text: &str) -> Result<World, RecipeError> {
        let raw: RawSpawns = toml::from_str(text)?;
        let spawns = parse_spawn_tables(&raw.spawn)?;
        World::new(book, &spawns)
    }

    /// The recipe book (with the spawn-only names appended to its vocabulary).
    pub fn book(&self) -> &RecipeBook {
        &self.book
    }

    /// The spawns, in file order.
    pub fn spawns(&self) -> &[Spawn] {
        &self.spawns
    }

    /// The spawn at `index`.
    pub fn spawn(&self, index: usize) -> &Spawn {
        &self.spawns[index]
    }

    /// The text of a name.
    pub fn name(&self, id: NameId) -> &str {
        self.book.name(id)
    }

    /// The id of `name`, if the vocabulary has it.
    pub fn lookup(&self, name: &str) -> Option<NameId> {
        self.book.lookup(name)
    }

    /// What a name denotes.
    pub fn kind(&self, id: NameId) -> NameKind {
        self.book.kind(id)
    }

    /// The number of names in the vocabulary.
    pub fn num_names(&self) -> usize {
        self.book.num_names()
    }

    /// The door key's id.
    pub fn key(&self) -> NameId {
        self.book.key()
    }

    /// The rule at `index`.
    pub fn rule(&self, index: usize) -> &Rule {
        self.book.rule(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goals_parse_as_the_game_reads_them() {
        assert_eq!(
            parse_goal("Make Gold Ore (Gold Ore=1)").unwrap(),
            ("Gold Ore".to_owned(), 1)
        );
        assert_eq!(
            parse_goal("Make Wood stairs (Wood stairs = 2)").unwrap(),
            ("Wood stairs".to_owned(), 2)
        );
        assert!(parse_goal("Make Gold Ore").unwrap_err().contains("\"(\""));
        assert!(parse_goal("Make X (X)").unwrap_err().contains("\"=\""));
        assert!(
            parse_goal("Make X (X=one)")
                .unwrap_err()
                .contains("whole number")
        );
        assert!(parse_goal("Make X ) (X=1)").unwrap_err().contains("before"));
    }

    #[test]
    fn spawn_objects_are_placed_stations_then_fonts_then_items() {
        let spec = SpawnSpec {
            goal: "Make Wood stairs (Wood stairs=1)".into(),
            count: 3,
            objects: vec![
                "Axe".into(),
                "Tree".into(),
                "Wood stairs Station".into(),
                "Wood Plank Station".into(),
                "Lamp".into(),
            ],
        };
        let world = World::new(RecipeBook::canonical(), &[spec]).unwrap();
        let names: Vec<&str> = world
            .spawn(0)
            .objects
            .iter()
            .map(|&o| world.name(o))
            .collect();
        assert_eq!(
            names,
            [
                "Wood stairs Station",
                "Wood Plank Station",
                "Tree",
                "Axe",
                "Lamp"
            ]
        );
        assert_eq!(world.kind(world.lookup("Lamp").unwrap()), NameKind::Item);
    }
}
