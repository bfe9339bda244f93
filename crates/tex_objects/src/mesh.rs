//! Triangle meshes: a reader for legacy VTK POLYDATA files and the nearest ray hit, so a
//! real textured object (the pyvista globe of `tools/fetch_volumes.sh`) can be compared
//! with the analytic objects and the spherical mapping (docs/ARCHITECTURE.md 17.7).
//!
//! # What is read
//! - Header: `# vtk DataFile Version x.y`, a title line, `ASCII` or `BINARY` (legacy
//!   binary is big-endian by definition), `DATASET POLYDATA` (other datasets are refused).
//! - `POINTS n type`: any numeric type (in practice `float` or `double`); every
//!   coordinate must be finite.
//! - `POLYGONS`: triangles are kept as they are; a polygon of more than three points is
//!   fan-triangulated from its first point (right for the convex, planar polygons VTK
//!   writers produce, not for concave ones), fewer than three is an error.
//!   `TRIANGLE_STRIPS` become triangles in strip order; `VERTICES` and `LINES` are read
//!   and dropped. Versions before 5 give each cell as `count id...` with the total size
//!   declared and checked; 5.x gives `OFFSETS` and `CONNECTIVITY` arrays, checked for
//!   `0`, monotone and ending at the connectivity's size.
//! - `POINT_DATA n` (`n` must be the point count): the first `TEXTURE_COORDINATES name dim
//!   type` with `dim` 2 or 3 gives `(s, t)` per point (the third component, if any, is
//!   dropped), each finite. Every other attribute (`SCALARS` with its `LOOKUP_TABLE`,
//!   `COLOR_SCALARS`, `LOOKUP_TABLE`, `VECTORS`, `NORMALS`, `TENSORS`, `TENSORS6`,
//!   `GLOBAL_IDS`, `PEDIGREE_IDS`, further `TEXTURE_COORDINATES`, `FIELD` arrays),
//!   `CELL_DATA`'s attributes, a dataset-level `FIELD`, and `METADATA` blocks (ended by an
//!   empty line) are skipped by their declared sizes.
//!
//! # Errors, not panics
//! Every malformed input is an error that says what is wrong, and [`read`] adds the file:
//! a truncated file, a count that does not match its data (a number where a keyword
//! should be, a declared size the cells do not add up to), an index outside the points,
//! a non-finite coordinate, a declared count too large for the bytes left (checked before
//! anything is allocated, so a corrupt count cannot exhaust memory).
//!
//! # Ray intersection
//! [`Mesh::intersect`] tests every triangle (Moller-Trumbore, f64, both sides; a few
//! thousand triangles need no hierarchy at the sizes the tests render) and returns the
//! nearest hit in front of the ray's origin with its barycentrics and interpolated
//! texture coordinate. The parallel test is relative to the triangle's and the ray's
//! sizes, so a mesh in metres or in thousands of kilometres behaves the same.

use std::path::{Path, PathBuf};

use crate::quadric::dot;

/// A triangle mesh with optional per-point texture coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub points: Vec<[f64; 3]>,
    /// Indices into `points`, each checked to be in range.
    pub triangles: Vec<[usize; 3]>,
    /// `(s, t)` per point, as the file gives them (VTK's convention: `t = 0` is the
    /// image's bottom row).
    pub tcoords: Option<Vec<[f64; 2]>>,
    /// Polygons read (before fan triangulation), and how many of them had more than three
    /// points.
    pub polygons: usize,
    pub polygons_fanned: usize,
}

/// A file that could not be read as a mesh: which file, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct MeshError {
    pub path: PathBuf,
    pub problem: String,
}

/// Reads a legacy VTK POLYDATA file (see the module documentation for what is accepted).
pub fn read(path: &Path) -> Result<Mesh, MeshError> {
    let err = |problem: String| MeshError { path: path.to_path_buf(), problem };
    let buf = std::fs::read(path).map_err(|e| err(format!("cannot open: {e}")))?;
    parse(&buf).map_err(err)
}

/// A numeric type of the legacy format, by its name in the file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    U8,
    I8,
    U16,
    I16,
    U32,
    I32,
    U64,
    I64,
    F32,
    F64,
}

