//! The registry of units that can be simulated, co-simulated and turned into vectors:
//! one place that maps a unit's short name (`vectors/<name>/`) to its model, stimulus,
//! RTL files and Verilog parameters.

use tex_sim::{Bits, PortDef, Stimulus, Unit};

/// One cycle of a unit: packed inputs, outputs, and (on request) the registers during it.
#[derive(Clone, Debug)]
pub struct CycleRecord {
    pub inputs: Vec<Bits>,
    pub outputs: Vec<Bits>,
    pub registers: Vec<(String, Bits)>,
    /// With registers requested: outputs and registers just after the rising edge (the
    /// cycle's inputs still applied), for traces that show registers changing at the edge.
    pub after_edge: Option<(Vec<Bits>, Vec<Bits>)>,
    /// Defined output bits, per output port (1 = compare); `None`: all of them
    /// ([`tex_sim::Unit::output_care`]).
    pub care: Option<Vec<Bits>>,
}

/// A unit model bundled with its stimulus, seen through packed ports only.
pub trait DynUnit {
    fn name(&self) -> &'static str;
    fn module(&self) -> &'static str;
    fn port_defs(&self) -> Vec<PortDef>;
    fn register_defs(&self) -> Vec<(String, u32)>;
    /// Module parameters in the RTL's names, from the config.
    fn rtl_params(&self) -> Vec<(String, u64)>;
    /// RTL source files, relative to the repository root.
    fn rtl_files(&self) -> Vec<&'static str>;
    /// The files to build, absolute: [`DynUnit::rtl_files`] under `root`, except a ROM
    /// that this config generates differently from the committed one (the address
    /// generator's tables at other mantissa, table or LOD-fraction widths), which is
    /// written to a content-addressed file under the system temp directory. So the RTL is
    /// built at any valid config, not only at the one the committed ROMs were made for.
    fn rtl_paths(&self, root: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
        Ok(self.rtl_files().iter().map(|f| root.join(f)).collect())
    }
    fn config_json(&self) -> serde_json::Value;
    fn seed(&self) -> u64;
    fn reset(&mut self);
    /// Drives one cycle from the unit's own stimulus and clocks the model.
    fn step(&mut self, with_registers: bool) -> CycleRecord;
}

pub struct Session<U: Unit, S: Stimulus<U>> {
    name: &'static str,
    unit: U,
    stim: S,
    seed: u64,
    params: Vec<(String, u64)>,
    files: Vec<&'static str>,
    /// Generated sources for this config: (the committed file they replace, its text).
    generated: Vec<(&'static str, String)>,
    config: serde_json::Value,
}

impl<U: Unit, S: Stimulus<U>> DynUnit for Session<U, S> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn module(&self) -> &'static str {
        self.unit.module_name()
    }
    fn port_defs(&self) -> Vec<PortDef> {
        self.unit.port_defs()
    }
    fn register_defs(&self) -> Vec<(String, u32)> {
        self.unit.registers().into_iter().map(|(n, b)| (n, b.width())).collect()
    }
    fn rtl_params(&self) -> Vec<(String, u64)> {
        self.params.clone()
    }
    fn rtl_files(&self) -> Vec<&'static str> {
        self.files.clone()
    }
    fn rtl_paths(&self, root: &std::path::Path) -> std::io::Result<Vec<std::path::PathBuf>> {
        self.files
            .iter()
            .map(|f| {
                let committed = root.join(f);
                let Some((_, text)) = self.generated.iter().find(|(g, _)| g == f) else {
                    return Ok(committed);
                };
                if std::fs::read_to_string(&committed).ok().as_deref() == Some(text.as_str()) {
                    return Ok(committed);
                }
                // FNV-1a of the text names the directory: the same ROM, the same path.
                let h =
                    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
                let dir = std::env::temp_dir().join(format!("tmu-rtl-{h:016x}"));
                let name = committed.file_name().expect("a file name");
                let path = dir.join(name);
                if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
                    std::fs::create_dir_all(&dir)?;
                    // Written aside and renamed: two builders never see half a file.
                    let tmp = dir.join(format!(".{}-{}", std::process::id(), name.to_string_lossy()));
                    std::fs::write(&tmp, text)?;
                    std::fs::rename(&tmp, &path)?;
                }
                Ok(path)
            })
            .collect()
    }
    fn config_json(&self) -> serde_json::Value {
        self.config.clone()
    }
    fn seed(&self) -> u64 {
        self.seed
    }
    fn reset(&mut self) {
        self.unit.reset();
    }
    fn step(&mut self, with_registers: bool) -> CycleRecord {
        let i = self.stim.next();
        let o = self.unit.eval(&i);
        self.stim.observe(&o);
        let registers = if with_registers { self.unit.registers() } else { Vec::new() };
        let mut rec = CycleRecord {
            inputs: self.unit.input_ports(&i),
            outputs: self.unit.output_ports(&o),
            registers,
            after_edge: None,
            care: self.unit.output_care(&o),
        };
        self.unit.tick(&i);
        if with_registers {
            let o2 = self.unit.eval(&i);
            let regs2 = self.unit.registers().into_iter().map(|(_, b)| b).collect();
            rec.after_edge = Some((self.unit.output_ports(&o2), regs2));
        }
        rec
    }
}

