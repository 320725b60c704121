//! Episode generation: the hero, the starting inventory and the task's objects
//! (`docs/minihack-game.md`, "Common setup", "Tasks" and "Glyphs and appearances").

use mead_abstraction::rng::{ComponentRng, below};

use super::bolt::Chance;
use super::objects::{Kind, Obj, Worn};
use crate::minihack::glyphs;
use crate::minihack::task::Task;

/// Measured histograms (1000 seeded resets of the real game): value, count.
const FLINT_COUNTS: &[(u32, u32)] = &[
    (10, 13),
    (11, 38),
    (12, 62),
    (13, 67),
    (14, 73),
    (15, 85),
    (16, 60),
    (17, 96),
    (18, 71),
    (19, 88),
    (20, 84),
    (21, 74),
    (22, 65),
    (23, 58),
    (24, 30),
    (25, 24),
    (26, 8),
    (27, 3),
    (28, 1),
];
/// Raw strength (`blstats[3]`, 18/xx = 18 + xx).
const STR125: &[(u32, u32)] = &[
    (12, 2),
    (13, 1),
    (14, 14),
    (15, 30),
    (16, 52),
    (17, 88),
    (18, 137),
    (19, 180),
    (20, 166),
    (21, 111),
    (22, 101),
    (23, 63),
    (24, 35),
    (25, 12),
    (26, 6),
    (27, 1),
    (28, 1),
];
const DEX: &[(u32, u32)] = &[
    (8, 7),
    (9, 35),
    (10, 63),
    (11, 109),
    (12, 170),
    (13, 175),
    (14, 155),
    (15, 128),
    (16, 77),
    (17, 44),
    (18, 37),
];
const CON: &[(u32, u32)] = &[
    (10, 3),
    (11, 4),
    (12, 18),
    (13, 37),
    (14, 75),
    (15, 106),
    (16, 155),
    (17, 154),
    (18, 448),
];
const INT: &[(u32, u32)] = &[
    (5, 2),
    (6, 3),
    (7, 169),
    (8, 277),
    (9, 275),
    (10, 159),
    (11, 74),
    (12, 26),
    (13, 10),
    (14, 4),
    (17, 1),
];
const WIS: &[(u32, u32)] = &[
    (5, 1),
    (6, 3),
    (7, 100),
    (8, 230),
    (9, 261),
    (10, 210),
    (11, 117),
    (12, 49),
    (13, 21),
    (14, 7),
    (15, 1),
];
const CHA: &[(u32, u32)] = &[
    (4, 2),
    (5, 1),
    (6, 151),
    (7, 305),
    (8, 265),
    (9, 161),
    (10, 76),
    (11, 24),
    (12, 10),
    (13, 3),
    (14, 1),
    (15, 1),
];

/// Measured per-mille chance that a starting item is blessed: club, sling, leather armor.
const BLESSED_PER_MILLE: [u32; 3] = [97, 77, 75];

fn sample(rng: &mut ComponentRng, table: &[(u32, u32)]) -> u32 {
    let total: u32 = table.iter().map(|(_, n)| n).sum();
    let mut r = below(rng, total);
    for &(v, n) in table {
        if r < n {
            return v;
        }
        r -= n;
    }
    unreachable!("r < total")
}

/// The hero's attributes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Attributes {
    pub str125: i32,
    pub dex: i32,
    pub con: i32,
    pub int: i32,
    pub wis: i32,
    pub cha: i32,
}

impl Attributes {
    /// `ACURRSTR`: displayed strength 3..25.
    pub(crate) fn str25(&self) -> i32 {
        let s = self.str125;
        if s <= 18 {
            s
        } else if s <= 121 {
            19 + s / 50
        } else {
            s.min(125) - 100
        }
    }
}

/// Everything random about a fresh episode.
#[derive(Clone, Debug)]
pub(crate) struct Spawn {
    pub hero: (i32, i32),
    pub attributes: Attributes,
    pub inventory: Vec<Obj>,
    /// Task objects with their room cell.
    pub objects: Vec<((i32, i32), Obj)>,
}

fn task_object(kind: Kind, glyph: i16, rng: &mut ComponentRng) -> Obj {
    let mut obj = Obj::new(kind, glyph);
    obj.blessed = true;
    if kind.is_freeze_item() {
        obj.spe = 4 + rng.rn2(5) as i32; // rn1(5, 4)
    } else if kind == Kind::LevitationBoots {
        // mksobj: levitation boots are usually made cursed with a negative enchantment
        // (the des file's "blessed" then lifts the curse but keeps the enchantment).
        obj.spe = if rng.rn2(10) != 0 {
            -rne3(rng)
        } else if rng.rn2(10) == 0 {
            rne3(rng)
        } else {
            0
        };
    }
    obj
}

