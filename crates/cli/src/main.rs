//! The `cvdt` command-line mesher (contract in DESIGN.md).
fn main() {}