/// Short names of every unit, in pipeline order.
pub const UNITS: &[&str] = &["mapping", "addr_gen", "cache", "fetch", "trilinear", "contour", "classify", "pipe"];

#[derive(Debug, thiserror::Error)]
pub enum UnitError {
    #[error("unknown unit '{0}' (known: {known})", known = UNITS.join(", "))]
    Unknown(String),
    #[error("bad config for unit '{unit}': {msg}")]
    Config { unit: String, msg: String },
}

/// The unit's config from JSON, or its default.
fn parse_config<T: serde::de::DeserializeOwned + Default>(config: Option<&serde_json::Value>) -> Result<T, String> {
    match config {
        Some(v) => serde_json::from_value(v.clone()).map_err(|e| e.to_string()),
        None => Ok(T::default()),
    }
}

/// Config of the `pipe` unit's session: the pipeline's config and where its traffic
/// comes from. Without a scene: random planes, fragments, backpressure and (with
/// `pipe.mem.jitter`) memory latency. With a scene (a path relative to the repository
/// root): the scene's fragments inside `window` (`[x0, y0, width, height]`, all of them
/// without one), in raster order or with `tile > 1` in `tile x tile` screen tiles
/// (`tex_func::pipeline::tile_order`), the output ready `ready_percent` of the cycles;
/// the scene's textures are stored in `layout` ("tiled" or "morton").
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipeSession {
    pub pipe: tex_pipe::PipeConfig,
    pub scene: Option<String>,
    pub window: Option<[u32; 4]>,
    pub tile: u32,
    pub ready_percent: u32,
    pub layout: tex_addr_gen::Layout,
}

impl Default for PipeSession {
    fn default() -> Self {
        // Random traffic stresses the miss path: a short, jittered memory latency, so fills
        // arrive at every phase of the tag stage, and a FIFO short enough to fill up.
        let pipe = tex_pipe::PipeConfig {
            mem: tex_pipe::mem::MemConfig { latency: 20, queue: 8, jitter: 40, seed: 1, bytes_per_cycle: 16 },
            fifo_depth: 16,
            ..Default::default()
        };
        PipeSession { pipe, scene: None, window: None, tile: 0, ready_percent: 100, layout: Default::default() }
    }
}

/// The traffic of a scene session (seed 1), for benchmarks that drive the model directly.
pub fn pipe_stimulus(sc: &PipeSession) -> Result<tex_pipe::unit::PipeStimulus, String> {
    let path = sc.scene.as_deref().ok_or("the session has no scene")?;
    scene_stimulus(sc, path, 1)
}

/// The address generator's two ROMs at `a`'s widths, as `tmu rtl-tables` writes them.
fn addr_gen_roms(a: &tex_addr_gen::AddrConfig) -> Vec<(&'static str, String)> {
    vec![
        ("rtl/tex_addr_gen_recip_rom.v", tex_addr_gen::tables::recip_rom_verilog(a)),
        ("rtl/tex_addr_gen_log2_rom.v", tex_addr_gen::tables::log2_rom_verilog(a)),
    ]
}

