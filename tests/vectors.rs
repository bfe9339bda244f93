//! The committed vector sets regenerate byte for byte from their manifests, and each
//! directory holds exactly the files its manifest names.

use tex_vectors::{VectorSet, UNITS};

/// Runs `f` for every unit, each to its end (a panic is caught and recorded), then fails
/// naming every unit that failed: a unit whose vectors are missing does not hide the
/// others' results.
fn for_each_unit(what: &str, f: impl Fn(&str)) {
    let failed: Vec<&str> = UNITS
        .iter()
        .copied()
        .chain(EXTRA_SETS.iter().copied())
        .filter(|u| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(u))).is_err())
        .collect();
    assert!(failed.is_empty(), "{what}: failed for {} (each one's panic is printed above)", failed.join(", "));
}

/// Committed sets beyond one per unit, by directory under `vectors/`: the pipeline on a
/// volume scene (`tools/vectors_pipe_volume.json`, docs/ARCHITECTURE.md 15.8).
const EXTRA_SETS: &[&str] = &["volume/pipe"];

/// The committed set of `u`, checked: every file against the manifest, the .coe and .mif
/// against the hex.
fn load(u: &str) -> VectorSet {
    let dir = tex_tests::repo().join("vectors").join(u);
    VectorSet::load(&dir).unwrap_or_else(|e| panic!("{e} (`tmu vectors --unit {u}` writes the set)"))
}

#[test]
fn committed_vectors_regenerate_byte_for_byte() {
    for_each_unit("regeneration", |u| {
        let dir = tex_tests::repo().join("vectors").join(u);
        let set = load(u);
        let fresh = set.regenerate().unwrap();
        assert!(fresh.stimulus == set.stimulus, "{u}: stimulus.hex differs from a regeneration");
        assert!(fresh.expected == set.expected, "{u}: expected.hex differs from a regeneration");
        assert!(fresh.mask == set.mask, "{u}: mask.hex (or its absence) differs from a regeneration");
        assert_eq!(fresh.manifest_json(), std::fs::read_to_string(dir.join("manifest.json")).unwrap(), "{u}: manifest");
        for (name, body) in fresh.files() {
            let on_disk =
                std::fs::read_to_string(dir.join(&name)).unwrap_or_else(|e| panic!("vectors/{u}/{name}: {e}"));
            assert!(on_disk == body, "vectors/{u}/{name} differs from a regeneration");
        }
    });
}

/// No stale or stray file in a set's directory: every file is one the manifest names
/// (a mask file left from an older set with don't-cares would mislead a reader).
#[test]
fn committed_vector_directories_hold_only_their_files() {
    for_each_unit("directory contents", |u| {
        let dir = tex_tests::repo().join("vectors").join(u);
        let set = load(u);
        let mut named: Vec<String> = set.files().into_iter().map(|(n, _)| n).collect();
        named.sort();
        let mut present: Vec<String> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        present.sort();
        assert_eq!(present, named, "vectors/{u}: the files present are not those the manifest names");
    });
}

/// One `$readmemh` line as little-endian 64-bit limbs.
fn limbs(line: &str) -> Vec<u64> {
    let hex = line.trim();
    let mut out = Vec::new();
    let mut end = hex.len();
    while end > 0 {
        let start = end.saturating_sub(16);
        out.push(u64::from_str_radix(&hex[start..end], 16).unwrap_or_else(|e| panic!("'{hex}': {e}")));
        end = start;
    }
    out
}

/// Bit `lsb` of a line (fields of at most one bit are all the figures need).
fn bit(l: &[u64], lsb: u64) -> bool {
    l.get((lsb / 64) as usize).is_some_and(|w| (w >> (lsb % 64)) & 1 == 1)
}

fn field_lsb(manifest: &serde_json::Value, side: &str, name: &str) -> u64 {
    manifest[side]["fields"]
        .as_array()
        .and_then(|f| f.iter().find(|f| f["name"] == name))
        .and_then(|f| f["lsb"].as_u64())
        .unwrap_or_else(|| panic!("pipe manifest.json: no {side} field {name}"))
}

/// The figures docs section 13.7 gives of `vectors/pipe/`, counted from the committed
/// files themselves: fragments accepted and delivered (valid and ready in the same cycle),
/// the cycle of the last delivery, line requests taken and TC1 beats taken.
#[test]
fn pipe_vectors_figures_are_the_committed_files() {
    pipe_vector_figures("vectors/pipe", "pipe-vectors");
    pipe_vector_figures("vectors/volume/pipe", "pipe-volume-vectors");
}

fn pipe_vector_figures(set: &str, block: &str) {
    let dir = tex_tests::repo().join(set);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let stim = std::fs::read_to_string(dir.join("stimulus.hex")).unwrap();
    let exp = std::fs::read_to_string(dir.join("expected.hex")).unwrap();
    let s = |n| field_lsb(&manifest, "stimulus", n);
    let e = |n| field_lsb(&manifest, "expected", n);
    let (mut n_in, mut n_out, mut last, mut reqs, mut tc1, mut cycles, mut cls) = (0, 0, 0, 0, 0, 0, 0);
    for (c, (a, b)) in stim.lines().zip(exp.lines()).enumerate() {
        let (a, b) = (limbs(a), limbs(b));
        n_in += (bit(&a, s("in_valid_i")) && bit(&b, e("in_ready_o"))) as u32;
        if bit(&b, e("out_valid_o")) && bit(&a, s("out_ready_i")) {
            n_out += 1;
            last = c;
        }
        reqs += (bit(&b, e("mem_req_valid_o")) && bit(&a, s("mem_req_ready_i"))) as u32;
        tc1 += (bit(&a, s("mem_rsp_valid_i")) && bit(&a, s("mem_rsp_tc1_i")) && bit(&b, e("mem_rsp_ready_o"))) as u32;
        cls += bit(&a, s("cls_valid_i")) as u32;
        cycles += 1;
    }
    assert!(n_in > 0 && n_out == n_in, "every fragment that goes in comes out: {n_in} in, {n_out} out");
    let text = format!(
        "{cycles} cycles: {n_in} fragments in and out by cycle {last}, {reqs} line requests, {tc1} TC1 beats, {cls} classification-table writes.\n"
    );
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", block, &text);
}
