//! Stanford PLY: ASCII, binary little endian and binary big endian.
//!
//! Read: `vertex` x, y, z of any numeric type (finite); optional colours `red green blue
//! [alpha]` (also `diffuse_*`, `r g b a`), integers scaled by their type's maximum, floats
//! taken as 0..=1; optional texture coordinates `u v`, `s t`, `texture_u texture_v` or
//! `texture_s texture_t`. `face` `vertex_indices` (or `vertex_index`) as a list of any
//! integer type, polygons fan-triangulated, plus an optional per-corner `texcoord` float list;
//! `tristrips` `vertex_indices` strips (`-1` restarts) are unrolled. Every other element and
//! property is read and skipped according to its declared type.
//!
//! Header counts are checked against the data: an early error when the data after the
//! header are too short to hold what the header declares, an error when the data run out
//! inside an element, and an error when data are left after the last declared element. In
//! ASCII each element instance must be on a line of its own, which pinpoints a count that
//! lies to the line where the data stop matching the header.

use std::io::{BufRead, Read, Write};
use std::path::Path;

use super::text::{parse_count, parse_f32, parse_f64, parse_i64, show, tokens, LineReader};
use super::{capped_reserve, fmt_f32, fmt_f64, read_full, MeshBuilder};
use crate::error::{Error, Result};
use crate::mesh::attributes::CornerTexcoords;
use crate::mesh::{Attributes, Mesh};

/// The most header bytes accepted before `end_header`.
const MAX_HEADER: u64 = 16 << 20;

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// The type for a header name (both the old `uchar` and the new `uint8` spellings).
    fn from_name(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in bytes in a binary file.
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value that means "full intensity" for a colour of this type.
    fn color_max(self) -> f64 {
        match self {
            Scalar::I8 => 127.0,
            Scalar::U8 => 255.0,
            Scalar::I16 => 32767.0,
            Scalar::U16 => 65535.0,
            Scalar::I32 => 2147483647.0,
            Scalar::U32 => 4294967295.0,
            Scalar::F32 | Scalar::F64 => 1.0,
        }
    }
}

/// A property's type.
#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    fn prop(&self, names: &[&[u8]]) -> Option<usize> {
        names
            .iter()
            .find_map(|n| self.props.iter().position(|p| p.name == *n))
    }

    /// The fewest bytes one instance can take: exact sizes for binary, "0 " per value for
    /// ASCII (lists at least their count).
    fn min_bytes(&self, ascii: bool) -> u64 {
        self.props
            .iter()
            .map(|p| match (p.kind, ascii) {
                (_, true) => 2,
                (Kind::Scalar(s), false) => s.size() as u64,
                (Kind::List { count, .. }, false) => count.size() as u64,
            })
            .sum()
    }

    fn display_name(&self) -> String {
        show(&self.name)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

/// A value read from the data: integers exactly, floats as `f64` (exact for `float`).
#[derive(Debug, Clone, Copy)]
enum Val {
    Int(i64),
    Float(f64),
}

impl Val {
    fn as_f64(self) -> f64 {
        match self {
            Val::Int(i) => i as f64,
            Val::Float(f) => f,
        }
    }
}

/// Where a value comes from: the text of an ASCII body or the bytes of a binary one.
trait Source {
    /// Starts reading the instances of `elem` (names it in later errors).
    fn start_element(&mut self, elem: &Element);
    /// Starts instance `index` of the current element.
    fn begin(&mut self, index: u64) -> Result<()>;
    /// The next value, of type `ty`.
    fn value(&mut self, ty: Scalar) -> Result<Val>;
    /// Ends the current instance (ASCII: nothing may be left on its line).
    fn end(&mut self) -> Result<()>;
    /// Checks that nothing follows the last declared element.
    fn finish(&mut self) -> Result<()>;
    /// Location of the current instance for errors ("line 12" / "vertex 7").
    fn here(&self) -> String;
    /// An error at the current instance.
    fn err(&self, msg: String) -> Error;
}

/// The text body of an ASCII PLY, one element instance per line.
struct AsciiSource<'p, R> {
    lines: LineReader<'p, R>,
    path: &'p Path,
    line: Vec<u8>,
    spans: Vec<(usize, usize)>,
    next: usize,
    elem: String,
    index: u64,
    count: u64,
}

