//! The input of a learned crafting behaviour policy π(s, b): the game's symbolic encoding
//! seen from the agent, where the behaviour's item lies, and the behaviour.

use std::sync::Arc;

use mead_abstraction::{Behaviour, PolicyInput};

use super::game::{CraftingObs, Pos, SIZE};
use super::map::{AbstractionConfig, item_set, name_of};
use super::obs::SymbolicEncoder;
use super::recipes::NameId;
use super::world::World;

/// The offsets from the agent a column or row can take on the 5 × 5 map: −4 to 4.
const OFFSETS: usize = 2 * SIZE - 1;

/// The egocentric window's cells: every offset in both axes, so the whole map is seen from
/// any cell.
const WINDOW: usize = OFFSETS * OFFSETS;

/// The crafting [`PolicyInput`]: one vector, in this order.
///
/// 1. A 9 × 9 window centred on the agent (every cell of the 5 × 5 map is in it from any
///    cell), per cell: off the map; the [`SymbolicEncoder`]'s cell channels over the task's
///    item set of V items (agent, block, door closed and open, switch off and on, key,
///    corner, one channel per item name); whether it holds the behaviour's item.
/// 2. The column and the row offset from the agent to the first cell that holds the
///    behaviour's item (in `[x][y]` order), each one-hot over −4..4; all zero when the item
///    is not on the map. An MLP reads the direction to walk far faster from these.
/// 3. The symbolic inventory (V counts, each `min(count, 5) / 5`, then whether the key is
///    held) and the episode's goal item (V, one-hot).
/// 4. The behaviour b = (item, new attribute): the item as a one-hot over the item set, its
///    attribute and the new one, each one-hot over the map's attributes.
///
/// MEAD's own observation (the AYH word-vector grid) hides the agent, the walls and the
/// door, which a policy must see to act; and the view is centred on the agent, as a
/// MiniHack policy's crop is, so that "the cell to my left is a wall" is one input. This is
/// our choice; the paper does not list its policy's inputs.
#[derive(Clone, Debug)]
pub struct CraftingPolicyInput {
    symbolic: SymbolicEncoder,
    /// The item set, in the map's order (the behaviour's one-hot).
    items: Vec<NameId>,
    attributes: usize,
}

impl CraftingPolicyInput {
    /// The input for `world` with the item set and attributes of `abstraction`.
    pub fn new(world: &Arc<World>, abstraction: &AbstractionConfig) -> Self {
        let items = item_set(world, abstraction);
        Self {
            symbolic: SymbolicEncoder::new(world, &items),
            items,
            attributes: abstraction.attributes.names().len(),
        }
    }

    /// The item set the behaviour's item is one-hot over.
    pub fn items(&self) -> &[NameId] {
        &self.items
    }

    /// Channels per window cell: off the map, the symbolic cell's, the behaviour's item.
    fn channels(&self) -> usize {
        1 + self.symbolic.channels() + 1
    }
}

impl PolicyInput<CraftingObs> for CraftingPolicyInput {
    fn dim(&self) -> usize {
        let v = self.items.len();
        WINDOW * self.channels() + 2 * OFFSETS + (v + 1) + v + v + 2 * self.attributes
    }

