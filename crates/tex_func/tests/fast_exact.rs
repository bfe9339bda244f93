//! The fast functional path (`tex_func::fast`) against the reference one
//! (`tex_addr_gen::addr_gen` then `tex_func::pipeline::shade`): every output bit, on random
//! plane tables, texel memories, classification tables, pixels and configurations, and on
//! every bundled scene.

use proptest::prelude::*;
use tex_addr_gen::driver::{DriverPlane, ProgrammedScene};
use tex_addr_gen::{AddrConfig, Layout, PlaneState, WrapMode};
use tex_contour::ContourConfig;
use tex_func::fast::{Fast, BLOCK};
use tex_func::pipeline::{shade, PipeConfig};
use tex_scene::Fragment;
use tex_trilinear::AluConfig;

/// A valid configuration of the three units with the widths they must share.
fn arb_config() -> impl Strategy<Value = PipeConfig> {
    (
        (4u32..=15, 8u32..=32, 0u32..=8, 8u32..=30, 2u32..=14, 0u32..=1, 2u32..=12),
        (1u32..=12, 1u32..=12, 3u32..=8, 16u32..=32, 2u32..=4, 8u32..=12, 0u32..=16),
        (0u32..3, 0u32..=4),
    )
        .prop_filter_map("valid", |((xb, cb, extra, mb, rt, nr, lt), (wb, lf, li, ab, tb, tx, g), (lay, wide))| {
            let acc_bits = cb + xb + 2 + extra;
            let addr = AddrConfig {
                x_bits: xb,
                coef_bits: cb,
                acc_bits,
                mant_bits: mb,
                recip_table_bits: rt,
                nr_iters: nr,
                log_table_bits: lt,
                weight_bits: wb,
                lod_int_bits: li,
                lod_frac_bits: lf,
                addr_bits: ab,
                tile_bits: tb,
                coord_bits: acc_bits.min(32),
                coord_frac_bits: (wb + 1).clamp(16, 24),
                ..AddrConfig::default()
            };
            // The ALU's weight width up to 16 (wider than the address generator's weights,
            // read as fractions of 2^alu_wb): the u32 lanes' limit is crossed both ways.
            let alu_wb = (wb + wide * 2).min(16);
            let g = g.min(alu_wb);
            let alu = AluConfig { texel_bits: tx, weight_bits: alu_wb, lod_frac_bits: lf, guard_bits: g, tag_bits: 16 };
            let contour =
                ContourConfig { texel_bits: tx, guard_bits: g, lod_int_bits: li, lod_frac_bits: lf, tag_bits: 16 };
            (addr.validate().is_ok() && alu.validate().is_ok() && contour.validate().is_ok()).then_some(PipeConfig {
                addr,
                alu,
                contour,
                layout: Layout::from_code(lay),
            })
        })
}

fn wrap(c: u32) -> WrapMode {
    [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp][c as usize % 3]
}

/// A plane state with every field anywhere in its hardware range (not only where a driver
/// would put it: both paths must agree on anything the table can hold).
fn arb_plane(cfg: PipeConfig) -> impl Strategy<Value = PlaneState> {
    let a = cfg.addr;
    let coef = 1i64 << (a.coef_bits - 1);
    let acc = 1i64 << (a.acc_bits - 1);
    let lodk = 1i64 << (a.lodk_bits() - 1);
    let xm = (1u32 << a.x_bits) - 1;
    (
        prop::array::uniform6(-coef..coef),
        prop::array::uniform3(-acc..acc),
        (-80i32..80, -lodk..lodk, any::<bool>(), 0u64..(1 << 20), 0..=xm, 0..=xm),
        (0u32..=14, 0u32..=14, 0u32..3, 0u32..3, any::<bool>(), 0u32..3, 0u32..4, 0u32..4),
        prop::array::uniform16(0u32..(1 << 22)),
        (any::<bool>(), 0u32..8),
    )
        .prop_map(
            move |(
                ab,
                c,
                (uv_shift, lod_k, lod_exact, f4, cx2, cy2),
                (lw, lh, wu, wv, contour, lay, du, dv),
                base,
                (classify, vol),
            )| {
                let volume = vol == 0;
                PlaneState {
                    au: ab[0],
                    bu: ab[1],
                    av: ab[2],
                    bv: ab[3],
                    aw: ab[4],
                    bw: ab[5],
                    cu: c[0],
                    cv: c[1],
                    cw: c[2],
                    uv_shift,
                    lod_k,
                    lod_exact,
                    f4,
                    cx2,
                    cy2,
                    log2_w: if volume { lw.min(8) } else { lw },
                    log2_h: if volume { lh.min(8) } else { lh },
                    wrap_u: wrap(wu),
                    wrap_v: wrap(wv),
                    contour,
                    layout: Layout::from_code(lay),
                    d_u: du,
                    d_v: dv,
                    level_base: base.map(|b| b & ((1u64 << a.addr_bits) - 1) as u32),
                    volume,
                    ar: ab[0] / 3,
                    br: ab[1] / 5,
                    cr: c[0] / 7,
                    log2_d: lw.min(6),
                    wrap_r: wrap(wv + 1),
                    classify,
                }
            },
        )
}

