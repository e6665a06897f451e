//! Fuzzing the readers with proptest: random bytes, random bytes behind valid headers, and
//! valid files (from random meshes) with random byte- and token-level mutations. A reader
//! must never panic: it returns `Ok` with a consistent mesh (finite positions, indices in
//! range, attribute arrays of the right length) or an `Err`. Random meshes must also round
//! trip bit-exactly through every format.
//!
//! Each property runs `TVDENOISE_FUZZ_CASES` cases (default 256); e.g.
//! `TVDENOISE_FUZZ_CASES=200000 cargo test --release --test fuzz_readers -- --nocapture`
//! for a long run. Crashes found are kept as named regression tests at the end.

use std::path::Path;
use std::time::Instant;

use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use tvdenoise::mesh::io::{read_mesh_from, write_mesh_to, Format};
use tvdenoise::mesh::Mesh;

fn cases() -> u32 {
    std::env::var("TVDENOISE_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        // Regressions are kept as named tests below, not as files in the source tree.
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    })
}

const FORMATS: [(Format, &str); 3] = [
    (Format::Obj, "fuzz.obj"),
    (Format::Off, "fuzz.off"),
    (Format::Ply, "fuzz.ply"),
];

/// Reads `bytes` as `format`; panics (failing the case) only if the reader returns a mesh
/// that breaks the invariants the rest of the crate relies on. A reader panic propagates.
fn check(bytes: &[u8], format: Format, name: &str) -> Result<(), TestCaseError> {
    match read_mesh_from(bytes, format, Path::new(name), bytes.len() as u64) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(msg.contains(name), "error does not name the file: {}", msg);
        }
        Ok(m) => {
            let n = m.positions.len();
            prop_assert!(!m.faces.is_empty());
            prop_assert!(m.positions.iter().flatten().all(|c| c.is_finite()));
            prop_assert!(m.faces.iter().flatten().all(|&v| (v as usize) < n));
            if let Some(c) = &m.attributes.colors {
                prop_assert_eq!(c.len(), n);
            }
            if let Some(t) = &m.attributes.texcoords {
                prop_assert_eq!(t.len(), n);
            }
            if let Some(ct) = &m.attributes.corner_texcoords {
                prop_assert_eq!(ct.corners.len(), m.faces.len());
            }
        }
    }
    Ok(())
}

/// A random small mesh, sometimes with colours, per-vertex or per-corner texture
/// coordinates, and with awkward coordinates.
fn arb_mesh() -> impl Strategy<Value = Mesh> {
    (3usize..24).prop_flat_map(|n| {
        let coord = prop_oneof![
            -1e3f64..1e3,
            any::<f64>().prop_filter("finite", |c| c.is_finite()),
            Just(0.1),
            Just(-0.0),
            Just(1e-310),
        ];
        (
            vec([coord.clone(), coord.clone(), coord], n),
            vec([0..n as u32, 0..n as u32, 0..n as u32], 1..40),
            any::<u8>(),
        )
            .prop_map(move |(positions, faces, attrs)| {
                let mut m = Mesh::new(positions, faces);
                if attrs & 1 != 0 {
                    m.attributes.colors = Some(
                        (0..n)
                            .map(|i| [(i % 256) as f32 / 255.0, 0.0, 1.0, 1.0])
                            .collect(),
                    );
                }
                if attrs & 2 != 0 {
                    m.attributes.texcoords = Some(
                        (0..n)
                            .map(|i| [i as f32 * 0.37, 1.0 / (i + 1) as f32])
                            .collect(),
                    );
                }
                m
            })
    })
}

/// A random mesh written in a random format (OBJ, OFF, ASCII PLY, binary PLY).
fn arb_file() -> impl Strategy<Value = (Vec<u8>, Format, &'static str)> {
    (arb_mesh(), 0usize..4).prop_map(|(m, k)| {
        let (format, name, ascii) = [
            (Format::Obj, "fuzz.obj", false),
            (Format::Off, "fuzz.off", false),
            (Format::Ply, "fuzz.ply", true),
            (Format::Ply, "fuzz.ply", false),
        ][k];
        let mut buf = Vec::new();
        write_mesh_to(&mut buf, &m, format, ascii).expect("in-memory write");
        (buf, format, name)
    })
}

