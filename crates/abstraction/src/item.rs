//! Items: an identity paired with an attribute, the atoms of an abstract state.

use std::fmt;

use serde::{Deserialize, Serialize};

/// An item identity α (paper §2.1), e.g. a NetHack glyph id or a crafting object type.
///
/// Identities are opaque numbers; the [`ObjectMap`](crate::ObjectMap) that produced them
/// knows their text description ([`ObjectMap::describe`](crate::ObjectMap::describe)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Identity(pub u32);

/// An item attribute ξ (paper §2.1), an index into the object map's attribute vocabulary
/// ([`ObjectMap::attributes`](crate::ObjectMap::attributes)), e.g. `in_inventory`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Attribute(pub u8);

/// One element x = (α, ξ) of an abstract state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Item {
    /// The item's identity α.
    pub identity: Identity,
    /// The item's attribute ξ.
    pub attribute: Attribute,
}

impl Item {
    /// The item (identity, attribute).
    pub const fn new(identity: Identity, attribute: Attribute) -> Self {
        Self {
            identity,
            attribute,
        }
    }

    /// The same identity with another attribute.
    pub const fn with_attribute(self, attribute: Attribute) -> Self {
        Self::new(self.identity, attribute)
    }
}

impl fmt::Display for Identity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

impl fmt::Display for Attribute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "attr{}", self.0)
    }
}

impl fmt::Display for Item {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {})", self.identity, self.attribute)
    }
}
