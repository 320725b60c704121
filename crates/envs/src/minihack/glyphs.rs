//! NetHack 3.6.6 glyph ids and object appearances used by the skill tasks
//! (`docs/minihack-game.md`, "Glyphs and appearances").

/// The hero ("human caveman called Agent").
pub const AGENT: i16 = 329;
/// A ghost (from a milky potion).
pub const GHOST: i16 = 283;
/// A djinni (from a smoky potion).
pub const DJINNI: i16 = 311;
/// `GLYPH_OBJ_OFF`: object glyphs start here.
pub const OBJ_OFF: i16 = 1906;
/// `GLYPH_CMAP_OFF`: S_stone, every non-room cell ("dark part of a room").
pub const STONE: i16 = 2359;
/// Floor of a lit room.
pub const FLOOR: i16 = 2378;
/// Dark floor.
pub const DARK_FLOOR: i16 = 2379;
/// First wall glyph (S_vwall).
pub const WALL_FIRST: i16 = 2360;
/// Last wall glyph (S_trwall).
pub const WALL_LAST: i16 = 2370;
/// Doorway.
pub const DOORWAY: i16 = 2371;
/// Corridor.
pub const CORRIDOR: i16 = 2380;
/// Staircase up (under the start square).
pub const STAIRS_UP: i16 = 2382;
/// `MAX_GLYPH`: an empty inventory slot.
pub const NO_GLYPH: i16 = 5976;

/// Flint stone.
pub const FLINT: i16 = 2351;
/// Rock.
pub const ROCK: i16 = 2352;
/// Club.
pub const CLUB: i16 = 1965;
/// Sling.
pub const SLING: i16 = 1975;
/// Leather armor.
pub const LEATHER_ARMOR: i16 = 2019;
/// Frost horn (never shuffled).
pub const FROST_HORN: i16 = 2131;

/// Object class codes of `inv_oclasses`.
pub mod oclass {
    /// Weapons (club, sling).
    pub const WEAPON: u8 = 2;
    /// Armour (boots, leather armor).
    pub const ARMOR: u8 = 3;
    /// Rings.
    pub const RING: u8 = 4;
    /// Tools (horns).
    pub const TOOL: u8 = 6;
    /// Potions.
    pub const POTION: u8 = 8;
    /// Wands.
    pub const WAND: u8 = 11;
    /// Gems and rocks (flint, rock).
    pub const GEM: u8 = 13;
}
/// `MAXOCLASSES`: the class of an empty inventory slot.
pub const NO_CLASS: u8 = 18;

/// A class of shuffled appearances: glyphs `first..first + names.len()`, one per appearance.
#[derive(Clone, Copy, Debug)]
pub struct Appearances {
    /// Glyph of the first appearance.
    pub first: i16,
    /// The up-close appearance words, in glyph order.
    pub names: &'static [&'static str],
    /// The object noun ("boots", "ring", ...).
    pub noun: &'static str,
}

impl Appearances {
    /// The glyph of appearance `i`.
    pub fn glyph(&self, i: usize) -> i16 {
        self.first + i16::try_from(i).expect("small table")
    }

    /// The appearance index of `glyph`, if it is in this class.
    pub fn index(&self, glyph: i16) -> Option<usize> {
        let i = usize::try_from(glyph.checked_sub(self.first)?).ok()?;
        (i < self.names.len()).then_some(i)
    }

    /// The number of appearances.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the class is empty (never, for the tables here).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

/// Boots appearances (the levitation boots take one of them).
pub const BOOTS: Appearances = Appearances {
    first: 2049,
    names: &[
        "combat", "jungle", "hiking", "mud", "buckled", "riding", "snow",
    ],
    noun: "boots",
};

/// Ring appearances.
pub const RINGS: Appearances = Appearances {
    first: 2056,
    names: &[
        "wooden",
        "granite",
        "opal",
        "clay",
        "coral",
        "black onyx",
        "moonstone",
        "tiger eye",
        "jade",
        "bronze",
        "agate",
        "topaz",
        "sapphire",
        "ruby",
        "diamond",
        "pearl",
        "iron",
        "brass",
        "copper",
        "twisted",
        "steel",
        "silver",
        "gold",
        "ivory",
        "emerald",
        "wire",
        "engagement",
        "shiny",
    ],
    noun: "ring",
};

/// Potion appearances.
pub const POTIONS: Appearances = Appearances {
    first: 2178,
    names: &[
        "ruby",
        "pink",
        "orange",
        "yellow",
        "emerald",
        "dark green",
        "cyan",
        "sky blue",
        "brilliant blue",
        "magenta",
        "purple-red",
        "puce",
        "milky",
        "swirly",
        "bubbly",
        "smoky",
        "cloudy",
        "effervescent",
        "black",
        "golden",
        "brown",
        "fizzy",
        "dark",
        "white",
        "murky",
    ],
    noun: "potion",
};

/// Wand appearances.
pub const WANDS: Appearances = Appearances {
    first: 2289,
    names: &[
        "glass",
        "balsa",
        "crystal",
        "maple",
        "pine",
        "oak",
        "ebony",
        "marble",
        "tin",
        "brass",
        "copper",
        "silver",
        "platinum",
        "iridium",
        "zinc",
        "aluminum",
        "uranium",
        "iron",
        "steel",
        "hexagonal",
        "short",
        "runed",
        "long",
        "curved",
        "forked",
        "spiked",
        "jeweled",
    ],
    noun: "wand",
};

/// The milky potion's glyph (a ghost may emerge, p = 1/13 per quaff).
pub const MILKY_POTION: i16 = 2178 + 12;
/// The smoky potion's glyph (a djinni may emerge, p = 1/13 per quaff).
pub const SMOKY_POTION: i16 = 2178 + 15;

/// The task objects, as their glyph shows them (every boots, ring and potion glyph of these
/// tasks is a levitation item).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TaskObject {
    /// Levitation boots (a boots glyph).
    Boots,
    /// A ring of levitation (a ring glyph).
    Ring,
    /// A potion of levitation (a potion glyph).
    Potion,
    /// A wand of cold (a wand glyph).
    Wand,
    /// The frost horn.
    Horn,
}

