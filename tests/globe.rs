//! A real textured object against our spherical mapping (issue 12, deliverable 4;
//! docs/ARCHITECTURE.md 17.7): pyvista's `globe.vtk` (a UV sphere of 540 points and 980
//! triangles carrying texture coordinates) with its `2k_earth_daymap.jpg` (2048 x 1024,
//! equirectangular), both fetched by `tools/fetch_volumes.sh` (a missing file fails with
//! the fetch's reason, never skips).
//!
//! # The convention (decided by inspection, then checked: `frame_matches_the_mesh_tcoords`)
//! The globe is centred at the origin with its poles on Z (north `+Z`), radius 6.371e9
//! (the Earth's 6371 km, so in millimetres). Its texture coordinates follow VTK's image convention, `t = 0` on the
//! image's bottom row: `t` runs from 0 at the south pole (`-Z`) to 1 at the north pole, and
//! `s` from 0 at `-X` (longitude 180, the texture's left edge) through 1/2 at `+X`
//! (Greenwich) with the turn about `+Z`. Our spherical mapping (ARCHITECTURE 16.1) has
//! `U = turn(Y, X)` with its seam at `+X` and `V` the polar angle from `+Z` over pi, with
//! the texture's row 0 (its top, the north) at `V = 0`. So:
//! - **frame**: the texture object's frame is a half turn about Z about the fitted centre,
//!   `model = (-(x - cx), -(y - cy), z - cz)`: it puts the seam of `U` where the mesh has
//!   its seam (`s = 0 = 1`, duplicated vertices at `-X`), and then `U = s` to rounding;
//! - **V**: `V = 1 - t`, which is the image row counted from the top, as our sampler
//!   addresses it: no flip of the image is needed.
//!
//! Of the eight candidates `U = +-s (+ 1/2)`, `V = t or 1 - t` (without the frame), only
//! `U = s + 1/2, V = 1 - t` matches (the test checks the others are far off).
//!
//! # What is compared
//! Per vertex (the pole vertices excluded: U is undefined there, the mesh gives each of its
//! 36 copies of a pole its column's `s`), the spherical map of the framed vertex against its
//! texture coordinate. Per pixel of a 256 x 256 view showing the seam and the north pole,
//! three routes, each sampled bilinearly in f64 (repeat along U, clamp along V):
//! - **mesh**: the nearest triangle's interpolated `(s, t)` (what a renderer of the mesh
//!   does);
//! - **projected**: the spherical map of the mesh hit point itself: the same surface point,
//!   our mapping instead of the mesh's linear interpolation. Mesh minus projected is the
//!   *mapping* part of the difference;
//! - **analytic**: the fitted sphere hit by the same ray, mapped spherically (what our
//!   renderer of a quadric does). Projected minus analytic is the *faceting* part: the flat
//!   triangles lie inside the sphere, so the ray meets them at another direction from the
//!   centre (zero where it looks along the radius, growing towards the silhouette).
//!
//! The figures are printed with `cargo test --release -p tex_tests --test globe --
//! --nocapture`; the bounds asserted are just above them. Images for inspection go to
//! `target/globe/` (not committed): `mesh.png`, `spherical.png`, `diff.png` (the per-pixel
//! colour difference, black 0 to white 64 LSB and above; blue where only the sphere is hit).

use std::path::{Path, PathBuf};

use tex_mapping::reference::{map, turn_distance, Mapping};
use tex_objects::mesh::{self, Mesh};

/// The daymap's size, the unit of the texel figures.
const TW: usize = 2048;
const TH: usize = 1024;
/// The view: SIDE x SIDE pixels.
const SIDE: usize = 256;

fn fetched(name: &str) -> PathBuf {
    tex_volume::data::fetched(&tex_tests::repo(), name).unwrap_or_else(|e| panic!("{e}"))
}

fn load_mesh() -> Mesh {
    mesh::read(&fetched("globe.vtk")).unwrap_or_else(|e| panic!("{e}"))
}

