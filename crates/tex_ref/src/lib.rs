//! The f64 golden reference of the texture unit: what the fixed-point pipeline and the RTL
//! approximate, fragment by fragment.
//!
//! Everything is computed in f64 from the driver's per-plane setup
//! ([`tex_scene::PlaneSetup`]) and the texel codes (0..=255), with no quantisation of
//! weights, LOD or intermediate values:
//!
//! 1. **Eq. 2**: `[UW, VW, W] = [i, j, 1] * m`, `u = UW/W`, `v = VW/W` in level-0 texels
//!    ([`uv_matrix`]; [`uv_direct`] is the ray-plane intersection it must agree with).
//! 2. **Eq. 3**: `lod_z2 = L0 - 2*log2(W)`, `lod_exact = lod_z2 + log2(|d|^2/f^2)`; the
//!    scene's `lod_mode` (or [`RefOptions::lod_mode`]) selects one, `lod_bias` is added
//!    (derivation in `tex_scene::driver`).
//! 3. **MIP selection** ([`select_mip`]): `lod < 0` (magnification): level 0 for both
//!    fine and coarse, `gamma = 0`. Otherwise `fine = min(floor(lod), levels-1)`,
//!    `coarse = min(fine+1, levels-1)`, `gamma = frac(lod)`; **Decision**: `gamma = 0`
//!    when `fine` is the last level (the LOD is at or beyond the 1x1 level), so the
//!    result there is exactly the last level, with no blend of a level with itself.
//! 4. **Texel coordinates** on level `l` ([`level_coords`]): `u_l = u/2^l - 0.5` (texel
//!    centres at integer + 0.5), `i = floor(u_l)`, `alpha = u_l - i`; the same for v with
//!    `beta`. The wrap mode of each axis is applied to `i` and `i+1` independently
//!    ([`wrap_index`]): repeat = Euclidean `i mod size`, mirror = mirrored repeat with
//!    period `2*size`, clamp = `clamp(i, 0, size-1)`. Sizes are the level's own (a side
//!    that has reached 1 stays 1, every index then maps to 0).
//! 5. **Eq. 4** with the corrected (4d) ([`trilinear`]), on codes, weights unquantised.
//! 6. **Eq. 5-6** (contour, `contour = true` and `lod < 0`, [`contour_eq5`]):
//!    `t = T/255`, `T' = clamp((t - 0.5) * 2^(-lod) + 0.5, 0, 1)`, back to codes `*255`;
//!    or **eq. 7** ([`contour_eq7`], selected by [`ContourForm::Eq7`]):
//!    factor `2^k * (1 + g)` with `k = floor(-lod)`, `g = frac(-lod)` in place of
//!    `2^(-lod)`. Only T changes; R, G, B are the trilinear result.
//!
//! [`render`] runs this for every fragment of a scene and composes the image
//! ([`tex_scene::compose`]); the per-fragment [`RefSample`]s are kept for fragment-by-
//! fragment comparison.

use std::path::Path;
use tex_scene::{Camera, Fragment, LoadedScene, LodMode, PlaneSetup, PlaneSpec, Wrap};
use tex_texture::{MipPyramid, Rgbt, Texture};

/// Which contour formula the reference applies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ContourForm {
    /// Eq. 5-6: slope `2^(-lod)`.
    #[default]
    Eq5,
    /// Eq. 7, the paper's hardware form: slope `2^k * (1 + g)`.
    Eq7,
}

/// Options of the reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefOptions {
    pub contour: ContourForm,
    /// Overrides the scene's `lod_mode` when set.
    pub lod_mode: Option<LodMode>,
}

