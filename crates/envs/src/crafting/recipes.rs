//! Recipe books: the crafting rules as data (`docs/crafting.md`, "Rule, spawn and task
//! files"), read from TOML and validated.
//!
//! The canonical book, [`RecipeBook::canonical`], is `crates/envs/data/crafting/recipes.toml`,
//! embedded in the binary; its header documents the schema. [`RecipeBook::from_toml`] reads any
//! file of the same shape, and every mistake in it is a [`RecipeError`] that names the rule (its
//! position in the file and its `name`) and the field.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::OnceLock;

use serde::Deserialize;
use thiserror::Error;

/// The canonical recipe file (33 rules), embedded at compile time.
pub const CANONICAL_RECIPES: &str = include_str!("../../data/crafting/recipes.toml");

/// The reserved name of the door key: a ground item that `grab` moves into the inventory.
pub const KEY_NAME: &str = "key";

/// The fields a `[[rule]]` table may have.
pub const RULE_FIELDS: [&str; 6] = [
    "name", "action", "location", "consumes", "requires", "creates",
];

/// An interned object or item name: an index into a [`RecipeBook`]'s vocabulary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NameId(pub u16);

impl NameId {
    /// The index into per-name tables.
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a name denotes in the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NameKind {
    /// A resource font (the location of a `mine`, `grab` or `chop` rule): never picked up.
    Font,
    /// A crafting station (the location of a `craft` rule): never picked up or consumed.
    Station,
    /// An inventory item: a rule input or product, or a ground item (tools, the key).
    Item,
}

/// The action a rule needs (the original's `required_action`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verb {
    /// Use a font with the `mine` action.
    Mine,
    /// Use a station with the `craft` action.
    Craft,
    /// Use a font with the `grab` action (no canonical rule does).
    Grab,
    /// Use a font with `chop`: the engine knows it, the gym action space does not expose it,
    /// so such a rule never fires.
    Chop,
}

impl Verb {
    /// Every verb, in the order of their names in error messages.
    pub const ALL: [Verb; 4] = [Verb::Mine, Verb::Craft, Verb::Grab, Verb::Chop];

    /// The verb's name in recipe files.
    pub const fn name(self) -> &'static str {
        match self {
            Verb::Mine => "mine",
            Verb::Craft => "craft",
            Verb::Grab => "grab",
            Verb::Chop => "chop",
        }
    }

    /// The verb named `name` in a recipe file.
    pub fn parse(name: &str) -> Option<Verb> {
        Verb::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The kind of location the verb acts on: a station for `craft`, a font otherwise.
    pub const fn location_kind(self) -> NameKind {
        match self {
            Verb::Craft => NameKind::Station,
            _ => NameKind::Font,
        }
    }
}

impl fmt::Display for Verb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One validated rule.
///
/// It fires when the agent takes the matching action on a tile holding `location` and the
/// inventory holds at least the listed count of every item of `consumes` and `requires`;
/// then `consumes` is subtracted and `creates` added (with the creation cap,
/// [`CREATE_CAP`](super::game::CREATE_CAP)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rule {
    /// The rule's name (`rule_name`).
    pub name: String,
    /// The action it needs.
    pub verb: Verb,
    /// The font or station the agent must stand on.
    pub location: NameId,
    /// Items needed and used up (`depleted_items`), sorted by id.
    pub consumes: Vec<(NameId, u32)>,
    /// Items needed and kept, i.e. tools (`non_depleted_items`), sorted by id.
    pub requires: Vec<(NameId, u32)>,
    /// The product.
    pub creates: NameId,
    /// How many of the product one application creates.
    pub amount: u32,
}

impl Rule {
    /// Every input, consumed then required, with its count.
    pub fn inputs(&self) -> impl Iterator<Item = (NameId, u32)> + '_ {
        self.consumes.iter().chain(&self.requires).copied()
    }
}