/// The daymap in f64 RGB, row 0 the image's top.
struct Daymap {
    w: usize,
    h: usize,
    rgb: Vec<[f64; 3]>,
    /// FNV-1a of the decoded bytes: printed, so a decoder giving other pixels shows.
    hash: u64,
}

impl Daymap {
    fn load() -> Daymap {
        let path = fetched("2k_earth_daymap.jpg");
        let img = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        for &b in img.as_raw() {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x100_0000_01b3);
        }
        let rgb = img.pixels().map(|p| p.0.map(f64::from)).collect();
        Daymap { w, h, rgb, hash }
    }

    fn texel(&self, x: usize, y: usize) -> [f64; 3] {
        self.rgb[y * self.w + x]
    }

    /// Bilinear at `(u, v)` in `[0, 1]`: texel `i`'s centre at `(i + 1/2) / w`; U repeats
    /// (the columns either side of the seam are blended), V clamps to the edge rows.
    fn sample(&self, u: f64, v: f64) -> [f64; 3] {
        let x = u * self.w as f64 - 0.5;
        let y = v * self.h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let i0 = (x0 as i64).rem_euclid(self.w as i64) as usize;
        let i1 = (i0 + 1) % self.w;
        let row = |k: f64| (k.max(0.0) as usize).min(self.h - 1);
        let (j0, j1) = (row(y0), row(y0 + 1.0));
        let (a, b, c, d) = (self.texel(i0, j0), self.texel(i1, j0), self.texel(i0, j1), self.texel(i1, j1));
        std::array::from_fn(|k| {
            let top = a[k] * (1.0 - fx) + b[k] * fx;
            let bot = c[k] * (1.0 - fx) + d[k] * fx;
            top * (1.0 - fy) + bot * fy
        })
    }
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

fn normalise(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    [a[0] / n, a[1] / n, a[2] / n]
}

/// The fitted sphere.
#[derive(Clone, Copy, Debug)]
struct Sphere {
    c: [f64; 3],
    r: f64,
}

/// The fit and what it says about the mesh.
struct Fit {
    sphere: Sphere,
    distinct: usize,
    /// Largest `| |p - c| - r |` over the points, relative to `r`.
    max_dev: f64,
    /// How far the plain mean of all 540 points is from the fitted centre, relative to `r`.
    naive_offset: f64,
}

/// Centre = mean of the *distinct* points, radius = their mean distance from it. The file
/// repeats the seam column (`s = 0` and `s = 1` at the same points) and each pole 36
/// times; the plain mean of all points is pulled towards `-X` and the poles by those copies
/// (reported as `naive_offset`), the distinct points are the sphere's even sampling.
fn fit(points: &[[f64; 3]]) -> Fit {
    let mean = |ps: &[[f64; 3]]| {
        let mut c = [0.0; 3];
        for p in ps {
            for k in 0..3 {
                c[k] += p[k] / ps.len() as f64;
            }
        }
        c
    };
    // The copies are equal to rounding (the seam's `y` is `+-R sin(pi)`, about 1e-6 mm):
    // points are the same when they agree on a grid of 1e-9 of the globe's extent.
    let extent = points.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    let key = |p: &[f64; 3]| p.map(|x| (x / extent * 1e9).round() as i64);
    let mut d: Vec<[f64; 3]> = points.to_vec();
    d.sort_by_key(key);
    d.dedup_by_key(|p| key(p));
    let c = mean(&d);
    let r = d.iter().map(|p| dot(sub(*p, c), sub(*p, c)).sqrt()).sum::<f64>() / d.len() as f64;
    let max_dev = points.iter().map(|p| (dot(sub(*p, c), sub(*p, c)).sqrt() - r).abs()).fold(0.0, f64::max) / r;
    let naive = sub(mean(points), c);
    Fit { sphere: Sphere { c, r }, distinct: d.len(), max_dev, naive_offset: dot(naive, naive).sqrt() / r }
}

