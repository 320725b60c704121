//! Goals: predicates over abstract states (r_goal of paper §3.3).

use serde::{Deserialize, Serialize};

use crate::{AbstractState, Attribute, Identity, Item};

/// A goal predicate over abstract states: r_goal(X) = 1 exactly when `is_reached(X)`.
///
/// Goals are data so that a task registry or a config file can name them. Identities are
/// optional in [`Goal::Has`] because in MiniHack the goal object's identity (its glyph) is
/// re-drawn every episode: "some item is used" is the Freeze goal.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    /// Some item with this attribute, and with this identity when one is given.
    Has {
        /// The identity the item must have; `None` accepts any identity.
        identity: Option<Identity>,
        /// The attribute the item must have.
        attribute: Attribute,
    },
    /// Every sub-goal holds.
    All(Vec<Goal>),
    /// At least one sub-goal holds.
    Any(Vec<Goal>),
    /// The sub-goal does not hold.
    Not(Box<Goal>),
}

impl Goal {
    /// "Some item has `attribute`."
    pub fn any_with(attribute: Attribute) -> Self {
        Goal::Has {
            identity: None,
            attribute,
        }
    }

    /// "The state holds `item`."
    pub fn item(item: Item) -> Self {
        Goal::Has {
            identity: Some(item.identity),
            attribute: item.attribute,
        }
    }

    /// Whether `state` satisfies the goal.
    pub fn is_reached(&self, state: &AbstractState) -> bool {
        match self {
            Goal::Has {
                identity: Some(id),
                attribute,
            } => state.contains(Item::new(*id, *attribute)),
            Goal::Has {
                identity: None,
                attribute,
            } => state.items().iter().any(|x| x.attribute == *attribute),
            Goal::All(goals) => goals.iter().all(|g| g.is_reached(state)),
            Goal::Any(goals) => goals.iter().any(|g| g.is_reached(state)),
            Goal::Not(goal) => !goal.is_reached(state),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goals_combine_like_boolean_formulas() {
        let used = Attribute(4);
        let lev = Item::new(Identity(329), Attribute(3));
        let x = AbstractState::new([lev, Item::new(Identity(2300), used)]);
        assert!(Goal::any_with(used).is_reached(&x));
        assert!(Goal::All(vec![Goal::item(lev), Goal::any_with(used)]).is_reached(&x));
        assert!(!Goal::item(Item::new(Identity(329), Attribute(0))).is_reached(&x));
        assert!(Goal::Not(Box::new(Goal::any_with(Attribute(5)))).is_reached(&x));
        assert!(!Goal::Any(vec![]).is_reached(&x));
    }

    #[test]
    fn goals_read_from_toml() {
        let g: Goal = toml::from_str("has = { attribute = 4 }").unwrap();
        assert_eq!(g, Goal::any_with(Attribute(4)));
        let g: Goal =
            toml::from_str("all = [{ has = { identity = 329, attribute = 3 } }]").unwrap();
        assert_eq!(
            g,
            Goal::All(vec![Goal::item(Item::new(Identity(329), Attribute(3)))])
        );
    }
}
