//! Every WGSL file in `shaders/`, as the crate compiles it (the bake shader with its generated
//! constants), parses and validates with naga: no GPU needed.

use std::path::PathBuf;

#[test]
fn every_shader_validates() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let all = compute::shaders::all();
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).expect("shaders/ exists") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
            continue;
        }
        let name = path.file_name().unwrap().to_str().unwrap();
        let (_, src) =
            all.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("{name} is not in shaders::all()"));
        let src = src.clone();
        let module = naga::front::wgsl::parse_str(&src)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&src)));
        seen += 1;
    }
    // Every shader the crate embeds is one of the files checked.
    assert_eq!(seen, all.len(), "a shader in shaders/ is not listed in compute::shaders::all(), or the reverse");
    for (name, _) in &all {
        assert!(dir.join(name).exists(), "{name}");
    }
}
