//! Objects through the texture unit (docs/ARCHITECTURE.md 17.6): the subdivision
//! renderer's visible voxels, each textured one mapped by its texture object through the
//! mapping unit's bit-exact arithmetic into a coordinate fragment (15.10), filtered by the
//! bit-exact pipeline, then the texture's properties and Phong shading; beside it the f64
//! reference of the same hits (f64 mapping, f64 sampler).
//!
//! Both images share the geometry (the hits are the f64 renderer's): their difference is
//! the texture path's alone, which is what the error report measures.

use crate::pipeline::{shade, PipeConfig};
use tex_addr_gen::driver::{program_scene, ProgrammedScene};
use tex_addr_gen::{Coords, WrapMode};
use tex_mapping::{map_fixed_with, reference, to_texels, MapConfig, MapConsts, MapIn};
use tex_objects::{phong, Hit, Properties, Stats, View};
use tex_ref::{RefImage, RefSample};
use tex_scene::objects::{LodRule, Modifies, ObjectScene};
use tex_scene::{Fragment, LoadedScene};

/// What a run may change from the scene's own choices (`tmu tradeoffs` sweeps these).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectOptions {
    pub map: MapConfig,
    /// Overrides the scene's `render.lod_rule`.
    pub lod_rule: Option<LodRule>,
    /// Overrides the scene's `render.voxel`.
    pub voxel: Option<f64>,
    /// Overrides the scene's `render.refine`.
    pub refine: Option<u32>,
}

/// One textured visible point: its fragment through the pipeline and the reference's.
#[derive(Clone, Copy, Debug)]
pub struct TexSample {
    pub x: u32,
    pub y: u32,
    /// 0: the pixel's front surface; 1: the surface a translucent front shows.
    pub layer: u8,
    pub object: usize,
    pub texture: usize,
    /// f64 texel coordinates (level 0; voxels of a 3-D array) and the LOD the rule gives
    /// (bias included).
    pub uvr: [f64; 3],
    pub lod: f64,
    /// The other rule's LOD, for the report (exact when the rule is voxel and back).
    pub lod_other: f64,
    /// The mapping unit's input and the coordinate fragment it led to.
    pub map_in: MapIn,
    pub map_out: [i64; 3],
    pub frag: tex_addr_gen::unit::Fragment,
    /// Largest of |u|, |v| (and |r|) error of the fragment's coordinates, level-0 texels
    /// (modulo whole wrap periods on a repeat or mirror axis).
    pub coord_err: f64,
    pub reference: [f64; 4],
    pub contour_active: bool,
    pub fixed: [u32; 4],
}

/// The objects of a scene rendered both ways.
pub struct ObjectRender {
    pub width: u32,
    pub height: u32,
    /// In raster order, layer 0 before layer 1 of a pixel.
    pub samples: Vec<TexSample>,
    /// Hits drawn (both layers), textured or not.
    pub hits: usize,
    /// Pixels whose front surface is translucent (they show a second layer).
    pub translucent_pixels: usize,
    /// Per object, the pixels whose front surface it is.
    pub front_pixels: Vec<usize>,
    /// The composed images, RGBA codes (f64), row-major.
    pub reference_pixels: Vec<[f64; 4]>,
    pub fixed_pixels: Vec<[f64; 4]>,
    pub programmed: ProgrammedScene,
    /// The descent's work, both passes.
    pub stats: Stats,
    /// LODs the rule could not form (a zero stretch: `log2(0)`), clamped to the port.
    pub lod_clamped: usize,
    pub view: View,
}

impl ObjectRender {
    /// The samples as a [`RefImage`] of their reference colours (fragment `plane` = the
    /// texture object's plane entry), for `crate::error_report_of`.
    pub fn reference_image(&self, os: &ObjectScene) -> RefImage {
        let fragments = self
            .samples
            .iter()
            .map(|s| Fragment {
                x: s.x,
                y: s.y,
                plane: os.textures[s.texture].plane as u16,
                layer: s.layer,
                depth: 0.0,
            })
            .collect();
        let samples = self.samples.iter().map(ref_sample).collect();
        RefImage { width: self.width, height: self.height, pixels: self.reference_pixels.clone(), fragments, samples }
    }

    pub fn fixed_rgbt(&self) -> Vec<[u32; 4]> {
        self.samples.iter().map(|s| s.fixed).collect()
    }
}

fn ref_sample(s: &TexSample) -> RefSample {
    RefSample {
        u: s.uvr[0],
        v: s.uvr[1],
        r: s.uvr[2],
        lod: s.lod,
        contour_active: s.contour_active,
        ..RefSample::of_colour(s.reference)
    }
}