/// One edit of a file.
#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, u8),
    Delete(usize, usize),
    Truncate(usize),
    DuplicateRange(usize, usize),
    /// Replace the k-th whitespace-separated token by a nasty value.
    Token(usize, &'static str),
}

const NASTY: [&str; 20] = [
    "0",
    "-1",
    "1",
    "3",
    "255",
    "256",
    "65536",
    "4294967295",
    "4294967296",
    "-4294967297",
    "9223372036854775807",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "0.5",
    "x",
    "",
    "1/2/3/4",
    "list",
];

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Flip(p, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Mutation::Insert(p, b)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Mutation::Delete(p, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1usize..200).prop_map(|(p, n)| Mutation::DuplicateRange(p, n)),
        (any::<usize>(), proptest::sample::select(&NASTY[..]))
            .prop_map(|(k, t)| Mutation::Token(k, t)),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len().max(1);
    match *m {
        Mutation::Flip(p, b) => {
            if !bytes.is_empty() {
                bytes[p % len] ^= b | 1;
            }
        }
        Mutation::Insert(p, b) => bytes.insert(p % (bytes.len() + 1), b),
        Mutation::Delete(p, n) => {
            let s = p % len;
            let e = (s + n).min(bytes.len());
            if s < e {
                bytes.drain(s..e);
            }
        }
        Mutation::Truncate(p) => bytes.truncate(p % len),
        Mutation::DuplicateRange(p, n) => {
            let s = p % len;
            let e = (s + n).min(bytes.len());
            if s < e {
                let chunk = bytes[s..e].to_vec();
                bytes.splice(e..e, chunk);
            }
        }
        Mutation::Token(k, t) => {
            let mut spans = Vec::new();
            let mut start = None;
            for (i, &b) in bytes.iter().enumerate() {
                match (b.is_ascii_whitespace(), start) {
                    (false, None) => start = Some(i),
                    (true, Some(s)) => {
                        spans.push((s, i));
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s) = start {
                spans.push((s, bytes.len()));
            }
            if !spans.is_empty() {
                let (s, e) = spans[k % spans.len()];
                bytes.splice(s..e, t.bytes());
            }
        }
    }
}

/// Runs a property, printing how many cases ran and how long it took.
fn run<S: Strategy>(label: &str, strategy: S, test: impl Fn(S::Value) -> Result<(), TestCaseError>)
where
    S::Value: std::fmt::Debug,
{
    let t = Instant::now();
    let mut r = runner();
    let result = r.run(&strategy, test);
    eprintln!(
        "{label}: {} cases in {:.1} s",
        cases(),
        t.elapsed().as_secs_f64()
    );
    if let Err(e) = result {
        panic!("{label}: {e}");
    }
}

#[test]
fn random_bytes_never_panic() {
    run("random bytes", vec(any::<u8>(), 0..2048), |bytes| {
        for (f, name) in FORMATS {
            check(&bytes, f, name)?;
        }
        Ok(())
    });
}

/// Headers that get the readers past their first checks, followed by random bytes.
fn arb_prefixed() -> impl Strategy<Value = Vec<u8>> {
    let headers = proptest::sample::select(vec![
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 2\nproperty list uint short vertex_index\nproperty list uchar float texcoord\nend_header\n",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
        "ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n",
        "OFF\n3 1 0\n",
        "COFF\n4 2 0\n",
        "STCNOFF\n3 1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
    ]);
    (headers, vec(any::<u8>(), 0..512)).prop_map(|(h, tail)| {
        let mut b = h.as_bytes().to_vec();
        b.extend(tail);
        b
    })
}

#[test]
fn valid_headers_with_random_bodies_never_panic() {
    run("valid headers + random bytes", arb_prefixed(), |bytes| {
        for (f, name) in FORMATS {
            check(&bytes, f, name)?;
        }
        Ok(())
    });
}

#[test]
fn mutated_valid_files_never_panic() {
    run(
        "mutated valid files",
        (arb_file(), vec(arb_mutation(), 1..8)),
        |((mut bytes, format, name), muts)| {
            for m in &muts {
                apply(&mut bytes, m);
            }
            check(&bytes, format, name)
        },
    );
}

#[test]
fn random_meshes_round_trip_bit_exactly() {
    run(
        "round trip",
        arb_file_with_mesh(),
        |(m, bytes, format, name)| {
            let back = read_mesh_from(&bytes[..], format, Path::new(name), bytes.len() as u64)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(back.positions.len(), m.positions.len());
            for (p, q) in m.positions.iter().zip(&back.positions) {
                prop_assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits));
            }
            prop_assert_eq!(&back.faces, &m.faces);
            prop_assert_eq!(&back.attributes.colors, &m.attributes.colors);
            if m.attributes.texcoords.is_some() {
                prop_assert_eq!(&back.attributes.texcoords, &m.attributes.texcoords);
            }
            Ok(())
        },
    );
}

