//! Cycle-stepped model of `rtl/tex_addr_gen.v`: six register stages, the plane table and
//! its configuration port (docs/ARCHITECTURE.md section 10).

use crate::{
    s1_in, s2_with, s3, s4, s5, s6_with, AddrConfig, AddrOut, Coords, Layout, LevelGeom, PlaneState, WrapMode, LEVELS,
    PLANE_WORDS, S1, S2, S3, S4, S5,
};
use tex_sim::{stage_enables, Bits, PortDef, SplitMix64, Stimulus, Unit};

/// Encodes a plane into its 38 table words (sections 10.2, 15.6).
pub fn encode_plane(p: &PlaneState) -> [u32; PLANE_WORDS] {
    let mut w = [0u32; PLANE_WORDS];
    w[0] = p.au as u32;
    w[1] = p.bu as u32;
    w[2] = p.av as u32;
    w[3] = p.bv as u32;
    w[4] = p.aw as u32;
    w[5] = p.bw as u32;
    for (k, c) in [p.cu, p.cv, p.cw].into_iter().enumerate() {
        w[6 + 2 * k] = c as u32;
        w[7 + 2 * k] = (c >> 32) as u32;
    }
    w[12] = p.lod_k as u32;
    w[13] = (p.uv_shift as u32 & 0xff)
        | (p.log2_w & 15) << 8
        | (p.log2_h & 15) << 12
        | (p.wrap_u as u32) << 16
        | (p.wrap_v as u32) << 18
        | (p.contour as u32) << 20
        | (p.lod_exact as u32) << 21
        | (p.layout as u32) << 22
        | (p.volume as u32) << 24
        | (p.d_u & 3) << 25
        | (p.d_v & 3) << 27
        | (p.classify as u32) << 29;
    w[14] = p.f4 as u32;
    w[15] = (p.f4 >> 32) as u32;
    w[16] = (p.cx2 & 0xffff) | (p.cy2 & 0xffff) << 16;
    w[17..17 + LEVELS].copy_from_slice(&p.level_base);
    w[33] = p.ar as u32;
    w[34] = p.br as u32;
    w[35] = p.cr as u32;
    w[36] = (p.cr >> 32) as u32;
    w[37] = (p.log2_d & 15) | (p.wrap_r as u32) << 4;
    w
}

/// The table words a driver writes for `p`: the 33 of a 2-D plane (words 33..37 stay at
/// their reset value 0, so programming a 2-D scene takes the cycles it always took), all 38
/// for a volume plane.
pub fn program_words(p: &PlaneState) -> usize {
    if p.volume {
        PLANE_WORDS
    } else {
        17 + LEVELS
    }
}

fn sx(v: u64, bits: u32) -> i64 {
    crate::sext(v as i128, bits) as i64
}

/// Decodes table words as the hardware reads them (widths of `cfg`).
pub fn decode_plane(cfg: &AddrConfig, w: &[u32; PLANE_WORDS]) -> PlaneState {
    let c64 = |k: usize| (w[k] as u64) | ((w[k + 1] as u64) << 32);
    let d = w[13];
    let mut level_base = [0u32; LEVELS];
    level_base.copy_from_slice(&w[17..17 + LEVELS]);
    PlaneState {
        au: sx(w[0] as u64, cfg.coef_bits),
        bu: sx(w[1] as u64, cfg.coef_bits),
        av: sx(w[2] as u64, cfg.coef_bits),
        bv: sx(w[3] as u64, cfg.coef_bits),
        aw: sx(w[4] as u64, cfg.coef_bits),
        bw: sx(w[5] as u64, cfg.coef_bits),
        cu: sx(c64(6), cfg.acc_bits),
        cv: sx(c64(8), cfg.acc_bits),
        cw: sx(c64(10), cfg.acc_bits),
        lod_k: sx(w[12] as u64, cfg.lodk_bits()),
        uv_shift: (d & 0xff) as u8 as i8 as i32,
        log2_w: (d >> 8) & 15,
        log2_h: (d >> 12) & 15,
        wrap_u: WrapMode::from_code(d >> 16),
        wrap_v: WrapMode::from_code(d >> 18),
        contour: (d >> 20) & 1 == 1,
        lod_exact: (d >> 21) & 1 == 1,
        layout: Layout::from_code(d >> 22),
        d_u: (d >> 25) & 3,
        d_v: (d >> 27) & 3,
        classify: (d >> 29) & 1 == 1,
        f4: c64(14) & ((1u64 << (cfg.s_bits())) - 1),
        cx2: w[16] & 0xffff,
        cy2: w[16] >> 16,
        level_base,
        volume: (d >> 24) & 1 == 1,
        ar: sx(w[33] as u64, cfg.coef_bits),
        br: sx(w[34] as u64, cfg.coef_bits),
        cr: sx(c64(35), cfg.acc_bits),
        log2_d: w[37] & 15,
        wrap_r: WrapMode::from_code(w[37] >> 4),
    }
}

/// A fragment entering the unit: a pixel of a plane (`coord` false: eq. 1 gives its
/// u, v, r and LOD from x, y), or a coordinate fragment (section 15.10: `coord` true, its
/// u, v, r and LOD are `c`, the plane entry names the texture). The ports carry `c` in
/// both cases; a pixel fragment's `c` is ignored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fragment {
    pub x: u32,
    pub y: u32,
    pub plane: u32,
    pub coord: bool,
    pub c: Coords,
    pub tag: u32,
}