/// Why a recipe or world file was refused.
///
/// Rule and spawn errors give the 1-based position of the `[[rule]]` / `[[spawn]]` table in
/// the file, its name (or goal), and the field at fault.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecipeError {
    /// The text is not TOML of the expected shape (the message gives line and column).
    #[error("the recipe file is not valid: {0}")]
    Toml(#[from] toml::de::Error),
    /// The file defines no rule.
    #[error("the recipe file defines no [[rule]]")]
    NoRules,
    /// The world defines no spawn.
    #[error("the world defines no [[spawn]]: at least one is needed to reset an episode")]
    NoSpawns,
    /// A rule is malformed or conflicts with another.
    #[error("rule #{number} ({name:?}), field `{field}`: {problem}")]
    Rule {
        /// The rule's 1-based position in the file.
        number: usize,
        /// The rule's name (`"(unnamed)"` when its name is missing or malformed).
        name: String,
        /// The field at fault.
        field: String,
        /// What is wrong.
        problem: String,
    },
    /// A task file's `[task]` table is malformed.
    #[error("the [task] table: {problem}")]
    Task {
        /// What is wrong.
        problem: String,
    },
    /// A spawn is malformed.
    #[error("spawn #{number} ({goal:?}), field `{field}`: {problem}")]
    Spawn {
        /// The spawn's 1-based position in the file.
        number: usize,
        /// The spawn's goal text (`"(no goal)"` when missing or malformed).
        goal: String,
        /// The field at fault.
        field: String,
        /// What is wrong.
        problem: String,
    },
}

impl RecipeError {
    /// The field at fault, for rule and spawn errors.
    pub fn field(&self) -> Option<&str> {
        match self {
            RecipeError::Rule { field, .. } | RecipeError::Spawn { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// A validated set of rules with its name vocabulary.
///
/// Names are interned as [`NameId`]s: locations first, then items, in file order, then the
/// reserved [`KEY_NAME`]. A [`World`](super::World) appends the names only its spawns use.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RecipeBook {
    names: Vec<String>,
    index: BTreeMap<String, NameId>,
    kinds: Vec<NameKind>,
    rules: Vec<Rule>,
    at_location: Vec<Vec<u16>>,
    producers: Vec<Vec<u16>>,
    key: NameId,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRecipes {
    #[serde(default)]
    rule: Vec<toml::Table>,
}

/// A rule as written, before names are interned.
struct Draft {
    name: String,
    verb: Verb,
    location: String,
    consumes: Vec<(String, u32)>,
    requires: Vec<(String, u32)>,
    creates: (String, u32),
}

/// Where a table's errors are reported.
pub(crate) trait Context {
    /// The error for `field` with `problem`.
    fn error(&self, field: &str, problem: String) -> RecipeError;
}

struct RuleCtx<'a> {
    number: usize,
    name: &'a str,
}

impl Context for RuleCtx<'_> {
    fn error(&self, field: &str, problem: String) -> RecipeError {
        RecipeError::Rule {
            number: self.number,
            name: self.name.to_owned(),
            field: field.to_owned(),
            problem,
        }
    }
}

/// A TOML value's type, for error messages.
pub(crate) fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Refuses keys outside `known`.
pub(crate) fn check_fields(
    table: &toml::Table,
    known: &[&str],
    ctx: &impl Context,
) -> Result<(), RecipeError> {
    match table.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(ctx.error(
            k,
            format!("unknown field; the known fields are {}", known.join(", ")),
        )),
        None => Ok(()),
    }
}

/// Checks an object or item name: non-empty, no surrounding white space.
pub(crate) fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        Err("the name is empty".to_owned())
    } else if name.trim() != name {
        Err(format!(
            "the name {name:?} has leading or trailing white space; names are exact strings"
        ))
    } else {
        Ok(())
    }
}

/// A required (or, with `required = false`, optional) string field.
pub(crate) fn string_field(
    table: &toml::Table,
    field: &str,
    required: bool,
    ctx: &impl Context,
) -> Result<Option<String>, RecipeError> {
    match table.get(field) {
        None if required => Err(ctx.error(field, "the field is missing".to_owned())),
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s.clone())),
        Some(v) => Err(ctx.error(field, format!("expected a string, found {}", type_name(v)))),
    }
}

/// A positive count.
pub(crate) fn positive_count(v: &toml::Value) -> Result<u32, String> {
    match v {
        toml::Value::Integer(n) if *n >= 1 => {
            u32::try_from(*n).map_err(|_| format!("the count {n} is too large"))
        }
        toml::Value::Integer(n) => Err(format!("counts are positive integers, found {n}")),
        v => Err(format!("expected an integer count, found {}", type_name(v))),
    }
}