impl Ty {
    fn from_name(s: &str) -> Result<Ty, String> {
        // `long` is written as the C type's size, 8 bytes on every LP64 system VTK targets.
        Ok(match s.to_ascii_lowercase().as_str() {
            "unsigned_char" => Ty::U8,
            "char" => Ty::I8,
            "unsigned_short" => Ty::U16,
            "short" => Ty::I16,
            "unsigned_int" => Ty::U32,
            "int" => Ty::I32,
            "unsigned_long" | "vtktypeuint64" => Ty::U64,
            "long" | "vtktypeint64" => Ty::I64,
            "float" => Ty::F32,
            "double" => Ty::F64,
            _ => return Err(format!("data type '{s}' is not a numeric type this reader knows")),
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::U8 | Ty::I8 => 1,
            Ty::U16 | Ty::I16 => 2,
            Ty::U32 | Ty::I32 | Ty::F32 => 4,
            Ty::U64 | Ty::I64 | Ty::F64 => 8,
        }
    }

    /// A big-endian value of this type (`b` has exactly `size()` bytes).
    fn decode(self, b: &[u8]) -> f64 {
        let a8 = |b: &[u8]| {
            let mut a = [0u8; 8];
            a.copy_from_slice(b);
            a
        };
        let a4 = |b: &[u8]| {
            let mut a = [0u8; 4];
            a.copy_from_slice(b);
            a
        };
        match self {
            Ty::U8 => f64::from(b[0]),
            Ty::I8 => f64::from(b[0] as i8),
            Ty::U16 => f64::from(u16::from_be_bytes([b[0], b[1]])),
            Ty::I16 => f64::from(i16::from_be_bytes([b[0], b[1]])),
            Ty::U32 => f64::from(u32::from_be_bytes(a4(b))),
            Ty::I32 => f64::from(i32::from_be_bytes(a4(b))),
            Ty::U64 => u64::from_be_bytes(a8(b)) as f64,
            Ty::I64 => i64::from_be_bytes(a8(b)) as f64,
            Ty::F32 => f64::from(f32::from_be_bytes(a4(b))),
            Ty::F64 => f64::from_be_bytes(a8(b)),
        }
    }

    /// A 64-bit integer value (`b` has exactly `size()` bytes); `None` for a float type.
    fn decode_int(self, b: &[u8]) -> Option<i128> {
        let mut a = [0u8; 8];
        a[..b.len()].copy_from_slice(b);
        Some(match self {
            Ty::U8 => i128::from(b[0]),
            Ty::I8 => i128::from(b[0] as i8),
            Ty::U16 => i128::from(u16::from_be_bytes([b[0], b[1]])),
            Ty::I16 => i128::from(i16::from_be_bytes([b[0], b[1]])),
            Ty::U32 => i128::from(u32::from_be_bytes([b[0], b[1], b[2], b[3]])),
            Ty::I32 => i128::from(i32::from_be_bytes([b[0], b[1], b[2], b[3]])),
            Ty::U64 => i128::from(u64::from_be_bytes(a)),
            Ty::I64 => i128::from(i64::from_be_bytes(a)),
            Ty::F32 | Ty::F64 => return None,
        })
    }
}

/// A cursor over the file: keyword lines are text in both encodings; data is whitespace-
/// separated tokens (ASCII) or raw big-endian values right after the keyword's newline
/// (BINARY).
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    binary: bool,
}

impl<'a> Reader<'a> {
    /// The bytes up to the next newline (without it and without a `\r`), `None` at the end.
    fn raw_line(&mut self) -> Result<Option<&'a str>, String> {
        if self.pos >= self.buf.len() {
            return Ok(None);
        }
        let start = self.pos;
        let rest = &self.buf[start..];
        let n = rest.iter().position(|&c| c == b'\n').unwrap_or(rest.len());
        self.pos += (n + 1).min(rest.len());
        let line = &rest[..n];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        std::str::from_utf8(line)
            .map(Some)
            .map_err(|_| format!("a keyword line at byte {start} is not text (binary data where a keyword should be?)"))
    }

    /// The next non-empty line, trimmed; `None` at the end of the file.
    fn line(&mut self) -> Result<Option<&'a str>, String> {
        while self.pos < self.buf.len() && self.buf[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        Ok(self.raw_line()?.map(str::trim))
    }

    /// Fails unless `count` values of `ty` can still be in the file (before any allocation).
    fn check_room(&self, what: &str, count: usize, ty: Ty) -> Result<(), String> {
        let left = self.buf.len().saturating_sub(self.pos);
        // ASCII: every value takes at least one character and one separator (the last
        // separator may be the end of the file).
        let per = if self.binary { ty.size() } else { 2 };
        let need = count.checked_mul(per).ok_or_else(|| format!("{what}: a count of {count} is absurd"))?;
        if need > left + usize::from(!self.binary) {
            return Err(format!(
                "{what}: {count} values of {ty:?} declared, but only {left} bytes are left (truncated?)"
            ));
        }
        Ok(())
    }

    /// The next ASCII token.
    fn token(&mut self, what: &str) -> Result<&'a str, String> {
        while self.pos < self.buf.len() && self.buf[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.buf.len() && !self.buf[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(format!("{what}: the file ends before all values are read (truncated?)"));
        }
        std::str::from_utf8(&self.buf[start..self.pos]).map_err(|_| format!("{what}: a value is not text"))
    }

    /// The next `count` values of `ty` as f64.
    fn values(&mut self, what: &str, count: usize, ty: Ty) -> Result<Vec<f64>, String> {
        self.check_room(what, count, ty)?;
        let mut out = Vec::with_capacity(count);
        if self.binary {
            let n = count * ty.size();
            let bytes = &self.buf[self.pos..self.pos + n];
            self.pos += n;
            out.extend(bytes.chunks_exact(ty.size()).map(|b| ty.decode(b)));
        } else {
            for _ in 0..count {
                let t = self.token(what)?;
                let v: f64 = t.parse().map_err(|_| format!("{what}: expected a number, found '{}'", clip(t)))?;
                out.push(v);
            }
        }
        Ok(out)
    }

    /// The next `count` integer values of `ty` (a float type is an error).
    fn ints(&mut self, what: &str, count: usize, ty: Ty) -> Result<Vec<i128>, String> {
        self.check_room(what, count, ty)?;
        if matches!(ty, Ty::F32 | Ty::F64) {
            return Err(format!("{what}: indices must be an integer type, not {ty:?}"));
        }
        let mut out = Vec::with_capacity(count);
        if self.binary {
            let n = count * ty.size();
            let bytes = &self.buf[self.pos..self.pos + n];
            self.pos += n;
            out.extend(bytes.chunks_exact(ty.size()).filter_map(|b| ty.decode_int(b)));
        } else {
            for _ in 0..count {
                let t = self.token(what)?;
                let v: i128 = t.parse().map_err(|_| format!("{what}: expected an integer, found '{}'", clip(t)))?;
                out.push(v);
            }
        }
        Ok(out)
    }

    /// Skips `count` values of `ty`.
    fn skip(&mut self, what: &str, count: usize, ty: Ty) -> Result<(), String> {
        self.check_room(what, count, ty)?;
        if self.binary {
            self.pos += count * ty.size();
        } else {
            for _ in 0..count {
                let t = self.token(what)?;
                t.parse::<f64>().map_err(|_| format!("{what}: expected a number, found '{}'", clip(t)))?;
            }
        }
        Ok(())
    }

    /// Skips a `METADATA` block (its keyword already read): lines up to an empty one.
    fn skip_metadata(&mut self) -> Result<(), String> {
        loop {
            match self.raw_line()? {
                None => return Ok(()),
                Some(l) if l.trim().is_empty() => return Ok(()),
                Some(_) => {}
            }
        }
    }
}

