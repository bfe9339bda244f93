//! A small NIfTI-1 reader: enough for single-file `.nii` / `.nii.gz` scalar volumes such as
//! the MRI series `tools/fetch_volumes.sh` fetches, and an error naming the file for
//! anything else (never a panic: the input is someone else's file).
//!
//! What it reads of the 348-byte header (offsets in bytes):
//! - `sizeof_hdr` (i32 at 0) must be 348; it is also how the byte order is found (the
//!   format has no byte-order field: a reader tries both);
//! - `dim[0..8]` (i16 at 40): `dim[0]` the number of dimensions (1..=7), `dim[1..=3]` the
//!   sides. A 4-D (or higher) file is a series of 3-D volumes; the **first** volume
//!   (time point 0 and index 0 of every higher dimension) is returned, the others are
//!   not read at all;
//! - `datatype` (i16 at 70): 2 uint8, 4 int16, 8 int32, 16 float32, 512 uint16; `bitpix`
//!   (i16 at 72) must agree with it;
//! - `vox_offset` (f32 at 108): where the voxels start in the `.nii`;
//! - `scl_slope`, `scl_inter` (f32 at 112, 116): the stored values are scaled,
//!   `slope * v + inter`, when the slope is non-zero and finite (the standard says a zero
//!   slope means "no scaling");
//! - `magic` (at 344): `n+1\0` (a single file). `ni1\0`, the `.hdr`/`.img` pair, is refused
//!   with a clear error rather than half-supported.
//!
//! The volume's values are mapped to 8 bits by a window over their own range
//! ([`window_to_u8`]), including uint8 data: a scalar volume's meaning is in its
//! classification table, and a full-range window gives the table all 256 entries.

use std::io::Read;
use std::path::Path;

use crate::volume::{file_err, ClassTable, Volume, VolumeError, MAX_SIDE};

/// Maps `values` linearly onto 0..=255, `min` to 0 and `max` to 255:
/// `round_half_up((v - min) * 255 / (max - min))`, all 0 when `max == min` (a constant
/// volume has no contrast to keep). For integer data (any i32/u16 range) the result is
/// the exactly rounded quotient: the f64 product is exact and the division's error is far
/// below the distance from a non-tie to a tie.
///
/// The caller rejects non-finite values first (NaN would make the window meaningless).
pub(crate) fn window_to_u8(values: &[f64]) -> Vec<u8> {
    let (min, max) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if values.is_empty() || max <= min {
        return vec![0; values.len()];
    }
    let range = max - min;
    values.iter().map(|&v| ((v - min) * 255.0 / range + 0.5).floor().clamp(0.0, 255.0) as u8).collect()
}

/// The error for a non-finite value, naming what the caller will prefix with the file.
pub(crate) fn check_finite(values: &[f64]) -> Result<(), String> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!("value {i} is {} (NaN and infinities have no place on an 8-bit window)", values[i])),
        None => Ok(()),
    }
}

/// The stored voxel types this reader knows, by NIfTI datatype code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DataType {
    U8,
    I16,
    I32,
    F32,
    U16,
}

impl DataType {
    fn from_code(code: i16) -> Option<DataType> {
        Some(match code {
            2 => DataType::U8,
            4 => DataType::I16,
            8 => DataType::I32,
            16 => DataType::F32,
            512 => DataType::U16,
            _ => return None,
        })
    }

    fn bytes(self) -> usize {
        match self {
            DataType::U8 => 1,
            DataType::I16 | DataType::U16 => 2,
            DataType::I32 | DataType::F32 => 4,
        }
    }
}

/// The fields of the header this reader uses.
#[derive(Debug)]
struct Header {
    big_endian: bool,
    dims: [u32; 3],
    datatype: DataType,
    vox_offset: u64,
    /// `(slope, inter)` when scaling applies.
    scale: Option<(f64, f64)>,
}

