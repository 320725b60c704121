//! Shared fixtures for the unit tests: a synthetic rule world and small configs.

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, Change, Identity, Item, TransitionStats,
    single_item_behaviours,
};

use crate::AttentionConfig;

pub const IN_WORLD: Attribute = Attribute(0);
pub const IN_INVENTORY: Attribute = Attribute(1);
pub const USED: Attribute = Attribute(2);
pub const NUM_ATTRIBUTES: usize = 3;
pub const PLAYER: Identity = Identity(1);
pub const KEY: Identity = Identity(2);
pub const DOOR: Identity = Identity(3);

/// The object map's descriptions.
pub fn describe(id: Identity) -> String {
    match id.0 {
        1 => "human wizard".into(),
        2 => "skeleton key".into(),
        3 => "wooden door".into(),
        4 => "oak wand".into(),
        5 => "ruby ring".into(),
        6 => "jungle boots".into(),
        n => format!("mystery object {n}"),
    }
}

/// A small, fast configuration for tests.
pub fn small_config() -> AttentionConfig {
    AttentionConfig {
        identity_dim: 16,
        d_hidden: 32,
        d_k: 32,
        learning_rate: 3e-3,
        max_batch: 256,
        min_steps: 200,
        max_steps: 1500,
        plateau_patience: 400,
        ..AttentionConfig::default()
    }
}

/// The rule: picking up works on loose objects other than the door and the player, dropping
/// works on carried objects, and the door can be used iff the key is carried.
pub fn rule(state: &AbstractState, b: &Behaviour) -> bool {
    let id = b.item.identity;
    match b.to {
        IN_INVENTORY => b.item.attribute == IN_WORLD && id != DOOR && id != PLAYER,
        USED => id == DOOR && state.contains(Item::new(KEY, IN_INVENTORY)),
        _ => b.item.attribute == IN_INVENTORY,
    }
}

/// Every state of the rule world (player and door always there; key and three distractors
/// absent, loose or carried), each behaviour recorded once with the rule's outcome.
pub fn rule_stats() -> TransitionStats {
    let mut stats = TransitionStats::new();
    for code in 0..81u32 {
        let mut items = vec![Item::new(PLAYER, IN_WORLD), Item::new(DOOR, IN_WORLD)];
        let mut c = code;
        for id in [2, 4, 5, 6] {
            match c % 3 {
                1 => items.push(Item::new(Identity(id), IN_WORLD)),
                2 => items.push(Item::new(Identity(id), IN_INVENTORY)),
                _ => {}
            }
            c /= 3;
        }
        let x = AbstractState::new(items);
        for b in single_item_behaviours(&x, NUM_ATTRIBUTES) {
            stats.record(&x, &b, rule(&x, &b));
        }
    }
    stats
}

/// Random states over identities `ids` (with duplicates, lengths 0..=max_len) and a random
/// behaviour on identities `ids` for each.
pub fn random_pairs(
    seed: u64,
    count: usize,
    ids: &[u32],
    max_len: u32,
) -> Vec<(AbstractState, Behaviour)> {
    let mut rng = component_rng(seed, "test-pairs");
    let n = ids.len() as u32;
    let attrs = NUM_ATTRIBUTES as u32;
    let pick = |rng: &mut _| {
        Item::new(
            Identity(ids[below(rng, n) as usize]),
            Attribute(below(rng, attrs) as u8),
        )
    };
    (0..count)
        .map(|i| {
            let len = if i == 0 {
                0
            } else {
                below(&mut rng, max_len + 1)
            };
            let mut items: Vec<Item> = (0..len).map(|_| pick(&mut rng)).collect();
            if i % 3 == 1 && !items.is_empty() {
                items.push(items[0]); // a duplicate
            }
            let item = pick(&mut rng);
            let to = Attribute(below(&mut rng, attrs) as u8);
            (AbstractState::new(items), Behaviour::new(item, to))
        })
        .collect()
}

/// `pairs` with every other behaviour made two-item: a second change of a random item.
pub fn with_second_changes(
    seed: u64,
    pairs: Vec<(AbstractState, Behaviour)>,
    ids: &[u32],
) -> Vec<(AbstractState, Behaviour)> {
    let mut rng = component_rng(seed, "test-second-changes");
    let n = ids.len() as u32;
    let attrs = NUM_ATTRIBUTES as u32;
    pairs
        .into_iter()
        .enumerate()
        .map(|(i, (x, b))| {
            if i % 2 == 0 {
                return (x, b);
            }
            let item = Item::new(
                Identity(ids[below(&mut rng, n) as usize]),
                Attribute(below(&mut rng, attrs) as u8),
            );
            let to = Attribute(below(&mut rng, attrs) as u8);
            (x, Behaviour::pair(b.first(), Change::new(item, to)))
        })
        .collect()
}

/// Statistics holding `pairs` once each (all failures), to grow a vocabulary.
pub fn stats_of(pairs: &[(AbstractState, Behaviour)]) -> TransitionStats {
    let mut stats = TransitionStats::new();
    for (x, b) in pairs {
        stats.record(x, b, false);
    }
    stats
}

/// The largest absolute difference between two equally long vectors.
pub fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}