/// A token shortened for an error message (binary garbage can be long).
fn clip(s: &str) -> String {
    if s.chars().count() > 24 {
        format!("{}...", s.chars().take(24).collect::<String>())
    } else {
        s.to_string()
    }
}

/// The whitespace-separated words of a keyword line, with the count checked.
fn words<'a>(line: &'a str, n: usize, form: &str) -> Result<Vec<&'a str>, String> {
    let w: Vec<&str> = line.split_whitespace().collect();
    if w.len() != n {
        return Err(format!("'{}' is not of the form '{form}'", clip(line)));
    }
    Ok(w)
}

fn count(s: &str, what: &str) -> Result<usize, String> {
    s.parse().map_err(|_| format!("{what}: '{}' is not a count", clip(s)))
}

/// Which data section the attributes belong to, and its count.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Section {
    Point(usize),
    Cell(usize),
}

/// Parses a legacy VTK POLYDATA file from its bytes (see the module documentation). The
/// error names the problem; [`read`] adds the file.
pub fn parse(buf: &[u8]) -> Result<Mesh, String> {
    let mut r = Reader { buf, pos: 0, binary: false };
    let head = r.raw_line()?.ok_or("the file is empty")?;
    let version = head
        .strip_prefix("# vtk DataFile Version ")
        .ok_or_else(|| format!("first line '{}' is not '# vtk DataFile Version x.y'", clip(head.trim())))?;
    let major: u32 = version
        .trim()
        .split('.')
        .next()
        .and_then(|m| m.parse().ok())
        .ok_or_else(|| format!("version '{}' is not x.y", clip(version.trim())))?;
    r.raw_line()?.ok_or("the file ends after its first line (no title)")?;
    let enc = r.line()?.ok_or("the file ends before ASCII or BINARY")?;
    r.binary = match enc.to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        _ => return Err(format!("third line '{}' is neither ASCII nor BINARY", clip(enc))),
    };
    let ds = r.line()?.ok_or("the file ends before DATASET")?;
    let w = words(ds, 2, "DATASET POLYDATA")?;
    if !w[0].eq_ignore_ascii_case("DATASET") {
        return Err(format!("expected 'DATASET POLYDATA', found '{}'", clip(ds)));
    }
    if !w[1].eq_ignore_ascii_case("POLYDATA") {
        return Err(format!("DATASET {} is not POLYDATA (only polygon meshes are read)", clip(w[1])));
    }

    let mut points: Option<Vec<[f64; 3]>> = None;
    // Cells as flat index lists; checked against the points at the end (a file may give
    // its cells first).
    let mut polys: Option<Vec<Vec<i128>>> = None;
    let mut strips: Option<Vec<Vec<i128>>> = None;
    let mut tcoords: Option<Vec<[f64; 2]>> = None;
    let mut point_data: Option<usize> = None;
    let mut section: Option<Section> = None;

    while let Some(line) = r.line()? {
        let key = line.split_whitespace().next().unwrap_or("").to_ascii_uppercase();
        match key.as_str() {
            "POINTS" => {
                let w = words(line, 3, "POINTS n type")?;
                if points.is_some() {
                    return Err("a second POINTS section".into());
                }
                let n = count(w[1], "POINTS")?;
                let ty = Ty::from_name(w[2]).map_err(|e| format!("POINTS: {e}"))?;
                let what = n.checked_mul(3).ok_or("POINTS: absurd count")?;
                let v = r.values("POINTS", what, ty)?;
                let mut p = Vec::with_capacity(n);
                for (i, c) in v.chunks_exact(3).enumerate() {
                    if !c.iter().all(|x| x.is_finite()) {
                        return Err(format!("POINTS: point {i} is ({}, {}, {}), not finite", c[0], c[1], c[2]));
                    }
                    p.push([c[0], c[1], c[2]]);
                }
                points = Some(p);
            }
            "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" => {
                let w = words(line, 3, &format!("{key} n size"))?;
                let (a, b) = (count(w[1], &key)?, count(w[2], &key)?);
                let cells = if major >= 5 { cells_v5(&mut r, &key, a, b)? } else { cells_legacy(&mut r, &key, a, b)? };
                let slot = match key.as_str() {
                    "POLYGONS" => &mut polys,
                    "TRIANGLE_STRIPS" => &mut strips,
                    _ => continue,
                };
                if slot.is_some() {
                    return Err(format!("a second {key} section"));
                }
                *slot = Some(cells);
            }
            "POINT_DATA" | "CELL_DATA" => {
                let w = words(line, 2, &format!("{key} n"))?;
                let n = count(w[1], &key)?;
                if key == "POINT_DATA" {
                    if point_data.is_some() {
                        return Err("a second POINT_DATA section".into());
                    }
                    // Checked here too (not only at the end) so the message is the count's, not
                    // that of the first attribute reading the wrong number of values.
                    if let Some(p) = points.as_ref().filter(|p| p.len() != n) {
                        return Err(format!("POINT_DATA {n} does not match the {} points", p.len()));
                    }
                    point_data = Some(n);
                    section = Some(Section::Point(n));
                } else {
                    section = Some(Section::Cell(n));
                }
            }
            "METADATA" => r.skip_metadata()?,
            "FIELD" => {
                // Allowed at dataset level (FieldData: tuples of any count) and in a section.
                skip_field(&mut r, line)?;
            }
            _ => {
                let Some(sec) = section else {
                    return Err(format!("unexpected '{}' (not a POLYDATA keyword)", clip(line)));
                };
                let n = match sec {
                    Section::Point(n) | Section::Cell(n) => n,
                };
                let want_tc = key == "TEXTURE_COORDINATES" && sec == Section::Point(n) && tcoords.is_none();
                if want_tc {
                    tcoords = Some(read_tcoords(&mut r, line, n)?);
                } else {
                    skip_attribute(&mut r, &key, line, n)?;
                }
            }
        }
    }

    let points = points.unwrap_or_default();
    let np = points.len();
    if let Some(n) = point_data {
        if n != np {
            return Err(format!("POINT_DATA {n} does not match the {np} points"));
        }
    }
    let index = |cell: usize, what: &str, id: i128| -> Result<usize, String> {
        usize::try_from(id).ok().filter(|&i| i < np).ok_or_else(|| {
            format!("{what} cell {cell} refers to point {id}, outside the {np} points (0..{})", np.saturating_sub(1))
        })
    };
    let mut triangles = Vec::new();
    let mut polygons_fanned = 0;
    let polys = polys.unwrap_or_default();
    for (c, cell) in polys.iter().enumerate() {
        if cell.len() < 3 {
            return Err(format!("POLYGONS cell {c} has {} points; a polygon needs 3 or more", cell.len()));
        }
        let ids = cell.iter().map(|&i| index(c, "POLYGONS", i)).collect::<Result<Vec<_>, _>>()?;
        if ids.len() > 3 {
            polygons_fanned += 1;
        }
        for k in 1..ids.len() - 1 {
            triangles.push([ids[0], ids[k], ids[k + 1]]);
        }
    }
    for (c, cell) in strips.unwrap_or_default().iter().enumerate() {
        if cell.len() < 3 {
            return Err(format!("TRIANGLE_STRIPS cell {c} has {} points; a strip needs 3 or more", cell.len()));
        }
        let ids = cell.iter().map(|&i| index(c, "TRIANGLE_STRIPS", i)).collect::<Result<Vec<_>, _>>()?;
        for k in 0..ids.len() - 2 {
            // Every other triangle of a strip is reversed to keep one orientation.
            let t = if k % 2 == 0 { [ids[k], ids[k + 1], ids[k + 2]] } else { [ids[k + 1], ids[k], ids[k + 2]] };
            triangles.push(t);
        }
    }
    Ok(Mesh { points, triangles, tcoords, polygons: polys.len(), polygons_fanned })
}