/// `x` (CF fraction bits) reduced by whole wrap periods of an axis of `2^log2` texels to
/// the period that holds it (repeat: `[0, 2^log2)`, mirror: `[0, 2^(log2+1))`); a clamp
/// axis unchanged. Every level's wrap ignores whole periods, so this changes no texel.
fn reduce(x: i64, log2: u32, cf: u32, mode: WrapMode) -> i64 {
    let p = match mode {
        WrapMode::Repeat => 1i64 << (log2 + cf),
        WrapMode::Mirror => 1i64 << (log2 + 1 + cf),
        WrapMode::Clamp => return x,
    };
    x.rem_euclid(p)
}

/// The real `x` minus whole periods, nearest zero (for the coordinate error).
fn period_diff(d: f64, log2: u32, mode: WrapMode) -> f64 {
    let p = match mode {
        WrapMode::Repeat => (1u64 << log2) as f64,
        WrapMode::Mirror => (1u64 << (log2 + 1)) as f64,
        WrapMode::Clamp => return d,
    };
    d - p * (d / p).round()
}

/// Saturates to a `bits`-bit two's complement port.
fn port(x: i64, bits: u32) -> i64 {
    let hi = (1i64 << (bits - 1)) - 1;
    x.clamp(-hi - 1, hi)
}

/// The mapping unit's outputs to the coordinate fragment's ports (17.6): each axis
/// scaled to its texels (`tex_mapping::to_texels`), reduced by whole wrap periods, then
/// saturated; the LOD rounded to L fraction bits and saturated.
pub fn coords_of(
    cfg: &tex_addr_gen::AddrConfig,
    map: &MapConfig,
    p: &tex_addr_gen::PlaneState,
    uvw: [i64; 3],
    lod: f64,
) -> Coords {
    let cf = cfg.coord_frac_bits;
    let axis =
        |r: i64, log2: u32, mode: WrapMode| port(reduce(to_texels(map, r, log2, cf), log2, cf, mode), cfg.coord_bits);
    let l = cfg.lod_frac_bits;
    let lod_q = port((lod * (1u64 << l) as f64).round() as i64, cfg.lod_bits());
    Coords {
        u: axis(uvw[0], p.log2_w, p.wrap_u),
        v: axis(uvw[1], p.log2_h, p.wrap_v),
        r: if p.volume { axis(uvw[2], p.log2_d, p.wrap_r) } else { 0 },
        lod: lod_q,
    }
}

