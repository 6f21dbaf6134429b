//! The TRAJ reader (`siren trajectory`) on arbitrary bytes: an accepted trajectory has a positive
//! finite radius and at least one finite centre.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((r, centres)) = geometry::io::parse_trajectory(data) {
        assert!(r.is_finite() && r > 0.0);
        assert!(!centres.is_empty() && centres.iter().all(|c| c.is_finite()));
    }
});
