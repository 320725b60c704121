//! The vocabulary: every (identity, attribute) pair the model has met, one row each.

use std::collections::HashMap;

use mead_abstraction::embedding::item_features;
use mead_abstraction::{Attribute, Behaviour, Identity, IdentityEmbedder, Item, TransitionStats};
use serde::{Deserialize, Serialize};

use crate::{IdentityEmbeddingKind, WorldModelError};

/// The growing table of (identity, attribute) pairs → row index.
///
/// Identities are numbered in first-seen order, and each identity brings one row for *every*
/// attribute of the vocabulary, so row = identity index × `num_attributes` + attribute: a
/// behaviour's target attribute always has a row, even if no item ever had it. A row's input
/// vector is the identity embedding followed by the attribute one-hot repeated to the same
/// width ([`item_features`]; the paper's 600-d item vector at width 300). A behaviour
/// b = (α, ξ′) is embedded as the pair (b.item.identity, b.to) ([`behaviour_row`](Self::behaviour_row));
/// a two-item behaviour's query adds its second change's row.
///
/// With [`IdentityEmbeddingKind::FrozenText`] the vocabulary stores each identity's text
/// embedding, computed once from its description. With
/// [`IdentityEmbeddingKind::TrainableRandom`] the identity vectors are model weights, drawn
/// from N(0, 1) at every reset ([`random_identity_vector`](crate::random_identity_vector)), so
/// the vocabulary only numbers the identities.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "VocabularyRecord", into = "VocabularyRecord")]
pub struct Vocabulary {
    num_attributes: usize,
    identity_dim: usize,
    kind: IdentityEmbeddingKind,
    identities: Vec<Identity>,
    index: HashMap<Identity, usize>,
    /// `identities.len() × identity_dim` text embeddings (frozen-text kind only).
    vectors: Vec<f32>,
}

impl Vocabulary {
    /// An empty vocabulary over `num_attributes` attributes and `identity_dim`-wide identities.
    pub fn new(num_attributes: usize, identity_dim: usize, kind: IdentityEmbeddingKind) -> Self {
        Self {
            num_attributes,
            identity_dim,
            kind,
            identities: Vec::new(),
            index: HashMap::new(),
            vectors: Vec::new(),
        }
    }

    /// Adds `identity` (if new) and returns its identity index. For frozen text embeddings the
    /// description `describe(identity)` is embedded by `embedder`, whose dimension must be
    /// `identity_dim`.
    pub fn insert(
        &mut self,
        identity: Identity,
        describe: &dyn Fn(Identity) -> String,
        embedder: &dyn IdentityEmbedder,
    ) -> usize {
        if let Some(&at) = self.index.get(&identity) {
            return at;
        }
        if self.kind == IdentityEmbeddingKind::FrozenText {
            let vector = embedder.embed(&describe(identity));
            assert_eq!(
                vector.len(),
                self.identity_dim,
                "the embedder's dimension must be the vocabulary's identity_dim"
            );
            self.vectors.extend_from_slice(&vector);
        }
        self.identities.push(identity);
        self.index.insert(identity, self.identities.len() - 1);
        self.identities.len() - 1
    }

    /// Adds every identity of `stats` (states and behaviours, in first-seen order) and returns
    /// how many were new. Fails, adding nothing, if an attribute is outside the vocabulary.
    pub fn insert_stats(
        &mut self,
        stats: &TransitionStats,
        describe: &dyn Fn(Identity) -> String,
        embedder: &dyn IdentityEmbedder,
    ) -> Result<usize, WorldModelError> {
        for entry in stats.entries() {
            let attributes = entry.state.items().iter().map(|x| x.attribute);
            let changes = entry
                .behaviour
                .changes()
                .flat_map(|c| [c.item.attribute, c.to]);
            for attribute in attributes.chain(changes) {
                self.check_attribute(attribute)?;
            }
        }
        let before = self.identities.len();
        for entry in stats.entries() {
            for item in entry.state.items() {
                self.insert(item.identity, describe, embedder);
            }
            for change in entry.behaviour.changes() {
                self.insert(change.item.identity, describe, embedder);
            }
        }
        Ok(self.identities.len() - before)
    }

