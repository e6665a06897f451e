//! Wavefront OBJ: a streaming reader that keeps the file's vertex order and count, and a
//! writer.
//!
//! The reader is our own rather than `tobj`'s: tobj 4 (as measured, see the io tests) builds
//! one vertex array per `o`/`g`/`usemtl` group, ordered by first reference, so it drops
//! unreferenced vertices, duplicates vertices that several groups share, reads coordinates as
//! `f32` by default, keeps every face in a ~100-byte enum until the end, and reports errors
//! without a line number. This reader streams line by line into the final arrays, reads `f64`
//! exactly, and names the line of every problem.
//!
//! Kept: `v` positions (with `w`, divided out) and `v x y z r g b [a]` colours; `vt` texture
//! coordinates with the per-corner `f v/vt` references; polygons (fan-triangulated).
//! Dropped: normals (`vn`, wrong after denoising), groups, objects, materials, smoothing
//! groups, lines (`l`) and points (`p`).

use std::io::{BufRead, Write};
use std::path::Path;

use super::text::{
    parse_coord, parse_f32, parse_f64, parse_i64, show, strip_comment, tokens, LineReader,
};
use super::{fmt_f32, fmt_f64, scale_colors_255, MeshBuilder};
use crate::error::{Error, Result};
use crate::mesh::attributes::CornerTexcoords;
use crate::mesh::{Attributes, Mesh};

/// An index reference that must be checked once the whole file is read (OBJ allows a face to
/// name a vertex defined further down).
#[derive(Default)]
struct MaxRef {
    /// Largest 0-based index referenced so far and the line that referenced it.
    max: Option<(u64, u64)>,
}

impl MaxRef {
    fn note(&mut self, index: u64, line: u64) {
        if self.max.is_none_or(|(m, _)| index > m) {
            self.max = Some((index, line));
        }
    }

