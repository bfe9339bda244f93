//! The mapping unit's error against f64 by CORDIC iterations (docs/ARCHITECTURE.md 16.4):
//! the block `mapping-error` equals a fresh run (`TMU_BLESS=1` rewrites it), and the
//! default's errors sit under bounds just above their measured values.

use tex_mapping::{error_row, map_fixed, MapConfig, MapIn, Mapping};

const POINTS: usize = 20_000;

#[test]
fn mapping_error_table_is_todays() {
    let base = MapConfig::default();
    let mut t = String::from(
        "| iterations N | mapping | max dU (turn) | max dU (texels of 1024) | max dV | max dV (texels of 512) | max dW | mean dU / dV / dW |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for iters in [8, 12, 16, 20, 24] {
        let cfg = MapConfig { iters, ..base };
        for m in [Mapping::Cylindrical, Mapping::Spherical] {
            let r = error_row(&cfg, m, POINTS, 11);
            t += &format!(
                "| {} | {:?} | {:.2e} | {:.5} | {:.2e} | {:.5} | {:.2e} | {:.1e} / {:.1e} / {:.1e} |\n",
                iters,
                m,
                r.max[0],
                r.max[0] * 1024.0,
                r.max[1],
                r.max[1] * 512.0,
                r.max[2],
                r.mean[0],
                r.mean[1],
                r.mean[2]
            );
            if iters == base.iters {
                // The default: within 2^-8 texel on a 1024 x 512 texture with a wide margin.
                let bound = match m {
                    Mapping::Spherical => [3.5e-7, 6.8e-7, 5.9e-7],
                    _ => [3.5e-7, 0.0, 3.2e-7],
                };
                for (a, (e, b)) in r.max.iter().zip(bound).enumerate() {
                    assert!(*e <= b, "{m:?} N={iters} axis {a}: {e} > {b}");
                }
            }
        }
    }
    let lin = error_row(&base, Mapping::Linear, POINTS, 11);
    assert_eq!(lin.max, [0.0; 3], "the linear map is exact");
    t += &format!("\n(`{POINTS}` points per row, seed 11; the linear map is exact: max error 0 on all three.)\n");
    tex_tests::docs::check_block("docs/ARCHITECTURE.md", "mapping-error", &t);
}

/// Texture lookups through the mapping unit (issue 12 deliverable 2's colour error): points
/// on a sphere of radius 1.5, mapped spherically, scaled to the `grid` texture (256 x 256, lines and text) of
/// `scenes/default.json` (repeat along U, clamp along V), sent as coordinate fragments
/// (15.10) through the bit-exact address generator, ALU and contour unit, against the f64
/// mapping and f64 sampler of the same quantised point at the same LOD. The second route
/// quantises the f64 (U, V) straight into the coordinate fragment: the difference of the
/// two is what the mapping unit costs in colour.
#[test]
fn mapped_lookups_meet_their_colour_bounds() {
    use tex_scene::format::Wrap;
    let root = tex_tests::repo();
    let scene = tex_scene::Scene::load(root.join("scenes/default.json")).unwrap();
    let cfg = tex_func::pipeline::PipeConfig::default();
    let prog = tex_addr_gen::driver::program_scene(&cfg.addr, &scene, cfg.layout).unwrap();
    let k = (0..scene.setups.len()).find(|&k| scene.plane(k).texture == "grid").expect("the grid plane");
    let mut p = prog.planes[k].state.clone();
    (p.wrap_u, p.wrap_v, p.contour) = (tex_addr_gen::WrapMode::Repeat, tex_addr_gen::WrapMode::Clamp, false);
    let wrap = [Wrap::Repeat, Wrap::Clamp];
    let pyr = scene.pyramid_of(k);
    let (w, h) = (pyr.levels[0].width as f64, pyr.levels[0].height as f64);
    let mc = MapConfig::default();
    let cf = cfg.addr.coord_frac_bits;
    let mut rng = tex_sim::SplitMix64::new(21);
    let (mut max, mut sum) = ([0.0f64; 2], [0.0f64; 2]);
    let n = 20_000;
    for _ in 0..n {
        // A uniform direction, radius 1.5; LOD in [-1, 3).
        let z = rng.below(1 << 24) as f64 / (1u64 << 23) as f64 - 1.0;
        let a = rng.below(1 << 24) as f64 / (1u64 << 24) as f64 * std::f64::consts::TAU;
        let s = (1.0 - z * z).sqrt();
        let pt = [1.5 * s * a.cos(), 1.5 * s * a.sin(), 1.5 * z];
        let lod = rng.below(4 << cfg.addr.lod_frac_bits) as f64 / (1u64 << cfg.addr.lod_frac_bits) as f64 - 1.0;
        let inp = MapIn::quantise(&mc, Mapping::Spherical, pt).unwrap();
        let q = inp.p.map(|x| x as f64 / 2f64.powi(mc.in_frac as i32));
        let [u, v, _] = tex_mapping::reference::map(Mapping::Spherical, q);
        // f64: the sampler of tex_ref at (u w, v h) and the LOD.
        let want = tex_ref::sample_pyramid(pyr, u * w, v * h, lod, wrap);
        // Fixed point: the mapping unit's U, V scaled to texels, and the f64 U, V quantised.
        let uvw = map_fixed(&mc, &inp);
        let via_unit = tex_addr_gen::Coords {
            u: tex_mapping::to_texels(&mc, uvw[0], p.log2_w, cf),
            v: tex_mapping::to_texels(&mc, uvw[1], p.log2_h, cf),
            r: 0,
            lod: (lod * (1u64 << cfg.addr.lod_frac_bits) as f64).round() as i64,
        };
        let via_f64 = tex_addr_gen::Coords::quantise(&cfg.addr, u * w, v * h, 0.0, lod).unwrap();
        for (route, c) in [via_unit, via_f64].iter().enumerate() {
            let o = tex_addr_gen::addr_gen_in(&cfg.addr, &p, 0, 0, Some(c));
            let got = tex_func::pipeline::shade(&cfg, &prog.memory, &prog.class_table, &o);
            let e = (0..3).map(|ch| (got[ch] as f64 - want[ch]).abs()).fold(0.0, f64::max);
            max[route] = max[route].max(e);
            sum[route] += e;
        }
    }
    println!(
        "spherical lookups of 'grid' ({}x{}): RGB error max / mean LSB: mapping unit {:.5} / {:.5}, f64 mapping {:.5} / {:.5}",
        w,
        h,
        max[0],
        sum[0] / n as f64,
        max[1],
        sum[1] / n as f64
    );
    // Bounds just above the values measured at the commit that added the test.
    assert!(max[0] <= 0.828 && sum[0] / n as f64 <= 0.21738, "mapping unit route: {max:?} {sum:?}");
    assert!(max[1] <= 0.805 && sum[1] / n as f64 <= 0.21731, "f64 mapping route: {max:?} {sum:?}");
}