    /// `Ok` iff `attribute` is inside the vocabulary.
    pub fn check_attribute(&self, attribute: Attribute) -> Result<(), WorldModelError> {
        if usize::from(attribute.0) < self.num_attributes {
            Ok(())
        } else {
            Err(WorldModelError::AttributeOutOfRange {
                attribute: attribute.0,
                num_attributes: self.num_attributes,
            })
        }
    }

    /// The identity index of `identity`, if known.
    pub fn identity_index(&self, identity: Identity) -> Option<usize> {
        self.index.get(&identity).copied()
    }

    /// The row of `item`; `None` if its identity is unknown or its attribute out of range.
    pub fn row(&self, item: Item) -> Option<usize> {
        let attribute = usize::from(item.attribute.0);
        if attribute >= self.num_attributes {
            return None;
        }
        self.identity_index(item.identity)
            .map(|at| at * self.num_attributes + attribute)
    }

    /// The row that embeds behaviour b = (α, ξ′): the pair (b.item.identity, b.to) (for a
    /// two-item behaviour, its first change's).
    pub fn behaviour_row(&self, behaviour: &Behaviour) -> Option<usize> {
        self.row(behaviour.target())
    }

    /// The (identity, attribute) pair of `row`.
    ///
    /// # Panics
    ///
    /// If `row >= self.len()`.
    pub fn item(&self, row: usize) -> Item {
        let attribute = u8::try_from(row % self.num_attributes).expect("at most 256 attributes");
        Item::new(
            self.identities[row / self.num_attributes],
            Attribute(attribute),
        )
    }

    /// The number of rows V (identities × attributes).
    pub fn len(&self) -> usize {
        self.identities.len() * self.num_attributes
    }

    /// Whether no identity is known.
    pub fn is_empty(&self) -> bool {
        self.identities.is_empty()
    }

    /// The known identities, in first-seen order (identity index order).
    pub fn identities(&self) -> &[Identity] {
        &self.identities
    }

    /// The number of known identities.
    pub fn num_identities(&self) -> usize {
        self.identities.len()
    }

    /// The size of the attribute vocabulary.
    pub fn num_attributes(&self) -> usize {
        self.num_attributes
    }

    /// The width of an identity embedding.
    pub fn identity_dim(&self) -> usize {
        self.identity_dim
    }

    /// Where identity vectors come from.
    pub fn kind(&self) -> IdentityEmbeddingKind {
        self.kind
    }

    /// The frozen text embedding of the identity with index `index` (frozen-text kind only).
    pub fn text_vector(&self, index: usize) -> Option<&[f32]> {
        let start = index * self.identity_dim;
        self.vectors.get(start..start + self.identity_dim)
    }

    /// The input vector of `row` given its identity's vector: identity ++ attribute block.
    pub fn features(&self, row: usize, identity_vector: &[f32]) -> Vec<f32> {
        item_features(
            identity_vector,
            self.item(row).attribute,
            self.num_attributes,
        )
    }
}

/// The identity vector of an identity the vocabulary does not hold: its text embedding
/// (frozen-text kind), or the N(0, 1) vector it would have started from at weight-init seed
/// `init_seed` (trainable-random kind; `describe` is not called).
pub(crate) fn fresh_identity_vector(
    kind: IdentityEmbeddingKind,
    identity: Identity,
    describe: &dyn Fn(Identity) -> String,
    embedder: &dyn IdentityEmbedder,
    init_seed: u64,
    identity_dim: usize,
) -> Vec<f32> {
    match kind {
        IdentityEmbeddingKind::FrozenText => embedder.embed(&describe(identity)),
        IdentityEmbeddingKind::TrainableRandom => {
            crate::random_identity_vector(init_seed, identity, identity_dim)
        }
    }
}

/// The serialised form of a [`Vocabulary`] (the index is rebuilt on load).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct VocabularyRecord {
    num_attributes: usize,
    identity_dim: usize,
    kind: IdentityEmbeddingKind,
    identities: Vec<Identity>,
    vectors: Vec<f32>,
}

impl From<VocabularyRecord> for Vocabulary {
    fn from(r: VocabularyRecord) -> Self {
        let index = r
            .identities
            .iter()
            .enumerate()
            .map(|(at, &id)| (id, at))
            .collect();
        Self {
            num_attributes: r.num_attributes,
            identity_dim: r.identity_dim,
            kind: r.kind,
            identities: r.identities,
            index,
            vectors: r.vectors,
        }
    }
}

