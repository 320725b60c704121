//! Identity and attribute embeddings: the vectors a world model sees for each item.
//!
//! The paper (App. "Embeddings", MiniHack; and the crafting appendix) embeds an item
//! x = (α, ξ) as a 600-d vector: the identity α is the mean of the 300-d GloVe vectors of the
//! words of its text description, stop words removed; the attribute ξ is a one-hot vector over
//! the attribute vocabulary, repeated to fill the same 300 dimensions (6 attributes × 50), so
//! that identity and attribute take equal shares of the input.
//!
//! - [`IdentityEmbedder`] turns a description ([`ObjectMap::describe`](crate::ObjectMap::describe))
//!   into a vector. [`tokenize`] does the shared pre-processing ([`STOP_WORDS`]).
//! - [`HashedTextEmbedder`] is the deterministic default, needing no data files: fixed random
//!   Gaussian vectors per word and per character 3-gram, so descriptions that share words or
//!   spellings land near each other ("oak wand" near "ebony wand").
//! - [`GloveVectors`] reads a GloVe text file (e.g. `glove.6B.300d.txt`) and [`GloveEmbedder`]
//!   embeds as the paper does, falling back to the hashed embedding for descriptions with no
//!   word in the vocabulary.
//! - [`attribute_one_hot`] and [`item_features`] build the attribute part and the full item
//!   vector.
//!
//! Every function here is deterministic: the same input gives bit-identical output on every
//! IEEE-754 platform (no platform `libm` calls, no hash-map iteration, no thread-local RNG).
//!
//! ```
//! use mead_abstraction::Attribute;
//! use mead_abstraction::embedding::{
//!     GloveEmbedder, GloveVectors, HashedTextEmbedder, IdentityEmbedder, item_features, tokenize,
//! };
//!
//! assert_eq!(tokenize("pair of Jungle Boots"), ["jungle", "boots"]);
//!
//! // The default: no data files needed; RMS of the components is 1.
//! let hashed = HashedTextEmbedder::new(300);
//! let wand = hashed.embed("oak wand");
//! assert_eq!(wand.len(), 300);
//! assert_eq!(wand, hashed.embed("oak wand"));
//!
//! // Identity (300) followed by the attribute one-hot over 6 attributes, repeated 50 times.
//! let x = item_features(&wand, Attribute(2), 6);
//! assert_eq!(x.len(), 600);
//! assert_eq!(x[300..306], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
//!
//! // GloVe, here from an in-memory two-word file of dimension 2.
//! let glove = GloveVectors::from_reader(&b"oak 1 0\nwand 0 1\n"[..], "tiny.txt")?;
//! let embedder = GloveEmbedder::new(glove);
//! assert_eq!(embedder.embed("an oak wand"), [0.5, 0.5]);
//! # Ok::<(), mead_abstraction::embedding::EmbeddingError>(())
//! ```

mod glove;
mod normal;
mod text;

use std::sync::Arc;

use crate::Attribute;

pub use glove::{EmbeddingError, GloveEmbedder, GloveVectors};
pub use text::{HashedTextEmbedder, STOP_WORDS, embedding_tokens, tokenize, vocabulary};

/// The identity (and attribute) width the paper uses: 300, GloVe 6B's largest dimension.
pub const PAPER_DIM: usize = 300;

/// Turns an identity's text description into a fixed-width vector.
///
/// Implementations are immutable lookups, so the trait requires `Send + Sync`: one embedder
/// (or a `Box<dyn IdentityEmbedder>` / `Arc<dyn IdentityEmbedder>`) can serve many threads.
pub trait IdentityEmbedder: Send + Sync {
    /// The length of every vector [`embed`](Self::embed) returns.
    fn dim(&self) -> usize;

    /// The embedding of `description` (e.g. "ebony wand"); always [`dim`](Self::dim) long.
    fn embed(&self, description: &str) -> Vec<f32>;
}

impl<T: IdentityEmbedder + ?Sized> IdentityEmbedder for &T {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn embed(&self, description: &str) -> Vec<f32> {
        (**self).embed(description)
    }
}

impl<T: IdentityEmbedder + ?Sized> IdentityEmbedder for Box<T> {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn embed(&self, description: &str) -> Vec<f32> {
        (**self).embed(description)
    }
}

impl<T: IdentityEmbedder + ?Sized> IdentityEmbedder for Arc<T> {
    fn dim(&self) -> usize {
        (**self).dim()
    }

