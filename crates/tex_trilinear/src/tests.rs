use super::*;
use proptest::prelude::*;
use tex_sim::stim::Driver;
use tex_sim::Unit;

fn cfg() -> AluConfig {
    AluConfig::default()
}

/// Random texels and weights of `cfg()`'s widths (W-bit alpha, beta; L-bit gamma).
fn arb_input() -> impl Strategy<Value = (Quads, Weights)> {
    let c = cfg();
    let (wm, lm) = ((1u32 << c.weight_bits) - 1, (1u32 << c.lod_frac_bits) - 1);
    (any::<[[[u8; 4]; 4]; 2]>(), any::<[u16; 5]>()).prop_map(move |(t, w)| {
        let mut texels = [[[0u32; 4]; 4]; 2];
        for l in 0..2 {
            for q in 0..4 {
                for c in 0..4 {
                    texels[l][q][c] = t[l][q][c] as u32;
                }
            }
        }
        let w = Weights {
            alpha_f: w[0] as u32 & wm,
            beta_f: w[1] as u32 & wm,
            alpha_c: w[2] as u32 & wm,
            beta_c: w[3] as u32 & wm,
            gamma: w[4] as u32 & lm,
        };
        (texels, w)
    })
}

#[test]
fn hand_computed_half_blend() {
    // t00 = 0, t10 = 255, alpha = 1/2 (2^(W-1)): row = 2^(W-1) * 255 (W fraction bits) ->
    // 2040 at G = 4; beta = gamma = 0 keep it; 127.5 rounds half up to 128, t_ext = 2040.
    let mut t = [[[0u32; 4]; 4]; 2];
    t[0][1] = [255; 4];
    let w = Weights { alpha_f: 1 << (cfg().weight_bits - 1), ..Default::default() };
    let (rgbt, ext) = trilinear(&cfg(), &t, &w);
    assert_eq!(rgbt, [128; 4]);
    assert_eq!(ext, 2040);
}

#[test]
fn literal_4d_is_not_convex() {
    // The printed (4d) extrapolates past f(u+1,v+1): with f01 = 0, f11 = 255, alpha = 0.9
    // it gives 484.5, outside [0, 255].
    let top = paper_literal_top(0.0, 255.0, 0.9);
    assert!(top > 255.0, "literal 4d gave {top}");
    // The corrected form stays inside.
    let corrected = 0.0 + 0.9 * (255.0 - 0.0);
    assert!((0.0..=255.0).contains(&corrected));
}

#[test]
fn error_against_f64_meets_target() {
    // The inputs of `tmu error` (10^6 samples, its default seed), whose table is
    // docs/ARCHITECTURE.md section 9.
    let (max, mean) = measure_error(&cfg(), 1_000_000, 0x5eed);
    eprintln!("default widths: max {max:.6} LSB, mean {mean:.6} LSB");
    // Target from issue 2: max <= 0.75 LSB, mean <= 0.27 LSB over >= 10^6 inputs.
    assert!(max <= 0.75, "max error {max} LSB");
    assert!(mean <= 0.27, "mean error {mean} LSB");
    // The analytic bound of docs/ARCHITECTURE.md section 4: 0.5 + 2 * 2^-(G+1).
    assert!(max <= error_bound_lsb(&cfg()) + 1e-12);
    // Pinned just above what the datapath measures today at the default W 9, L 10 (max
    // 0.557928, mean 0.250336 on these inputs; 0.560186, 0.250260 at W 8, L 8), with a
    // margin of 0.001 LSB on the max and 0.0002 on the mean: a rounding change that costs
    // more than that fails here, even inside the target.
    assert!(max <= 0.557928 + 0.001, "max error {max} LSB: above today's 0.557928 + 0.001");
    assert!(mean <= 0.250336 + 0.0002, "mean error {mean} LSB: above today's 0.250336 + 0.0002");
}

#[test]
fn guard_bits_equal_to_weight_bits_make_stage1_exact() {
    // With G = W, S1 does not round, so only S2's 2^-(G+1) and the final 0.5 remain.
    let c = AluConfig { guard_bits: cfg().weight_bits, ..cfg() };
    let (max, _) = measure_error(&c, 100_000, 1);
    assert!(max <= 0.5 + 0.5f64.powi(c.guard_bits as i32 + 1) + 1e-12, "max {max}");
    assert!(max > 0.5, "S2 rounding should be visible: max {max}");
}

#[test]
fn config_validation() {
    assert!(cfg().validate().is_ok());
    assert!(AluConfig { guard_bits: cfg().weight_bits, ..cfg() }.validate().is_ok());
    assert!(AluConfig { guard_bits: cfg().weight_bits + 1, ..cfg() }.validate().is_err());
    assert!(AluConfig { texel_bits: 0, ..cfg() }.validate().is_err());
}

