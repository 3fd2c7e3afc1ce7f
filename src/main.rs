//! `pnf`: command-line front end.
fn main() {}