/// The tex_addr_gen RTL parameters of an address-generator config.
fn addr_gen_params(a: &tex_addr_gen::AddrConfig) -> Vec<(String, u64)> {
    vec![
        ("X_BITS".into(), a.x_bits as u64),
        ("COEF_BITS".into(), a.coef_bits as u64),
        ("ACC_BITS".into(), a.acc_bits as u64),
        ("MANT_BITS".into(), a.mant_bits as u64),
        ("RECIP_TABLE_BITS".into(), a.recip_table_bits as u64),
        ("NR_ITERS".into(), a.nr_iters as u64),
        ("LOG_TABLE_BITS".into(), a.log_table_bits as u64),
        ("WEIGHT_BITS".into(), a.weight_bits as u64),
        ("LOD_INT_BITS".into(), a.lod_int_bits as u64),
        ("LOD_FRAC_BITS".into(), a.lod_frac_bits as u64),
        ("PLANE_BITS".into(), a.plane_bits as u64),
        ("ADDR_BITS".into(), a.addr_bits as u64),
        ("TAG_BITS".into(), a.tag_bits as u64),
        ("TILE_BITS".into(), a.tile_bits as u64),
        ("COORD_BITS".into(), a.coord_bits as u64),
        ("COORD_FRAC_BITS".into(), a.coord_frac_bits as u64),
    ]
}

fn policy_code(p: tex_cache::assoc::Policy) -> u64 {
    match p {
        tex_cache::assoc::Policy::Lru => 0,
        tex_cache::assoc::Policy::Fifo => 1,
        tex_cache::assoc::Policy::Plru => 2,
    }
}

/// The tex_cache RTL parameters of a cache unit's config.
pub fn cache_params(c: &tex_cache::unit::CacheUnitConfig) -> Vec<(String, u64)> {
    vec![
        ("ADDR_BITS".into(), c.addr_bits as u64),
        ("WEIGHT_BITS".into(), c.weight_bits as u64),
        ("LOD_INT_BITS".into(), c.lod_int_bits as u64),
        ("LOD_FRAC_BITS".into(), c.lod_frac_bits as u64),
        ("TAG_BITS".into(), c.tag_bits as u64),
        ("TEXEL_BITS".into(), 8),
        ("SET_BITS".into(), c.set_bits as u64),
        ("WAYS".into(), c.ways as u64),
        ("POLICY".into(), policy_code(c.policy)),
        ("FIFO_DEPTH".into(), c.fifo_depth as u64),
        ("TILE_BITS".into(), c.tile_bits as u64),
    ]
}

/// The tex_fetch RTL parameters of a fetch unit's config.
pub fn fetch_params(c: &tex_fetch::FetchConfig) -> Vec<(String, u64)> {
    vec![
        ("TEXEL_BITS".into(), 8),
        ("WEIGHT_BITS".into(), c.weight_bits as u64),
        ("LOD_FRAC_BITS".into(), c.lod_frac_bits as u64),
        ("SET_BITS".into(), c.set_bits as u64),
        ("WAYS".into(), c.ways as u64),
        ("TAG_BITS".into(), c.tag_bits as u64),
        ("TILE_BITS".into(), c.tile_bits as u64),
    ]
}

/// The tex_pipe RTL parameters of a pipeline config: the address generator's, then the
/// datapath's and the cache's.
pub fn pipe_params(c: &tex_pipe::PipeConfig) -> Vec<(String, u64)> {
    let mut v = addr_gen_params(&c.addr);
    v.extend::<[(String, u64); 6]>([
        ("TEXEL_BITS".into(), 8),
        ("GUARD_BITS".into(), c.guard_bits as u64),
        ("SET_BITS".into(), c.set_bits() as u64),
        ("WAYS".into(), c.cache.ways as u64),
        ("POLICY".into(), policy_code(c.cache.policy)),
        ("FIFO_DEPTH".into(), c.fifo_depth as u64),
    ]);
    v
}

