//! material (in progress)
