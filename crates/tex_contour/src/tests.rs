use super::*;
use proptest::prelude::*;
use tex_sim::stim::Driver;
use tex_sim::Unit;

fn cfg() -> ContourConfig {
    ContourConfig::default()
}

/// Raw lod_i code of a LOD given in 1/256 levels (exact for `lod_frac_bits >= 8`).
fn lod_code(c: &ContourConfig, lod_256: i64) -> u32 {
    let l = c.lod_frac_bits as i64;
    let code = if l >= 8 { lod_256 << (l - 8) } else { lod_256 >> (8 - l) };
    (code as u64 & ((1u64 << c.lod_bits()) - 1)) as u32
}

#[test]
fn centre_maps_to_half_and_hand_value() {
    let c = cfg();
    // t = 127.5 codes (t_ext = 2040) is the contour: it stays at one half, 127.5 rounds up.
    assert_eq!(contour(&c, [0, 0, 0, 128], 2040, lod_code(&c, -3 * 256), true)[3], 128);
    // lod = -3, t_ext = 2244 (140.25 codes): (140.25 - 127.5) * 8 + 127.5 = 229.5 -> 230.
    assert_eq!(contour(&c, [0, 0, 0, 140], 2244, lod_code(&c, -3 * 256), true)[3], 230);
    // lod = -2.5: k = 2, g' = 0.5, slope 4 * 1.5 = 6: (130 - 127.5) * 6 + 127.5 = 142.5 -> 143.
    assert_eq!(contour(&c, [0, 0, 0, 130], 130 * 16, lod_code(&c, -640), true)[3], 143);
}

#[test]
fn ordinary_texture_and_minification_pass_through() {
    let c = cfg();
    let rgbt = [1, 2, 3, 200];
    assert_eq!(contour(&c, rgbt, 17, lod_code(&c, -1000), false), rgbt);
    assert_eq!(contour(&c, rgbt, 17, lod_code(&c, 0), true), rgbt);
    assert_eq!(contour(&c, rgbt, 17, lod_code(&c, 300), true), rgbt);
}

#[test]
fn most_negative_lod_saturates_without_overflow() {
    let c = cfg();
    let most_neg = 1u32 << (c.lod_bits() - 1);
    assert!(c.lod_value(most_neg) < 0);
    assert_eq!(contour(&c, [0, 0, 0, 0], 2041, most_neg, true)[3], 255);
    assert_eq!(contour(&c, [0, 0, 0, 0], 2039, most_neg, true)[3], 0);
}

#[test]
fn eq7_slope_error_against_eq5_is_the_documented_6_1_percent() {
    // 2^g' is convex and meets 1 + g' at g' = 0 and 1, so eq. 7's slope is high by
    // (1 + g')/2^g' - 1, worst at g' = 1/ln 2 - 1 = 0.443: +6.15%.
    let (worst, at) = (0..=10_000)
        .map(|i| {
            let g = i as f64 / 10_000.0;
            ((1.0 + g) / g.exp2() - 1.0, g)
        })
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert!((worst - 0.0615).abs() < 5e-4, "worst slope error {worst}");
    assert!((at - (1.0 / std::f64::consts::LN_2 - 1.0)).abs() < 1e-3);
    let c = cfg();
    // The same in the f64 forms: a point just off the contour at lod = -(4 + 0.443).
    let (t, lod) = (127.5 + 0.5, -(4.0 + at));
    let d5 = eq5_f64(&c, t, lod) - 127.5;
    let d7 = eq7_f64(&c, t, lod) - 127.5;
    assert!((d7 / d5 - 1.0 - worst).abs() < 1e-9);
}

#[test]
fn stage2_in_i64_is_the_i128_form_on_every_default_t() {
    // Every extended T at every shift, with fractions that include the rounding ties
    // (g' = 0) and the extremes: random inputs meet a tie once in 2^15.
    let c = cfg();
    let l = c.lod_frac_bits;
    for k in 0..=c.kmax() + 1 {
        for g in [0u32, 1, 1 << (l - 1), (1 << l) - 1] {
            let lod = (-(((k << l) + g) as i64)) as u32 & ((1 << c.lod_bits()) - 1);
            for t in 0..=(255u32 << c.guard_bits) {
                let s = stage1(&c, t, lod, true);
                assert_eq!(stage2(&c, s.p, s.kc), stage2_wide(&c, s.p, s.kc), "t_ext {t}, lod code {lod}");
            }
        }
    }
}

