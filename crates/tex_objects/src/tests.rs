use super::*;
use proptest::prelude::*;

fn close(a: [f64; 3], b: [f64; 3], e: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= e)
}

fn placed() -> Affine {
    Affine::from_parts([1.5, 0.7, 2.0], [20.0, -35.0, 70.0], [0.3, -0.2, 6.0]).unwrap()
}

#[test]
fn affine_inverse_and_normals() {
    let t = placed();
    for p in [[0.0, 0.0, 0.0], [1.0, -2.0, 3.0], [-0.5, 0.25, 9.0]] {
        assert!(close(t.to_model(t.to_world(p)), p, 1e-12));
    }
    // A tangent in model space stays orthogonal to the mapped normal.
    let (n, tan) = ([0.3, -0.5, 0.8], [0.5, 0.3, 0.0]);
    let tw = quadric::dot(tan, n);
    assert!(tw.abs() < 1e-15);
    let tan_w = {
        let a = t.to_world(tan);
        let o = t.to_world([0.0; 3]);
        [a[0] - o[0], a[1] - o[1], a[2] - o[2]]
    };
    assert!(quadric::dot(tan_w, t.normal_to_world(n)).abs() < 1e-12);
}

#[test]
fn coefficients_round_trip_and_world_form_agrees() {
    let k = [1.0, 2.0, -0.5, 0.25, -0.75, 0.125, 1.5, -2.5, 0.5, -3.0];
    let q = Quadric::from_coefficients(k).unwrap();
    assert_eq!(q.coefficients(), k);
    let t = placed();
    let w = q.to_world(&t);
    for p in [[0.1, 0.2, 0.3], [-1.0, 2.0, 0.5], [3.0, -1.0, -2.0]] {
        let (a, b) = (q.eval(p), w.eval(t.to_world(p)));
        assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
    }
}

#[test]
fn bad_objects_are_named_errors() {
    assert_eq!(
        Quadric::from_coefficients([f64::NAN, 0., 0., 0., 0., 0., 0., 0., 0., 0.]),
        Err(ObjectError::NonFinite("quadric coefficient"))
    );
    assert_eq!(Quadric::from_coefficients([0., 0., 0., 0., 0., 0., 1., 0., 0., 0.]), Err(ObjectError::NotQuadric));
    assert_eq!(Quadric::ellipsoid([1.0, 0.0, 1.0]), Err(ObjectError::NotPositive("ellipsoid radius", 0.0)));
    assert_eq!(Quadric::hyperboloid(3), Err(ObjectError::Sheets(3)));
    assert!(matches!(Affine::new([[1., 0., 0.], [0., 1., 0.], [1., 0., 0.]], [0.0; 3]), Err(ObjectError::Singular(_))));
    assert_eq!(
        Affine::new([[1., 0., 0.], [0., f64::INFINITY, 0.], [0., 0., 1.]], [0.0; 3]),
        Err(ObjectError::NonFinite("transform"))
    );
    assert_eq!(Bump::new([0.0; 3], [1.0, -1.0, 1.0], 1.0), Err(ObjectError::NotPositive("perturbation radius", -1.0)));
    let f = FreeForm::new(&Quadric::ellipsoid([1.0; 3]).unwrap(), &[], &Affine::IDENTITY);
    assert_eq!(
        Solid::analytic(f, Affine::IDENTITY, Aabb { lo: [0.0; 3], hi: [1.0, 0.0, 1.0] }).err(),
        Some(ObjectError::EmptyClip)
    );
    let mut v = View::new(0, 4, 60.0);
    assert_eq!(v.validate(), Err(ObjectError::ViewSize(0, 4)));
    v.width = 4;
    v.fov_y_deg = f64::NAN;
    assert!(v.validate().is_err());
    let p = Properties { diffuse: 1.5, ..Properties::default() };
    assert_eq!(p.validate(), Err(ObjectError::Weight("diffuse", 1.5)));
}

#[test]
fn bound_of_a_point_is_the_value() {
    let q = Quadric::from_coefficients([1.0, 2.0, -0.5, 0.25, -0.75, 0.125, 1.5, -2.5, 0.5, -3.0]).unwrap();
    let p = [0.3, -1.25, 2.5];
    let b = q.bound(&Aabb { lo: p, hi: p });
    let f = q.eval(p);
    assert!(b.contains(f));
    assert!(b.hi - b.lo <= 1e-11, "{b:?}");
}

