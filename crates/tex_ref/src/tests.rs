//! Hand-derived checks of each equation.

use super::*;
use proptest::prelude::*;
use std::collections::BTreeMap;
use tex_scene::Scene;

/// Camera 64x48 with fov_y = 90 degrees: f = 24 (up to tan's rounding).
fn cam90() -> Camera {
    Camera { width: 64, height: 48, fov_y_deg: 90.0 }
}

fn plane(u: [f64; 3], v: [f64; 3], a: [f64; 3], s: f64) -> PlaneSpec {
    PlaneSpec {
        name: String::new(),
        polygon: vec![a; 3],
        u_axis: u,
        v_axis: v,
        anchor: a,
        texels_per_unit: s,
        texture: "t".into(),
        wrap: [Wrap::Repeat; 2],
        contour: false,
        blend: false,
        wrap_r: None,
        texel_map: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn rel(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1e-300)
}

// ------------------------------------------------------------------ eq. 2

#[test]
fn eq2_fronto_parallel_is_linear_in_i() {
    // Plane z = 12, U = +X, V = -Y, anchor on the axis, s = 2 texels/unit, f = 24:
    // hit x = 12/24 * (i + 0.5 - 32), so u = i - 31.5 and v = j - 23.5 exactly.
    let p = plane([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 12.0], 2.0);
    let st = PlaneSetup::new(&cam90(), LodMode::Z2, 0.0, &p);
    for &(i, j) in &[(0, 0), (31, 23), (63, 47), (10, 40)] {
        let (u, v, w) = uv_matrix(&st, i as f64, j as f64);
        assert!(close(u, i as f64 - 31.5, 1e-12), "u({i},{j}) = {u}");
        assert!(close(v, j as f64 - 23.5, 1e-12), "v({i},{j}) = {v}");
        assert!(close(w, 2.0, 1e-12));
    }
    // The matrix itself: W constant, u depends on i only with slope s*Z/f = 1.
    assert!(st.m[0][2] == 0.0 && st.m[1][2] == 0.0);
    assert!(close(st.m[0][0] / st.m[2][2], 1.0, 1e-15));
    assert!(st.m[1][0] == 0.0 && st.m[0][1] == 0.0);
}

#[test]
fn eq2_tilted_plane_matches_ray_plane_intersection() {
    let cam = Camera { width: 640, height: 480, fov_y_deg: 60.0 };
    let n = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let u = n([0.8, 0.3, 0.52]);
    let v = n(cross(n([0.0, 0.6, -0.8]), u));
    let planes = [
        plane(u, v, [1.0, -2.0, 9.0], 37.0),
        plane([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], 16.0), // floor
        plane([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [-4.0, 6.0, 0.0], 16.0), // side wall
    ];
    for (k, p) in planes.iter().enumerate() {
        let st = PlaneSetup::new(&cam, LodMode::Exact, 0.0, p);
        let mut checked = 0;
        for &(i, j) in &[(0, 479), (639, 479), (320, 300), (5, 250), (600, 470), (200, 0)] {
            let (du, dv, dw) = uv_direct(&cam, p, i as f64, j as f64);
            let (mu, mv, mw) = uv_matrix(&st, i as f64, j as f64);
            if dw.is_nan() || dw <= 0.0 {
                continue;
            }
            checked += 1;
            assert!(rel(mw, dw, 1e-12), "plane {k} ({i},{j}): W {mw} vs {dw}");
            assert!(rel(mu, du, 1e-9), "plane {k} ({i},{j}): u {mu} vs {du}");
            assert!(rel(mv, dv, 1e-9), "plane {k} ({i},{j}): v {mv} vs {dv}");
        }
        assert!(checked >= 3, "plane {k}: too few pixels in front of the eye");
    }
}

// ------------------------------------------------------------------ eq. 3

#[test]
fn eq3_fronto_parallel_lod() {
    // Z = 12, s = 2, f = 24: one pixel is 0.5 units = 1 texel, lod = log2(s*Z/f) = 0.
    let p = plane([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 12.0], 2.0);
    let st = PlaneSetup::new(&cam90(), LodMode::Z2, 0.0, &p);
    let f = cam90().focal();
    let (_, _, w) = uv_matrix(&st, 31.5, 23.5); // the principal point
    assert!(close(st.lod_z2(w), (2.0 * 12.0 / f).log2(), 1e-12));
    assert!(close(st.lod_z2(w), 0.0, 1e-12));
    assert!(close(st.lod_exact(31.5, 23.5, w), 0.0, 1e-12));
    // Another distance: Z = 96, s = 5: lod = log2(5*96/24) = log2(20).
    let p2 = plane([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [3.0, 1.0, 96.0], 5.0);
    let st2 = PlaneSetup::new(&cam90(), LodMode::Z2, 0.0, &p2);
    let (_, _, w2) = uv_matrix(&st2, 31.5, 23.5);
    assert!(close(st2.lod_z2(w2), 20f64.log2(), 1e-12));
    // At the corner pixel (0, 0): d = (-31.5, 23.5, 24), |d|^2 = 2120.5, so
    // lod_exact - lod_z2 = log2(2120.5/576); the Z^2 form stays 0 on this plane.
    let (_, _, wc) = uv_matrix(&st, 0.0, 0.0);
    let want = (2120.5f64 / 576.0).log2();
    assert!(close(st.lod_z2(wc), 0.0, 1e-12));
    assert!(close(st.lod_exact(0.0, 0.0, wc) - st.lod_z2(wc), want, 1e-12));
    assert!(close(want, 1.880_263_766, 1e-9));
}

#[test]
fn eq3_bias_and_mode_selection_in_sample() {
    let p = plane([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 12.0], 2.0);
    let pyr = MipPyramid::build(tex_texture::procedural::solid(8, 8, [7; 4]).unwrap()).unwrap();
    let frag = Fragment { x: 0, y: 0, plane: 0, layer: 0, depth: 12.0 };
    let st = PlaneSetup::new(&cam90(), LodMode::Exact, 0.5, &p);
    let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
    assert!(close(s.lod, s.lod_exact + 0.5, 1e-15));
    let s7 = sample(&st, &pyr, &p, &frag, &RefOptions { lod_mode: Some(LodMode::Z2), ..Default::default() });
    assert!(close(s7.lod, s7.lod_z2 + 0.5, 1e-15));
    assert!(close(s.lod - s7.lod, (2120.5f64 / 576.0).log2(), 1e-12));
    assert_eq!(s.rgbt, [7.0; 4]);
}

// ----------------------------------------------------------- MIP, wrap

#[test]
fn mip_selection() {
    assert_eq!(select_mip(-0.5, 5), (0, 0, 0.0));
    assert_eq!(select_mip(-7.0, 5), (0, 0, 0.0));
    assert_eq!(select_mip(0.0, 5), (0, 1, 0.0));
    assert_eq!(select_mip(2.25, 5), (2, 3, 0.25));
    assert_eq!(select_mip(3.5, 5), (3, 4, 0.5));
    assert_eq!(select_mip(4.0, 5), (4, 4, 0.0));
    assert_eq!(select_mip(4.75, 5), (4, 4, 0.0));
    assert_eq!(select_mip(1e300, 5), (4, 4, 0.0));
    assert_eq!(select_mip(f64::INFINITY, 5), (4, 4, 0.0));
    assert_eq!(select_mip(0.5, 1), (0, 0, 0.0));
    assert_eq!(select_mip(f64::NAN, 3), (0, 1, 0.0));
}

#[test]
fn wrap_modes_at_the_edges() {
    use Wrap::*;
    // i = -1 -> size-1 for repeat, 0 for mirror and clamp.
    assert_eq!(wrap_index(-1, 4, Repeat), 3);
    assert_eq!(wrap_index(-1, 4, Mirror), 0);
    assert_eq!(wrap_index(-1, 4, Clamp), 0);
    // i = size -> 0 repeat, size-1 mirror and clamp.
    assert_eq!(wrap_index(4, 4, Repeat), 0);
    assert_eq!(wrap_index(4, 4, Mirror), 3);
    assert_eq!(wrap_index(4, 4, Clamp), 3);
    let mirror: Vec<u32> = (-9..=9).map(|i| wrap_index(i, 4, Mirror)).collect();
    assert_eq!(mirror, [0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1]);
    let repeat: Vec<u32> = (-5..=5).map(|i| wrap_index(i, 4, Repeat)).collect();
    assert_eq!(repeat, [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1]);
    assert_eq!(wrap_index(i64::MIN, 4, Clamp), 0);
    assert_eq!(wrap_index(i64::MAX, 4, Clamp), 3);
    assert_eq!(wrap_index(i64::MIN, 4, Mirror), wrap_index(0, 4, Mirror));
    for m in [Repeat, Mirror, Clamp] {
        assert_eq!(wrap_index(-3, 1, m), 0);
        assert_eq!(wrap_index(7, 1, m), 0);
    }
}

#[test]
fn texel_coordinates() {
    // Texel centres at integer + 0.5.
    assert_eq!(split_coord(0.5, 0), (0, 0.0));
    assert_eq!(split_coord(1.25, 0), (0, 0.75));
    assert_eq!(split_coord(0.0, 0), (-1, 0.5));
    assert_eq!(split_coord(3.0, 1), (1, 0.0));
    assert_eq!(split_coord(3.0, 2), (0, 0.25));
    assert_eq!(split_coord(-2.0, 1), (-2, 0.5));
    let tex = tex_texture::procedural::solid(4, 2, [0; 4]).unwrap();
    let (q, a, b) = level_coords(0.0, 2.25, 0, &tex, [Wrap::Repeat, Wrap::Clamp]);
    assert_eq!(q, [[3, 1], [0, 1], [3, 1], [0, 1]]);
    assert_eq!((a, b), (0.5, 0.75));
}

// ---------------------------------------------------------------- eq. 4

#[test]
fn bilinear_and_trilinear_by_hand() {
    // One channel carries the example, the others check the channel independence.
    let q = [[0, 10, 255, 1], [100, 10, 0, 1], [200, 10, 255, 1], [40, 10, 0, 1]];
    let r = bilinear(&q, 0.25, 0.5);
    // F_bottom = 0 + 0.25*100 = 25; F_top = 200 + 0.25*(40-200) = 160;
    // F = 25 + 0.5*(160-25) = 92.5.
    assert_eq!(r, [92.5, 10.0, 191.25, 1.0]);
    let c = [[10, 20, 30, 40]; 4];
    let t = trilinear(&q, &c, 0.25, 0.5, 0.9, 0.1, 0.2);
    // 92.5 + 0.2*(10 - 92.5) = 76.
    assert!(close(t[0], 76.0, 1e-12));
    assert!(close(t[1], 10.0 + 0.2 * 10.0, 1e-12));
    // Corner weights return corner texels.
    assert_eq!(bilinear(&q, 0.0, 0.0), q[0].map(f64::from));
    assert_eq!(bilinear(&q, 1.0, 0.0), q[1].map(f64::from));
    assert_eq!(bilinear(&q, 0.0, 1.0), q[2].map(f64::from));
    assert_eq!(bilinear(&q, 1.0, 1.0), q[3].map(f64::from));
}

#[test]
fn trilinear_through_sample_on_a_2x2_texture() {
    // Texture 2x2: t00 = 0, t10 = 100, t01 = 200, t11 = 40 in R. Level 1 is the 1x1
    // mean, (0 + 100 + 200 + 40 + 2) >> 2 = 85.
    let mut tex = tex_texture::procedural::solid(2, 2, [0, 0, 0, 255]).unwrap();
    tex.texels = vec![[0, 0, 0, 255], [100, 0, 0, 255], [200, 0, 0, 255], [40, 0, 0, 255]];
    let pyr = MipPyramid::build(tex).unwrap();
    assert_eq!(pyr.levels[1].texels[0][0], 85);
    // A hand-made setup: W = 1, u = i + 0.75, v = j + 1.0, lod = L0 = 0.2 (z2).
    let p = plane([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0; 3], 1.0);
    let mut st = PlaneSetup::new(&cam90(), LodMode::Z2, 0.0, &p);
    st.m = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.75, 1.0, 1.0]];
    st.l0 = 0.2;
    let frag = Fragment { x: 0, y: 0, plane: 0, layer: 0, depth: 1.0 };
    let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
    assert_eq!((s.u, s.v, s.w), (0.75, 1.0, 1.0));
    assert_eq!((s.fine, s.coarse), (0, 1));
    assert!(close(s.gamma, 0.2, 1e-15));
    // Fine: u_0 = 0.25 -> i = 0, alpha 0.25; v_0 = 0.5 -> j = 0, beta 0.5.
    assert_eq!((s.alpha_f, s.beta_f), (0.25, 0.5));
    assert_eq!(s.quad_f, [[0, 0], [1, 0], [0, 1], [1, 1]]);
    // Coarse: u_1 = -0.125 -> i = -1, alpha 0.875; v_1 = 0 -> j = 0, beta 0.
    assert_eq!((s.alpha_c, s.beta_c), (0.875, 0.0));
    assert_eq!(s.quad_c, [[0, 0]; 4]);
    // 92.5 + 0.2 * (85 - 92.5) = 91.
    assert!(close(s.rgbt[0], 91.0, 1e-12), "{}", s.rgbt[0]);
    assert_eq!(s.rgbt[3], 255.0);
    assert!(!s.contour_active);
}

#[test]
fn paper_literal_4d_is_not_a_convex_blend() {
    // Quad t00, t10, t01, t11 = 0, 0, 0, 200 (any channel).
    let (t01, t11) = (0.0, 200.0);
    let (lo, hi) = (0.0, 200.0);
    // alpha near 1: 2*t11 - t01 = 400, above every texel.
    let top = paper_literal_f_top(t01, t11, 0.999);
    assert!(top > hi, "{top}");
    assert!(close(paper_literal_f_top(t01, t11, 1.0), 2.0 * t11 - t01, 0.0));
    // With beta near 1 the whole bilinear result leaves [min, max] too (and leaves the
    // 8-bit code range), while the corrected form stays inside.
    let (alpha, beta) = (0.99, 0.99);
    let bottom = 0.0 + alpha * (0.0 - 0.0);
    let literal = bottom + beta * (paper_literal_f_top(t01, t11, alpha) - bottom);
    assert!(literal > 255.0, "{literal}");
    let corrected = bilinear(&[[0; 4], [0; 4], [0; 4], [200; 4]], alpha, beta)[0];
    assert!((lo..=hi).contains(&corrected));
    // Even at alpha = 0 it is wrong: it returns t11 where t01 is due.
    assert_eq!(paper_literal_f_top(t01, t11, 0.0), t11);
    // And with t01 > t11 it undershoots below the minimum.
    assert!(paper_literal_f_top(200.0, 10.0, 0.9) < 0.0);
}

fn arb_quad() -> impl Strategy<Value = [Rgbt; 4]> {
    prop::array::uniform4(prop::array::uniform4(any::<u8>()))
}

proptest! {
    #[test]
    fn trilinear_stays_within_the_eight_texels(
        fine in arb_quad(), coarse in arb_quad(),
        af in 0.0..1.0f64, bf in 0.0..1.0f64, ac in 0.0..1.0f64, bc in 0.0..1.0f64,
        g in 0.0..1.0f64,
    ) {
        let r = trilinear(&fine, &coarse, af, bf, ac, bc, g);
        for c in 0..4 {
            let all = fine.iter().chain(coarse.iter()).map(|t| f64::from(t[c]));
            let lo = all.clone().fold(f64::INFINITY, f64::min);
            let hi = all.fold(f64::NEG_INFINITY, f64::max);
            prop_assert!(r[c] >= lo - 1e-9 && r[c] <= hi + 1e-9, "{} not in [{}, {}]", r[c], lo, hi);
        }
    }

    #[test]
    fn constant_texture_gives_the_constant(
        t in prop::array::uniform4(any::<u8>()),
        af in 0.0..1.0f64, bf in 0.0..1.0f64, ac in 0.0..1.0f64, bc in 0.0..1.0f64,
        g in 0.0..1.0f64,
    ) {
        let q = [t; 4];
        prop_assert_eq!(trilinear(&q, &q, af, bf, ac, bc, g), t.map(f64::from));
    }

    #[test]
    fn sampling_a_constant_scene_gives_the_constant(
        t in prop::array::uniform4(any::<u8>()),
        lod_bias in -6.0..12.0f64,
        x in 0u32..64, y in 0u32..48,
        wrap in prop::sample::select(vec![Wrap::Repeat, Wrap::Mirror, Wrap::Clamp]),
    ) {
        let mut p = plane([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], 16.0);
        p.wrap = [wrap; 2];
        let st = PlaneSetup::new(&cam90(), LodMode::Exact, lod_bias, &p);
        let pyr = MipPyramid::build(tex_texture::procedural::solid(8, 4, t).unwrap()).unwrap();
        let frag = Fragment { x, y, plane: 0, layer: 0, depth: 1.0 };
        let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
        if s.w > 0.0 {
            prop_assert_eq!(s.filtered, t.map(f64::from));
        }
    }
}

// ------------------------------------------------------------- eq. 5-7

#[test]
fn contour_eq5_at_hand_points() {
    // t = 0.5 stays 0.5 at any magnification.
    for lod in [-0.1, -1.0, -3.0, -7.5] {
        assert!(close(contour_eq5(127.5, lod), 127.5, 1e-12));
        assert!(close(contour_eq7(127.5, lod), 127.5, 1e-12));
    }
    // lod = -3, t = 0.55: (0.05 * 8) + 0.5 = 0.9.
    assert!(close(contour_eq5(0.55 * 255.0, -3.0), 0.9 * 255.0, 1e-9));
    // lod = -1, t = 0.45: 0.4.
    assert!(close(contour_eq5(0.45 * 255.0, -1.0), 0.4 * 255.0, 1e-9));
    // Eq. 6 clamps: lod = -3, t = 0.6 -> 1.3 -> 1; t = 0.4 -> -0.3 -> 0.
    assert_eq!(contour_eq5(0.6 * 255.0, -3.0), 255.0);
    assert_eq!(contour_eq5(0.4 * 255.0, -3.0), 0.0);
    // Extreme magnification: a step, one half exactly on the contour.
    assert_eq!(contour_eq5(127.5, -2000.0), 127.5);
    assert_eq!(contour_eq5(127.6, -2000.0), 255.0);
    assert_eq!(contour_eq7(127.4, -2000.0), 0.0);
    // lod = 0 is the identity (no seam with the ordinary texture at lod >= 0).
    assert!(close(contour_eq5(200.0, 0.0), 200.0, 1e-12));
    assert!(close(contour_eq7(200.0, -0.0), 200.0, 1e-12));
}

#[test]
fn contour_eq7_slope() {
    // Integer -lod: eq. 7 is exactly eq. 5.
    for lod in [-1.0, -2.0, -3.0, -5.0] {
        assert_eq!(eq7_slope(lod), (-lod).exp2());
        assert!(close(contour_eq7(140.0, lod), contour_eq5(140.0, lod), 1e-12));
    }
    // lod = -2.5: k = 2, g = 0.5: 4 * 1.5 = 6 instead of 2^2.5 = 5.657.
    assert!(close(eq7_slope(-2.5), 6.0, 1e-15));
    // 1 + g >= 2^g on [0, 1]: eq. 7's slope is never low, at most 6.14% high, at
    // g = 1/ln 2 - 1 = 0.4427.
    let mut worst = (0.0, 0.0);
    for k in 0..=10000 {
        let g = k as f64 / 10000.0;
        let ratio = eq7_slope(-(3.0 + g)) / (3.0 + g).exp2();
        assert!(ratio >= 1.0 - 1e-15);
        if ratio > worst.0 {
            worst = (ratio, g);
        }
    }
    let g0 = 1.0 / std::f64::consts::LN_2 - 1.0;
    assert!(close(worst.1, g0, 1e-4), "{worst:?}");
    assert!(close(worst.0, (1.0 + g0) / g0.exp2(), 1e-9));
    assert!(close(worst.0 - 1.0, 0.0614, 1e-4), "{worst:?}");
}

#[test]
fn contour_applies_only_when_magnified() {
    let mut tex = tex_texture::procedural::solid(2, 2, [9, 9, 9, 140]).unwrap();
    tex.texels[3] = [9, 9, 9, 100];
    let pyr = MipPyramid::build(tex).unwrap();
    let mut p = plane([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0; 3], 1.0);
    p.contour = true;
    let mut st = PlaneSetup::new(&cam90(), LodMode::Z2, 0.0, &p);
    st.m = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, 1.0]]; // texel (0,0) centre
    let frag = Fragment { x: 0, y: 0, plane: 0, layer: 0, depth: 1.0 };
    st.l0 = -2.0;
    let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
    assert!(s.contour_active);
    assert_eq!(s.filtered[3], 140.0);
    assert!(close(s.rgbt[3], contour_eq5(140.0, -2.0), 1e-12));
    assert!(close(s.rgbt[3], 127.5 + 12.5 * 4.0, 1e-9));
    assert_eq!(s.rgbt[..3], [9.0; 3]);
    st.l0 = 0.0;
    let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
    assert!(!s.contour_active);
    assert_eq!(s.rgbt, s.filtered);
    p.contour = false;
    st.l0 = -2.0;
    let s = sample(&st, &pyr, &p, &frag, &RefOptions::default());
    assert!(!s.contour_active);
}