/// A scene's fragment stream (inside the session's window) as pipeline traffic.
fn scene_stimulus(sc: &PipeSession, path: &str, seed: u64) -> Result<tex_pipe::unit::PipeStimulus, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let full = if std::path::Path::new(path).is_absolute() { path.into() } else { root.join(path) };
    let scene = tex_scene::Scene::load(&full).map_err(|e| format!("{path}: {e}"))?;
    let fcfg = sc.pipe.functional(sc.layout);
    let inside = |f: &tex_addr_gen::unit::Fragment| match sc.window {
        None => true,
        Some([x0, y0, w, h]) => f.x >= x0 && f.x < x0.saturating_add(w) && f.y >= y0 && f.y < y0.saturating_add(h),
    };
    // A scene of objects (format v1): the coordinate fragments of its textured hits
    // (docs/ARCHITECTURE.md 17.6), in the same tile order as `tmu run`.
    let (mut frags, programmed) = if let Some(os) = scene.objects.as_ref() {
        let r = tex_func::objects::render_objects(&scene, &fcfg, &Default::default())
            .map_err(|e| format!("{path}: {e}"))?;
        let order = tex_func::pipeline::tile_order(&r.reference_image(os).fragments, sc.tile);
        (order.iter().map(|&k| r.samples[k].frag).collect::<Vec<_>>(), r.programmed)
    } else {
        // Band by band, as `tmu run` walks the frame: only the window's fragments are kept.
        let programmed =
            tex_addr_gen::driver::program_scene(&fcfg.addr, &scene, fcfg.layout).map_err(|e| format!("{path}: {e}"))?;
        let frags = tex_func::frame::bands(scene.height(), sc.tile)
            .flat_map(|rows| tex_func::frame::band_gen_fragments(&scene, rows, sc.tile).into_iter().filter(inside))
            .collect();
        (frags, programmed)
    };
    frags.retain(inside);
    if frags.is_empty() {
        return Err(format!("{path}: no fragments inside the window {:?}", sc.window));
    }
    let planes: Vec<tex_addr_gen::PlaneState> = programmed.planes.iter().map(|p| p.state.clone()).collect();
    let image: std::sync::Arc<[tex_texture::Rgbt]> = std::sync::Arc::from(programmed.memory.as_slice());
    let tc1 = std::sync::Arc::new(programmed.tc1.clone());
    let table = &programmed.class_table;
    Ok(tex_pipe::unit::PipeStimulus::list(sc.pipe, seed, &planes, table, image, tc1, frags, sc.ready_percent))
}

/// Builds a unit at its default configuration with random stimulus from `seed`.
pub fn make_unit(name: &str, seed: u64) -> Result<Box<dyn DynUnit>, UnitError> {
    make_unit_with(name, seed, None)
}

