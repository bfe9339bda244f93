//! A small VTK XML ImageData (`.vti`) reader: enough for the frog tissue labels
//! `tools/fetch_volumes.sh` fetches and for what VTK itself writes for one scalar array,
//! with an error naming the file for anything else (never a panic).
//!
//! The XML is scanned by hand, not parsed by an XML crate: the files are machine-written
//! and the reader only needs a few elements and attributes (looked up by name, in any
//! order, with an error naming any that is missing). Element nesting is checked, so a
//! `DataArray` is only taken from the `PointData` of the (single) `Piece`.
//!
//! Read:
//! - `<VTKFile type="ImageData">`: `byte_order` must be `LittleEndian` (big-endian files
//!   are refused, not guessed at); `header_type` `UInt32` (the default when absent) or
//!   `UInt64`; `compressor` absent or `vtkZLibDataCompressor`;
//! - `<Piece Extent="x0 x1 y0 y1 z0 z1">`: the dims are `x1 - x0 + 1` etc.;
//! - `<PointData Scalars="name">`: the `DataArray` of that `Name`, or the first one when
//!   there is no `Scalars` attribute; one component;
//! - the array's `format`: `binary` (base64 inside the element), `appended` (at `offset`
//!   after the `_` of `<AppendedData encoding="raw">`) or `ascii`.
//!
//! Binary data starts with a header of `header_type` words: uncompressed, the byte count;
//! zlib-compressed, `[nblocks, block size, last block size (0: full), compressed size of
//! each block...]` followed by the blocks, each a zlib stream. In base64 form VTK encodes
//! the header and the data as two separate base64 streams (the header's padding is in
//! the middle of the text); a single stream is accepted too, as other writers produce
//! it.
//!
//! **Values.** `UInt8` data is taken verbatim: it is typically labels (the frog's tissues
//! are 0..=29 and must stay 0..=29 to index a classification table). Every other type
//! (`Int8`, `Int16`, `UInt16`, `Int32`, `UInt32`, `Float32`, `Float64`) is mapped to 8 bits
//! by the window over its own range, as NIfTI volumes are ([`crate::nifti`]).

use std::io::Read;
use std::path::Path;

use base64::Engine;

use crate::nifti::{check_finite, window_to_u8};
use crate::volume::{file_err, ClassTable, Volume, VolumeError, MAX_SIDE};

/// Reads the selected point-data array of a `.vti` as an 8-bit scalar volume with the grey
/// table (see the module documentation for which array and how its values become 8 bits).
pub fn read(path: &Path) -> Result<Volume, VolumeError> {
    let buf = std::fs::read(path).map_err(|e| file_err(path, format!("cannot open: {e}")))?;
    parse(&buf).map_err(|m| file_err(path, m))
}

/// A start tag (or a closing one, with no attributes).
#[derive(Debug)]
struct Tag {
    name: String,
    attrs: Vec<(String, String)>,
    closing: bool,
    self_closing: bool,
    /// Byte index of the `<`.
    start: usize,
    /// Byte index just after the `>`.
    end: usize,
}

impl Tag {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    fn req(&self, name: &str) -> Result<&str, String> {
        self.attr(name).ok_or_else(|| format!("<{}> has no {name} attribute", self.name))
    }
}

fn find(buf: &[u8], from: usize, pat: &[u8]) -> Option<usize> {
    buf.get(from..)?.windows(pat.len()).position(|w| w == pat).map(|i| from + i)
}

/// Replaces the five predefined XML entities (a `Name` may contain `&amp;`).
fn unescape(s: &str) -> String {
    if !s.contains('&') {
        return s.to_string();
    }
    s.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&apos;", "'").replace("&amp;", "&")
}

fn utf8(b: &[u8], what: &str) -> Result<String, String> {
    std::str::from_utf8(b).map(str::to_string).map_err(|_| format!("{what} is not UTF-8"))
}