fn programmed(planes: Vec<PlaneState>, memory: Vec<[u8; 4]>, class_table: Vec<u32>) -> ProgrammedScene {
    ProgrammedScene {
        planes: planes
            .into_iter()
            .map(|state| DriverPlane { state, u_shift: 0.0, v_shift: 0.0, r_shift: 0.0 })
            .collect(),
        memory,
        tc1: Default::default(),
        class_table,
        compressed: Vec::new(),
    }
}

fn arb_case() -> impl Strategy<Value = (PipeConfig, ProgrammedScene, Vec<Fragment>)> {
    arb_config().prop_flat_map(|cfg| {
        (
            prop::collection::vec(arb_plane(cfg), 1..4),
            // Texel memory: sometimes smaller than the addresses reach (those read 0).
            (0usize..(1 << 16), any::<u64>()),
            (any::<bool>(), any::<u64>()),
            prop::collection::vec((any::<u16>(), any::<u16>(), any::<u8>()), 1..160),
            (any::<bool>(), any::<bool>()),
        )
            .prop_map(move |(planes, (mem_len, mseed), (table, tseed), px, (spans, dense))| {
                // Dense: 16-bit addresses into a full 2^16-texel memory, so every read is a
                // texel and the colours show every address (a sparse memory reads 0 mostly).
                let mut cfg = cfg;
                let mem_len = if dense {
                    cfg.addr.addr_bits = 16;
                    1 << 16
                } else {
                    mem_len
                };
                let mut rng = tex_sim::SplitMix64::new(mseed);
                let memory: Vec<[u8; 4]> = (0..mem_len).map(|_| (rng.next_u64() as u32).to_le_bytes()).collect();
                let mut rng = tex_sim::SplitMix64::new(tseed);
                let class_table: Vec<u32> =
                    if table { (0..256).map(|_| rng.next_u64() as u32).collect() } else { Vec::new() };
                let n = planes.len();
                let mut frags: Vec<Fragment> = px
                    .into_iter()
                    .map(|(x, y, p)| Fragment {
                        // Mostly inside the pixel range, sometimes beyond it (the ports cut x, y).
                        x: if p & 0x80 != 0 { x as u32 } else { x as u32 % 700 },
                        y: if p & 0x40 != 0 { y as u32 } else { y as u32 % 500 },
                        plane: (p as usize % n) as u16,
                        layer: 0,
                        depth: 1.0,
                    })
                    .collect();
                // Runs of one plane, as a rasteriser emits them: the fast path's blocks.
                if spans {
                    frags.sort_by_key(|f| f.plane);
                }
                (cfg, programmed(planes, memory, class_table), frags)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Every fragment's addresses, weights, LOD, levels and flags, its probe (unwrapped
    /// coordinates, raw LOD) and its RGBT equal the reference path's, whatever the configuration and the plane table hold; and the
    /// batched, threaded run gives the same colours.
    #[test]
    fn fast_path_is_the_reference_bit_for_bit((cfg, prog, frags) in arb_case()) {
        let fast = Fast::new(&cfg, &prog);
        let mut want = Vec::with_capacity(frags.len());
        for f in &frags {
            let st = &prog.planes[f.plane as usize].state;
            let (a, probe) = tex_addr_gen::addr_gen_probe(&cfg.addr, st, f.x, f.y);
            prop_assert_eq!(fast.addr_probe(f.plane as usize, f.x, f.y), (a, probe), "fragment {:?}", (f.x, f.y, f.plane));
            prop_assert_eq!(fast.addr(f.plane as usize, f.x, f.y), a);
            let c = shade(&cfg, &prog.memory, &prog.class_table, &a);
            prop_assert_eq!(fast.sample(f), c);
            want.push(c);
        }
        let mut got = vec![[0u32; 4]; frags.len()];
        fast.run(&frags, &mut got);
        prop_assert_eq!(&got, &want);
        let mut got2 = vec![[0u32; 4]; frags.len()];
        fast.run_threads(&frags, &mut got2, 3);
        prop_assert_eq!(&got2, &want);
        let mut got3 = vec![[0u32; 4]; frags.len()];
        fast.run_baseline(&frags, &mut got3);
        prop_assert_eq!(&got3, &want);
        // The blocks' stages 1 to 5 across the lanes against the same lane by lane, with the
        // shifts swept across the vector form's bounds.
        for b in frags.chunks_exact(BLOCK) {
            let xy = [std::array::from_fn(|l| b[l].x), std::array::from_fn(|l| b[l].y)];
            if let Err(e) = fast.front8_agrees(b[0].plane as usize, &xy) {
                prop_assert!(false, "{}", e);
            }
        }
    }
}

/// Every bundled scene (planes, compressed textures, volumes through the fallback) at its
/// own size under the default configuration, and the default scene under each layout: the
/// fast path's colours are the reference pipeline's.
#[test]
fn fast_path_is_the_reference_on_every_bundled_scene() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut scenes: Vec<std::path::PathBuf> = ["scenes", "scenes/hard"]
        .iter()
        .flat_map(|d| std::fs::read_dir(root.join(d)).expect("scenes folder"))
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 20, "bundled scenes: {}", scenes.len());
    let mut checked = 0;
    for path in &scenes {
        let text = std::fs::read_to_string(path).expect("scene file");
        tex_volume::data::fetch_for_scene(&root, &text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let s = tex_scene::Scene::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let layouts: &[Layout] = if path.ends_with("default.json") {
            &[Layout::Tiled, Layout::Linear, Layout::Morton]
        } else {
            &[Layout::Tiled]
        };
        for &layout in layouts {
            let cfg = PipeConfig { layout, ..PipeConfig::default() };
            let cfg = PipeConfig { addr: cfg.addr.fitted_to(s.scene.planes.len()), ..cfg };
            let pipe = tex_func::pipeline::render(&s, &cfg).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // The reference path itself (pipeline::render takes the fast one).
            let prog = &pipe.programmed;
            let want: Vec<[u32; 4]> = pipe
                .fragments
                .iter()
                .map(|f| {
                    let st = &prog.planes[f.plane as usize].state;
                    shade(&cfg, &prog.memory, &prog.class_table, &tex_addr_gen::addr_gen(&cfg.addr, st, f.x, f.y))
                })
                .collect();
            let fast = Fast::new(&cfg, prog);
            let mut got = vec![[0u32; 4]; pipe.fragments.len()];
            fast.run_threads(&pipe.fragments, &mut got, 2);
            assert_eq!(pipe.rgbt, got, "{}: pipeline::render is the fast path", path.display());
            // A second pool, of an odd count, splits the frame into other chunks.
            let mut got3 = vec![[0u32; 4]; pipe.fragments.len()];
            fast.run_threads(&pipe.fragments, &mut got3, 3);
            assert_eq!(got3, got, "{}: 3 threads", path.display());
            let mut base = vec![[0u32; 4]; pipe.fragments.len()];
            fast.run_baseline(&pipe.fragments, &mut base);
            assert_eq!(base, got, "{}: the baseline build is the AVX2 one", path.display());
            let bad = got.iter().zip(&want).position(|(a, b)| a != b);
            assert!(
                bad.is_none(),
                "{} ({layout:?}): fragment {:?} differs",
                path.display(),
                bad.map(|k| &pipe.fragments[k])
            );
            checked += pipe.fragments.len();
        }
    }
    assert!(checked > 1_000_000, "fragments checked: {checked}");
}