/// The enclosure's width shrinks linearly with the cell: halving the box halves it (to
/// first order), which is what lets the descent reject empty cells near a surface.
#[test]
fn bound_width_is_first_order_in_the_cell() {
    let q = Quadric::ellipsoid([1.0, 2.0, 0.5]).unwrap();
    let c = [0.4, 0.9, 0.2];
    let width = |r: f64| {
        let b = q.bound(&Aabb { lo: c.map(|x| x - r), hi: c.map(|x| x + r) });
        b.hi - b.lo
    };
    let g = q.gradient(c);
    let l1: f64 = g.iter().map(|x| x.abs()).sum();
    for r in [1e-2, 1e-4, 1e-6] {
        let w = width(r);
        // 2 r |g|_1 from the linear term, plus the quadratic term's r^2 sum |A_ii|.
        let quad: f64 = [1.0, 0.25, 4.0].iter().sum::<f64>() * r * r;
        assert!((w - 2.0 * r * l1 - quad).abs() <= 1e-12, "r {r}: width {w}");
    }
}

fn arb_quadric() -> impl Strategy<Value = Quadric> {
    prop::array::uniform10(-4.0f64..4.0).prop_filter_map("a quadric", |k| Quadric::from_coefficients(k).ok())
}

fn arb_box() -> impl Strategy<Value = Aabb> {
    (prop::array::uniform3(-5.0f64..5.0), prop::array::uniform3(0.0f64..3.0))
        .prop_map(|(c, r)| Aabb { lo: [0, 1, 2].map(|a| c[a] - r[a]), hi: [0, 1, 2].map(|a| c[a] + r[a]) })
}

fn samples(b: &Aabb, t: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut v: Vec<[f64; 3]> = b.corners().to_vec();
    v.extend(t.iter().map(|s| [0, 1, 2].map(|a| b.lo[a] + s[a] * (b.hi[a] - b.lo[a]))));
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Soundness: F at the corners and at random points of the box is in the enclosure.
    #[test]
    fn quadric_bound_encloses_the_function(q in arb_quadric(), b in arb_box(),
                                           t in prop::collection::vec(prop::array::uniform3(0.0f64..=1.0), 16)) {
        let e = q.bound(&b);
        for p in samples(&b, &t) {
            prop_assert!(e.contains(q.eval(p)), "F({p:?}) = {} outside {e:?}", q.eval(p));
        }
    }

    /// The same for free forms: a placed quadric with up to three bumps of either sign.
    #[test]
    fn free_form_bound_encloses_the_function(q in arb_quadric(), b in arb_box(),
            bumps in prop::collection::vec((prop::array::uniform3(-3.0f64..3.0), prop::array::uniform3(0.2f64..3.0), -5.0f64..5.0), 0..4),
            t in prop::collection::vec(prop::array::uniform3(0.0f64..=1.0), 16)) {
        let bumps: Vec<Bump> = bumps.into_iter().map(|(c, r, s)| Bump::new(c, r, s).unwrap()).collect();
        let f = FreeForm::new(&q, &bumps, &placed());
        let e = f.bound(&b);
        for p in samples(&b, &t) {
            prop_assert!(e.contains(f.eval(p)), "F'({p:?}) = {} outside {e:?}", f.eval(p));
        }
    }
}

/// The ray `z * d` (d with z = 1) against the sphere |X - c| = r: the depths of entry and
/// exit, if it meets it.
fn ray_sphere(d: [f64; 3], c: [f64; 3], r: f64) -> Option<(f64, f64)> {
    let a = quadric::dot(d, d);
    let b = -2.0 * quadric::dot(d, c);
    let k = quadric::dot(c, c) - r * r;
    let disc = b * b - 4.0 * a * k;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    Some(((-b - s) / (2.0 * a), (-b + s) / (2.0 * a)))
}

fn ball(c: [f64; 3], r: f64) -> Solid {
    let t = Affine::new([[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, r]], c).unwrap();
    let f = FreeForm::new(&Quadric::ellipsoid([1.0; 3]).unwrap(), &[], &t);
    // The clip box clears the sphere (a box tangent to it would make its faces compete
    // with the sphere for the normal at the tangent points).
    Solid::analytic(f, t, Aabb { lo: [-1.01; 3], hi: [1.01; 3] }).unwrap()
}