impl<R: BufRead> Source for AsciiSource<'_, R> {
    fn start_element(&mut self, elem: &Element) {
        self.elem = elem.display_name();
        self.count = elem.count;
    }

    fn begin(&mut self, index: u64) -> Result<()> {
        self.index = index;
        let next_no = self.lines.line_no() + 1;
        let Some((_, l)) = self.lines.next_significant()? else {
            return Err(Error::parse(
                self.path,
                Some(format!("line {next_no}")),
                format!(
                    "file ends at {} {index} of the {} the header declares (truncated file, or the header's count is too large)",
                    self.elem, self.count
                ),
            ));
        };
        self.line.clear();
        self.line.extend_from_slice(l);
        self.spans.clear();
        let base = self.line.as_ptr() as usize;
        for t in tokens(&self.line) {
            let start = t.as_ptr() as usize - base;
            self.spans.push((start, start + t.len()));
        }
        self.next = 0;
        Ok(())
    }

    fn value(&mut self, ty: Scalar) -> Result<Val> {
        let Some(&(a, b)) = self.spans.get(self.next) else {
            return Err(self.err(format!(
                "the line ends after {} value{}, before all the properties the header declares",
                self.spans.len(),
                if self.spans.len() == 1 { "" } else { "s" }
            )));
        };
        self.next += 1;
        let tok = &self.line[a..b];
        let v = match ty {
            Scalar::F32 => parse_f32(tok).map(|f| Val::Float(f64::from(f))),
            Scalar::F64 => parse_f64(tok).map(Val::Float),
            _ => parse_i64(tok).map(Val::Int),
        };
        v.map_err(|m| self.err(m))
    }

    fn end(&mut self) -> Result<()> {
        let extra = self.spans.len() - self.next.min(self.spans.len());
        if extra > 0 {
            return Err(self.err(format!(
                "{extra} more value{} on the line than the header's properties declare (do the header's counts match the data?)",
                if extra == 1 { "" } else { "s" }
            )));
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        if let Some((n, _)) = self.lines.next_significant()? {
            return Err(Error::parse(
                self.path,
                Some(format!("line {n}")),
                "data after the last element the header declares (is a header count too small?)",
            ));
        }
        Ok(())
    }

    fn here(&self) -> String {
        format!("line {}", self.lines.line_no())
    }

    fn err(&self, msg: String) -> Error {
        Error::parse(
            self.path,
            Some(self.here()),
            format!("{} {}: {msg}", self.elem, self.index),
        )
    }
}

/// The byte body of a binary PLY.
struct BinarySource<'p, R> {
    inner: R,
    path: &'p Path,
    big_endian: bool,
    offset: u64,
    elem: String,
    index: u64,
    count: u64,
}

impl<R: Read> Source for BinarySource<'_, R> {
    fn start_element(&mut self, elem: &Element) {
        self.elem = elem.display_name();
        self.count = elem.count;
    }

    fn begin(&mut self, index: u64) -> Result<()> {
        self.index = index;
        Ok(())
    }

    fn value(&mut self, ty: Scalar) -> Result<Val> {
        let mut buf = [0u8; 8];
        let n = ty.size();
        // read_exact has a fast path in BufReader; a short read is the end of the data.
        if let Err(e) = self.inner.read_exact(&mut buf[..n]) {
            if e.kind() != std::io::ErrorKind::UnexpectedEof {
                return Err(Error::io(self.path, e));
            }
            return Err(self.err(format!(
                "file ends {} to {} bytes into the binary data, inside element {} of the {} '{}' elements the header declares (binary payload too short: truncated file, or the header's count is too large)",
                self.offset,
                self.offset + n as u64,
                self.index,
                self.count,
                self.elem
            )));
        }
        self.offset += n as u64;
        if self.big_endian {
            buf[..n].reverse();
        }
        let [b0, b1, b2, b3, ..] = buf;
        Ok(match ty {
            Scalar::I8 => Val::Int(i64::from(b0 as i8)),
            Scalar::U8 => Val::Int(i64::from(b0)),
            Scalar::I16 => Val::Int(i64::from(i16::from_le_bytes([b0, b1]))),
            Scalar::U16 => Val::Int(i64::from(u16::from_le_bytes([b0, b1]))),
            Scalar::I32 => Val::Int(i64::from(i32::from_le_bytes([b0, b1, b2, b3]))),
            Scalar::U32 => Val::Int(i64::from(u32::from_le_bytes([b0, b1, b2, b3]))),
            Scalar::F32 => Val::Float(f64::from(f32::from_le_bytes([b0, b1, b2, b3]))),
            Scalar::F64 => Val::Float(f64::from_le_bytes(buf)),
        })
    }

    fn end(&mut self) -> Result<()> {
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        let mut probe = [0u8; 4096];
        let mut extra = 0u64;
        loop {
            let n = read_full(&mut self.inner, &mut probe).map_err(|e| Error::io(self.path, e))?;
            extra += n as u64;
            if n < probe.len() || extra >= 1 << 20 {
                break;
            }
        }
        if extra > 0 {
            return Err(Error::parse(
                self.path,
                Some(format!("byte {} after the header", self.offset)),
                format!(
                    "{}{extra} byte{} of data after the last element the header declares (is a header count too small?)",
                    if extra >= 1 << 20 { "at least " } else { "" },
                    if extra == 1 { "" } else { "s" }
                ),
            ));
        }
        Ok(())
    }

    fn here(&self) -> String {
        format!("{} {}", self.elem, self.index)
    }

    fn err(&self, msg: String) -> Error {
        Error::parse(self.path, Some(self.here()), msg)
    }
}

