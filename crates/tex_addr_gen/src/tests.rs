use super::*;
use crate::driver::{level_layout, plane_state, sample_planes, PlaneTexture};
use crate::unit::{self, decode_plane, encode_plane, AddrGenIn, AddrGenUnit, Fragment};
use proptest::prelude::*;
use tex_scene::format::{Camera, LodMode, PlaneSpec, Wrap};
use tex_scene::PlaneSetup;
use tex_sim::Unit;
use tex_texture::{MipPyramid, Texture};

fn cfg() -> AddrConfig {
    AddrConfig::default()
}

fn pyramid(lw: u32, lh: u32) -> MipPyramid {
    MipPyramid::build(Texture::new(1 << lw, 1 << lh, [0; 4]).unwrap()).unwrap()
}

fn cam() -> Camera {
    Camera { width: 640, height: 480, fov_y_deg: 60.0 }
}

fn plane(poly: Vec<[f64; 3]>, u: [f64; 3], v: [f64; 3], a: [f64; 3], s: f64, wrap: [Wrap; 2]) -> PlaneSpec {
    driver::spec(poly, u, v, a, s, wrap, false)
}

#[test]
fn wrap_modes_at_the_edges() {
    assert_eq!(wrap(-1, 3, WrapMode::Repeat), 7);
    assert_eq!(wrap(8, 3, WrapMode::Repeat), 0);
    assert_eq!(wrap(-1, 3, WrapMode::Mirror), 0);
    assert_eq!(wrap(8, 3, WrapMode::Mirror), 7);
    assert_eq!(wrap(15, 3, WrapMode::Mirror), 0);
    assert_eq!(wrap(16, 3, WrapMode::Mirror), 0);
    assert_eq!(wrap(-1, 3, WrapMode::Clamp), 0);
    assert_eq!(wrap(1 << 40, 3, WrapMode::Clamp), 7);
    assert_eq!(wrap(5, 0, WrapMode::Repeat), 0);
}

/// Measured max error of LOG2 at the default widths (levels), `cargo test -p tex_addr_gen
/// log2_and -- --nocapture`.
const MEASURED_LOG2_MAX: f64 = 0.001158;

#[test]
fn log2_and_reciprocal_are_accurate() {
    let c = cfg();
    // Every z below 2^16, and 2^16 spread values above (a multiplicative walk to 2^47).
    let mut zs: Vec<u64> = (1..1u64 << 16).collect();
    let mut z = (1u64 << 16) as f64;
    while z < (1u64 << 47) as f64 {
        zs.push(z as u64);
        z *= 1.000_478_1;
    }
    zs.push((1 << 47) - 1);
    let mut worst = 0.0f64;
    for &z in &zs {
        let got = log2_fixed(&c, z) as f64 / (1u64 << c.lod_frac_bits) as f64;
        let err = (got - (z as f64).log2()).abs();
        // Midpoint table of 2^LT entries: slope 1/ln2 times half a step, plus the output's
        // rounding to 2^-L.
        let bound = std::f64::consts::LOG2_E / (1u64 << (c.log_table_bits + 1)) as f64
            + 1.0 / (1u64 << (c.lod_frac_bits + 1)) as f64;
        assert!(err <= bound + 1e-12, "log2({z}): {got} err {err}");
        worst = worst.max(err);
    }
    // Today's measured worst case at the default LT, with a 1% margin: a smaller table
    // (LT = 8) fails here even though it meets its own formula above.
    println!("log2: {} values, max error {worst:.7} levels at LT = {}", zs.len(), c.log_table_bits);
    assert!(worst <= MEASURED_LOG2_MAX * 1.01, "log2 max error {worst:.6} over the measured {MEASURED_LOG2_MAX}");
    let mm = c.mant_bits;
    for m in [1u32 << (mm - 1), (1 << (mm - 1)) + 12345, (1 << mm) - 1, 0xabcdef] {
        let idx = (m >> (mm - 1 - c.recip_table_bits)) & ((1 << c.recip_table_bits) - 1);
        let r = newton(&c, m, tables::recip_entry(&c, idx));
        let exact = 2f64.powi(2 * mm as i32 - 1) / m as f64;
        assert!(r as f64 <= exact + 1e-9, "NR overshoots");
        assert!((exact - r as f64) / exact < 2f64.powi(-20), "m = {m:#x}: r = {r}, exact {exact}");
    }
}

#[test]
fn level_coordinate_rounds_half_up_and_saturates() {
    let c = cfg();
    // P = 3 * 2^10 with sh = 10 is 3 units of 2^-W; minus half a texel (2^(W-1) units).
    let half = 1i128 << (c.weight_bits - 1);
    assert_eq!(level_coord(&c, 3 << 10, 10), 3 - half);
    // Exactly half a unit rounds up.
    assert_eq!(level_coord(&c, (3 << 10) + (1 << 9), 10), 4 - half);
    let top = 1i128 << (INDEX_BITS + c.weight_bits - 1);
    assert_eq!(level_coord(&c, 5, 0), top - 1);
    assert_eq!(level_coord(&c, -5, -3), -top);
    // Beyond P_BITS the value no longer changes.
    assert_eq!(level_coord(&c, 123, 200), level_coord(&c, 123, c.p_bits() as i32));
    assert_eq!(level_coord(&c, 123, 200), -half);
}

