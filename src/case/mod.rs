//! case (in progress)