/// Everything the reference computed for one fragment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefSample {
    /// Eq. 2, level-0 texels.
    pub u: f64,
    pub v: f64,
    /// `W = f/Z`.
    pub w: f64,
    /// Eq. 3 forms, without bias.
    pub lod_z2: f64,
    pub lod_exact: f64,
    /// The selected form plus `lod_bias`: the LOD used below.
    pub lod: f64,
    pub fine: usize,
    pub coarse: usize,
    pub gamma: f64,
    pub alpha_f: f64,
    pub beta_f: f64,
    pub alpha_c: f64,
    pub beta_c: f64,
    /// Wrapped texel indices `[x, y]` of the quad on the fine and the coarse level, in
    /// quad order t00, t10, t01, t11 (ARCHITECTURE.md section 2).
    pub quad_f: [[u32; 2]; 4],
    pub quad_c: [[u32; 2]; 4],
    /// The eight texels, `[fine, coarse]`, quad order.
    pub texels: [[Rgbt; 4]; 2],
    /// Eq. 4 result, codes.
    pub filtered: [f64; 4],
    /// Whether eq. 5 / 7 replaced T.
    pub contour_active: bool,
    /// Final RGBT codes (T after the contour unit).
    pub rgbt: [f64; 4],
    /// A plane on a volume ([`sample_volume`]): `r` in stored voxels, the two slices (z of
    /// the fine and the coarse quad). `u`, `v` are then stored voxels too, `fine = coarse
    /// = 0`, `lod = 0`, `gamma` the fraction along r.
    pub volume: bool,
    pub r: f64,
    pub slices: [u32; 2],
}

impl RefSample {
    /// A sample known by its colour alone (its coordinates and footprint computed
    /// elsewhere, or not at all): every other field zero, `w` 1.
    pub fn of_colour(rgbt: [f64; 4]) -> RefSample {
        RefSample {
            u: 0.0,
            v: 0.0,
            w: 1.0,
            lod_z2: 0.0,
            lod_exact: 0.0,
            lod: 0.0,
            fine: 0,
            coarse: 0,
            gamma: 0.0,
            alpha_f: 0.0,
            beta_f: 0.0,
            alpha_c: 0.0,
            beta_c: 0.0,
            quad_f: [[0; 2]; 4],
            quad_c: [[0; 2]; 4],
            texels: [[[0; 4]; 4]; 2],
            filtered: rgbt,
            contour_active: false,
            rgbt,
            volume: false,
            r: 0.0,
            slices: [0, 0],
        }
    }
}

/// Eq. 2 through the plane's matrix: `(u, v, W)` at pixel `(i, j)`.
pub fn uv_matrix(setup: &PlaneSetup, i: f64, j: f64) -> (f64, f64, f64) {
    let [uw, vw, w] = setup.uvw(i, j);
    (uw / w, vw / w, w)
}

/// The same by direct ray-plane intersection (no matrix): the hit point
/// `P = t*d`, `t = (N.A)/(N.d)`, `u = s*U.(P-A)`, `v = s*V.(P-A)`, `W = f/P_z` (with a
/// `texel_map`, its `u`, `v` in place of `U`, `V`).
pub fn uv_direct(camera: &Camera, plane: &PlaneSpec, i: f64, j: f64) -> (f64, f64, f64) {
    let f = camera.focal();
    let d = [i + 0.5 - camera.width as f64 / 2.0, camera.height as f64 / 2.0 - (j + 0.5), f];
    let (u, v, a) = (plane.u_axis, plane.v_axis, plane.anchor);
    let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let t = dot(n, a) / dot(n, d);
    let r = [t * d[0] - a[0], t * d[1] - a[1], t * d[2] - a[2]];
    let s = plane.texels_per_unit;
    // A general affine map (mesh triangles) replaces U, V in the coordinates only.
    let (mu, mv) = plane.texel_map.map_or((u, v), |m| (m.u, m.v));
    (s * dot(mu, r), s * dot(mv, r), f / (t * d[2]))
}

