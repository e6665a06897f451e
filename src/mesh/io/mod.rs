//! Reading and writing triangle meshes as OBJ, OFF and PLY.
//!
//! * The format comes from the extension (case-insensitive `.obj`, `.off`, `.ply`); a file
//!   whose content is clearly another format (a PLY header in a `.obj`, binary data) is
//!   refused with a message saying what it looks like.
//! * Readers keep the file's vertices (count and order, unreferenced ones included) and
//!   faces (polygons fan-triangulated as `(p0, p_i, p_i+1)`), read coordinates as exact
//!   `f64`, and carry colours and texture coordinates in [`Attributes`]. Duplicated,
//!   degenerate, non-manifold or inconsistently oriented faces are kept: they are the
//!   algorithm's business, not a read error.
//! * Every read error names the file and the line (text) or element (binary) and the
//!   problem. No header count is trusted for allocation: reservations are capped by what
//!   the file's size can hold.
//! * Writers print positions with shortest round-trip precision (PLY: binary `double`), so
//!   that reading the output gives bit-identical coordinates, and write atomically (temporary
//!   file, fsync, rename), see [`write_mesh`] and [`install_interrupt_cleanup`].

mod atomic;
mod obj;
mod off;
mod ply;
mod text;

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

pub use self::atomic::{cleanup_temp_files, install_interrupt_cleanup};
use crate::error::{Error, Result};
pub use crate::mesh::attributes::CornerTexcoords;
use crate::mesh::{Attributes, Mesh};
use text::Sniffed;

/// The supported file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Wavefront OBJ (text).
    Obj,
    /// Object File Format, including `COFF`/`NOFF`/`STOFF` variants (text).
    Off,
    /// Stanford PLY: ASCII, binary little endian or binary big endian.
    Ply,
}

/// The extensions accepted, for error messages.
const SUPPORTED: &str = "supported: .obj, .off, .ply";

impl Format {
    /// The format named by `path`'s extension (case-insensitive); an
    /// [`Error::UnsupportedFormat`] naming the file and the supported extensions otherwise.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("obj") => Ok(Format::Obj),
            Some("off") => Ok(Format::Off),
            Some("ply") => Ok(Format::Ply),
            Some(other) => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                message: format!("unsupported file extension '.{other}' ({SUPPORTED})"),
            }),
            None => Err(Error::UnsupportedFormat {
                path: path.to_path_buf(),
                message: format!("no file extension, so no known format ({SUPPORTED})"),
            }),
        }
    }

    /// The format's usual name ("OBJ").
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Off => "OFF",
            Format::Ply => "PLY",
        }
    }
}

/// How [`write_mesh`] writes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WriteOptions {
    /// Replace an existing file. Without it an existing target is refused
    /// ([`Error::OutputRefused`]) and left untouched.
    pub force: bool,
    /// Write PLY as ASCII instead of the default binary little endian. Ignored for OBJ/OFF.
    pub ply_ascii: bool,
}

/// Reads the mesh in `path`, choosing the format by extension.
///
/// Errors name the file and, where known, the line or element: a missing or unreadable file
/// ([`Error::Io`]), an unsupported extension ([`Error::UnsupportedFormat`]), malformed content
/// ([`Error::Parse`]: empty, wrong format, truncated, header counts that do not match the
/// data, indices out of range, non-numeric fields, non-finite coordinates, faces with fewer
/// than 3 vertices), or a mesh with no faces ([`Error::InvalidMesh`]).
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    let format = Format::from_path(path)?;
    let file = File::open(path).map_err(|e| {
        Error::io(
            path,
            std::io::Error::new(e.kind(), format!("cannot open for reading: {e}")),
        )
    })?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::other("is a directory, not a mesh file"),
        ));
    }
    // A pipe or device has no useful length: no size bound then (reservations are still
    // capped, see capped_reserve).
    let byte_len = if meta.is_file() { meta.len() } else { u64::MAX };
    read_mesh_from(
        BufReader::with_capacity(1 << 20, file),
        format,
        path,
        byte_len,
    )
}

