//! Object File Format (text): `OFF` and the Geomview variants `[ST][C][N][4][n]OFF`.
//!
//! Kept: positions (`4OFF` homogeneous coordinates divided out), `COFF` colours (3 or 4
//! components, 0..=1 floats or 0..=255 integers), `STOFF` texture coordinates; polygons are
//! fan-triangulated. Skipped: `NOFF` normals, per-face colours. `#` comments and blank lines
//! are allowed anywhere. Binary OFF (`OFF BINARY`) is refused.

use std::io::{BufRead, Write};
use std::path::Path;

use super::text::{
    is_off_keyword, parse_coord, parse_count, parse_f32, parse_f64, parse_i64, show, tokens,
    LineReader,
};
use super::{capped_reserve, fmt_f32, fmt_f64, scale_colors_255, MeshBuilder};
use crate::error::{Error, Result};
use crate::mesh::{Attributes, Mesh};

/// What an OFF header keyword announces about each vertex line.
#[derive(Debug, Default, Clone, Copy)]
struct Layout {
    texcoords: bool,
    colors: bool,
    normals: bool,
    homogeneous: bool,
    dimension_given: bool,
}

impl Layout {
    /// Parses `[ST][C][N][4][n]OFF` (the caller checked [`is_off_keyword`]).
    fn from_keyword(tok: &[u8]) -> Layout {
        let mut l = Layout::default();
        let mut rest = tok;
        if let Some(r) = rest.strip_prefix(b"ST") {
            l.texcoords = true;
            rest = r;
        }
        if let Some(r) = rest.strip_prefix(b"C") {
            l.colors = true;
            rest = r;
        }
        if let Some(r) = rest.strip_prefix(b"N") {
            l.normals = true;
            rest = r;
        }
        if let Some(r) = rest.strip_prefix(b"4") {
            l.homogeneous = true;
            rest = r;
        }
        if rest.starts_with(b"n") {
            l.dimension_given = true;
        }
        l
    }
}