/// The next tag at or after `pos`, skipping comments, processing instructions and
/// declarations; `None` at the end of the text.
fn next_tag(buf: &[u8], mut pos: usize) -> Result<Option<Tag>, String> {
    loop {
        let Some(start) = find(buf, pos, b"<") else { return Ok(None) };
        let rest = &buf[start..];
        let skip_to = |close: &[u8], what: &str| {
            find(buf, start, close)
                .map(|i| i + close.len())
                .ok_or_else(|| format!("unterminated {what} at byte {start}"))
        };
        if rest.starts_with(b"<!--") {
            pos = skip_to(b"-->", "comment")?;
            continue;
        }
        if rest.starts_with(b"<?") {
            pos = skip_to(b"?>", "processing instruction")?;
            continue;
        }
        if rest.starts_with(b"<!") {
            pos = skip_to(b">", "declaration")?;
            continue;
        }
        let closing = rest.starts_with(b"</");
        let mut i = start + if closing { 2 } else { 1 };
        let is_name = |c: u8| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.' | b':');
        let name_start = i;
        while i < buf.len() && is_name(buf[i]) {
            i += 1;
        }
        if i == name_start {
            return Err(format!("malformed tag at byte {start}"));
        }
        let name = utf8(&buf[name_start..i], "a tag name")?;
        let mut tag = Tag { name, attrs: Vec::new(), closing, self_closing: false, start, end: 0 };
        loop {
            while i < buf.len() && buf[i].is_ascii_whitespace() {
                i += 1;
            }
            match buf.get(i) {
                None => return Err(format!("unterminated <{}> tag at byte {start}", tag.name)),
                Some(b'>') => {
                    tag.end = i + 1;
                    return Ok(Some(tag));
                }
                Some(b'/') if !closing && buf.get(i + 1) == Some(&b'>') => {
                    tag.self_closing = true;
                    tag.end = i + 2;
                    return Ok(Some(tag));
                }
                Some(&c) if !closing && is_name(c) => {
                    let k0 = i;
                    while i < buf.len() && is_name(buf[i]) {
                        i += 1;
                    }
                    let key = utf8(&buf[k0..i], "an attribute name")?;
                    while i < buf.len() && buf[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    if buf.get(i) != Some(&b'=') {
                        return Err(format!("attribute {key} of <{}> has no value", tag.name));
                    }
                    i += 1;
                    while i < buf.len() && buf[i].is_ascii_whitespace() {
                        i += 1;
                    }
                    let q = match buf.get(i) {
                        Some(&q) if q == b'"' || q == b'\'' => q,
                        _ => return Err(format!("attribute {key} of <{}> is not quoted", tag.name)),
                    };
                    let v0 = i + 1;
                    let v1 = buf[v0..]
                        .iter()
                        .position(|&c| c == q)
                        .map(|p| v0 + p)
                        .ok_or_else(|| format!("unterminated value of attribute {key} of <{}>", tag.name))?;
                    let value = unescape(&utf8(&buf[v0..v1], "an attribute value")?);
                    tag.attrs.push((key, value));
                    i = v1 + 1;
                }
                Some(_) => return Err(format!("malformed <{}> tag at byte {start}", tag.name)),
            }
        }
    }
}

/// A `DataArray` of the piece's `PointData` and its inline text.
struct Array {
    tag: Tag,
    /// Bytes between the start tag and the closing tag (empty when self-closing).
    text: std::ops::Range<usize>,
}

/// What the scan of the XML finds.
struct Doc {
    vtkfile: Tag,
    piece: Tag,
    point_data: Tag,
    arrays: Vec<Array>,
    /// Byte index just after the `_` of a raw `AppendedData`.
    appended: Option<usize>,
}

/// Walks the tags with a stack of open elements (so nesting errors are caught and each
/// element is known by its parents), until the end or the start of the raw appended data,
/// whose bytes are not XML.
fn scan(buf: &[u8]) -> Result<Doc, String> {
    enum Role {
        Root,
        Piece,
        PointData,
        Array,
        Appended,
        Other,
    }
    let mut stack: Vec<String> = Vec::new();
    let (mut vtkfile, mut pieces, mut point_data) = (None, Vec::new(), None);
    let mut arrays: Vec<Array> = Vec::new();
    let mut appended = None;
    let mut pos = 0;
    while let Some(tag) = next_tag(buf, pos)? {
        pos = tag.end;
        if tag.closing {
            match stack.pop() {
                Some(open) if open == tag.name => continue,
                Some(open) => return Err(format!("</{}> at byte {} closes <{open}>", tag.name, tag.start)),
                None => return Err(format!("</{}> at byte {} closes nothing", tag.name, tag.start)),
            }
        }
        let parents = stack.join("/");
        let role = match (tag.name.as_str(), parents.as_str()) {
            ("VTKFile", "") if vtkfile.is_none() => Role::Root,
            ("VTKFile", "") => return Err("two <VTKFile> elements".into()),
            (_, "") => return Err(format!("the root element is <{}>, not <VTKFile>", tag.name)),
            ("Piece", "VTKFile/ImageData") => Role::Piece,
            ("PointData", "VTKFile/ImageData/Piece") if point_data.is_none() => Role::PointData,
            ("PointData", "VTKFile/ImageData/Piece") => return Err("two <PointData> elements".into()),
            ("DataArray", "VTKFile/ImageData/Piece/PointData") => Role::Array,
            ("AppendedData", "VTKFile") => Role::Appended,
            _ => Role::Other,
        };
        if !tag.self_closing {
            stack.push(tag.name.clone());
        }
        match role {
            Role::Root => vtkfile = Some(tag),
            Role::Piece => pieces.push(tag),
            Role::PointData => point_data = Some(tag),
            Role::Array => {
                let text = if tag.self_closing {
                    tag.end..tag.end
                } else {
                    // The inline text (base64 or numbers) holds no '<': go straight to the
                    // closing tag, which the loop then checks.
                    let close = find(buf, tag.end, b"<").ok_or("unterminated <DataArray>")?;
                    pos = close;
                    tag.end..close
                };
                arrays.push(Array { tag, text });
            }
            Role::Appended => {
                let enc = tag.req("encoding")?;
                if enc != "raw" {
                    return Err(format!("<AppendedData encoding=\"{enc}\"> is not supported (only raw)"));
                }
                let mut i = tag.end;
                while i < buf.len() && buf[i].is_ascii_whitespace() {
                    i += 1;
                }
                if buf.get(i) != Some(&b'_') {
                    return Err("<AppendedData> does not start with '_'".into());
                }
                appended = Some(i + 1);
                break;
            }
            Role::Other => {}
        }
    }
    if appended.is_none() {
        if let Some(open) = stack.last() {
            return Err(format!("truncated: <{open}> is never closed"));
        }
    }
    let vtkfile = vtkfile.ok_or("no <VTKFile> element")?;
    let ty = vtkfile.req("type")?;
    if ty != "ImageData" {
        return Err(format!("a VTK {ty} file, not ImageData"));
    }
    let piece = match pieces.len() {
        0 => return Err("no <Piece> in <ImageData>".into()),
        1 => pieces.pop().expect("one piece"),
        n => return Err(format!("{n} pieces in <ImageData>; only one is supported")),
    };
    let point_data = point_data.ok_or("the <Piece> has no <PointData>")?;
    Ok(Doc { vtkfile, piece, point_data, arrays, appended })
}

/// One of the VTK scalar types this reader converts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Kind {
    fn parse(s: &str) -> Result<Kind, String> {
        Ok(match s {
            "Int8" => Kind::I8,
            "UInt8" => Kind::U8,
            "Int16" => Kind::I16,
            "UInt16" => Kind::U16,
            "Int32" => Kind::I32,
            "UInt32" => Kind::U32,
            "Float32" => Kind::F32,
            "Float64" => Kind::F64,
            _ => {
                return Err(format!(
                "DataArray type {s} is not supported (Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 are)"
            ))
            }
        })
    }

    fn bytes(self) -> usize {
        match self {
            Kind::I8 | Kind::U8 => 1,
            Kind::I16 | Kind::U16 => 2,
            Kind::I32 | Kind::U32 | Kind::F32 => 4,
            Kind::F64 => 8,
        }
    }

    /// Little-endian `c` (of [`Kind::bytes`] bytes) as f64.
    fn value(self, c: &[u8]) -> f64 {
        macro_rules! le {
            ($t:ty) => {
                f64::from(<$t>::from_le_bytes(c.try_into().expect("chunk of the type's size")))
            };
        }
        match self {
            Kind::I8 => f64::from(c[0] as i8),
            Kind::U8 => f64::from(c[0]),
            Kind::I16 => le!(i16),
            Kind::U16 => le!(u16),
            Kind::I32 => le!(i32),
            Kind::U32 => le!(u32),
            Kind::F32 => le!(f32),
            Kind::F64 => le!(f64),
        }
    }

    /// A number of an `ascii` array.
    fn parse_text(self, t: &str) -> Option<f64> {
        match self {
            Kind::I8 => t.parse::<i8>().ok().map(f64::from),
            Kind::U8 => t.parse::<u8>().ok().map(f64::from),
            Kind::I16 => t.parse::<i16>().ok().map(f64::from),
            Kind::U16 => t.parse::<u16>().ok().map(f64::from),
            Kind::I32 => t.parse::<i32>().ok().map(f64::from),
            Kind::U32 => t.parse::<u32>().ok().map(f64::from),
            Kind::F32 => t.parse::<f32>().ok().map(f64::from),
            Kind::F64 => t.parse::<f64>().ok(),
        }
    }
}

