//! Objects of the skill tasks: kinds, inventory text and floor text (NetHack's `doname`).

use std::fmt::Write as _;

use crate::minihack::glyphs::{self, oclass};

/// The object types that occur in the eight tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Kind {
    LevitationBoots,
    RingOfLevitation,
    PotionOfLevitation,
    FrostHorn,
    WandOfCold,
    Club,
    Sling,
    Flint,
    Rock,
    LeatherArmor,
}

impl Kind {
    pub(crate) fn oclass(self) -> u8 {
        match self {
            Kind::LevitationBoots | Kind::LeatherArmor => oclass::ARMOR,
            Kind::RingOfLevitation => oclass::RING,
            Kind::PotionOfLevitation => oclass::POTION,
            Kind::FrostHorn => oclass::TOOL,
            Kind::WandOfCold => oclass::WAND,
            Kind::Club | Kind::Sling => oclass::WEAPON,
            Kind::Flint | Kind::Rock => oclass::GEM,
        }
    }

    /// Whether two objects of this kind can merge into one stack.
    fn stacks(self) -> bool {
        matches!(self, Kind::PotionOfLevitation | Kind::Flint | Kind::Rock)
    }

    /// Whether the B/U/C status is shown (the starting inventory is fully known).
    fn shows_buc(self) -> bool {
        matches!(
            self,
            Kind::Club | Kind::Sling | Kind::Flint | Kind::Rock | Kind::LeatherArmor
        )
    }

    pub(crate) fn is_freeze_item(self) -> bool {
        matches!(self, Kind::FrostHorn | Kind::WandOfCold)
    }
}

/// Where an inventory object is worn or readied.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) enum Worn {
    #[default]
    No,
    Wielded,
    AlternateWeapon,
    Quivered,
    BodyArmor,
    Boots,
    RightRing,
    LeftRing,
}

/// One object (or stack) on the floor or in the inventory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Obj {
    pub kind: Kind,
    pub glyph: i16,
    pub quan: u32,
    pub blessed: bool,
    /// Enchantment (weapons, armour) or charges (wand, horn).
    pub spe: i32,
    /// The remembered inventory letter (NetHack's `invlet`, kept on the floor for `fixinv`).
    pub invlet: u8,
    pub worn: Worn,
    /// The enchantment is known (shown as "+1"); the starting kit and worn armour.
    pub spe_known: bool,
    /// Thrown by the hero (picking it up refills an empty quiver with ammunition).
    pub was_thrown: bool,
}

impl Obj {
    pub(crate) fn new(kind: Kind, glyph: i16) -> Self {
        Self {
            kind,
            glyph,
            quan: 1,
            blessed: false,
            spe: 0,
            invlet: 0,
            worn: Worn::No,
            spe_known: false,
            was_thrown: false,
        }
    }

    /// Whether `other` merges into this stack (same kind and appearance, same B/U/C).
    pub(crate) fn merges_with(&self, other: &Obj) -> bool {
        self.kind.stacks()
            && self.kind == other.kind
            && self.glyph == other.glyph
            && self.blessed == other.blessed
    }

    /// The base name, as `xname` gives it while unidentified or once `identified`.
    fn xname(&self, identified: bool, out: &mut String) {
        let plural = self.quan != 1;
        let s = if plural { "s" } else { "" };
        match self.kind {
            Kind::LevitationBoots => {
                if identified {
                    out.push_str("pair of levitation boots");
                } else {
                    let i = glyphs::BOOTS.index(self.glyph).unwrap_or(0);
                    let _ = write!(out, "pair of {} boots", glyphs::BOOTS.names[i]);
                }
            }
            Kind::RingOfLevitation => {
                if identified {
                    out.push_str("ring of levitation");
                } else {
                    let i = glyphs::RINGS.index(self.glyph).unwrap_or(0);
                    let _ = write!(out, "{} ring", glyphs::RINGS.names[i]);
                }
            }
            Kind::PotionOfLevitation => {
                if identified {
                    let _ = write!(out, "potion{s} of levitation");
                } else {
                    let i = glyphs::POTIONS.index(self.glyph).unwrap_or(0);
                    let _ = write!(out, "{} potion{s}", glyphs::POTIONS.names[i]);
                }
            }
            Kind::FrostHorn => out.push_str(if identified { "frost horn" } else { "horn" }),
            Kind::WandOfCold => {
                if identified {
                    out.push_str("wand of cold");
                } else {
                    let i = glyphs::WANDS.index(self.glyph).unwrap_or(0);
                    let _ = write!(out, "{} wand", glyphs::WANDS.names[i]);
                }
            }
            Kind::Club => out.push_str("club"),
            Kind::Sling => out.push_str("sling"),
            Kind::Flint => out.push_str(if plural {
                "flint stones"
            } else {
                "flint stone"
            }),
            Kind::Rock => out.push_str(if plural { "rocks" } else { "rock" }),
            Kind::LeatherArmor => out.push_str("leather armor"),
        }
    }