/// Renders the scene's objects: visible voxels, textures both ways, shading, composition.
pub fn render_objects(scene: &LoadedScene, cfg: &PipeConfig, opt: &ObjectOptions) -> Result<ObjectRender, String> {
    let os = scene.objects.as_ref().ok_or_else(|| "the scene has no objects (scene format v1)".to_string())?;
    opt.map.validate().map_err(|e| format!("mapping unit: {e}"))?;
    let mut view = os.view;
    if let Some(v) = opt.voxel {
        view.voxel = v;
    }
    if let Some(r) = opt.refine {
        view.refine = r;
    }
    let rule = opt.lod_rule.unwrap_or(os.lod_rule);
    // Every textured point must reach the mapping unit inside its input range: the
    // object's model box, in the texture object's frame, must lie within +-2^(IN-FRAC-1).
    let limit = 2f64.powi((opt.map.in_bits - opt.map.in_frac - 1) as i32);
    for (k, solid) in os.solids.iter().enumerate() {
        let Some(ti) = os.texture_of[k] else { continue };
        let b = match solid {
            tex_objects::Solid::Analytic(a) => a.clip,
            tex_objects::Solid::Terrain(t) => t.grid.model_box(),
        };
        let t = &os.textures[ti];
        let reach = b.corners().iter().flat_map(|&c| t.object.frame.to_model(c)).map(f64::abs).fold(0.0, f64::max);
        if reach >= limit {
            return Err(format!(
                "objects[{k}] ({}): its box reaches {reach:.4e} in texture object {:?}'s frame; the mapping unit takes |X|, |Y|, |Z| < {limit} (scale the frame up)",
                os.names[k], t.name
            ));
        }
    }
    let programmed = program_scene(&cfg.addr, scene, cfg.layout).map_err(|e| e.to_string())?;
    let consts = MapConsts::new(&opt.map);
    let front = tex_objects::render(&view, &os.solids).map_err(|e| e.to_string())?;
    let mut stats = front.stats;
    // A translucent object shows what lies behind it: the opaque objects rendered once
    // more without the translucent ones (17.6: one layer behind, no translucent object
    // seen through another, no back wall of the translucent one itself).
    let translucent: Vec<bool> = (0..os.solids.len())
        .map(|k| {
            os.properties[k].translucency > 0.0
                || os.texture_of[k].is_some_and(|t| os.textures[t].modifies.contains(&Modifies::Opacity))
        })
        .collect();
    let behind = if translucent.iter().any(|&t| t) {
        let keep: Vec<usize> = (0..os.solids.len()).filter(|&k| !translucent[k]).collect();
        let solids: Vec<_> = keep.iter().map(|&k| os.solids[k].clone()).collect();
        let r = tex_objects::render(&view, &solids).map_err(|e| e.to_string())?;
        stats.cells += r.stats.cells;
        stats.tests += r.stats.tests;
        stats.leaves += r.stats.leaves;
        Some(r.hits.into_iter().map(|h| h.map(|h| Hit { solid: keep[h.solid], ..h })).collect::<Vec<_>>())
    } else {
        None
    };
    let (w, h) = (view.width, view.height);
    let bg = scene.scene.background.map(f64::from);
    let mut samples = Vec::new();
    let mut front_pixels = vec![0; os.solids.len()];
    let (mut hits, mut translucent_pixels, mut lod_clamped) = (0, 0, 0);
    let mut reference_pixels = Vec::with_capacity((w * h) as usize);
    let mut fixed_pixels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let k = (y * w + x) as usize;
            let Some(f) = front.hits[k] else {
                reference_pixels.push(bg);
                fixed_pixels.push(bg);
                continue;
            };
            front_pixels[f.solid] += 1;
            // The front surface and, through a translucent one, the surface behind it.
            let mut layers = [Some((0u8, f)), None];
            if translucent[f.solid] {
                translucent_pixels += 1;
                layers[1] = behind.as_ref().and_then(|b| b[k]).map(|b| (1, b));
            }
            // Each layer shaded both ways: [reference, fixed] RGB in [0, 1] and translucency.
            let mut shaded = [[([0.0; 3], 0.0); 2]; 2];
            let mut drawn = 0;
            for (layer, hit) in layers.into_iter().flatten() {
                hits += 1;
                let props = os.properties[hit.solid];
                let Some(ti) = os.texture_of[hit.solid] else {
                    let c = phong(&props, &os.light, hit.point, hit.normal);
                    shaded[drawn] = [(c, props.translucency), (c, props.translucency)];
                    drawn += 1;
                    continue;
                };
                let s = sample(
                    scene,
                    os,
                    &programmed,
                    cfg,
                    opt,
                    &view,
                    rule,
                    x,
                    y,
                    layer,
                    &hit,
                    ti,
                    &consts,
                    &mut lod_clamped,
                )?;
                let t = &os.textures[ti];
                let two = [s.reference, s.fixed.map(f64::from)].map(|texel| {
                    let p = modify(props, &t.modifies, texel);
                    (phong(&p, &os.light, hit.point, hit.normal), p.translucency)
                });
                shaded[drawn] = two;
                drawn += 1;
                samples.push(s);
            }
            let behind_colour = |route: usize| {
                if drawn > 1 {
                    shaded[1][route].0
                } else {
                    [bg[0] / 255.0, bg[1] / 255.0, bg[2] / 255.0]
                }
            };
            for (route, out) in [&mut reference_pixels, &mut fixed_pixels].into_iter().enumerate() {
                let (c, t) = shaded[0][route];
                let t = if translucent[f.solid] { t } else { 0.0 };
                let b = behind_colour(route);
                let mut px = [255.0; 4];
                for a in 0..3 {
                    px[a] = (255.0 * ((1.0 - t) * c[a] + t * b[a])).clamp(0.0, 255.0);
                }
                out.push(px);
            }
        }
    }
    Ok(ObjectRender {
        width: w,
        height: h,
        samples,
        hits,
        translucent_pixels,
        front_pixels,
        reference_pixels,
        fixed_pixels,
        programmed,
        stats,
        lod_clamped,
        view,
    })
}

/// A texel's effect on the properties (`Modifies`), texel in codes.
pub fn modify(mut p: Properties, what: &[Modifies], texel: [f64; 4]) -> Properties {
    for m in what {
        match m {
            Modifies::Color => p.color = [texel[0] / 255.0, texel[1] / 255.0, texel[2] / 255.0],
            Modifies::Opacity => p.translucency = 1.0 - texel[3] / 255.0,
            Modifies::Specular => p.specular *= texel[3] / 255.0,
        }
    }
    p
}