fn parse_extent(s: &str) -> Result<[u32; 3], String> {
    let e: Vec<i64> = s
        .split_ascii_whitespace()
        .map(|t| t.parse::<i64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("bad Extent \"{s}\""))?;
    if e.len() != 6 {
        return Err(format!("bad Extent \"{s}\": six integers expected"));
    }
    let mut dims = [0u32; 3];
    for a in 0..3 {
        let n = e[2 * a + 1] - e[2 * a] + 1;
        if n < 1 {
            return Err(format!(
                "bad Extent \"{s}\": axis {} runs from {} to {}",
                ["x", "y", "z"][a],
                e[2 * a],
                e[2 * a + 1]
            ));
        }
        if n > i64::from(MAX_SIDE) {
            return Err(format!(
                "axis {} is {n} voxels, more than {MAX_SIDE} (the volume is not cropped)",
                ["x", "y", "z"][a]
            ));
        }
        dims[a] = n as u32;
    }
    Ok(dims)
}

fn b64_engine() -> base64::engine::GeneralPurpose {
    // Lenient about padding and trailing bits: what matters is the bytes, and writers
    // differ in both.
    let config = base64::engine::GeneralPurposeConfig::new()
        .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent)
        .with_decode_allow_trailing_bits(true);
    base64::engine::GeneralPurpose::new(&base64::alphabet::STANDARD, config)
}

fn b64(text: &[u8], what: &str) -> Result<Vec<u8>, String> {
    b64_engine().decode(text).map_err(|e| format!("bad base64 in the {what}: {e}"))
}

/// The binary form of an array, from its header on.
enum Payload<'a> {
    /// Appended raw bytes (the slice runs to the end of the file).
    Raw(&'a [u8]),
    /// Inline base64 text, whitespace removed.
    Base64(Vec<u8>),
}