/// Reads a mesh in `format` from `reader`. `name` is used in error messages only;
/// `byte_len` is the size of the data (or an upper bound; `u64::MAX` when unknown) and caps
/// every allocation that a header count would otherwise drive, so a header claiming
/// billions of elements cannot make the reader reserve more than the data could hold.
pub fn read_mesh_from<R: BufRead>(
    mut reader: R,
    format: Format,
    name: &Path,
    byte_len: u64,
) -> Result<Mesh> {
    let head = loop {
        match reader.fill_buf() {
            Ok(h) => break h,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io(name, e)),
        }
    };
    if head.is_empty() {
        return Err(Error::parse(name, None, "file is empty"));
    }
    let head = &head[..head.len().min(4096)];
    let sniffed = text::sniff(head);
    let mismatch = |what: Sniffed| {
        Error::parse(
            name,
            None,
            format!(
                "not a valid {} file: the content looks like {}",
                format.name(),
                what.describe()
            ),
        )
    };
    match (format, sniffed) {
        (Format::Obj, s @ (Sniffed::Ply | Sniffed::Off | Sniffed::Stl | Sniffed::Binary)) => {
            return Err(mismatch(s))
        }
        (Format::Off, s @ (Sniffed::Ply | Sniffed::Obj | Sniffed::Stl | Sniffed::Binary)) => {
            return Err(mismatch(s))
        }
        (Format::Ply, s) if s != Sniffed::Ply => {
            return Err(Error::parse(
                name,
                Some("line 1".into()),
                format!(
                    "not a PLY file: it does not start with the 'ply' magic line (the content looks like {})",
                    s.describe()
                ),
            ))
        }
        _ => {}
    }
    let mesh = match format {
        Format::Obj => obj::read(reader, name, byte_len)?,
        Format::Off => off::read(reader, name, byte_len)?,
        Format::Ply => ply::read(reader, name, byte_len)?,
    };
    // Cheap (one pass) and guards the rest of the crate against a reader bug.
    validate(&mesh, &name.display())?;
    Ok(mesh)
}

/// Writes `mesh` to `path` in the format its extension names, atomically.
///
/// The data go to a temporary file `.NAME.tvdenoise-PID-N.tmp` in the target's directory,
/// which is fsynced and then renamed onto `path` only once complete; on any error (including
/// a full disk) the temporary file is removed and an existing target is untouched. Without
/// `opts.force` an existing `path` is refused. Ctrl-C during the write leaves no temporary
/// file when [`install_interrupt_cleanup`] was called.
///
/// Positions are written with shortest round-trip precision (PLY: `double`), so reading the
/// file back gives the same bits; vertex count and order and the triangles are kept, and
/// whatever attributes the format holds (OBJ: colours and texture coordinates, per corner
/// where known; OFF: colours and per-vertex texture coordinates; PLY: colours as `uchar`,
/// per-vertex texture coordinates, or per-corner ones as a face `texcoord` list).
///
/// A mesh with non-finite coordinates, face indices out of range or attribute arrays of the
/// wrong length is refused ([`Error::InvalidMesh`]) before anything is written.
pub fn write_mesh(path: &Path, mesh: &Mesh, opts: &WriteOptions) -> Result<()> {
    let format = Format::from_path(path)?;
    validate(mesh, &path.display()).map_err(|e| match e {
        Error::InvalidMesh { message, .. } => Error::invalid_mesh(
            path.display().to_string(),
            format!("refusing to write: {message}"),
        ),
        other => other,
    })?;
    let ascii = opts.ply_ascii;
    atomic::write_atomically(path, opts.force, |w| match format {
        Format::Obj => obj::write(w, mesh),
        Format::Off => off::write(w, mesh),
        Format::Ply if ascii => ply::write_ascii(w, mesh),
        Format::Ply => ply::write_binary_le(w, mesh),
    })
}