/// Reads a PLY; `byte_len` caps reservations and catches header counts the data cannot hold.
pub(super) fn read<R: BufRead>(reader: R, path: &Path, byte_len: u64) -> Result<Mesh> {
    let mut lines = LineReader::new(reader, path);
    let (encoding, elements) = read_header(&mut lines, path)?;
    let body = byte_len.saturating_sub(lines.consumed());
    let ascii = encoding == Encoding::Ascii;

    // The data must at least hold what the header declares.
    let mut need: u64 = 0;
    for e in &elements {
        need = need.saturating_add(e.count.saturating_mul(e.min_bytes(ascii)));
    }
    let need = if ascii { need.saturating_sub(1) } else { need };
    if need > body {
        let listing: Vec<String> = elements
            .iter()
            .map(|e| format!("{} {}", e.count, e.display_name()))
            .collect();
        return Err(Error::parse(
            path,
            None,
            format!(
                "the header declares {} (at least {need} bytes of data) but only {body} bytes follow it (truncated file, or the header's counts are too large)",
                listing.join(", ")
            ),
        ));
    }

    match encoding {
        Encoding::Ascii => {
            let mut src = AsciiSource {
                lines,
                path,
                line: Vec::new(),
                spans: Vec::new(),
                next: 0,
                elem: String::new(),
                index: 0,
                count: 0,
            };
            read_body(&mut src, &elements, path, body, true)
        }
        Encoding::BinaryLe | Encoding::BinaryBe => {
            let mut src = BinarySource {
                inner: lines.into_inner(),
                path,
                big_endian: encoding == Encoding::BinaryBe,
                offset: 0,
                elem: String::new(),
                index: 0,
                count: 0,
            };
            read_body(&mut src, &elements, path, body, false)
        }
    }
}