proptest! {
    #[test]
    fn result_inside_texel_range((t, w) in arb_input()) {
        let (rgbt, ext) = trilinear(&cfg(), &t, &w);
        for c in 0..4 {
            let vals = t.iter().flat_map(|l| l.iter().map(move |q| q[c]));
            let lo = vals.clone().min().unwrap();
            let hi = vals.max().unwrap();
            prop_assert!(lo <= rgbt[c] && rgbt[c] <= hi);
            if c == 3 {
                prop_assert!(lo << 4 <= ext && ext <= hi << 4);
            }
        }
    }

    #[test]
    fn constant_texture_filters_to_itself(v in any::<[u8; 4]>(), (_, w) in arb_input()) {
        let texel = [v[0] as u32, v[1] as u32, v[2] as u32, v[3] as u32];
        let t = [[texel; 4]; 2];
        let (rgbt, ext) = trilinear(&cfg(), &t, &w);
        prop_assert_eq!(rgbt, texel);
        prop_assert_eq!(ext, texel[3] << 4);
    }

    #[test]
    fn zero_weights_return_first_texel((t, _) in arb_input()) {
        let (rgbt, _) = trilinear(&cfg(), &t, &Weights::default());
        prop_assert_eq!(rgbt, t[0][0]);
    }

    #[test]
    fn texel_centres_are_exact((t, w) in arb_input(), du in 0usize..2, dv in 0usize..2) {
        // A weight of 0 selects the first operand of a lerp; a fragment on the centre of
        // texel (du, dv) of the fine level with gamma = 0 must return it exactly. Shift the
        // quad so that texel is t00.
        let mut s = t;
        s[0][0] = t[0][dv * 2 + du];
        let w = Weights { alpha_f: 0, beta_f: 0, gamma: 0, ..w };
        prop_assert_eq!(trilinear(&cfg(), &s, &w).0, t[0][dv * 2 + du]);
    }

    #[test]
    fn swapping_operands_mirrors_weights((t, w) in arb_input()) {
        prop_assume!(w.alpha_f > 0 && w.beta_f > 0 && w.gamma > 0 && w.alpha_c > 0 && w.beta_c > 0);
        let c = cfg();
        let base = trilinear(&c, &t, &w);
        // Swap u: t00 <-> t10, t01 <-> t11 on both levels, alpha -> 2^W - alpha.
        let mut su = t;
        for l in 0..2 { su[l] = [t[l][1], t[l][0], t[l][3], t[l][2]]; }
        let (one_w, one_l) = (1u32 << c.weight_bits, 1u32 << c.lod_frac_bits);
        let wu = Weights { alpha_f: one_w - w.alpha_f, alpha_c: one_w - w.alpha_c, ..w };
        prop_assert_eq!(trilinear(&c, &su, &wu), base);
        // Swap v: rows, beta -> 2^W - beta.
        let mut sv = t;
        for l in 0..2 { sv[l] = [t[l][2], t[l][3], t[l][0], t[l][1]]; }
        let wv = Weights { beta_f: one_w - w.beta_f, beta_c: one_w - w.beta_c, ..w };
        prop_assert_eq!(trilinear(&c, &sv, &wv), base);
        // Swap levels: gamma -> 2^L - gamma.
        let sl = [t[1], t[0]];
        let wl = Weights { alpha_f: w.alpha_c, beta_f: w.beta_c, alpha_c: w.alpha_f, beta_c: w.beta_f, gamma: one_l - w.gamma };
        prop_assert_eq!(trilinear(&c, &sl, &wl), base);
    }

    #[test]
    fn monotone_in_gamma((t, w) in arb_input(), (_, w2) in arb_input()) {
        // Raising gamma moves every channel toward the coarse level's value and never
        // past it: the blend is monotone in the LOD fraction.
        let c = cfg();
        let g2 = w2.gamma;
        let (g_lo, g_hi) = if w.gamma <= g2 { (w.gamma, g2) } else { (g2, w.gamma) };
        let lo = trilinear(&c, &t, &Weights { gamma: g_lo, ..w }).0;
        let hi = trilinear(&c, &t, &Weights { gamma: g_hi, ..w }).0;
        for ch in 0..4 {
            let fine = stage2_level(&c, stage1_rows(&c, &t[0], w.alpha_f, ch), w.beta_f);
            let coarse = stage2_level(&c, stage1_rows(&c, &t[1], w.alpha_c, ch), w.beta_c);
            if coarse >= fine {
                prop_assert!(lo[ch] <= hi[ch]);
            } else {
                prop_assert!(lo[ch] >= hi[ch]);
            }
        }
    }
}

/// Scoreboard: under random valid gaps and backpressure the pipeline delivers every
/// accepted transaction once, in order, with the function's value, and with the
/// documented latency when nothing stalls.
#[test]
fn pipeline_matches_function_under_backpressure() {
    let c = cfg();
    let mut u = TrilinearUnit::new(c);
    u.reset();
    let mut drv: Driver<TrilinearTxn> = Driver::new(42, 500);
    let mut sent = std::collections::VecDeque::new();
    let mut received = 0u64;
    for _ in 0..20_000 {
        let d = drv.next(|r| unit::random_txn(&c, r));
        let inp = TrilinearIn { in_valid: d.in_valid, txn: d.txn, out_ready: d.out_ready };
        let out = u.eval(&inp);
        if out.out_valid && inp.out_ready {
            let t: TrilinearTxn = sent.pop_front().expect("output without input");
            let (rgbt, ext) = trilinear(&c, &t.texels, &t.weights);
            assert_eq!((out.rgbt, out.t_ext, out.tag), (rgbt, ext, t.tag));
            received += 1;
        }
        if inp.in_valid && out.in_ready {
            sent.push_back(inp.txn);
        }
        drv.observe(out.in_ready);
        u.tick(&inp);
    }
    assert!(received > 5_000, "only {received} results");
    assert!(sent.len() <= 3);
}

#[test]
fn latency_is_three_cycles() {
    let c = cfg();
    let mut u = TrilinearUnit::new(c);
    let txn = TrilinearTxn { tag: 0xabc, ..Default::default() };
    let first = TrilinearIn { in_valid: true, txn, out_ready: true };
    let idle = TrilinearIn { in_valid: false, txn: TrilinearTxn::default(), out_ready: true };
    assert!(u.eval(&first).in_ready);
    u.tick(&first);
    for cyc in 1..=3 {
        let o = u.eval(&idle);
        assert_eq!(o.out_valid, cyc == unit::LATENCY, "cycle {cyc}");
        u.tick(&idle);
    }
}