/// `rne(3)` at experience level 1: 1 + the number of further 1-in-3 successes, at most 5.
fn rne3(rng: &mut ComponentRng) -> i32 {
    let mut n = 1;
    while n < 5 && rng.rn2(3) == 0 {
        n += 1;
    }
    n
}

/// Draws the episode's appearances: one glyph per object type.
struct Appearance {
    boots: i16,
    ring: i16,
    potion: i16,
    wand: i16,
}

impl Appearance {
    fn draw(rng: &mut ComponentRng) -> Self {
        let pick = |rng: &mut ComponentRng, class: glyphs::Appearances| {
            class.glyph(below(rng, class.len() as u32) as usize)
        };
        Self {
            boots: pick(rng, glyphs::BOOTS),
            ring: pick(rng, glyphs::RINGS),
            potion: pick(rng, glyphs::POTIONS),
            wand: pick(rng, glyphs::WANDS),
        }
    }

    fn glyph(&self, kind: Kind) -> i16 {
        match kind {
            Kind::LevitationBoots => self.boots,
            Kind::RingOfLevitation => self.ring,
            Kind::PotionOfLevitation => self.potion,
            Kind::WandOfCold => self.wand,
            Kind::FrostHorn => glyphs::FROST_HORN,
            _ => unreachable!("not a task object"),
        }
    }
}

fn starting_inventory(rng: &mut ComponentRng) -> Vec<Obj> {
    let mut club = Obj::new(Kind::Club, glyphs::CLUB);
    club.spe = 1;
    club.spe_known = true;
    club.worn = Worn::Wielded;
    let mut sling = Obj::new(Kind::Sling, glyphs::SLING);
    sling.spe = 2;
    sling.spe_known = true;
    sling.worn = Worn::AlternateWeapon;
    let mut flint = Obj::new(Kind::Flint, glyphs::FLINT);
    flint.quan = sample(rng, FLINT_COUNTS);
    flint.worn = Worn::Quivered;
    let mut rocks = Obj::new(Kind::Rock, glyphs::ROCK);
    rocks.quan = (0..3).map(|_| 6 + rng.rn2(6)).sum(); // three stacks of rn1(6, 6)
    let mut armor = Obj::new(Kind::LeatherArmor, glyphs::LEATHER_ARMOR);
    armor.spe_known = true;
    armor.worn = Worn::BodyArmor;
    for (obj, per_mille) in [&mut club, &mut sling, &mut armor]
        .into_iter()
        .zip(BLESSED_PER_MILLE)
    {
        obj.blessed = below(rng, 1000) < per_mille;
    }
    let mut inv = vec![club, sling, flint, rocks, armor];
    for (obj, letter) in inv.iter_mut().zip(b'a'..) {
        obj.invlet = letter;
    }
    inv
}

/// An explicit start: where everything is, for replaying a real-game episode step by step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scenario {
    /// The hero's (x, y); the up staircase is under it.
    pub hero: (i32, i32),
    /// Raw strength (`blstats[3]`).
    pub str125: i32,
    /// Flint stones in the quiver (letter c).
    pub flint: u32,
    /// Rocks (letter d).
    pub rocks: u32,
    /// Whether the club, the sling and the leather armor are blessed.
    pub blessed: [bool; 3],
    /// The task objects: (x, y) and glyph. Freeze items get `charges`.
    pub objects: Vec<((i32, i32), i16)>,
    /// Charges of the wands and horns.
    pub charges: i32,
}

/// The object kind a task-object glyph shows.
fn kind_of_glyph(glyph: i16) -> Option<Kind> {
    Some(match glyphs::TaskObject::of(glyph)? {
        glyphs::TaskObject::Boots => Kind::LevitationBoots,
        glyphs::TaskObject::Ring => Kind::RingOfLevitation,
        glyphs::TaskObject::Potion => Kind::PotionOfLevitation,
        glyphs::TaskObject::Wand => Kind::WandOfCold,
        glyphs::TaskObject::Horn => Kind::FrostHorn,
    })
}

/// The spawn of a [`Scenario`]; `None` when an object glyph is not a task object.
pub(crate) fn from_scenario(scenario: &Scenario, rng: &mut ComponentRng) -> Option<Spawn> {
    let mut inventory = starting_inventory(rng);
    inventory[2].quan = scenario.flint;
    inventory[3].quan = scenario.rocks;
    for (i, blessed) in [0, 1, 4].into_iter().zip(scenario.blessed) {
        inventory[i].blessed = blessed;
    }
    let mut objects = Vec::new();
    for &(pos, glyph) in &scenario.objects {
        let kind = kind_of_glyph(glyph)?;
        let mut obj = task_object(kind, glyph, rng);
        if kind.is_freeze_item() {
            obj.spe = scenario.charges;
        }
        objects.push((pos, obj));
    }
    Some(Spawn {
        hero: scenario.hero,
        attributes: Attributes {
            str125: scenario.str125,
            dex: 13,
            con: 16,
            int: 8,
            wis: 9,
            cha: 7,
        },
        inventory,
        objects,
    })
}