/// MIP selection: `(fine, coarse, gamma)` for `lod` on a pyramid of `levels` levels (see
/// the crate docs). A NaN LOD is treated as 0 (it cannot arise from a validated scene).
pub fn select_mip(lod: f64, levels: usize) -> (usize, usize, f64) {
    let last = levels.saturating_sub(1);
    let lod = if lod.is_nan() { 0.0 } else { lod };
    if lod < 0.0 {
        return (0, 0, 0.0);
    }
    let fl = lod.floor();
    if fl >= last as f64 {
        return (last, last, 0.0);
    }
    let fine = fl as usize;
    (fine, fine + 1, lod - fl)
}

/// Wraps one integer texel index onto `0..size` (a size of 0 is taken as 1): the rules of
/// the crate docs, shared with the volume sampler.
pub use tex_volume::brick::wrap_index;

/// Integer index and fraction of one coordinate on level `l`:
/// `c_l = c/2^l - 0.5`, `(floor(c_l), c_l - floor(c_l))`.
pub fn split_coord(c: f64, level: usize) -> (i64, f64) {
    let cl = c / f64::powi(2.0, level as i32) - 0.5;
    let fl = cl.floor();
    // `as` saturates; validated scenes keep |c| far below 2^62.
    (fl as i64, cl - fl)
}

/// Texel coordinates of `(u, v)` on one level: the wrapped quad (order t00, t10, t01,
/// t11 as `[x, y]`) and the weights `(alpha, beta)`.
pub fn level_coords(u: f64, v: f64, level: usize, tex: &Texture, wrap: [Wrap; 2]) -> ([[u32; 2]; 4], f64, f64) {
    let (iu, alpha) = split_coord(u, level);
    let (iv, beta) = split_coord(v, level);
    let x0 = wrap_index(iu, tex.width, wrap[0]);
    let x1 = wrap_index(iu.saturating_add(1), tex.width, wrap[0]);
    let y0 = wrap_index(iv, tex.height, wrap[1]);
    let y1 = wrap_index(iv.saturating_add(1), tex.height, wrap[1]);
    ([[x0, y0], [x1, y0], [x0, y1], [x1, y1]], alpha, beta)
}

/// Reads a quad (indices already wrapped).
pub fn fetch_quad(tex: &Texture, quad: &[[u32; 2]; 4]) -> [Rgbt; 4] {
    quad.map(|[x, y]| tex.texels[y as usize * tex.width as usize + x as usize])
}

/// Eq. 4b-d with the corrected (4d), per channel, on codes:
/// `F_bottom = t00 + alpha*(t10 - t00)`, `F_top = t01 + alpha*(t11 - t01)`,
/// `F = F_bottom + beta*(F_top - F_bottom)`.
pub fn bilinear(q: &[Rgbt; 4], alpha: f64, beta: f64) -> [f64; 4] {
    std::array::from_fn(|c| {
        let (t00, t10, t01, t11) = (f64::from(q[0][c]), f64::from(q[1][c]), f64::from(q[2][c]), f64::from(q[3][c]));
        let bottom = t00 + alpha * (t10 - t00);
        let top = t01 + alpha * (t11 - t01);
        bottom + beta * (top - bottom)
    })
}

/// Eq. 4 (4a over two [`bilinear`] levels): `F + gamma*(C - F)`.
pub fn trilinear(
    fine: &[Rgbt; 4],
    coarse: &[Rgbt; 4],
    alpha_f: f64,
    beta_f: f64,
    alpha_c: f64,
    beta_c: f64,
    gamma: f64,
) -> [f64; 4] {
    let f = bilinear(fine, alpha_f, beta_f);
    let c = bilinear(coarse, alpha_c, beta_c);
    std::array::from_fn(|k| f[k] + gamma * (c[k] - f[k]))
}