impl Fragment {
    /// A coordinate fragment of `plane` (x, y 0).
    pub fn at(plane: u32, c: Coords) -> Fragment {
        Fragment { plane, coord: true, c, ..Fragment::default() }
    }

    /// The coordinates the unit uses: `Some` for a coordinate fragment.
    pub fn coords(&self) -> Option<&Coords> {
        self.coord.then_some(&self.c)
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AddrGenIn {
    pub cfg_valid: bool,
    pub cfg_addr: u32,
    pub cfg_data: u32,
    pub in_valid: bool,
    pub frag: Fragment,
    pub out_ready: bool,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AddrGenOut {
    pub in_ready: bool,
    pub out_valid: bool,
    pub out: AddrOut,
    pub tag: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Stage<T> {
    valid: bool,
    plane: u32,
    tag: u32,
    d: T,
}

pub const LATENCY: u64 = 6;

#[derive(Clone, Debug)]
pub struct AddrGenUnit {
    cfg: AddrConfig,
    tables: std::sync::Arc<crate::tables::Tables>,
    words: Vec<[u32; PLANE_WORDS]>,
    table: Vec<PlaneState>,
    /// Every plane's levels' addressing constants, formed when the plane is written
    /// (stage 6 would form two a fragment).
    geom: Vec<[LevelGeom; LEVELS]>,
    st1: Stage<S1>,
    st2: Stage<S2>,
    st3: Stage<S3>,
    st4: Stage<S4>,
    st5: Stage<S5>,
    st6: Stage<AddrOut>,
}

impl AddrGenUnit {
    pub fn new(cfg: AddrConfig) -> Self {
        let n = 1usize << cfg.plane_bits;
        let zero = decode_plane(&cfg, &[0; PLANE_WORDS]);
        AddrGenUnit {
            cfg,
            tables: std::sync::Arc::new(crate::tables::Tables::of(&cfg)),
            words: vec![[0; PLANE_WORDS]; n],
            geom: vec![geoms(&zero); n],
            table: vec![zero; n],
            st1: Stage::default(),
            st2: Stage::default(),
            st3: Stage::default(),
            st4: Stage::default(),
            st5: Stage::default(),
            st6: Stage::default(),
        }
    }

    pub fn config(&self) -> &AddrConfig {
        &self.cfg
    }

    /// Writes a plane directly (what a run of configuration writes does).
    pub fn load_plane(&mut self, plane: usize, p: &PlaneState) {
        self.words[plane] = encode_plane(p);
        self.table[plane] = decode_plane(&self.cfg, &self.words[plane]);
        self.geom[plane] = geoms(&self.table[plane]);
    }

    fn plane(&self, id: u32) -> &PlaneState {
        &self.table[(id as usize) & (self.table.len() - 1)]
    }

    /// The plane table's registers as the RTL's generate blocks hold them: per plane `pl`
    /// (`g_plane[pl]`), `lodk_q`, `desc_q`, `cxy_q`, `f4_lo_q` (words 12, 13, 16, 14),
    /// `g_ab[k].q` (word k), `g_c[k].lo_q` and, with ACC_BITS > 32, `g_c[k].g_hi.hi_q`
    /// (words 6 + 2k, 7 + 2k), with S_BITS > 32 `g_f4_hi.hi_q` (word 15), and
    /// `g_base[lv].q` (word 17 + lv), each the low bits of its word. Declaration order
    /// follows the RTL's.
    fn table_registers(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let (cb, ab, sb, aw) = (c.coef_bits, c.acc_bits, c.s_bits(), c.addr_bits);
        let (clo, flo) = (ab.min(32), sb.min(32));
        let word = |w: u32, bits: u32| Bits::from_u64(bits, w as u64 & ((1u64 << bits) - 1));
        let mut r = Vec::new();
        for (pl, w) in self.words.iter().enumerate() {
            let g = format!("g_plane[{pl}]");
            r.push((format!("{g}.lodk_q"), word(w[12], c.lodk_bits())));
            r.push((format!("{g}.desc_q"), word(w[13], 30)));
            r.push((format!("{g}.vdesc_q"), word(w[37], 6)));
            r.push((format!("{g}.cxy_q"), word(w[16], 32)));
            r.push((format!("{g}.f4_lo_q"), word(w[14], flo)));
            // A and B: words 0..5, then ar, br (33, 34); C: word pairs 6.., then cr (35).
            for (k, wk) in w[..6].iter().chain(&w[33..35]).enumerate() {
                r.push((format!("{g}.g_ab[{k}].q"), word(*wk, cb)));
            }
            for (k, lo) in [6, 8, 10, 35].into_iter().enumerate() {
                r.push((format!("{g}.g_c[{k}].lo_q"), word(w[lo], clo)));
                if ab > 32 {
                    r.push((format!("{g}.g_c[{k}].g_hi.hi_q"), word(w[lo + 1], ab - 32)));
                }
            }
            if sb > 32 {
                r.push((format!("{g}.g_f4_hi.hi_q"), word(w[15], sb - 32)));
            }
            for lv in 0..LEVELS {
                r.push((format!("{g}.g_base[{lv}].q"), word(w[17 + lv], aw)));
            }
        }
        r
    }

    /// `Unit::tick`, with stage 6's addresses in AVX2 lanes when `AVX2` is set (a 2-D
    /// plane in the tiled or linear layout: `avx2::s6`; the same bits as `s6_with`, which
    /// runs otherwise). Meant to be inlined into a function compiled with AVX2 (the
    /// pipe's `tick_v3`).
    ///
    /// # Safety
    /// With `AVX2` set, the CPU must have AVX2.
    #[inline(always)]
    pub unsafe fn tick_in<const AVX2: bool>(&mut self, i: &AddrGenIn) {
        let en = self.enables(i.out_ready);
        let c = self.cfg;
        if en[5] {
            let s = &self.st5;
            let g = &self.geom[(s.plane as usize) & (self.table.len() - 1)];
            let p = self.plane(s.plane);
            let geom = |level: u32| g[level as usize & (LEVELS - 1)];
            #[cfg(target_arch = "x86_64")]
            let d = if AVX2 && !p.volume && p.layout != Layout::Morton {
                avx2::s6(&c, p, &s.d, &geom(s.d.fine), &geom(s.d.coarse))
            } else {
                s6_with(&c, p, &s.d, geom)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let d = s6_with(&c, p, &s.d, geom);
            self.st6 = Stage { valid: s.valid, plane: s.plane, tag: s.tag, d };
        }
        if en[4] {
            let s = &self.st4;
            let p = self.plane(s.plane);
            #[cfg(target_arch = "x86_64")]
            let d = if AVX2 && !p.volume { avx2::s5(&c, p, &s.d) } else { s5(&c, p, &s.d) };
            #[cfg(not(target_arch = "x86_64"))]
            let d = s5(&c, p, &s.d);
            self.st5 = Stage { valid: s.valid, plane: s.plane, tag: s.tag, d };
        }
        if en[3] {
            let s = &self.st3;
            self.st4 = Stage { valid: s.valid, plane: s.plane, tag: s.tag, d: s4(&c, &s.d) };
        }
        if en[2] {
            let s = &self.st2;
            self.st3 = Stage { valid: s.valid, plane: s.plane, tag: s.tag, d: s3(&c, self.plane(s.plane), &s.d) };
        }
        if en[1] {
            let s = &self.st1;
            self.st2 = Stage {
                valid: s.valid,
                plane: s.plane,
                tag: s.tag,
                d: s2_with(&c, &self.tables, self.plane(s.plane), &s.d),
            };
        }
        if en[0] {
            let f = i.frag;
            let plane = f.plane & ((1 << c.plane_bits) - 1);
            let tag = f.tag & ((1u64 << c.tag_bits) - 1) as u32;
            self.st1 = Stage { valid: i.in_valid, plane, tag, d: s1_in(&c, self.plane(plane), f.x, f.y, f.coords()) };
        }
        // The table write lands at the same edge, after every stage has read the old
        // contents.
        if i.cfg_valid {
            let plane = ((i.cfg_addr >> 6) as usize) & (self.words.len() - 1);
            let word = (i.cfg_addr & 63) as usize;
            if word < PLANE_WORDS {
                self.words[plane][word] = i.cfg_data;
                self.table[plane] = decode_plane(&c, &self.words[plane]);
                self.geom[plane] = geoms(&self.table[plane]);
            }
        }
    }

    fn enables(&self, out_ready: bool) -> [bool; 6] {
        stage_enables(
            [self.st1.valid, self.st2.valid, self.st3.valid, self.st4.valid, self.st5.valid, self.st6.valid],
            out_ready,
        )
    }
}

/// [`LevelGeom`] of each level of `p`.
fn geoms(p: &PlaneState) -> [LevelGeom; LEVELS] {
    std::array::from_fn(|level| LevelGeom::of(p, level as u32))
}

fn bits(w: u32, v: i128) -> Bits {
    let mut b = Bits::zero(w);
    for i in 0..w {
        if (v >> i) & 1 == 1 {
            b.set_bit(i, true);
        }
    }
    b
}

impl Unit for AddrGenUnit {
    type Inputs = AddrGenIn;
    type Outputs = AddrGenOut;

    fn module_name(&self) -> &'static str {
        "tex_addr_gen"
    }

    fn port_defs(&self) -> Vec<PortDef> {
        let c = &self.cfg;
        vec![
            PortDef::input("cfg_valid_i", 1, "write cfg_data_i to the plane table"),
            PortDef::input("cfg_addr_i", c.plane_bits + 6, "{plane, word}"),
            PortDef::input("cfg_data_i", 32, "table word"),
            PortDef::input("in_valid_i", 1, "a fragment is offered"),
            PortDef::output("in_ready_o", 1, "the unit accepts this cycle"),
            PortDef::input("x_i", c.x_bits, "pixel column"),
            PortDef::input("y_i", c.x_bits, "pixel row"),
            PortDef::input("plane_i", c.plane_bits, "plane table entry"),
            PortDef::input("coord_i", 1, "a coordinate fragment: u_i, v_i, r_i, lod_i replace eq. 1 (15.10)"),
            PortDef::input("u_i", c.coord_bits, "coordinate fragment: u in texels, signed fixed point"),
            PortDef::input("v_i", c.coord_bits, "coordinate fragment: v in texels, signed fixed point"),
            PortDef::input("r_i", c.coord_bits, "coordinate fragment: r in slices, signed fixed point"),
            PortDef::input("lod_i", c.lod_bits(), "coordinate fragment: LOD, the format of lod_o"),
            PortDef::input("tag_i", c.tag_bits, "side band carried to tag_o"),
            PortDef::output("out_valid_o", 1, "addresses are offered"),
            PortDef::input("out_ready_i", 1, "the consumer accepts this cycle"),
            PortDef::output("addr_o", 8 * c.addr_bits, "texel addresses: fine t00,t10,t01,t11 then coarse"),
            PortDef::output("alpha_f_o", c.weight_bits, "fine u fraction"),
            PortDef::output("beta_f_o", c.weight_bits, "fine v fraction"),
            PortDef::output("alpha_c_o", c.weight_bits, "coarse u fraction"),
            PortDef::output("beta_c_o", c.weight_bits, "coarse v fraction"),
            PortDef::output("gamma_o", c.lod_frac_bits, "LOD fraction"),
            PortDef::output("lod_o", c.lod_bits(), "LOD, signed, saturated"),
            PortDef::output("fine_o", 4, "fine level"),
            PortDef::output("coarse_o", 4, "coarse level"),
            PortDef::output("contour_o", 1, "the plane's texture is a contour texture"),
            PortDef::output("classify_o", 1, "the result goes through the classification table (15.9)"),
            PortDef::output("layout_o", 2, "the plane's texture layout: 0 tiled, 1 linear, 2 Morton"),
            PortDef::output("tag_o", c.tag_bits, "tag of the result"),
        ]
    }

    fn reset(&mut self) {
        let n = self.words.len();
        *self = AddrGenUnit::new(self.cfg);
        debug_assert_eq!(n, self.words.len());
    }

    #[inline(always)]
    fn eval(&self, i: &AddrGenIn) -> AddrGenOut {
        let en = self.enables(i.out_ready);
        AddrGenOut { in_ready: en[0], out_valid: self.st6.valid, out: self.st6.d, tag: self.st6.tag }
    }

    #[inline(always)]
    fn tick(&mut self, i: &AddrGenIn) {
        // SAFETY: without AVX2 no intrinsic runs.
        unsafe { self.tick_in::<false>(i) }
    }

    fn input_ports(&self, i: &AddrGenIn) -> Vec<Bits> {
        let c = &self.cfg;
        vec![
            Bits::from_bool(i.cfg_valid),
            Bits::from_u64(c.plane_bits + 6, i.cfg_addr as u64),
            Bits::from_u64(32, i.cfg_data as u64),
            Bits::from_bool(i.in_valid),
            Bits::from_u64(c.x_bits, i.frag.x as u64),
            Bits::from_u64(c.x_bits, i.frag.y as u64),
            Bits::from_u64(c.plane_bits, i.frag.plane as u64),
            Bits::from_bool(i.frag.coord),
            Bits::from_u64(c.coord_bits, i.frag.c.u as u64),
            Bits::from_u64(c.coord_bits, i.frag.c.v as u64),
            Bits::from_u64(c.coord_bits, i.frag.c.r as u64),
            Bits::from_u64(c.lod_bits(), i.frag.c.lod as u64),
            Bits::from_u64(c.tag_bits, i.frag.tag as u64),
            Bits::from_bool(i.out_ready),
        ]
    }

    fn output_ports(&self, o: &AddrGenOut) -> Vec<Bits> {
        let c = &self.cfg;
        let mut addr = Bits::zero(8 * c.addr_bits);
        for (k, a) in o.out.addr.iter().enumerate() {
            addr.set_field(k as u32 * c.addr_bits, c.addr_bits, *a as u64);
        }
        vec![
            Bits::from_bool(o.in_ready),
            Bits::from_bool(o.out_valid),
            addr,
            Bits::from_u64(c.weight_bits, o.out.alpha_f as u64),
            Bits::from_u64(c.weight_bits, o.out.beta_f as u64),
            Bits::from_u64(c.weight_bits, o.out.alpha_c as u64),
            Bits::from_u64(c.weight_bits, o.out.beta_c as u64),
            Bits::from_u64(c.lod_frac_bits, o.out.gamma as u64),
            Bits::from_u64(c.lod_bits(), o.out.lod as u64),
            Bits::from_u64(4, o.out.fine as u64),
            Bits::from_u64(4, o.out.coarse as u64),
            Bits::from_bool(o.out.contour),
            Bits::from_bool(o.out.classify),
            Bits::from_u64(2, o.out.layout as u64),
            Bits::from_u64(c.tag_bits, o.tag as u64),
        ]
    }

    /// Every flip-flop of `rtl/tex_addr_gen.v` under its RTL name: the plane table's
    /// registers in their generate scopes (`g_plane[pl].lodk_q`, `g_plane[pl].g_ab[k].q`,
    /// ...: the raw words' bits the table stores), then the stage registers. The ROMs are
    /// combinational and hold no registers.
    fn registers(&self) -> Vec<(String, Bits)> {
        let c = &self.cfg;
        let (ab, pb) = (c.acc_bits, c.plane_bits);
        let mut r: Vec<(String, Bits)> = self.table_registers();
        let common = |k: u32, valid: bool, plane: u32, tag: u32, r: &mut Vec<(String, Bits)>| {
            r.push((format!("s{k}_valid_q"), Bits::from_bool(valid)));
            if k < 6 {
                r.push((format!("s{k}_plane_q"), Bits::from_u64(pb, plane as u64)));
            }
            r.push((format!("s{k}_tag_q"), Bits::from_u64(c.tag_bits, tag as u64)));
        };
        let s = &self.st1;
        common(1, s.valid, s.plane, s.tag, &mut r);
        r.push(("s1_coord_q".into(), Bits::from_bool(s.d.coord)));
        r.push(("s1_acc_u_q".into(), bits(ab, s.d.acc_u as i128)));
        r.push(("s1_acc_v_q".into(), bits(ab, s.d.acc_v as i128)));
        r.push(("s1_acc_w_q".into(), bits(ab, s.d.acc_w as i128)));
        r.push(("s1_acc_r_q".into(), bits(ab, s.d.acc_r as i128)));
        r.push(("s1_s_q".into(), bits(c.s_bits(), s.d.s as i128)));
        let s = &self.st2;
        common(2, s.valid, s.plane, s.tag, &mut r);
        r.push(("s2_coord_q".into(), Bits::from_bool(s.d.coord)));
        r.push(("s2_acc_u_q".into(), bits(ab, s.d.acc_u as i128)));
        r.push(("s2_acc_v_q".into(), bits(ab, s.d.acc_v as i128)));
        r.push(("s2_acc_r_q".into(), bits(ab, s.d.acc_r as i128)));
        r.push(("s2_m_q".into(), bits(c.mant_bits, s.d.m as i128)));
        r.push(("s2_r0_q".into(), bits(c.mant_bits, s.d.r0 as i128)));
        r.push(("s2_p_q".into(), bits(8, s.d.p as i128)));
        r.push(("s2_lod_raw_q".into(), bits(c.lodr_bits(), s.d.lod_raw as i128)));
        let s = &self.st3;
        common(3, s.valid, s.plane, s.tag, &mut r);
        r.push(("s3_coord_q".into(), Bits::from_bool(s.d.coord)));
        r.push(("s3_acc_u_q".into(), bits(ab, s.d.acc_u as i128)));
        r.push(("s3_acc_v_q".into(), bits(ab, s.d.acc_v as i128)));
        r.push(("s3_acc_r_q".into(), bits(ab, s.d.acc_r as i128)));
        r.push(("s3_r_q".into(), bits(c.mant_bits + 1, s.d.r as i128)));
        r.push(("s3_p_q".into(), bits(8, s.d.p as i128)));
        r.push(("s3_fine_q".into(), bits(4, s.d.fine as i128)));
        r.push(("s3_coarse_q".into(), bits(4, s.d.coarse as i128)));
        r.push(("s3_gamma_q".into(), bits(c.lod_frac_bits, s.d.gamma as i128)));
        r.push(("s3_lod_q".into(), bits(c.lod_bits(), s.d.lod as i128)));
        let s = &self.st4;
        common(4, s.valid, s.plane, s.tag, &mut r);
        r.push(("s4_coord_q".into(), Bits::from_bool(s.d.coord)));
        r.push(("s4_pu_q".into(), bits(c.p_bits(), s.d.pu)));
        r.push(("s4_pv_q".into(), bits(c.p_bits(), s.d.pv)));
        r.push(("s4_pr_q".into(), bits(c.p_bits(), s.d.pr)));
        r.push(("s4_p_q".into(), bits(8, s.d.p as i128)));
        r.push(("s4_fine_q".into(), bits(4, s.d.fine as i128)));
        r.push(("s4_coarse_q".into(), bits(4, s.d.coarse as i128)));
        r.push(("s4_gamma_q".into(), bits(c.lod_frac_bits, s.d.gamma as i128)));
        r.push(("s4_lod_q".into(), bits(c.lod_bits(), s.d.lod as i128)));
        let s = &self.st5;
        common(5, s.valid, s.plane, s.tag, &mut r);
        r.push(("s5_fine_q".into(), bits(4, s.d.fine as i128)));
        r.push(("s5_coarse_q".into(), bits(4, s.d.coarse as i128)));
        r.push(("s5_gamma_q".into(), bits(c.lod_frac_bits, s.d.gamma as i128)));
        r.push(("s5_lod_q".into(), bits(c.lod_bits(), s.d.lod as i128)));
        let idx = |a: [u32; 2], b: [u32; 2]| {
            let v = [a[0], a[1], b[0], b[1]];
            let mut x = Bits::zero(60);
            for (k, e) in v.iter().enumerate() {
                x.set_field(k as u32 * 15, 15, *e as u64);
            }
            x
        };
        r.push(("s5_iu_q".into(), idx(s.d.q[0].iu, s.d.q[1].iu)));
        r.push(("s5_iv_q".into(), idx(s.d.q[0].iv, s.d.q[1].iv)));
        let mut ir = Bits::zero(30);
        ir.set_field(0, 15, s.d.ir[0] as u64);
        ir.set_field(15, 15, s.d.ir[1] as u64);
        r.push(("s5_ir_q".into(), ir));
        r.push(("s5_alpha_f_q".into(), bits(c.weight_bits, s.d.q[0].alpha as i128)));
        r.push(("s5_beta_f_q".into(), bits(c.weight_bits, s.d.q[0].beta as i128)));
        r.push(("s5_alpha_c_q".into(), bits(c.weight_bits, s.d.q[1].alpha as i128)));
        r.push(("s5_beta_c_q".into(), bits(c.weight_bits, s.d.q[1].beta as i128)));
        let s = &self.st6;
        common(6, s.valid, s.plane, s.tag, &mut r);
        let o = self.output_ports(&AddrGenOut { in_ready: false, out_valid: false, out: s.d, tag: 0 });
        let names = [
            "s6_addr_q",
            "s6_alpha_f_q",
            "s6_beta_f_q",
            "s6_alpha_c_q",
            "s6_beta_c_q",
            "s6_gamma_q",
            "s6_lod_q",
            "s6_fine_q",
            "s6_coarse_q",
            "s6_contour_q",
            "s6_classify_q",
            "s6_layout_q",
        ];
        for (n, b) in names.iter().zip(o.into_iter().skip(2)) {
            r.push((n.to_string(), b));
        }
        r
    }
}

/// Co-simulation traffic: the plane table is written first (realistic planes from the
/// driver, and planes of random words), then fragments with random gaps and
/// backpressure, with an occasional table write among them.
pub struct RandomStimulus {
    cfg: AddrConfig,
    rng: SplitMix64,
    drv: tex_sim::stim::Driver<Fragment>,
    program: Vec<(u32, u32)>,
    cycle: usize,
}

/// The plane-table writes `(address, word)` of random co-simulation traffic: the driver's
/// sample planes in every entry but the last, which gets random words (so fragments of
/// that plane see arbitrary descriptors). Shared with the whole pipeline's stimulus.
pub fn random_program(cfg: &AddrConfig, rng: &mut SplitMix64) -> Vec<(u32, u32)> {
    let n = 1u32 << cfg.plane_bits;
    let mut planes = crate::driver::sample_planes(cfg);
    // A perspective volume plane (section 15.6): the first sample plane's u and v, and r
    // half their sum (an oblique slice through a 2^5-slice volume), sharing their scale
    // as the common exponent requires.
    if let Some(p0) = planes.first().cloned() {
        let half = |a: i64, b: i64| (a >> 1) + (b >> 1);
        planes.push(PlaneState {
            volume: true,
            ar: half(p0.au, p0.av),
            br: half(p0.bu, p0.bv),
            cr: half(p0.cu, p0.cv),
            log2_d: 5,
            wrap_r: WrapMode::Mirror,
            layout: Layout::Morton,
            ..p0
        });
    }
    let mut program = Vec::new();
    for p in 0..n {
        let words = match planes.get(p as usize) {
            Some(ps) if p < n - 1 || n == 1 => encode_plane(ps),
            _ => {
                let mut w = [0u32; PLANE_WORDS];
                for x in w.iter_mut() {
                    *x = rng.next_u64() as u32;
                }
                w
            }
        };
        for (k, w) in words.iter().enumerate() {
            program.push(((p << 6) | k as u32, *w));
        }
    }
    program
}

/// A random fragment: mostly inside a 640x480 screen, one in eight coordinates over the
/// whole `x_bits` range, any plane and tag; one in four a coordinate fragment (section
/// 15.10) with u, v, r mostly in `[-64, 1088)` texels and the LOD in `[-4, 16)` levels,
/// one in eight of each over the port's whole range (saturating, wrapping, far indices).
/// The coordinate ports carry random bits on pixel fragments too (the unit ignores them).
pub fn random_fragment(cfg: &AddrConfig, r: &mut SplitMix64) -> Fragment {
    let (cb, cf, l) = (cfg.coord_bits, cfg.coord_frac_bits, cfg.lod_frac_bits);
    let axis = |r: &mut SplitMix64| match r.below(8) {
        0 => r.bits(cb) as i64,
        _ => ((r.below(1152 << cf) as i64) - (64 << cf)) & ((1i64 << cb) - 1),
    };
    let c = Coords {
        u: axis(r),
        v: axis(r),
        r: axis(r),
        lod: match r.below(8) {
            0 => r.bits(cfg.lod_bits()) as i64,
            _ => (r.below(20 << l) as i64 - (4 << l)) & ((1i64 << cfg.lod_bits()) - 1),
        },
    };
    let coord = r.below(4) == 0;
    Fragment {
        coord,
        c,
        x: match r.below(8) {
            0 => r.bits(cfg.x_bits) as u32,
            _ => r.below(640) as u32,
        },
        y: match r.below(8) {
            0 => r.bits(cfg.x_bits) as u32,
            _ => r.below(480) as u32,
        },
        plane: r.bits(cfg.plane_bits) as u32,
        tag: r.bits(cfg.tag_bits) as u32,
    }
}

impl RandomStimulus {
    pub fn new(cfg: AddrConfig, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed ^ 0xadd7);
        let program = random_program(&cfg, &mut rng);
        RandomStimulus { cfg, rng, drv: tex_sim::stim::Driver::new(seed, 1000), program, cycle: 0 }
    }
}

impl Stimulus<AddrGenUnit> for RandomStimulus {
    fn next(&mut self) -> AddrGenIn {
        let c = self.cfg;
        let k = self.cycle;
        self.cycle += 1;
        if k < self.program.len() {
            let (a, d) = self.program[k];
            return AddrGenIn {
                cfg_valid: true,
                cfg_addr: a,
                cfg_data: d,
                in_valid: false,
                frag: Fragment::default(),
                out_ready: true,
            };
        }
        let d = self.drv.next(|r| random_fragment(&c, r));
        // Late writes go to the last plane only (random words), so the realistic planes
        // stay intact; fragments of that plane see its words change under them. Half of
        // them hit the descriptor, LOD and W words with values biased to the corners
        // (log2 = 15, tiny or zero W, s = 0) that uniform words would rarely reach.
        let late = self.rng.chance(2);
        let plane = (1u32 << c.plane_bits) - 1;
        let (ca, cd) = if late && self.rng.chance(50) {
            let r = &mut self.rng;
            match r.below(6) {
                0 => (
                    plane << 6 | 13,
                    (r.next_u64() as u32 & !0xff00) | (r.below(16) as u32) << 8 | (r.below(16) as u32) << 12,
                ),
                1 => (plane << 6 | 13, r.next_u64() as u32 | 0xff00),
                2 => (plane << 6 | (4 + r.below(2) as u32), r.below(4) as u32),
                3 => (plane << 6 | (10 + r.below(2) as u32), if r.chance(50) { 0 } else { r.below(1 << 12) as u32 }),
                4 => (plane << 6 | (14 + r.below(3) as u32), 0),
                _ => (plane << 6 | 12, r.next_u64() as u32),
            }
        } else if late {
            (plane << 6 | self.rng.below(64) as u32, self.rng.next_u64() as u32)
        } else {
            (self.rng.bits(c.plane_bits + 6) as u32, self.rng.next_u64() as u32)
        };
        AddrGenIn {
            cfg_valid: late,
            cfg_addr: ca,
            cfg_data: cd,
            in_valid: d.in_valid,
            frag: d.txn,
            out_ready: d.out_ready,
        }
    }

    fn observe(&mut self, o: &AddrGenOut) {
        if self.cycle > self.program.len() {
            self.drv.observe(o.in_ready);
        }
    }
}

/// Stage 6 in eight 32-bit AVX2 lanes: a level's four axis parts `[u0, u1, v0, v1]`
/// (`LevelGeom::off_u`, `off_v` of the quad's two columns and rows) in one half of a
/// vector each, then the eight corner sums. Exact: every address is masked to at most 32
/// bits, and the lanes form each term's low 32 bits (a shift by 32 or more gives 0,
/// which is those bits).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::{
        level_coords, s6_out, AddrConfig, AddrOut, Layout, LevelGeom, LevelQuad, PlaneState, WrapMode, S4, S5,
    };
    use std::arch::x86_64::*;

    /// [`crate::s5`] of a 2-D plane: the eight wraps (`[u, u+1, v, v+1]` of each level) in
    /// 32-bit lanes, every mode formed and the plane's picked per lane. Exact: the repeat
    /// and mirror wraps read only an index's low 16 bits, which its low 32 keep, and the
    /// clamp reads only where the index lies against `[0, 2^lw)`, which an index clamped
    /// to `[-1, 2^30]` keeps.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[inline(always)]
    pub(super) unsafe fn s5(cfg: &AddrConfig, p: &PlaneState, d: &S4) -> S5 {
        let ((uf, uc), (vf, vc)) = level_coords(cfg, p, d);
        let w = cfg.weight_bits;
        let (mu, mv) = (p.wrap_u, p.wrap_v);
        let lane = |i: i64, mode: WrapMode| (if mode == WrapMode::Clamp { i.clamp(-1, 1 << 30) } else { i }) as i32;
        let (iuf, ivf, iuc, ivc) = (uf >> w, vf >> w, uc >> w, vc >> w);
        let x = _mm256_setr_epi32(
            lane(iuf, mu),
            lane(iuf + 1, mu),
            lane(ivf, mv),
            lane(ivf + 1, mv),
            lane(iuc, mu),
            lane(iuc + 1, mu),
            lane(ivc, mv),
            lane(ivc + 1, mv),
        );
        let (lwf, lhf) = (p.log2_w.saturating_sub(d.fine), p.log2_h.saturating_sub(d.fine));
        let (lwc, lhc) = (p.log2_w.saturating_sub(d.coarse), p.log2_h.saturating_sub(d.coarse));
        let lw = _mm256_setr_epi32(
            lwf as i32, lwf as i32, lhf as i32, lhf as i32, lwc as i32, lwc as i32, lhc as i32, lhc as i32,
        );
        let one = _mm256_set1_epi32(1);
        let size = _mm256_sllv_epi32(one, lw);
        let top = _mm256_sub_epi32(size, one);
        let repeat = _mm256_and_si256(x, top);
        let top2 = _mm256_sub_epi32(_mm256_add_epi32(size, size), one);
        let m = _mm256_and_si256(x, top2);
        let mirror = _mm256_blendv_epi8(m, _mm256_sub_epi32(top2, m), _mm256_cmpgt_epi32(m, top));
        let clamp = _mm256_min_epi32(_mm256_max_epi32(x, _mm256_setzero_si256()), top);
        let is = |mode: WrapMode| {
            let (a, b) = (-((mu == mode) as i32), -((mv == mode) as i32));
            _mm256_setr_epi32(a, a, b, b, a, a, b, b)
        };
        let r =
            _mm256_blendv_epi8(_mm256_blendv_epi8(clamp, mirror, is(WrapMode::Mirror)), repeat, is(WrapMode::Repeat));
        let mut a = [0u32; 8];
        _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, r);
        let frac = |v: i64| (v as u64 & ((1u64 << w) - 1)) as u32;
        let q = [
            LevelQuad { iu: [a[0], a[1]], iv: [a[2], a[3]], alpha: frac(uf), beta: frac(vf) },
            LevelQuad { iu: [a[4], a[5]], iv: [a[6], a[7]], alpha: frac(uc), beta: frac(vc) },
        ];
        S5 { fine: d.fine, coarse: d.coarse, gamma: d.gamma, lod: d.lod, q, ir: [0, 0] }
    }

