//! Environments (being written).