/// Section 10.5's level coordinate as the spec states it, in i128 throughout.
fn level_coord_plain(c: &AddrConfig, pw: i128, shift: i32) -> i128 {
    let hi = (1i128 << (c.val_bits() - 1)) - 1;
    if shift < 1 {
        return if pw >= 0 { hi } else { -hi - 1 };
    }
    let s = (shift as u32).min(c.p_bits());
    ((pw + (1i128 << (s - 1)) - (1i128 << (s + c.weight_bits - 1))) >> s).clamp(-hi - 1, hi)
}

proptest! {
    /// The i64 form of the level coordinate (and of a fine and coarse pair from one shift)
    /// is the spec's i128 statement, for products anywhere in their 93 bits and every shift.
    #[test]
    fn the_level_coordinate_is_the_plain_statement(
        pw in -(1i128 << 92)..(1i128 << 92), small in -(1i64 << 40)..(1i64 << 40), pick in any::<bool>(),
        shift in -3i32..100, wb in 1u32..=12,
    ) {
        let c = AddrConfig { weight_bits: wb, ..cfg() };
        let pw = if pick { pw } else { small as i128 };
        let k = CoordK::of(&c);
        prop_assert_eq!(level_coord(&c, pw, shift), level_coord_plain(&c, pw, shift));
        let (a, b) = k.level_coord_pair(pw, shift);
        prop_assert_eq!((a as i128, b as i128), (level_coord_plain(&c, pw, shift), level_coord_plain(&c, pw, shift + 1)));
    }
}

#[test]
fn plane_words_round_trip() {
    for p in sample_planes(&cfg()) {
        assert_eq!(decode_plane(&cfg(), &encode_plane(&p)), p);
    }
    assert_eq!(sample_planes(&cfg()).len(), 4, "every sample plane must program");
}

#[test]
fn tiled_layout_reduces_to_the_plain_tiled_address() {
    let c = cfg();
    let (lb, used) = level_layout(&c, 5, 4, Layout::Tiled, 64);
    assert_eq!(lb[0], 64);
    // Level 0 is 32x16 texels = 4x2 tiles of 64.
    assert_eq!(lb[1], 64 + 8 * 64);
    let p = PlaneState { log2_w: 5, log2_h: 4, layout: Layout::Tiled, level_base: lb, ..Default::default() };
    // Texel (9, 10): tile (1, 1) = tile 1*4 + 1 = 5, in-tile (1, 2) = 2*8 + 1.
    assert_eq!(texel_address(&c, &p, 0, 9, 10), 64 + 5 * 64 + 17);
    // Every texel of every level has its own address inside the texture's region.
    let mut seen = std::collections::HashSet::new();
    for l in 0..=5u32 {
        for y in 0..(16u32 >> l).max(1) {
            for x in 0..(32u32 >> l).max(1) {
                let a = texel_address(&c, &p, l, x, y);
                assert!(a >= 64 && (a as u64) < 64 + used);
                assert!(seen.insert(a), "address {a} used twice");
            }
        }
    }
    // A 2x2 footprint touches four different banks.
    let bank = |a: u32| ((a >> 3) & 1) * 2 + (a & 1);
    let banks: std::collections::HashSet<u32> =
        [(4, 6), (5, 6), (4, 7), (5, 7)].iter().map(|&(x, y)| bank(texel_address(&c, &p, 0, x, y) - 64)).collect();
    assert_eq!(banks.len(), 4);
}