#[allow(clippy::too_many_arguments)]
fn sample(
    scene: &LoadedScene,
    os: &ObjectScene,
    programmed: &ProgrammedScene,
    cfg: &PipeConfig,
    opt: &ObjectOptions,
    view: &View,
    rule: LodRule,
    x: u32,
    y: u32,
    layer: u8,
    hit: &Hit,
    ti: usize,
    consts: &MapConsts,
    lod_clamped: &mut usize,
) -> Result<TexSample, String> {
    let t = &os.textures[ti];
    let solid = &os.solids[hit.solid];
    let q = t.object.frame.to_model(hit.model);
    let m = t.object.mapping;
    let [cu, cv, cw] = reference::map(m, q);
    let uvr = [cu * t.object.texels[0], cv * t.object.texels[1], cw * t.object.texels[2]];
    let exact = t.object.exact_lod(hit, solid.transform(), view, x, y);
    let voxel = t.object.voxel_lod(hit, solid.transform(), view.focal());
    let (raw, other) = match rule {
        LodRule::Exact => (exact, voxel),
        LodRule::Voxel => (voxel, exact),
    };
    let mut lod = raw + t.lod_bias;
    if !lod.is_finite() {
        // log2 of a zero stretch (a constant map along the surface) is -inf: the finest
        // level; +inf the coarsest; NaN (no tangent plane) the finest.
        *lod_clamped += 1;
        lod = if lod == f64::INFINITY { 32.0 } else { -32.0 };
    }
    let lod = lod.clamp(-32.0, 32.0);
    // The reference: the f64 sampler of the array at the f64 coordinates.
    let (reference, contour_active) = match t.volume {
        Some(vi) => {
            let s = tex_volume::reference::sample(&scene.volumes[vi], uvr, t.wraps)
                .map_err(|e| format!("pixel ({x}, {y}): {e}"))?;
            (s.rgbt, false)
        }
        None => {
            let pyr = &scene.pyramids[t.texture];
            let mut rgbt = tex_ref::sample_pyramid(pyr, uvr[0], uvr[1], lod, [t.wraps[0], t.wraps[1]]);
            let active = t.contour && lod < 0.0;
            if active {
                rgbt[3] = tex_ref::contour_eq5(rgbt[3], lod);
            }
            (rgbt, active)
        }
    };
    // The hardware: the mapping unit, the coordinate fragment, the pipeline.
    let map_in = MapIn::quantise(&opt.map, m, q).ok_or_else(|| format!("pixel ({x}, {y}): non-finite model point"))?;
    let map_out = map_fixed_with(&opt.map, consts, &map_in);
    let state = &programmed.planes[t.plane].state;
    let c = coords_of(&cfg.addr, &opt.map, state, map_out, lod);
    let frag = tex_addr_gen::unit::Fragment { x, y, ..tex_addr_gen::unit::Fragment::at(t.plane as u32, c) };
    let a = tex_addr_gen::addr_gen_in(&cfg.addr, state, x, y, Some(&c));
    let fixed = shade(cfg, &programmed.memory, &programmed.class_table, &a);
    let scale = 2f64.powi(cfg.addr.coord_frac_bits as i32);
    let mut coord_err = period_diff(c.u as f64 / scale - uvr[0], state.log2_w, state.wrap_u)
        .abs()
        .max(period_diff(c.v as f64 / scale - uvr[1], state.log2_h, state.wrap_v).abs());
    if state.volume {
        coord_err = coord_err.max(period_diff(c.r as f64 / scale - uvr[2], state.log2_d, state.wrap_r).abs());
    }
    Ok(TexSample {
        x,
        y,
        layer,
        object: hit.solid,
        texture: ti,
        uvr,
        lod,
        lod_other: other + t.lod_bias,
        map_in,
        map_out,
        frag,
        coord_err,
        reference,
        contour_active,
        fixed,
    })
}

/// The mapping unit's cycle model on `inputs` (one a clock, the consumer always ready):
/// its outputs in order and the cycles it took, for checking against [`tex_mapping::map_fixed`].
pub fn run_mapping_unit(cfg: &MapConfig, inputs: &[MapIn]) -> Result<(Vec<[i64; 3]>, u64), String> {
    use tex_mapping::unit::{MappingIn, MappingUnit};
    use tex_sim::Unit;
    let mut u = MappingUnit::new(*cfg)?;
    u.reset();
    let mut out = Vec::with_capacity(inputs.len());
    let (mut next, mut cycles) = (0usize, 0u64);
    let limit = inputs.len() as u64 + 4 * cfg.stages() as u64 + 16;
    while out.len() < inputs.len() {
        if cycles > limit {
            return Err(format!("mapping unit: {} of {} results after {cycles} cycles", out.len(), inputs.len()));
        }
        let i = MappingIn {
            in_valid: next < inputs.len(),
            inp: inputs.get(next).copied().unwrap_or_default(),
            tag: next as u32,
            out_ready: true,
        };
        let o = u.eval(&i);
        if o.out_valid {
            out.push(o.uvw);
        }
        if o.in_ready && i.in_valid {
            next += 1;
        }
        u.tick(&i);
        cycles += 1;
    }
    Ok((out, cycles))
}
