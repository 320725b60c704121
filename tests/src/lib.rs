//! End-to-end tests that cross mead's crates live in `tests/tests/`. This library compiles
//! the README's Rust example, so that it stays true.
#![doc = include_str!("../../README.md")]
