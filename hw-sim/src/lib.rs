//! hw-sim (work in progress).
