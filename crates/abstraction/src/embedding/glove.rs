//! GloVe word vectors (Pennington et al., 2014) and the paper's GloVe identity embedder.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::IdentityEmbedder;
use super::text::{HashedTextEmbedder, embedding_tokens};

/// Why a GloVe file could not be read. Every variant names the file; line numbers are 1-based.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EmbeddingError {
    /// The file could not be opened.
    #[error("cannot open GloVe file {}: {source}", .file.display())]
    Open {
        /// The file.
        file: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// Reading failed partway (an I/O error, or a line that is not UTF-8).
    #[error("cannot read line {line} of GloVe file {}: {source}", .file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The line being read.
        line: usize,
        /// The underlying error.
        source: io::Error,
    },
    /// The file holds no vectors (it is empty or all blank lines).
    #[error("GloVe file {} is empty: it holds no word vectors", .file.display())]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// A vector component is not a finite number.
    #[error(
        "{}:{line}: bad float {text:?} in column {column} (expected a finite number; \
         column 1 is the word)",
        .file.display()
    )]
    BadFloat {
        /// The file.
        file: PathBuf,
        /// The line.
        line: usize,
        /// The 1-based whitespace-separated field: column 1 is the word, so 2 is the first float.
        column: usize,
        /// The offending text.
        text: String,
    },
    /// A line has a word but no vector components.
    #[error("{}:{line}: the word {word:?} has no vector components", .file.display())]
    MissingVector {
        /// The file.
        file: PathBuf,
        /// The line.
        line: usize,
        /// The word.
        word: String,
    },
    /// A line's vector does not have the dimension of the first vector.
    #[error(
        "{}:{line}: dimension {found} where line {first_line} had {expected}",
        .file.display()
    )]
    DimensionMismatch {
        /// The file.
        file: PathBuf,
        /// The line.
        line: usize,
        /// The number of components on this line.
        found: usize,
        /// The dimension of the first vector.
        expected: usize,
        /// The line of the first vector.
        first_line: usize,
    },
    /// A word appears on two lines.
    #[error(
        "{}:{line}: the word {word:?} already has a vector on line {first_line}",
        .file.display()
    )]
    DuplicateWord {
        /// The file.
        file: PathBuf,
        /// The line of the repeat.
        line: usize,
        /// The word.
        word: String,
        /// The line where the word first appeared.
        first_line: usize,
    },
}

/// A table of GloVe word vectors, all of one dimension.
///
/// The text format (e.g. `glove.6B.300d.txt`): one word per line, followed by its components,
/// separated by ASCII whitespace. Blank lines are skipped and `\r\n` endings accepted. Every
/// vector must have the dimension of the first; repeated words and non-finite components are
/// errors.
#[derive(Clone, Debug, PartialEq)]
pub struct GloveVectors {
    dim: usize,
    vectors: BTreeMap<String, Vec<f32>>,
}

impl GloveVectors {
    /// Reads every vector of the GloVe text file at `path`.
    pub fn load(path: &Path) -> Result<Self, EmbeddingError> {
        Self::parse(open(path)?, path.to_path_buf(), None)
    }

    /// Reads only the vectors of the words in `keep` (e.g. a [`vocabulary`](super::vocabulary)).
    ///
    /// The full glove.6B.300d file has 400k lines; this parses the floats of the kept lines
    /// only, but still checks every line's dimension (not the float syntax of skipped lines).
    /// Words of `keep` that the file lacks are simply absent ([`contains`](Self::contains)).
    pub fn load_filtered(path: &Path, keep: &BTreeSet<String>) -> Result<Self, EmbeddingError> {
        Self::parse(open(path)?, path.to_path_buf(), Some(keep))
    }

    /// Reads every vector from `reader`; `source_name` names it in errors.
    pub fn from_reader(reader: impl BufRead, source_name: &str) -> Result<Self, EmbeddingError> {
        Self::parse(reader, PathBuf::from(source_name), None)
    }

    /// The dimension of every vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The number of words.
    pub fn len(&self) -> usize {
        self.vectors.len()
    }

    /// Whether no word is held (possible after [`load_filtered`](Self::load_filtered)).
    pub fn is_empty(&self) -> bool {
        self.vectors.is_empty()
    }

    /// The vector of `word`, if held. Lookups are exact: GloVe 6B is lowercase.
    pub fn get(&self, word: &str) -> Option<&[f32]> {
        self.vectors.get(word).map(Vec::as_slice)
    }

    /// Whether `word` has a vector.
    pub fn contains(&self, word: &str) -> bool {
        self.vectors.contains_key(word)
    }