/// Eq. 4 at level-0 texel coordinates `(u, v)` and `lod` on `pyr` with `wrap`: the MIP
/// selection, both levels' quads and weights, the trilinear blend (no contour). The
/// sampler a caller with its own coordinates uses (texture objects, section 17.6).
pub fn sample_pyramid(pyr: &MipPyramid, u: f64, v: f64, lod: f64, wrap: [Wrap; 2]) -> [f64; 4] {
    let (fine, coarse, gamma) = select_mip(lod, pyr.levels.len());
    let (qf, af, bf) = level_coords(u, v, fine, &pyr.levels[fine], wrap);
    let (qc, ac, bc) = level_coords(u, v, coarse, &pyr.levels[coarse], wrap);
    trilinear(&fetch_quad(&pyr.levels[fine], &qf), &fetch_quad(&pyr.levels[coarse], &qc), af, bf, ac, bc, gamma)
}

/// The paper's printed (4d), kept only to show it is wrong:
/// `F_top = f(u+1, v+1) + alpha*(f(u+1, v+1) - f(u, v+1))`. Not a convex blend: at
/// `alpha -> 1` it gives `2*t11 - t01`.
pub fn paper_literal_f_top(t01: f64, t11: f64, alpha: f64) -> f64 {
    t11 + alpha * (t11 - t01)
}

/// Eq. 5-6 on a T code: `255 * clamp((T/255 - 0.5) * 2^(-lod) + 0.5, 0, 1)`.
pub fn contour_eq5(t_code: f64, lod: f64) -> f64 {
    contour_with_slope(t_code, (-lod).exp2())
}

/// The slope of eq. 7 for `n = -lod > 0`: `2^k * (1 + g)`, `k = floor(n)`, `g = frac(n)`.
pub fn eq7_slope(lod: f64) -> f64 {
    let n = -lod;
    let k = n.floor();
    k.exp2() * (1.0 + (n - k))
}

/// Eq. 7 on a T code: eq. 5 with the slope [`eq7_slope`], clamped as eq. 6.
pub fn contour_eq7(t_code: f64, lod: f64) -> f64 {
    contour_with_slope(t_code, eq7_slope(lod))
}

fn contour_with_slope(t_code: f64, slope: f64) -> f64 {
    // 255 * ((t/255 - 1/2) * slope + 1/2), written in codes so that no division by 255
    // rounds: with a dyadic slope (eq. 7) the value is exact, and a tie of the hardware's
    // final rounding stays a tie here.
    let x = t_code - 127.5;
    if x == 0.0 {
        // Exactly on the contour: one half at any slope (also an infinite one).
        return 127.5;
    }
    (127.5 + x * slope).clamp(0.0, 255.0)
}

/// The reference for one fragment: `setup`, `pyramid` and `plane` of `frag.plane`.
pub fn sample(
    setup: &PlaneSetup,
    pyramid: &MipPyramid,
    plane: &PlaneSpec,
    frag: &Fragment,
    opts: &RefOptions,
) -> RefSample {
    let (i, j) = (frag.x as f64, frag.y as f64);
    let (u, v, w) = uv_matrix(setup, i, j);
    let lod_z2 = setup.lod_z2(w);
    let lod_exact = lod_z2 + setup.lod_correction(i, j);
    let mode = opts.lod_mode.unwrap_or(setup.lod_mode);
    let lod = match mode {
        LodMode::Exact => lod_exact,
        LodMode::Z2 => lod_z2,
    } + setup.lod_bias;
    let (fine, coarse, gamma) = select_mip(lod, pyramid.levels.len());
    let tf = &pyramid.levels[fine];
    let tc = &pyramid.levels[coarse];
    let (quad_f, alpha_f, beta_f) = level_coords(u, v, fine, tf, plane.wrap);
    let (quad_c, alpha_c, beta_c) = level_coords(u, v, coarse, tc, plane.wrap);
    let texels = [fetch_quad(tf, &quad_f), fetch_quad(tc, &quad_c)];
    let filtered = trilinear(&texels[0], &texels[1], alpha_f, beta_f, alpha_c, beta_c, gamma);
    let contour_active = plane.contour && lod < 0.0;
    let mut rgbt = filtered;
    if contour_active {
        rgbt[3] = match opts.contour {
            ContourForm::Eq5 => contour_eq5(filtered[3], lod),
            ContourForm::Eq7 => contour_eq7(filtered[3], lod),
        };
    }
    RefSample {
        u,
        v,
        w,
        lod_z2,
        lod_exact,
        lod,
        fine,
        coarse,
        gamma,
        alpha_f,
        beta_f,
        alpha_c,
        beta_c,
        quad_f,
        quad_c,
        texels,
        filtered,
        contour_active,
        rgbt,
        volume: false,
        r: 0.0,
        slices: [0, 0],
    }
}