/// Parses the header up to `end_header`.
fn read_header<R: BufRead>(
    lines: &mut LineReader<'_, R>,
    path: &Path,
) -> Result<(Encoding, Vec<Element>)> {
    let perr = |line: u64, m: String| Error::parse(path, Some(format!("line {line}")), m);
    match lines.next_line()? {
        Some((_, l)) if l == b"ply" => {}
        _ => {
            return Err(perr(
                1,
                "not a PLY file: it does not start with the 'ply' magic line".into(),
            ))
        }
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let consumed = lines.consumed();
        let next_no = lines.line_no() + 1;
        let Some((n, l)) = lines.next_line()? else {
            return Err(perr(
                next_no,
                "file ends inside the header (no 'end_header' line)".into(),
            ));
        };
        if consumed > MAX_HEADER {
            return Err(perr(
                n,
                format!(
                    "header is longer than {} MiB: not a PLY header",
                    MAX_HEADER >> 20
                ),
            ));
        }
        let t: Vec<&[u8]> = tokens(l).collect();
        match t.first().copied() {
            None => {}
            Some(b"comment" | b"obj_info") => {}
            Some(b"end_header") => break,
            Some(b"format") => {
                encoding = Some(match t.get(1).copied() {
                    Some(b"ascii") => Encoding::Ascii,
                    Some(b"binary_little_endian") => Encoding::BinaryLe,
                    Some(b"binary_big_endian") => Encoding::BinaryBe,
                    other => {
                        return Err(perr(
                            n,
                            format!(
                                "unknown PLY format '{}' (expected ascii, binary_little_endian or binary_big_endian)",
                                show(other.unwrap_or_default())
                            ),
                        ))
                    }
                });
                match t.get(2).copied() {
                    Some(v) if v.starts_with(b"1") => {}
                    other => {
                        return Err(perr(
                            n,
                            format!(
                                "unsupported PLY version '{}' (expected 1.0)",
                                show(other.unwrap_or_default())
                            ),
                        ))
                    }
                }
            }
            Some(b"element") => {
                let (Some(name), Some(count), None) = (t.get(1), t.get(2), t.get(3)) else {
                    return Err(perr(n, "expected 'element NAME COUNT'".into()));
                };
                let count = parse_count(count, "element count").map_err(|m| perr(n, m))?;
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    props: Vec::new(),
                });
            }
            Some(b"property") => {
                let Some(elem) = elements.last_mut() else {
                    return Err(perr(n, "'property' before any 'element'".into()));
                };
                let ty = |tok: Option<&&[u8]>| {
                    let tok = tok.copied().unwrap_or_default();
                    Scalar::from_name(tok)
                        .ok_or_else(|| perr(n, format!("unknown property type '{}'", show(tok))))
                };
                let (kind, name) = if t.get(1).copied() == Some(b"list") {
                    let count = ty(t.get(2))?;
                    let item = ty(t.get(3))?;
                    if !count.is_int() {
                        return Err(perr(
                            n,
                            "a list's count type must be an integer type".into(),
                        ));
                    }
                    (Kind::List { count, item }, t.get(4))
                } else {
                    (Kind::Scalar(ty(t.get(1))?), t.get(2))
                };
                let Some(name) = name else {
                    return Err(perr(n, "property has no name".into()));
                };
                elem.props.push(Property {
                    name: name.to_vec(),
                    kind,
                });
            }
            Some(other) => {
                return Err(perr(
                    n,
                    format!("unknown header line starting with '{}'", show(other)),
                ))
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(Error::parse(path, None, "the header has no 'format' line"));
    };
    Ok((encoding, elements))
}

/// What the reader does with each element.
enum Role {
    Vertex(VertexPlan),
    Face(FacePlan),
    Strips(usize),
    Skip,
}

/// Which vertex properties hold what.
struct VertexPlan {
    xyz: [usize; 3],
    rgba: Option<[Option<(usize, Scalar)>; 4]>,
    uv: Option<[usize; 2]>,
}

/// Which face properties hold what.
struct FacePlan {
    indices: usize,
    texcoord: Option<usize>,
}

fn scalar_prop(e: &Element, i: usize) -> Option<Scalar> {
    match e.props.get(i)?.kind {
        Kind::Scalar(s) => Some(s),
        Kind::List { .. } => None,
    }
}

