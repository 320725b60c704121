//! Description pre-processing and the deterministic hashed text embedder.

use std::collections::BTreeSet;

use super::IdentityEmbedder;
use super::normal::add_standard_normals;
use crate::rng::component_rng;

/// Words [`tokenize`] drops: common English function words, plus the counting and naming words
/// of NetHack descriptions ("pair of jungle boots", "potion called fizzy", "dog named Fido").
///
/// Kept sorted (a test checks), lowercase and free of duplicates. `"s"` is the possessive
/// fragment left when "wizard's" splits at the apostrophe.
pub const STOP_WORDS: &[&str] = &[
    "a", "an", "and", "as", "at", "by", "called", "for", "from", "in", "into", "is", "it", "its",
    "named", "of", "on", "or", "pair", "s", "some", "the", "to", "with",
];

/// The words of `description`: lowercased, split at every non-alphanumeric character (Unicode
/// rules), empty pieces and [`STOP_WORDS`] dropped, in their original order (repeats kept).
///
/// ```
/// use mead_abstraction::embedding::tokenize;
/// assert_eq!(tokenize("Pair of high-heeled BOOTS"), ["high", "heeled", "boots"]);
/// assert!(tokenize("the").is_empty());
/// ```
pub fn tokenize(description: &str) -> Vec<String> {
    description
        .to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|word| !word.is_empty() && STOP_WORDS.binary_search(word).is_err())
        .map(str::to_owned)
        .collect()
}

/// The tokens the embedders actually embed: [`tokenize`]'s words, or, when none is left (the
/// description is empty or all stop words), the whole trimmed lowercase description as a
/// single token, so that distinct descriptions still get distinct vectors.
pub fn embedding_tokens(description: &str) -> Vec<String> {
    let words = tokenize(description);
    if words.is_empty() {
        vec![description.trim().to_lowercase()]
    } else {
        words
    }
}

/// Every token ([`embedding_tokens`]) of `descriptions`: the `keep` set for
/// [`GloveVectors::load_filtered`](super::GloveVectors::load_filtered).
pub fn vocabulary<'a>(descriptions: impl IntoIterator<Item = &'a str>) -> BTreeSet<String> {
    descriptions
        .into_iter()
        .flat_map(embedding_tokens)
        .collect()
}

/// The deterministic default identity embedder: fixed random vectors per word and per
/// character 3-gram, fastText style, with no data files.
///
/// The algorithm, pinned by a golden-value test:
///
/// 1. The description's tokens are [`embedding_tokens`].
/// 2. Each token `t` has a *word vector* `g("word:" + t)` and, for each character 3-gram of
///    `<t>` (boundary markers added: "oak" → "<oa", "oak", "ak>"; 3-grams of characters, not
///    bytes), a *gram vector* `g("3gram:" + gram)`. The prefixes keep a word apart from an
///    equal 3-gram. Here `g(key)` is `dim` i.i.d. standard normals (polar Box–Muller over
///    [`rng::unit`](crate::rng::unit)) from the ChaCha8 stream
///    [`component_rng(seed, key)`](crate::rng::component_rng), i.e. key seed `seed` and stream
///    [`fnv1a64(key)`](crate::rng::fnv1a64).
/// 3. The token's vector is ½·(word vector) + ½·(mean of its gram vectors): the word itself and
///    its spelling weigh equally. (Only the empty token has no 3-gram; it is its word vector.)
/// 4. The description's vector is the mean of its tokens' vectors (repeats count); with a
///    [head weight](Self::with_head_weight) h ≠ 1 the last token counts h times (English
///    compounds are head-final: "oak wand", "pair of jungle boots").
/// 5. It is scaled so the root-mean-square of its components is 1 (L2 norm √dim), matching the
///    0/1 entries of [`attribute_one_hot`](super::attribute_one_hot).
///
/// All arithmetic is in `f64` with portable operations, rounded to `f32` at the end, so the
/// output is bit-identical on every IEEE-754 platform. Descriptions sharing a word share half
/// their token vector, and words sharing 3-grams ("wand", "wands") are correlated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HashedTextEmbedder {
    dim: usize,
    seed: u64,
    /// The weight of the last token relative to the others, as a ratio (1: a plain mean).
    head_weight_ppm: u64,
}