impl From<Vocabulary> for VocabularyRecord {
    fn from(v: Vocabulary) -> Self {
        Self {
            num_attributes: v.num_attributes,
            identity_dim: v.identity_dim,
            kind: v.kind,
            identities: v.identities,
            vectors: v.vectors,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{AbstractState, HashedTextEmbedder};

    fn describe(id: Identity) -> String {
        format!("object {}", id.0)
    }

    #[test]
    fn identities_get_one_row_per_attribute_in_first_seen_order() {
        let embedder = HashedTextEmbedder::new(8);
        let mut v = Vocabulary::new(3, 8, IdentityEmbeddingKind::FrozenText);
        assert_eq!(v.insert(Identity(9), &describe, &embedder), 0);
        assert_eq!(v.insert(Identity(4), &describe, &embedder), 1);
        assert_eq!(v.insert(Identity(9), &describe, &embedder), 0);
        assert_eq!(v.len(), 6);
        let item = Item::new(Identity(4), Attribute(2));
        assert_eq!(v.row(item), Some(5));
        assert_eq!(v.item(5), item);
        assert_eq!(v.row(Item::new(Identity(5), Attribute(0))), None);
        assert_eq!(v.row(Item::new(Identity(4), Attribute(3))), None);
    }

    #[test]
    fn a_behaviour_is_embedded_as_its_identity_with_the_new_attribute() {
        let embedder = HashedTextEmbedder::new(8);
        let mut v = Vocabulary::new(3, 8, IdentityEmbeddingKind::FrozenText);
        v.insert(Identity(1), &describe, &embedder);
        let b = Behaviour::new(Item::new(Identity(1), Attribute(0)), Attribute(2));
        assert_eq!(v.behaviour_row(&b), Some(2));
    }

    #[test]
    fn features_are_the_text_embedding_then_the_repeated_one_hot() {
        let embedder = HashedTextEmbedder::new(6);
        let mut v = Vocabulary::new(3, 6, IdentityEmbeddingKind::FrozenText);
        v.insert(Identity(1), &describe, &embedder);
        let text = v.text_vector(0).unwrap().to_vec();
        assert_eq!(text, embedder.embed("object 1"));
        let x = v.features(1, &text);
        assert_eq!(x[..6], text[..]);
        assert_eq!(x[6..], [0.0, 1.0, 0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn the_random_kind_numbers_identities_without_describing_them() {
        let embedder = HashedTextEmbedder::new(6);
        let mut v = Vocabulary::new(2, 6, IdentityEmbeddingKind::TrainableRandom);
        v.insert(Identity(1), &|_| panic!("not described"), &embedder);
        assert_eq!(v.len(), 2);
        assert_eq!(v.text_vector(0), None);
    }

    #[test]
    fn stats_with_an_attribute_outside_the_vocabulary_are_refused_whole() {
        let embedder = HashedTextEmbedder::new(4);
        let mut v = Vocabulary::new(2, 4, IdentityEmbeddingKind::FrozenText);
        let mut stats = TransitionStats::new();
        let x = AbstractState::new([Item::new(Identity(1), Attribute(0))]);
        stats.record(&x, &Behaviour::new(x.items()[0], Attribute(5)), false);
        let err = v.insert_stats(&stats, &describe, &embedder).unwrap_err();
        assert!(matches!(
            err,
            WorldModelError::AttributeOutOfRange { attribute: 5, .. }
        ));
        assert!(v.is_empty());
    }

    #[test]
    fn serde_round_trip_rebuilds_the_index() {
        let embedder = HashedTextEmbedder::new(4);
        let mut v = Vocabulary::new(2, 4, IdentityEmbeddingKind::FrozenText);
        v.insert(Identity(3), &describe, &embedder);
        v.insert(Identity(1), &describe, &embedder);
        let back: Vocabulary = serde_json::from_str(&serde_json::to_string(&v).unwrap()).unwrap();
        assert_eq!(back, v);
        assert_eq!(back.identity_index(Identity(1)), Some(1));
    }
}