/// Decides each element's role and checks that its properties have usable types.
fn plan(e: &Element, path: &Path) -> Result<Role> {
    let herr = |m: String| Error::parse(path, Some("header".into()), m);
    match e.name.as_slice() {
        b"vertex" => {
            let mut xyz = [0usize; 3];
            for (k, n) in [&b"x"[..], b"y", b"z"].iter().enumerate() {
                let Some(i) = e.prop(&[n]) else {
                    return Err(herr(format!(
                        "element 'vertex' has no property '{}'",
                        show(n)
                    )));
                };
                if scalar_prop(e, i).is_none() {
                    return Err(herr(format!(
                        "vertex property '{}' is a list, not a number",
                        show(n)
                    )));
                }
                xyz[k] = i;
            }
            let channel = |names: &[&[u8]]| {
                e.prop(names)
                    .and_then(|i| scalar_prop(e, i).map(|s| (i, s)))
            };
            let r = channel(&[b"red", b"diffuse_red", b"r"]);
            let g = channel(&[b"green", b"diffuse_green", b"g"]);
            let b = channel(&[b"blue", b"diffuse_blue", b"b"]);
            let a = channel(&[b"alpha", b"diffuse_alpha", b"a"]);
            let rgba = (r.is_some() && g.is_some() && b.is_some()).then_some([r, g, b, a]);
            let mut uv = None;
            for (un, vn) in [
                (&b"u"[..], &b"v"[..]),
                (b"s", b"t"),
                (b"texture_u", b"texture_v"),
                (b"texture_s", b"texture_t"),
            ] {
                if let (Some(ui), Some(vi)) = (e.prop(&[un]), e.prop(&[vn])) {
                    if scalar_prop(e, ui).is_some() && scalar_prop(e, vi).is_some() {
                        uv = Some([ui, vi]);
                        break;
                    }
                }
            }
            Ok(Role::Vertex(VertexPlan { xyz, rgba, uv }))
        }
        b"face" => {
            let Some(indices) = e.prop(&[b"vertex_indices", b"vertex_index"]) else {
                return Err(herr(
                    "element 'face' has no 'vertex_indices' (or 'vertex_index') list".into(),
                ));
            };
            match e.props[indices].kind {
                Kind::List { item, .. } if item.is_int() => {}
                _ => {
                    return Err(herr(
                        "face 'vertex_indices' must be a list of integers".into(),
                    ))
                }
            }
            let texcoord = e
                .prop(&[b"texcoord"])
                .filter(|&i| matches!(e.props[i].kind, Kind::List { .. }));
            Ok(Role::Face(FacePlan { indices, texcoord }))
        }
        b"tristrips" => {
            let Some(indices) = e.prop(&[b"vertex_indices", b"vertex_index"]) else {
                return Ok(Role::Skip);
            };
            match e.props[indices].kind {
                Kind::List { item, .. } if item.is_int() => Ok(Role::Strips(indices)),
                _ => Err(herr(
                    "tristrips 'vertex_indices' must be a list of integers".into(),
                )),
            }
        }
        _ => Ok(Role::Skip),
    }
}

