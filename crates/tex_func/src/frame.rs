//! The frame walked in bands (docs/ARCHITECTURE.md 18.1): what every command that runs a
//! whole frame shares, so that none of them holds more of it than a band. A band is a
//! whole number of screen tiles high, so the tile order of the frame is the bands' tile
//! orders one after the other, and a command that walks bands sees the fragments in
//! exactly the order it would see them over the whole frame.

use std::ops::Range;
use tex_addr_gen::driver::ProgrammedScene;
use tex_addr_gen::AddrOut;
use tex_scene::LoadedScene;

/// Pixels a chunk of a band holds at most (whole rows, one row at least): the f64
/// reference and the functional pipeline go over a band a chunk at a time.
pub const CHUNK_PIXELS: u32 = 16384;

/// Rows of a band for screen tiles of `tile` x `tile` pixels (raster order for 0 and 1):
/// the least whole number of tiles that makes 16 rows or more.
pub fn band_rows(tile: u32) -> u32 {
    if tile > 1 {
        tile * 16u32.div_ceil(tile)
    } else {
        16
    }
}

/// The bands of a frame `height` rows high, top to bottom.
pub fn bands(height: u32, tile: u32) -> impl Iterator<Item = Range<u32>> {
    let b = band_rows(tile);
    (0..height.div_ceil(b)).map(move |k| k * b..((k + 1) * b).min(height))
}

/// The chunks of the band `rows` of a frame `width` pixels wide: whole rows, about
/// [`CHUNK_PIXELS`] pixels each, top to bottom.
pub fn chunks(rows: Range<u32>, width: u32) -> impl Iterator<Item = Range<u32>> {
    let c = (CHUNK_PIXELS / width.max(1)).max(1);
    let end = rows.end;
    rows.step_by(c as usize).map(move |y| y..(y + c).min(end))
}

/// The address generator's inputs of the band `rows`, in the frame's rasterisation order
/// (screen tiles of `tile` pixels): what the cycle model takes of the band. Only the
/// rasteriser runs.
pub fn band_gen_fragments(scene: &LoadedScene, rows: Range<u32>, tile: u32) -> Vec<tex_addr_gen::unit::Fragment> {
    band_fragments(scene, rows, tile).iter().map(crate::pipeline::addr_gen_fragment).collect()
}

/// The rasteriser's fragments of the band `rows` in the frame's rasterisation order.
pub fn band_fragments(scene: &LoadedScene, rows: Range<u32>, tile: u32) -> Vec<tex_scene::Fragment> {
    let mut frags = tex_scene::fragments_rows(scene, rows);
    crate::pipeline::sort_tile_order(&mut frags, tile, |f| f);
    frags
}

/// The address generator's outputs of the band `rows` in the frame's rasterisation order
/// (screen tiles of `tile` pixels): the texel address stream of the band, as a cache
/// sees it. The band is addressed a chunk at a time; nothing is shaded.
pub fn band_addresses(
    scene: &LoadedScene,
    cfg: &crate::pipeline::PipeConfig,
    programmed: &ProgrammedScene,
    rows: Range<u32>,
    tile: u32,
) -> Vec<AddrOut> {
    let mut frags = Vec::new();
    let mut addr = Vec::new();
    let fast = crate::fast::Fast::new(cfg, programmed);
    for c in chunks(rows, scene.width()) {
        let f = tex_scene::fragments_rows(scene, c);
        addr.extend(f.iter().map(|f| fast.addr(f.plane as usize, f.x, f.y)));
        frags.extend(f);
    }
    if tile > 1 {
        crate::pipeline::tile_order(&frags, tile).iter().map(|&k| addr[k]).collect()
    } else {
        addr
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_the_frame_in_whole_tiles() {
        for tile in [0, 1, 3, 5, 16, 17, 40] {
            for h in [0, 1, 15, 16, 17, 100, 481] {
                let b: Vec<_> = bands(h, tile).collect();
                assert_eq!(b.iter().map(|r| r.len() as u32).sum::<u32>(), h, "tile {tile} height {h}");
                assert!(b.windows(2).all(|w| w[0].end == w[1].start));
                // Every band but the last starts and ends on a tile row.
                let t = tile.max(1);
                assert!(b.iter().all(|r| r.start % t == 0 && (r.end % t == 0 || r.end == h)));
                assert!(b.iter().all(|r| r.len() as u32 <= band_rows(tile) && band_rows(tile) >= 16));
            }
        }
    }

    #[test]
    fn chunks_are_whole_rows_of_the_band() {
        for w in [1, 7, 640, 65536, 100_000] {
            let c: Vec<_> = chunks(16..48, w).collect();
            assert_eq!(c.first().map(|r| r.start), Some(16));
            assert_eq!(c.last().map(|r| r.end), Some(48));
            assert!(c.windows(2).all(|x| x[0].end == x[1].start));
            assert!(c.iter().all(|r| r.len() as u64 * w as u64 <= CHUNK_PIXELS as u64 || r.len() == 1));
        }
    }

    #[test]
    fn a_frame_in_bands_is_the_whole_frame_in_order() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/default.json");
        let text = std::fs::read_to_string(&root).expect("default scene");
        let mut scene = tex_scene::Scene::from_json_str(&text, &root).expect("parses");
        (scene.camera.width, scene.camera.height) = (97, 61);
        let s = tex_scene::LoadedScene::from_scene(scene, &root, Default::default()).expect("loads");
        let cfg = crate::pipeline::PipeConfig::default();
        let whole = crate::pipeline::render(&s, &cfg).expect("render");
        for tile in [0, 5, 16] {
            let order = crate::pipeline::tile_order(&whole.fragments, tile);
            let gen: Vec<_> = bands(s.height(), tile).flat_map(|r| band_gen_fragments(&s, r, tile)).collect();
            assert_eq!(gen, crate::pipeline::addr_gen_fragments(&whole.fragments, &order), "tile {tile}");
            let addr: Vec<_> =
                bands(s.height(), tile).flat_map(|r| band_addresses(&s, &cfg, &whole.programmed, r, tile)).collect();
            assert_eq!(addr, order.iter().map(|&k| whole.addr[k]).collect::<Vec<_>>(), "tile {tile}");
        }
    }
}