    /// [`crate::s6_with`] of a 2-D plane in the tiled or linear layout, `gf` and `gc` its
    /// fine and coarse levels' constants.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[inline(always)]
    pub(super) unsafe fn s6(cfg: &AddrConfig, p: &PlaneState, e: &S5, gf: &LevelGeom, gc: &LevelGeom) -> AddrOut {
        let (qf, qc) = (&e.q[0], &e.q[1]);
        // Each half one level: `[iu0, iu1, iv0, iv1]`, `[du, dv, wm, hm]`, `[lw, lh]` (C
        // layouts, asserted in the crate).
        let two = |f: *const u32, c: *const u32| _mm256_loadu2_m128i(c as *const __m128i, f as *const __m128i);
        let i = two(qf.iu.as_ptr(), qc.iu.as_ptr());
        let g = two(&gf.du, &gc.du);
        let d = _mm256_permutevar8x32_epi32(g, _mm256_setr_epi32(0, 0, 1, 1, 4, 4, 5, 5));
        let m = _mm256_permutevar8x32_epi32(g, _mm256_setr_epi32(2, 2, 3, 3, 6, 6, 7, 7));
        let wh = _mm256_set_m128i(
            _mm_loadl_epi64(&gc.lw as *const u32 as *const __m128i),
            _mm_loadl_epi64(&gf.lw as *const u32 as *const __m128i),
        );
        // The v parts' row pitch `lw`, 0 in the u lanes.
        let lw = _mm256_and_si256(
            _mm256_permutevar8x32_epi32(wh, _mm256_setr_epi32(0, 0, 0, 0, 4, 4, 4, 4)),
            _mm256_setr_epi32(0, 0, -1, -1, 0, 0, -1, -1),
        );
        let sv = _mm256_and_si256(_mm256_sub_epi32(i, d), m);
        let off = if p.layout == Layout::Tiled {
            let t = cfg.tile_bits;
            let tv = _mm256_set1_epi32(t as i32);
            // u: `((s >> t) << 2t) + (s & tm)`; v: `((s >> t) << (lw - t + 2t)) + ((s & tm) << t)`,
            // `lw - t` saturated at 0.
            let hi = _mm256_add_epi32(
                _mm256_max_epi32(_mm256_sub_epi32(lw, tv), _mm256_setzero_si256()),
                _mm256_set1_epi32(2 * t as i32),
            );
            let lo = _mm256_setr_epi32(0, 0, t as i32, t as i32, 0, 0, t as i32, t as i32);
            let tm = _mm256_set1_epi32(((1u32 << t) - 1) as i32);
            _mm256_add_epi32(
                _mm256_sllv_epi32(_mm256_srlv_epi32(sv, tv), hi),
                _mm256_sllv_epi32(_mm256_and_si256(sv, tm), lo),
            )
        } else {
            // Linear: u as it is, v times the row pitch.
            _mm256_sllv_epi32(sv, lw)
        };
        // `[u0 + v0, u1 + v0, u0 + v1, u1 + v1]` per level, plus its base.
        let u = _mm256_shuffle_epi32(off, 0b01_00_01_00);
        let v = _mm256_shuffle_epi32(off, 0b11_11_10_10);
        let base = _mm256_set_m128i(_mm_set1_epi32(gc.base as i32), _mm_set1_epi32(gf.base as i32));
        let am = _mm256_set1_epi32((((1u64 << cfg.addr_bits) - 1) as u32) as i32);
        let mut addr = [0u32; 8];
        _mm256_storeu_si256(
            addr.as_mut_ptr() as *mut __m256i,
            _mm256_and_si256(_mm256_add_epi32(_mm256_add_epi32(u, v), base), am),
        );
        s6_out(p, e, addr)
    }
}