fn arb_file_with_mesh() -> impl Strategy<Value = (Mesh, Vec<u8>, Format, &'static str)> {
    (arb_mesh(), 0usize..4).prop_map(|(m, k)| {
        let (format, name, ascii) = [
            (Format::Obj, "rt.obj", false),
            (Format::Off, "rt.off", false),
            (Format::Ply, "rt.ply", true),
            (Format::Ply, "rt.ply", false),
        ][k];
        let mut buf = Vec::new();
        write_mesh_to(&mut buf, &m, format, ascii).expect("in-memory write");
        (m, buf, format, name)
    })
}

// ---- regressions found by the fuzzer (each once panicked or misbehaved) ----

/// Found in review while fuzzing: an element without properties and a count near 2^64 made
/// the PLY reader loop over nothing for ages (a hang, which proptest cannot see).
#[test]
fn regression_ply_element_without_properties_and_huge_count() {
    let header = "ply\nformat FMT 1.0\nelement junk 18446744073709551615\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let t = Instant::now();
    let ascii = header.replace("FMT", "ascii") + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    let m = read_mesh_from(
        ascii.as_bytes(),
        Format::Ply,
        Path::new("junk.ply"),
        ascii.len() as u64,
    )
    .unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2]]);
    let mut bin = header.replace("FMT", "binary_little_endian").into_bytes();
    for c in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        bin.extend_from_slice(&c.to_le_bytes());
    }
    bin.push(3);
    for i in [0i32, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let m = read_mesh_from(
        &bin[..],
        Format::Ply,
        Path::new("junk.ply"),
        bin.len() as u64,
    )
    .unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2]]);
    assert!(t.elapsed().as_secs() < 5);
}

/// Lying counts on an unbounded stream (`byte_len` unknown): reservations stay capped, so
/// this returns an error quickly instead of reserving ~100 GB.
#[test]
fn regression_lying_counts_on_an_unbounded_stream() {
    let s = "ply\nformat binary_little_endian 1.0\nelement vertex 4294967295\nproperty double x\nproperty double y\nproperty double z\nelement face 4294967295\nproperty list uchar int vertex_indices\nend_header\n\0\0\0";
    let e =
        read_mesh_from(s.as_bytes(), Format::Ply, Path::new("stream.ply"), u64::MAX).unwrap_err();
    assert!(e.to_string().contains("binary payload too short"), "{e}");
    let off = "OFF\n4294967295 4294967295 0\n0 0 0\n";
    let e = read_mesh_from(
        off.as_bytes(),
        Format::Off,
        Path::new("stream.off"),
        u64::MAX,
    )
    .unwrap_err();
    assert!(e.to_string().contains("file ends after 1 of"), "{e}");
}