    fn embed(&self, description: &str) -> Vec<f32> {
        (**self).embed(description)
    }
}

/// The attribute one-hot repeated to fill `width`: component `j` is 1.0 iff
/// `j % num_attributes == attribute.0`, else 0.0.
///
/// With the paper's 6 attributes and width 300 the one-hot is repeated 50 times. When
/// `num_attributes` does not divide `width` the last repetition is truncated (so an attribute
/// whose index is ≥ `width` gets all zeros).
///
/// # Panics
///
/// If `num_attributes` is 0 or `attribute.0 >= num_attributes`: both are programmer errors (the
/// attribute is not in the vocabulary), never data errors.
pub fn attribute_one_hot(attribute: Attribute, num_attributes: usize, width: usize) -> Vec<f32> {
    assert!(
        num_attributes > 0,
        "attribute_one_hot needs at least one attribute"
    );
    let index = usize::from(attribute.0);
    assert!(
        index < num_attributes,
        "attribute {attribute} is outside a vocabulary of {num_attributes} attributes"
    );
    (0..width)
        .map(|j| {
            if j % num_attributes == index {
                1.0
            } else {
                0.0
            }
        })
        .collect()
}

/// The paper's item vector: `identity` followed by the attribute one-hot of the same width
/// ([`attribute_one_hot`]), so 300 + 300 = 600 components for 300-d identities.
///
/// # Panics
///
/// As [`attribute_one_hot`]: if `num_attributes` is 0 or `attribute.0 >= num_attributes`.
pub fn item_features(identity: &[f32], attribute: Attribute, num_attributes: usize) -> Vec<f32> {
    let mut features = Vec::with_capacity(2 * identity.len());
    features.extend_from_slice(identity);
    features.extend(attribute_one_hot(attribute, num_attributes, identity.len()));
    features
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_attributes_repeat_fifty_times_to_fill_three_hundred() {
        let v = attribute_one_hot(Attribute(4), 6, PAPER_DIM);
        assert_eq!(v.len(), 300);
        assert_eq!(v.iter().filter(|&&x| x == 1.0).count(), 50);
        for (j, &x) in v.iter().enumerate() {
            assert_eq!(x, if j % 6 == 4 { 1.0 } else { 0.0 }, "component {j}");
        }
    }

    #[test]
    fn a_width_the_attributes_do_not_divide_truncates_the_last_repetition() {
        assert_eq!(
            attribute_one_hot(Attribute(1), 3, 7),
            [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0]
        );
        assert_eq!(attribute_one_hot(Attribute(5), 6, 4), [0.0; 4]);
        assert!(attribute_one_hot(Attribute(0), 6, 0).is_empty());
    }

    #[test]
    #[should_panic(expected = "at least one attribute")]
    fn zero_attributes_is_a_programmer_error() {
        let _ = attribute_one_hot(Attribute(0), 0, 10);
    }

    #[test]
    #[should_panic(expected = "outside a vocabulary of 6")]
    fn an_attribute_outside_the_vocabulary_is_a_programmer_error() {
        let _ = item_features(&[0.5; 6], Attribute(6), 6);
    }

    #[test]
    fn item_features_are_the_identity_then_an_attribute_block_of_equal_width() {
        let identity = HashedTextEmbedder::new(PAPER_DIM).embed("ebony wand");
        let x = item_features(&identity, Attribute(0), 6);
        assert_eq!(x.len(), 600);
        assert_eq!(x[..300], identity[..]);
        assert_eq!(x[300..], attribute_one_hot(Attribute(0), 6, 300)[..]);
    }

    #[test]
    fn embedders_work_through_references_boxes_and_arcs() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<HashedTextEmbedder>();
        assert_send_sync::<GloveEmbedder>();
        assert_send_sync::<Box<dyn IdentityEmbedder>>();

        let hashed = HashedTextEmbedder::new(16);
        let expected = hashed.embed("jade ring");
        let boxed: Box<dyn IdentityEmbedder> = Box::new(hashed.clone());
        let shared: Arc<dyn IdentityEmbedder> = Arc::new(hashed.clone());
        let by_ref: &dyn IdentityEmbedder = &hashed;
        for embedder in [&boxed as &dyn IdentityEmbedder, &shared, &by_ref] {
            assert_eq!(embedder.dim(), 16);
            assert_eq!(embedder.embed("jade ring"), expected);
        }
    }
}