/// How far the hit may sit from the centre ray's exact intersection at depth `z`: half a
/// leaf, plus the depth the surface's tangent plane (normal `n`) spans across half the
/// pixel's footprint (`0.5 z / f` in x and in y), measured along the ray `d` (z = 1): the
/// leaf is the first one the surface enters anywhere in the pixel, not on its centre ray.
/// A convex surface seen from outside lies behind its tangent plane, so the plane bounds
/// how near it comes; seen from inside (radius `concave`) it comes nearer by the sag
/// `delta^2 / (2 R)` over the half diagonal `delta`, along the ray.
fn allowed(z: f64, dz: f64, n: [f64; 3], d: [f64; 3], f: f64, concave: Option<f64>) -> f64 {
    let half = 0.5 * z / f;
    let sag = concave.map_or(0.0, |r| 2.0 * half * half / (2.0 * r));
    0.5 * dz + ((n[0].abs() + n[1].abs()) * half + sag) / quadric::dot(n, d).abs()
}

/// A sphere against the analytic ray intersection, pixel by pixel: the same pixels are hit
/// but for pixels the silhouette passes through, and the depth is within [`allowed`].
#[test]
fn sphere_matches_the_analytic_intersection() {
    let view = View::new(96, 64, 50.0);
    let f = view.focal();
    let (c, r) = ([0.4, -0.3, 5.0], 1.3);
    let out = render(&view, &[ball(c, r)]).unwrap();
    let (mut worst, mut worst_miss, mut edge_only, mut hits) = (0.0f64, 0.0f64, 0, 0);
    for j in 0..view.height {
        for i in 0..view.width {
            let d = view.ray(i, j);
            let exact = ray_sphere(d, c, r);
            let got = out.hits[(j * view.width + i) as usize];
            match (exact, got) {
                (Some((z, _)), Some(h)) => {
                    hits += 1;
                    let p = d.map(|x| x * z);
                    let n = quadric::normalise([p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
                    worst = worst.max((h.z - z).abs() / allowed(z, h.dz, n, d, f, None));
                    // The normal is the sphere's at the hit.
                    let nh = quadric::normalise([h.point[0] - c[0], h.point[1] - c[1], h.point[2] - c[2]]);
                    assert!(close(nh, h.normal, 1e-9), "pixel ({i}, {j}): normal {:?} vs {nh:?}", h.normal);
                }
                (None, Some(h)) => {
                    // A miss drawn as a hit: the sphere passes through the pixel's
                    // footprint, within half its diagonal of the centre ray.
                    let a = quadric::normalise(d);
                    let cp = quadric::dot(c, a);
                    let dist = (quadric::dot(c, c) - cp * cp).sqrt() - r;
                    worst_miss = worst_miss.max(dist / (0.5 * std::f64::consts::SQRT_2 * h.z / f));
                    edge_only += 1;
                }
                (Some((z, _)), None) => panic!("pixel ({i}, {j}): the sphere at depth {z} was lost"),
                (None, None) => {}
            }
        }
    }
    eprintln!(
        "sphere: {hits} hits, {edge_only} silhouette-only (worst {worst_miss:.4} half diagonals), worst depth error {worst:.4} of allowed, {:?}",
        out.stats
    );
    assert!(hits > 1000);
    assert!(worst <= 1.0, "depth error {worst} of allowed");
    assert!(worst_miss <= 1.0, "a silhouette hit {worst_miss} half diagonals from the sphere");
    // Measured 78 (of a silhouette about 112 pixels around).
    assert!(edge_only <= 80, "{edge_only} silhouette pixels");
}

/// `View::refine`: the centre ray's crossing, found past the leaf (the footprint's first
/// contact) and refined by false position; the leaf's middle is up to half a leaf plus the
/// slope's spread off. Every pixel the centre ray hits comes out within 2.46e-11 relative of
/// the exact depth after 16 steps (the grazing rays at the silhouette converge slowest: a near
/// double root), and the depth error falls with the steps.
#[test]
fn refined_hits_converge_to_the_exact_depth() {
    let (c, r) = ([0.4, -0.3, 5.0], 1.3);
    let mut worst_by_steps = Vec::new();
    for steps in [0, 2, 4, 16] {
        let view = View { refine: steps, ..View::new(96, 64, 50.0) };
        let out = render(&view, &[ball(c, r)]).unwrap();
        let (mut worst, mut n) = (0.0f64, 0);
        for j in 0..view.height {
            for i in 0..view.width {
                let (Some((z, _)), Some(h)) =
                    (ray_sphere(view.ray(i, j), c, r), out.hits[(j * view.width + i) as usize])
                else {
                    continue;
                };
                worst = worst.max((h.z - z).abs() / z);
                n += 1;
            }
        }
        assert!(n > 1000, "{n} pixels");
        eprintln!("refine {steps}: worst relative depth error {worst:.3e} over {n} pixels");
        worst_by_steps.push(worst);
    }
    assert!(worst_by_steps.windows(2).all(|w| w[1] < w[0]), "{worst_by_steps:?}");
    // Measured 2.45e-11: the slowest are grazing rays at the silhouette (a near double root).
    assert!(worst_by_steps[3] <= 2.46e-11, "{worst_by_steps:?}");
}

/// The camera inside a sphere sees its inner wall everywhere, at the far intersection,
/// and the normal points outward (away from the eye).
#[test]
fn camera_inside_a_sphere_sees_the_inner_wall() {
    let view = View::new(32, 32, 90.0);
    let f = view.focal();
    let (c, r) = ([0.2, 0.1, 0.3], 4.0);
    let out = render(&view, &[ball(c, r)]).unwrap();
    let mut worst = 0.0f64;
    for j in 0..view.height {
        for i in 0..view.width {
            let h = out.hits[(j * view.width + i) as usize].expect("every pixel sees the wall");
            let d = view.ray(i, j);
            let (_, far) = ray_sphere(d, c, r).unwrap();
            let p = d.map(|x| x * far);
            let n = quadric::normalise([p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
            worst = worst.max((h.z - far).abs() / allowed(far, h.dz, n, d, f, Some(r)));
            assert!(quadric::dot(h.normal, h.point) > 0.0);
        }
    }
    eprintln!("inside: worst depth error {worst:.4} of allowed");
    assert!(worst <= 1.0, "depth error {worst} of allowed");
}

/// An object smaller than a pixel is not lost: the pixel whose frustum holds it finds it.
#[test]
fn sub_pixel_objects_are_found() {
    let view = View::new(64, 64, 60.0);
    let f = view.focal();
    for (k, r) in [0.2, 0.05, 0.01].iter().enumerate() {
        // Radius r pixels at depth 10.
        let z = 10.0;
        let radius = r * z / f;
        let c = [0.37 * z / f + k as f64 * 0.1, -0.21 * z / f, z];
        let out = render(&view, &[ball(c, radius)]).unwrap();
        let n = out.hits.iter().filter(|h| h.is_some()).count();
        assert!(n >= 1, "radius {r} px: not found");
        assert!(n <= 4, "radius {r} px: {n} pixels");
    }
}

/// A cylinder cut by its clip box, seen end-on: the cap is a flat disc at the clip face,
/// its normal the face's.
#[test]
fn clipped_cylinder_shows_its_cap() {
    let view = View::new(48, 48, 40.0);
    let t = Affine::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 6.0]).unwrap();
    let f = FreeForm::new(&Quadric::cylinder(1.0, 1.0).unwrap(), &[], &t);
    let s = Solid::analytic(f, t, Aabb { lo: [-2.0, -2.0, -1.5], hi: [2.0, 2.0, 1.5] }).unwrap();
    let out = render(&view, &[s]).unwrap();
    let mut caps = 0;
    for j in 0..view.height {
        for i in 0..view.width {
            let d = view.ray(i, j);
            // The ray meets the cap plane z = 4.5 inside the unit disc.
            let (x, y) = (d[0] * 4.5, d[1] * 4.5);
            let h = out.hits[(j * view.width + i) as usize];
            if x * x + y * y < 0.9 {
                let h = h.expect("cap pixel");
                assert!((h.z - 4.5).abs() <= 0.51 * h.dz, "pixel ({i}, {j}) depth {}", h.z);
                assert!(close(h.normal, [0.0, 0.0, -1.0], 1e-12), "{:?}", h.normal);
                caps += 1;
            }
        }
    }
    assert!(caps > 100);
}

/// A free form: the hit is where F' changes sign along the pixel's ray, within a voxel,
/// and a bump moves the surface where its support is and nowhere else.
#[test]
fn free_form_surface_is_where_the_sign_changes() {
    let view = View::new(64, 64, 45.0);
    let t = Affine::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 6.0]).unwrap();
    let base = Quadric::ellipsoid([1.5, 1.5, 1.5]).unwrap();
    // An outward bump on the near side (towards the eye, -z in model space) and a dent.
    let bumps = [
        Bump::new([0.0, 0.0, -1.5], [0.6, 0.6, 0.6], -3.0).unwrap(),
        Bump::new([0.9, 0.9, -0.9], [0.5; 3], 4.0).unwrap(),
    ];
    let form = FreeForm::new(&base, &bumps, &t);
    let clip = Aabb { lo: [-2.5; 3], hi: [2.5; 3] };
    let bumpy = render(&view, &[Solid::analytic(form.clone(), t, clip).unwrap()]).unwrap();
    let plain = render(&view, &[Solid::analytic(FreeForm::new(&base, &[], &t), t, clip).unwrap()]).unwrap();
    let (mut moved, mut checked) = (0, 0);
    for (k, h) in bumpy.hits.iter().enumerate() {
        let Some(h) = h else { continue };
        let (i, j) = (k as u32 % view.width, k as u32 / view.width);
        let d = view.ray(i, j);
        let at = |z: f64| form.eval(d.map(|x| x * z));
        // Outside a voxel nearer, inside (or past the solid) a voxel farther.
        assert!(at(h.z - h.dz) > 0.0, "pixel ({i}, {j}): F' <= 0 a voxel in front of the hit");
        checked += 1;
        if let Some(p) = plain.hits[k] {
            if (p.z - h.z).abs() > 2.0 * h.dz {
                moved += 1;
                let m = h.model;
                let near_bump = bumps.iter().any(|b| (0..3).all(|a| (m[a] - b.centre[a]).abs() <= b.radius[a] + 0.3));
                assert!(near_bump, "pixel ({i}, {j}) moved away from every bump: {m:?}");
            }
        }
    }
    assert!(checked > 1000);
    assert!(moved > 20, "the bumps moved {moved} pixels");
}