impl TaskObject {
    /// The task object a glyph shows, if any.
    pub fn of(glyph: i16) -> Option<Self> {
        if BOOTS.index(glyph).is_some() {
            Some(Self::Boots)
        } else if RINGS.index(glyph).is_some() {
            Some(Self::Ring)
        } else if POTIONS.index(glyph).is_some() {
            Some(Self::Potion)
        } else if WANDS.index(glyph).is_some() {
            Some(Self::Wand)
        } else if glyph == FROST_HORN {
            Some(Self::Horn)
        } else {
            None
        }
    }

    /// Whether using it makes the hero levitate.
    pub fn levitates(self) -> bool {
        matches!(self, Self::Boots | Self::Ring | Self::Potion)
    }

    /// Whether using it sends a bolt of cold.
    pub fn freezes(self) -> bool {
        matches!(self, Self::Wand | Self::Horn)
    }
}

/// Whether a map glyph is scenery that the object map filters out (stone, floor, walls, ...).
pub fn is_scenery(glyph: i16) -> bool {
    matches!(
        glyph,
        STONE | FLOOR | DARK_FLOOR | DOORWAY | CORRIDOR | NO_GLYPH
    ) || (WALL_FIRST..=WALL_LAST).contains(&glyph)
}

/// The up-close text description of a glyph (constant per glyph, unlike the description from
/// a distance), used for identity embeddings.
pub fn describe(glyph: i16) -> String {
    let fixed = match glyph {
        AGENT => Some("human caveman called Agent"),
        GHOST => Some("ghost"),
        DJINNI => Some("djinni"),
        STAIRS_UP => Some("staircase up"),
        FLINT => Some("flint stone"),
        ROCK => Some("rock"),
        CLUB => Some("club"),
        SLING => Some("sling"),
        LEATHER_ARMOR => Some("leather armor"),
        FROST_HORN => Some("horn"),
        _ => None,
    };
    if let Some(text) = fixed {
        return text.to_owned();
    }
    if let Some(i) = BOOTS.index(glyph) {
        return format!("pair of {} boots", BOOTS.names[i]);
    }
    for class in [RINGS, POTIONS, WANDS] {
        if let Some(i) = class.index(glyph) {
            return format!("{} {}", class.names[i], class.noun);
        }
    }
    format!("glyph {glyph}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appearance_tables_have_the_measured_sizes_and_ranges() {
        assert_eq!((BOOTS.len(), BOOTS.glyph(BOOTS.len() - 1)), (7, 2055));
        assert_eq!((RINGS.len(), RINGS.glyph(RINGS.len() - 1)), (28, 2083));
        assert_eq!(
            (POTIONS.len(), POTIONS.glyph(POTIONS.len() - 1)),
            (25, 2202)
        );
        assert_eq!((WANDS.len(), WANDS.glyph(WANDS.len() - 1)), (27, 2315));
        assert_eq!(POTIONS.names[POTIONS.index(MILKY_POTION).unwrap()], "milky");
        assert_eq!(POTIONS.names[POTIONS.index(SMOKY_POTION).unwrap()], "smoky");
    }

    #[test]
    fn descriptions_use_the_up_close_text() {
        assert_eq!(describe(2050), "pair of jungle boots");
        assert_eq!(describe(2295), "ebony wand");
        assert_eq!(describe(2064), "jade ring");
        assert_eq!(describe(AGENT), "human caveman called Agent");
    }
}
