//! The renderer by recursive subdivision of object space (BRIEF.md, "Free forms and
//! volumes"): the view frustum is cut into cells, pixel rectangle by depth range, and a
//! cell is kept only while some solid's surface may pass through it; at the deepest level,
//! one pixel by one voxel of depth, the nearest kept cell of each pixel is its visible
//! voxel, and the scene is asked for that voxel's solid, point and normal.
//!
//! # Cells
//! Viewer coordinates as in `tex_scene` (eye at the origin looking along +z, y up; pixel
//! `(i, j)` has the centre ray `(i + cx, cy - j, f)`, `cx = 0.5 - width/2`,
//! `cy = height/2 - 0.5`, `f` the focal length in pixels). A cell is pixels
//! `[x0, x1) x [y0, y1)` and depths `[z0, z1]`, a frustum with eight corners. The linear
//! part of each enclosure is taken over those corners (exact on the cell), the rest over
//! the box of the corners, which holds the cell, so every test is sound.
//!
//! # The test (does a surface of solid `s` pass through the cell?)
//! A solid is a free form `F' <= 0` cut by a model-space clip box. With `B` the cell's world
//! box and `M` the model box of the cell's corners:
//! 1. `B` misses the clip box's world box, or `M` misses the clip box: no;
//! 2. `F'` over the cell is enclosed in `[lo, hi]` (`FreeForm::bound_hull`); `lo > 0`: no
//!    (outside);
//! 3. `hi >= 0`: maybe (the free form's surface may cross);
//! 4. `hi < 0` (inside the free form): maybe only if the clip box's boundary may cross
//!    (`M` not inside the clip box), a cap of the cut solid.
//!
//! # Descent
//! A cell whose depth range is more than twice its width (at its far depth) is halved in
//! depth, nearer half first; otherwise a cell of more than one pixel is quartered on the
//! screen; a one-pixel cell is halved in depth until its depth range is at most `voxel`
//! times the pixel's width at its far depth, a leaf. A pixel is resolved by its first leaf
//! (the nearest: every nearer cell was seen first and rejected), and cells whose pixels are
//! all resolved are skipped. Each cell carries the list of solids that passed its
//! parent's test, so a test costs only the solids that may be there.
//!
//! # The hit
//! The leaf's point is the pixel's centre ray at the leaf's middle depth; the depth error
//! is at most half a leaf plus what the enclosure's width lets through at leaf size
//! (measured in the tests). Among several solids in one leaf the nearest by the distance
//! estimate `max(F'/|grad F'|, d_clip)` wins, and that estimate also says whether the
//! normal is the free form's gradient or the clip face's.

use crate::interval::Aabb;
use crate::quadric::{dot, normalise, Affine};
use crate::terrain::{PlacedTerrain, Terrain};
use crate::{FreeForm, ObjectError};

/// An analytic object as the renderer sees it: its free form in world coordinates, the
/// transform (for the model-space point and the clip test) and the clip box in model space.
#[derive(Clone, Debug)]
pub struct Analytic {
    pub form: FreeForm,
    pub transform: Affine,
    pub clip: Aabb,
    clip_world: Aabb,
}

impl Analytic {
    /// The test of the module docs, for the cell with corners `v` and box `b`.
    fn may_cross(&self, v: &[[f64; 3]; 8], b: &Aabb) -> bool {
        if !b.overlaps(&self.clip_world) {
            return false;
        }
        let m = Aabb::of_points(&v.map(|c| self.transform.to_model(c)));
        if !m.overlaps(&self.clip) {
            return false;
        }
        let f = self.form.bound_hull(v, b);
        if f.lo > 0.0 {
            return false;
        }
        f.hi >= 0.0 || !self.clip.holds(&m)
    }

    /// `(max(F'/|grad F'|, d_clip), clip_wins)`, `d_clip` the signed distance to the clip
    /// box in model units times the transform's mean scale.
    fn estimate(&self, p: [f64; 3]) -> (f64, bool) {
        let g = self.form.gradient(p);
        let gn = dot(g, g).sqrt();
        let f = self.form.eval(p);
        let d_form = if gn > 0.0 { f / gn } else { f64::INFINITY * f.signum() };
        let m = self.transform.to_model(p);
        let d_clip = box_distance(&self.clip, m) * self.transform.mean_scale();
        if d_clip > d_form {
            (d_clip, true)
        } else {
            (d_form, false)
        }
    }

    fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        let (_, clip) = self.estimate(p);
        let n = if clip {
            let m = self.transform.to_model(p);
            self.transform.normal_to_world(box_face_normal(&self.clip, m))
        } else {
            normalise(self.form.gradient(p))
        };
        // Where the gradient vanishes (a perturbation cancelling the quadric's slope) the
        // surface has no normal: face the eye, so shading stays defined.
        if n == [0.0; 3] {
            normalise(p.map(|x| -x))
        } else {
            n
        }
    }
}

/// What the renderer can draw: an analytic object (quadric or free form, clipped) or an
/// array object (a height grid).
#[derive(Clone, Debug)]
pub enum Solid {
    Analytic(Analytic),
    Terrain(PlacedTerrain),
}

impl Solid {
    /// A free form (in world coordinates, placed by `transform`) cut by the model box `clip`.
    pub fn analytic(form: FreeForm, transform: Affine, clip: Aabb) -> Result<Solid, ObjectError> {
        if clip.lo.iter().chain(clip.hi.iter()).any(|x| !x.is_finite()) {
            return Err(ObjectError::NonFinite("clip box"));
        }
        if (0..3).any(|a| clip.lo[a] >= clip.hi[a]) {
            return Err(ObjectError::EmptyClip);
        }
        Ok(Solid::Analytic(Analytic { clip_world: transform.box_to_world(&clip), form, transform, clip }))
    }

    pub fn terrain(grid: Terrain, transform: Affine) -> Solid {
        let world = transform.box_to_world(&grid.model_box());
        Solid::Terrain(PlacedTerrain { grid, transform, world })
    }

    pub fn transform(&self) -> &Affine {
        match self {
            Solid::Analytic(a) => &a.transform,
            Solid::Terrain(t) => &t.transform,
        }
    }

    /// The world box that holds the solid.
    pub fn world_box(&self) -> Aabb {
        match self {
            Solid::Analytic(a) => a.clip_world,
            Solid::Terrain(t) => t.world,
        }
    }

    /// May the surface pass through the cell with corners `v` and box `b`? Never a false
    /// "no" (the descent would lose the surface); a false "yes" costs work and, at a
    /// leaf, depth error.
    pub fn may_cross(&self, v: &[[f64; 3]; 8], b: &Aabb) -> bool {
        match self {
            Solid::Analytic(a) => a.may_cross(v, b),
            Solid::Terrain(t) => b.overlaps(&self.world_box()) && t.may_cross(v),
        }
    }

    /// The distance estimate at world point `p` (which of several solids in one leaf is
    /// nearest).
    pub fn estimate(&self, p: [f64; 3]) -> f64 {
        match self {
            Solid::Analytic(a) => a.estimate(p).0,
            Solid::Terrain(t) => t.grid.estimate(t.transform.to_model(p)).0 * t.transform.mean_scale(),
        }
    }

    /// The outward unit normal at world point `p`: for an analytic solid the gradient of
    /// `F'`, or the nearest clip face's normal where the clip box is the nearer boundary;
    /// for a terrain the top's (bilinear) normal or a wall's.
    pub fn normal(&self, p: [f64; 3]) -> [f64; 3] {
        match self {
            Solid::Analytic(a) => a.normal(p),
            Solid::Terrain(t) => t.transform.normal_to_world(t.grid.estimate(t.transform.to_model(p)).1),
        }
    }
}

/// Signed Euclidean distance from `p` to the box (negative inside).
fn box_distance(b: &Aabb, p: [f64; 3]) -> f64 {
    let mut out = 0.0;
    let mut inside = f64::INFINITY;
    for a in 0..3 {
        let d = (b.lo[a] - p[a]).max(p[a] - b.hi[a]);
        if d > 0.0 {
            out += d * d;
        }
        inside = inside.min(-d);
    }
    if out > 0.0 {
        out.sqrt()
    } else {
        -inside
    }
}