/// Cells before version 5: `n` cells in `size` integers, each `count id...`.
fn cells_legacy(r: &mut Reader, key: &str, n: usize, size: usize) -> Result<Vec<Vec<i128>>, String> {
    let v = r.ints(key, size, Ty::I32)?;
    let mut cells = Vec::with_capacity(n.min(size));
    let mut at = 0usize;
    for c in 0..n {
        let k = *v
            .get(at)
            .ok_or_else(|| format!("{key}: {n} cells declared in {size} integers, but cell {c} starts past them"))?;
        let k = usize::try_from(k).map_err(|_| format!("{key}: cell {c} has a negative point count {k}"))?;
        let end = at
            .checked_add(1 + k.min(size))
            .filter(|&e| e <= size)
            .ok_or_else(|| format!("{key}: cell {c} of {k} points runs past the declared size {size}"))?;
        cells.push(v[at + 1..end].to_vec());
        at = end;
    }
    if at != size {
        return Err(format!("{key}: {n} cells take {at} integers, but the declared size is {size}"));
    }
    Ok(cells)
}

/// Cells from version 5: `OFFSETS type` (`n_off` values, one more than the cells) and
/// `CONNECTIVITY type` (`n_conn` values).
fn cells_v5(r: &mut Reader, key: &str, n_off: usize, n_conn: usize) -> Result<Vec<Vec<i128>>, String> {
    let mut array = |name: &str, n: usize| -> Result<Vec<i128>, String> {
        let l = r.line()?.ok_or_else(|| format!("{key}: the file ends before {name}"))?;
        let w = words(l, 2, &format!("{name} type"))?;
        if !w[0].eq_ignore_ascii_case(name) {
            return Err(format!("{key}: expected '{name} type', found '{}'", clip(l)));
        }
        let ty = Ty::from_name(w[1]).map_err(|e| format!("{key} {name}: {e}"))?;
        r.ints(&format!("{key} {name}"), n, ty)
    };
    let off = array("OFFSETS", n_off)?;
    let conn = array("CONNECTIVITY", n_conn)?;
    if n_off == 0 {
        return if n_conn == 0 { Ok(Vec::new()) } else { Err(format!("{key}: no offsets for {n_conn} indices")) };
    }
    if off[0] != 0 || off[n_off - 1] != n_conn as i128 {
        return Err(format!(
            "{key}: offsets run from {} to {}, not from 0 to the connectivity's {n_conn}",
            off[0],
            off[n_off - 1]
        ));
    }
    let mut cells = Vec::with_capacity(n_off - 1);
    for c in 0..n_off - 1 {
        let (a, b) = (off[c], off[c + 1]);
        if b < a || b > n_conn as i128 {
            return Err(format!("{key}: offset {} ({b}) is not in {a}..={n_conn} (offsets must not decrease)", c + 1));
        }
        // 0 <= a <= b <= n_conn: offset c passed this test as b (or is offset 0).
        cells.push(conn[a as usize..b as usize].to_vec());
    }
    Ok(cells)
}