/// An `{ item = count, ... }` field (absent = empty).
fn item_table(
    table: &toml::Table,
    field: &str,
    ctx: &impl Context,
) -> Result<Vec<(String, u32)>, RecipeError> {
    let Some(v) = table.get(field) else {
        return Ok(Vec::new());
    };
    let toml::Value::Table(items) = v else {
        return Err(ctx.error(
            field,
            format!(
                "expected a table such as {{ \"Gold Ore\" = 1 }}, found {}",
                type_name(v)
            ),
        ));
    };
    items
        .iter()
        .map(|(name, count)| {
            check_name(name).map_err(|p| ctx.error(field, p))?;
            let n =
                positive_count(count).map_err(|p| ctx.error(field, format!("{name:?}: {p}")))?;
            Ok((name.clone(), n))
        })
        .collect()
}

fn parse_rule(number: usize, table: &toml::Table) -> Result<Draft, RecipeError> {
    let name_value = table.get("name").and_then(toml::Value::as_str);
    let ctx = RuleCtx {
        number,
        name: name_value.unwrap_or("(unnamed)"),
    };
    check_fields(table, &RULE_FIELDS, &ctx)?;
    let name = string_field(table, "name", true, &ctx)?.unwrap_or_default();
    if name.trim().is_empty() {
        return Err(ctx.error("name", "the rule name is empty".to_owned()));
    }
    let action = string_field(table, "action", true, &ctx)?.unwrap_or_default();
    let Some(verb) = Verb::parse(&action) else {
        let known: Vec<&str> = Verb::ALL.iter().map(|v| v.name()).collect();
        return Err(ctx.error(
            "action",
            format!(
                "unknown action {action:?}; expected one of {}",
                known.join(", ")
            ),
        ));
    };
    let location = string_field(table, "location", true, &ctx)?.unwrap_or_default();
    check_name(&location).map_err(|p| ctx.error("location", p))?;
    if location == KEY_NAME {
        return Err(ctx.error(
            "location",
            format!("{KEY_NAME:?} is the reserved name of the door key, not a font or station"),
        ));
    }
    let consumes = item_table(table, "consumes", &ctx)?;
    let requires = item_table(table, "requires", &ctx)?;
    if let Some((both, _)) = requires
        .iter()
        .find(|(r, _)| consumes.iter().any(|(c, _)| c == r))
    {
        return Err(ctx.error(
            "requires",
            format!("{both:?} is listed in both `consumes` and `requires`"),
        ));
    }
    if !table.contains_key("creates") {
        return Err(ctx.error("creates", "the field is missing".to_owned()));
    }
    let mut creates = item_table(table, "creates", &ctx)?;
    if creates.len() != 1 {
        return Err(ctx.error(
            "creates",
            format!("a rule creates exactly one item, found {}", creates.len()),
        ));
    }
    let creates = creates.remove(0);
    Ok(Draft {
        name,
        verb,
        location,
        consumes,
        requires,
        creates,
    })
}

impl RecipeBook {
    /// The canonical 33-rule book, the union of the original game's data files
    /// ([`CANONICAL_RECIPES`]).
    pub fn canonical() -> RecipeBook {
        static BOOK: OnceLock<RecipeBook> = OnceLock::new();
        BOOK.get_or_init(|| {
            RecipeBook::from_toml(CANONICAL_RECIPES)
                .expect("the embedded recipe file is valid (a unit test loads it)")
        })
        .clone()
    }

    /// Reads and validates a recipe file: `[[rule]]` tables as documented in
    /// `crates/envs/data/crafting/recipes.toml`.
    pub fn from_toml(text: &str) -> Result<RecipeBook, RecipeError> {
        let raw: RawRecipes = toml::from_str(text)?;
        RecipeBook::from_tables(&raw.rule)
    }