/// Reads an OFF file; `byte_len` caps reservations driven by the header's counts.
pub(super) fn read<R: BufRead>(reader: R, path: &Path, byte_len: u64) -> Result<Mesh> {
    let mut lines = LineReader::new(reader, path);
    let perr = |line: u64, m: String| Error::parse(path, Some(format!("line {line}")), m);

    // Header: keyword (optional), dimension for nOFF, then "nv nf [ne]". Tokens may share
    // the keyword's line.
    let mut pending: Vec<Vec<u8>> = Vec::new();
    let Some((first_line, first)) = lines.next_significant()? else {
        return Err(Error::parse(
            path,
            None,
            "file has only comments or blank lines",
        ));
    };
    let first_toks: Vec<Vec<u8>> = tokens(first).map(<[u8]>::to_vec).collect();
    let mut layout = Layout::default();
    match first_toks.first() {
        Some(k) if is_off_keyword(k) => {
            layout = Layout::from_keyword(k);
            pending.extend(first_toks[1..].iter().cloned());
        }
        Some(k) if parse_i64(k).is_ok() => pending.extend(first_toks.iter().cloned()),
        Some(k) => {
            return Err(perr(
                first_line,
                format!(
                    "expected an OFF header ('OFF', 'COFF', 'NOFF', ...) or the vertex and face counts, found '{}'",
                    show(k)
                ),
            ))
        }
        None => {}
    }
    if pending.first().map(Vec::as_slice) == Some(b"BINARY") {
        return Err(perr(
            first_line,
            "binary OFF ('OFF BINARY') is not supported; convert it to text OFF or to PLY".into(),
        ));
    }
    let mut header_line = first_line;
    if layout.dimension_given {
        if pending.is_empty() {
            header_line = next_header_line(&mut lines, &mut pending, path, "the dimension")?;
        }
        let dim = parse_count(&pending.remove(0), "dimension").map_err(|m| perr(header_line, m))?;
        if dim != 3 {
            return Err(perr(
                header_line,
                format!("dimension {dim} is not supported (only 3-D meshes)"),
            ));
        }
    }
    if pending.is_empty() {
        header_line =
            next_header_line(&mut lines, &mut pending, path, "the vertex and face counts")?;
    }
    if pending.len() < 2 || pending.len() > 3 {
        return Err(perr(
            header_line,
            format!(
                "expected the counts 'vertices faces [edges]', found {} value{}",
                pending.len(),
                if pending.len() == 1 { "" } else { "s" }
            ),
        ));
    }
    let nv = parse_count(&pending[0], "vertex count").map_err(|m| perr(header_line, m))?;
    let nf = parse_count(&pending[1], "face count").map_err(|m| perr(header_line, m))?;
    if let Some(ne) = pending.get(2) {
        parse_count(ne, "edge count").map_err(|m| perr(header_line, m))?;
    }
    if nv > u64::from(u32::MAX) {
        return Err(perr(
            header_line,
            format!("{nv} vertices: too many for 32-bit face indices"),
        ));
    }

    let mut b = MeshBuilder::default();
    // A vertex line is at least "0 0 0\n", a face line at least "3 0 1 2\n".
    b.positions.reserve(capped_reserve(nv, 6, byte_len));
    b.faces.reserve(capped_reserve(nf, 8, byte_len));
    let mut colors: Option<Vec<[f32; 4]>> = layout
        .colors
        .then(|| Vec::with_capacity(capped_reserve(nv, 6, byte_len)));
    let mut uvs: Option<Vec<[f32; 2]>> = layout
        .texcoords
        .then(|| Vec::with_capacity(capped_reserve(nv, 6, byte_len)));
    let n_coords = if layout.homogeneous { 4 } else { 3 };
    for i in 0..nv {
        let Some((line_no, line)) = lines.next_significant()? else {
            return Err(perr(
                lines.line_no() + 1,
                format!(
                    "file ends after {i} of the {nv} vertices the header declares (truncated file, or the header's count is too large)"
                ),
            ));
        };
        let at = || Some(format!("line {line_no}"));
        let e = |m: String| Error::parse(path, at(), format!("vertex {i}: {m}"));
        // x y z [w] [normal] [colour] [st] is at most 13 values.
        let mut buf: [&[u8]; 16] = [&[]; 16];
        let mut n_vals = 0;
        for t in tokens(line) {
            if n_vals == buf.len() {
                return Err(e(format!(
                    "more than {} values on a vertex line",
                    buf.len()
                )));
            }
            buf[n_vals] = t;
            n_vals += 1;
        }
        let vals = &buf[..n_vals];
        if vals.len() < n_coords {
            return Err(e(format!(
                "{} value{} where {n_coords} coordinates are needed",
                vals.len(),
                if vals.len() == 1 { "" } else { "s" }
            )));
        }
        let mut p = [0f64; 3];
        for k in 0..3 {
            p[k] = parse_coord(vals[k]).map_err(e)?;
        }
        if layout.homogeneous {
            let w = parse_f64(vals[3]).map_err(e)?;
            if w == 0.0 || !w.is_finite() {
                return Err(e(format!(
                    "homogeneous weight {w} is not usable (must be finite and non-zero)"
                )));
            }
            for c in &mut p {
                *c /= w;
            }
        }
        let mut rest = &vals[n_coords..];
        if layout.normals {
            if rest.len() < 3 {
                return Err(e("the header says NOFF but the normal is missing".into()));
            }
            for t in &rest[..3] {
                parse_f64(t).map_err(e)?;
            }
            rest = &rest[3..];
        }
        let st_len = if layout.texcoords { 2 } else { 0 };
        if rest.len() < st_len {
            return Err(e(
                "the header says STOFF but the texture coordinates are missing".into(),
            ));
        }
        let (color_toks, st_toks) = rest.split_at(rest.len() - st_len);
        if let Some(cs) = &mut colors {
            // NaN marks "not in the file" until scale_colors_255 decides the scale.
            let mut c = [f32::NAN; 4];
            match color_toks.len() {
                3 | 4 => {
                    for (k, t) in color_toks.iter().enumerate() {
                        c[k] = parse_f32(t).map_err(e)?;
                    }
                }
                // A single value is a Geomview colormap index: no colour we can use.
                0 | 1 => {}
                n => {
                    return Err(e(format!(
                        "{n} colour values; COFF colours have 3 or 4 (r g b [a])"
                    )))
                }
            }
            cs.push(c);
        }
        if let Some(uv) = &mut uvs {
            uv.push([
                parse_f32(st_toks[0]).map_err(e)?,
                parse_f32(st_toks[1]).map_err(e)?,
            ]);
        }
        b.push_vertex(path, p, at)?;
    }

    let mut poly: Vec<u32> = Vec::new();
    for i in 0..nf {
        let Some((line_no, line)) = lines.next_significant()? else {
            return Err(perr(
                lines.line_no() + 1,
                format!(
                    "file ends after {i} of the {nf} faces the header declares (truncated file, or the header's count is too large)"
                ),
            ));
        };
        let e = |m: String| perr(line_no, format!("face {i}: {m}"));
        let mut toks = tokens(line);
        let k = parse_count(toks.next().unwrap_or_default(), "vertex count").map_err(|m| {
            e(format!(
                "{m} (if this line is a vertex, the header's vertex count {nv} is too small)"
            ))
        })?;
        if k < 3 {
            return Err(e(format!(
                "has {k} vert{} (at least 3 are needed)",
                if k == 1 { "ex" } else { "ices" }
            )));
        }
        poly.clear();
        for j in 0..k {
            let Some(t) = toks.next() else {
                return Err(e(format!("declares {k} vertices but lists {j}")));
            };
            let v = parse_i64(t).map_err(|m| e(format!("vertex index {m}")))?;
            if v < 0 {
                return Err(e(format!("vertex index {v} is negative")));
            }
            if v as u64 >= nv {
                return Err(e(format!(
                    "vertex index {v} is out of range: the header declares {nv} vertices (indices start at 0)"
                )));
            }
            poly.push(v as u32);
        }
        // Any further values are a per-face colour, which is not kept.
        for w in poly[1..].windows(2) {
            b.faces.push([poly[0], w[0], w[1]]);
        }
    }
    if let Some((extra_line, _)) = lines.next_significant()? {
        return Err(perr(
            extra_line,
            format!(
                "data after the last of the {nf} faces the header declares (is the header's face count too small?)"
            ),
        ));
    }

    if let Some(cs) = &mut colors {
        scale_colors_255(cs);
    }
    let attributes = Attributes {
        colors,
        texcoords: uvs,
        corner_texcoords: None,
    };
    b.finish(path, attributes)
}