    /// The words, in sorted order.
    pub fn words(&self) -> impl Iterator<Item = &str> {
        self.vectors.keys().map(String::as_str)
    }

    fn parse(
        mut reader: impl BufRead,
        file: PathBuf,
        keep: Option<&BTreeSet<String>>,
    ) -> Result<Self, EmbeddingError> {
        let mut first: Option<(usize, usize)> = None; // (line, dimension) of the first vector
        let mut vectors: BTreeMap<String, (usize, Vec<f32>)> = BTreeMap::new();
        let mut buf = String::new();
        let mut line = 0;
        loop {
            buf.clear();
            line += 1;
            match reader.read_line(&mut buf) {
                Ok(0) => break,
                Ok(_) => {}
                Err(source) => return Err(EmbeddingError::Read { file, line, source }),
            }
            let mut fields = buf.split_ascii_whitespace();
            let Some(word) = fields.next() else {
                continue; // blank line
            };
            let wanted = keep.is_none_or(|keep| keep.contains(word));
            let mut components = Vec::new();
            let found = if wanted {
                for (i, text) in fields.enumerate() {
                    match text.parse::<f32>() {
                        Ok(x) if x.is_finite() => components.push(x),
                        _ => {
                            let (column, text) = (i + 2, text.to_owned());
                            return Err(EmbeddingError::BadFloat {
                                file,
                                line,
                                column,
                                text,
                            });
                        }
                    }
                }
                components.len()
            } else {
                fields.count()
            };
            if found == 0 {
                let word = word.to_owned();
                return Err(EmbeddingError::MissingVector { file, line, word });
            }
            match first {
                None => first = Some((line, found)),
                Some((first_line, expected)) if found != expected => {
                    return Err(EmbeddingError::DimensionMismatch {
                        file,
                        line,
                        found,
                        expected,
                        first_line,
                    });
                }
                Some(_) => {}
            }
            if wanted {
                if let Some(&(first_line, _)) = vectors.get(word) {
                    let word = word.to_owned();
                    return Err(EmbeddingError::DuplicateWord {
                        file,
                        line,
                        word,
                        first_line,
                    });
                }
                vectors.insert(word.to_owned(), (line, components));
            }
        }
        let Some((_, dim)) = first else {
            return Err(EmbeddingError::Empty { file });
        };
        let vectors = vectors.into_iter().map(|(w, (_, v))| (w, v)).collect();
        Ok(Self { dim, vectors })
    }
}

fn open(path: &Path) -> Result<BufReader<File>, EmbeddingError> {
    File::open(path)
        .map(BufReader::new)
        .map_err(|source| EmbeddingError::Open {
            file: path.to_path_buf(),
            source,
        })
}

/// The paper's identity embedding: the mean of the GloVe vectors of a description's words.
///
/// The words are [`embedding_tokens`] (stop words removed). Words missing from the vocabulary
/// are skipped. **Deviation from the paper:** when no word of a description is in the
/// vocabulary (the paper does not say what it does then), the description gets its
/// [`HashedTextEmbedder`] vector of the same dimension instead of a zero or undefined mean.
/// That fallback has RMS 1, while GloVe means keep GloVe's own scale (glove.6B.300d vectors
/// have RMS around 0.4), as in the paper.
#[derive(Clone, Debug, PartialEq)]
pub struct GloveEmbedder {
    vectors: GloveVectors,
    fallback: HashedTextEmbedder,
}

impl GloveEmbedder {
    /// Embeds with `vectors`, falling back to [`HashedTextEmbedder::new`] of their dimension.
    pub fn new(vectors: GloveVectors) -> Self {
        let fallback = HashedTextEmbedder::new(vectors.dim());
        Self { vectors, fallback }
    }

    /// Embeds with `vectors`, falling back to `fallback` for descriptions with no known word.
    ///
    /// # Panics
    ///
    /// If the fallback's dimension differs from the vectors' (a programmer error).
    pub fn with_fallback(vectors: GloveVectors, fallback: HashedTextEmbedder) -> Self {
        assert_eq!(
            fallback.dim(),
            vectors.dim(),
            "the fallback embedder must have the GloVe dimension"
        );
        Self { vectors, fallback }
    }

    /// The word vectors.
    pub fn vectors(&self) -> &GloveVectors {
        &self.vectors
    }

    /// The embedder used for descriptions with no word in the vocabulary.
    pub fn fallback(&self) -> &HashedTextEmbedder {
        &self.fallback
    }

    /// Whether `description` has at least one word in the vocabulary (so no fallback is used).
    pub fn covers(&self, description: &str) -> bool {
        embedding_tokens(description)
            .iter()
            .any(|token| self.vectors.contains(token))
    }
}

