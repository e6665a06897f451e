//! Mesh I/O: round trips through every format keep vertex count, order and bits, faces and
//! attributes; polygons are fan-triangulated; OBJ groups keep the global vertex order;
//! PLY/OFF variants read correctly; the test meshes in ../shared/data read with the
//! documented counts.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use tvdenoise::mesh::io::{
    read_mesh, read_mesh_from, write_mesh, write_mesh_to, CornerTexcoords, Format, WriteOptions,
};
use tvdenoise::mesh::{Attributes, Mesh};

/// A fresh, empty directory under the system temp dir, unique to this test and process.
fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let d = std::env::temp_dir().join(format!(
        "tvdenoise-io-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read_str(name: &str, content: &str) -> tvdenoise::Result<Mesh> {
    let format = Format::from_path(Path::new(name)).unwrap();
    read_mesh_from(
        content.as_bytes(),
        format,
        Path::new(name),
        content.len() as u64,
    )
}

/// Positions chosen to break anything that is not shortest-round-trip exact: thirds,
/// 0.1, subnormal-adjacent and huge magnitudes, negative zero, plus an isolated vertex
/// (index 4) and a degenerate and a duplicated face.
fn awkward_mesh() -> Mesh {
    let positions = vec![
        [0.0, 0.0, 0.0],
        [1.0 / 3.0, 0.1, -0.0],
        [2.0f64.sqrt(), 1e-300, 123456.789012345],
        [-2.5e17, 7.0e-6, 0.30000000000000004],
        [9.0, 9.0, 9.0], // referenced by no face
        [f64::MIN_POSITIVE, -1.0 / 7.0, 1e16],
    ];
    let faces = vec![[0, 1, 2], [0, 2, 3], [1, 3, 5], [0, 1, 2], [2, 2, 3]];
    Mesh::new(positions, faces)
}

fn assert_same_geometry(a: &Mesh, b: &Mesh) {
    assert_eq!(a.positions.len(), b.positions.len(), "vertex count");
    for (i, (p, q)) in a.positions.iter().zip(&b.positions).enumerate() {
        assert_eq!(
            p.map(f64::to_bits),
            q.map(f64::to_bits),
            "vertex {i}: {p:?} vs {q:?}"
        );
    }
    assert_eq!(a.faces, b.faces, "faces");
}

fn round_trip(mesh: &Mesh, name: &str, ply_ascii: bool) -> Mesh {
    let dir = temp_dir("rt");
    let path = dir.join(name);
    write_mesh(
        &path,
        mesh,
        &WriteOptions {
            force: false,
            ply_ascii,
        },
    )
    .unwrap();
    let back = read_mesh(&path).unwrap();
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n.to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    back
}

#[test]
fn round_trip_every_format_is_bit_exact() {
    let m = awkward_mesh();
    for (name, ascii) in [
        ("m.obj", false),
        ("m.off", false),
        ("m.ply", true),
        ("m.ply", false),
        ("M.OBJ", false),
    ] {
        let back = round_trip(&m, name, ascii);
        assert_same_geometry(&m, &back);
        assert_eq!(back.attributes, Attributes::default(), "{name}");
    }
}

#[test]
fn round_trip_keeps_colours() {
    let mut m = awkward_mesh();
    // k/255 values survive PLY's uchar; OBJ keeps rgb only, OFF keeps rgba floats.
    let colors: Vec<[f32; 4]> = (0..m.positions.len())
        .map(|i| {
            let k = (i * 40) as f32;
            [
                k / 255.0,
                (255.0 - k) / 255.0,
                1.0,
                if i == 2 { 0.0 } else { 1.0 },
            ]
        })
        .collect();
    m.attributes.colors = Some(colors.clone());
    for (name, ascii) in [("c.off", false), ("c.ply", true), ("c.ply", false)] {
        let back = round_trip(&m, name, ascii);
        assert_same_geometry(&m, &back);
        assert_eq!(back.attributes.colors.as_ref(), Some(&colors), "{name}");
    }
    let back = round_trip(&m, "c.obj", false);
    let rgb_only: Vec<[f32; 4]> = colors.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
    assert_eq!(back.attributes.colors, Some(rgb_only));
}

#[test]
fn round_trip_keeps_per_vertex_texcoords() {
    let mut m = awkward_mesh();
    let uv: Vec<[f32; 2]> = (0..m.positions.len())
        .map(|i| [i as f32 / 7.0, 1.0 - i as f32 * 0.1])
        .collect();
    m.attributes.texcoords = Some(uv.clone());
    for (name, ascii) in [("t.off", false), ("t.ply", true), ("t.ply", false)] {
        let back = round_trip(&m, name, ascii);
        assert_same_geometry(&m, &back);
        assert_eq!(back.attributes.texcoords.as_ref(), Some(&uv), "{name}");
    }
    // OBJ stores texture coordinates per corner; one per vertex here, so both views return.
    let back = round_trip(&m, "t.obj", false);
    assert_same_geometry(&m, &back);
    assert_eq!(back.attributes.texcoords.as_ref(), Some(&uv));
}

/// A cube face pair with a texture seam: vertex 1 has two different `vt`s.
const OBJ_SEAM: &str = "\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
vt 0 0
vt 0.5 0
vt 0.5 1
vt 0 1
vt 0.75 0
vt 1 0
f 1/1 2/2 3/3
f 1/1 3/3 4/4
f 2/5 5/6 3/3
";

#[test]
fn obj_corner_texcoords_survive_an_obj_round_trip() {
    let m = read_str("seam.obj", OBJ_SEAM).unwrap();
    let ct = m.attributes.corner_texcoords.clone().unwrap();
    assert_eq!(ct.uvs.len(), 6);
    assert_eq!(ct.corners, vec![[0, 1, 2], [0, 2, 3], [4, 5, 2]]);
    assert_eq!(
        m.attributes.texcoords, None,
        "a seam has no per-vertex mapping"
    );
    let back = round_trip(&m, "seam.obj", false);
    assert_same_geometry(&m, &back);
    assert_eq!(back.attributes.corner_texcoords, Some(ct.clone()));
    // PLY keeps them as a per-corner (wedge) list: same values per corner.
    let ply = round_trip(&m, "seam.ply", false);
    let pct = ply.attributes.corner_texcoords.unwrap();
    for (f, (c0, c1)) in ct.corners.iter().zip(&pct.corners).enumerate() {
        for k in 0..3 {
            assert_eq!(ct.uvs[c0[k] as usize], pct.uvs[c1[k] as usize], "face {f}");
        }
    }
}

#[test]
fn obj_corners_without_texcoords_are_marked_none() {
    let src = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0.5 0.5\nf 1 2 3\nf 2/1 4/1 3/1\n";
    let m = read_str("mixed.obj", src).unwrap();
    let ct = m.attributes.corner_texcoords.clone().unwrap();
    assert_eq!(ct.corners[0], [CornerTexcoords::NONE; 3]);
    assert_eq!(ct.corners[1], [0, 0, 0]);
    let back = round_trip(&m, "mixed.obj", false);
    assert_eq!(back.attributes.corner_texcoords, Some(ct));
}

#[test]
fn polygons_are_fan_triangulated() {
    let expect = vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5], [0, 5, 6]];
    let obj =
        "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 2 0\nv -1 1 0\nv 3 3 3\nf 1 2 3 4\nf 1 4 5 6\n";
    let m = read_str("poly.obj", obj).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
    assert_eq!(m.positions.len(), 7);
    let off = "OFF\n7 1 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n-1 1 0\n3 3 3\n7 0 1 2 3 4 5 6\n";
    assert_eq!(read_str("poly.off", off).unwrap().faces, expect);
    let ply = "ply\nformat ascii 1.0\nelement vertex 7\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n-1 1 0\n3 3 3\n7 0 1 2 3 4 5 6\n";
    assert_eq!(read_str("poly.ply", ply).unwrap().faces, expect);
}