    /// Errors if the largest reference is past `count` elements.
    fn check(&self, path: &Path, count: usize, what: &str, record: &str) -> Result<()> {
        if let Some((m, line)) = self.max {
            if m >= count as u64 {
                return Err(Error::parse(
                    path,
                    Some(format!("line {line}")),
                    format!(
                        "{what} index {} is out of range: the file has {count} '{record}' record{}",
                        m + 1,
                        if count == 1 { "" } else { "s" }
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Resolves one OBJ index (1-based, or negative = relative to the records read so far) to a
/// 0-based index. Positive indices past the current count are allowed here and checked at
/// the end of the file.
fn resolve(tok: &[u8], count: usize, what: &str) -> std::result::Result<u64, String> {
    let i = parse_i64(tok).map_err(|e| format!("{what} index: {e}"))?;
    if i > 0 {
        Ok(i as u64 - 1)
    } else if i == 0 {
        Err(format!(
            "{what} index 0 is invalid (OBJ indices start at 1)"
        ))
    } else {
        let back = i.unsigned_abs();
        if back > count as u64 {
            Err(format!(
                "relative {what} index {i} points before the first record ({count} read so far)"
            ))
        } else {
            Ok(count as u64 - back)
        }
    }
}

/// Reads an OBJ from `reader`; `path` names it in errors. `byte_len` is unused (OBJ has no
/// header counts to distrust) but kept for symmetry with the other readers.
pub(super) fn read<R: BufRead>(reader: R, path: &Path, _byte_len: u64) -> Result<Mesh> {
    let mut lines = LineReader::new(reader, path);
    let mut b = MeshBuilder::default();
    let mut colors: Option<Vec<[f32; 4]>> = None;
    let mut uvs: Vec<[f32; 2]> = Vec::new();
    let mut corners: Option<Vec<[u32; 3]>> = None;
    let mut n_normals: usize = 0;
    let mut vref = MaxRef::default();
    let mut tref = MaxRef::default();
    let mut nref = MaxRef::default();
    // Scratch for one polygon: (vertex, texcoord) per corner.
    let mut poly: Vec<(u32, u32)> = Vec::new();

    while let Some((line_no, raw)) = lines.next_line()? {
        let at = || Some(format!("line {line_no}"));
        let content = strip_comment(raw);
        let mut toks = tokens(content);
        let Some(key) = toks.next() else { continue };
        match key {
            b"v" => {
                let mut vals = [0f64; 7];
                let mut vals32 = [0f32; 7];
                let mut n = 0;
                for t in toks {
                    if n == 7 {
                        return Err(Error::parse(
                            path,
                            at(),
                            "'v' has more than 7 values (x y z, then w or r g b [a])",
                        ));
                    }
                    let e = |m| Error::parse(path, at(), m);
                    if n < 3 {
                        vals[n] = parse_coord(t).map_err(e)?;
                    } else {
                        vals[n] = parse_f64(t).map_err(e)?;
                        vals32[n] = parse_f32(t).map_err(e)?;
                    }
                    n += 1;
                }
                let mut p = [vals[0], vals[1], vals[2]];
                let color = match n {
                    3 => None,
                    4 => {
                        let w = vals[3];
                        if w == 0.0 || !w.is_finite() {
                            return Err(Error::parse(
                                path,
                                at(),
                                format!("vertex weight w = {w} is not usable (must be finite and non-zero)"),
                            ));
                        }
                        if w != 1.0 {
                            for c in &mut p {
                                *c /= w;
                            }
                        }
                        None
                    }
                    // NaN alpha: "not in the file", set to 1 by scale_colors_255.
                    6 => Some([vals32[3], vals32[4], vals32[5], f32::NAN]),
                    7 => Some([vals32[3], vals32[4], vals32[5], vals32[6]]),
                    _ => {
                        return Err(Error::parse(
                            path,
                            at(),
                            format!("'v' has {n} values; expected x y z, optionally followed by w or by r g b [a]"),
                        ))
                    }
                };
                let idx = b.positions.len();
                b.push_vertex(path, p, at)?;
                match (color, &mut colors) {
                    (Some(c), Some(cs)) => cs.push(c),
                    (Some(c), None) => {
                        let mut cs = vec![[f32::NAN; 4]; idx];
                        cs.push(c);
                        colors = Some(cs);
                    }
                    (None, Some(cs)) => cs.push([f32::NAN; 4]),
                    (None, None) => {}
                }
            }
            b"vt" => {
                let mut uv = [0f32; 2];
                let mut n = 0;
                for t in toks {
                    let x = parse_f32(t).map_err(|m| Error::parse(path, at(), m))?;
                    if n < 2 {
                        uv[n] = x;
                    }
                    n += 1;
                }
                if n == 0 || n > 3 {
                    return Err(Error::parse(
                        path,
                        at(),
                        format!("'vt' has {n} values; expected u [v [w]]"),
                    ));
                }
                uvs.push(uv);
            }
            b"vn" => {
                let mut n = 0;
                for t in toks {
                    parse_f64(t).map_err(|m| Error::parse(path, at(), m))?;
                    n += 1;
                }
                if n != 3 {
                    return Err(Error::parse(
                        path,
                        at(),
                        format!("'vn' has {n} values; expected 3"),
                    ));
                }
                n_normals += 1;
            }
            b"f" | b"fo" => {
                poly.clear();
                for t in toks {
                    let mut parts = t.split(|&c| c == b'/');
                    let v_tok = parts.next().unwrap_or_default();
                    let t_tok = parts.next().unwrap_or_default();
                    let n_tok = parts.next().unwrap_or_default();
                    if parts.next().is_some() || v_tok.is_empty() {
                        return Err(Error::parse(
                            path,
                            at(),
                            format!("face corner '{}' is not v, v/vt, v//vn or v/vt/vn", show(t)),
                        ));
                    }
                    let e = |m: String| Error::parse(path, at(), m);
                    let v = resolve(v_tok, b.positions.len(), "vertex").map_err(e)?;
                    vref.note(v, line_no);
                    let vt = if t_tok.is_empty() {
                        None
                    } else {
                        let i = resolve(t_tok, uvs.len(), "texture coordinate").map_err(e)?;
                        tref.note(i, line_no);
                        Some(i)
                    };
                    if !n_tok.is_empty() {
                        let i = resolve(n_tok, n_normals, "normal").map_err(e)?;
                        nref.note(i, line_no);
                    }
                    let too_big = || {
                        e(format!(
                            "face corner '{}' has an index beyond 32 bits",
                            show(t)
                        ))
                    };
                    let v = u32::try_from(v).map_err(|_| too_big())?;
                    let vt = match vt {
                        None => CornerTexcoords::NONE,
                        Some(i) => match u32::try_from(i) {
                            Ok(i) if i != CornerTexcoords::NONE => i,
                            _ => return Err(too_big()),
                        },
                    };
                    poly.push((v, vt));
                }
                if poly.len() < 3 {
                    return Err(Error::parse(
                        path,
                        at(),
                        format!(
                            "face has {} vert{} (at least 3 are needed)",
                            poly.len(),
                            if poly.len() == 1 { "ex" } else { "ices" }
                        ),
                    ));
                }
                let has_uv = poly.iter().any(|c| c.1 != CornerTexcoords::NONE);
                if has_uv && corners.is_none() {
                    corners = Some(vec![[CornerTexcoords::NONE; 3]; b.faces.len()]);
                }
                let (a, ta) = poly[0];
                for w in poly[1..].windows(2) {
                    b.faces.push([a, w[0].0, w[1].0]);
                    if let Some(cs) = &mut corners {
                        cs.push([ta, w[0].1, w[1].1]);
                    }
                }
            }
            // Groups, objects, materials, smoothing groups, lines, points and free-form
            // geometry carry nothing the denoiser uses.
            _ => {}
        }
    }

    vref.check(path, b.positions.len(), "vertex", "v")?;
    tref.check(path, uvs.len(), "texture coordinate", "vt")?;
    nref.check(path, n_normals, "normal", "vn")?;

    if let Some(cs) = &mut colors {
        scale_colors_255(cs);
    }
    let mut attributes = Attributes {
        colors,
        ..Attributes::default()
    };
    if let Some(corners) = corners {
        attributes.texcoords = per_vertex_texcoords(b.positions.len(), &b.faces, &uvs, &corners);
        attributes.corner_texcoords = Some(CornerTexcoords { uvs, corners });
    }
    b.finish(path, attributes)
}

/// Per-vertex texture coordinates when every face corner has one and each vertex sees a
/// single value (no seams); `None` otherwise. Vertices no face references get (0, 0).
fn per_vertex_texcoords(
    n_vertices: usize,
    faces: &[[u32; 3]],
    uvs: &[[f32; 2]],
    corners: &[[u32; 3]],
) -> Option<Vec<[f32; 2]>> {
    // One `vt` per vertex, corner k of vertex v using vt v: what per-vertex texture
    // coordinates look like in OBJ (and what our writer produces). Keep the table whole, also
    // for vertices no face references.
    if uvs.len() == n_vertices && faces.iter().zip(corners).all(|(f, c)| f == c) {
        return Some(uvs.to_vec());
    }
    let mut out: Vec<Option<[f32; 2]>> = vec![None; n_vertices];
    for (f, c) in faces.iter().zip(corners) {
        for k in 0..3 {
            let uv = *uvs.get(c[k] as usize)?;
            let slot = out.get_mut(f[k] as usize)?;
            match slot {
                Some(old) if old.map(f32::to_bits) != uv.map(f32::to_bits) => return None,
                Some(_) => {}
                None => *slot = Some(uv),
            }
        }
    }
    Some(out.into_iter().map(|o| o.unwrap_or([0.0; 2])).collect())
}

/// Writes `mesh` as OBJ: `v x y z [r g b]`, then `vt` and `f v/vt` when the mesh has corner
/// texture coordinates (or per-vertex ones), else `f v`. Indices are 1-based.
pub(super) fn write(w: &mut dyn Write, mesh: &Mesh) -> std::io::Result<()> {
    writeln!(w, "# written by tvdenoise")?;
    writeln!(
        w,
        "# {} vertices, {} triangles",
        mesh.positions.len(),
        mesh.faces.len()
    )?;
    let colors = mesh.attributes.colors.as_deref();
    for (i, p) in mesh.positions.iter().enumerate() {
        write!(w, "v {} {} {}", fmt_f64(p[0]), fmt_f64(p[1]), fmt_f64(p[2]))?;
        if let Some(c) = colors.and_then(|cs| cs.get(i)) {
            write!(w, " {} {} {}", fmt_f32(c[0]), fmt_f32(c[1]), fmt_f32(c[2]))?;
        }
        writeln!(w)?;
    }
    if let Some(ct) = &mesh.attributes.corner_texcoords {
        for uv in &ct.uvs {
            writeln!(w, "vt {} {}", fmt_f32(uv[0]), fmt_f32(uv[1]))?;
        }
        for (f, c) in mesh.faces.iter().zip(&ct.corners) {
            write!(w, "f")?;
            for k in 0..3 {
                if c[k] == CornerTexcoords::NONE {
                    write!(w, " {}", u64::from(f[k]) + 1)?;
                } else {
                    write!(w, " {}/{}", u64::from(f[k]) + 1, u64::from(c[k]) + 1)?;
                }
            }
            writeln!(w)?;
        }
    } else if let Some(uv) = &mesh.attributes.texcoords {
        for t in uv {
            writeln!(w, "vt {} {}", fmt_f32(t[0]), fmt_f32(t[1]))?;
        }
        for f in &mesh.faces {
            let [a, b, c] = f.map(|i| u64::from(i) + 1);
            writeln!(w, "f {a}/{a} {b}/{b} {c}/{c}")?;
        }
    } else {
        for f in &mesh.faces {
            let [a, b, c] = f.map(|i| u64::from(i) + 1);
            writeln!(w, "f {a} {b} {c}")?;
        }
    }
    Ok(())
}
