//! The point-cloud reader (`.xyz` lines, and the counted `.pwn` form) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = geometry::io::parse_xyz(data, false);
    let _ = geometry::io::parse_xyz(data, true);
});