/// The texture object's frame (see the module documentation): a half turn about Z about
/// the centre.
fn model(s: &Sphere, p: [f64; 3]) -> [f64; 3] {
    [-(p[0] - s.c[0]), -(p[1] - s.c[1]), p[2] - s.c[2]]
}

/// Our spherical `(U, V)` of a point.
fn uv(s: &Sphere, p: [f64; 3]) -> [f64; 2] {
    let m = map(Mapping::Spherical, model(s, p));
    [m[0], m[1]]
}

/// The mesh's `(s, t)` as our `(U, V)`.
fn mesh_uv(st: [f64; 2]) -> [f64; 2] {
    [st[0], 1.0 - st[1]]
}

/// `|dU|` (the short way round) and `|dV|` in texels of the daymap.
fn duv_texels(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [turn_distance(a[0], b[0]) * TW as f64, (a[1] - b[1]).abs() * TH as f64]
}

/// The angle between the surface directions of two `(U, V)`, in texels of the equator
/// (`2 pi / 2048` radians): the distance on the globe, which `dU` overstates near a pole.
fn arc_texels(a: [f64; 2], b: [f64; 2]) -> f64 {
    let dir = |q: [f64; 2]| {
        let (th, ph) = (std::f64::consts::PI * q[1], std::f64::consts::TAU * q[0]);
        [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]
    };
    let (p, q) = (dir(a), dir(b));
    let c = cross(p, q);
    dot(c, c).sqrt().atan2(dot(p, q)) * TW as f64 / std::f64::consts::TAU
}

/// Is `p` a pole vertex (on the Z axis through the centre, where U is undefined)?
fn is_pole(s: &Sphere, p: [f64; 3]) -> bool {
    let m = model(s, p);
    m[0].hypot(m[1]) < 1e-9 * s.r
}

/// Max and mean of a stream of values.
#[derive(Clone, Copy, Debug, Default)]
struct Stat {
    max: f64,
    sum: f64,
    n: usize,
}

impl Stat {
    fn add(&mut self, x: f64) {
        assert!(x.is_finite(), "a non-finite difference");
        self.max = self.max.max(x);
        self.sum += x;
        self.n += 1;
    }

    fn mean(&self) -> f64 {
        self.sum / self.n.max(1) as f64
    }
}