/// Reads every element's data from `src` into a mesh.
fn read_body<S: Source>(
    src: &mut S,
    elements: &[Element],
    path: &Path,
    body: u64,
    ascii: bool,
) -> Result<Mesh> {
    let roles: Vec<Role> = elements
        .iter()
        .map(|e| plan(e, path))
        .collect::<Result<_>>()?;
    let Some(vi) = elements.iter().position(|e| e.name == b"vertex") else {
        return Err(Error::parse(
            path,
            Some("header".into()),
            "no 'vertex' element",
        ));
    };
    let nv = elements[vi].count;
    if nv > u64::from(u32::MAX) {
        return Err(Error::parse(
            path,
            Some("header".into()),
            format!("{nv} vertices: too many for 32-bit face indices"),
        ));
    }

    let mut b = MeshBuilder::default();
    let mut colors: Option<Vec<[f32; 4]>> = None;
    let mut uvs: Option<Vec<[f32; 2]>> = None;
    let mut corner: Option<CornerTexcoords> = None;
    let mut values: Vec<Val> = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    let mut poly_uv: Vec<f32> = Vec::new();

    for (e, role) in elements.iter().zip(&roles) {
        let reserve = capped_reserve(e.count, e.min_bytes(ascii), body);
        match role {
            Role::Vertex(p) => {
                b.positions.reserve(reserve);
                if p.rgba.is_some() {
                    colors = Some(Vec::with_capacity(reserve));
                }
                if p.uv.is_some() {
                    uvs = Some(Vec::with_capacity(reserve));
                }
            }
            Role::Face(p) => {
                b.faces.reserve(reserve);
                if p.texcoord.is_some() && corner.is_none() {
                    // Faces read so far (from a tristrips element) have no corner values.
                    corner = Some(CornerTexcoords {
                        uvs: Vec::new(),
                        corners: vec![[CornerTexcoords::NONE; 3]; b.faces.len()],
                    });
                }
            }
            _ => {}
        }
        if e.props.is_empty() {
            // Nothing to read, however large the count: skipping the loop keeps a header
            // such as "element junk 18446744073709551615" from spinning for ages.
            continue;
        }
        src.start_element(e);
        for i in 0..e.count {
            src.begin(i)?;
            match role {
                Role::Vertex(p) => {
                    values.clear();
                    for prop in &e.props {
                        values.push(read_prop(src, prop.kind)?);
                    }
                    src.end()?;
                    let mut pos = [0f64; 3];
                    for k in 0..3 {
                        let v = values[p.xyz[k]].as_f64();
                        if !v.is_finite() {
                            return Err(src.err(format!(
                                "coordinate {} = {v} is not finite (NaN and infinity are not allowed)",
                                ["x", "y", "z"][k]
                            )));
                        }
                        pos[k] = v;
                    }
                    if let (Some(rgba), Some(cs)) = (&p.rgba, &mut colors) {
                        let mut c = [1f32; 4];
                        for (k, ch) in rgba.iter().enumerate() {
                            if let Some((pi, ty)) = ch {
                                c[k] = (values[*pi].as_f64() / ty.color_max()) as f32;
                            }
                        }
                        cs.push(c);
                    }
                    if let (Some([ui, vi]), Some(t)) = (p.uv, &mut uvs) {
                        t.push([values[ui].as_f64() as f32, values[vi].as_f64() as f32]);
                    }
                    b.push_vertex(path, pos, || Some(src.here()))?;
                }
                Role::Face(p) => {
                    poly.clear();
                    poly_uv.clear();
                    for (pi, prop) in e.props.iter().enumerate() {
                        if pi == p.indices {
                            read_indices(src, prop.kind, nv, false, &mut poly)?;
                        } else if Some(pi) == p.texcoord {
                            read_floats(src, prop.kind, &mut poly_uv)?;
                        } else {
                            read_prop(src, prop.kind)?;
                        }
                    }
                    src.end()?;
                    if poly.len() < 3 {
                        return Err(src.err(format!(
                            "has {} vert{} (at least 3 are needed)",
                            poly.len(),
                            if poly.len() == 1 { "ex" } else { "ices" }
                        )));
                    }
                    let first = b.faces.len();
                    for w in poly[1..].windows(2) {
                        b.faces.push([poly[0], w[0], w[1]]);
                    }
                    if let Some(ct) = &mut corner {
                        let k = poly.len();
                        if !poly_uv.is_empty() && poly_uv.len() != 2 * k {
                            return Err(src.err(format!(
                                "'texcoord' has {} values for {k} corners (expected {})",
                                poly_uv.len(),
                                2 * k
                            )));
                        }
                        let n_tris = b.faces.len() - first;
                        if poly_uv.is_empty() {
                            ct.corners
                                .extend(std::iter::repeat_n([CornerTexcoords::NONE; 3], n_tris));
                        } else {
                            let base = u32::try_from(ct.uvs.len())
                                .ok()
                                .filter(|&v| v.checked_add(k as u32).is_some_and(|e| e < u32::MAX))
                                .ok_or_else(|| {
                                    src.err(
                                        "too many texture coordinates for 32-bit indices".into(),
                                    )
                                })?;
                            ct.uvs.extend(poly_uv.chunks_exact(2).map(|c| [c[0], c[1]]));
                            for j in 1..k as u32 - 1 {
                                ct.corners.push([base, base + j, base + j + 1]);
                            }
                        }
                    }
                }
                Role::Strips(ip) => {
                    poly.clear();
                    for (pi, prop) in e.props.iter().enumerate() {
                        if pi == *ip {
                            read_indices(src, prop.kind, nv, true, &mut poly)?;
                        } else {
                            read_prop(src, prop.kind)?;
                        }
                    }
                    src.end()?;
                    let before = b.faces.len();
                    unroll_strips(&poly, &mut b.faces);
                    if let Some(ct) = &mut corner {
                        let n = b.faces.len() - before;
                        ct.corners
                            .extend(std::iter::repeat_n([CornerTexcoords::NONE; 3], n));
                    }
                }
                Role::Skip => {
                    for prop in &e.props {
                        read_prop(src, prop.kind)?;
                    }
                    src.end()?;
                }
            }
        }
    }
    src.finish()?;

    let attributes = Attributes {
        colors,
        texcoords: uvs,
        corner_texcoords: corner.filter(|c| !c.uvs.is_empty()),
    };
    b.finish(path, attributes)
}