// --------------------------------------------------------------- scenes

fn scene_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(name)
}

#[test]
fn lod0_scene_reproduces_the_texture() {
    // The eq. 2 / eq. 3 setup above as a scene: each pixel samples one texel centre.
    let scene = Scene::load(scene_path("test_lod0.json")).unwrap();
    let img = render(&scene, &RefOptions::default());
    let tex = &scene.pyramids[0].levels[0];
    assert_eq!(img.fragments.len(), 64 * 48);
    for (f, s) in img.fragments.iter().zip(&img.samples) {
        assert!(close(s.lod, 0.0, 1e-9));
        let tx = (f.x as i64 - 32).rem_euclid(tex.width as i64) as usize;
        let ty = (f.y as i64 - 24).rem_euclid(tex.height as i64) as usize;
        let want = tex.texels[ty * tex.width as usize + tx].map(f64::from);
        let got = img.pixels[(f.y * 64 + f.x) as usize];
        for c in 0..3 {
            assert!(close(got[c], want[c], 1e-6), "({}, {}): {got:?} vs {want:?}", f.x, f.y);
        }
    }
    let bytes = img.to_rgba8();
    assert_eq!(bytes.len(), 64 * 48 * 4);
}

#[test]
fn default_scene_renders_and_shows_each_feature() {
    let scene = Scene::load(scene_path("default.json")).unwrap();
    let img = render(&scene, &RefOptions::default());
    assert_eq!((img.width, img.height), (640, 480));
    assert_eq!(img.fragments.len(), img.samples.len());
    let name = |k: u16| scene.plane(k as usize).name.as_str();
    let of = |pred: &dyn Fn(&RefSample) -> bool, plane: &str| {
        img.fragments.iter().zip(&img.samples).filter(|(f, s)| name(f.plane).starts_with(plane) && pred(s)).count()
    };
    // Floor: minification deep into the pyramid (trilinear between levels) and
    // magnification near the eye.
    assert!(of(&|s| s.gamma > 0.0 && s.fine >= 3, "floor") > 1000);
    // The checker is 256x256: 9 levels, the last one (8) is 1x1 grey.
    assert!(of(&|s| s.fine == 8, "floor") > 0);
    assert!(of(&|s| s.lod < 0.0, "floor") > 1000);
    // Lettering: magnified, contour active, both inside and outside the letters.
    assert!(of(&|s| s.contour_active && s.rgbt[3] == 255.0, "TMU") > 1000);
    assert!(of(&|s| s.contour_active && s.rgbt[3] == 0.0, "TMU") > 1000);
    assert!(of(&|s| !s.contour_active, "TMU") == 0);
    // Grazing wall: visible.
    assert!(of(&|_| true, "side wall") > 5000);
    let e = contour_form_error(&scene, None);
    assert!(e.fragments > 1000);
    assert!(e.max_abs > 0.0 && e.max_abs < 255.0);
}

