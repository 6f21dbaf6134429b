//! The MODEL reader (`siren query|mesh|trajectory`, `--resume`) on arbitrary bytes: an accepted
//! model has as many finite parameters as its architecture needs, and writes back the same bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neural::model::Model;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = Model::from_bytes(data) {
        assert_eq!(m.net.params.len(), m.net.config.parameters());
        assert!(m.net.params.iter().all(|p| p.is_finite()));
        assert_eq!(Model::from_bytes(&m.to_bytes()).as_ref(), Ok(&m));
    }
});