impl Payload<'_> {
    /// At least the first `n` bytes of the header, without knowing the layout: the first
    /// `ceil(n / 3) * 4` characters decode on their own in both (a separate header's
    /// padding, or the start of one stream).
    fn peek(&self, n: usize) -> Result<Vec<u8>, String> {
        let h = match self {
            Payload::Raw(r) => r.get(..n).map(<[u8]>::to_vec),
            Payload::Base64(t) => t.get(..n.div_ceil(3) * 4).map(|h| b64(h, "header")).transpose()?,
        };
        h.filter(|h| h.len() >= n).ok_or_else(|| "truncated: the data ends inside its header".into())
    }

    /// The header (`header_len` bytes) and at least `data_len` bytes after it.
    fn split(&self, header_len: usize, data_len: usize) -> Result<(Vec<u8>, Vec<u8>), String> {
        let (header, data) = match self {
            Payload::Raw(r) => {
                let h = r.get(..header_len).ok_or("truncated: the data ends inside its header")?;
                let end = header_len.checked_add(data_len).filter(|&e| e <= r.len());
                let d = end.map(|e| &r[header_len..e]).ok_or("truncated: the appended data ends early")?;
                (h.to_vec(), d.to_vec())
            }
            Payload::Base64(t) => {
                let hc = header_len.div_ceil(3) * 4;
                let h = t.get(..hc).ok_or("truncated: the base64 text ends inside its header")?;
                if header_len % 3 != 0 && h.ends_with(b"=") {
                    // VTK's layout: the header is a base64 stream of its own.
                    (b64(h, "header")?[..header_len].to_vec(), b64(&t[hc..], "data")?)
                } else {
                    // One stream (or a header of a multiple of 3 bytes, where the two
                    // layouts are the same text).
                    let mut all = b64(t, "data")?;
                    if all.len() < header_len {
                        return Err("truncated: the base64 text ends inside its header".into());
                    }
                    let data = all.split_off(header_len);
                    (all, data)
                }
            }
        };
        if data.len() < data_len {
            return Err(format!("truncated: {} bytes of data, {data_len} expected", data.len()));
        }
        Ok((header, data))
    }
}

/// The `i`-th header word.
fn word(h: &[u8], i: usize, w: usize) -> u64 {
    let b = &h[i * w..(i + 1) * w];
    if w == 4 {
        u64::from(u32::from_le_bytes(b.try_into().expect("4 bytes")))
    } else {
        u64::from_le_bytes(b.try_into().expect("8 bytes"))
    }
}

/// The array's bytes, `want` of them, from its binary form (`w` the header word size).
fn binary_bytes(p: &Payload, w: usize, zlib: bool, want: usize) -> Result<Vec<u8>, String> {
    if !zlib {
        let n = word(&p.peek(w)?, 0, w);
        if n != want as u64 {
            return Err(format!("the data holds {n} bytes, the Extent and type need {want}"));
        }
        let (_, mut data) = p.split(w, want)?;
        data.truncate(want);
        return Ok(data);
    }
    let h3 = p.peek(3 * w)?;
    let (nb, bs, last) = (word(&h3, 0, w), word(&h3, 1, w), word(&h3, 2, w));
    let last = if last == 0 { bs } else { last };
    let total = match nb {
        0 => Some(0),
        _ => (nb - 1).checked_mul(bs).and_then(|t| t.checked_add(last)),
    };
    if last > bs || total != Some(want as u64) {
        return Err(format!(
            "the compressed data's header (blocks {nb}, block size {bs}, last block {last}) does not make the {want} bytes the Extent and type need"
        ));
    }
    // nb <= want here (each block holds at least a byte), so the sizes below fit.
    let nb = nb as usize;
    let header_len = (3 + nb) * w;
    let (header, _) = p.split(header_len, 0)?;
    let sizes: Vec<u64> = (0..nb).map(|i| word(&header, 3 + i, w)).collect();
    let compressed = sizes.iter().try_fold(0u64, |a, &s| a.checked_add(s)).ok_or("block sizes overflow")?;
    let compressed = usize::try_from(compressed).map_err(|_| "block sizes overflow")?;
    let (_, data) = p.split(header_len, compressed)?;
    let mut out = Vec::with_capacity(want);
    let mut off = 0usize;
    for (i, &size) in sizes.iter().enumerate() {
        let block = &data[off..off + size as usize];
        off += size as usize;
        let expect = if i + 1 == nb { last } else { bs };
        let before = out.len();
        flate2::read::ZlibDecoder::new(block)
            .take(expect + 1)
            .read_to_end(&mut out)
            .map_err(|e| format!("block {i} of {nb} does not decompress: {e}"))?;
        if (out.len() - before) as u64 != expect {
            return Err(format!("block {i} of {nb} decompresses to {} bytes, not {expect}", out.len() - before));
        }
    }
    Ok(out)
}