impl HashedTextEmbedder {
    /// The seed [`new`](Self::new) uses.
    pub const DEFAULT_SEED: u64 = 0x6d65_6164_2d69_6473; // "mead-ids"

    /// A `dim`-dimensional embedder with [`DEFAULT_SEED`](Self::DEFAULT_SEED).
    ///
    /// # Panics
    ///
    /// If `dim` is 0 (a programmer error: a zero-width vector cannot have RMS 1).
    pub fn new(dim: usize) -> Self {
        Self::with_seed(dim, Self::DEFAULT_SEED)
    }

    /// A `dim`-dimensional embedder whose random vectors come from `seed`.
    ///
    /// # Panics
    ///
    /// If `dim` is 0.
    pub fn with_seed(dim: usize, seed: u64) -> Self {
        assert!(dim > 0, "a HashedTextEmbedder needs a positive dimension");
        Self {
            dim,
            seed,
            head_weight_ppm: 1_000_000,
        }
    }

    /// The same embedder with the last token (the head noun of "oak wand") counting `weight`
    /// times as much as each other token, so that "oak wand" lands nearer "ebony wand" than
    /// the plain mean puts it. `weight` 1 is the plain mean.
    ///
    /// # Panics
    ///
    /// If `weight` is not positive and finite.
    pub fn with_head_weight(mut self, weight: f64) -> Self {
        assert!(
            weight > 0.0 && weight.is_finite(),
            "the head weight must be positive"
        );
        self.head_weight_ppm = (weight * 1e6).round() as u64;
        self
    }

    /// The weight of the last token relative to the others.
    pub fn head_weight(&self) -> f64 {
        self.head_weight_ppm as f64 / 1e6
    }

    /// The seed of the random vectors.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Adds `weight` × the fixed random vector of `key` to `acc`.
    fn add_random_vector(&self, acc: &mut [f64], key: &str, weight: f64) {
        add_standard_normals(acc, &mut component_rng(self.seed, key), weight);
    }
}

impl IdentityEmbedder for HashedTextEmbedder {
    fn dim(&self) -> usize {
        self.dim
    }

    fn embed(&self, description: &str) -> Vec<f32> {
        let tokens = embedding_tokens(description);
        let head = self.head_weight();
        let total = tokens.len() as f64 - 1.0 + head;
        let mut sum = vec![0.0f64; self.dim];
        for (i, token) in tokens.iter().enumerate() {
            let token_weight = if i + 1 == tokens.len() { head } else { 1.0 } / total;
            let grams = char_trigrams(token);
            let (word_weight, gram_weight) = if grams.is_empty() {
                (1.0, 0.0)
            } else {
                (0.5, 0.5 / grams.len() as f64)
            };
            self.add_random_vector(
                &mut sum,
                &format!("word:{token}"),
                token_weight * word_weight,
            );
            for gram in &grams {
                self.add_random_vector(
                    &mut sum,
                    &format!("3gram:{gram}"),
                    token_weight * gram_weight,
                );
            }
        }
        let rms = (sum.iter().map(|x| x * x).sum::<f64>() / self.dim as f64).sqrt();
        // rms > 0 unless every normal drawn cancelled exactly, which does not happen.
        sum.iter().map(|&x| (x / rms) as f32).collect()
    }
}