    /// NetHack's `doname`: "19 uncursed flint stones (in quiver pouch)", "an ebony wand".
    pub(crate) fn doname(&self, identified: bool, out: &mut String) {
        let start = out.len();
        if self.quan != 1 {
            let _ = write!(out, "{} ", self.quan);
        }
        if self.kind.shows_buc() {
            // implicit_uncursed: "uncursed" is left out where the enchantment is shown,
            // except for armour.
            if self.blessed {
                out.push_str("blessed ");
            } else if !matches!(self.kind, Kind::Club | Kind::Sling) {
                out.push_str("uncursed ");
            }
        }
        if self.spe_known {
            let _ = write!(out, "{:+} ", self.spe);
        }
        self.xname(identified, out);
        out.push_str(match self.worn {
            Worn::No => "",
            Worn::Wielded => " (weapon in hand)",
            Worn::AlternateWeapon => " (alternate weapon; not wielded)",
            Worn::Quivered => self.quiver_suffix(),
            Worn::BodyArmor | Worn::Boots => " (being worn)",
            Worn::RightRing => " (on right hand)",
            Worn::LeftRing => " (on left hand)",
        });
        if self.quan == 1 {
            let article = an(&out[start..]);
            out.insert_str(start, article);
        }
    }

    /// The quiver suffix by class (`doname`): small things "(in quiver pouch)", others
    /// "(at the ready)".
    fn quiver_suffix(&self) -> &'static str {
        match self.kind.oclass() {
            oclass::GEM | oclass::RING | oclass::WAND => " (in quiver pouch)",
            _ => " (at the ready)",
        }
    }

    /// Whether the object is ammunition or a throwing weapon (re-quivered when picked up).
    pub(crate) fn is_missile(&self) -> bool {
        matches!(self.kind, Kind::Flint | Kind::Rock)
    }

    /// `doname` into a new string.
    pub(crate) fn name(&self, identified: bool) -> String {
        let mut s = String::with_capacity(48);
        self.doname(identified, &mut s);
        s
    }
}

/// NetHack's `an()`: "an" before a vowel, except for a few words that sound otherwise.
fn an(word: &str) -> &'static str {
    const EXCEPTIONS: [&str; 5] = ["one-", "eucalyptus", "unicorn", "uranium", "useful"];
    let vowel = word.starts_with(['a', 'e', 'i', 'o', 'u']);
    if vowel && !EXCEPTIONS.iter().any(|e| word.starts_with(e)) {
        "an "
    } else {
        "a "
    }
}

impl Obj {
    /// Whether a thrown object breaks where it lands (`breaktest`): potions, and wands whose
    /// appearance is made of glass (the glass and crystal wands).
    pub(crate) fn breaks_when_thrown(&self) -> bool {
        match self.kind {
            Kind::PotionOfLevitation => true,
            Kind::WandOfCold => glyphs::WANDS
                .index(self.glyph)
                .is_some_and(|i| matches!(glyphs::WANDS.names[i], "glass" | "crystal")),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starting_inventory_reads_like_the_real_game() {
        let mut club = Obj::new(Kind::Club, glyphs::CLUB);
        club.spe = 1;
        club.spe_known = true;
        club.worn = Worn::Wielded;
        assert_eq!(club.name(true), "a +1 club (weapon in hand)");
        club.blessed = true;
        assert_eq!(club.name(true), "a blessed +1 club (weapon in hand)");
        let mut sling = Obj::new(Kind::Sling, glyphs::SLING);
        sling.spe = 2;
        sling.spe_known = true;
        sling.worn = Worn::AlternateWeapon;
        assert_eq!(
            sling.name(true),
            "a +2 sling (alternate weapon; not wielded)"
        );
        let mut flint = Obj::new(Kind::Flint, glyphs::FLINT);
        flint.quan = 17;
        flint.worn = Worn::Quivered;
        assert_eq!(
            flint.name(true),
            "17 uncursed flint stones (in quiver pouch)"
        );
        flint.quan = 1;
        flint.worn = Worn::No;
        assert_eq!(flint.name(true), "an uncursed flint stone");
        let mut armor = Obj::new(Kind::LeatherArmor, glyphs::LEATHER_ARMOR);
        armor.spe_known = true;
        armor.worn = Worn::BodyArmor;
        assert_eq!(
            armor.name(true),
            "an uncursed +0 leather armor (being worn)"
        );
    }

    #[test]
    fn task_objects_show_their_appearance_until_identified() {
        let wand = Obj::new(Kind::WandOfCold, 2295);
        assert_eq!(wand.name(false), "an ebony wand");
        assert_eq!(
            Obj::new(Kind::WandOfCold, 2305).name(false),
            "a uranium wand"
        );
        assert_eq!(wand.name(true), "a wand of cold");
        let mut potions = Obj::new(Kind::PotionOfLevitation, 2194);
        potions.quan = 2;
        assert_eq!(potions.name(false), "2 cloudy potions");
        assert_eq!(
            Obj::new(Kind::FrostHorn, glyphs::FROST_HORN).name(false),
            "a horn"
        );
        let mut boots = Obj::new(Kind::LevitationBoots, 2050);
        assert_eq!(boots.name(false), "a pair of jungle boots");
        boots.spe = -1;
        boots.spe_known = true;
        boots.worn = Worn::Boots;
        assert_eq!(
            boots.name(true),
            "a -1 pair of levitation boots (being worn)"
        );
        let mut wand = Obj::new(Kind::WandOfCold, 2300);
        wand.worn = Worn::Quivered;
        assert_eq!(wand.name(false), "a silver wand (in quiver pouch)");
        let mut horn = Obj::new(Kind::FrostHorn, glyphs::FROST_HORN);
        horn.worn = Worn::Quivered;
        assert_eq!(horn.name(false), "a horn (at the ready)");
    }
}
