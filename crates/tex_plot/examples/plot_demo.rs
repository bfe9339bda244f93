//! Writes a sample sweep chart, a two-panel figure and a heat map into the folder given as the
//! first argument (default: the current folder), to look at the output by eye:
//! `cargo run -p tex_plot --example plot_demo -- /tmp/plots`.

use std::path::PathBuf;

use tex_plot::{heat_map_svg, panels, LineChart, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&dir)?;
    let sizes = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0];
    let curves = |f: fn(f64, f64) -> f64| -> Vec<Series> {
        [1.0, 2.0, 4.0, 8.0]
            .iter()
            .map(|&w| Series::new(format!("{w} ways"), sizes.iter().map(|&s| (s, f(s, w))).collect()))
            .collect()
    };
    let miss = LineChart {
        log2_x: true,
        series: curves(|s, w| 0.02 + 0.5 / (s * w.sqrt())),
        ..LineChart::new("Miss rate against cache size", "cache size (KB)", "miss rate")
    };
    let bytes = LineChart {
        log2_x: true,
        series: curves(|s, w| 64.0 * (0.02 + 0.5 / (s * w.sqrt()))),
        ..LineChart::new("Bytes per fragment against cache size", "cache size (KB)", "bytes per fragment")
    };
    let latency = LineChart {
        series: vec![
            Series::new("linear", (1..=8).map(|i| (f64::from(i) * 50.0, 4.0 / (1.0 + f64::from(i) * 0.4))).collect()),
            Series::new("tiled", (1..=8).map(|i| (f64::from(i) * 50.0, 4.0 / (1.0 + f64::from(i) * 0.15))).collect()),
        ],
        ..LineChart::new("Fragments per clock against memory latency", "latency (clocks)", "fragments per clock")
    };
    std::fs::write(dir.join("miss_rate.svg"), miss.to_svg()?)?;
    std::fs::write(dir.join("latency.svg"), latency.to_svg()?)?;
    std::fs::write(dir.join("cache_panels.svg"), panels(&[miss, bytes], 2)?)?;

    let (w, h) = (96u32, 64u32);
    let mut rgb = Vec::new();
    let mut err = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let checker = ((x / 8 + y / 8) % 2) as u8;
            rgb.extend_from_slice(&[60 + 150 * checker, 90, 200 - 120 * checker]);
            let edge = if x % 8 == 0 || y % 8 == 0 { 3.0 } else { 0.0 };
            err.push(edge + f64::from(x) / f64::from(w));
        }
    }
    std::fs::write(
        dir.join("heat_map.svg"),
        heat_map_svg("Error against the reference (LSB)", w, h, &err, Some(&rgb))?,
    )?;
    println!("wrote 4 SVGs to {}", dir.display());
    Ok(())
}
