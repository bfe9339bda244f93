//! `tmu volume-cache`: the texel cache on volume traffic (ARCHITECTURE.md 15.5). Slices of
//! multi-planar reconstruction through a cube volume, under the bricked layout at each
//! line size and under 2-D slice tiles, through the untimed cache split by slice parity.
//! The same function renders the docs' generated table, so the two cannot disagree.

use anyhow::{bail, Result};
use std::fmt::Write as _;
use tex_cache::assoc::{Cache, CacheConfig, Policy};
use tex_volume::brick::Wrap;
use tex_volume::traffic::{mpr_views, order, sample_refs, study_layouts, LineRef, VolumeLayout};

/// Bytes of one RGBT8 voxel.
const VOXEL_BYTES: u64 = 4;

/// One (layout, view, cache size) cell.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct VolumeCacheRow {
    pub layout: String,
    pub view: String,
    pub kb: u64,
    pub samples: u64,
    pub refs: u64,
    pub hits: u64,
    pub bytes_filled: u64,
    /// Distinct lines of the view (its cold misses).
    pub distinct: u64,
    /// Voxels read (4 per quad): the denominator of a per-voxel hit rate.
    pub voxel_reads: u64,
}

impl VolumeCacheRow {
    pub fn hit_rate(&self) -> f64 {
        if self.refs == 0 {
            0.0
        } else {
            self.hits as f64 / self.refs as f64
        }
    }

    /// Hits counted per voxel read, as VoxelCache (Kanus et al. 2003) counts them: a read
    /// misses only when its line is filled for it, so `1 - misses / reads`.
    pub fn voxel_hit_rate(&self) -> f64 {
        1.0 - (self.refs - self.hits) as f64 / self.voxel_reads.max(1) as f64
    }

    pub fn bytes_per_sample(&self) -> f64 {
        self.bytes_filled as f64 / self.samples.max(1) as f64
    }
}

/// The study: a cube of stored side `2^log2_side`, the four MPR views at one sample per
/// voxel in `tile x tile` screen tiles (clamped at the faces), each layout of
/// [`study_layouts`], each cache size in `kbs` (KB, `ways`-way LRU, halves by slice
/// parity).
pub fn volume_cache(log2_side: u32, tile: u32, kbs: &[u64], ways: usize) -> Result<Vec<VolumeCacheRow>> {
    if !(3..=9).contains(&log2_side) {
        bail!("--log2-side {log2_side}: the study's cube has a side of 2^3 to 2^9 voxels");
    }
    let n = 1u32 << log2_side;
    let layouts = study_layouts([log2_side; 3])?;
    let mut rows = Vec::new();
    let mut refs: Vec<LineRef> = Vec::with_capacity(8);
    for layout in &layouts {
        for (view_name, view) in mpr_views(n) {
            let samples = order(&view, tile);
            // The stream once per view and layout; each cache size replays it.
            let mut stream: Vec<LineRef> = Vec::with_capacity(samples.len() * 3);
            let mut voxel_reads = 0u64;
            for &(i, j) in &samples {
                refs.clear();
                voxel_reads += 4 * u64::from(sample_refs(layout, view.at(i, j), [Wrap::Clamp; 3], &mut refs));
                stream.extend_from_slice(&refs);
            }
            let mut distinct: Vec<(u64, u32)> = stream.iter().map(|r| (r.line, r.half)).collect();
            distinct.sort_unstable();
            distinct.dedup();
            for &kb in kbs {
                let cfg = CacheConfig {
                    line_texels: layout.line_texels(),
                    ..CacheConfig::new(kb * 1024, ways, Policy::Lru, true)
                };
                let mut cache = Cache::new(cfg).map_err(|e| anyhow::anyhow!("{kb} KB {ways}-way cache: {e}"))?;
                for r in &stream {
                    cache.access(r.line, r.half, false);
                }
                rows.push(VolumeCacheRow {
                    layout: layout.name(),
                    view: view_name.to_string(),
                    kb,
                    samples: samples.len() as u64,
                    refs: cache.stats.refs,
                    hits: cache.stats.hits,
                    bytes_filled: cache.stats.bytes_filled,
                    distinct: distinct.len() as u64,
                    voxel_reads,
                });
            }
        }
    }
    Ok(rows)
}

/// Line bytes of a layout name's row (for the table's header column).
fn line_bytes(layouts: &[VolumeLayout], name: &str) -> u64 {
    layouts.iter().find(|l| l.name() == name).map(|l| l.line_texels() * VOXEL_BYTES).unwrap_or(0)
}

/// The markdown table: a row per layout and view, a column per cache size with the hit
/// rate and the fill bytes per sample.
pub fn table(rows: &[VolumeCacheRow], log2_side: u32) -> String {
    let layouts = study_layouts([log2_side; 3]).unwrap_or_default();
    let mut kbs: Vec<u64> = rows.iter().map(|r| r.kb).collect();
    kbs.sort_unstable();
    kbs.dedup();
    let mut t = String::from("| layout (line) | slice |");
    for kb in &kbs {
        write!(t, " {kb} KB: hits, B/sample |").unwrap();
    }
    t.push_str("\n|---|---|");
    t.push_str(&"---|".repeat(kbs.len()));
    t.push('\n');
    let mut keys: Vec<(String, String)> = Vec::new();
    for r in rows {
        let k = (r.layout.clone(), r.view.clone());
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    for (layout, view) in keys {
        write!(t, "| {layout} ({} B) | {view} |", line_bytes(&layouts, &layout)).unwrap();
        for kb in &kbs {
            match rows.iter().find(|r| r.layout == layout && r.view == view && r.kb == *kb) {
                Some(r) => write!(t, " {:.2}%, {:.2} |", 100.0 * r.hit_rate(), r.bytes_per_sample()).unwrap(),
                None => t.push_str(" - |"),
            }
        }
        t.push('\n');
    }
    t
}

/// `tmu volume-cache`.
pub fn run(log2_side: u32, tile: u32, kbs: &[u64], ways: usize, json: bool) -> Result<()> {
    let rows = volume_cache(log2_side, tile, kbs, ways)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        let n = 1u32 << log2_side;
        println!(
            "volume {n}^3 RGBT8, MPR slices at one sample per voxel, {tile}x{tile} screen tiles, {ways}-way LRU split by slice parity"
        );
        print!("{}", table(&rows, log2_side));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_sample_makes_at_least_one_reference_and_fills_are_whole_lines() {
        let rows = volume_cache(4, 8, &[8], 4).unwrap();
        assert_eq!(rows.len(), 4 * 4);
        for r in &rows {
            assert_eq!(r.samples, 256, "{r:?}");
            assert!(r.refs >= r.samples, "{r:?}");
            assert!(r.refs - r.hits >= r.distinct, "{r:?}: fewer misses than distinct lines");
            let line = if r.layout.starts_with("slice") { 256 } else { 64 };
            if line > 0 {
                assert_eq!(r.bytes_filled % line, 0, "{r:?}");
            }
        }
    }

    #[test]
    fn a_bad_side_is_an_error() {
        let e = volume_cache(10, 8, &[4], 4).unwrap_err().to_string();
        assert!(e.contains("--log2-side 10"), "{e}");
    }
}