/// `TEXTURE_COORDINATES name dim type` and its `n` tuples: `(s, t)` of each.
fn read_tcoords(r: &mut Reader, line: &str, n: usize) -> Result<Vec<[f64; 2]>, String> {
    let w = words(line, 4, "TEXTURE_COORDINATES name dim type")?;
    let dim = count(w[2], "TEXTURE_COORDINATES")?;
    if !(2..=3).contains(&dim) {
        return Err(format!("TEXTURE_COORDINATES of dimension {dim}: only 2 (s, t) or 3 (s, t, r) are read"));
    }
    let ty = Ty::from_name(w[3]).map_err(|e| format!("TEXTURE_COORDINATES: {e}"))?;
    let total = n.checked_mul(dim).ok_or("TEXTURE_COORDINATES: absurd count")?;
    let v = r.values("TEXTURE_COORDINATES", total, ty)?;
    let mut out = Vec::with_capacity(n);
    for (i, c) in v.chunks_exact(dim).enumerate() {
        if !(c[0].is_finite() && c[1].is_finite()) {
            return Err(format!("TEXTURE_COORDINATES: point {i} has ({}, {}), not finite", c[0], c[1]));
        }
        out.push([c[0], c[1]]);
    }
    Ok(out)
}

/// Skips an attribute of a data section of `n` tuples by its declared size.
fn skip_attribute(r: &mut Reader, key: &str, line: &str, n: usize) -> Result<(), String> {
    let mul = |a: usize, b: usize| a.checked_mul(b).ok_or_else(|| format!("{key}: absurd count"));
    match key {
        "SCALARS" => {
            let w: Vec<&str> = line.split_whitespace().collect();
            if !(3..=4).contains(&w.len()) {
                return Err(format!("'{}' is not of the form 'SCALARS name type [components]'", clip(line)));
            }
            let ty = Ty::from_name(w[2]).map_err(|e| format!("SCALARS: {e}"))?;
            let comps = if w.len() == 4 { count(w[3], "SCALARS")? } else { 1 };
            let lt = r.line()?.ok_or("SCALARS: the file ends before its LOOKUP_TABLE line")?;
            if !lt.split_whitespace().next().is_some_and(|k| k.eq_ignore_ascii_case("LOOKUP_TABLE")) {
                return Err(format!("SCALARS: expected 'LOOKUP_TABLE name', found '{}'", clip(lt)));
            }
            r.skip("SCALARS", mul(n, comps)?, ty)
        }
        "COLOR_SCALARS" => {
            let w = words(line, 3, "COLOR_SCALARS name components")?;
            let comps = count(w[2], "COLOR_SCALARS")?;
            // Binary: unsigned char; ASCII: floats in [0, 1].
            r.skip("COLOR_SCALARS", mul(n, comps)?, if r.binary { Ty::U8 } else { Ty::F32 })
        }
        "LOOKUP_TABLE" => {
            let w = words(line, 3, "LOOKUP_TABLE name size")?;
            let size = count(w[2], "LOOKUP_TABLE")?;
            r.skip("LOOKUP_TABLE", mul(size, 4)?, if r.binary { Ty::U8 } else { Ty::F32 })
        }
        "VECTORS" | "NORMALS" | "TENSORS" | "TENSORS6" | "GLOBAL_IDS" | "PEDIGREE_IDS" => {
            let w = words(line, 3, &format!("{key} name type"))?;
            let ty = Ty::from_name(w[2]).map_err(|e| format!("{key}: {e}"))?;
            let per = match key {
                "VECTORS" | "NORMALS" => 3,
                "TENSORS" => 9,
                "TENSORS6" => 6,
                _ => 1,
            };
            r.skip(key, mul(n, per)?, ty)
        }
        "TEXTURE_COORDINATES" => {
            let w = words(line, 4, "TEXTURE_COORDINATES name dim type")?;
            let dim = count(w[2], key)?;
            let ty = Ty::from_name(w[3]).map_err(|e| format!("{key}: {e}"))?;
            r.skip(key, mul(n, dim)?, ty)
        }
        _ => Err(format!("unexpected '{}' in a data section (not an attribute this reader knows)", clip(line))),
    }
}

/// Skips `FIELD name k` and its `k` arrays (`name components tuples type`, then the data;
/// a `NULL_ARRAY` line is an array with no data).
fn skip_field(r: &mut Reader, line: &str) -> Result<(), String> {
    let w = words(line, 3, "FIELD name arrays")?;
    let k = count(w[2], "FIELD")?;
    for a in 0..k {
        let l = r.line()?.ok_or_else(|| format!("FIELD {}: the file ends before array {a} of {k}", clip(w[1])))?;
        if l.eq_ignore_ascii_case("NULL_ARRAY") {
            continue;
        }
        let aw = words(l, 4, "arrayName components tuples type")?;
        let (c, t) = (count(aw[1], "FIELD array")?, count(aw[2], "FIELD array")?);
        let ty = Ty::from_name(aw[3]).map_err(|e| format!("FIELD array {}: {e}", clip(aw[0])))?;
        let total = c.checked_mul(t).ok_or("FIELD array: absurd count")?;
        r.skip(&format!("FIELD array {}", clip(aw[0])), total, ty)?;
    }
    Ok(())
}