/// The reference for one fragment of a plane on a volume (docs/ARCHITECTURE.md 15.3,
/// 15.7): `(u, v, r) = (UW, VW, RW) / W` through the plane's 3x4 matrix, then the f64
/// trilinear sampler `tex_volume::reference::sample` of the volume with the plane's wrap
/// modes. No LOD (a volume has one level).
pub fn sample_volume(setup: &PlaneSetup, vol: &tex_volume::Volume, plane: &PlaneSpec, frag: &Fragment) -> RefSample {
    let [uw, vw, rw, w] = setup.uvrw(frag.x as f64, frag.y as f64);
    let (u, v, r) = (uw / w, vw / w, rw / w);
    let wrap = [plane.wrap[0], plane.wrap[1], plane.wrap_r.unwrap_or_default()];
    // A fragment has W > 0 and lies inside its polygon (coordinates within 1e6 of the
    // eye), and a validated volume has finite scales, so (u, v, r) is finite and neither
    // call can fail: an error here is a bug, loud rather than a wrong colour.
    let (vox, f) = tex_volume::reference::footprint(vol, [u, v, r], wrap).expect("finite volume coordinates");
    let s = tex_volume::reference::sample(vol, [u, v, r], wrap).expect("finite volume coordinates");
    // A scalar volume (post-classified, 15.9): the texels are the stored `[s, s, s, s]`,
    // `filtered` the filtered scalar in every channel, `rgbt` its classification.
    let filtered = s.scalar.map_or(s.rgbt, |sc| [sc; 4]);
    let quad = |q: usize| std::array::from_fn(|k| [vox[4 * q + k][0], vox[4 * q + k][1]]);
    let stored =
        |v: [u32; 3]| vol.scalar_at(v[0], v[1], v[2]).map_or_else(|| vol.rgbt_at(v[0], v[1], v[2]), |x| [x; 4]);
    let texels = [0, 1].map(|q| std::array::from_fn(|k| stored(vox[4 * q + k])));
    let lod_z2 = setup.lod_z2(w);
    RefSample {
        u,
        v,
        w,
        lod_z2,
        lod_exact: lod_z2 + setup.lod_correction(frag.x as f64, frag.y as f64),
        lod: 0.0,
        fine: 0,
        coarse: 0,
        gamma: f[2],
        alpha_f: f[0],
        beta_f: f[1],
        alpha_c: f[0],
        beta_c: f[1],
        quad_f: quad(0),
        quad_c: quad(1),
        texels,
        filtered,
        contour_active: false,
        rgbt: s.rgbt,
        volume: true,
        r,
        slices: [vox[0][2], vox[4][2]],
    }
}

/// The reference for fragment `frag` of `scene`: [`sample`] or, on a volume plane,
/// [`sample_volume`].
pub fn sample_fragment(scene: &LoadedScene, frag: &Fragment, opts: &RefOptions) -> RefSample {
    let k = frag.plane as usize;
    match scene.volume_of(k) {
        Some(vol) => sample_volume(&scene.setups[k], vol, scene.plane(k), frag),
        None => sample(&scene.setups[k], scene.pyramid_of(k), scene.plane(k), frag, opts),
    }
}

