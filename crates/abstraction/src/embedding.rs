//! Identity and attribute embeddings (being written).
