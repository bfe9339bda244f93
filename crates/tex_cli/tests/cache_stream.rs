//! `tmu cache` streams the frame (issue 13, docs/ARCHITECTURE.md 12): the band-by-band
//! [`Study`] gives, field by field, what the whole-frame [`Stream`] functions give on the
//! whole trace, and its din trace is the whole trace's byte for byte. The bands fed in
//! another order give other figures, so the equality says the order is the frame's.

mod common;

use common::repo;
use tex_addr_gen::{AddrOut, Layout};
use tex_cli::cmd_cache::{self, Stream, Study, ASSOC_WAYS, KINDS, KINDS_KB, SIZES_KB};
use tex_scene::LoadedScene;

/// `path` from the repository root, at `size` pixels when given (the camera's field of
/// view kept, as `tmu cache --size`).
fn scene(path: &str, size: Option<(u32, u32)>) -> LoadedScene {
    let p = repo().join(path);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut s = tex_scene::Scene::from_json_str(&text, &p).unwrap_or_else(|e| panic!("{path}: {e}"));
    if let Some((w, h)) = size {
        (s.camera.width, s.camera.height) = (w, h);
    }
    LoadedScene::from_scene(s, &p, Default::default()).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The bands of the streamed walk, each band's addresses.
fn bands(s: &LoadedScene, layout: Layout, tile_bits: u32, tile: u32) -> Vec<Vec<AddrOut>> {
    let (cfg, programmed) = cmd_cache::program(s, layout, tile_bits).unwrap();
    let mut out = Vec::new();
    cmd_cache::walk_bands(s, &cfg, &programmed, tile, |b| {
        out.push(b.to_vec());
        Ok(())
    })
    .unwrap();
    out
}

/// Every figure of the study against the whole-frame functions on the same frame.
fn assert_study_is_the_whole_frames(path: &str, size: Option<(u32, u32)>, layout: Layout, tile_bits: u32, tile: u32) {
    let at = format!("{path} {size:?} {layout:?} tile_bits {tile_bits} tile {tile}");
    let s = scene(path, size);
    let whole = Stream::new(&cmd_cache::render(&s, layout, tile_bits).unwrap(), layout, tile_bits, tile);

    let (cfg, programmed) = cmd_cache::program(&s, layout, tile_bits).unwrap();
    let mut din = Vec::new();
    let mut reads = 0;
    let mut nbands = 0;
    let st = cmd_cache::study(&s, (&cfg, &programmed), tile, |band| {
        reads += tex_cache::write_din(&mut din, band)?;
        nbands += 1;
        Ok(())
    })
    .unwrap();
    assert!(nbands > 1 || s.height() <= tex_func::frame::band_rows(tile), "{at}: one band only");

    let counts = whole.counts();
    assert_eq!(st.counts, counts, "{at}: counts");
    assert!(counts.fragments > 0, "{at}: no fragments");
    let sd = cmd_cache::one_pass(&whole);
    assert_eq!((st.sd.cold, st.sd.refs, &st.sd.hist), (sd.cold, sd.refs, &sd.hist), "{at}: stack distances");
    assert_eq!(cmd_cache::sizes(&st.counts, &st.sd, &SIZES_KB), cmd_cache::sizes(&counts, &sd, &SIZES_KB), "{at}");
    assert_eq!(st.kinds(), cmd_cache::kinds(&whole, KINDS_KB, &KINDS).unwrap(), "{at}: set-associative rows");
    let aa = cmd_cache::assoc_pass(&whole, &SIZES_KB, &ASSOC_WAYS, false);
    assert_eq!(st.aa.refs(), aa.refs(), "{at}: one-pass references");
    for j in 0..=aa.max_sets_log2() {
        for w in 1..=aa.max_ways() {
            assert_eq!(st.aa.misses(1 << j, w), aa.misses(1 << j, w), "{at}: 2^{j} sets, {w} ways");
        }
    }
    assert_eq!(
        cmd_cache::assoc_sizes(&st.counts, &st.aa, &SIZES_KB, &ASSOC_WAYS),
        cmd_cache::assoc_sizes(&counts, &aa, &SIZES_KB, &ASSOC_WAYS),
        "{at}"
    );
    assert_eq!(
        cmd_cache::plots(&st.counts, &st.sd, &st.aa, &SIZES_KB, &ASSOC_WAYS).unwrap(),
        cmd_cache::plots(&counts, &sd, &aa, &SIZES_KB, &ASSOC_WAYS).unwrap(),
        "{at}: cache.svg"
    );
    let mut want = Vec::new();
    assert_eq!(reads, tex_cache::write_din(&mut want, &whole.addr).unwrap(), "{at}: din reads");
    assert!(din == want, "{at}: din bytes differ");
}

#[test]
fn the_streamed_study_is_the_whole_frames() {
    // Raster order, tiles that divide the band (16) and that do not (5: bands of 20
    // rows), a frame whose last band is short (150 rows), another line size and layout.
    for (tile, layout, bits) in
        [(1, Layout::Tiled, 3), (5, Layout::Morton, 3), (32, Layout::Tiled, 3), (8, Layout::Linear, 2)]
    {
        assert_study_is_the_whole_frames("scenes/default.json", Some((200, 150)), layout, bits, tile);
    }
    assert_study_is_the_whole_frames("scenes/hard/grazing_89.json", None, Layout::Tiled, 3, 16);
    assert_study_is_the_whole_frames("scenes/hard/tiny_textures.json", None, Layout::Tiled, 4, 0);
}

/// The bands out of order (bottom first) give other figures: the equality above would
/// catch a walk that fed them so.
#[test]
fn bands_out_of_order_give_other_figures() {
    let s = scene("scenes/default.json", Some((200, 150)));
    for tile in [1, 16] {
        let b = bands(&s, Layout::Tiled, 3, tile);
        assert!(b.len() > 2, "tile {tile}: {} bands", b.len());
        let mut fwd = Study::new(Layout::Tiled, 3, tile).unwrap();
        let mut rev = Study::new(Layout::Tiled, 3, tile).unwrap();
        b.iter().for_each(|x| fwd.add(x));
        b.iter().rev().for_each(|x| rev.add(x));
        assert_eq!(fwd.counts, rev.counts, "tile {tile}: the counts do not see the order");
        assert_ne!(fwd.sd.hist, rev.sd.hist, "tile {tile}: stack distances");
        assert_ne!(fwd.kinds(), rev.kinds(), "tile {tile}: set-associative rows");
    }
}
