//! neighbours (in progress)