/// Writes `text` to `path` atomically, as [`write_mesh`] writes a mesh (a temporary file
/// renamed into place; without `force` an existing `path` is refused and left untouched).
pub fn write_text(path: &Path, text: &str, force: bool) -> Result<()> {
    atomic::write_atomically(path, force, |w| w.write_all(text.as_bytes()))
}

/// Writes `mesh` in `format` to `writer` (standard output, a buffer), not atomically; the
/// same content [`write_mesh`] puts in a file. `ply_ascii` selects ASCII PLY.
/// Errors name the stream as `<stream>`.
pub fn write_mesh_to(
    writer: &mut dyn std::io::Write,
    mesh: &Mesh,
    format: Format,
    ply_ascii: bool,
) -> Result<()> {
    validate(mesh, &"<stream>")?;
    let r = match format {
        Format::Obj => obj::write(writer, mesh),
        Format::Off => off::write(writer, mesh),
        Format::Ply if ply_ascii => ply::write_ascii(writer, mesh),
        Format::Ply => ply::write_binary_le(writer, mesh),
    };
    r.and_then(|()| writer.flush())
        .map_err(|e| Error::io("<stream>", e))
}

/// Checks, before any work starts, that `output` can be written: its extension names a
/// supported format, its directory exists and is writable, it is not the `input` file (by
/// canonical path, and on Unix by device and inode, which also catches symlinks and hard
/// links), it is not a directory, and it does not exist unless `force`.
///
/// Refusals are [`Error::OutputRefused`] (or [`Error::UnsupportedFormat`]); a directory that
/// cannot be written is an [`Error::Io`] naming the output.
pub fn check_output(input: Option<&Path>, output: &Path, force: bool) -> Result<()> {
    Format::from_path(output)?;
    let refuse = |message: String| Error::OutputRefused {
        path: output.to_path_buf(),
        message,
    };
    if output.file_name().is_none() {
        return Err(refuse("does not name a file".into()));
    }
    let dir = parent_dir(output);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(refuse(format!(
                "cannot write here: '{}' is not a directory",
                dir.display()
            )))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(refuse(format!(
                "cannot write here: directory '{}' does not exist",
                dir.display()
            )))
        }
        Err(e) => {
            return Err(Error::io(
                output,
                std::io::Error::new(
                    e.kind(),
                    format!("cannot access directory '{}': {e}", dir.display()),
                ),
            ))
        }
    }
    if let Some(input) = input {
        if same_file(input, output) {
            return Err(refuse(
                "is the input file; refusing to overwrite the input (choose another output)".into(),
            ));
        }
    }
    match std::fs::metadata(output) {
        Ok(m) if m.is_dir() => return Err(refuse("is a directory".into())),
        Ok(_) if !force => return Err(refuse("exists; pass --force to overwrite".into())),
        _ => {}
    }
    atomic::probe_writable(&dir).map_err(|e| {
        Error::io(
            output,
            std::io::Error::new(
                e.kind(),
                format!("directory '{}' is not writable: {e}", dir.display()),
            ),
        )
    })
}

