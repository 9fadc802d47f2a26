//! correlations (in progress)