#[test]
fn extra_pyramids_render() {
    // A scene whose texture is supplied in memory.
    let text = std::fs::read_to_string(scene_path("test_lod0.json")).unwrap();
    let mut s = Scene::parse_json(&text, Path::new("test_lod0.json")).unwrap();
    s.textures.clear();
    s.planes[0].texture = "mem".into();
    let mut extra = BTreeMap::new();
    let pyr = MipPyramid::build(tex_texture::procedural::solid(4, 4, [1, 2, 3, 4]).unwrap()).unwrap();
    extra.insert("mem".to_string(), pyr);
    let ls = LoadedScene::from_scene(s, Path::new("test_lod0.json"), extra).unwrap();
    let img = render(&ls, &RefOptions::default());
    assert!(img.pixels.iter().all(|p| *p == [1.0, 2.0, 3.0, 255.0]));
}

/// A fronto-parallel plane at z = 10 through a 16^3 phantom one unit a side, axis-aligned
/// with x right, y down: pixel (i, j) hits a known voxel position.
fn volume_scene() -> tex_scene::LoadedScene {
    let text = r#"{"version": 0, "camera": {"width": 64, "height": 48, "fov_y_deg": 90}, "textures": {},
      "volumes": {"p": {"source": {"shepp_logan": {"dims": [16, 16, 16]}}, "origin": [-8, 8, 2],
                  "axes": [[1, 0, 0], [0, -1, 0], [0, 0, 1]], "voxels_per_unit": [1, 1, 1]}},
      "planes": [{"polygon": [], "u_axis": [1, 0, 0], "v_axis": [0, -1, 0], "anchor": [0, 0, 10.5],
                  "texels_per_unit": 1, "texture": "p", "wrap": ["clamp", "clamp"], "wrap_r": "mirror"}]}"#;
    let s = Scene::from_json_str(text, std::path::Path::new("t.json")).unwrap();
    tex_scene::LoadedScene::from_scene(s, std::path::Path::new("t.json"), BTreeMap::new()).unwrap()
}