#[test]
fn frame_matches_the_mesh_tcoords() {
    let m = load_mesh();
    let tc = m.tcoords.as_ref().expect("globe.vtk has texture coordinates");
    assert_eq!((m.points.len(), m.triangles.len(), m.polygons_fanned), (540, 980, 0));
    let f = fit(&m.points);
    let s = f.sphere;
    let degenerate = m
        .triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|k| m.points[k]);
            let n = cross(sub(b, a), sub(c, a));
            dot(n, n).sqrt() < 1e-12 * s.r * s.r
        })
        .count();
    println!(
        "globe.vtk: {} points ({} distinct), {} triangles ({degenerate} of zero area at the poles)",
        m.points.len(),
        f.distinct,
        m.triangles.len()
    );
    println!(
        "fitted sphere: centre ({:.3e}, {:.3e}, {:.3e}) = {:.3e} r from the origin, radius {:.6e}; \
         max |dist - r| / r {:.3e}; plain mean of all points off by {:.5} r",
        s.c[0],
        s.c[1],
        s.c[2],
        dot(s.c, s.c).sqrt() / s.r,
        s.r,
        f.max_dev,
        f.naive_offset
    );
    // On a sphere of radius 6371 km (in mm) about the origin to rounding.
    assert_eq!(f.distinct, 457, "35 meridians x 13 rows and the two poles");
    assert!(f.max_dev <= 3.0e-16, "the points are off the sphere by {:e} r", f.max_dev);
    assert!(dot(s.c, s.c).sqrt() / s.r <= 2.4e-16 && (s.r / 6.371e9 - 1.0).abs() <= 1e-15, "{s:?}");
    assert!((f.naive_offset - 0.01644).abs() <= 5e-6, "{}", f.naive_offset);

    // The eight candidate conventions, without the frame: the mean |dU| (turns) and |dV|.
    let poles: Vec<bool> = m.points.iter().map(|&p| is_pole(&s, p)).collect();
    assert_eq!(poles.iter().filter(|&&b| b).count(), 72, "36 copies of each pole");
    let mut best = None;
    for mirror in [false, true] {
        for half in [false, true] {
            for flip in [false, true] {
                let (mut du, mut dv) = (0.0, 0.0);
                for (i, &p) in m.points.iter().enumerate().filter(|&(i, _)| !poles[i]) {
                    let q = map(Mapping::Spherical, sub(p, s.c));
                    let su = if mirror { -tc[i][0] } else { tc[i][0] } + if half { 0.5 } else { 0.0 };
                    let sv = if flip { 1.0 - tc[i][1] } else { tc[i][1] };
                    du += turn_distance(q[0], su);
                    dv += (q[1] - sv).abs();
                }
                let n = (m.points.len() - 72) as f64;
                let e = (du / n, dv / n);
                if !mirror && half && flip {
                    assert!(e.0 < 1e-12 && e.1 < 1e-12, "U = s + 1/2, V = 1 - t: {e:?}");
                } else {
                    assert!(
                        e.0 > 0.1 || e.1 > 0.1,
                        "another convention fits too (mirror {mirror}, half {half}, flip {flip}): {e:?}"
                    );
                }
                if best.is_none_or(|(b, _): (f64, _)| e.0 + e.1 < b) {
                    best = Some((e.0 + e.1, (mirror, half, flip)));
                }
            }
        }
    }
    assert_eq!(best.unwrap().1, (false, true, true));

    // With the frame: per vertex, in texels of the daymap.
    let (mut du, mut dv) = (Stat::default(), Stat::default());
    for (i, &p) in m.points.iter().enumerate().filter(|&(i, _)| !poles[i]) {
        let d = duv_texels(uv(&s, p), mesh_uv(tc[i]));
        du.add(d[0]);
        dv.add(d[1]);
    }
    println!(
        "per vertex ({} off the poles), framed spherical map vs the mesh's tcoords: \
         |dU| max {:.3e} mean {:.3e}, |dV| max {:.3e} mean {:.3e} texels (2048 x 1024)",
        du.n,
        du.max,
        du.mean(),
        dv.max,
        dv.mean()
    );
    assert_eq!(du.n, 468);
    // Equal to rounding (an ulp of U is 2.3e-13 texels of 2048): the mesh's tcoords are
    // our framed spherical mapping of its vertices.
    assert!(du.max <= 5.2e-13 && dv.max <= 2.3e-13, "{du:?} {dv:?}");
}

/// A pinhole camera looking at `target` from `eye`, `+Z` up, square pixels.
struct Camera {
    eye: [f64; 3],
    fwd: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    /// Tangent of half the field of view.
    tan_half: f64,
}

impl Camera {
    fn new(eye: [f64; 3], target: [f64; 3], tan_half: f64) -> Camera {
        let fwd = normalise(sub(target, eye));
        let right = normalise(cross(fwd, [0.0, 0.0, 1.0]));
        let up = cross(right, fwd);
        Camera { eye, fwd, right, up, tan_half }
    }

    /// The direction of pixel `(i, j)`'s centre ray, `j = 0` the top row.
    fn ray(&self, i: usize, j: usize) -> [f64; 3] {
        let x = ((i as f64 + 0.5) / SIDE as f64 * 2.0 - 1.0) * self.tan_half;
        let y = (1.0 - (j as f64 + 0.5) / SIDE as f64 * 2.0) * self.tan_half;
        std::array::from_fn(|k| self.fwd[k] + x * self.right[k] + y * self.up[k])
    }
}

/// The nearer intersection of a ray with the sphere, `t > 0`.
fn hit_sphere(s: &Sphere, o: [f64; 3], d: [f64; 3]) -> Option<[f64; 3]> {
    let oc = sub(o, s.c);
    let (a, b, c) = (dot(d, d), dot(oc, d), dot(oc, oc) - s.r * s.r);
    let disc = b * b - a * c;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    (t > 0.0).then(|| std::array::from_fn(|k| o[k] + t * d[k]))
}