fn parse(buf: &[u8]) -> Result<Volume, String> {
    let doc = scan(buf)?;
    let dims = parse_extent(doc.piece.req("Extent")?)?;
    let array = match doc.point_data.attr("Scalars") {
        Some(name) => doc
            .arrays
            .iter()
            .find(|a| a.tag.attr("Name") == Some(name))
            .ok_or_else(|| format!("<PointData Scalars=\"{name}\"> names no DataArray"))?,
        None => doc.arrays.first().ok_or("the <PointData> has no DataArray")?,
    };
    let tag = &array.tag;
    let type_name = tag.req("type")?;
    let kind = Kind::parse(type_name)?;
    if let Some(c) = tag.attr("NumberOfComponents") {
        if c.trim() != "1" {
            return Err(format!("the DataArray has {c} components; only scalars (1) are supported"));
        }
    }
    let n: usize = dims.iter().map(|&d| d as usize).product();
    let format = tag.req("format")?;
    let values: Vec<f64> = if format == "ascii" {
        let text = utf8(&buf[array.text.clone()], "the ascii data")?;
        let v: Vec<f64> = text
            .split_ascii_whitespace()
            .map(|t| kind.parse_text(t).ok_or_else(|| format!("bad {type_name} number \"{t}\" in the ascii data")))
            .collect::<Result<_, _>>()?;
        if v.len() != n {
            return Err(format!("the ascii data has {} values, the Extent needs {n}", v.len()));
        }
        v
    } else {
        let vf = &doc.vtkfile;
        match vf.attr("byte_order") {
            Some("LittleEndian") => {}
            Some("BigEndian") => return Err("a BigEndian file; only LittleEndian is supported".into()),
            Some(o) => return Err(format!("unknown byte_order \"{o}\"")),
            None => return Err("<VTKFile> has no byte_order attribute (needed for binary data)".into()),
        }
        let w = match vf.attr("header_type").unwrap_or("UInt32") {
            "UInt32" => 4,
            "UInt64" => 8,
            h => return Err(format!("header_type {h} is not supported (UInt32 and UInt64 are)")),
        };
        let zlib = match vf.attr("compressor").unwrap_or("") {
            "" => false,
            "vtkZLibDataCompressor" => true,
            c => return Err(format!("compressor {c} is not supported (only vtkZLibDataCompressor)")),
        };
        let payload = match format {
            "binary" => {
                Payload::Base64(buf[array.text.clone()].iter().copied().filter(|c| !c.is_ascii_whitespace()).collect())
            }
            "appended" => {
                let start = doc.appended.ok_or("an appended DataArray but no <AppendedData encoding=\"raw\">")?;
                let off = tag.req("offset")?;
                let off: usize = off.trim().parse().map_err(|_| format!("bad DataArray offset \"{off}\""))?;
                Payload::Raw(
                    buf.get(start.saturating_add(off)..)
                        .filter(|r| !r.is_empty())
                        .ok_or_else(|| format!("DataArray offset {off} is beyond the end of the appended data"))?,
                )
            }
            f => return Err(format!("DataArray format \"{f}\" is not supported (binary, appended, ascii are)")),
        };
        let bytes = binary_bytes(&payload, w, zlib, n * kind.bytes())?;
        if kind == Kind::U8 {
            return Volume::new_scalar(dims, &bytes, ClassTable::grey()).map_err(|e| e.to_string());
        }
        bytes.chunks_exact(kind.bytes()).map(|c| kind.value(c)).collect()
    };
    let bytes: Vec<u8> = if kind == Kind::U8 {
        values.iter().map(|&v| v as u8).collect()
    } else {
        check_finite(&values)?;
        window_to_u8(&values)
    };
    Volume::new_scalar(dims, &bytes, ClassTable::grey()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nifti::tests::{fetched, temp_dir};
    use crate::volume::Voxels;
    use std::io::Write;
    use std::path::PathBuf;

    fn enc(b: &[u8]) -> String {
        base64::engine::general_purpose::STANDARD.encode(b)
    }

    /// How a test writes binary data.
    #[derive(Clone, Copy, Debug)]
    struct Opts {
        header64: bool,
        /// zlib block size (None: uncompressed).
        block: Option<usize>,
        /// Header and data as one base64 stream (VTK writes two).
        joined: bool,
    }

    const VTK: Opts = Opts { header64: false, block: None, joined: false };

    fn put_word(out: &mut Vec<u8>, v: usize, o: Opts) {
        if o.header64 {
            out.extend((v as u64).to_le_bytes());
        } else {
            out.extend((v as u32).to_le_bytes());
        }
    }

    /// The header and the body of `data` in VTK's binary form.
    fn binary(data: &[u8], o: Opts) -> (Vec<u8>, Vec<u8>) {
        let mut h = Vec::new();
        match o.block {
            None => {
                put_word(&mut h, data.len(), o);
                (h, data.to_vec())
            }
            Some(bs) => {
                let blocks: Vec<Vec<u8>> = data
                    .chunks(bs)
                    .map(|c| {
                        let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                        e.write_all(c).unwrap();
                        e.finish().unwrap()
                    })
                    .collect();
                put_word(&mut h, blocks.len(), o);
                put_word(&mut h, bs, o);
                put_word(&mut h, data.len() % bs, o);
                for b in &blocks {
                    put_word(&mut h, b.len(), o);
                }
                (h, blocks.concat())
            }
        }
    }

    fn inline_text(data: &[u8], o: Opts) -> String {
        let (h, b) = binary(data, o);
        if o.joined {
            enc(&[h, b].concat())
        } else {
            enc(&h) + &enc(&b)
        }
    }

    fn vtk_attrs(o: Opts) -> String {
        format!(
            r#"type="ImageData" version="1.0" byte_order="LittleEndian" header_type="{}"{}"#,
            if o.header64 { "UInt64" } else { "UInt32" },
            if o.block.is_some() { r#" compressor="vtkZLibDataCompressor""# } else { "" }
        )
    }

    /// A whole file: `arrays` inside the PointData, `appended` raw bytes at the end.
    fn file(vtk: &str, extent: &str, point_data: &str, arrays: &str, appended: Option<&[u8]>) -> Vec<u8> {
        let mut f = format!(
            "<?xml version=\"1.0\"?>\n<VTKFile {vtk}>\n  <ImageData WholeExtent=\"{extent}\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n  \
             <Piece Extent=\"{extent}\">\n    <PointData {point_data}>\n{arrays}\n    </PointData>\n    <CellData>\n    \
             </CellData>\n  </Piece>\n  </ImageData>\n"
        )
        .into_bytes();
        if let Some(a) = appended {
            f.extend(b"  <AppendedData encoding=\"raw\">\n   _");
            f.extend(a);
            f.extend(b"\n  </AppendedData>\n");
        }
        f.extend(b"</VTKFile>\n");
        f
    }

    fn inline(ty: &str, name: &str, text: &str) -> String {
        format!("      <DataArray type=\"{ty}\" Name=\"{name}\" format=\"binary\" RangeMin=\"0\">\n        {text}\n      </DataArray>")
    }

    fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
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

    fn labels() -> Vec<u8> {
        (0..60u32).map(|i| (i * 7 % 30) as u8).collect()
    }

    const EXTENT: &str = "0 2 -1 2 5 9"; // 3 x 4 x 5

    #[test]
    fn reads_uint8_labels_verbatim_in_every_binary_layout() {
        let dir = temp_dir("vti_u8");
        let data = labels();
        let mut k = 0;
        for header64 in [false, true] {
            for block in [None, Some(16), Some(20), Some(1000)] {
                for joined in [false, true] {
                    let o = Opts { header64, block, joined };
                    let bytes = file(
                        &vtk_attrs(o),
                        EXTENT,
                        "Scalars=\"labels\"",
                        &inline("UInt8", "labels", &inline_text(&data, o)),
                        None,
                    );
                    k += 1;
                    let v = read(&write(&dir, &format!("u8_{k}.vti"), &bytes)).unwrap_or_else(|e| panic!("{o:?}: {e}"));
                    assert_eq!((v.dims(), v.sides()), ([3, 4, 5], [4, 4, 8]), "{o:?}");
                    assert_eq!(all_scalars(&v), data, "{o:?}");
                }
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn other_types_are_windowed_and_ascii_is_read() {
        let dir = temp_dir("vti_types");
        let extent = "0 2 0 0 0 0";
        let cases: [(&str, Vec<u8>); 5] = [
            ("Int16", [-100i16, 0, 155].iter().flat_map(|v| v.to_le_bytes()).collect()),
            ("UInt16", [100u16, 200, 355].iter().flat_map(|v| v.to_le_bytes()).collect()),
            ("Float32", [-1.0f32, 0.0, 1.55].iter().flat_map(|v| v.to_le_bytes()).collect()),
            ("Int32", [-100i32, 0, 155].iter().flat_map(|v| v.to_le_bytes()).collect()),
            ("Float64", [0.0f64, 1.0, 2.55].iter().flat_map(|v| v.to_le_bytes()).collect()),
        ];
        for (ty, data) in cases {
            for o in [VTK, Opts { block: Some(5), ..VTK }] {
                let bytes = file(&vtk_attrs(o), extent, "", &inline(ty, "v", &inline_text(&data, o)), None);
                let v = read(&write(&dir, &format!("{ty}.vti"), &bytes)).unwrap();
                assert_eq!(all_scalars(&v), [0, 100, 255], "{ty} {o:?}");
            }
        }
        let ascii = |ty: &str, text: &str| {
            format!("<DataArray type=\"{ty}\" Name=\"a\" format=\"ascii\">\n {text}\n</DataArray>")
        };
        // ascii needs no byte order.
        let vtk = "type=\"ImageData\" version=\"0.1\"";
        let v = read(&write(&dir, "ascii.vti", &file(vtk, extent, "", &ascii("UInt8", "3 29\n 0"), None))).unwrap();
        assert_eq!(all_scalars(&v), [3, 29, 0]);
        let v = read(&write(&dir, "ascii16.vti", &file(vtk, extent, "", &ascii("Int16", "-100 0 155"), None))).unwrap();
        assert_eq!(all_scalars(&v), [0, 100, 255]);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn reads_appended_raw_data_and_picks_the_scalars_array() {
        let dir = temp_dir("vti_appended");
        let data = labels();
        let floats: Vec<u8> = (0..60).flat_map(|i| (i as f32 * 0.5).to_le_bytes()).collect();
        for o in [
            VTK,
            Opts { header64: true, ..VTK },
            Opts { block: Some(32), ..VTK },
            Opts { header64: true, block: Some(7), joined: false },
        ] {
            let (h1, b1) = binary(&floats, o);
            let (h2, b2) = binary(&data, o);
            let first = [h1, b1].concat();
            let appended = [first.clone(), h2, b2].concat();
            let arrays = format!(
                "<DataArray type=\"Float32\" Name=\"f\" format=\"appended\" offset=\"0\"/>\n\
                 <DataArray Name='labels' offset = '{}' type=\"UInt8\" format=\"appended\" NumberOfComponents=\"1\"/>",
                first.len()
            );
            let bytes = file(&vtk_attrs(o), EXTENT, "Scalars=\"labels\"", &arrays, Some(&appended));
            let v = read(&write(&dir, "a.vti", &bytes)).unwrap_or_else(|e| panic!("{o:?}: {e}"));
            assert_eq!(all_scalars(&v), data, "{o:?}");
            // Without Scalars the first array is taken: 0.0..29.5 windowed.
            let bytes = file(&vtk_attrs(o), EXTENT, "", &arrays, Some(&appended));
            let v = read(&write(&dir, "b.vti", &bytes)).unwrap();
            let s = all_scalars(&v);
            assert_eq!((s[0], s[1], s[30], s[59]), (0, 4, 130, 255), "{o:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn comments_quotes_and_entities_are_understood() {
        let dir = temp_dir("vti_xml");
        let data = labels();
        let text = inline_text(&data, VTK);
        let bytes = format!(
            "<?xml version=\"1.0\"?>\n<!-- a <comment> -->\n<VTKFile byte_order='LittleEndian' type = \"ImageData\">\
             <ImageData><Piece Extent=\"{EXTENT}\"><!-- x --><PointData Scalars=\"a&amp;b\">\
             <DataArray type=\"UInt8\" Name=\"other\" format=\"binary\">{}</DataArray>\
             <DataArray format=\"binary\" Name=\"a&amp;b\" type=\"UInt8\">\n{text}\n</DataArray></PointData></Piece></ImageData></VTKFile>",
            inline_text(&[0; 60], VTK)
        );
        let v = read(&write(&dir, "x.vti", bytes.as_bytes())).unwrap();
        assert_eq!(all_scalars(&v), data);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn malformed_files_are_one_line_errors_naming_the_file() {
        let dir = temp_dir("vti_bad");
        let data = labels();
        let z = Opts { block: Some(16), ..VTK };
        let good = |o: Opts| file(&vtk_attrs(o), EXTENT, "", &inline("UInt8", "l", &inline_text(&data, o)), None);
        let s = |o: Opts| String::from_utf8(good(o)).unwrap();
        let mut n = 0;
        let mut check = |bytes: &[u8], want: &str| {
            n += 1;
            let name = format!("bad{n}.vti");
            let e = read(&write(&dir, &name, bytes)).unwrap_err().to_string();
            assert!(e.contains(&name) && e.contains(want) && !e.contains('\n'), "want {want:?}: {e}");
        };
        check(b"", "no <VTKFile>");
        check(b"<Foo/>", "root element is <Foo>");
        check(s(VTK).replace("ImageData\" version", "PolyData\" version").as_bytes(), "a VTK PolyData file");
        check(s(VTK).replace("LittleEndian", "BigEndian").as_bytes(), "BigEndian");
        check(s(VTK).replace(" byte_order=\"LittleEndian\"", "").as_bytes(), "no byte_order");
        check(s(VTK).replace("UInt32", "Int32").as_bytes(), "header_type Int32");
        check(s(z).replace("vtkZLib", "vtkLZ4").as_bytes(), "compressor vtkLZ4DataCompressor");
        check(s(VTK).replace("<Piece Extent", "<Piece Extnt").as_bytes(), "<Piece> has no Extent");
        check(s(VTK).replace("<Piece Extent=\"0 2", "<Piece Extent=\"3 2").as_bytes(), "axis x runs from 3 to 2");
        check(s(VTK).replace("<Piece Extent=\"0 2", "<Piece Extent=\"0 x").as_bytes(), "bad Extent");
        check(
            s(VTK).replace("<Piece Extent=\"0 2 -1 2", "<Piece Extent=\"0 2 0 599").as_bytes(),
            "axis y is 600 voxels",
        );
        check(s(VTK).replace("<Piece Extent=\"0 2 -1 2 5 9", "<Piece Extent=\"0 2 -1 2 5").as_bytes(), "six integers");
        check(s(VTK).replace("UInt8", "Int64").as_bytes(), "type Int64");
        check(s(VTK).replace("type=\"UInt8\"", "").as_bytes(), "<DataArray> has no type");
        check(s(VTK).replace("format=\"binary\"", "format=\"hex\"").as_bytes(), "format \"hex\"");
        check(s(VTK).replace("Name=\"l\"", "Name=\"l\" NumberOfComponents=\"3\"").as_bytes(), "3 components");
        check(
            s(VTK).replace("<PointData ", "<PointData Scalars=\"m\" ").as_bytes(),
            "Scalars=\"m\"> names no DataArray",
        );
        check(s(VTK).replace("<PointData >", "<PointData/>").replace("</PointData>", "").as_bytes(), "no DataArray");
        check(s(VTK).replace("</CellData>", "</Cell>").as_bytes(), "</Cell> at byte");
        check(s(VTK).replace("Name=\"l\"", "Name=l").as_bytes(), "not quoted");
        check(s(VTK).replace("</VTKFile>", "").as_bytes(), "<VTKFile> is never closed");
        check(s(VTK).replace("<PointData >", "").replace("</PointData>", "").as_bytes(), "no <PointData>");
        let t = inline_text(&data, VTK);
        check(s(VTK).replace(&t, &t[..t.len() - 8]).as_bytes(), "truncated");
        check(s(VTK).replace(&t, &t[..6]).as_bytes(), "truncated");
        check(s(VTK).replace(&t, &format!("{}*{}", &t[..20], &t[21..])).as_bytes(), "bad base64");
        check(s(VTK).replace(&t, &inline_text(&data[..59], VTK)).as_bytes(), "holds 59 bytes");
        let tz = inline_text(&data, z);
        check(s(z).replace(&tz, &tz[..tz.len() - 12]).as_bytes(), "truncated");
        check(s(z).replace(&tz, &inline_text(&data[..50], z)).as_bytes(), "does not make the 60 bytes");
        // A corrupted zlib stream: flip the data's first byte (the zlib header).
        let (h, mut b) = binary(&data, z);
        b[0] ^= 0xff;
        check(s(z).replace(&tz, &(enc(&h) + &enc(&b))).as_bytes(), "does not decompress");
        let nan: Vec<u8> = [1.0f32, f32::NAN, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
        check(
            &file(&vtk_attrs(VTK), "0 2 0 0 0 0", "", &inline("Float32", "f", &inline_text(&nan, VTK)), None),
            "value 1 is NaN",
        );
        let app = "<DataArray type=\"UInt8\" Name=\"a\" format=\"appended\" offset=\"0\"/>";
        check(&file(&vtk_attrs(VTK), EXTENT, "", app, None), "no <AppendedData");
        let (h, b) = binary(&data, VTK);
        let raw = [h, b].concat();
        check(&file(&vtk_attrs(VTK), EXTENT, "", &app.replace("\"0\"", "\"99999\""), Some(&raw)), "beyond the end");
        check(&file(&vtk_attrs(VTK), EXTENT, "", &app.replace(" offset=\"0\"", ""), Some(&raw)), "no offset");
        check(&file(&vtk_attrs(VTK), EXTENT, "", app, Some(&raw[..30])), "truncated");
        let b64app = String::from_utf8(file(&vtk_attrs(VTK), EXTENT, "", app, Some(&raw))).unwrap_or_default();
        check(b64app.replace("encoding=\"raw\"", "encoding=\"base64\"").as_bytes(), "encoding=\"base64\"");
        let e = read(&dir.join("absent.vti")).unwrap_err().to_string();
        assert!(e.contains("absent.vti") && e.contains("cannot open"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn never_panics_on_truncated_or_mangled_files() {
        let data = labels();
        for o in [Opts { block: Some(16), ..VTK }, Opts { header64: true, ..VTK }] {
            let good = file(&vtk_attrs(o), EXTENT, "", &inline("UInt8", "l", &inline_text(&data, o)), None);
            for len in 0..good.len() {
                let _ = parse(&good[..len]);
            }
            for i in 0..good.len() {
                for x in [1u8, 0x20, 0xff] {
                    let mut b = good.clone();
                    b[i] ^= x;
                    let _ = parse(&b);
                }
            }
            // And in appended form, where the header words are raw bytes.
            let (h, b) = binary(&data, o);
            let raw = [h, b].concat();
            let app = "<DataArray type=\"UInt8\" Name=\"a\" format=\"appended\" offset=\"0\"/>";
            let good = file(&vtk_attrs(o), EXTENT, "", app, Some(&raw));
            let at = good.len() - raw.len() - 30;
            for i in at..good.len() {
                for x in [1u8, 0x80, 0xff] {
                    let mut b = good.clone();
                    b[i] ^= x;
                    let _ = parse(&b);
                }
            }
        }
    }

    #[test]
    fn reads_the_fetched_frog_tissues() {
        let path = fetched("frog_tissues.vti");
        let t = std::time::Instant::now();
        let v = read(&path).unwrap();
        let elapsed = t.elapsed();
        assert_eq!(v.dims(), [500, 470, 136]);
        assert_eq!(v.sides(), [512, 512, 256]);
        let Voxels::Scalar8 { values, .. } = v.voxels() else { panic!("not a scalar volume") };
        let mut hist = [0u64; 256];
        values.iter().for_each(|&s| hist[s as usize] += 1);
        // Labels verbatim: 0..=29, with the counts of the file (padding adds to label 0).
        assert_eq!(hist.iter().rposition(|&c| c > 0), Some(29));
        assert_eq!(hist[1..].iter().sum::<u64>(), 1_154_287);
        assert_eq!((hist[13], hist[29]), (438_052, 40));
        assert_eq!(v.scalar_at(250, 235, 68), Some(6));
        eprintln!("frog_tissues.vti read in {elapsed:?}");
    }
}