/// The outward normal of the box face nearest `p`.
fn box_face_normal(b: &Aabb, p: [f64; 3]) -> [f64; 3] {
    let mut best = (f64::INFINITY, [0.0; 3]);
    for a in 0..3 {
        for (d, s) in [(p[a] - b.lo[a], -1.0), (b.hi[a] - p[a], 1.0)] {
            if d.abs() < best.0 {
                let mut n = [0.0; 3];
                n[a] = s;
                best = (d.abs(), n);
            }
        }
    }
    best.1
}

/// How far past its leaf a refined hit looks for the centre ray's crossing, in pixel widths
/// at the leaf's depth (stepped by the leaf's length, at most 1024 steps).
pub const REFINE_REACH: f64 = 16.0;

/// The camera: as `tex_scene`'s, plus the nearest depth rendered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub width: u32,
    pub height: u32,
    pub fov_y_deg: f64,
    /// Depths below this are not rendered (the camera inside an object sees it from here).
    pub near: f64,
    /// A leaf's depth range, in pixel widths at its depth (1: cubic voxels).
    pub voxel: f64,
    /// Steps of false position (Illinois) that refine a leaf's hit along the pixel's
    /// centre ray to the root of the solid's signed estimate, when the estimate changes
    /// sign across the leaf; 0: the leaf's middle depth (17.3).
    pub refine: u32,
}

impl View {
    pub fn new(width: u32, height: u32, fov_y_deg: f64) -> View {
        View { width, height, fov_y_deg, near: 1e-3, voxel: 1.0, refine: 0 }
    }

    pub fn focal(&self) -> f64 {
        (self.height as f64 / 2.0) / (self.fov_y_deg.to_radians() / 2.0).tan()
    }

    pub fn validate(&self) -> Result<(), ObjectError> {
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(ObjectError::ViewSize(self.width, self.height));
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 180.0) {
            return Err(ObjectError::View("fov_y_deg must be in (0, 180)"));
        }
        if !(self.near > 0.0 && self.near.is_finite()) {
            return Err(ObjectError::View("near must be positive and finite"));
        }
        if !(self.voxel > 0.0 && self.voxel <= 64.0) {
            return Err(ObjectError::View("voxel must be in (0, 64]"));
        }
        if self.refine > 64 {
            return Err(ObjectError::View("refine must be at most 64 steps"));
        }
        Ok(())
    }

    /// The centre ray of pixel `(i, j)`, its z component 1.
    pub fn ray(&self, i: u32, j: u32) -> [f64; 3] {
        let f = self.focal();
        let cx = 0.5 - self.width as f64 / 2.0;
        let cy = self.height as f64 / 2.0 - 0.5;
        [(i as f64 + cx) / f, (cy - j as f64) / f, 1.0]
    }
}

/// A pixel's visible voxel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the solid.
    pub solid: usize,
    /// Depth (view z) of the leaf's middle.
    pub z: f64,
    /// The leaf's depth range (its voxel size along z).
    pub dz: f64,
    /// World and model-space points on the pixel's centre ray at `z`.
    pub point: [f64; 3],
    pub model: [f64; 3],
    /// Outward unit normal (world).
    pub normal: [f64; 3],
}

/// The work the descent did: the speed side of "subdivision depth against error".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Cells visited.
    pub cells: u64,
    /// Solid tests ([`Solid::may_cross`]) made.
    pub tests: u64,
    /// Leaves reached (pixels resolved).
    pub leaves: u64,
}

/// The visible voxel of every pixel, row-major, and the work it took.
#[derive(Clone, Debug)]
pub struct Render {
    pub view: View,
    pub hits: Vec<Option<Hit>>,
    pub stats: Stats,
}

struct Ctx<'a> {
    view: View,
    solids: &'a [Solid],
    f: f64,
    cx: f64,
    cy: f64,
    hits: Vec<Option<Hit>>,
    stats: Stats,
    /// The refinement's buffer ([`Ctx::refine`]).
    scratch: Vec<(usize, f64, bool, f64)>,
}