/// Draws a fresh episode of `task`.
pub(crate) fn spawn(task: Task, rng: &mut ComponentRng) -> Spawn {
    let room = task.room();
    let cells = room.cells() as u32;
    let look = Appearance::draw(rng);
    let attributes = Attributes {
        str125: sample(rng, STR125) as i32,
        dex: sample(rng, DEX) as i32,
        con: sample(rng, CON) as i32,
        int: sample(rng, INT) as i32,
        wis: sample(rng, WIS) as i32,
        cha: sample(rng, CHA) as i32,
    };
    let inventory = starting_inventory(rng);
    let mut objects = Vec::new();
    let mut place_random = |kind: Kind, rng: &mut ComponentRng| {
        let at = room.pos(below(rng, cells) as usize);
        let obj = task_object(kind, look.glyph(kind), rng);
        objects.push((at, obj));
    };
    match task {
        Task::LevitateBoots => place_random(Kind::LevitationBoots, rng),
        Task::LevitatePotion => place_random(Kind::PotionOfLevitation, rng),
        Task::LevitateRing => place_random(Kind::RingOfLevitation, rng),
        Task::FreezeHorn => place_random(Kind::FrostHorn, rng),
        Task::FreezeWand => place_random(Kind::WandOfCold, rng),
        Task::FreezeRandom => {
            let kind = if rng.rn2(2) == 0 {
                Kind::WandOfCold
            } else {
                Kind::FrostHorn
            };
            place_random(kind, rng);
        }
        Task::Sandbox | Task::LevitateFreeze => {
            // `SHUFFLE: $place` over all cells, then objects on distinct cells.
            let mut place: Vec<usize> = (0..room.cells()).collect();
            for i in (1..place.len()).rev() {
                let j = below(rng, i as u32 + 1) as usize;
                place.swap(i, j);
            }
            let mut put = |slot: usize, kind: Kind, rng: &mut ComponentRng| {
                let obj = task_object(kind, look.glyph(kind), rng);
                objects.push((room.pos(place[slot]), obj));
            };
            if task == Task::Sandbox {
                let kinds = [
                    Kind::LevitationBoots,
                    Kind::RingOfLevitation,
                    Kind::PotionOfLevitation,
                    Kind::FrostHorn,
                    Kind::WandOfCold,
                ];
                for (k, kind) in kinds.into_iter().enumerate() {
                    if rng.rn2(100) < 50 {
                        put(2 * k, kind, rng);
                        if rng.rn2(100) < 50 {
                            put(2 * k + 1, kind, rng);
                        }
                    }
                }
            } else {
                let freeze = if rng.rn2(100) < 50 {
                    Kind::WandOfCold
                } else {
                    Kind::FrostHorn
                };
                put(0, freeze, rng);
                let levitation = if rng.rn2(100) < 33 {
                    Kind::PotionOfLevitation
                } else if rng.rn2(100) < 50 {
                    Kind::RingOfLevitation
                } else {
                    Kind::LevitationBoots
                };
                put(1, levitation, rng);
            }
        }
    }
    let hero = room.pos(below(rng, cells) as usize);
    Spawn {
        hero,
        attributes,
        inventory,
        objects,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::rng::component_rng;

    #[test]
    fn strength_maps_like_acurrstr() {
        let a = |s| Attributes {
            str125: s,
            dex: 0,
            con: 0,
            int: 0,
            wis: 0,
            cha: 0,
        };
        assert_eq!(a(17).str25(), 17);
        assert_eq!(a(19).str25(), 19);
        assert_eq!(a(28).str25(), 19);
        assert_eq!(a(68).str25(), 20);
    }

    #[test]
    fn sandbox_objects_never_share_a_cell() {
        let mut rng = component_rng(3, "test");
        for _ in 0..500 {
            let s = spawn(Task::Sandbox, &mut rng);
            let mut cells: Vec<_> = s.objects.iter().map(|(p, _)| *p).collect();
            cells.sort_unstable();
            cells.dedup();
            assert_eq!(cells.len(), s.objects.len());
        }
    }

    #[test]
    fn starting_inventory_has_the_measured_ranges() {
        let mut rng = component_rng(4, "test");
        for _ in 0..500 {
            let s = spawn(Task::FreezeWand, &mut rng);
            assert!((10..=28).contains(&s.inventory[2].quan));
            assert!((18..=33).contains(&s.inventory[3].quan));
            let wand = &s.objects[0].1;
            assert!((4..=8).contains(&wand.spe));
        }
    }
}