/// One pixel of the three routes (see the module documentation): `(U, V)` and colour.
#[derive(Clone, Copy, Default)]
struct Pixel {
    mesh: Option<([f64; 2], [f64; 3])>,
    projected: Option<([f64; 2], [f64; 3])>,
    analytic: Option<([f64; 2], [f64; 3])>,
    /// The cosine between the sphere's normal at the analytic hit and the ray back to the
    /// eye: 1 facing the eye, 0 at the silhouette.
    facing: f64,
}

/// The bounds asserted (just above the measured values, the last printed digit up):
/// `[zone][mesh vs analytic, projected vs analytic, mesh vs projected]` =
/// `[colour max, colour mean, PSNR (at least), |dU| max, |dV| max, arc max, arc mean]`.
#[rustfmt::skip]
const BOUNDS: [[[f64; 7]; 3]; 4] = [
    [[218.145, 5.060, 26.05, 144.157, 51.759, 61.251, 3.169], [217.327, 5.253, 25.86, 110.554, 52.343, 61.345, 3.044], [177.643, 2.317, 31.44, 50.690, 0.712, 3.192, 0.664]],
    [[11.073, 0.027, 60.72, 4.549, 1.833, 3.203, 0.954], [12.227, 0.027, 60.28, 1.457, 1.480, 1.527, 0.615], [14.527, 0.034, 58.19, 3.275, 0.711, 2.399, 0.761]],
    [[181.794, 3.489, 28.57, 19.259, 5.458, 6.913, 2.086], [183.299, 3.802, 27.95, 10.035, 5.619, 5.915, 1.988], [157.010, 2.420, 30.98, 9.535, 0.712, 3.135, 0.657]],
    [[218.145, 11.688, 21.92, 144.157, 51.759, 61.251, 6.915], [217.327, 11.756, 21.95, 110.554, 52.343, 61.345, 6.872], [177.643, 3.602, 29.91, 50.690, 0.710, 3.192, 0.614]],
];

/// The decoded daymap the bounds were measured on (FNV-1a of its RGB bytes).
const DAYMAP_HASH: u64 = 0xb576_310b_c1b4_54fd;

/// The zones of `facing` the comparison is broken into, after "all": the faceting part
/// grows towards the silhouette, the mapping part does not.
const ZONES: [&str; 4] = ["all", "facing >= 0.9", "0.5 <= facing < 0.9", "facing < 0.5"];

fn zone_of(facing: f64) -> usize {
    if facing >= 0.9 {
        1
    } else if facing >= 0.5 {
        2
    } else {
        3
    }
}

/// Colour differences between two routes over the pixels both hit: max and mean of the
/// largest channel difference, and the PSNR over all three channels (8-bit peak).
#[derive(Default)]
struct Compare {
    colour: Stat,
    sq: f64,
    du: Stat,
    dv: Stat,
    arc: Stat,
}

impl Compare {
    fn add(&mut self, a: ([f64; 2], [f64; 3]), b: ([f64; 2], [f64; 3])) {
        let d: Vec<f64> = (0..3).map(|k| (a.1[k] - b.1[k]).abs()).collect();
        self.colour.add(d.iter().copied().fold(0.0, f64::max));
        self.sq += d.iter().map(|x| x * x).sum::<f64>();
        let t = duv_texels(a.0, b.0);
        self.du.add(t[0]);
        self.dv.add(t[1]);
        self.arc.add(arc_texels(a.0, b.0));
    }

    fn psnr(&self) -> f64 {
        let mse = self.sq / (3 * self.colour.n) as f64;
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }

    fn check(&self, what: &str, b: &[f64; 7]) {
        let got =
            [self.colour.max, self.colour.mean(), self.psnr(), self.du.max, self.dv.max, self.arc.max, self.arc.mean()];
        let names = ["colour max", "colour mean", "PSNR", "|dU| max", "|dV| max", "arc max", "arc mean"];
        for k in 0..7 {
            let ok = if k == 2 { got[k] >= b[k] } else { got[k] <= b[k] };
            assert!(ok, "{what}: {} {} beyond its bound {}", names[k], got[k], b[k]);
        }
    }