impl IdentityEmbedder for GloveEmbedder {
    fn dim(&self) -> usize {
        self.vectors.dim()
    }

    fn embed(&self, description: &str) -> Vec<f32> {
        let mut sum = vec![0.0f64; self.dim()];
        let mut known = 0usize;
        for vector in embedding_tokens(description)
            .iter()
            .filter_map(|token| self.vectors.get(token))
        {
            known += 1;
            for (s, &x) in sum.iter_mut().zip(vector) {
                *s += f64::from(x);
            }
        }
        if known == 0 {
            return self.fallback.embed(description);
        }
        sum.iter().map(|&s| (s / known as f64) as f32).collect()
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;

    /// A file under the temp dir with a name unique to this process and call; removed on drop.
    struct TempFile(PathBuf);

    impl TempFile {
        fn new(name: &str, contents: &[u8]) -> Self {
            static COUNTER: AtomicUsize = AtomicUsize::new(0);
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir().join(format!(
                "mead-abstraction-glove-{}-{n}-{name}.txt",
                std::process::id()
            ));
            std::fs::write(&path, contents).expect("write a temporary GloVe file");
            Self(path)
        }
    }

    impl Drop for TempFile {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    const TINY: &str = "the 0.5 0.5 0.5\n\
                        oak 1.0 0.0 -2.0\n\
                        wand 0.0 1.0 2.0\n\
                        ebony -1.0 0.0 0.0\n\
                        boots 0.25 -0.75 1e-1\n";

    fn load_error(name: &str, contents: &str) -> (EmbeddingError, String, PathBuf) {
        let file = TempFile::new(name, contents.as_bytes());
        let err = GloveVectors::load(&file.0).expect_err("the file is malformed");
        let message = err.to_string();
        (err, message, file.0.clone())
    }

    #[test]
    fn a_small_file_loads_with_its_dimension_and_words() {
        let file = TempFile::new("tiny", TINY.as_bytes());
        let glove = GloveVectors::load(&file.0).unwrap();
        assert_eq!(glove.dim(), 3);
        assert_eq!(glove.len(), 5);
        assert_eq!(glove.get("oak"), Some(&[1.0, 0.0, -2.0][..]));
        assert_eq!(glove.get("boots"), Some(&[0.25, -0.75, 0.1][..]));
        assert_eq!(glove.get("jade"), None);
        assert_eq!(
            glove.words().collect::<Vec<_>>(),
            ["boots", "ebony", "oak", "the", "wand"]
        );
        assert_eq!(
            glove,
            GloveVectors::from_reader(TINY.as_bytes(), "mem").unwrap()
        );
    }

    #[test]
    fn the_embedding_is_the_mean_of_the_known_non_stop_words() {
        let embedder = GloveEmbedder::new(GloveVectors::from_reader(TINY.as_bytes(), "t").unwrap());
        assert_eq!(embedder.dim(), 3);
        // "the" is a stop word and "gnarled" is unknown: only oak and wand count.
        assert_eq!(embedder.embed("The gnarled Oak wand"), [0.5, 0.5, 0.0]);
        assert_eq!(embedder.embed("pair of boots"), [0.25, -0.75, 0.1]);
        assert!(embedder.covers("oak staff") && !embedder.covers("jade ring"));
    }

    #[test]
    fn descriptions_with_no_known_word_fall_back_to_the_hashed_embedding() {
        let embedder = GloveEmbedder::new(GloveVectors::from_reader(TINY.as_bytes(), "t").unwrap());
        let hashed = HashedTextEmbedder::new(3);
        assert_eq!(embedder.fallback(), &hashed);
        assert_eq!(embedder.embed("jade ring"), hashed.embed("jade ring"));
        assert_ne!(embedder.embed("jade ring"), embedder.embed("opal ring"));
        // A description that is only stop words is looked up as its raw text: "the" is known.
        assert_eq!(embedder.embed("The"), [0.5, 0.5, 0.5]);

        let seeded = HashedTextEmbedder::with_seed(3, 9);
        let custom = GloveEmbedder::with_fallback(embedder.vectors().clone(), seeded.clone());
        assert_eq!(custom.embed("jade ring"), seeded.embed("jade ring"));
    }

    #[test]
    #[should_panic(expected = "GloVe dimension")]
    fn a_fallback_of_another_dimension_is_a_programmer_error() {
        let vectors = GloveVectors::from_reader(TINY.as_bytes(), "t").unwrap();
        let _ = GloveEmbedder::with_fallback(vectors, HashedTextEmbedder::new(300));
    }

    #[test]
    fn load_filtered_keeps_only_the_requested_words() {
        let file = TempFile::new("filtered", TINY.as_bytes());
        let keep = super::super::vocabulary(["oak wand", "jade ring"]);
        let glove = GloveVectors::load_filtered(&file.0, &keep).unwrap();
        assert_eq!(glove.dim(), 3);
        assert_eq!(glove.words().collect::<Vec<_>>(), ["oak", "wand"]);
        assert!(!glove.contains("ebony") && !glove.contains("jade"));

        let none = GloveVectors::load_filtered(&file.0, &BTreeSet::new()).unwrap();
        assert!(none.is_empty());
        assert_eq!(none.dim(), 3);
    }

    #[test]
    fn load_filtered_still_checks_the_dimension_of_skipped_lines() {
        let file = TempFile::new("filtered-bad", b"oak 1 2 3\nebony 1 2\n");
        let keep = BTreeSet::from(["oak".to_owned()]);
        let err = GloveVectors::load_filtered(&file.0, &keep).unwrap_err();
        assert!(matches!(
            err,
            EmbeddingError::DimensionMismatch {
                line: 2,
                found: 2,
                ..
            }
        ));
    }

    #[test]
    fn blank_lines_and_windows_line_endings_are_accepted() {
        let glove =
            GloveVectors::from_reader(&b"oak 1 2\r\n\r\n  \nwand 3 4\r\n"[..], "crlf").unwrap();
        assert_eq!(glove.get("wand"), Some(&[3.0, 4.0][..]));
        assert_eq!(glove.len(), 2);
    }

    #[test]
    fn a_bad_float_names_the_file_line_column_and_text() {
        let (err, message, path) = load_error("bad-float", "oak 1 2 3\nwand 0.5 x 1\n");
        assert!(
            matches!(
                err,
                EmbeddingError::BadFloat {
                    line: 2,
                    column: 3,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(message.contains(&path.display().to_string()), "{message}");
        assert!(
            message.contains(":2: bad float \"x\" in column 3"),
            "{message}"
        );
    }

    #[test]
    fn non_finite_components_are_bad_floats() {
        let err = GloveVectors::from_reader(&b"oak 1 NaN\n"[..], "nan.txt").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("nan.txt:1: bad float \"NaN\" in column 3"),
            "{err}"
        );
        let err = GloveVectors::from_reader(&b"oak inf 1\n"[..], "inf.txt").unwrap_err();
        assert!(
            matches!(err, EmbeddingError::BadFloat { column: 2, .. }),
            "{err}"
        );
    }

    #[test]
    fn a_dimension_mismatch_names_both_lines_and_both_dimensions() {
        let (err, message, path) = load_error("dims", "\noak 1 2 3\nwand 1 2\n");
        assert!(
            matches!(err, EmbeddingError::DimensionMismatch { .. }),
            "{err:?}"
        );
        let expected = format!("{}:3: dimension 2 where line 2 had 3", path.display());
        assert_eq!(message, expected);
    }

    #[test]
    fn an_empty_file_is_an_error_naming_it() {
        for contents in ["", "\n \n"] {
            let (err, message, path) = load_error("empty", contents);
            assert!(matches!(err, EmbeddingError::Empty { .. }), "{err:?}");
            assert!(message.contains(&path.display().to_string()) && message.contains("empty"));
        }
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_the_path() {
        let path = std::env::temp_dir().join("mead-abstraction-glove-does-not-exist.txt");
        let err = GloveVectors::load(&path).unwrap_err();
        assert!(matches!(&err, EmbeddingError::Open { source, .. }
            if source.kind() == io::ErrorKind::NotFound));
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
    }

    #[test]
    fn a_word_without_components_is_an_error() {
        let err = GloveVectors::from_reader(&b"oak 1\nwand\n"[..], "bare.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "bare.txt:2: the word \"wand\" has no vector components"
        );
    }

    #[test]
    fn a_repeated_word_is_an_error_naming_both_lines() {
        let err = GloveVectors::from_reader(&b"oak 1\nwand 2\noak 3\n"[..], "dup.txt").unwrap_err();
        assert_eq!(
            err.to_string(),
            "dup.txt:3: the word \"oak\" already has a vector on line 1"
        );
    }

    #[test]
    fn invalid_utf8_is_a_read_error_with_its_line() {
        let err = GloveVectors::from_reader(&b"oak 1\n\xff\xfe 2\n"[..], "bin.txt").unwrap_err();
        assert!(
            matches!(err, EmbeddingError::Read { line: 2, .. }),
            "{err:?}"
        );
        assert!(
            err.to_string()
                .starts_with("cannot read line 2 of GloVe file bin.txt")
        );
    }
}
