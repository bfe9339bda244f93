//! The committed vector sets regenerate byte for byte from their manifests.

use tex_vectors::{VectorSet, UNITS};

#[test]
fn committed_vectors_regenerate_byte_for_byte() {
    for u in UNITS {
        let dir = tex_tests::repo().join("vectors").join(u);
        let set = VectorSet::load(&dir).unwrap_or_else(|e| panic!("{e}"));
        let fresh = set.regenerate().unwrap();
        assert!(fresh.stimulus == set.stimulus, "{u}: stimulus.hex differs from a regeneration");
        assert!(fresh.expected == set.expected, "{u}: expected.hex differs from a regeneration");
        assert_eq!(fresh.manifest_json(), std::fs::read_to_string(dir.join("manifest.json")).unwrap(), "{u}: manifest");
    }
}
