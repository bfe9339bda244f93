//! Mesh triangles as planes (tex_scene::mesh): the f64 reference, which samples through the
//! driver's eq. 1 matrix of each triangle's plane, against perspective-correct UVs computed
//! independently from the triangle's vertices (ray-triangle barycentrics, Moller-Trumbore),
//! the anisotropic LOD rule from the triangle's own Jacobian, and nearest-first coverage.

use std::path::{Path, PathBuf};
use tex_scene::Scene;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tex_ref_mesh_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// SplitMix64 in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

struct Tri {
    p: [[f64; 3]; 3],  // viewer space
    uv: [[f64; 2]; 3], // level-0 texels
}

/// Random skewed, anisotropic triangles in front of the eye, written as an OBJ (model z
/// is the viewer's -z: the mirror of tex_scene::mesh) with a 64x32 texture.
fn write_mesh(dir: &Path, n: usize, seed: u64, uv_range: f64) -> Vec<Tri> {
    let mut r = Rng(seed);
    let mut tex = tex_texture::Texture::new(64, 32, [0; 4]).unwrap();
    for y in 0..32 {
        for x in 0..64 {
            tex.set(x, y, [(x * 4) as u8, (y * 8) as u8, ((x ^ y) * 7) as u8, 255]);
        }
    }
    tex.save_png(dir.join("t.png")).unwrap();
    std::fs::write(dir.join("m.mtl"), "newmtl a\nmap_Kd t.png\n").unwrap();
    let mut obj = String::from("mtllib m.mtl\nusemtl a\n");
    let mut tris = Vec::new();
    for k in 0..n {
        let c = [r.range(-2.0, 2.0), r.range(-1.5, 1.5), r.range(3.0, 9.0)];
        let p: [[f64; 3]; 3] =
            std::array::from_fn(|_| [c[0] + r.range(-1.0, 1.0), c[1] + r.range(-1.0, 1.0), c[2] + r.range(-1.0, 1.0)]);
        let st: [[f64; 2]; 3] = std::array::from_fn(|_| [r.range(-uv_range, uv_range), r.range(-uv_range, uv_range)]);
        for q in &p {
            obj.push_str(&format!("v {} {} {}\n", q[0], q[1], -q[2]));
        }
        for t in &st {
            obj.push_str(&format!("vt {} {}\n", t[0], t[1]));
        }
        let b = 3 * k + 1;
        obj.push_str(&format!("f {}/{} {}/{} {}/{}\n", b, b, b + 1, b + 1, b + 2, b + 2));
        // What the file says, read back as tobj reads it (f32), in texels, image convention.
        let f = |x: f64| x as f32 as f64;
        tris.push(Tri { p: p.map(|q| q.map(f)), uv: st.map(|t| [f(t[0]) * 64.0, (1.0 - f(t[1])) * 32.0]) });
    }
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    tris
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Moller-Trumbore from the eye along `d`: `(t, b1, b2)`.
fn hit(t: &Tri, d: [f64; 3]) -> Option<(f64, f64, f64)> {
    let e1 = sub(t.p[1], t.p[0]);
    let e2 = sub(t.p[2], t.p[0]);
    let pv = cross(d, e2);
    let det = dot(e1, pv);
    if det.abs() < 1e-300 {
        return None;
    }
    let tv = sub([0.0; 3], t.p[0]);
    let b1 = dot(tv, pv) / det;
    let qv = cross(tv, e1);
    let b2 = dot(d, qv) / det;
    let tt = dot(e2, qv) / det;
    Some((tt, b1, b2))
}

/// The LOD's texel scale from the triangle alone: the largest singular value of the
/// 2x3 Jacobian J = D (E^T E)^-1 E^T, E = [e1 e2], D = [du1 du2].
fn sigma_max(t: &Tri) -> f64 {
    let e1 = sub(t.p[1], t.p[0]);
    let e2 = sub(t.p[2], t.p[0]);
    let (a, b, c) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
    let det = a * c - b * b;
    let inv = [[c / det, -b / det], [-b / det, a / det]];
    let du = [[t.uv[1][0] - t.uv[0][0], t.uv[2][0] - t.uv[0][0]], [t.uv[1][1] - t.uv[0][1], t.uv[2][1] - t.uv[0][1]]];
    // J row r = sum_k (du[r] * inv)[k] * e_k
    let j: Vec<[f64; 3]> = (0..2)
        .map(|r| {
            let w = [du[r][0] * inv[0][0] + du[r][1] * inv[1][0], du[r][0] * inv[0][1] + du[r][1] * inv[1][1]];
            [0, 1, 2].map(|x| w[0] * e1[x] + w[1] * e2[x])
        })
        .collect();
    let (p, q, s) = (dot(j[0], j[0]), dot(j[0], j[1]), dot(j[1], j[1]));
    let tr = p + s;
    let dt = p * s - q * q;
    ((tr + (tr * tr - 4.0 * dt).max(0.0).sqrt()) / 2.0).sqrt()
}

fn scene_text(wrap: &str) -> String {
    format!(
        r#"{{"version": 1, "camera": {{"width": 160, "height": 120, "fov_y_deg": 60}},
  "textures": {{}}, "meshes": [{{"obj": "m.obj", "cull_back_faces": false, "wrap": {wrap}}}]}}"#
    )
}

