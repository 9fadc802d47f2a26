//! Lattice generation.
