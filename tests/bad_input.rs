//! Bad input: every malformed or refused file gives an error that names the file, the
//! problem and (where known) the line or element; atomic writes never leave a temporary
//! file or a clobbered target; `check_output` refuses unsafe outputs.
//!
//! Run with `--nocapture` to see each message.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use tvdenoise::mesh::io::{check_output, read_mesh, write_mesh, WriteOptions};
use tvdenoise::mesh::Mesh;
use tvdenoise::Error;

fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let d = std::env::temp_dir().join(format!(
        "tvdenoise-bad-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `content` as `name` in a fresh directory, reads it, and returns the error message,
/// checking that it names the file and contains every one of `expect`.
fn read_err(name: &str, content: &[u8], expect: &[&str]) -> String {
    let dir = temp_dir("read");
    let path = dir.join(name);
    std::fs::write(&path, content).unwrap();
    let err = match read_mesh(&path) {
        Ok(m) => panic!(
            "{name}: expected an error, read {} vertices {} faces",
            m.positions.len(),
            m.faces.len()
        ),
        Err(e) => e,
    };
    let msg = err.to_string();
    eprintln!("{name}: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    for e in expect {
        assert!(msg.contains(e), "message lacks '{e}': {msg}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
    msg
}

const TRI_OFF_HEADER: &str = "OFF\n3 1 0\n";
const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

fn binary_ply(nv: u32, nf: u32, verts: &[[f32; 3]], faces: &[&[i32]]) -> Vec<u8> {
    let mut b = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\nelement face {nf}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    for v in verts {
        for c in v {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for f in faces {
        b.push(f.len() as u8);
        for i in *f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

// ---- files that cannot be read at all ----

#[test]
fn missing_file() {
    let dir = temp_dir("missing");
    let path = dir.join("nope.obj");
    let msg = read_mesh(&path).unwrap_err().to_string();
    eprintln!("missing: {msg}");
    assert!(msg.contains(&path.display().to_string()));
    assert!(msg.contains("cannot open for reading"));
    assert!(msg.contains("No such file"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unreadable_file_a_directory() {
    let dir = temp_dir("isdir");
    let path = dir.join("folder.obj");
    std::fs::create_dir(&path).unwrap();
    let msg = read_mesh(&path).unwrap_err().to_string();
    eprintln!("directory: {msg}");
    assert!(msg.contains(&path.display().to_string()));
    assert!(msg.contains("is a directory"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_file_every_format() {
    for name in ["e.obj", "e.off", "e.ply"] {
        read_err(name, b"", &["file is empty"]);
    }
}

#[test]
fn unsupported_extension_and_none() {
    let msg = read_mesh(Path::new("model.stl")).unwrap_err().to_string();
    eprintln!("stl: {msg}");
    assert!(
        msg.contains("model.stl") && msg.contains("'.stl'") && msg.contains(".obj, .off, .ply")
    );
    let msg = read_mesh(Path::new("model")).unwrap_err().to_string();
    eprintln!("no ext: {msg}");
    assert!(msg.contains("no file extension"));
    assert!(matches!(
        read_mesh(Path::new("x.stl")),
        Err(Error::UnsupportedFormat { .. })
    ));
}

#[test]
fn content_of_another_format() {
    read_err(
        "ply_inside.obj",
        PLY_HEAD.as_bytes(),
        &["not a valid OBJ", "PLY"],
    );
    read_err(
        "off_inside.obj",
        b"OFF\n3 1 0\n",
        &["not a valid OBJ", "OFF"],
    );
    read_err(
        "obj_inside.off",
        b"v 0 0 0\nf 1 1 1\n",
        &["not a valid OFF", "OBJ"],
    );
    read_err(
        "obj_inside.ply",
        b"v 0 0 0\nf 1 1 1\n",
        &["not a PLY file", "'ply' magic", "OBJ"],
    );
    let garbage: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    read_err("garbage.obj", &garbage, &["binary data"]);
    read_err("garbage.off", &garbage, &["binary data"]);
    read_err("garbage.ply", &garbage, &["not a PLY file"]);
    read_err(
        "words.off",
        b"hello world\n",
        &["line 1", "expected an OFF header", "'hello'"],
    );
    read_err(
        "stl.obj",
        b"solid cube\n facet normal 0 0 1\n",
        &["ASCII STL"],
    );
}

// ---- truncated files and lying header counts ----

#[test]
fn truncated_off() {
    read_err(
        "short.off",
        b"OFF\n4 2 0\n0 0 0\n1 0 0\n",
        &["line 5", "file ends after 2 of the 4 vertices", "truncated"],
    );
    read_err(
        "short_faces.off",
        b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        &["file ends after 1 of the 2 faces"],
    );
    read_err(
        "header_only.off",
        b"OFF\n",
        &["file ends before the vertex and face counts"],
    );
}

#[test]
fn truncated_ply_ascii_and_header() {
    let mut s = PLY_HEAD.to_string();
    s.push_str("0 0 0\n1 0 0\n");
    read_err(
        "short.ply",
        s.as_bytes(),
        &["header declares 3 vertex, 1 face", "truncated"],
    );
    read_err(
        "no_end.ply",
        b"ply\nformat ascii 1.0\nelement vertex 3\n",
        &["line 4", "no 'end_header'"],
    );
    let mut s = PLY_HEAD.to_string();
    s.push_str("0 0 0\n1 0 0\n0 1 0\n3 0 1\n");
    read_err(
        "short_line.ply",
        s.as_bytes(),
        &["line 13", "face 0", "the line ends after 3 values"],
    );
}

#[test]
fn binary_ply_with_short_payload() {
    // The header's counts need more bytes than follow it: caught before reading.
    let mut b = binary_ply(3, 1, &TRI, &[&[0, 1, 2]]);
    b.truncate(b.len() - 20);
    read_err(
        "cut.ply",
        &b,
        &[
            "header declares 3 vertex, 1 face",
            "only",
            "bytes follow it",
        ],
    );
    // Enough bytes for the minimum (lists of length 0) but the data stop inside a face.
    let mut b = binary_ply(3, 3, &TRI, &[&[0, 1, 2], &[0, 1, 2], &[0, 1, 2]]);
    b.truncate(b.len() - 6);
    read_err(
        "cut_face.ply",
        &b,
        &["face 2", "file ends", "binary payload too short"],
    );
}

#[test]
fn header_counts_that_lie() {
    // OFF claims fewer vertices than there are: the next vertex line is read as a face.
    read_err(
        "few_verts.off",
        b"OFF\n2 1 0\n0 0 0\n1 0 0\n0.5 1 0\n3 0 1 2\n",
        &["line 5", "face 0", "header's vertex count 2 is too small"],
    );
    // OFF claims fewer faces than there are.
    read_err(
        "few_faces.off",
        b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n",
        &["line 7", "data after the last of the 1 faces"],
    );
    // ASCII PLY claims fewer vertices: the face line does not parse as a vertex's line.
    let s = PLY_HEAD.replace("vertex 3", "vertex 2") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    read_err(
        "few_verts.ply",
        s.as_bytes(),
        &[
            "line 12",
            "face 0",
            "do the header's counts match the data?",
        ],
    );
    // ASCII PLY with one face too many.
    let s = PLY_HEAD.to_string() + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n";
    read_err(
        "extra_face.ply",
        s.as_bytes(),
        &["line 14", "data after the last element"],
    );
    // Binary PLY with bytes after the last declared element.
    let mut b = binary_ply(3, 1, &TRI, &[&[0, 1, 2]]);
    b.extend_from_slice(&[1, 2, 3, 4, 5]);
    read_err("extra.ply", &b, &["5 bytes of data after the last element"]);
    // A header claiming four billion vertices: refused without allocating for them.
    let b = binary_ply(4_000_000_000, 1, &TRI, &[&[0, 1, 2]]);
    read_err("huge.ply", &b, &["4000000000 vertex", "bytes follow it"]);
    let b = binary_ply(u32::MAX, u32::MAX, &TRI, &[&[0, 1, 2]]);
    read_err("huge2.ply", &b, &["4294967295 vertex, 4294967295 face"]);
    read_err(
        "huge.off",
        b"OFF\n4000000000 4000000000 0\n0 0 0\n",
        &["file ends after 1 of the 4000000000 vertices"],
    );
    read_err(
        "toomany.off",
        b"OFF\n5000000000 1 0\n",
        &["line 2", "too many for 32-bit"],
    );
}

// ---- bad values ----

#[test]
fn indices_out_of_range_or_negative() {
    read_err(
        "range.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n",
        &["line 5", "vertex index 9 is out of range", "3 'v' records"],
    );
    read_err(
        "zero.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
        &["line 4", "index 0 is invalid"],
    );
    read_err(
        "relative.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
        &["line 4", "relative vertex index -4"],
    );
    read_err(
        "vt_range.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
        &["line 5", "texture coordinate index 2 is out of range"],
    );
    read_err(
        "range.off",
        format!("{TRI_OFF_HEADER}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n").as_bytes(),
        &["line 6", "face 0", "vertex index 3 is out of range"],
    );
    read_err(
        "negative.off",
        format!("{TRI_OFF_HEADER}0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n").as_bytes(),
        &["line 6", "vertex index -1 is negative"],
    );
    let s = PLY_HEAD.to_string() + "0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n";
    read_err(
        "range.ply",
        s.as_bytes(),
        &["line 13", "face 0", "vertex index 5 is out of range"],
    );
    let b = binary_ply(3, 1, &TRI, &[&[0, -2, 1]]);
    read_err(
        "negative.ply",
        &b,
        &["face 0", "vertex index -2 is negative"],
    );
}

#[test]
fn non_numeric_fields() {
    read_err(
        "v.obj",
        b"v 0 0 0\nv 1 x 0\n",
        &["line 2", "'x' is not a number"],
    );
    read_err(
        "f.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 two 3\n",
        &["line 4", "'two' is not an integer"],
    );
    read_err("few.obj", b"v 0 0\n", &["line 1", "'v' has 2 values"]);
    read_err(
        "corner.obj",
        b"v 0 0 0\nf 1/1/1/1 1 1\n",
        &["line 2", "'1/1/1/1'"],
    );
    read_err(
        "v.off",
        format!("{TRI_OFF_HEADER}0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n").as_bytes(),
        &["line 4", "vertex 1", "'zero' is not a number"],
    );
    read_err(
        "count.off",
        b"OFF\nthree 1 0\n",
        &["line 2", "vertex count", "'three'"],
    );
    let s = PLY_HEAD.to_string() + "0 0 0\n1 0 0\n0 one 0\n3 0 1 2\n";
    read_err(
        "v.ply",
        s.as_bytes(),
        &["line 12", "vertex 2", "'one' is not a number"],
    );
    let s = PLY_HEAD.replace("element vertex 3", "element vertex three");
    read_err(
        "count.ply",
        s.as_bytes(),
        &["line 3", "element count", "'three'"],
    );
    let s = PLY_HEAD.replace("property float y", "property real y");
    read_err(
        "type.ply",
        s.as_bytes(),
        &["line 5", "unknown property type 'real'"],
    );
}

#[test]
fn non_finite_coordinates() {
    read_err(
        "nan.obj",
        b"v 0 0 0\nv nan 0 0\n",
        &["line 2", "'nan' is not finite"],
    );
    read_err(
        "inf.obj",
        b"v 0 0 inf\n",
        &["line 1", "'inf' is not finite"],
    );
    read_err(
        "overflow.obj",
        b"v 0 1e999 0\n",
        &["line 1", "'1e999' is not finite"],
    );
    read_err(
        "inf.off",
        format!("{TRI_OFF_HEADER}0 0 0\n1 0 -inf\n0 1 0\n3 0 1 2\n").as_bytes(),
        &["line 4", "'-inf' is not finite"],
    );
    let b = binary_ply(
        3,
        1,
        &[[0.0; 3], [f32::NAN, 0.0, 0.0], [0.0; 3]],
        &[&[0, 1, 2]],
    );
    read_err(
        "nan.ply",
        &b,
        &["vertex 1", "coordinate x = NaN is not finite"],
    );
}

#[test]
fn faces_with_fewer_than_three_vertices() {
    read_err(
        "line.obj",
        b"v 0 0 0\nv 1 0 0\nf 1 2\n",
        &["line 3", "face has 2 vertices"],
    );
    read_err(
        "two.off",
        format!("{TRI_OFF_HEADER}0 0 0\n1 0 0\n0 1 0\n2 0 1\n").as_bytes(),
        &["line 6", "face 0", "has 2 vertices"],
    );
    let s = PLY_HEAD.to_string() + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n";
    read_err(
        "two.ply",
        s.as_bytes(),
        &["line 13", "face 0", "has 2 vertices"],
    );
    let b = binary_ply(3, 1, &TRI, &[&[0]]);
    read_err("one.ply", &b, &["face 0", "has 1 vertex"]);
}

#[test]
fn mesh_with_no_faces() {
    read_err(
        "points.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        &["has no faces: nothing to denoise"],
    );
    read_err(
        "points.off",
        b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n",
        &["has no faces: nothing to denoise"],
    );
    let b = binary_ply(3, 0, &TRI, &[]);
    read_err("points.ply", &b, &["has no faces: nothing to denoise"]);
    read_err("comments.obj", b"# nothing here\n\n", &["has no faces"]);
}

// ---- output: check_output and atomic writes ----

fn tri() -> Mesh {
    Mesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
}

fn tmp_files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

#[test]
fn check_output_refuses_the_input() {
    let dir = temp_dir("same");
    let input = dir.join("in.obj");
    std::fs::write(&input, "v 0 0 0\n").unwrap();
    let variants = [
        input.clone(),
        dir.join(".").join("in.obj"),
        dir.join("sub/../in.obj"),
    ];
    std::fs::create_dir(dir.join("sub")).unwrap();
    for out in &variants {
        let e = check_output(Some(&input), out, true).unwrap_err();
        eprintln!("same file: {e}");
        assert!(matches!(e, Error::OutputRefused { .. }));
        assert!(e.to_string().contains("is the input file"), "{e}");
    }
    #[cfg(unix)]
    {
        let link = dir.join("link.obj");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        let e = check_output(Some(&input), &link, true).unwrap_err();
        eprintln!("symlink: {e}");
        assert!(e.to_string().contains("is the input file"));
        let hard = dir.join("hard.obj");
        std::fs::hard_link(&input, &hard).unwrap();
        let e = check_output(Some(&input), &hard, true).unwrap_err();
        eprintln!("hard link: {e}");
        assert!(e.to_string().contains("is the input file"));
    }
    assert!(check_output(Some(&input), &dir.join("out.obj"), false).is_ok());
    assert!(
        tmp_files(&dir).is_empty(),
        "the writability probe left a file"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn check_output_refusals() {
    let dir = temp_dir("check");
    let existing = dir.join("exists.ply");
    std::fs::write(&existing, "x").unwrap();
    let e = check_output(None, &existing, false).unwrap_err();
    eprintln!("exists: {e}");
    assert!(e.to_string().contains("exists; pass --force to overwrite"));
    assert!(check_output(None, &existing, true).is_ok());

    let e = check_output(None, &dir.join("missing/out.obj"), true).unwrap_err();
    eprintln!("no dir: {e}");
    assert!(e.to_string().contains("does not exist"));

    let e = check_output(None, &existing.join("out.obj"), true).unwrap_err();
    eprintln!("under a file: {e}");
    assert!(e.to_string().contains("is not a directory"));

    let e = check_output(None, &dir.join("out.stl"), true).unwrap_err();
    eprintln!("extension: {e}");
    assert!(matches!(e, Error::UnsupportedFormat { .. }));

    let sub = dir.join("sub.obj");
    std::fs::create_dir(&sub).unwrap();
    let e = check_output(None, &sub, true).unwrap_err();
    eprintln!("directory: {e}");
    assert!(e.to_string().contains("is a directory"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn existing_target_untouched_without_force() {
    let dir = temp_dir("noforce");
    let target = dir.join("out.obj");
    std::fs::write(&target, "precious").unwrap();
    let e = write_mesh(&target, &tri(), &WriteOptions::default()).unwrap_err();
    eprintln!("no force: {e}");
    assert!(matches!(e, Error::OutputRefused { .. }));
    assert!(e.to_string().contains("exists; pass --force to overwrite"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    assert!(tmp_files(&dir).is_empty());
    write_mesh(
        &target,
        &tri(),
        &WriteOptions {
            force: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(read_mesh(&target).unwrap().faces, vec![[0, 1, 2]]);
    assert!(tmp_files(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_into_a_non_directory_fails_cleanly() {
    let dir = temp_dir("nondir");
    let file = dir.join("plain");
    std::fs::write(&file, "x").unwrap();
    let e = write_mesh(&file.join("out.ply"), &tri(), &WriteOptions::default()).unwrap_err();
    eprintln!("non-directory: {e}");
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("out.ply") && e.to_string().contains("temporary file"));
    assert!(tmp_files(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invalid_mesh_is_refused_before_writing() {
    let dir = temp_dir("invalid");
    let mut m = tri();
    m.positions[1][2] = f64::NAN;
    let e = write_mesh(&dir.join("nan.obj"), &m, &WriteOptions::default()).unwrap_err();
    eprintln!("nan mesh: {e}");
    assert!(e.to_string().contains("refusing to write") && e.to_string().contains("vertex 1"));
    let mut m = tri();
    m.faces.push([0, 1, 3]);
    let e = write_mesh(&dir.join("range.obj"), &m, &WriteOptions::default()).unwrap_err();
    eprintln!("range mesh: {e}");
    assert!(e.to_string().contains("face 1"));
    let mut m = tri();
    m.attributes.colors = Some(vec![[1.0; 4]]);
    let e = write_mesh(&dir.join("col.ply"), &m, &WriteOptions::default()).unwrap_err();
    eprintln!("colour mesh: {e}");
    assert!(e.to_string().contains("1 colours for 3 vertices"));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A grid big enough that writing it takes many buffer flushes.
fn big_mesh(n: u32) -> Mesh {
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            positions.push([i as f64 / 3.0, j as f64 / 7.0, ((i * j) as f64).sin()]);
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i;
            faces.push([a, a + 1, a + n]);
            faces.push([a + 1, a + n + 1, a + n]);
        }
    }
    Mesh::new(positions, faces)
}

/// Child-process helpers: the test binary re-runs itself with `TVDENOISE_CHILD` set.
#[cfg(unix)]
fn spawn_self(test: &str, env: &[(&str, &Path)], shell_prefix: &str) -> std::process::Child {
    let exe = std::env::current_exe().unwrap();
    let mut cmd = std::process::Command::new("sh");
    cmd.arg("-c")
        .arg(format!(
            "{shell_prefix} exec \"$0\" --exact {test} --nocapture --test-threads 1"
        ))
        .arg(exe)
        .env("TVDENOISE_CHILD", "1");
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.spawn().unwrap()
}

/// Child: write a big mesh with force over an existing target under a file-size limit, so
/// the write fails midway with EFBIG, as on a full disk.
#[test]
fn child_write_fails_midway() {
    let Some(dir) = std::env::var_os("TVDENOISE_CHILD_DIR") else {
        return;
    };
    let target = Path::new(&dir).join("out.obj");
    let e = write_mesh(
        &target,
        &big_mesh(300),
        &WriteOptions {
            force: true,
            ..Default::default()
        },
    )
    .unwrap_err();
    eprintln!("write failure: {e}");
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("out.obj") && e.to_string().contains("writing"));
}

#[cfg(unix)]
#[test]
fn failure_mid_write_leaves_no_temp_and_no_clobbered_target() {
    if std::env::var_os("TVDENOISE_CHILD").is_some() {
        return;
    }
    let dir = temp_dir("midway");
    let target = dir.join("out.obj");
    std::fs::write(&target, "precious").unwrap();
    // `ulimit -f 64` caps files at 32-64 KiB; SIGXFSZ is ignored so write() returns EFBIG.
    let status = spawn_self(
        "child_write_fails_midway",
        &[("TVDENOISE_CHILD_DIR", &dir)],
        "trap '' XFSZ; ulimit -f 64;",
    )
    .wait()
    .unwrap();
    assert!(status.success(), "child failed: {status}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "precious");
    assert!(tmp_files(&dir).is_empty(), "{:?}", tmp_files(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Child: install the Ctrl-C cleanup and keep writing a big mesh until interrupted.
#[test]
fn child_write_until_interrupted() {
    let Some(dir) = std::env::var_os("TVDENOISE_INTERRUPT_DIR") else {
        return;
    };
    assert!(tvdenoise::mesh::io::install_interrupt_cleanup());
    assert!(
        tvdenoise::mesh::io::install_interrupt_cleanup(),
        "second call is harmless"
    );
    let m = big_mesh(400);
    let target = Path::new(&dir).join("out.ply");
    let opts = WriteOptions {
        force: true,
        ply_ascii: true,
    };
    for _ in 0..10_000 {
        let _ = write_mesh(&target, &m, &opts);
    }
}

#[cfg(unix)]
#[test]
fn ctrl_c_during_write_removes_the_temporary_file() {
    if std::env::var_os("TVDENOISE_CHILD").is_some() {
        return;
    }
    let dir = temp_dir("ctrlc");
    let mut child = spawn_self(
        "child_write_until_interrupted",
        &[("TVDENOISE_INTERRUPT_DIR", &dir)],
        "",
    );
    let start = std::time::Instant::now();
    while tmp_files(&dir).is_empty() {
        assert!(
            start.elapsed().as_secs() < 60,
            "the child never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status}");
    assert!(tmp_files(&dir).is_empty(), "{:?}", tmp_files(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}