/// The nearest intersection of a ray with a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshHit {
    pub triangle: usize,
    /// Ray parameter: the hit is `origin + t dir`.
    pub t: f64,
    /// Barycentrics of the triangle's three points (sum 1, each in [0, 1]).
    pub bary: [f64; 3],
    pub point: [f64; 3],
    /// The texture coordinate interpolated with `bary`, when the mesh has them.
    pub tcoord: Option<[f64; 2]>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Moller-Trumbore: the ray `origin + t dir` against the triangle `(a, b, c)`, both sides.
/// Returns `(t, u, v)` with the hit at `a + u (b - a) + v (c - a)` for `t > 0`. A ray
/// parallel to the triangle's plane (within `1e-12` of the sizes, relative) and a
/// degenerate triangle (two equal points: a UV sphere's pole rows) give no hit.
pub fn intersect_triangle(
    origin: [f64; 3],
    dir: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
) -> Option<(f64, f64, f64)> {
    let e1 = sub(b, a);
    let e2 = sub(c, a);
    let p = cross(dir, e2);
    let det = dot(e1, p);
    let scale = norm(e1) * norm(e2) * norm(dir);
    if det.is_nan() || det.abs() <= 1e-12 * scale {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(origin, a);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(dir, q) * inv;
    if v.is_nan() || v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) * inv;
    (t > 0.0 && t.is_finite()).then_some((t, u, v))
}

impl Mesh {
    /// The nearest hit of the ray `origin + t dir`, `t > 0`, over every triangle; of
    /// equal distances the lowest triangle index wins (deterministic on shared edges).
    pub fn intersect(&self, origin: [f64; 3], dir: [f64; 3]) -> Option<MeshHit> {
        let mut best: Option<(f64, usize, f64, f64)> = None;
        for (i, tri) in self.triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|k| self.points[k]);
            if let Some((t, u, v)) = intersect_triangle(origin, dir, a, b, c) {
                if best.map_or(true, |(bt, ..)| t < bt) {
                    best = Some((t, i, u, v));
                }
            }
        }
        let (t, i, u, v) = best?;
        let bary = [1.0 - u - v, u, v];
        let tri = self.triangles[i];
        let mut point = [0.0; 3];
        for k in 0..3 {
            point[k] = origin[k] + t * dir[k];
        }
        let tcoord = self.tcoords.as_ref().map(|tc| {
            let mut st = [0.0; 2];
            for (w, &k) in bary.iter().zip(&tri) {
                st[0] += w * tc[k][0];
                st[1] += w * tc[k][1];
            }
            st
        });
        Some(MeshHit { triangle: i, t, bary, point, tcoord })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit square of four points in z = 0 (two triangles and one quad, fanned), with
    /// tcoords, a scalar, normals, a field and cell data to skip.
    const ASCII: &str = "# vtk DataFile Version 4.2
a small square
ASCII
DATASET POLYDATA
FIELD FieldData 1
TimeValue 1 1 double
0.5
POINTS 5 float
0 0 0  1 0 0  1 1 0
0 1 0  2 2 1

METADATA
INFORMATION 0

