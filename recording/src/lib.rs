//! Recording format (work in progress).
