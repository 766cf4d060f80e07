//! # itpms-cls
//!
//! Cautious least squares (thesis 5.4).
#![no_std]

extern crate alloc;