/// As [`make_unit`], with an optional config as JSON (the unit's config struct).
pub fn make_unit_with(
    name: &str,
    seed: u64,
    config: Option<&serde_json::Value>,
) -> Result<Box<dyn DynUnit>, UnitError> {
    let cfg_err = |e: String| UnitError::Config { unit: name.to_string(), msg: e };
    match name {
        "trilinear" => {
            let cfg: tex_trilinear::AluConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(|e| cfg_err(e.to_string()))?;
            Ok(Box::new(Session {
                name: "trilinear",
                unit: tex_trilinear::TrilinearUnit::new(cfg),
                stim: tex_trilinear::unit::RandomStimulus::new(cfg, seed),
                seed,
                params: vec![
                    ("TEXEL_BITS".into(), cfg.texel_bits as u64),
                    ("WEIGHT_BITS".into(), cfg.weight_bits as u64),
                    ("LOD_FRAC_BITS".into(), cfg.lod_frac_bits as u64),
                    ("GUARD_BITS".into(), cfg.guard_bits as u64),
                    ("TAG_BITS".into(), cfg.tag_bits as u64),
                ],
                files: vec!["rtl/tex_trilinear.v"],
                generated: Vec::new(),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "contour" => {
            let cfg: tex_contour::ContourConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(|e| cfg_err(e.to_string()))?;
            Ok(Box::new(Session {
                name: "contour",
                unit: tex_contour::ContourUnit::new(cfg),
                stim: tex_contour::unit::RandomStimulus::new(cfg, seed),
                seed,
                params: vec![
                    ("TEXEL_BITS".into(), cfg.texel_bits as u64),
                    ("GUARD_BITS".into(), cfg.guard_bits as u64),
                    ("LOD_INT_BITS".into(), cfg.lod_int_bits as u64),
                    ("LOD_FRAC_BITS".into(), cfg.lod_frac_bits as u64),
                    ("TAG_BITS".into(), cfg.tag_bits as u64),
                ],
                files: vec!["rtl/tex_contour.v"],
                generated: Vec::new(),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "mapping" => {
            let cfg: tex_mapping::MapConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(cfg_err)?;
            Ok(Box::new(Session {
                name: "mapping",
                unit: tex_mapping::unit::MappingUnit::new(cfg).map_err(cfg_err)?,
                stim: tex_mapping::unit::RandomStimulus::new(cfg, seed),
                seed,
                params: vec![
                    ("IN_BITS".into(), cfg.in_bits as u64),
                    ("IN_FRAC".into(), cfg.in_frac as u64),
                    ("ITERS".into(), cfg.iters as u64),
                    ("GUARD_BITS".into(), cfg.guard_bits as u64),
                    ("OUT_FRAC".into(), cfg.out_frac as u64),
                    ("GAIN_BITS".into(), cfg.gain_bits as u64),
                    ("TAG_BITS".into(), cfg.tag_bits as u64),
                ],
                files: vec!["rtl/tex_mapping.v", "rtl/tex_mapping_rom.v"],
                generated: Vec::new(),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "classify" => {
            let cfg: tex_classify::unit::ClassifyConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(cfg_err)?;
            Ok(Box::new(Session {
                name: "classify",
                unit: tex_classify::unit::ClassifyUnit::new(cfg),
                stim: tex_classify::unit::RandomStimulus::new(cfg, seed),
                seed,
                params: vec![("TEXEL_BITS".into(), cfg.texel_bits as u64), ("TAG_BITS".into(), cfg.tag_bits as u64)],
                files: vec!["rtl/tex_classify.v"],
                generated: Vec::new(),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "addr_gen" => {
            let cfg: tex_addr_gen::AddrConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(|e| cfg_err(e.to_string()))?;
            Ok(Box::new(Session {
                name: "addr_gen",
                unit: tex_addr_gen::unit::AddrGenUnit::new(cfg),
                stim: tex_addr_gen::unit::RandomStimulus::new(cfg, seed),
                seed,
                params: addr_gen_params(&cfg),
                files: vec!["rtl/tex_addr_gen.v", "rtl/tex_addr_gen_recip_rom.v", "rtl/tex_addr_gen_log2_rom.v"],
                generated: addr_gen_roms(&cfg),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "cache" => {
            let sc: tex_cache::unit::CacheSession = parse_config(config).map_err(cfg_err)?;
            sc.validate().map_err(cfg_err)?;
            Ok(Box::new(Session {
                name: "cache",
                unit: tex_cache::unit::CacheUnit::new(sc.cache).map_err(cfg_err)?,
                stim: tex_cache::unit::CacheStimulus::new(sc, seed),
                seed,
                params: cache_params(&sc.cache),
                files: vec!["rtl/tex_cache.v"],
                generated: Vec::new(),
                config: serde_json::to_value(sc).expect("config serialises"),
            }))
        }
        "fetch" => {
            let cfg: tex_fetch::FetchConfig = parse_config(config).map_err(cfg_err)?;
            cfg.validate().map_err(cfg_err)?;
            Ok(Box::new(Session {
                name: "fetch",
                unit: tex_fetch::FetchUnit::new(cfg).map_err(cfg_err)?,
                stim: tex_fetch::FetchStimulus::new(cfg, seed),
                seed,
                params: fetch_params(&cfg),
                files: vec!["rtl/tex_fetch.v"],
                generated: Vec::new(),
                config: serde_json::to_value(cfg).expect("config serialises"),
            }))
        }
        "pipe" => {
            let sc: PipeSession = parse_config(config).map_err(cfg_err)?;
            sc.pipe.validate().map_err(cfg_err)?;
            if sc.ready_percent > 100 {
                return Err(cfg_err(format!("ready_percent {} is above 100", sc.ready_percent)));
            }
            let stim = match &sc.scene {
                None => tex_pipe::unit::PipeStimulus::random(sc.pipe, seed),
                Some(path) => scene_stimulus(&sc, path, seed).map_err(cfg_err)?,
            };
            Ok(Box::new(Session {
                name: "pipe",
                unit: tex_pipe::PipeUnit::new(sc.pipe).map_err(cfg_err)?,
                stim,
                seed,
                params: pipe_params(&sc.pipe),
                files: vec![
                    "rtl/tex_pipe.v",
                    "rtl/tex_cache.v",
                    "rtl/tex_fetch.v",
                    "rtl/tex_addr_gen.v",
                    "rtl/tex_addr_gen_recip_rom.v",
                    "rtl/tex_addr_gen_log2_rom.v",
                    "rtl/tex_trilinear.v",
                    "rtl/tex_contour.v",
                    "rtl/tex_classify.v",
                ],
                generated: addr_gen_roms(&sc.pipe.addr),
                config: serde_json::to_value(&sc).expect("config serialises"),
            }))
        }
        other => Err(UnitError::Unknown(other.to_string())),
    }
}

/// A fresh copy of a unit: same name, config and seed, so the same stimulus from reset.
pub fn rebuild(unit: &dyn DynUnit) -> Result<Box<dyn DynUnit>, UnitError> {
    make_unit_with(unit.name(), unit.seed(), Some(&unit.config_json()))
}