    fn encode(&self, obs: &CraftingObs, behaviour: &Behaviour, out: &mut [f32]) {
        assert_eq!(
            out.len(),
            self.dim(),
            "the policy input buffer has the wrong length"
        );
        out.fill(0.0);
        let v = self.items.len();
        let c = self.channels();
        let (window, rest) = out.split_at_mut(WINDOW * c);
        let (offsets, rest) = rest.split_at_mut(2 * OFFSETS);
        let (inventory, rest) = rest.split_at_mut(v + 1);
        let (goal, rest) = rest.split_at_mut(v);
        let (item, rest) = rest.split_at_mut(v);
        let (from, to) = rest.split_at_mut(self.attributes);
        let name = name_of(behaviour.item.identity);
        // 1. The window, and 2. the offset to the item's first cell: the window runs over
        // x, then y, so its first such cell is the first in `[x][y]` order.
        let agent = obs.agent();
        let reach = SIZE as i32 - 1;
        let on_map = |v: i32| (0..SIZE as i32).contains(&v);
        let mut first = None;
        for (w, chunk) in window.chunks_exact_mut(c).enumerate() {
            let dx = (w / OFFSETS) as i32 - reach;
            let dy = (w % OFFSETS) as i32 - reach;
            let (x, y) = (i32::from(agent.x) + dx, i32::from(agent.y) + dy);
            if !on_map(x) || !on_map(y) {
                chunk[0] = 1.0;
                continue;
            }
            let p = Pos::new(x as u8, y as u8);
            self.symbolic.encode_cell(obs, p, &mut chunk[1..c - 1]);
            if obs.cell(p).object.is_some_and(|o| Some(o.name) == name) {
                chunk[c - 1] = 1.0;
                first.get_or_insert((dx, dy));
            }
        }
        if let Some((dx, dy)) = first {
            offsets[(dx + reach) as usize] = 1.0;
            offsets[OFFSETS + (dy + reach) as usize] = 1.0;
        }
        // 3. The inventory and the goal.
        self.symbolic
            .encode_inventory_and_goal(obs, inventory, goal);
        // 4. The behaviour.
        if let Some(slot) = name.and_then(|n| self.items.iter().position(|&i| i == n)) {
            item[slot] = 1.0;
        }
        let one_hot = |a: mead_abstraction::Attribute| (a.0 as usize).min(self.attributes - 1);
        from[one_hot(behaviour.item.attribute)] = 1.0;
        to[one_hot(behaviour.to)] = 1.0;
    }
}

#[cfg(test)]
mod tests {
    use mead_abstraction::{Env, ObjectMap};

    use super::*;
    use crate::crafting::game::CELLS;
    use crate::crafting::{CraftingEnv, CraftingMap, CraftingTask, attr};

    #[test]
    fn the_encoding_marks_the_behaviours_item_and_its_offset() {
        let task = CraftingTask::TwoSteps;
        let world = task.world();
        let abstraction = task.abstraction(1);
        let mut env = CraftingEnv::new(Arc::clone(&world), task.config());
        let mut map = CraftingMap::new(Arc::clone(&world), &abstraction);
        let input = CraftingPolicyInput::new(&world, &abstraction);
        let (obs, _) = env.reset(5).unwrap();
        let state = map.reset(obs).clone();
        let on_map = state
            .distinct()
            .find(|i| i.attribute == attr::IN_WORLD)
            .expect("some item lies on the map");
        let mut out = vec![f32::NAN; input.dim()];
        input.encode(obs, &Behaviour::new(on_map, attr::IN_INVENTORY), &mut out);
        assert!(out.iter().all(|v| (0.0..=1.0).contains(v)), "no NaN left");
        let c = input.channels();
        let window = &out[..WINDOW * c];
        let centre = &window[(WINDOW / 2) * c..(WINDOW / 2 + 1) * c];
        assert_eq!(centre[1], 1.0, "the agent is at the window's centre");
        let off_map = window.chunks_exact(c).filter(|w| w[0] == 1.0).count();
        assert_eq!(off_map, WINDOW - CELLS, "the map shows whole");
        let name = name_of(on_map.identity).unwrap();
        let marked = window.chunks_exact(c).filter(|w| w[c - 1] == 1.0).count();
        assert_eq!(marked, obs.cells_with(name).count());
        assert!(marked > 0);
        let offsets = &out[WINDOW * c..WINDOW * c + 2 * OFFSETS];
        assert_eq!(offsets.iter().sum::<f32>(), 2.0, "one column, one row");
        let tail = &out[out.len() - input.items().len() - 6..];
        assert_eq!(
            tail.iter().sum::<f32>(),
            3.0,
            "item, attribute, new attribute"
        );
        // An absent item marks no cell and no offset.
        let absent = state
            .distinct()
            .find(|i| i.attribute == attr::ABSENT)
            .expect("the product is absent at the start");
        input.encode(obs, &Behaviour::new(absent, attr::IN_INVENTORY), &mut out);
        let window = &out[..WINDOW * c];
        assert_eq!(
            window.chunks_exact(c).filter(|w| w[c - 1] == 1.0).count(),
            0
        );
        let offsets = &out[WINDOW * c..WINDOW * c + 2 * OFFSETS];
        assert_eq!(offsets.iter().sum::<f32>(), 0.0);
    }
}