fn parse_header(h: &[u8; 348]) -> Result<Header, String> {
    let le = i32::from_le_bytes([h[0], h[1], h[2], h[3]]);
    let be = i32::from_be_bytes([h[0], h[1], h[2], h[3]]);
    let big_endian = match (le, be) {
        (348, _) => false,
        (_, 348) => true,
        (540, _) | (_, 540) => return Err("a NIfTI-2 file (sizeof_hdr 540); only NIfTI-1 is supported".into()),
        _ => return Err(format!("not a NIfTI-1 file (sizeof_hdr is {le}, must be 348)")),
    };
    let i16_at = |o: usize| {
        let b = [h[o], h[o + 1]];
        if big_endian {
            i16::from_be_bytes(b)
        } else {
            i16::from_le_bytes(b)
        }
    };
    let f32_at = |o: usize| {
        let b = [h[o], h[o + 1], h[o + 2], h[o + 3]];
        if big_endian {
            f32::from_be_bytes(b)
        } else {
            f32::from_le_bytes(b)
        }
    };
    match &h[344..348] {
        b"n+1\0" => {}
        b"ni1\0" => {
            return Err(
                "a NIfTI-1 header/image pair (magic ni1, .hdr + .img); only single-file .nii is supported".into()
            )
        }
        m => return Err(format!("bad magic {:?} at byte 344 (a .nii has \"n+1\\0\")", String::from_utf8_lossy(m))),
    }
    let dim: [i16; 8] = std::array::from_fn(|k| i16_at(40 + 2 * k));
    let ndim = dim[0];
    if !(1..=7).contains(&ndim) {
        return Err(format!("bad dims: dim[0] is {ndim}, must be 1..=7"));
    }
    for (k, &d) in dim.iter().enumerate().take(ndim as usize + 1).skip(1) {
        if d < 1 {
            return Err(format!("bad dims: dim[{k}] is {d}, must be at least 1"));
        }
    }
    let dims: [u32; 3] = std::array::from_fn(|k| if k < ndim as usize { dim[k + 1] as u32 } else { 1 });
    for (k, &n) in dims.iter().enumerate() {
        if n > MAX_SIDE {
            return Err(format!(
                "axis {} is {n} voxels, more than {MAX_SIDE} (the volume is not cropped)",
                ["x", "y", "z"][k]
            ));
        }
    }
    let code = i16_at(70);
    let datatype = DataType::from_code(code).ok_or_else(|| {
        format!("datatype {code} is not supported (2 uint8, 4 int16, 8 int32, 16 float32, 512 uint16 are)")
    })?;
    let bitpix = i16_at(72);
    if bitpix as usize != 8 * datatype.bytes() {
        return Err(format!("bitpix {bitpix} does not match datatype {code} ({} bits)", 8 * datatype.bytes()));
    }
    let off = f32_at(108);
    if !(off.is_finite() && off >= 348.0 && off.fract() == 0.0 && off < (1u64 << 31) as f32) {
        return Err(format!("bad vox_offset {off} (must be a whole number of bytes from 348 on)"));
    }
    let (slope, inter) = (f32_at(112), f32_at(116));
    let scale = if slope != 0.0 && slope.is_finite() {
        if !inter.is_finite() {
            return Err(format!("scl_inter is {inter} while scl_slope is {slope}"));
        }
        Some((f64::from(slope), f64::from(inter)))
    } else {
        None
    };
    Ok(Header { big_endian, dims, datatype, vox_offset: off as u64, scale })
}

/// The stored bytes of `n` voxels as f64, scaled.
fn decode(bytes: &[u8], h: &Header) -> Vec<f64> {
    let w = h.datatype.bytes();
    let be = h.big_endian;
    let word = |c: &[u8]| -> f64 {
        macro_rules! num {
            ($t:ty) => {{
                let a = c.try_into().expect("chunk of the type's size");
                f64::from(if be { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) })
            }};
        }
        match h.datatype {
            DataType::U8 => f64::from(c[0]),
            DataType::I16 => num!(i16),
            DataType::U16 => num!(u16),
            DataType::I32 => num!(i32),
            DataType::F32 => num!(f32),
        }
    };
    let raw = bytes.chunks_exact(w).map(word);
    match h.scale {
        Some((slope, inter)) => raw.map(|v| slope * v + inter).collect(),
        None => raw.collect(),
    }
}

