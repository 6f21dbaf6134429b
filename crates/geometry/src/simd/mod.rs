//! SIMD support: large pages for the tables the lane code reads.

pub(crate) mod pages;