/// Returns (max |uv error| in texels, max |lod error|, fragments).
fn agreement(seed: u64, wrap: &str, uv_range: f64) -> (f64, f64, usize) {
    let dir = tmp(&format!("agree{seed}"));
    let tris = write_mesh(&dir, 40, seed, uv_range);
    std::fs::write(dir.join("s.json"), scene_text(wrap)).unwrap();
    let s = Scene::load(dir.join("s.json")).unwrap_or_else(|e| panic!("{e}"));
    let rep = &s.meshes[0];
    assert_eq!((rep.triangles, rep.planes, rep.skipped()), (40, 40, 0), "{rep:?}");
    let img = tex_ref::render(&s, &Default::default());
    let cam = s.scene.camera;
    let f = cam.focal();
    let (w, h) = (cam.width as f64, cam.height as f64);
    let (mut max_uv, mut max_lod) = (0.0f64, 0.0f64);
    let mut first = vec![None; (cam.width * cam.height) as usize];
    for (fr, smp) in img.fragments.iter().zip(&img.samples) {
        let k = fr.plane as usize - rep.first_plane;
        let t = &tris[k];
        let d = [fr.x as f64 + 0.5 - w / 2.0, h / 2.0 - (fr.y as f64 + 0.5), f];
        let (tt, b1, b2) = hit(t, d).expect("a fragment's ray meets its triangle");
        let b0 = 1.0 - b1 - b2;
        assert!(b0 >= -1e-9 && b1 >= -1e-9 && b2 >= -1e-9, "fragment outside its triangle: {b0} {b1} {b2}");
        let u = b0 * t.uv[0][0] + b1 * t.uv[1][0] + b2 * t.uv[2][0];
        let v = b0 * t.uv[0][1] + b1 * t.uv[1][1] + b2 * t.uv[2][1];
        // Repeat: the driver shifted the UVs by whole periods; compare modulo the period.
        let (du, dv) = (smp.u - u, smp.v - v);
        let (du, dv) = if wrap.contains("repeat") {
            (du - (du / 64.0).round() * 64.0, dv - (dv / 32.0).round() * 32.0)
        } else {
            (du, dv)
        };
        max_uv = max_uv.max(du.abs()).max(dv.abs());
        // The matrix against direct intersection with the plane's texel map.
        let (ud, vd, _) = tex_ref::uv_direct(&cam, s.plane(fr.plane as usize), fr.x as f64, fr.y as f64);
        assert!(
            (ud - smp.u).abs() < 1e-9 && (vd - smp.v).abs() < 1e-9,
            "direct ({ud}, {vd}) vs ({}, {})",
            smp.u,
            smp.v
        );
        assert!((fr.depth - tt * f).abs() <= 1e-9 * fr.depth, "depth {} vs {}", fr.depth, tt * f);
        // The LOD (exact form): log2(s_max * D^2 / (f * d_plane)).
        let n = cross(sub(t.p[1], t.p[0]), sub(t.p[2], t.p[0]));
        let d_plane = dot(n, t.p[0]).abs() / dot(n, n).sqrt();
        let dist2 = tt * tt * dot(d, d);
        let lod = (sigma_max(t) * dist2 / (f * d_plane)).log2();
        max_lod = max_lod.max((smp.lod_exact - lod).abs());
        let px = (fr.y * cam.width + fr.x) as usize;
        if fr.layer == 0 {
            first[px] = Some((k, tt));
        }
    }
    // Coverage and nearest first: every pixel whose centre ray meets a triangle clearly
    // inside (barycentrics >= 1e-6) has a fragment, the nearest such triangle (or one
    // within 1e-9 of its depth).
    for y in 0..cam.height {
        for x in 0..cam.width {
            let d = [x as f64 + 0.5 - w / 2.0, h / 2.0 - (y as f64 + 0.5), f];
            let best = tris
                .iter()
                .enumerate()
                .filter_map(|(k, t)| hit(t, d).map(|h| (k, h)))
                .filter(|(_, (tt, b1, b2))| *tt > 0.0 && *b1 >= 1e-6 && *b2 >= 1e-6 && 1.0 - b1 - b2 >= 1e-6)
                .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0));
            let got = first[(y * cam.width + x) as usize];
            if let Some((k, (tt, _, _))) = best {
                let (gk, gt) = got.unwrap_or_else(|| panic!("pixel ({x}, {y}): triangle {k} not covered"));
                assert!(
                    gk == k || gt <= tt * (1.0 + 1e-9),
                    "pixel ({x}, {y}): triangle {gk} at {gt}, nearest {k} at {tt}"
                );
            }
        }
    }
    eprintln!(
        "seed {seed} wrap {wrap}: {} fragments, max uv error {max_uv:e} texels, max lod error {max_lod:e}",
        img.fragments.len()
    );
    (max_uv, max_lod, img.fragments.len())
}

#[test]
fn reference_agrees_with_barycentric_uvs_clamp() {
    let (uv, lod, n) = agreement(1, r#"["clamp", "clamp"]"#, 1.5);
    assert!(n > 3000, "{n} fragments");
    assert!(uv <= UV_BOUND, "uv error {uv:e}");
    assert!(lod <= LOD_BOUND, "lod error {lod:e}");
}

#[test]
fn reference_agrees_with_barycentric_uvs_repeat_far_uvs() {
    // UVs up to +-40 texture periods: the driver's period shift keeps the anchor near.
    let (uv, lod, n) = agreement(2, r#"["repeat", "repeat"]"#, 40.0);
    assert!(n > 3000, "{n} fragments");
    assert!(uv <= UV_BOUND_FAR, "uv error {uv:e}");
    assert!(lod <= LOD_BOUND, "lod error {lod:e}");
}

// Measured (seed 1, clamp): max uv error 2.4e-12 texels, LOD 1.5e-14 levels; (seed 2,
// repeat, UVs to +-40 periods): 4.5e-11 texels, 1.6e-14 levels. The bounds are just above.
const UV_BOUND: f64 = 1e-11;
const UV_BOUND_FAR: f64 = 1e-10;
const LOD_BOUND: f64 = 1e-13;
