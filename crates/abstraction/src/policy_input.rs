//! The input of a learned behaviour policy π(s, b).

use crate::{Behaviour, Identity};

/// What a learned, goal-conditioned behaviour policy π(s, b) reads (paper App. "Learning Low
/// Level Policies"): the low-level observation s and the behaviour b, as one fixed-size
/// vector of floats.
///
/// An environment family implements it once for its observation type (MiniHack: a glyph crop
/// around the hero, the inventory and the message; crafting: the symbolic grid and the
/// inventory), and the low-level learner trains one network over it for every behaviour.
pub trait PolicyInput<O> {
    /// The length of every encoding.
    fn dim(&self) -> usize;

    /// Writes the encoding of (`obs`, `behaviour`) into `out` (`dim()` long), overwriting it.
    fn encode(&self, obs: &O, behaviour: &Behaviour, out: &mut [f32]);

    /// The group an identity's attempts are pooled in when behaviour learning weighs its
    /// proposals by their success so far: identities the policy cannot tell apart (MiniHack's
    /// shuffled appearances of one kind of object) share a group. By default each identity
    /// is its own group.
    fn identity_group(&self, identity: Identity) -> u32 {
        identity.0
    }
}