/// Reads and discards (or returns, for scalars) one property.
fn read_prop<S: Source>(src: &mut S, kind: Kind) -> Result<Val> {
    match kind {
        Kind::Scalar(s) => src.value(s),
        Kind::List { count, item } => {
            let n = list_len(src, count)?;
            for _ in 0..n {
                src.value(item)?;
            }
            Ok(Val::Int(n as i64))
        }
    }
}

/// Reads a list's length, refusing a negative one.
fn list_len<S: Source>(src: &mut S, count: Scalar) -> Result<u64> {
    match src.value(count)? {
        Val::Int(n) if n >= 0 => Ok(n as u64),
        Val::Int(n) => Err(src.err(format!("list length {n} is negative"))),
        Val::Float(f) => Err(src.err(format!("list length {f} is not an integer"))),
    }
}

/// Reads a list of floats into `out` (face `texcoord`).
fn read_floats<S: Source>(src: &mut S, kind: Kind, out: &mut Vec<f32>) -> Result<()> {
    match kind {
        Kind::Scalar(s) => {
            src.value(s)?;
        }
        Kind::List { count, item } => {
            let n = list_len(src, count)?;
            for _ in 0..n {
                out.push(src.value(item)?.as_f64() as f32);
            }
        }
    }
    Ok(())
}

/// Reads a vertex-index list into `out`, checking each index against the `nv` vertices
/// the header declares. In strips (`strip`), -1 is kept (as `u32::MAX`) as a restart.
fn read_indices<S: Source>(
    src: &mut S,
    kind: Kind,
    nv: u64,
    strip: bool,
    out: &mut Vec<u32>,
) -> Result<()> {
    let Kind::List { count, item } = kind else {
        return Err(src.err("'vertex_indices' is not a list".into()));
    };
    let n = list_len(src, count)?;
    for _ in 0..n {
        let v = match src.value(item)? {
            Val::Int(v) => v,
            Val::Float(f) => return Err(src.err(format!("vertex index {f} is not an integer"))),
        };
        if strip && v == -1 {
            out.push(u32::MAX);
            continue;
        }
        if v < 0 {
            return Err(src.err(format!("vertex index {v} is negative")));
        }
        if v as u64 >= nv {
            return Err(src.err(format!(
                "vertex index {v} is out of range: the header declares {nv} vertices (indices start at 0)"
            )));
        }
        out.push(v as u32);
    }
    Ok(())
}

/// Unrolls triangle strips (`u32::MAX` = restart) with alternating winding. Triangles with a
/// repeated vertex are the strip's stitching, not faces, and are left out.
fn unroll_strips(strip: &[u32], faces: &mut Vec<[u32; 3]>) {
    for run in strip.split(|&v| v == u32::MAX) {
        for (j, w) in run.windows(3).enumerate() {
            let (a, b, c) = (w[0], w[1], w[2]);
            if a == b || b == c || a == c {
                continue;
            }
            faces.push(if j % 2 == 0 { [a, b, c] } else { [b, a, c] });
        }
    }
}

/// What the writer puts in the header.
struct Layout {
    colors: Option<Vec<[u8; 4]>>,
    alpha: bool,
    uv: bool,
    corner_uv: bool,
    index_type: &'static str,
}