/// Renders `solids` as seen by `view`.
pub fn render(view: &View, solids: &[Solid]) -> Result<Render, ObjectError> {
    view.validate()?;
    let mut ctx = Ctx {
        view: *view,
        solids,
        f: view.focal(),
        cx: 0.5 - view.width as f64 / 2.0,
        cy: view.height as f64 / 2.0 - 0.5,
        hits: vec![None; view.width as usize * view.height as usize],
        stats: Stats::default(),
        scratch: Vec::with_capacity(solids.len()),
    };
    // The depth range: from the near plane to the farthest clip box.
    let far = solids.iter().map(|s| s.world_box().hi[2]).fold(f64::NEG_INFINITY, f64::max);
    let near = solids.iter().map(|s| s.world_box().lo[2]).fold(f64::INFINITY, f64::min).max(view.near);
    if far > near {
        let all: Vec<usize> = (0..solids.len()).collect();
        ctx.descend(0, 0, view.width, view.height, near, far, &all);
    }
    Ok(Render { view: *view, hits: ctx.hits, stats: ctx.stats })
}

impl Ctx<'_> {
    /// The cell's eight corners and their box.
    fn cell(&self, x0: u32, y0: u32, x1: u32, y1: u32, z0: f64, z1: f64) -> ([[f64; 3]; 8], Aabb) {
        let sx = [(x0 as f64 + self.cx - 0.5) / self.f, (x1 as f64 + self.cx - 0.5) / self.f];
        let sy = [(self.cy - y1 as f64 + 0.5) / self.f, (self.cy - y0 as f64 + 0.5) / self.f];
        let mut v = [[0.0; 3]; 8];
        for (k, c) in v.iter_mut().enumerate() {
            let z = [z0, z1][k >> 2];
            *c = [sx[k & 1] * z, sy[(k >> 1) & 1] * z, z];
        }
        (v, Aabb::of_points(&v))
    }

    fn all_resolved(&self, x0: u32, y0: u32, x1: u32, y1: u32) -> bool {
        let w = self.view.width as usize;
        (y0..y1).all(|y| (x0..x1).all(|x| self.hits[y as usize * w + x as usize].is_some()))
    }

    #[allow(clippy::too_many_arguments)]
    fn descend(&mut self, x0: u32, y0: u32, x1: u32, y1: u32, z0: f64, z1: f64, cand: &[usize]) {
        if self.all_resolved(x0, y0, x1, y1) {
            return;
        }
        self.stats.cells += 1;
        let (v, b) = self.cell(x0, y0, x1, y1, z0, z1);
        let mut keep = Vec::with_capacity(cand.len());
        for &s in cand {
            self.stats.tests += 1;
            if self.solids[s].may_cross(&v, &b) {
                keep.push(s);
            }
        }
        if keep.is_empty() {
            return;
        }
        let (w, h) = (x1 - x0, y1 - y0);
        let width_far = w.max(h) as f64 * z1 / self.f;
        let zm = 0.5 * (z0 + z1);
        // Depth no longer splits (a range too thin for f64): resolve here.
        let thin = !(zm > z0 && zm < z1);
        if (z1 - z0) > 2.0 * width_far && !thin {
            self.descend(x0, y0, x1, y1, z0, zm, &keep);
            self.descend(x0, y0, x1, y1, zm, z1, &keep);
        } else if w > 1 || h > 1 {
            let (xm, ym) = (x0 + w.div_ceil(2), y0 + h.div_ceil(2));
            for (a0, a1) in [(y0, ym), (ym, y1)] {
                for (b0, b1) in [(x0, xm), (xm, x1)] {
                    if a1 > a0 && b1 > b0 {
                        self.descend(b0, a0, b1, a1, z0, z1, &keep);
                    }
                }
            }
        } else if (z1 - z0) > self.view.voxel * width_far && !thin {
            self.descend(x0, y0, x1, y1, z0, zm, &keep);
            self.descend(x0, y0, x1, y1, zm, z1, &keep);
        } else {
            self.leaf(x0, y0, z0, z1, &keep);
        }
    }

    /// The first crossing of pixel `(i, j)`'s centre ray with any solid's surface, from
    /// the leaf's near depth `z0` over [`REFINE_REACH`] pixel widths: the ray
    /// is stepped by `dz` until some solid's signed estimate changes sign from its sign at
    /// `z0` (the leaf holds the pixel's footprint's first contact, which at a slant lies in
    /// front of the centre ray's crossing), then `view.refine` steps of the Illinois
    /// variant of false position on that solid's estimate. `None` (keep the leaf's middle)
    /// when no sign changes within the reach (a silhouette pixel whose centre ray misses)
    /// or an estimate is not finite. An object thinner than `dz` along the ray between two
    /// steps is stepped over, as the descent's own voxels would.
    fn refine(&mut self, i: u32, j: u32, z0: f64, dz: f64) -> Option<(usize, f64, [f64; 3])> {
        // One buffer for every leaf: this runs once a pixel, in the renderer's hot loop.
        let mut near = std::mem::take(&mut self.scratch);
        let r = self.refine_in(&mut near, i, j, z0, dz);
        self.scratch = near;
        r
    }

    /// [`Self::refine`] with `near` as the buffer of the candidate solids: `(solid, its
    /// estimate at the step's start, its sign at z0 (true: outside), at the step's end)`.
    fn refine_in(
        &self,
        near: &mut Vec<(usize, f64, bool, f64)>,
        i: u32,
        j: u32,
        z0: f64,
        dz: f64,
    ) -> Option<(usize, f64, [f64; 3])> {
        let at = |z: f64| [(i as f64 + self.cx) / self.f * z, (self.cy - j as f64) / self.f * z, z];
        let est = |s: usize, z: f64| self.solids[s].estimate(at(z));
        let steps = ((REFINE_REACH * z0 / self.f) / dz).ceil().clamp(1.0, 1024.0) as u32;
        // Only the solids whose world box meets the reach's segment of the ray.
        let seg = Aabb::of_points(&[at(z0), at(z0 + steps as f64 * dz)]);
        near.clear();
        for s in (0..self.solids.len()).filter(|&s| self.solids[s].world_box().overlaps(&seg)) {
            let f = est(s, z0);
            if !f.is_finite() {
                return None;
            }
            near.push((s, f, f > 0.0, 0.0));
        }
        let mut a = z0;
        let mut found = None;
        for k in 1..=steps {
            let b = z0 + k as f64 * dz;
            // Of the solids whose sign changes in [a, b], the one crossing first (by the
            // secant's estimate of where).
            let mut best: Option<(f64, usize)> = None;
            for (n, c) in near.iter_mut().enumerate() {
                c.3 = est(c.0, b);
                if !c.3.is_finite() {
                    return None;
                }
                if (c.3 > 0.0) != c.2 {
                    let x = (a * c.3 - b * c.1) / (c.3 - c.1);
                    if best.map_or(true, |y| x < y.0) {
                        best = Some((x, n));
                    }
                }
            }
            if let Some((_, n)) = best {
                let c = near[n];
                found = Some((c.0, a, b, c.1, c.3));
                break;
            }
            for c in near.iter_mut() {
                c.1 = c.3;
            }
            a = b;
        }
        let (s, mut a, mut b, mut fa, mut fb) = found?;
        let mut side = 0i8;
        for _ in 0..self.view.refine {
            let c = (a * fb - b * fa) / (fb - fa);
            let c = if c > a && c < b { c } else { 0.5 * (a + b) };
            let fc = est(s, c);
            if !fc.is_finite() {
                return None;
            }
            if (fc > 0.0) == (fa > 0.0) {
                (a, fa) = (c, fc);
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                (b, fb) = (c, fc);
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        let z = (a * fb - b * fa) / (fb - fa);
        let z = if z >= a && z <= b { z } else { 0.5 * (a + b) };
        Some((s, z, at(z)))
    }

    fn leaf(&mut self, i: u32, j: u32, z0: f64, z1: f64, keep: &[usize]) {
        self.stats.leaves += 1;
        let z = 0.5 * (z0 + z1);
        let p = [(i as f64 + self.cx) / self.f * z, (self.cy - j as f64) / self.f * z, z];
        let mut best = (f64::INFINITY, keep[0]);
        for &s in keep {
            let d = self.solids[s].estimate(p).abs();
            if d < best.0 {
                best = (d, s);
            }
        }
        let (solid, z, p) = if self.view.refine > 0 {
            self.refine(i, j, z0, z1 - z0).unwrap_or((best.1, z, p))
        } else {
            (best.1, z, p)
        };
        let s = &self.solids[solid];
        let hit = Hit { solid, z, dz: z1 - z0, point: p, model: s.transform().to_model(p), normal: s.normal(p) };
        self.hits[j as usize * self.view.width as usize + i as usize] = Some(hit);
    }
}