/// An I/O error with the file's name and what was being read; a short read is
/// "truncated", anything else (a corrupt gzip stream) says what the decoder said.
fn io_err(path: &Path, what: &str, e: std::io::Error) -> VolumeError {
    match e.kind() {
        std::io::ErrorKind::UnexpectedEof => file_err(path, format!("truncated: the file ends inside the {what}")),
        _ => file_err(path, format!("reading the {what}: {e}")),
    }
}

/// Reads the first 3-D volume of a `.nii` or `.nii.gz` (gzip is recognised by its magic
/// bytes, not the name) as an 8-bit scalar volume with the grey table (the window of
/// [`window_to_u8`] over that volume's scaled values).
///
/// Only the header and the first volume are read (and, for gzip, decompressed): the
/// other volumes of a series cost nothing.
pub fn read(path: &Path) -> Result<Volume, VolumeError> {
    let file = std::fs::File::open(path).map_err(|e| file_err(path, format!("cannot open: {e}")))?;
    let mut file = std::io::BufReader::new(file);
    let mut magic = [0u8; 2];
    file.read_exact(&mut magic).map_err(|e| io_err(path, "header", e))?;
    let rest = std::io::Read::chain(&magic[..], file);
    let mut r: Box<dyn Read> =
        if magic == [0x1f, 0x8b] { Box::new(flate2::read::MultiGzDecoder::new(rest)) } else { Box::new(rest) };
    let mut hbuf = [0u8; 348];
    r.read_exact(&mut hbuf).map_err(|e| io_err(path, "348-byte header", e))?;
    let h = parse_header(&hbuf).map_err(|m| file_err(path, m))?;
    // Skip the extensions between the header and the voxels.
    let skip = h.vox_offset - 348;
    let skipped = std::io::copy(&mut (&mut r).take(skip), &mut std::io::sink())
        .map_err(|e| io_err(path, "header extensions", e))?;
    if skipped < skip {
        return Err(file_err(path, format!("truncated: the file ends before vox_offset {}", h.vox_offset)));
    }
    // Read what arrives rather than allocate what the header claims: a truncated or
    // forged header then costs the file's size, not 512 MiB.
    let need = h.dims.iter().map(|&d| d as u64).product::<u64>() * h.datatype.bytes() as u64;
    let mut data = Vec::new();
    (&mut r).take(need).read_to_end(&mut data).map_err(|e| io_err(path, "voxel data", e))?;
    if (data.len() as u64) < need {
        return Err(file_err(
            path,
            format!(
                "truncated: {} bytes of voxel data from offset {}, the header needs {need}",
                data.len(),
                h.vox_offset
            ),
        ));
    }
    let values = decode(&data, &h);
    check_finite(&values).map_err(|m| file_err(path, m))?;
    let bytes = window_to_u8(&values);
    Volume::new_scalar(h.dims, &bytes, ClassTable::grey()).map_err(|e| file_err(path, e.to_string()))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::io::Write;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU32, Ordering};

    /// A fresh directory under the system temp dir, unique per process and call, so that
    /// parallel test runs never collide.
    pub(crate) fn temp_dir(tag: &str) -> PathBuf {
        static N: AtomicU32 = AtomicU32::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("tex_volume_test_{}_{tag}_{n}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create temp dir");
        dir
    }

    /// The repository root (where `tools/` and `data/` are).
    pub(crate) fn repo_root() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// `data/volumes/<name>`, fetched if missing ([`crate::data::fetched`]).
    pub(crate) fn fetched(name: &str) -> PathBuf {
        crate::data::fetched(&repo_root(), name).unwrap_or_else(|e| panic!("{e}"))
    }

    /// A header for `dims` (dim[0] = dims.len()), little or big endian.
    struct Hdr {
        dims: Vec<i16>,
        datatype: i16,
        bitpix: i16,
        vox_offset: f32,
        slope: f32,
        inter: f32,
        magic: [u8; 4],
        big: bool,
    }

    impl Hdr {
        fn new(dims: &[i16], datatype: i16, bitpix: i16) -> Hdr {
            Hdr {
                dims: dims.to_vec(),
                datatype,
                bitpix,
                vox_offset: 352.0,
                slope: 0.0,
                inter: 0.0,
                magic: *b"n+1\0",
                big: false,
            }
        }

        /// The 352 bytes up to the default vox_offset (header and empty extension flag).
        fn bytes(&self) -> Vec<u8> {
            let mut h = vec![0u8; 352];
            let big = self.big;
            let put = |h: &mut Vec<u8>, o: usize, b: &[u8]| h[o..o + b.len()].copy_from_slice(b);
            let i32b = |v: i32| if big { v.to_be_bytes() } else { v.to_le_bytes() };
            let i16b = |v: i16| if big { v.to_be_bytes() } else { v.to_le_bytes() };
            let f32b = |v: f32| if big { v.to_be_bytes() } else { v.to_le_bytes() };
            put(&mut h, 0, &i32b(348));
            put(&mut h, 40, &i16b(self.dims.len() as i16));
            for (k, &d) in self.dims.iter().enumerate() {
                put(&mut h, 42 + 2 * k, &i16b(d));
            }
            put(&mut h, 70, &i16b(self.datatype));
            put(&mut h, 72, &i16b(self.bitpix));
            put(&mut h, 108, &f32b(self.vox_offset));
            put(&mut h, 112, &f32b(self.slope));
            put(&mut h, 116, &f32b(self.inter));
            put(&mut h, 344, &self.magic);
            h
        }
    }

    fn write(dir: &Path, name: &str, bytes: &[u8], gz: bool) -> PathBuf {
        let path = dir.join(name);
        let mut f = std::fs::File::create(&path).unwrap();
        if gz {
            let mut e = flate2::write::GzEncoder::new(f, flate2::Compression::default());
            e.write_all(bytes).unwrap();
            e.finish().unwrap();
        } else {
            f.write_all(bytes).unwrap();
        }
        path
    }

    fn all_scalars(v: &Volume) -> Vec<u8> {
        let [nx, ny, nz] = v.dims();
        let mut out = Vec::new();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    out.push(v.scalar_at(x, y, z).unwrap());
                }
            }
        }
        out
    }

    #[test]
    fn the_window_maps_the_range_onto_0_255_rounding_half_up() {
        assert_eq!(window_to_u8(&[-10.0, 0.0, 10.0]), [0, 128, 255]); // 127.5 rounds up
        assert_eq!(window_to_u8(&[0.0, 1.0, 2.0, 3.0]), [0, 85, 170, 255]);
        assert_eq!(window_to_u8(&[7.0, 7.0]), [0, 0]);
        assert_eq!(window_to_u8(&[]), Vec::<u8>::new());
        assert_eq!(window_to_u8(&[0.0, 1.0, 510.0]), [0, 1, 255]); // 0.5 -> 1
        assert!(check_finite(&[1.0, f64::NAN]).unwrap_err().contains("value 1 is NaN"));
    }

    #[test]
    fn reads_uint8_nii_and_nii_gz_the_same() {
        let dir = temp_dir("nifti_u8");
        let values: Vec<u8> = (0..24).map(|i| if i == 5 { 255 } else { i as u8 * 3 }).collect();
        let mut bytes = Hdr::new(&[2, 3, 4], 2, 8).bytes();
        bytes.extend(&values);
        for gz in [false, true] {
            let path = write(&dir, if gz { "u8.nii.gz" } else { "u8.nii" }, &bytes, gz);
            let v = read(&path).unwrap();
            assert_eq!((v.dims(), v.sides()), ([2, 3, 4], [2, 4, 4]));
            // 0..=255 is already the full window: the values are unchanged.
            assert_eq!(all_scalars(&v), values, "gz = {gz}");
            assert_eq!(v.scalar_at(1, 3, 0), Some(0)); // padding
        }
        // A 1-D file is a row of voxels.
        let mut bytes = Hdr::new(&[3], 2, 8).bytes();
        bytes.extend([10, 20, 30]);
        let v = read(&write(&dir, "row.nii", &bytes, false)).unwrap();
        assert_eq!((v.dims(), all_scalars(&v)), ([3, 1, 1], vec![0, 128, 255]));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn reads_int16_both_endiannesses_scaled_and_only_the_first_volume() {
        let dir = temp_dir("nifti_i16");
        let vol0: [i16; 8] = [-100, 0, 100, 155, -100, -100, 50, 0];
        let vol1 = [i16::MAX; 8]; // second time point: must not widen the window
        for big in [false, true] {
            for gz in [false, true] {
                let mut h = Hdr::new(&[2, 2, 2, 2], 4, 16);
                h.big = big;
                let mut bytes = h.bytes();
                for v in vol0.iter().chain(&vol1) {
                    bytes.extend(if big { v.to_be_bytes() } else { v.to_le_bytes() });
                }
                let path = write(&dir, &format!("i16_{big}_{gz}.nii{}", if gz { ".gz" } else { "" }), &bytes, gz);
                let v = read(&path).unwrap();
                assert_eq!(v.dims(), [2, 2, 2]);
                // (v + 100) * 255 / 255
                assert_eq!(all_scalars(&v), [0, 100, 200, 255, 0, 0, 150, 100], "big = {big}, gz = {gz}");
            }
        }
        // A negative slope turns the window round; the offset moves nothing.
        let mut h = Hdr::new(&[2, 2, 2], 4, 16);
        h.slope = -2.0;
        h.inter = 1000.0;
        let mut bytes = h.bytes();
        vol0.iter().for_each(|v| bytes.extend(v.to_le_bytes()));
        let v = read(&write(&dir, "scaled.nii", &bytes, false)).unwrap();
        assert_eq!(all_scalars(&v), [255, 155, 55, 0, 255, 255, 105, 155]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn reads_the_other_types_and_skips_extensions() {
        let dir = temp_dir("nifti_types");
        let cases: [(i16, i16, Vec<u8>); 3] = [
            (8, 32, [-5i32, 5, 0].iter().flat_map(|v| v.to_le_bytes()).collect()),
            (512, 16, [1000u16, 2000, 1500].iter().flat_map(|v| v.to_le_bytes()).collect()),
            (16, 32, [-0.5f32, 0.5, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect()),
        ];
        for (code, bitpix, data) in cases {
            let mut h = Hdr::new(&[3, 1, 1], code, bitpix);
            h.vox_offset = 368.0;
            let mut bytes = h.bytes();
            bytes.extend([0xEE; 16]); // an extension's bytes, to be skipped
            bytes.extend(&data);
            let v = read(&write(&dir, &format!("t{code}.nii"), &bytes, false)).unwrap();
            assert_eq!(all_scalars(&v), [0, 255, 128], "datatype {code}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn malformed_files_are_one_line_errors_naming_the_file() {
        let dir = temp_dir("nifti_bad");
        let good = {
            let mut b = Hdr::new(&[2, 2, 2], 2, 8).bytes();
            b.extend([1u8; 8]);
            b
        };
        let check = |name: &str, bytes: &[u8], gz: bool, want: &str| {
            let path = write(&dir, name, bytes, gz);
            let e = read(&path).unwrap_err().to_string();
            assert!(e.contains(name) && e.contains(want) && !e.contains('\n'), "{name}: {e}");
        };
        check("empty.nii", &[], false, "truncated");
        check("short_header.nii", &good[..200], false, "truncated");
        check("short_header.nii.gz", &good[..200], true, "truncated");
        check("short_data.nii", &good[..good.len() - 1], false, "truncated");
        check("short_data.nii.gz", &good[..good.len() - 1], true, "truncated");
        check("not_gzip.nii.gz", &[0x1f, 0x8b, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9], false, "reading the 348-byte header");
        let mut b = good.clone();
        b[0] = 0;
        check("sizeof.nii", &b, false, "sizeof_hdr");
        let mut b = good.clone();
        b[344..348].copy_from_slice(b"abc\0");
        check("magic.nii", &b, false, "bad magic");
        b[344..348].copy_from_slice(b"ni1\0");
        check("pair.nii", &b, false, "ni1");
        let hdr_case = |f: &dyn Fn(&mut Hdr)| {
            let mut h = Hdr::new(&[2, 2, 2], 2, 8);
            f(&mut h);
            let mut b = h.bytes();
            b.extend([1u8; 8]);
            b
        };
        check("dim0.nii", &hdr_case(&|h| h.dims = vec![]), false, "dim[0] is 0");
        check("dim8.nii", &hdr_case(&|h| h.dims = vec![1; 8]), false, "dim[0] is 8");
        check("dimneg.nii", &hdr_case(&|h| h.dims = vec![2, -2, 2]), false, "dim[2] is -2");
        check("dimbig.nii", &hdr_case(&|h| h.dims = vec![2, 600, 2]), false, "axis y is 600 voxels");
        check("type.nii", &hdr_case(&|h| h.datatype = 64), false, "datatype 64");
        check("bitpix.nii", &hdr_case(&|h| h.bitpix = 16), false, "bitpix 16");
        check("offset.nii", &hdr_case(&|h| h.vox_offset = 100.0), false, "vox_offset");
        check("offset_nan.nii", &hdr_case(&|h| h.vox_offset = f32::NAN), false, "vox_offset");
        check("far_offset.nii", &hdr_case(&|h| h.vox_offset = 4000.0), false, "before vox_offset 4000");
        check("inter.nii", &hdr_case(&|h| (h.slope, h.inter) = (1.0, f32::INFINITY)), false, "scl_inter");
        let mut b = Hdr::new(&[2, 1, 1], 16, 32).bytes();
        b.extend(1.0f32.to_le_bytes());
        b.extend(f32::NAN.to_le_bytes());
        check("nan.nii", &b, false, "value 1 is NaN");
        let e = read(&dir.join("absent.nii")).unwrap_err().to_string();
        assert!(e.contains("absent.nii") && e.contains("cannot open"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn never_panics_on_mangled_headers() {
        // Every single-byte corruption of the header (and every truncation) gives a volume
        // or an error, never a panic.
        let dir = temp_dir("nifti_fuzz");
        let mut good = Hdr::new(&[2, 2, 2], 4, 16).bytes();
        good.extend([7u8; 16]);
        let path = dir.join("f.nii");
        for i in 0..352 {
            for x in [0x00, 0x80, 0xff] {
                let mut b = good.clone();
                b[i] ^= x | 1;
                std::fs::write(&path, &b).unwrap();
                let _ = read(&path);
            }
        }
        for len in 0..good.len() {
            std::fs::write(&path, &good[..len]).unwrap();
            assert!(read(&path).is_err(), "truncated to {len}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn reads_the_fetched_example4d() {
        let path = fetched("example4d.nii.gz");
        let t = std::time::Instant::now();
        let v = read(&path).unwrap();
        let elapsed = t.elapsed();
        assert_eq!(v.dims(), [128, 96, 24]);
        assert_eq!(v.sides(), [128, 128, 32]);
        let s = all_scalars(&v);
        // A real MRI series: the window spans 0..=255 and most voxels are neither.
        assert_eq!((s.iter().min(), s.iter().max()), (Some(&0), Some(&255)));
        let mid = s.iter().filter(|&&x| x > 0 && x < 255).count();
        assert!(mid > s.len() / 4, "{mid} of {} voxels between the extremes", s.len());
        eprintln!("example4d.nii.gz read in {elapsed:?}");
    }
}
