//! contact (in progress)