    fn print(&self, name: &str) {
        println!(
            "  {name:<22} colour max {:7.3} mean {:6.3} LSB, PSNR {:6.2} dB; |dU| max {:8.3} mean {:6.3}, \
             |dV| max {:6.3} mean {:6.3}, arc max {:6.3} mean {:6.3} texels",
            self.colour.max,
            self.colour.mean(),
            self.psnr(),
            self.du.max,
            self.du.mean(),
            self.dv.max,
            self.dv.mean(),
            self.arc.max,
            self.arc.mean()
        );
    }
}

fn save(dir: &Path, name: &str, px: &[[u8; 3]]) {
    let img = image::RgbImage::from_fn(SIDE as u32, SIDE as u32, |i, j| image::Rgb(px[j as usize * SIDE + i as usize]));
    let path = dir.join(name);
    img.save(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn to_u8(c: [f64; 3]) -> [u8; 3] {
    c.map(|x| x.round().clamp(0.0, 255.0) as u8)
}

/// Heat map of a colour difference: black 0, red, yellow, white at `full` LSB and above.
fn heat(d: f64, full: f64) -> [u8; 3] {
    let t = (d / full).clamp(0.0, 1.0) * 3.0;
    let ch = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    [ch(t), ch(t - 1.0), ch(t - 2.0)]
}

/// The view: from 3 radii away on the seam's meridian (`s = 0`, the mesh's `-X`), 35
/// degrees above the equator, so the seam runs up the middle of the image to the north
/// pole, which is in view 55 degrees from the centre (the visible cap reaches 70.5).
fn camera(s: &Sphere) -> Camera {
    let el = 35f64.to_radians();
    let eye = [s.c[0] - 3.0 * s.r * el.cos(), s.c[1], s.c[2] + 3.0 * s.r * el.sin()];
    // The globe's silhouette has tan = 1 / sqrt(8) = 0.354: it fills 96% of the width.
    Camera::new(eye, s.c, 0.37)
}

fn render(m: &Mesh, s: &Sphere, tex: &Daymap) -> Vec<Pixel> {
    let cam = camera(s);
    let mut out = vec![Pixel::default(); SIDE * SIDE];
    for j in 0..SIDE {
        for i in 0..SIDE {
            let d = cam.ray(i, j);
            let px = &mut out[j * SIDE + i];
            if let Some(h) = m.intersect(cam.eye, d) {
                let q = mesh_uv(h.tcoord.expect("the globe has tcoords"));
                px.mesh = Some((q, tex.sample(q[0], q[1])));
                let p = uv(s, h.point);
                px.projected = Some((p, tex.sample(p[0], p[1])));
            }
            if let Some(p) = hit_sphere(s, cam.eye, d) {
                let a = uv(s, p);
                px.analytic = Some((a, tex.sample(a[0], a[1])));
                px.facing = -dot(normalise(sub(p, s.c)), normalise(d));
            }
        }
    }
    out
}

/// The largest channel step between horizontally adjacent pixels.
fn step(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max)
}

/// Per band of 16 rows: the largest colour step between horizontal neighbours across the
/// seam (U wraps between them), and the largest between other neighbours within 24 pixels
/// of the seam in the same rows (the same kind of texture, the Pacific near 180 degrees).
fn seam_steps(px: &[Option<([f64; 2], [f64; 3])>]) -> Vec<(usize, usize, f64, f64)> {
    let mut bands = Vec::new();
    for band in 0..SIDE / 16 {
        let (mut seam, mut other, mut n) = (0.0f64, 0.0f64, 0usize);
        for j in band * 16..band * 16 + 16 {
            let row = &px[j * SIDE..(j + 1) * SIDE];
            let wraps: Vec<usize> = (0..SIDE - 1)
                .filter(|&i| matches!((row[i], row[i + 1]), (Some(a), Some(b)) if (a.0[0] - b.0[0]).abs() > 0.5))
                .collect();
            for &i in &wraps {
                seam = seam.max(step(row[i].unwrap().1, row[i + 1].unwrap().1));
                n += 1;
                for k in i.saturating_sub(24)..(i + 24).min(SIDE - 1) {
                    if let (Some(a), Some(b)) = (row[k], row[k + 1]) {
                        if !wraps.contains(&k) {
                            other = other.max(step(a.1, b.1));
                        }
                    }
                }
            }
        }
        if n > 0 {
            bands.push((band * 16, n, seam, other));
        }
    }
    bands
}

#[test]
fn mesh_and_spherical_mapping_render_the_same_globe() {
    let m = load_mesh();
    let s = fit(&m.points).sphere;
    let tex = Daymap::load();
    assert_eq!((tex.w, tex.h), (TW, TH));
    println!("daymap: {} x {}, decoded RGB FNV-1a {:016x}", tex.w, tex.h, tex.hash);
    assert_eq!(
        tex.hash, DAYMAP_HASH,
        "the JPEG decoder gives other pixels than those the bounds were measured on: re-measure them"
    );
    // The texture's own seam: column 2047 against column 0, and neighbouring columns.
    let (mut edge, mut inner) = (Stat::default(), Stat::default());
    for y in 0..TH {
        edge.add(step(tex.texel(TW - 1, y), tex.texel(0, y)));
        for x in [511, 1023, 1535] {
            inner.add(step(tex.texel(x, y), tex.texel(x + 1, y)));
        }
    }
    println!(
        "daymap seam: column 2047 vs 0 step max {:.0} mean {:.3} LSB; columns 511|512, 1023|1024, 1535|1536: max {:.0} mean {:.3}",
        edge.max,
        edge.mean(),
        inner.max,
        inner.mean()
    );
    // The texture is seamless: its edge columns differ less than columns inside it do.
    assert!(edge.max <= 32.0 && edge.mean() <= 1.206 && edge.mean() < inner.mean(), "{edge:?} {inner:?}");

    let px = render(&m, &s, &tex);
    // [zone][total, faceting, mapping]
    let mut cmp: Vec<[Compare; 3]> = (0..ZONES.len()).map(|_| Default::default()).collect();
    let (mut both, mut sphere_only, mut mesh_only) = (0, 0, 0);
    for p in &px {
        match (p.mesh, p.analytic) {
            (Some(me), Some(an)) => {
                both += 1;
                let pr = p.projected.unwrap();
                for z in [0, zone_of(p.facing)] {
                    cmp[z][0].add(me, an);
                    cmp[z][1].add(pr, an);
                    cmp[z][2].add(me, pr);
                }
            }
            (None, Some(_)) => sphere_only += 1,
            (Some(_), None) => mesh_only += 1,
            (None, None) => {}
        }
        if let Some((q, c)) = p.analytic {
            assert!(q[0].is_finite() && q[1].is_finite() && c.iter().all(|x| x.is_finite()));
            assert!((0.0..1.0).contains(&q[0]) && (0.0..=1.0).contains(&q[1]), "{q:?}");
        }
    }
    println!(
        "view {SIDE} x {SIDE}: {both} pixels hit by both, {sphere_only} by the sphere only (its silhouette is outside \
         the mesh's), {mesh_only} by the mesh only"
    );
    for (z, name) in ZONES.iter().enumerate() {
        println!("{name}: {} pixels", cmp[z][0].colour.n);
        cmp[z][0].print("mesh vs analytic");
        cmp[z][1].print("projected vs analytic");
        cmp[z][2].print("mesh vs projected");
    }

    let dir = tex_cosim::cache_dir().join("../globe");
    std::fs::create_dir_all(&dir).unwrap();
    let grey = [64u8, 64, 64];
    let img = |f: &dyn Fn(&Pixel) -> Option<[u8; 3]>| px.iter().map(|p| f(p).unwrap_or(grey)).collect::<Vec<_>>();
    save(&dir, "mesh.png", &img(&|p| p.mesh.map(|x| to_u8(x.1))));
    save(&dir, "spherical.png", &img(&|p| p.analytic.map(|x| to_u8(x.1))));
    save(
        &dir,
        "diff.png",
        &img(&|p| match (p.mesh, p.analytic) {
            (Some(a), Some(b)) => Some(heat(step(a.1, b.1), 64.0)),
            (None, Some(_)) => Some([0, 0, 160]),
            _ => None,
        }),
    );
    println!("images: {}/{{mesh,spherical,diff}}.png", dir.canonicalize().unwrap_or(dir.clone()).display());

    // No crack at the seam: across it the analytic route's colour steps are no larger than
    // its steps between other neighbours nearby in the same rows.
    for (name, route) in [
        ("analytic", px.iter().map(|p| p.analytic).collect::<Vec<_>>()),
        ("mesh", px.iter().map(|p| p.mesh).collect::<Vec<_>>()),
    ] {
        let bands = seam_steps(&route);
        for &(row, n, seam, other) in &bands {
            println!(
                "  seam, {name}, rows {row:3}..{:3}: {n:2} pairs across, max step {seam:6.2} LSB; nearby {other:6.2}",
                row + 16
            );
        }
        assert_eq!(bands.iter().map(|b| b.1).sum::<usize>(), 239, "{name}: pairs across the seam");
        for (row, _, seam, other) in bands {
            assert!(
                seam <= other,
                "{name}: a crack at the seam in rows {row}..{}: step {seam} > {other} nearby",
                row + 16
            );
        }
    }

    // The footprint along a row, |dU| between neighbours in texels, as a LOD would take it
    // from pixel differences: the short way round it is continuous across the seam; the
    // plain difference would jump to nearly the texture's width there (the mip-map crack).
    // Next to the pole (in view on the seam's line) U turns fastest and the footprint peaks
    // on the seam by geometry, so those rows are reported apart.
    let pole_row = (0..SIDE * SIDE)
        .filter_map(|k| px[k].analytic.map(|x| (x.0[1], k / SIDE)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap()
        .1;
    let (mut worst_ratio, mut near_pole, mut long_min, mut pairs) = (0.0f64, 0.0f64, f64::INFINITY, 0);
    for j in 0..SIDE {
        let a = |i: usize| px[j * SIDE + i].analytic.map(|x| x.0[0]);
        for i in 1..SIDE - 2 {
            let (Some(u0), Some(u1), Some(u2), Some(u3)) = (a(i - 1), a(i), a(i + 1), a(i + 2)) else { continue };
            if (u2 - u1).abs() <= 0.5 {
                continue;
            }
            let fp = |x: f64, y: f64| turn_distance(x, y) * TW as f64;
            let side = fp(u0, u1).max(fp(u2, u3));
            let ratio = fp(u1, u2) / side;
            if j.abs_diff(pole_row) <= 2 {
                near_pole = near_pole.max(ratio);
            } else {
                worst_ratio = worst_ratio.max(ratio);
            }
            long_min = long_min.min((u2 - u1).abs() * TW as f64);
            pairs += 1;
        }
    }
    println!(
        "footprint across the seam ({pairs} pairs): short way at most {worst_ratio:.4} x the larger of its neighbours' \
         ({near_pole:.4} within 2 rows of the pole's row {pole_row}); the plain difference at least {long_min:.1} texels"
    );
    assert!(worst_ratio <= 1.0073 && near_pole <= 1.8 && long_min >= 1735.7, "{worst_ratio} {near_pole} {long_min}");

    assert_eq!((both, sphere_only, mesh_only), (46508, 452, 0));
    for (z, name) in ZONES.iter().enumerate() {
        for (r, route) in ["mesh vs analytic", "projected vs analytic", "mesh vs projected"].iter().enumerate() {
            cmp[z][r].check(&format!("{name}, {route}"), &BOUNDS[z][r]);
        }
    }
}