/// The character 3-grams of `<word>`, in order: "oak" → ["<oa", "oak", "ak>"], "a" → ["<a>"].
fn char_trigrams(word: &str) -> Vec<String> {
    let chars: Vec<char> = ['<'].into_iter().chain(word.chars()).chain(['>']).collect();
    chars.windows(3).map(|w| w.iter().collect()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cosine(a: &[f32], b: &[f32]) -> f64 {
        let dot: f64 = a
            .iter()
            .zip(b)
            .map(|(&x, &y)| f64::from(x) * f64::from(y))
            .sum();
        let norm = |v: &[f32]| v.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>().sqrt();
        dot / (norm(a) * norm(b))
    }

    #[test]
    fn a_head_weight_pulls_descriptions_with_the_same_noun_together() {
        let plain = HashedTextEmbedder::new(300);
        let headed = HashedTextEmbedder::new(300).with_head_weight(3.0);
        let near = |e: &HashedTextEmbedder| cosine(&e.embed("oak wand"), &e.embed("ebony wand"));
        let far = |e: &HashedTextEmbedder| cosine(&e.embed("oak wand"), &e.embed("oak ring"));
        assert!(
            near(&headed) > near(&plain) + 0.2,
            "{} {}",
            near(&headed),
            near(&plain)
        );
        assert!(
            far(&headed) < far(&plain),
            "{} {}",
            far(&headed),
            far(&plain)
        );
        assert_eq!(
            HashedTextEmbedder::new(8)
                .with_head_weight(1.0)
                .embed("oak wand"),
            plain_first8()
        );
        assert_eq!(
            headed.embed("wand"),
            plain.embed("wand"),
            "one token: no change"
        );
    }

    fn plain_first8() -> Vec<f32> {
        HashedTextEmbedder::new(8).embed("oak wand")
    }

    #[test]
    fn stop_words_are_sorted_lowercase_and_unique_so_binary_search_works() {
        assert!(STOP_WORDS.windows(2).all(|w| w[0] < w[1]), "{STOP_WORDS:?}");
        assert!(STOP_WORDS.iter().all(|w| *w == w.to_lowercase()));
        for required in ["a", "an", "the", "of", "called", "pair", "on", "in"] {
            assert!(STOP_WORDS.contains(&required), "{required}");
        }
    }

    #[test]
    fn tokenize_lowercases_splits_on_punctuation_and_drops_stop_words() {
        assert_eq!(tokenize("pair of jungle boots"), ["jungle", "boots"]);
        assert_eq!(
            tokenize("The Wizard's  ebony-wand"),
            ["wizard", "ebony", "wand"]
        );
        assert_eq!(
            tokenize("potion called 'fizzy #2'"),
            ["potion", "fizzy", "2"]
        );
        assert_eq!(tokenize("wand wand"), ["wand", "wand"]);
        assert_eq!(tokenize("Élan ÖL"), ["élan", "öl"]);
        assert!(tokenize("  of the  ").is_empty());
        assert!(tokenize("").is_empty());
    }

    #[test]
    fn descriptions_with_no_words_left_use_their_raw_text_as_one_token() {
        assert_eq!(embedding_tokens(" The "), ["the"]);
        assert_eq!(embedding_tokens("oak wand"), ["oak", "wand"]);
        assert_eq!(
            vocabulary(["oak wand", "the", "jade ring"]),
            BTreeSet::from(["jade", "oak", "ring", "the", "wand"].map(String::from))
        );
        let e = HashedTextEmbedder::new(32);
        assert_eq!(e.embed("The"), e.embed("the"));
        assert_ne!(e.embed("the"), e.embed("a"));
        assert!(e.embed("").iter().all(|x| x.is_finite()));
    }

    #[test]
    fn trigrams_carry_boundary_markers_and_count_characters() {
        assert_eq!(char_trigrams("oak"), ["<oa", "oak", "ak>"]);
        assert_eq!(char_trigrams("a"), ["<a>"]);
        assert_eq!(char_trigrams("öl"), ["<öl", "öl>"]);
        assert!(char_trigrams("").is_empty());
    }

    #[test]
    fn identical_descriptions_give_bit_identical_vectors() {
        let a = HashedTextEmbedder::new(300).embed("oak wand");
        let b = HashedTextEmbedder::new(300).embed("oak wand");
        assert_eq!(a.len(), 300);
        assert_eq!(
            a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        // Case, stop words and punctuation do not change the tokens, so not the vector.
        assert_eq!(a, HashedTextEmbedder::new(300).embed("an Oak-wand"));
    }

    #[test]
    fn vectors_have_unit_root_mean_square() {
        for dim in [1, 2, 7, 300] {
            let e = HashedTextEmbedder::new(dim);
            for description in ["oak wand", "pair of jungle boots", "the", ""] {
                let v = e.embed(description);
                assert_eq!(v.len(), dim);
                let rms =
                    (v.iter().map(|&x| f64::from(x).powi(2)).sum::<f64>() / dim as f64).sqrt();
                assert!((rms - 1.0).abs() < 1e-6, "{dim} {description:?}: rms {rms}");
            }
        }
    }

    #[test]
    fn oak_wand_lands_near_ebony_wand() {
        let e = HashedTextEmbedder::new(300);
        let oak = e.embed("oak wand");
        let near = cosine(&oak, &e.embed("ebony wand"));
        let ring = cosine(&oak, &e.embed("jade ring"));
        let boots = cosine(&oak, &e.embed("pair of jungle boots"));
        // Sharing one of two words gives an expected cosine of ½; unrelated ones ≈ 0 ± 0.06.
        assert!(near > 0.35, "oak/ebony wand: {near}");
        assert!(near > ring + 0.25, "oak wand/jade ring: {ring} vs {near}");
        assert!(
            near > boots + 0.25,
            "oak wand/jungle boots: {boots} vs {near}"
        );
    }

    #[test]
    fn shared_spelling_makes_words_similar() {
        let e = HashedTextEmbedder::new(300);
        let wand = e.embed("wand");
        let plural = cosine(&wand, &e.embed("wands"));
        let unrelated = cosine(&wand, &e.embed("ring"));
        // Three of their 4 and 5 trigrams are shared: expected cosine 0.12 against 0 (sd 0.06).
        assert!(
            plural > 0.1 && plural > unrelated + 0.1,
            "{plural} vs {unrelated}"
        );
    }

    #[test]
    fn seeds_give_unrelated_vectors() {
        let a = HashedTextEmbedder::with_seed(300, 1).embed("oak wand");
        let b = HashedTextEmbedder::with_seed(300, 2).embed("oak wand");
        assert!(cosine(&a, &b).abs() < 0.25);
        assert_eq!(
            HashedTextEmbedder::new(5).seed(),
            HashedTextEmbedder::DEFAULT_SEED
        );
    }

    #[test]
    #[should_panic(expected = "positive dimension")]
    fn a_zero_dimension_is_a_programmer_error() {
        let _ = HashedTextEmbedder::new(0);
    }

    /// Pins the algorithm: any change to tokenizing, hashing, the RNG, the normal sampler, the
    /// weighting or the scaling changes these bits. Update only on a deliberate format change.
    #[test]
    fn golden_values_pin_the_algorithm() {
        // Float literals round-trip exactly (Rust prints the shortest exact form); compare bits.
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let v = HashedTextEmbedder::new(8).embed("oak wand");
        assert_eq!(bits(&v), bits(&GOLDEN_OAK_WAND_8), "{v:?}");
        let w = HashedTextEmbedder::with_seed(300, 42).embed("pair of jungle boots");
        let picked = [w[0], w[1], w[150], w[299]];
        assert_eq!(bits(&picked), bits(&GOLDEN_JUNGLE_BOOTS_300), "{picked:?}");
    }

    const GOLDEN_OAK_WAND_8: [f32; 8] = [
        -0.55996275,
        1.138616,
        -0.78646106,
        -0.39589354,
        -0.29527542,
        1.8690292,
        0.01397365,
        -1.4262152,
    ];
    const GOLDEN_JUNGLE_BOOTS_300: [f32; 4] = [0.012530809, -1.1855468, -1.0133077, 1.4158689];
}