/// Reads the next significant line into `pending` (as owned tokens) for the header; errors
/// at the end of the file, saying what was expected.
fn next_header_line<R: BufRead>(
    lines: &mut LineReader<'_, R>,
    pending: &mut Vec<Vec<u8>>,
    path: &Path,
    what: &str,
) -> Result<u64> {
    match lines.next_significant()? {
        Some((n, l)) => {
            pending.extend(tokens(l).map(<[u8]>::to_vec));
            Ok(n)
        }
        None => Err(Error::parse(
            path,
            Some(format!("line {}", lines.line_no() + 1)),
            format!("file ends before {what} (truncated header)"),
        )),
    }
}

/// Writes `mesh` as text OFF: `COFF` with RGBA floats when it has colours, an `ST` prefix
/// with per-vertex texture coordinates when it has them; triangles as `3 a b c`.
pub(super) fn write(w: &mut dyn Write, mesh: &Mesh) -> std::io::Result<()> {
    let colors = mesh.attributes.colors.as_deref();
    let uvs = mesh.attributes.texcoords.as_deref();
    let keyword = match (uvs.is_some(), colors.is_some()) {
        (true, true) => "STCOFF",
        (true, false) => "STOFF",
        (false, true) => "COFF",
        (false, false) => "OFF",
    };
    writeln!(w, "{keyword}")?;
    writeln!(w, "# written by tvdenoise")?;
    writeln!(w, "{} {} 0", mesh.positions.len(), mesh.faces.len())?;
    for (i, p) in mesh.positions.iter().enumerate() {
        write!(w, "{} {} {}", fmt_f64(p[0]), fmt_f64(p[1]), fmt_f64(p[2]))?;
        if let Some(c) = colors.and_then(|cs| cs.get(i)) {
            write!(
                w,
                " {} {} {} {}",
                fmt_f32(c[0]),
                fmt_f32(c[1]),
                fmt_f32(c[2]),
                fmt_f32(c[3])
            )?;
        }
        if let Some(t) = uvs.and_then(|t| t.get(i)) {
            write!(w, " {} {}", fmt_f32(t[0]), fmt_f32(t[1]))?;
        }
        writeln!(w)?;
    }
    for f in &mesh.faces {
        writeln!(w, "3 {} {} {}", f[0], f[1], f[2])?;
    }
    Ok(())
}
