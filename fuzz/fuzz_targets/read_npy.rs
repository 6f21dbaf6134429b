//! The `.npy` reader (float32 arrays: `sdf --points`) on arbitrary bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((shape, values)) = geometry::io::parse_npy_f32(data) {
        assert_eq!(shape.iter().product::<usize>(), values.len(), "the shape and the values agree");
    }
});
