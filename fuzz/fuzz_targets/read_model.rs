//! The MODEL reader (`siren query|mesh|trajectory`, `--resume`) on arbitrary bytes, as given and
//! with a valid CRC-32 appended (so the fuzzer reaches the header and parameter checks behind the
//! checksum): an accepted model has as many finite parameters as its architecture needs, and
//! writes back to bytes that read as the same model.
#![no_main]

use libfuzzer_sys::fuzz_target;
use neural::model::Model;

fn check(bytes: &[u8]) {
    if let Ok(m) = Model::from_bytes(bytes) {
        assert_eq!(m.net.params.len(), m.net.config.parameters());
        assert!(m.net.params.iter().all(|p| p.is_finite()));
        assert_eq!(Model::from_bytes(&m.to_bytes()).as_ref(), Ok(&m));
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    let mut sealed = data.to_vec();
    sealed.extend_from_slice(&crc32fast::hash(data).to_le_bytes());
    check(&sealed);
});