#[test]
fn phong_faces_the_eye_and_stays_in_range() {
    let p = Properties::default();
    let l = Light { direction: [0.0, 0.0, -1.0] };
    // A wall facing the eye, lit head-on: ambient + diffuse + full specular.
    let c = phong(&p, &l, [0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
    let want = (0.8 * (0.15 + 0.75) + 0.25f64).min(1.0);
    assert!((c[0] - want).abs() < 1e-12, "{c:?}");
    // The same wall with its normal the other way (seen from inside) shades the same.
    assert_eq!(phong(&p, &l, [0.0, 0.0, 5.0], [0.0, 0.0, 1.0]), c);
}

#[test]
fn rendering_is_deterministic_and_work_is_counted() {
    let view = View::new(40, 30, 60.0);
    let s = [ball([0.0, 0.0, 4.0], 1.0), ball([1.0, 0.5, 6.0], 1.0)];
    let a = render(&view, &s).unwrap();
    let b = render(&view, &s).unwrap();
    assert_eq!(a.hits, b.hits);
    assert_eq!(a.stats, b.stats);
    assert_eq!(a.stats.leaves as usize, a.hits.iter().filter(|h| h.is_some()).count());
    // Occlusion: where both are on the ray the nearer ball wins.
    let centre = a.hits[(15 * 40 + 20) as usize].unwrap();
    assert_eq!(centre.solid, 0);
}

fn hills(n: usize) -> Terrain {
    let h = (0..n * n).map(|k| {
        let (i, j) = ((k % n) as f64, (k / n) as f64);
        2.0 + 1.5 * (i / 4.0).sin() * (j / 5.0).cos() + 0.1 * ((i * 7.0 + j * 3.0) % 5.0)
    });
    Terrain::new(n, n, h.collect(), 1.0).unwrap()
}

/// Model z (height) to world y (up), model y to world z (depth): a floor in front of and
/// below the eye.
fn floor_transform(s: f64) -> Affine {
    Affine::new([[s, 0.0, 0.0], [0.0, 0.0, s], [0.0, s, 0.0]], [-4.0, -2.5, 3.0]).unwrap()
}

#[test]
fn terrain_pyramid_gives_every_range_exactly() {
    let t = hills(37);
    let cells = 36;
    let exact = |i0: usize, i1: usize, j0: usize, j1: usize| {
        let mut r = (f64::INFINITY, f64::NEG_INFINITY);
        for j in j0..=j1 + 1 {
            for i in i0..=i1 + 1 {
                let h = t.heights[j * 37 + i];
                r = (r.0.min(h), r.1.max(h));
            }
        }
        r
    };
    for i0 in (0..cells).step_by(5) {
        for i1 in (i0..cells).step_by(3) {
            for j0 in (0..cells).step_by(7) {
                for j1 in (j0..cells).step_by(4) {
                    let (lo, hi) = t.range(i0, i1, j0, j1);
                    let (elo, ehi) = exact(i0, i1, j0, j1);
                    assert_eq!((lo, hi), (elo, ehi), "cells {i0}..={i1} x {j0}..={j1}");
                }
            }
        }
    }
    let whole = t.range(0, cells - 1, 0, cells - 1);
    assert_eq!(whole, exact(0, cells - 1, 0, cells - 1));
}

#[test]
fn bad_terrains_are_named_errors() {
    assert_eq!(Terrain::new(1, 4, vec![0.0; 4], 1.0), Err(ObjectError::GridSize(1, 4)));
    assert_eq!(Terrain::new(2, 2, vec![0.0; 3], 1.0), Err(ObjectError::GridLength(3, 4)));
    assert_eq!(Terrain::new(2, 2, vec![0.0, f64::NAN, 0.0, 0.0], 1.0), Err(ObjectError::NonFinite("height")));
    assert_eq!(Terrain::new(2, 2, vec![0.0; 4], 0.0), Err(ObjectError::NotPositive("terrain thickness", 0.0)));
}

/// The terrain against its marched intersections (stepped and bisected on the bilinear
/// heights) along 5 x 5 rays through each pixel's footprint, corners included: no pixel
/// loses the ground, the hit's leaf starts no later than the nearest of those rays' hits
/// (nothing nearer was skipped: exact, as the descent is sound), it ends no earlier than
/// the measured gap before the nearest hit, and the centre ray a voxel in front of the hit
/// is outside the solid.
#[test]
fn terrain_matches_its_marched_intersection() {
    let view = View::new(32, 24, 60.0);
    let f = view.focal();
    let tr = floor_transform(0.25);
    let grid = hills(33);
    let solid = Solid::terrain(grid.clone(), tr);
    let out = render(&view, std::slice::from_ref(&solid)).unwrap();
    let inside = |p: [f64; 3]| {
        let m = tr.to_model(p);
        (0.0..=32.0).contains(&m[0])
            && (0.0..=32.0).contains(&m[1])
            && m[2] <= grid.height(m[0], m[1])
            && m[2] >= grid.base
    };
    // The first depth where the ray d (z = 1) is inside, through the terrain's depths 3..11.
    let march = |d: [f64; 3]| {
        let step = 4e-3;
        let mut z = 3.0;
        while z < 11.0 {
            if inside(d.map(|x| x * z)) {
                let (mut a, mut b) = (z - step, z);
                for _ in 0..40 {
                    let m = 0.5 * (a + b);
                    if inside(d.map(|x| x * m)) {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                return Some(b);
            }
            z += step;
        }
        None
    };
    let (mut early, mut hits) = (0.0f64, 0);
    for j in 0..view.height {
        for i in 0..view.width {
            let c = view.ray(i, j);
            let nearest = (0..25)
                .filter_map(|k| {
                    march([c[0] + ((k % 5) as f64 / 4.0 - 0.5) / f, c[1] + ((k / 5) as f64 / 4.0 - 0.5) / f, 1.0])
                })
                .fold(None, |a: Option<f64>, z| Some(a.map_or(z, |a| a.min(z))));
            let got = out.hits[(j * view.width + i) as usize];
            if let Some(h) = got {
                assert!(!inside(c.map(|x| x * (h.z - h.dz))), "pixel ({i}, {j}): inside a voxel in front of the hit");
            }
            match (nearest, got) {
                (Some(z), Some(h)) => {
                    hits += 1;
                    // The marching step and bisection put z within 1e-9 of the truth.
                    assert!(h.z - 0.5 * h.dz <= z + 1e-9, "pixel ({i}, {j}): hit {} after a footprint ray's {z}", h.z);
                    early = early.max((z - (h.z + 0.5 * h.dz)) / h.dz);
                }
                (Some(z), None) => panic!("pixel ({i}, {j}): the ground at {z} was lost"),
                _ => {}
            }
        }
    }
    eprintln!(
        "terrain: {hits} hits, leaf ends at most {early:.3} voxels before the nearest footprint ray's hit, {:?}",
        out.stats
    );
    assert!(hits > 200);
    // Measured 4.659: a leaf is tested through its box, whose height range at a grazing
    // angle is wider than the slanted frustum's over each point of its footprint (and the
    // 25 rays may miss where the surface first enters between them).
    assert!(early <= 4.7, "a leaf {early} voxels in front of the nearest footprint hit");
}

/// Every kind of object in one view (an ellipsoid, a cylinder cut by its clip box, a free
/// form with three perturbations, a height grid): occlusion between them, each one seen,
/// and the work, which docs/ARCHITECTURE.md 17.4 quotes.
#[test]
fn every_kind_of_object_in_one_view() {
    let view = View::new(320, 240, 50.0);
    let t1 = Affine::from_parts([1.0; 3], [0.0; 3], [-1.6, 0.2, 6.0]).unwrap();
    let ball = Solid::analytic(
        FreeForm::new(&Quadric::ellipsoid([1.0, 0.8, 1.0]).unwrap(), &[], &t1),
        t1,
        Aabb { lo: [-1.1; 3], hi: [1.1; 3] },
    );
    let t2 = Affine::from_parts([1.0; 3], [90.0, 0.0, 0.0], [1.4, 0.0, 7.0]).unwrap();
    let cyl = Solid::analytic(
        FreeForm::new(&Quadric::cylinder(0.7, 0.7).unwrap(), &[], &t2),
        t2,
        Aabb { lo: [-1.0, -1.0, -1.2], hi: [1.0, 1.0, 1.2] },
    );
    let t3 = Affine::from_parts([1.0; 3], [0.0; 3], [0.0, 1.6, 9.0]).unwrap();
    let bumps = [
        Bump::new([0.0, 0.0, -1.0], [0.5; 3], -2.0).unwrap(),
        Bump::new([0.7, 0.7, -0.3], [0.4; 3], 3.0).unwrap(),
        Bump::new([-0.8, 0.2, -0.4], [0.5; 3], -1.5).unwrap(),
    ];
    let blob = Solid::analytic(
        FreeForm::new(&Quadric::ellipsoid([1.0; 3]).unwrap(), &bumps, &t3),
        t3,
        Aabb { lo: [-1.6; 3], hi: [1.6; 3] },
    );
    let n = 65;
    let h: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = ((k % n) as f64, (k / n) as f64);
            3.0 + 2.0 * (i / 6.0).sin() * (j / 7.0).cos()
        })
        .collect();
    let tr = Affine::new([[0.15, 0.0, 0.0], [0.0, 0.0, 0.15], [0.0, 0.15, 0.0]], [-4.8, -2.6, 4.0]).unwrap();
    let terrain = Solid::terrain(Terrain::new(n, n, h, 1.0).unwrap(), tr);
    let solids = [ball.unwrap(), cyl.unwrap(), blob.unwrap(), terrain];
    let out = render(&view, &solids).unwrap();
    let mut seen = [0usize; 4];
    for h in out.hits.iter().flatten() {
        seen[h.solid] += 1;
    }
    eprintln!("every kind: pixels per object {seen:?}, {:?}", out.stats);
    assert!(seen.iter().all(|&n| n > 500), "{seen:?}");
    assert_eq!(out.stats.leaves as usize, seen.iter().sum::<usize>());
    // The ellipsoid's centre pixel: (x, y) = (-1.6, 0.2) at depth 6, in front of everything.
    let f = view.focal();
    let (i, j) = ((-1.6 / 6.0 * f + 159.5).round() as u32, (119.5 - 0.2 / 6.0 * f).round() as u32);
    assert_eq!(out.hits[(j * 320 + i) as usize].unwrap().solid, 0);
}

/// The two LOD rules on a sphere with a spherical texture object (256 x 128 texels, so the
/// map is isotropic on the equator and stretched along U towards the poles): they agree
/// where the sphere faces the eye, and apart from it the voxel rule misses the footprint's
/// stretch along the slope, up to `log2(1 / cos theta)` (theta between the normal and the
/// ray); where the map is anisotropic the two can differ the other way too (the voxel
/// rule takes the map's largest stretch over every tangent direction, the exact rule the
/// longer of the two pixel steps). Figures: docs/ARCHITECTURE.md 17.4.
#[test]
fn voxel_lod_against_the_exact_footprint() {
    let view = View::new(96, 96, 40.0);
    let (c, r) = ([0.0, 0.0, 5.0], 1.2);
    let s = ball(c, r);
    let tex = TextureObject {
        frame: Affine::IDENTITY,
        mapping: tex_mapping::reference::Mapping::Spherical,
        texels: [256.0, 128.0, 1.0],
    };
    let out = render(&view, std::slice::from_ref(&s)).unwrap();
    let (mut head_on, mut above, mut lo, mut hi, mut sum, mut n) =
        (0.0f64, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY, 0.0, 0);
    for j in 0..view.height {
        for i in 0..view.width {
            let Some(h) = out.hits[(j * view.width + i) as usize] else { continue };
            // Away from the poles (U's stretch is singular there) and the silhouette.
            let cos = -quadric::dot(h.normal, quadric::normalise(h.point));
            if h.model[2].abs() > 0.9 || cos < 0.2 {
                continue;
            }
            n += 1;
            let gap = tex.exact_lod(&h, s.transform(), &view, i, j) - tex.voxel_lod(&h, s.transform(), view.focal());
            if cos > 0.95 {
                head_on = head_on.max(gap.abs());
            }
            above = above.max(gap - (1.0 / cos).log2());
            lo = lo.min(gap);
            hi = hi.max(gap);
            sum += gap;
        }
    }
    let mean = sum / n as f64;
    eprintln!("lod: {n} pixels; exact - voxel in [{lo:.4}, {hi:.4}], mean {mean:.4}; head on (cos > 0.95) |exact - voxel| <= {head_on:.6}; exact - voxel - log2(1/cos) <= {above:.4}");
    assert!(n > 2000);
    // Measured: head on 0.000000 (the map is isotropic there); never more than the slope's
    // stretch (-0.1784 below it at most); the range [-0.2977, 2.1427], mean 0.3671.
    assert!(head_on <= 1e-6, "head on {head_on}");
    assert!(above <= -0.17, "exact - voxel exceeds log2(1/cos) by {above}");
    assert!(lo >= -0.30 && hi <= 2.15, "[{lo}, {hi}]");
}

fn finite_hit(h: &Hit) -> bool {
    [h.z, h.dz].iter().chain(h.point.iter()).chain(h.model.iter()).all(|x| x.is_finite())
        && (quadric::dot(h.normal, h.normal) - 1.0).abs() < 1e-9
}

/// Hard cases: huge and far objects, a perturbation that cancels the quadric down to one
/// point of zero gradient, an object inside another. No NaN, unit normals, nothing lost.
#[test]
fn hard_cases_stay_finite_and_bounded() {
    let view = View::new(48, 48, 60.0);
    // A sphere of radius 1e6 whose near side is a wall at depth 10.
    let huge = ball([0.0, 0.0, 1e6 + 10.0], 1e6);
    let out = render(&view, std::slice::from_ref(&huge)).unwrap();
    for (k, h) in out.hits.iter().enumerate() {
        let h = h.unwrap_or_else(|| panic!("pixel {k}: the wall is lost"));
        assert!(finite_hit(&h));
        let (_, far) = ray_sphere(view.ray(k as u32 % 48, k as u32 / 48), [0.0, 0.0, 1e6 + 10.0], 1e6).unwrap();
        assert!(far > h.z);
    }
    // The same far away: a sphere of radius 1 at depth 1e5 (a twentieth of a pixel) is found.
    let far = render(&view, &[ball([0.0, 0.0, 1e5], 1.0)]).unwrap();
    let n = far.hits.iter().flatten().inspect(|h| assert!(finite_hit(h))).count();
    assert!((1..=4).contains(&n), "{n} pixels");
    // F' = |x|^2 - 1 + (1 - |x|^2/4)^3 >= 0, zero only at the centre, where the gradient
    // vanishes: the solid shrinks to a point, drawn with a normal facing the eye. The
    // enclosures are conservative where terms cancel (F' ~ r^2/4 while each term's slope
    // is ~2r): measured 52 pixels (a disc of about 4 pixels' radius) with the mean value
    // form, 132 without it.
    let t = Affine::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [0.0, 0.0, 5.0]).unwrap();
    let cancel =
        FreeForm::new(&Quadric::ellipsoid([1.0; 3]).unwrap(), &[Bump::new([0.0; 3], [2.0; 3], 1.0).unwrap()], &t);
    assert!(cancel.eval([0.0, 0.0, 5.0]).abs() < 1e-15);
    let s = Solid::analytic(cancel, t, Aabb { lo: [-2.0; 3], hi: [2.0; 3] }).unwrap();
    let out = render(&view, &[s]).unwrap();
    let n = out.hits.iter().flatten().inspect(|h| assert!(finite_hit(h))).count();
    assert!(n <= 52, "a point object covers {n} pixels");
    // A small sphere inside a big one: only the outer is seen (both opaque).
    let out = render(&view, &[ball([0.0, 0.0, 6.0], 0.5), ball([0.0, 0.0, 6.0], 2.0)]).unwrap();
    assert!(out.hits.iter().flatten().all(|h| h.solid == 1));
    assert!(out.hits.iter().flatten().count() > 100);
}
