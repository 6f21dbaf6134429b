//! SIMD support: the lane types the packet searches are written in, packed truncation, and
//! large pages for the tables the lane code reads at random.

pub mod lanes;
pub(crate) mod pages;
pub(crate) mod truncate;