POLYGONS 3 12
3 0 1 2
3 0 2 3
3 0 1 2
LINES 1 3
2 0 4
POINT_DATA 5
SCALARS height float 1
LOOKUP_TABLE default
0 0 0 0 1
NORMALS n float
0 0 1 0 0 1 0 0 1 0 0 1 0 0 1
TEXTURE_COORDINATES tc 2 float
0 0 1 0 1 1 0 1 0.5 0.5
FIELD more 2
a 2 5 int
1 2 3 4 5 6 7 8 9 10
NULL_ARRAY
CELL_DATA 4
SCALARS id int
LOOKUP_TABLE default
0 1 2 3
";

    #[test]
    fn reads_an_ascii_file_and_skips_what_it_does_not_need() {
        let m = parse(ASCII.as_bytes()).unwrap();
        assert_eq!(m.points.len(), 5);
        assert_eq!(m.points[4], [2.0, 2.0, 1.0]);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
        assert_eq!(m.polygons, 3);
        assert_eq!(m.polygons_fanned, 0);
        assert_eq!(m.tcoords.as_ref().unwrap()[2], [1.0, 1.0]);
    }

    #[test]
    fn fans_polygons_and_reads_strips() {
        let s = "# vtk DataFile Version 3.0\nq\nASCII\nDATASET POLYDATA\nPOINTS 5 double\n\
                 0 0 0 1 0 0 1 1 0 0 1 0 0.5 1.5 0\nPOLYGONS 1 6\n5 0 1 2 4 3\n\
                 TRIANGLE_STRIPS 1 5\n4 0 1 3 2\n";
        let m = parse(s.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 4], [0, 4, 3], [0, 1, 3], [3, 1, 2]]);
        assert_eq!((m.polygons, m.polygons_fanned), (1, 1));
        assert!(m.tcoords.is_none());
    }

    /// The same square in the binary encoding, in the layout VTK 4.2 writes (double
    /// points, int cells, double tcoords, a newline after each array).
    fn binary(points: &[[f64; 3]], tris: &[[i32; 3]], tc: &[[f64; 2]]) -> Vec<u8> {
        let mut b = b"# vtk DataFile Version 4.2\nvtk output\nBINARY\nDATASET POLYDATA\n".to_vec();
        b.extend(format!("POINTS {} double\n", points.len()).bytes());
        for p in points {
            for x in p {
                b.extend(x.to_be_bytes());
            }
        }
        b.extend(format!("\nPOLYGONS {} {}\n", tris.len(), 4 * tris.len()).bytes());
        for t in tris {
            b.extend(3i32.to_be_bytes());
            for i in t {
                b.extend(i.to_be_bytes());
            }
        }
        b.extend(format!("\nPOINT_DATA {}\nNORMALS Normals float\n", points.len()).bytes());
        for _ in points {
            for x in [0f32, 0.0, 1.0] {
                b.extend(x.to_be_bytes());
            }
        }
        b.extend(b"\nTEXTURE_COORDINATES Texture%20Coordinates 2 double\n");
        for t in tc {
            for x in t {
                b.extend(x.to_be_bytes());
            }
        }
        b.push(b'\n');
        b
    }

    const SQ: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    const SQ_T: [[i32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];
    const SQ_TC: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];

    #[test]
    fn reads_a_binary_file() {
        let m = parse(&binary(&SQ, &SQ_T, &SQ_TC)).unwrap();
        assert_eq!(m.points, SQ.to_vec());
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.tcoords.unwrap(), SQ_TC.to_vec());
    }

    #[test]
    fn reads_version_5_offsets_and_connectivity() {
        let s = "# vtk DataFile Version 5.1\nv5\nASCII\nDATASET POLYDATA\nPOINTS 4 float\n\
                 0 0 0 1 0 0 1 1 0 0 1 0\n\nMETADATA\nINFORMATION 0\n\n\
                 POLYGONS 3 7\nOFFSETS vtktypeint64\n0 3 7\nCONNECTIVITY vtktypeint64\n0 1 2 0 1 2 3\n";
        let m = parse(s.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 2], [0, 2, 3]]);
        for (off, want) in [
            ("0 4 3", "run from 0 to 3"),
            ("0 9 7", "offset 1 (9) is not in 0..=7"),
            ("0 5 7", "POLYGONS cell 1 has 2 points"),
        ] {
            let r = parse(s.replace("0 3 7", off).as_bytes());
            assert!(r.as_ref().unwrap_err().contains(want), "{r:?}");
        }
    }

    /// Every cut of the binary file parses to an error or, when the cut falls between
    /// sections, to a mesh without the later sections: never a panic, and never a mesh
    /// from a cut inside an array.
    #[test]
    fn truncated_files_are_errors_not_panics() {
        let full = binary(&SQ, &SQ_T, &SQ_TC);
        let tail = full.len() - 1 - 4 * 16; // inside the tcoords
        for n in 0..full.len() {
            let r = parse(&full[..n]);
            if let Ok(m) = &r {
                assert!(m.tcoords.is_none() || n >= full.len() - 1, "cut at {n}: {m:?}");
            }
            if n == tail + 7 {
                assert!(r.unwrap_err().contains("TEXTURE_COORDINATES"));
            }
        }
        let mid_points = full.windows(7).position(|w| w == b"double\n").unwrap() + 7 + 40;
        let e = parse(&full[..mid_points]).unwrap_err();
        assert!(e.contains("POINTS") && e.contains("truncated"), "{e}");
        for n in 0..ASCII.len() {
            let _ = parse(&ASCII.as_bytes()[..n]);
        }
    }

    #[test]
    fn malformed_files_name_the_problem() {
        let cases: Vec<(String, &str)> = vec![
            (String::new(), "empty"),
            ("# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n".into(), "not POLYDATA"),
            ("hello\n".into(), "not '# vtk DataFile"),
            ("# vtk DataFile Version 4.2\nt\nTEXT\n".into(), "neither ASCII nor BINARY"),
            (ASCII.replace("POINTS 5 float", "POINTS 6 float"), "expected a number, found 'METADATA'"),
            (ASCII.replace("POLYGONS 3 12", "POLYGONS 3 13"), "POLYGONS: expected an integer, found 'LINES'"),
            (ASCII.replace("POLYGONS 3 12", "POLYGONS 3 11"), "cell 2 of 3 points runs past the declared size 11"),
            (ASCII.replace("POLYGONS 3 12", "POLYGONS 2 12"), "2 cells take 8 integers, but the declared size is 12"),
            (ASCII.replace("3 0 2 3", "3 0 2 9"), "refers to point 9, outside the 5 points"),
            (ASCII.replace("3 0 2 3", "3 0 2 -1"), "refers to point -1"),
            (ASCII.replace("1 1 0\n", "1 nan 0\n"), "point 2 is (1, NaN, 0), not finite"),
            (ASCII.replace("0 1 0.5 0.5", "0 1 inf 0.5"), "point 4 has (inf, 0.5), not finite"),
            (ASCII.replace("POINT_DATA 5", "POINT_DATA 4"), "POINT_DATA 4 does not match the 5 points"),
            (ASCII.replace("3 0 2 3\n3 0 1 2", "2 0 2\n4 3 0 1 2"), "cell 1 has 2 points"),
            (ASCII.replace("TEXTURE_COORDINATES tc 2 float", "TEXTURE_COORDINATES tc 1 float"), "dimension 1"),
            (ASCII.replace("POINTS 5 float", "POINTS 5 bit"), "'bit' is not a numeric type"),
            (ASCII.replace("POINTS 5 float", "POINTS 99999999999 float"), "only"),
            (ASCII.replace("NORMALS n float", "BOGUS n float"), "unexpected 'BOGUS"),
            (ASCII.replace("LOOKUP_TABLE default\n0 0", "0 0"), "LOOKUP_TABLE"),
        ];
        for (text, want) in cases {
            let e = parse(text.as_bytes()).expect_err(want);
            assert!(e.contains(want), "wanted '{want}' in '{e}'");
        }
        assert!(parse(&[0xff, 0xfe]).unwrap_err().contains("byte 0 is not text"));
        let crlf = ASCII.replace('\n', "\r\n");
        assert_eq!(parse(crlf.as_bytes()), parse(ASCII.as_bytes()), "CRLF line ends read the same");
        let mut b = binary(&SQ, &SQ_T, &SQ_TC);
        let at = b.windows(8).position(|w| w == b"POLYGONS").unwrap() + "POLYGONS 2 8\n".len() + 8;
        b[at..at + 4].copy_from_slice(&7i32.to_be_bytes());
        assert!(parse(&b).unwrap_err().contains("refers to point 7, outside the 4 points"));
        let nan = binary(&[[0.0, f64::NAN, 0.0], SQ[1], SQ[2], SQ[3]], &SQ_T, &SQ_TC);
        assert!(parse(&nan).unwrap_err().contains("point 0 is (0, NaN, 0)"));
        let dir = std::env::temp_dir().join(format!("tex_objects_mesh_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("bad.vtk");
        std::fs::write(&f, "# vtk DataFile Version 4.2\nt\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0\n").unwrap();
        let e = read(&f).unwrap_err().to_string();
        assert!(e.starts_with(&f.display().to_string()) && e.contains("truncated"), "{e}");
        let e = read(&dir.join("missing.vtk")).unwrap_err().to_string();
        assert!(e.contains("missing.vtk: cannot open"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_nearest_hit_and_its_texture_coordinate() {
        let mut m = parse(&binary(&SQ, &SQ_T, &SQ_TC)).unwrap();
        let h = m.intersect([0.75, 0.25, 5.0], [0.0, 0.0, -1.0]).unwrap();
        assert_eq!(h.triangle, 0);
        assert!((h.t - 5.0).abs() < 1e-15);
        let st = h.tcoord.unwrap();
        assert!((st[0] - 0.75).abs() < 1e-15 && (st[1] - 0.25).abs() < 1e-15, "{st:?}");
        assert!((h.bary.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // From below, both sides count; behind the origin and off the square miss.
        assert!(m.intersect([0.25, 0.75, -1.0], [0.0, 0.0, 1.0]).is_some_and(|h| h.triangle == 1));
        assert!(m.intersect([0.5, 0.5, -1.0], [0.0, 0.0, -1.0]).is_none());
        assert!(m.intersect([1.5, 0.5, 1.0], [0.0, 0.0, -1.0]).is_none());
        assert!(m.intersect([0.5, 0.5, 1.0], [1.0, 0.0, 0.0]).is_none());
        // A second square nearer the origin wins.
        m.points.extend(SQ.iter().map(|p| [p[0], p[1], 2.0]));
        m.triangles.push([4, 5, 6]);
        m.tcoords.as_mut().unwrap().extend(SQ_TC);
        let h = m.intersect([0.75, 0.25, 5.0], [0.0, 0.0, -1.0]).unwrap();
        assert_eq!(h.triangle, 2);
        assert!((h.t - 3.0).abs() < 1e-15);
        assert!((h.point[2] - 2.0).abs() < 1e-15);
    }

    proptest::proptest! {
        /// Bytes of the binary file overwritten at random (a corrupt count, index, type
        /// name or keyword): an error or a mesh, never a panic, and every index of a mesh
        /// in range.
        #[test]
        fn corrupt_files_never_panic(edits in proptest::collection::vec((0usize..10_000, proptest::num::u8::ANY), 1..6)) {
            let mut b = binary(&SQ, &SQ_T, &SQ_TC);
            for (at, byte) in edits {
                let n = b.len();
                b[at % n] = byte;
            }
            if let Ok(m) = parse(&b) {
                proptest::prop_assert!(m.triangles.iter().flatten().all(|&i| i < m.points.len()));
            }
        }

        /// A ray aimed at a point inside a triangle (any scale, any direction not in its
        /// plane) hits it there, and the barycentrics rebuild the point.
        #[test]
        fn rays_hit_where_they_are_aimed(
            pts in proptest::array::uniform3(proptest::array::uniform3(-1.0f64..1.0)),
            u in 0.01f64..0.97,
            f in 0.01f64..0.99,
            from in proptest::array::uniform3(-1.0f64..1.0),
            scale_exp in -6i32..10,
        ) {
            let s = 10f64.powi(scale_exp);
            let [a, b, c] = pts.map(|p| p.map(|x| x * s));
            let v = f * (0.98 - u);
            let p: [f64; 3] = std::array::from_fn(|k| a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]));
            let o: [f64; 3] = std::array::from_fn(|k| p[k] + 3.0 * s * from[k]);
            let d = sub(p, o);
            let n = cross(sub(b, a), sub(c, a));
            // Only well-posed cases: a real triangle, seen at more than a grazing angle.
            proptest::prop_assume!(norm(n) > 1e-3 * s * s && dot(n, d).abs() > 0.05 * norm(n) * norm(d));
            let (t, hu, hv) = intersect_triangle(o, d, a, b, c).expect("aimed inside");
            proptest::prop_assert!((t - 1.0).abs() < 1e-9);
            proptest::prop_assert!((hu - u).abs() < 1e-7 && (hv - v).abs() < 1e-7);
        }
    }
}