#[test]
fn every_layout_and_grid_offset_is_a_permutation_of_each_level() {
    for (c, layout) in (2..=4)
        .map(|t| AddrConfig { tile_bits: t, ..cfg() })
        .flat_map(|c| [Layout::Tiled, Layout::Linear, Layout::Morton].map(|l| (c, l)))
    {
        for (lw, lh) in [(5, 4), (3, 6), (0, 3), (6, 0), (2, 2)] {
            let (lb, used) = level_layout(&c, lw, lh, layout, 128);
            for d in [[0, 0], [1, 2], [3, 3]] {
                let p = PlaneState {
                    log2_w: lw,
                    log2_h: lh,
                    layout,
                    d_u: d[0],
                    d_v: d[1],
                    level_base: lb,
                    ..Default::default()
                };
                let mut seen = std::collections::HashSet::new();
                for l in 0..=lw.max(lh) {
                    let end = if l == lw.max(lh) { 128 + used } else { lb[l as usize + 1] as u64 };
                    for y in 0..(1u32 << lh.saturating_sub(l)) {
                        for x in 0..(1u32 << lw.saturating_sub(l)) {
                            let a = texel_address(&c, &p, l, x, y);
                            assert!(
                                a >= lb[l as usize] && (a as u64) < end,
                                "{layout:?} tile_bits {} {lw}x{lh} d {d:?} level {l}",
                                c.tile_bits
                            );
                            assert!(seen.insert(a), "{layout:?} {lw}x{lh} d {d:?}: address {a} used twice");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn grid_offsets_move_texels_to_their_storage_positions() {
    let c = cfg();
    let (lb, _) = level_layout(&c, 5, 4, Layout::Tiled, 0);
    let p0 = PlaneState { log2_w: 5, log2_h: 4, layout: Layout::Tiled, level_base: lb, ..Default::default() };
    let p = PlaneState { d_u: 3, d_v: 2, ..p0.clone() };
    // Level 0: texel (i, j) is stored where texel (i - 3, j - 2) is without offsets.
    assert_eq!(texel_address(&c, &p, 0, 9, 10), texel_address(&c, &p0, 0, 6, 8));
    assert_eq!(texel_address(&c, &p, 0, 1, 0), texel_address(&c, &p0, 0, 30, 14));
    // Level 1 uses d >> 1, level 2 none.
    assert_eq!(texel_address(&c, &p, 1, 5, 5), texel_address(&c, &p0, 1, 4, 4));
    assert_eq!(texel_address(&c, &p, 2, 5, 3), texel_address(&c, &p0, 2, 5, 3));
}

#[test]
fn tiled_footprints_and_beats_are_bank_conflict_free_at_every_tile_size() {
    for t in 2..=4u32 {
        let c = AddrConfig { tile_bits: t, ..cfg() };
        // The cache's bank of a tiled line offset: {o1 ^ o[t], o0} (section 13.1).
        let bank = |o: u32| (((o >> 1) ^ (o >> t)) & 1) << 1 | (o & 1);
        let line = c.line_texels() as u32;
        for (lw, lh) in [(7, 6), (t, t), (1, 5), (6, 0)] {
            let (lb, _) = level_layout(&c, lw, lh, Layout::Tiled, 0);
            let p = PlaneState { log2_w: lw, log2_h: lh, layout: Layout::Tiled, level_base: lb, ..Default::default() };
            let (w, h) = (1u32 << lw, 1u32 << lh);
            for y in 0..h.min(40) {
                for x in 0..w.min(40) {
                    let texels: std::collections::HashSet<u32> = [(0, 0), (1, 0), (0, 1), (1, 1)]
                        .iter()
                        .map(|&(dx, dy)| texel_address(&c, &p, 0, (x + dx) % w, (y + dy) % h))
                        .collect();
                    let banks: std::collections::HashSet<u32> = texels.iter().map(|a| bank(a % line)).collect();
                    assert_eq!(banks.len(), texels.len(), "tile_bits {t} {lw}x{lh} footprint at ({x}, {y})");
                }
            }
        }
        // A beat (offsets 4j .. 4j+3) covers four banks.
        for j in 0..line / 4 {
            let banks: std::collections::HashSet<u32> = (0..4).map(|i| bank(4 * j + i)).collect();
            assert_eq!(banks.len(), 4, "tile_bits {t} beat {j}");
        }
    }
}

#[test]
fn morton_footprints_and_beats_are_bank_conflict_free() {
    let c = cfg();
    for (lw, lh) in [(8, 8), (8, 3), (2, 7), (0, 5), (6, 0)] {
        let (lb, _) = level_layout(&c, lw, lh, Layout::Morton, 0);
        let p = PlaneState { log2_w: lw, log2_h: lh, layout: Layout::Morton, level_base: lb, ..Default::default() };
        // Texel (5, 6) of a 256x256 level: interleave u = 101, v = 110 -> 11 10 01 = 0x39.
        if (lw, lh) == (8, 8) {
            assert_eq!(texel_address(&c, &p, 0, 5, 6), 0b11_10_01);
        }
        let (w, h) = (1u32 << lw, 1u32 << lh);
        for y in 0..h.min(40) {
            for x in 0..w.min(40) {
                // Bank {o1, o0} of the four texels of the (repeat-wrapped) footprint.
                let banks: std::collections::HashSet<(u32, u32)> = [(0, 0), (1, 0), (0, 1), (1, 1)]
                    .iter()
                    .map(|&(dx, dy)| {
                        let a = texel_address(&c, &p, 0, (x + dx) % w, (y + dy) % h);
                        (a & 3, a)
                    })
                    .collect();
                let distinct_banks: std::collections::HashSet<u32> = banks.iter().map(|b| b.0).collect();
                assert_eq!(distinct_banks.len(), banks.len(), "{lw}x{lh} footprint at ({x}, {y})");
            }
        }
    }
}

/// f64 level coordinate of pixel (i, j) on `setup` after the driver's re-anchoring.
fn ref_coord(setup: &PlaneSetup, dp: &driver::DriverPlane, i: u32, j: u32, level: u32) -> Option<(f64, f64, f64)> {
    let [uw, vw, w] = setup.uvw(i as f64, j as f64);
    if w <= 0.0 {
        return None;
    }
    let (u, v) = (uw / w, vw / w);
    if !setup.contains(u, v) {
        return None;
    }
    let l = 2f64.powi(level as i32);
    Some(((u - dp.u_shift) / l - 0.5, (v - dp.v_shift) / l - 0.5, setup.lod(i as f64, j as f64, w)))
}

fn tilted_floor() -> PlaneSpec {
    let f = 240.0 / (30f64.to_radians()).tan();
    let t = 0.501 / f;
    let n = (1.0 + t * t).sqrt();
    let v = [0.0, t / n, 1.0 / n];
    let p = |x: f64, s: f64| [x, -1.0 + v[1] * s, v[2] * s];
    plane(
        vec![p(-1e9, 0.1), p(1e9, 0.1), p(1e9, 1e9), p(-1e9, 1e9)],
        [1.0, 0.0, 0.0],
        v,
        [0.0, -1.0, 0.0],
        16.0,
        [Wrap::Repeat; 2],
    )
}

#[test]
fn fixed_point_coordinates_and_lod_meet_the_targets_on_a_floor_and_a_tilted_plane() {
    let c = cfg();
    let planes = [
        // A floor tilted so its vanishing line passes 0.001 pixel above the centres of
        // row 239 (ys = 0.5; the line is at ys = 0.501): the nearest pixels are 2^17 times nearer than the farthest,
        // so W spans more than 2^16 on pixel centres.
        tilted_floor(),
        plane(
            vec![[-50.0, -1.0, 0.5], [50.0, -1.0, 0.5], [50.0, -1.0, 400.0], [-50.0, -1.0, 400.0]],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, -1.0, 0.0],
            64.0,
            [Wrap::Repeat; 2],
        ),
        plane(
            vec![[-3.0, -2.0, 4.0], [3.0, -2.0, 8.0], [3.0, 2.0, 8.0], [-3.0, 2.0, 4.0]],
            [0.8320502943378437, 0.0, 0.5547001962252291],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 6.0],
            40.0,
            [Wrap::Mirror, Wrap::Clamp],
        ),
    ];
    for (k, spec) in planes.iter().enumerate() {
        for mode in [LodMode::Exact, LodMode::Z2] {
            let setup = PlaneSetup::new(&cam(), mode, 0.0, spec);
            let pyr = pyramid(8, 8);
            let tex = PlaneTexture {
                pyramid: &pyr,
                wrap: spec.wrap,
                contour: false,
                layout: Layout::Tiled,
                base: 0,
                d: [0, 0],
            };
            let dp = plane_state(&c, &setup, 640, 480, &tex).unwrap();
            let (mut worst_c, mut worst_visible, mut worst_l, mut n) = (0.0f64, 0.0f64, 0.0f64, 0);
            let (mut wmin, mut wmax) = (f64::INFINITY, 0.0f64);
            for j in (0..480).step_by(7).chain(236..244) {
                for i in (0..640).step_by(5) {
                    let (out, probe) = addr_gen_probe(&c, &dp.state, i, j);
                    let Some((ur, vr, lod)) = ref_coord(&setup, &dp, i, j, out.fine) else {
                        continue;
                    };
                    let w = setup.uvw(i as f64, j as f64)[2];
                    (wmin, wmax) = (wmin.min(w), wmax.max(w));
                    let (wu, lu) = ((1u64 << c.weight_bits) as f64, (1u64 << c.lod_frac_bits) as f64);
                    let e = (probe.val_u as f64 / wu - ur).abs().max((probe.val_v as f64 / wu - vr).abs());
                    worst_c = worst_c.max(e);
                    // The 256x256 pyramid's level 8 is 1x1: no coordinate changes a colour.
                    if out.fine < 8 {
                        worst_visible = worst_visible.max(e);
                    }
                    worst_l = worst_l.max((probe.lod_raw as f64 / lu - lod).abs());
                    n += 1;
                }
            }
            eprintln!("plane {k} {mode:?}: {n} pixels, W range {:.3e}, coordinate error max {worst_c:.6} texel, LOD error max {worst_l:.5}", wmax / wmin);
            assert!(n > 1000, "plane {k}: only {n} pixels");
            if k == 0 {
                assert!(wmax / wmin >= 65536.0, "W range only {}", wmax / wmin);
            }
            // The target holds wherever a coordinate can change a colour. On the floor's
            // farthest row, at the 1x1 last level, W keeps about 17.6 significant bits (S_W
            // is capped by COEF_BITS) and v is 25980 texels: 0.0056 texel at W = 9, which
            // happened to round to exactly 2^-8 at W = 8 (ARCHITECTURE 11, "horizon
            // coordinates"). MEASURED_FLOORS holds every fragment's figure.
            assert!(worst_visible <= 1.0 / 256.0, "plane {k} {mode:?}: coordinate error {worst_visible} texel");
            assert!(worst_l <= 1.0 / 64.0, "plane {k} {mode:?}: LOD error {worst_l}");
            // Today's figures + 1%: a precision loss that still meets the targets fails.
            let (mc, ml) = MEASURED_FLOORS[2 * k + (mode == LodMode::Z2) as usize];
            assert!(worst_c <= mc * 1.01, "plane {k} {mode:?}: coordinate error {worst_c:.6} over measured {mc}");
            assert!(worst_l <= ml * 1.01, "plane {k} {mode:?}: LOD error {worst_l:.5} over measured {ml}");
        }
    }
}

/// Measured (coordinate max texel, LOD max levels) of the test above, per plane, exact
/// then Z^2 LOD (`cargo test -p tex_addr_gen fixed_point -- --nocapture`).
const MEASURED_FLOORS: [(f64, f64); 6] = [
    (0.005592, 0.00281),
    (0.005592, 0.00199),
    (0.000998, 0.00296),
    (0.001003, 0.00239),
    (0.000981, 0.00269),
    (0.000981, 0.00220),
];

#[test]
fn cycle_model_equals_the_function_under_backpressure() {
    let c = cfg();
    let planes = sample_planes(&c);
    let mut u = AddrGenUnit::new(c);
    for (k, p) in planes.iter().enumerate() {
        u.load_plane(k, p);
    }
    let mut rng = tex_sim::SplitMix64::new(5);
    let mut drv: tex_sim::stim::Driver<Fragment> = tex_sim::stim::Driver::new(11, 300);
    let mut sent = std::collections::VecDeque::new();
    let mut got = 0;
    for _ in 0..30_000 {
        // Pixel fragments and coordinate fragments (section 15.10) mixed in one stream.
        let d = drv.next(|r| {
            let f = unit::random_fragment(&c, r);
            Fragment { plane: r.below(planes.len() as u64) as u32, tag: r.bits(c.tag_bits) as u32, ..f }
        });
        let inp = AddrGenIn {
            in_valid: d.in_valid,
            frag: d.txn,
            out_ready: d.out_ready,
            cfg_valid: false,
            cfg_addr: rng.bits(9) as u32,
            cfg_data: 0,
        };
        let o = u.eval(&inp);
        if o.out_valid && inp.out_ready {
            let f: Fragment = sent.pop_front().expect("output without input");
            assert_eq!(o.out, addr_gen_in(&c, &planes[f.plane as usize], f.x, f.y, f.coords()));
            assert_eq!(o.tag, f.tag);
            got += 1;
        }
        if inp.in_valid && o.in_ready {
            sent.push_back(inp.frag);
        }
        drv.observe(o.in_ready);
        u.tick(&inp);
    }
    assert!(got > 10_000);
}

fn arb_unit_vec() -> impl Strategy<Value = [f64; 3]> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_filter_map("non-zero", |(x, y, z)| {
        let n = (x * x + y * y + z * z).sqrt();
        (n > 1e-3).then(|| [x / n, y / n, z / n])
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Whatever the plane, texture, wrap mode and fragment (on the plane or not), every
    /// address lies inside its own level of its own texture.
    #[test]
    fn every_address_lies_inside_its_level(
        n in arb_unit_vec(), t in arb_unit_vec(), dist in -50.0f64..50.0, s in 0.01f64..500.0,
        lw in 0u32..=12, lh in 0u32..=12, wu in 0u32..3, wv in 0u32..3, lay in 0u32..3, du in 0u32..4, dv in 0u32..4,
        exact in any::<bool>(), bias in -8.0f64..8.0, px in proptest::collection::vec((any::<u16>(), any::<u16>()), 64),
    ) {
        // U, V orthonormal and perpendicular to n.
        let u = { let d = t[0]*n[0] + t[1]*n[1] + t[2]*n[2]; let v = [t[0]-d*n[0], t[1]-d*n[1], t[2]-d*n[2]]; let l = (v[0]*v[0]+v[1]*v[1]+v[2]*v[2]).sqrt(); prop_assume!(l > 1e-3); [v[0]/l, v[1]/l, v[2]/l] };
        let v = [n[1]*u[2]-n[2]*u[1], n[2]*u[0]-n[0]*u[2], n[0]*u[1]-n[1]*u[0]];
        let a = [n[0]*dist, n[1]*dist, n[2]*dist];
        let poly = vec![[a[0]+u[0]*5.0, a[1]+u[1]*5.0, a[2]+u[2]*5.0], [a[0]+v[0]*5.0, a[1]+v[1]*5.0, a[2]+v[2]*5.0], [a[0]-u[0]*5.0, a[1]-u[1]*5.0, a[2]-u[2]*5.0]];
        let code = |w: u32| [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp][w as usize];
        let spec = plane(poly, u, v, a, s, [code(wu), code(wv)]);
        let setup = PlaneSetup::new(&cam(), if exact { LodMode::Exact } else { LodMode::Z2 }, bias, &spec);
        let layout = Layout::from_code(lay);
        let c = cfg();
        let pyr = pyramid(lw, lh);
        let tex = PlaneTexture { pyramid: &pyr, wrap: spec.wrap, contour: false, layout, base: 4096, d: [du, dv] };
        let Ok(dp) = plane_state(&c, &setup, 640, 480, &tex) else { return Ok(()); };
        let (lb, used) = level_layout(&c, lw, lh, layout, 4096);
        for (x, y) in px {
            let o = addr_gen(&c, &dp.state, x as u32 % 700, y as u32 % 520);
            let last = lw.max(lh);
            prop_assert!(o.fine <= last && o.coarse <= last && o.coarse >= o.fine);
            for (k, addr) in o.addr.iter().enumerate() {
                let level = if k < 4 { o.fine } else { o.coarse } as usize;
                let end = if level as u32 == last { 4096 + used } else { lb[level + 1] as u64 };
                prop_assert!((*addr as u64) >= lb[level] as u64 && (*addr as u64) < end, "address {} outside level {} [{}, {})", addr, level, lb[level], end);
            }
            prop_assert!(o.alpha_f < 1 << c.weight_bits && o.gamma < 1 << c.lod_frac_bits);
        }
    }
}

/// Section 15.6's voxel address is section 15.2's bricked layout (`tex_volume::brick`,
/// the layout's own definition), for every line size and a spread of volume shapes.
#[test]
fn voxel_addresses_are_the_bricked_layout() {
    let mut rng = tex_sim::SplitMix64::new(11);
    for t in 2..=4 {
        let c = AddrConfig { tile_bits: t, ..cfg() };
        for log2 in [[0, 0, 0], [4, 4, 4], [5, 3, 1], [2, 6, 7], [9, 9, 9], [1, 0, 5], [8, 2, 0]] {
            let mut lb = [0u32; LEVELS];
            lb[0] = 0x40_0000;
            let p = PlaneState {
                volume: true,
                log2_w: log2[0],
                log2_h: log2[1],
                log2_d: log2[2],
                level_base: lb,
                ..Default::default()
            };
            let layout = tex_volume::brick::BrickLayout::new(t, log2).unwrap();
            for _ in 0..2000 {
                let [x, y, z] = log2.map(|l| rng.below(1 << l) as u32);
                let want = layout.address(u64::from(lb[0]), x, y, z, c.addr_bits);
                assert_eq!(voxel_address(&c, &p, x, y, z) as u64, want, "T={t} {log2:?} ({x}, {y}, {z})");
            }
        }
    }
}

/// A volume plane with `u = x + 3/4`, `v = y + 3/4` and `r` rising along x: the slices,
/// gamma and the eight addresses are what 15.6 says, and u, v are read on level 0 for
/// both quads.
#[test]
fn a_volume_plane_reads_two_adjacent_slices() {
    let c = cfg();
    let w = 1i64 << 20;
    let mut lb = [0u32; LEVELS];
    lb[0] = 0x1000;
    for wrap_r in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
        let p = PlaneState {
            volume: true,
            au: w,
            cu: 3 * w / 4,
            bv: w,
            cv: 3 * w / 4,
            cw: w,
            ar: w / 8,
            cr: w / 8 * 3 - w / 16,
            uv_shift: 2 * c.mant_bits as i32 - 1,
            log2_w: 4,
            log2_h: 4,
            log2_d: 3,
            wrap_r,
            layout: Layout::Morton,
            level_base: lb,
            ..Default::default()
        };
        let layout = tex_volume::brick::BrickLayout::new(c.tile_bits, [4, 4, 3]).unwrap();
        for y in [0u32, 5, 15] {
            for x in 0..16u32 {
                let o = addr_gen(&c, &p, x, y);
                // r = 3/8 - 1/16 + x/8; r - 1/2 = x/8 - 3/16.
                let rr = x as f64 / 8.0 - 3.0 / 16.0;
                let i = rr.floor() as i64;
                let k = [wrap(i, 3, wrap_r), wrap(i + 1, 3, wrap_r)];
                let f = rr - rr.floor();
                let g = if k[0] == k[1] { 0.0 } else { f * (1u64 << c.lod_frac_bits) as f64 };
                assert!((o.gamma as f64 - g).abs() <= 1.0, "x={x} {wrap_r:?}: gamma {} want {g}", o.gamma);
                assert_eq!((o.fine, o.coarse), (k[0] & 15, k[1] & 15), "x={x} {wrap_r:?}");
                assert_eq!((o.lod, o.alpha_f, o.beta_f), (0, o.alpha_c, o.beta_c));
                let q = 1i64 << (c.weight_bits - 2);
                assert!((o.alpha_f as i64 - q).abs() <= 1 && (o.beta_f as i64 - q).abs() <= 1, "{o:?}");
                for (n, a) in o.addr.iter().enumerate() {
                    let (xi, yi) = ((x + (n as u32 & 1)) & 15, (y + (n as u32 >> 1 & 1)) & 15);
                    let want = layout.address(0x1000, xi, yi, k[n / 4], c.addr_bits);
                    assert_eq!(*a as u64, want, "x={x} y={y} texel {n} {wrap_r:?}");
                }
            }
        }
    }
}

/// What a coordinate fragment must read (section 15.10), in f64: the level's coordinate
/// `u / 2^level - 1/2` in units of `2^-W` rounded half up (exact in f64 for these ranges),
/// its integer part and fraction.
fn coord_axis(c: &AddrConfig, u: i64, level: u32) -> (i64, u32) {
    let x = u as f64 / (1u64 << (c.coord_frac_bits + level)) as f64 - 0.5;
    let val = (x * (1u64 << c.weight_bits) as f64 + 0.5).floor() as i64;
    (val >> c.weight_bits, (val & ((1 << c.weight_bits) - 1)) as u32)
}

/// A plane whose linear forms are nonsense (W = 0 everywhere): a coordinate fragment
/// must not read them.
fn texture_plane(layout: Layout, wrap: [WrapMode; 2], log2: [u32; 2]) -> PlaneState {
    let mut level_base = [0u32; LEVELS];
    for (k, b) in level_base.iter_mut().enumerate() {
        *b = 0x4000 + (k as u32) * 0x1_0000;
    }
    PlaneState {
        au: 12345,
        bv: -777,
        cw: 0,
        uv_shift: -100,
        lod_k: 1 << 18,
        lod_exact: true,
        log2_w: log2[0],
        log2_h: log2[1],
        wrap_u: wrap[0],
        wrap_v: wrap[1],
        layout,
        level_base,
        ..Default::default()
    }
}

#[test]
fn coordinate_fragments_read_the_texels_their_coordinates_name() {
    let c = cfg();
    let (l, cf) = (c.lod_frac_bits, c.coord_frac_bits);
    let mut rng = tex_sim::SplitMix64::new(77);
    let mut checked = 0;
    for layout in [Layout::Tiled, Layout::Linear, Layout::Morton] {
        for wrap_u in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
            let p = texture_plane(layout, [wrap_u, WrapMode::Repeat], [8, 6]);
            for k in 0..400 {
                // Texel centres first (weights 0), then anywhere, LOD from magnified to
                // past the last level.
                let (u, v) = if k < 50 {
                    ((((k * 7) as i64 % 300 - 20) << cf) + (1 << (cf - 1)), ((k as i64 % 64) << cf) + (1 << (cf - 1)))
                } else {
                    (rng.below(600 << cf) as i64 - (200 << cf), rng.below(200 << cf) as i64 - (50 << cf))
                };
                let lod = rng.below(14 << l) as i64 - (3 << l);
                let co = Coords { u, v, r: rng.next_u64() as i64, lod };
                let o = addr_gen_in(&c, &p, rng.below(640) as u32, rng.below(480) as u32, Some(&co));
                let (mag, last) = (lod < 0, p.last_level());
                let fine = if mag { 0 } else { ((lod >> l) as u32).min(last) };
                let coarse = (fine + 1).min(last);
                let gamma = if mag || fine == last { 0 } else { (lod & ((1 << l) - 1)) as u32 };
                assert_eq!((o.fine, o.coarse, o.gamma), (fine, coarse, gamma), "{co:?}");
                assert_eq!(o.lod, (lod & ((1 << c.lod_bits()) - 1)) as u32);
                for (q, level) in [fine, coarse].into_iter().enumerate() {
                    let (iu, a) = coord_axis(&c, u, level);
                    let (iv, b) = coord_axis(&c, v, level);
                    let (alpha, beta) = if q == 0 { (o.alpha_f, o.beta_f) } else { (o.alpha_c, o.beta_c) };
                    assert_eq!((alpha, beta), (a, b), "{co:?} level {level}");
                    if k < 50 && q == 0 && fine == 0 {
                        assert_eq!((a, b), (0, 0), "a texel centre has zero weights");
                    }
                    let (lw, lh) = (8u32.saturating_sub(level), 6u32.saturating_sub(level));
                    for n in 0..4 {
                        let i = wrap(iu + (n & 1), lw, p.wrap_u);
                        let j = wrap(iv + (n >> 1), lh, p.wrap_v);
                        assert_eq!(o.addr[q * 4 + n as usize], texel_address(&c, &p, level, i, j), "{co:?} texel {n}");
                    }
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 3600);
}

#[test]
fn coordinate_fragments_on_a_volume_read_the_slices_of_their_r() {
    let c = cfg();
    let (w, l, cf) = (c.weight_bits, c.lod_frac_bits, c.coord_frac_bits);
    let layout = tex_volume::brick::BrickLayout::new(c.tile_bits, [5, 4, 3]).unwrap();
    let mut rng = tex_sim::SplitMix64::new(78);
    for wrap_r in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
        let p = PlaneState {
            volume: true,
            log2_d: 3,
            wrap_r,
            wrap_u: WrapMode::Clamp,
            ..texture_plane(Layout::Morton, [WrapMode::Clamp, WrapMode::Repeat], [5, 4])
        };
        for k in 0..500 {
            // Slice centres (gamma 0 on the first quad's slice) and boundaries first.
            let r = match k {
                0..=15 => ((k as i64 - 4) << cf) + (1 << (cf - 1)),
                16..=31 => (k as i64 - 20) << cf,
                _ => rng.below(16 << cf) as i64 - (4 << cf),
            };
            let (u, v) = (rng.below(40 << cf) as i64 - (4 << cf), rng.below(20 << cf) as i64);
            let co = Coords { u, v, r, lod: rng.bits(c.lod_bits()) as i64 };
            let o = addr_gen_in(&c, &p, 0, 0, Some(&co));
            let (ir, fr) = coord_axis(&c, r, 0);
            let ks = [wrap(ir, 3, wrap_r), wrap(ir + 1, 3, wrap_r)];
            let gamma = if ks[0] == ks[1] { 0 } else { ((fr as u64) << l >> w) as u32 };
            if k < 16 {
                assert_eq!(fr, 0, "slice centre");
            }
            assert_eq!((o.fine, o.coarse, o.gamma, o.lod), (ks[0], ks[1], gamma, 0), "{co:?} {wrap_r:?}");
            let (iu, a) = coord_axis(&c, u, 0);
            let (iv, b) = coord_axis(&c, v, 0);
            assert_eq!((o.alpha_f, o.beta_f, o.alpha_c, o.beta_c), (a, b, a, b));
            for (n, addr) in o.addr.iter().enumerate() {
                let x = wrap(iu + (n as i64 & 1), 5, WrapMode::Clamp);
                let y = wrap(iv + (n as i64 >> 1 & 1), 4, WrapMode::Repeat);
                let want = layout.address(p.level_base[0] as u64, x, y, ks[n / 4], c.addr_bits);
                assert_eq!(*addr as u64, want, "{co:?} texel {n}");
            }
        }
    }
}

#[test]
fn coordinate_fragments_at_the_ports_extremes_saturate_and_wrap() {
    let c = cfg();
    let (cb, cf) = (c.coord_bits, c.coord_frac_bits);
    let lo = -(1i64 << (cb - 1));
    let hi = (1i64 << (cb - 1)) - 1;
    for wrap_u in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
        let p = texture_plane(Layout::Tiled, [wrap_u, WrapMode::Clamp], [10, 10]);
        for (u, v) in [(lo, hi), (hi, lo), (0, 0), (lo, lo)] {
            // Only the low coord_bits count: a value beyond them is cut as the port cuts it.
            for extra in [0i64, 1 << cb] {
                let co = Coords { u: u + extra, v, r: 0, lod: 0 };
                let o = addr_gen_in(&c, &p, 0, 0, Some(&co));
                let (iu, _) = coord_axis(&c, u, 0);
                let (iv, _) = coord_axis(&c, v, 0);
                assert_eq!(o.addr[0], texel_address(&c, &p, 0, wrap(iu, 10, wrap_u), wrap(iv, 10, WrapMode::Clamp)));
            }
        }
    }
    // The quantiser rounds to nearest, saturates at the port's range and refuses NaN.
    let q = Coords::quantise(&c, 2.5, -1e30, 1e30, 100.0).unwrap();
    assert_eq!((q.u, q.v, q.r), (5 << (cf - 1), lo, hi));
    assert_eq!(q.lod, (1 << (c.lod_bits() - 1)) - 1);
    assert!(Coords::quantise(&c, f64::NAN, 0.0, 0.0, 0.0).is_none());
    assert!(Coords::quantise(&c, 0.0, 0.0, 0.0, f64::INFINITY).is_none());
}

#[test]
fn coordinate_parameters_are_validated() {
    for (cb, cf, ok) in [
        (32, 16, true),
        (48, 24, true),
        (62, 16, false),
        (32, 8, false),
        (17, 16, false),
        (20, 10, true),
        (20, 9, false),
    ] {
        let c = AddrConfig { coord_bits: cb, coord_frac_bits: cf, ..cfg() };
        assert_eq!(c.validate().is_ok(), ok, "coord_bits {cb}, coord_frac_bits {cf}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Stage 6's split address (level constants once, a u part plus a v part) is eq. 8's
    /// `texel_address` for every layout, tile size, level, grid offset and index, the
    /// indices beyond the level included.
    #[test]
    fn the_split_address_is_texel_address(
        lw in 0u32..=13, lh in 0u32..=13, lay in 0u32..3, t in 2u32..=4, level in 0u32..=15,
        d_u in any::<u32>(), d_v in any::<u32>(), base in any::<u32>(), iu in any::<u32>(), iv in any::<u32>(),
    ) {
        let layout = [Layout::Tiled, Layout::Linear, Layout::Morton][lay as usize];
        let cfg = AddrConfig { tile_bits: t, ..Default::default() };
        let mut level_base = [0u32; LEVELS];
        level_base[level as usize] = base;
        let p = PlaneState { log2_w: lw, log2_h: lh, layout, d_u, d_v, level_base, ..Default::default() };
        let g = LevelGeom::of(&p, level);
        let split = ((g.base + g.off_u(t, layout, iu) + g.off_v(t, layout, iv)) & mask(cfg.addr_bits)) as u32;
        prop_assert_eq!(split, texel_address(&cfg, &p, level, iu, iv));
    }
}

proptest! {
    /// The 64-bit saturation the stages use is the 128-bit one, at every width and at
    /// the range's edges.
    #[test]
    fn sat64_is_sat(v in prop_oneof![any::<i64>(), -70i64..70, Just(i64::MIN), Just(i64::MAX)], bits in 1u32..=70) {
        prop_assert_eq!(sat64(v, bits) as i128, sat(v as i128, bits.min(127)));
    }
}