#[test]
fn volume_fragments_are_the_f64_sampler_at_the_hit_point() {
    let scene = volume_scene();
    let img = render(&scene, &RefOptions::default());
    let vol = &scene.volumes[0];
    assert!(img.fragments.len() > 100);
    for (f, s) in img.fragments.iter().zip(&img.samples) {
        assert!(s.volume && s.lod == 0.0 && s.fine == 0 && s.coarse == 0);
        // The hit point of the ray: z = 10.5, so r = 10.5 - 2 = 8.5 (a voxel centre).
        let d = [f.x as f64 + 0.5 - 32.0, 24.0 - (f.y as f64 + 0.5), 24.0];
        let t = 10.5 / d[2];
        let want = [t * d[0] + 8.0, 8.0 - t * d[1], 8.5];
        for (got, w) in [s.u, s.v, s.r].into_iter().zip(want) {
            assert!((got - w).abs() < 1e-9, "({}, {}): {got} vs {w}", f.x, f.y);
        }
        let wrap = [tex_volume::brick::Wrap::Clamp, tex_volume::brick::Wrap::Clamp, tex_volume::brick::Wrap::Mirror];
        let r = tex_volume::reference::sample(vol, [s.u, s.v, s.r], wrap).unwrap();
        assert_eq!(s.rgbt, r.rgbt);
        // r on a voxel centre: both quads are slice 8 and 9 with gamma 0.
        assert_eq!(s.slices, [8, 9]);
        assert_eq!(s.gamma, 0.0);
    }
}