fn layout(mesh: &Mesh) -> Layout {
    let colors = mesh.attributes.colors.as_ref().map(|cs| {
        cs.iter()
            .map(|c| c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect::<Vec<_>>()
    });
    let alpha = colors
        .as_ref()
        .is_some_and(|cs| cs.iter().any(|c| c[3] != 255));
    let uv = mesh.attributes.texcoords.is_some();
    let corner_uv = !uv && mesh.attributes.corner_texcoords.is_some();
    let index_type = if mesh.positions.len() > i32::MAX as usize {
        "uint"
    } else {
        "int"
    };
    Layout {
        colors,
        alpha,
        uv,
        corner_uv,
        index_type,
    }
}

fn write_header(w: &mut dyn Write, mesh: &Mesh, l: &Layout, format: &str) -> std::io::Result<()> {
    writeln!(w, "ply")?;
    writeln!(w, "format {format} 1.0")?;
    writeln!(w, "comment written by tvdenoise")?;
    writeln!(w, "element vertex {}", mesh.positions.len())?;
    for c in ["x", "y", "z"] {
        writeln!(w, "property double {c}")?;
    }
    if l.colors.is_some() {
        for c in ["red", "green", "blue"] {
            writeln!(w, "property uchar {c}")?;
        }
        if l.alpha {
            writeln!(w, "property uchar alpha")?;
        }
    }
    if l.uv {
        writeln!(w, "property float texture_u")?;
        writeln!(w, "property float texture_v")?;
    }
    writeln!(w, "element face {}", mesh.faces.len())?;
    writeln!(w, "property list uchar {} vertex_indices", l.index_type)?;
    if l.corner_uv {
        writeln!(w, "property list uchar float texcoord")?;
    }
    writeln!(w, "end_header")
}

/// The texture coordinate of corner `k` of face `f` (0, 0 where it has none).
fn corner_uv(ct: &CornerTexcoords, f: usize, k: usize) -> [f32; 2] {
    ct.corners
        .get(f)
        .and_then(|c| ct.uvs.get(c[k] as usize))
        .copied()
        .unwrap_or([0.0; 2])
}

/// Writes binary little-endian PLY: `double` positions (bit-exact), `uchar` colours,
/// `float` texture coordinates.
pub(super) fn write_binary_le(w: &mut dyn Write, mesh: &Mesh) -> std::io::Result<()> {
    let l = layout(mesh);
    write_header(w, mesh, &l, "binary_little_endian")?;
    let uvs = mesh.attributes.texcoords.as_deref();
    let mut rec = Vec::with_capacity(64);
    for (i, p) in mesh.positions.iter().enumerate() {
        rec.clear();
        for c in p {
            rec.extend_from_slice(&c.to_le_bytes());
        }
        if let Some(c) = l.colors.as_ref().and_then(|cs| cs.get(i)) {
            rec.extend_from_slice(&c[..if l.alpha { 4 } else { 3 }]);
        }
        if let Some(t) = uvs.and_then(|t| t.get(i)) {
            rec.extend_from_slice(&t[0].to_le_bytes());
            rec.extend_from_slice(&t[1].to_le_bytes());
        }
        w.write_all(&rec)?;
    }
    let ct = mesh
        .attributes
        .corner_texcoords
        .as_ref()
        .filter(|_| l.corner_uv);
    for (fi, f) in mesh.faces.iter().enumerate() {
        rec.clear();
        rec.push(3);
        for v in f {
            rec.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(ct) = ct {
            rec.push(6);
            for k in 0..3 {
                let uv = corner_uv(ct, fi, k);
                rec.extend_from_slice(&uv[0].to_le_bytes());
                rec.extend_from_slice(&uv[1].to_le_bytes());
            }
        }
        w.write_all(&rec)?;
    }
    Ok(())
}

/// Writes ASCII PLY with the same properties as [`write_binary_le`], numbers with shortest
/// round-trip precision.
pub(super) fn write_ascii(w: &mut dyn Write, mesh: &Mesh) -> std::io::Result<()> {
    let l = layout(mesh);
    write_header(w, mesh, &l, "ascii")?;
    let uvs = mesh.attributes.texcoords.as_deref();
    for (i, p) in mesh.positions.iter().enumerate() {
        write!(w, "{} {} {}", fmt_f64(p[0]), fmt_f64(p[1]), fmt_f64(p[2]))?;
        if let Some(c) = l.colors.as_ref().and_then(|cs| cs.get(i)) {
            write!(w, " {} {} {}", c[0], c[1], c[2])?;
            if l.alpha {
                write!(w, " {}", c[3])?;
            }
        }
        if let Some(t) = uvs.and_then(|t| t.get(i)) {
            write!(w, " {} {}", fmt_f32(t[0]), fmt_f32(t[1]))?;
        }
        writeln!(w)?;
    }
    let ct = mesh
        .attributes
        .corner_texcoords
        .as_ref()
        .filter(|_| l.corner_uv);
    for (fi, f) in mesh.faces.iter().enumerate() {
        write!(w, "3 {} {} {}", f[0], f[1], f[2])?;
        if let Some(ct) = ct {
            write!(w, " 6")?;
            for k in 0..3 {
                let uv = corner_uv(ct, fi, k);
                write!(w, " {} {}", fmt_f32(uv[0]), fmt_f32(uv[1]))?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}
