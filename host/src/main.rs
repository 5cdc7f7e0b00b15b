//! The `dualrub` command-line tool.
fn main() {}
