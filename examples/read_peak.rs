//! Peak memory of reading a mesh, against the file size and the mesh's own size.
//!
//! ```text
//! cargo run --release --example read_peak -- --grid 2000 /tmp/grid.obj   # write a test OBJ
//! cargo run --release --example read_peak -- /tmp/grid.obj               # our reader
//! cargo run --release --example read_peak -- /tmp/grid.obj --tobj        # tobj, to compare
//! cargo run --release --example read_peak -- /tmp/grid.obj --write /tmp/grid.ply  # convert
//! ```
//!
//! The peak is the process's high-water resident set (`VmHWM` in `/proc/self/status`,
//! Linux only), so it includes the program itself (a few MB).

use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

/// A `/proc/self/status` field in MiB (0 where unavailable).
fn status_mib(field: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(field))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

const MIB: f64 = 1024.0 * 1024.0;

/// Writes an n x n grid with wavy heights as OBJ, streaming (no mesh in memory).
fn write_grid(n: u32, path: &Path) -> std::io::Result<()> {
    let mut w = BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            writeln!(
                w,
                "v {x} {y} {}",
                (x * 17.0).sin() * (y * 13.0).cos() * 0.05
            )?;
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i + 1;
            writeln!(w, "f {} {} {}", a, a + 1, a + n)?;
            writeln!(w, "f {} {} {}", a + 1, a + n + 1, a + n)?;
        }
    }
    w.flush()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--grid") {
        let (Some(n), Some(out)) = (args.get(1).and_then(|s| s.parse().ok()), args.get(2)) else {
            eprintln!("usage: read_peak --grid N OUT.obj");
            std::process::exit(2);
        };
        if let Err(e) = write_grid(n, Path::new(out)) {
            eprintln!("{out}: {e}");
            std::process::exit(1);
        }
        return;
    }
    let Some(file) = args.first() else {
        eprintln!("usage: read_peak FILE [--tobj | --write OUT] | read_peak --grid N OUT.obj");
        std::process::exit(2);
    };
    let use_tobj = args.iter().any(|a| a == "--tobj");
    let path = Path::new(file);
    let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) as f64 / MIB;
    let before = status_mib("VmHWM:");
    let t = Instant::now();
    let (v, f, mesh_mib) = if use_tobj {
        let opts = tobj::LoadOptions {
            triangulate: true,
            ..Default::default()
        };
        match tobj::load_obj(path, &opts) {
            Ok((models, _)) => {
                let v: usize = models.iter().map(|m| m.mesh.positions.len() / 3).sum();
                let i: usize = models.iter().map(|m| m.mesh.indices.len()).sum();
                // tobj stores f32 positions and u32 indices.
                (v, i / 3, (v * 12 + i * 4) as f64 / MIB)
            }
            Err(e) => {
                eprintln!("{file}: tobj: {e}");
                std::process::exit(1);
            }
        }
    } else {
        match tvdenoise::mesh::io::read_mesh(path) {
            Ok(m) => {
                if let Some(out) = args
                    .iter()
                    .position(|a| a == "--write")
                    .and_then(|i| args.get(i + 1))
                {
                    let t = Instant::now();
                    let opts = tvdenoise::mesh::io::WriteOptions {
                        force: true,
                        ply_ascii: false,
                    };
                    if let Err(e) = tvdenoise::mesh::io::write_mesh(Path::new(out), &m, &opts) {
                        eprintln!("{e}");
                        std::process::exit(1);
                    }
                    println!("wrote {out} in {:.1} s", t.elapsed().as_secs_f64());
                }
                (
                    m.positions.len(),
                    m.faces.len(),
                    (m.positions.len() * 24 + m.faces.len() * 12) as f64 / MIB,
                )
            }
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    };
    let secs = t.elapsed().as_secs_f64();
    let peak = status_mib("VmHWM:");
    println!(
        "{} reader: {v} vertices, {f} triangles in {secs:.1} s; file {size:.0} MiB, mesh {mesh_mib:.0} MiB, peak RSS {peak:.0} MiB (before reading {before:.0} MiB), peak/mesh {:.2}, peak/file {:.2}",
        if use_tobj { "tobj" } else { "tvdenoise" },
        peak / mesh_mib.max(1e-9),
        peak / size.max(1e-9)
    );
}