/// A reference rendering: the composed f64 image and every fragment with its sample.
#[derive(Clone, Debug)]
pub struct RefImage {
    pub width: u32,
    pub height: u32,
    /// Row-major RGBA codes (f64), after composition.
    pub pixels: Vec<[f64; 4]>,
    /// As [`tex_scene::fragments`].
    pub fragments: Vec<Fragment>,
    /// `samples[k]` belongs to `fragments[k]`.
    pub samples: Vec<RefSample>,
}

impl RefImage {
    /// 8-bit RGBA bytes ([`tex_scene::quantize`]: round half up, clamp).
    pub fn to_rgba8(&self) -> Vec<u8> {
        tex_scene::quantize(&self.pixels)
    }

    /// Writes the quantised image as a PNG (deterministic bytes).
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), String> {
        tex_scene::write_png(path, self.width, self.height, &self.pixels)
    }
}

/// Samples every fragment of `scene` and composes the image.
pub fn render(scene: &LoadedScene, opts: &RefOptions) -> RefImage {
    render_rows(scene, opts, 0..scene.height())
}

/// [`render`] of the band `rows` of the frame (within it): an image of `rows.len()` rows
/// whose fragments keep their frame coordinates.
pub fn render_rows(scene: &LoadedScene, opts: &RefOptions, rows: std::ops::Range<u32>) -> RefImage {
    let fragments = tex_scene::fragments_rows(scene, rows.clone());
    let samples: Vec<RefSample> = fragments.iter().map(|f| sample_fragment(scene, f, opts)).collect();
    let rgbt: Vec<[f64; 4]> = samples.iter().map(|s| s.rgbt).collect();
    let pixels = scene.compose_rows(rows.clone(), &fragments, &rgbt);
    RefImage { width: scene.width(), height: rows.end - rows.start, pixels, fragments, samples }
}

/// Eq. 7 against eq. 5 on the contour fragments of a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContourFormError {
    /// Fragments where the contour unit was active.
    pub fragments: usize,
    /// Largest `|T_eq7 - T_eq5|`, codes.
    pub max_abs: f64,
    /// Mean of `|T_eq7 - T_eq5|` over those fragments, codes.
    pub mean_abs: f64,
    /// Fragments where the two differ by at least half a code (visible after 8-bit
    /// rounding in the worst case).
    pub over_half_code: usize,
}

/// Measures eq. 7 against eq. 5 on every active contour fragment of `scene`.
pub fn contour_form_error(scene: &LoadedScene, lod_mode: Option<LodMode>) -> ContourFormError {
    let fragments = tex_scene::fragments(scene);
    let mut acc = ContourFormAcc::default();
    for f in &fragments {
        let opts = RefOptions { contour: ContourForm::Eq5, lod_mode };
        acc.add(&sample_fragment(scene, f, &opts));
    }
    acc.finish()
}

/// [`contour_form_error`] accumulated sample by sample, in fragment order, from samples
/// taken with eq. 5 (a streamed frame adds each band's reference samples).
#[derive(Clone, Copy, Debug, Default)]
pub struct ContourFormAcc {
    e: ContourFormError,
    sum: f64,
}

impl ContourFormAcc {
    pub fn add(&mut self, s: &RefSample) {
        if !s.contour_active {
            return;
        }
        let t7 = contour_eq7(s.filtered[3], s.lod);
        let d = (t7 - s.rgbt[3]).abs();
        self.e.fragments += 1;
        self.e.max_abs = self.e.max_abs.max(d);
        self.sum += d;
        if d >= 0.5 {
            self.e.over_half_code += 1;
        }
    }

    pub fn finish(&self) -> ContourFormError {
        let mut e = self.e;
        if e.fragments > 0 {
            e.mean_abs = self.sum / e.fragments as f64;
        }
        e
    }
}

#[cfg(test)]
mod tests;
