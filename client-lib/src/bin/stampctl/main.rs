//! `stampctl`: the clients that come with stampd.
fn main() {}