    /// Validates already-parsed `[[rule]]` tables.
    pub(crate) fn from_tables(tables: &[toml::Table]) -> Result<RecipeBook, RecipeError> {
        if tables.is_empty() {
            return Err(RecipeError::NoRules);
        }
        let drafts = tables
            .iter()
            .enumerate()
            .map(|(i, t)| parse_rule(i + 1, t))
            .collect::<Result<Vec<_>, _>>()?;
        let mut book = RecipeBook {
            names: Vec::new(),
            index: BTreeMap::new(),
            kinds: Vec::new(),
            rules: Vec::new(),
            at_location: Vec::new(),
            producers: Vec::new(),
            key: NameId(0),
        };
        // Pass 1: rule names and locations, with the rule that first used each location.
        let mut rule_names: BTreeMap<&str, usize> = BTreeMap::new();
        let mut first_use: BTreeMap<&str, (NameKind, usize)> = BTreeMap::new();
        for (i, d) in drafts.iter().enumerate() {
            let ctx = RuleCtx {
                number: i + 1,
                name: &d.name,
            };
            if let Some(&other) = rule_names.get(d.name.as_str()) {
                return Err(ctx.error(
                    "name",
                    format!(
                        "rule #{} already has this name; rule names are unique",
                        other + 1
                    ),
                ));
            }
            rule_names.insert(&d.name, i);
            let kind = d.verb.location_kind();
            match first_use.get(d.location.as_str()) {
                Some(&(k, other)) if k != kind => {
                    return Err(ctx.error(
                        "location",
                        format!(
                            "{:?} is a {} (rule #{} {:?}), so a `{}` rule cannot use it as a {}",
                            d.location,
                            kind_word(k),
                            other + 1,
                            drafts[other].name,
                            d.verb,
                            kind_word(kind)
                        ),
                    ));
                }
                Some(&(NameKind::Station, other)) => {
                    return Err(ctx.error(
                        "location",
                        format!(
                            "the station {:?} already hosts rule #{} ({:?}); each station hosts exactly one rule",
                            d.location,
                            other + 1,
                            drafts[other].name
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    first_use.insert(&d.location, (kind, i));
                    book.intern(&d.location, kind)
                        .map_err(|p| ctx.error("location", p))?;
                }
            }
        }
        // Pass 2: items; a location is never an item.
        for (i, d) in drafts.iter().enumerate() {
            let ctx = RuleCtx {
                number: i + 1,
                name: &d.name,
            };
            let fields = [
                ("consumes", d.consumes.as_slice()),
                ("requires", d.requires.as_slice()),
                ("creates", std::slice::from_ref(&d.creates)),
            ];
            for (field, items) in fields {
                for (item, _) in items {
                    if let Some(&(k, other)) = first_use.get(item.as_str()) {
                        return Err(ctx.error(
                            field,
                            format!(
                                "{item:?} is a {} (the location of rule #{} {:?}) and cannot also be an item",
                                kind_word(k),
                                other + 1,
                                drafts[other].name
                            ),
                        ));
                    }
                    book.intern(item, NameKind::Item)
                        .map_err(|p| ctx.error(field, p))?;
                }
            }
        }
        book.key = book
            .intern(KEY_NAME, NameKind::Item)
            .map_err(|problem| RecipeError::Rule {
                number: drafts.len(),
                name: drafts.last().map_or_else(String::new, |d| d.name.clone()),
                field: "name".to_owned(),
                problem,
            })?;
        for d in drafts {
            let ids = |items: Vec<(String, u32)>, book: &RecipeBook| {
                let mut v: Vec<(NameId, u32)> = items
                    .into_iter()
                    .map(|(n, c)| (book.index[&n], c))
                    .collect();
                v.sort_unstable();
                v
            };
            let rule = Rule {
                location: book.index[&d.location],
                consumes: ids(d.consumes, &book),
                requires: ids(d.requires, &book),
                creates: book.index[&d.creates.0],
                amount: d.creates.1,
                name: d.name,
                verb: d.verb,
            };
            let r = u16::try_from(book.rules.len()).map_err(|_| RecipeError::Rule {
                number: book.rules.len() + 1,
                name: rule.name.clone(),
                field: "name".to_owned(),
                problem: "a recipe book holds at most 65535 rules".to_owned(),
            })?;
            book.at_location[rule.location.index()].push(r);
            book.producers[rule.creates.index()].push(r);
            book.rules.push(rule);
        }
        Ok(book)
    }

    /// Interns `name` (a new name gets `kind`; an existing one keeps its id and kind).
    /// Fails when the vocabulary already holds the most names a [`NameId`] can count.
    pub(crate) fn intern(&mut self, name: &str, kind: NameKind) -> Result<NameId, String> {
        if let Some(&id) = self.index.get(name) {
            return Ok(id);
        }
        let id = NameId(u16::try_from(self.names.len()).map_err(|_| {
            format!("{name:?} would be name number 65537; a world holds at most 65536 names")
        })?);
        self.names.push(name.to_owned());
        self.index.insert(name.to_owned(), id);
        self.kinds.push(kind);
        self.at_location.push(Vec::new());
        self.producers.push(Vec::new());
        Ok(id)
    }

    /// The rules, in file order.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// The rule at `index`.
    pub fn rule(&self, index: usize) -> &Rule {
        &self.rules[index]
    }

    /// The number of names in the vocabulary.
    pub fn num_names(&self) -> usize {
        self.names.len()
    }

    /// The text of a name.
    pub fn name(&self, id: NameId) -> &str {
        &self.names[id.index()]
    }

    /// Every name, indexed by [`NameId`].
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The id of `name`, if the vocabulary has it.
    pub fn lookup(&self, name: &str) -> Option<NameId> {
        self.index.get(name).copied()
    }

    /// What a name denotes.
    pub fn kind(&self, id: NameId) -> NameKind {
        self.kinds[id.index()]
    }

    /// The id of the door key ([`KEY_NAME`]).
    pub fn key(&self) -> NameId {
        self.key
    }

    /// The indices of the rules located at `location`, in file order.
    pub fn rules_at(&self, location: NameId) -> &[u16] {
        &self.at_location[location.index()]
    }

    /// The indices of the rules that create `item`, in file order.
    pub fn producers(&self, item: NameId) -> &[u16] {
        &self.producers[item.index()]
    }
}

fn kind_word(kind: NameKind) -> &'static str {
    match kind {
        NameKind::Font => "font",
        NameKind::Station => "station",
        NameKind::Item => "item",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_canonical_book_has_the_33_rules_of_the_original() {
        let book = RecipeBook::canonical();
        assert_eq!(book.rules().len(), 33);
        let mines = book.rules().iter().filter(|r| r.verb == Verb::Mine).count();
        assert_eq!(mines, 8);
        let wood = book.lookup("Wood").unwrap();
        let rule = book.rule(book.producers(wood)[0] as usize);
        assert_eq!(rule.verb, Verb::Mine);
        assert_eq!(book.name(rule.location), "Tree");
        assert_eq!(book.name(rule.requires[0].0), "Axe");
        assert_eq!(
            book.kind(book.lookup("Wood stairs Station").unwrap()),
            NameKind::Station
        );
        assert_eq!(book.kind(book.lookup("Rabbit").unwrap()), NameKind::Font);
        assert_eq!(book.kind(book.key()), NameKind::Item);
        // Every station hosts exactly one rule, and every product has one producer.
        for (i, kind) in book.kinds.iter().enumerate() {
            let id = NameId(i as u16);
            if *kind == NameKind::Station {
                assert_eq!(book.rules_at(id).len(), 1, "{}", book.name(id));
            }
            assert!(book.producers(id).len() <= 1, "{}", book.name(id));
        }
        let tools: Vec<&str> = ["Pickaxe", "Axe", "Sword", "key"]
            .into_iter()
            .filter(|t| book.producers(book.lookup(t).unwrap()).is_empty())
            .collect();
        assert_eq!(tools, ["Pickaxe", "Axe", "Sword", "key"]);
    }

    #[test]
    fn stone_pickaxe_consumes_stick_and_cobblestone() {
        let book = RecipeBook::canonical();
        let sp = book.lookup("Stone Pickaxe").unwrap();
        let rule = book.rule(book.producers(sp)[0] as usize);
        let names: Vec<&str> = rule.consumes.iter().map(|&(n, _)| book.name(n)).collect();
        assert_eq!(names.len(), 2);
        assert!(names.contains(&"Stick") && names.contains(&"Cobblestone"));
        assert!(rule.requires.is_empty());
    }
}