/// The directory `path` lives in (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether `a` and `b` are the same file: same canonical path, or (Unix) same device and
/// inode, which catches hard links too. `false` when either does not exist.
fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ca), Ok(cb)) = (a.canonicalize(), b.canonicalize()) {
        if ca == cb {
            return true;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    false
}

/// Checks the invariants the writers and the rest of the crate rely on: finite positions,
/// face indices in range, attribute arrays matching the vertex and face counts. `context`
/// names the mesh in the error.
fn validate(mesh: &Mesh, context: &dyn std::fmt::Display) -> Result<()> {
    let n = mesh.positions.len();
    let bad = |m: String| Error::invalid_mesh(context.to_string(), m);
    if let Some(i) = mesh
        .positions
        .iter()
        .position(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(bad(format!(
            "vertex {i} has a non-finite coordinate {:?}",
            mesh.positions[i]
        )));
    }
    if let Some(i) = mesh
        .faces
        .iter()
        .position(|f| f.iter().any(|&v| v as usize >= n))
    {
        return Err(bad(format!(
            "face {i} {:?} refers to a vertex beyond the {n} vertices",
            mesh.faces[i]
        )));
    }
    let a = &mesh.attributes;
    if let Some(c) = &a.colors {
        if c.len() != n {
            return Err(bad(format!("{} colours for {n} vertices", c.len())));
        }
    }
    if let Some(t) = &a.texcoords {
        if t.len() != n {
            return Err(bad(format!(
                "{} texture coordinates for {n} vertices",
                t.len()
            )));
        }
    }
    if let Some(ct) = &a.corner_texcoords {
        if ct.corners.len() != mesh.faces.len() {
            return Err(bad(format!(
                "corner texture coordinates for {} faces, but the mesh has {}",
                ct.corners.len(),
                mesh.faces.len()
            )));
        }
        let m = ct.uvs.len();
        if ct
            .corners
            .iter()
            .flatten()
            .any(|&k| k != CornerTexcoords::NONE && k as usize >= m)
        {
            return Err(bad(format!(
                "a corner texture-coordinate index is beyond the {m} texture coordinates"
            )));
        }
    }
    Ok(())
}

/// Accumulates positions and triangles while a reader runs.
#[derive(Default)]
struct MeshBuilder {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

impl MeshBuilder {
    /// Appends a vertex; errors once the count would not fit a `u32` face index.
    fn push_vertex(
        &mut self,
        path: &Path,
        p: [f64; 3],
        at: impl Fn() -> Option<String>,
    ) -> Result<()> {
        if self.positions.len() >= u32::MAX as usize {
            return Err(Error::parse(
                path,
                at(),
                format!(
                    "more than {} vertices: too many for 32-bit face indices",
                    u32::MAX
                ),
            ));
        }
        self.positions.push(p);
        Ok(())
    }

    /// The finished mesh; refuses a mesh without faces.
    fn finish(mut self, path: &Path, attributes: Attributes) -> Result<Mesh> {
        if self.faces.is_empty() {
            return Err(Error::invalid_mesh(
                path.display().to_string(),
                format!(
                    "has no faces: nothing to denoise ({} vertices read)",
                    self.positions.len()
                ),
            ));
        }
        self.positions.shrink_to_fit();
        self.faces.shrink_to_fit();
        Ok(Mesh {
            positions: self.positions,
            faces: self.faces,
            attributes,
        })
    }
}

/// How many elements to reserve for `declared` items of at least `min_bytes` each when the
/// data are `byte_len` bytes: never more than the data could hold, and never more than
/// 2^24 up front (vectors grow past that as real data arrive), so that even an unbounded
/// stream with a lying header cannot make the reader reserve gigabytes.
fn capped_reserve(declared: u64, min_bytes: u64, byte_len: u64) -> usize {
    let fit = byte_len / min_bytes.max(1);
    usize::try_from(declared.min(fit).min(1 << 24)).unwrap_or(0)
}

/// Colours in files are 0..=1 floats or 0..=255 integers with no marker saying which; if any
/// component exceeds 1 the whole set is taken as 0..=255 and divided by 255. Readers mark
/// components the file does not give (a missing alpha, a vertex without colour) as NaN; they
/// become 1 (opaque white) here, after the scale is decided.
fn scale_colors_255(colors: &mut [[f32; 4]]) {
    let divisor = if colors.iter().flatten().any(|&c| c > 1.0) {
        255.0
    } else {
        1.0
    };
    for c in colors.iter_mut().flatten() {
        *c = if c.is_nan() { 1.0 } else { *c / divisor };
    }
}

/// `x` formatted with shortest round-trip precision: plain decimal for ordinary
/// magnitudes, exponent notation for very small or large ones (so 1e-300 does not print 300
/// zeros). Parsing the text gives back exactly `x`.
fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// [`fmt_f64`] for `f32` (texture coordinates, colours).
fn fmt_f32(x: f32) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Reads into `buf` as much as is available up to its length, returning how much was read
/// (short only at the end of the data).
fn read_full<R: Read>(r: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match r.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}
