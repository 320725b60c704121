//! The mead command line (being written).

fn main() {}
