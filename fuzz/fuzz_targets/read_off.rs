//! The OFF reader on arbitrary bytes: an error or a mesh, never a panic, a hang or a huge
//! allocation; a mesh that parses also goes through the topology pass the commands run first.
#![no_main]

use geometry::io::{Format, parse_mesh};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = parse_mesh(data, Format::Off) {
        let _ = geometry::Topology::of(&mesh);
    }
});