proptest! {
    #[test]
    fn fixed_point_is_eq7_rounded_once(t_ext in 0u32..=4080, lod_256 in -4096i64..0) {
        // Every intermediate is exact; only the final rounding remains: error <= 1/2 code.
        let c = cfg();
        let got = contour(&c, [0; 4], t_ext, lod_code(&c, lod_256), true)[3] as f64;
        let want = eq7_f64(&c, t_ext as f64 / 16.0, lod_256 as f64 / 256.0);
        prop_assert!((got - want).abs() <= 0.5, "got {} want {}", got, want);
    }

    #[test]
    fn monotone_in_t(a in 0u32..=4080, b in 0u32..=4080, lod_256 in -4096i64..0) {
        let c = cfg();
        let (lo, hi) = (a.min(b), a.max(b));
        let l = lod_code(&c, lod_256);
        prop_assert!(contour(&c, [0; 4], lo, l, true)[3] <= contour(&c, [0; 4], hi, l, true)[3]);
    }

    #[test]
    fn sharper_when_magnifying_more(t_ext in 0u32..=4080, l1 in -4096i64..0, l2 in -4096i64..0) {
        // More magnification pushes T away from one half, never toward it.
        let c = cfg();
        let (weak, strong) = (l1.max(l2), l1.min(l2));
        let a = contour(&c, [0; 4], t_ext, lod_code(&c, weak), true)[3] as i64;
        let b = contour(&c, [0; 4], t_ext, lod_code(&c, strong), true)[3] as i64;
        if t_ext >= 2040 { prop_assert!(b >= a); } else { prop_assert!(b <= a); }
    }

    #[test]
    fn stage2_in_i64_is_the_i128_form(t in any::<u32>(), lod in any::<u32>(), edge in any::<bool>()) {
        // The defaults, and the widest widths the i64 form takes (p_bits + kmax = 61), on
        // any extended T and any LOD code: the same code as the i128 form.
        let c = if edge { ContourConfig { texel_bits: 12, guard_bits: 10, lod_frac_bits: 12, ..cfg() } } else { cfg() };
        prop_assert_eq!(c.p_bits() + c.kmax(), if edge { 61 } else { 39 });
        let s = stage1(&c, t % ((((1u32 << c.texel_bits) - 1) << c.guard_bits) + 1), lod, true);
        prop_assert_eq!(stage2(&c, s.p, s.kc), stage2_wide(&c, s.p, s.kc));
    }

    #[test]
    fn clamping_the_shift_is_exact(t_ext in 0u32..=4095, extra in 0u32..40) {
        let c = cfg();
        let s = stage1(&c, t_ext, lod_code(&c, -((c.kmax() as i64) << 8)), true);
        prop_assert_eq!(s.kc, c.kmax());
        // An unclamped wider shift gives the same code.
        let wide = {
            let gl = c.guard_bits + c.lod_frac_bits;
            let q = (s.p as i128) << (c.kmax() + extra);
            ((q + (255i128 << gl) + (1i128 << gl)) >> (gl + 1)).clamp(0, 255) as u32
        };
        prop_assert_eq!(stage2(&c, s.p, s.kc), wide);
    }
}

#[test]
fn pipeline_matches_function_under_backpressure() {
    let c = cfg();
    let mut u = ContourUnit::new(c);
    let mut drv: Driver<ContourTxn> = Driver::new(9, 300);
    let mut sent = std::collections::VecDeque::new();
    let mut received = 0;
    for _ in 0..20_000 {
        let d = drv.next(|r| unit::random_txn(&c, r));
        let inp = ContourIn { in_valid: d.in_valid, txn: d.txn, out_ready: d.out_ready };
        let out = u.eval(&inp);
        if out.out_valid && inp.out_ready {
            let t: ContourTxn = sent.pop_front().expect("output without input");
            assert_eq!(out.rgbt, contour(&c, t.rgbt, t.t_ext, t.lod, t.contour));
            assert_eq!(out.tag, t.tag);
            received += 1;
        }
        if inp.in_valid && out.in_ready {
            sent.push_back(inp.txn);
        }
        drv.observe(out.in_ready);
        u.tick(&inp);
    }
    assert!(received > 5_000);
}