/// Vertices interleaved with faces across objects and groups, one vertex shared by two
/// groups, one referenced by none, faces before some of their vertices, relative indices.
const OBJ_GROUPS: &str = "\
# two objects, three groups
mtllib none.mtl
o first
v 0 0 0
v 1 0 0
v 0 1 0
g a
usemtl red
f 1 2 3
v 5 5 5
o second
v 1 1 0
g b
s 1
f 2 -1 3
g c
f 4 5 6
v 2 0 0
v 2 1 0
l 1 2
";

#[test]
fn obj_groups_keep_the_global_vertex_order_and_count() {
    let m = read_str("groups.obj", OBJ_GROUPS).unwrap();
    assert_eq!(
        m.positions,
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 5.0, 5.0],
            [1.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
        ]
    );
    assert_eq!(m.faces, vec![[0, 1, 2], [1, 4, 2], [3, 4, 5]]);
}

/// tobj (the obvious OBJ crate) is the oracle for what a face's corners are: both readers
/// must give the same triangles as position triples, whatever tobj does to vertex order.
/// Also records why we do not read through tobj: on this file it returns fewer vertices,
/// per group, in first-reference order.
#[test]
fn obj_reader_agrees_with_tobj_on_triangles() {
    let ours = read_str("groups.obj", OBJ_GROUPS).unwrap();
    let opts = tobj::LoadOptions {
        triangulate: true,
        ignore_lines: true,
        ignore_points: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut OBJ_GROUPS.as_bytes(), &opts, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .unwrap();
    let mut theirs = Vec::new();
    let mut tobj_vertices = 0;
    for m in &models {
        let p = &m.mesh.positions;
        tobj_vertices += p.len() / 3;
        for t in m.mesh.indices.chunks(3) {
            theirs.push(t.iter().map(|&i| {
                let i = i as usize * 3;
                [p[i], p[i + 1], p[i + 2]]
            }));
        }
    }
    let theirs: Vec<Vec<[f32; 3]>> = theirs.into_iter().map(|t| t.collect()).collect();
    let ours_t: Vec<Vec<[f32; 3]>> = ours
        .faces
        .iter()
        .map(|f| {
            f.iter()
                .map(|&v| ours.positions[v as usize].map(|c| c as f32))
                .collect()
        })
        .collect();
    assert_eq!(ours_t, theirs);
    eprintln!(
        "tobj: {} models, {tobj_vertices} vertices; ours: {} vertices in file order",
        models.len(),
        ours.positions.len()
    );
    assert_ne!(tobj_vertices, ours.positions.len());
}

#[test]
fn cross_format_conversion_keeps_everything_the_formats_share() {
    let mut m = awkward_mesh();
    m.attributes.colors = Some(
        (0..m.positions.len())
            .map(|i| [i as f32 / 255.0, 0.0, 1.0, 1.0])
            .collect(),
    );
    let dir = temp_dir("cross");
    let mut current = m.clone();
    for name in ["a.ply", "b.off", "c.obj", "d.ply", "e.obj"] {
        let p = dir.join(name);
        write_mesh(&p, &current, &WriteOptions::default()).unwrap();
        current = read_mesh(&p).unwrap();
        assert_same_geometry(&m, &current);
        assert_eq!(current.attributes.colors, m.attributes.colors, "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_mesh_to_a_buffer_matches_the_file() {
    let m = awkward_mesh();
    let dir = temp_dir("buf");
    for (name, format) in [
        ("x.obj", Format::Obj),
        ("x.off", Format::Off),
        ("x.ply", Format::Ply),
    ] {
        let p = dir.join(name);
        write_mesh(&p, &m, &WriteOptions::default()).unwrap();
        let mut buf = Vec::new();
        write_mesh_to(&mut buf, &m, format, false).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), buf, "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn obj_details() {
    // w divides, colours 0..255 are scaled, relative indices, CRLF, BOM, inline comments,
    // vn and v//vn, duplicate and degenerate faces kept.
    let src = "\u{feff}v 2 4 6 2\r\nv 1 0 0 255 0 0\r\nv 0 1 0 0 255 0\r\nvn 0 0 1\r\nf 1//1 2//1 3//1 # c\r\nf -3 -2 -1\r\nf 1 1 2\r\n";
    let m = read_str("d.obj", src).unwrap();
    assert_eq!(m.positions[0], [1.0, 2.0, 3.0]);
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 1, 2], [0, 0, 1]]);
    let c = m.attributes.colors.unwrap();
    assert_eq!(c[0], [1.0, 1.0, 1.0, 1.0], "uncoloured vertex is white");
    assert_eq!(c[1], [1.0, 0.0, 0.0, 1.0]);
    // Forward reference to a vertex defined later is allowed.
    let fwd = read_str("f.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    assert_eq!(fwd.faces, vec![[0, 1, 2]]);
}

#[test]
fn off_variants() {
    let coff = "COFF # header comment\n\n# counts\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 0 255 0\n0 1 0 0 0 255 128\n3 0 1 2 0.5 0.5 0.5\n";
    let m = read_str("c.off", coff).unwrap();
    let c = m.attributes.colors.unwrap();
    assert_eq!(c[0], [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(c[1], [0.0, 1.0, 0.0, 1.0], "missing alpha is opaque");
    assert_eq!(c[2][3], 128.0 / 255.0);
    let same_line = read_str("s.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    assert_eq!(same_line.faces, vec![[0, 1, 2]]);
    let no_keyword = read_str("n.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    assert_eq!(no_keyword.positions.len(), 3);
    let noff = read_str(
        "nn.off",
        "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n",
    )
    .unwrap();
    assert_eq!(noff.positions[1], [1.0, 0.0, 0.0]);
    let st = read_str(
        "st.off",
        "STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n",
    )
    .unwrap();
    assert_eq!(st.attributes.texcoords.unwrap()[2], [0.0, 1.0]);
    let h = read_str("h.off", "4OFF\n3 1 0\n2 0 0 2\n1 0 0 1\n0 3 0 3\n3 0 1 2\n").unwrap();
    assert_eq!(
        h.positions,
        vec![[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    );
    let nd = read_str("d.off", "nOFF\n3\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
    assert_eq!(nd.faces.len(), 1);
}

/// Builds a binary PLY with an unknown element first, unusual types and a per-face extra.
fn binary_ply(big_endian: bool) -> Vec<u8> {
    let fmt = if big_endian {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let header = format!(
        "ply\nformat {fmt} 1.0\ncomment unusual layout\nobj_info made by hand\n\
element camera 1\nproperty float view_px\nproperty list uchar short junk\n\
element vertex 4\nproperty double x\nproperty float y\nproperty short z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty float s\nproperty float t\nproperty int flags\n\
element face 2\nproperty uchar nothing\nproperty list ushort uint vertex_index\nproperty list uchar float extra\n\
element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    );
    let mut b = header.into_bytes();
    macro_rules! put {
        ($v:expr) => {{
            let v = $v;
            if big_endian {
                b.extend_from_slice(&v.to_be_bytes())
            } else {
                b.extend_from_slice(&v.to_le_bytes())
            }
        }};
    }
    put!(1.5f32);
    b.push(2);
    put!(7i16);
    put!(-8i16);
    for (i, (x, y, z)) in [
        (0.1f64, 0.0f32, 0i16),
        (1.0, 0.0, 0),
        (1.0, 1.0, 0),
        (0.0, 1.0, -3),
    ]
    .into_iter()
    .enumerate()
    {
        put!(x);
        put!(y);
        put!(z);
        b.extend_from_slice(&[255, (i * 50) as u8, 0]);
        put!(i as f32 * 0.25);
        put!(1.0f32);
        put!(-1i32);
    }
    // A quad (two triangles) then a triangle.
    b.push(9);
    put!(4u16);
    for v in [0u32, 1, 2, 3] {
        put!(v);
    }
    b.push(1);
    put!(0.5f32);
    b.push(9);
    put!(3u16);
    for v in [3u32, 2, 1] {
        put!(v);
    }
    b.push(0);
    put!(0i32);
    put!(1i32);
    b
}

#[test]
fn ply_binary_both_endians_with_unknown_elements_and_types() {
    for be in [false, true] {
        let bytes = binary_ply(be);
        let m = read_mesh_from(
            &bytes[..],
            Format::Ply,
            Path::new("x.ply"),
            bytes.len() as u64,
        )
        .unwrap_or_else(|e| panic!("big_endian={be}: {e}"));
        assert_eq!(m.positions[0], [0.1, 0.0, 0.0]);
        assert_eq!(m.positions[3], [0.0, 1.0, -3.0]);
        assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
        let c = m.attributes.colors.as_ref().unwrap();
        assert_eq!(c[1], [1.0, 50.0 / 255.0, 0.0, 1.0]);
        assert_eq!(m.attributes.texcoords.as_ref().unwrap()[2], [0.5, 1.0]);
    }
}

#[test]
fn ply_tristrips_are_unrolled() {
    let src = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 2 0\n8 0 1 2 3 -1 2 3 4\n";
    let m = read_str("s.ply", src).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4]]);
}

#[test]
fn unreferenced_vertices_duplicates_and_degenerates_are_kept() {
    let src = "OFF\n5 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n7 7 7\n3 0 1 2\n3 0 1 2\n3 2 1 0\n3 0 0 0\n";
    let m = read_str("k.off", src).unwrap();
    assert_eq!(m.positions.len(), 5);
    assert_eq!(m.faces.len(), 4);
}

/// Vertex and face counts of the project's test meshes, from ../shared/data/README.md.
#[test]
fn shared_test_meshes_read_with_documented_counts() {
    let Some(root) =
        tvdenoise::testdata::shared_data("shared_test_meshes_read_with_documented_counts", "")
    else {
        return;
    };
    let expected = [
        ("fandisk", 6475, 12946),
        ("bunny", 34834, 69451),
        ("igea", 134345, 268686),
    ];
    for (name, v, f) in expected {
        let clean = root.join(format!("clean/{name}.obj"));
        let m = read_mesh(&clean).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((m.positions.len(), m.faces.len()), (v, f), "{name}");
        for entry in std::fs::read_dir(root.join("noisy")).unwrap() {
            let p = entry.unwrap().path();
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            if file.starts_with(&format!("{name}_")) && file.ends_with(".obj") {
                let n = read_mesh(&p).unwrap_or_else(|e| panic!("{e}"));
                assert_eq!((n.positions.len(), n.faces.len()), (v, f), "{file}");
                assert_eq!(
                    n.faces, m.faces,
                    "{file}: noisy and clean share connectivity"
                );
            }
        }
    }
    // Bit-exact through PLY for a real mesh.
    let fandisk = read_mesh(&root.join("clean/fandisk.obj")).unwrap();
    let back = round_trip(&fandisk, "fandisk.ply", false);
    assert_same_geometry(&fandisk, &back);
}

/// A named pipe has no length: the reader must not rely on one (no early size check can
/// refuse it, and reservations stay capped).
#[cfg(unix)]
#[test]
fn reads_from_a_pipe() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("pipe.ply");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("SKIPPED reads_from_a_pipe: mkfifo failed");
        return;
    }
    let m = awkward_mesh();
    let mut bytes = Vec::new();
    write_mesh_to(&mut bytes, &m, Format::Ply, false).unwrap();
    let writer_path = fifo.clone();
    let writer = std::thread::spawn(move || std::fs::write(writer_path, bytes).unwrap());
    let back = read_mesh(&fifo).unwrap();
    writer.join().unwrap();
    assert_same_geometry(&m, &back);
    std::fs::remove_dir_all(&dir).unwrap();
}
