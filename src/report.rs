//! Evaluation and benchmark reporting: the data-folder manifest, the reference figures the
//! evaluation compares against (the paper's and the best tuned peers'), the benchmark's
//! JSON schema, and a dependency-free SVG log-log plot.
//!
//! `tvdenoise eval` and `benches/scaling.rs` share these so that the report can embed the
//! benchmark's plot from its JSON alone, and so that the reference numbers live in one place
//! with their sources named.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// One noisy input of a data folder, as listed in `noisy/manifest.json` (paths relative to
/// the folder). Fields the evaluation does not use (noise std, counts) are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// Unique name of the input, e.g. `bunny_normal_s0.2`.
    pub id: String,
    /// Name of the clean mesh it was made from, e.g. `bunny`.
    pub mesh: String,
    /// Clean mesh, relative to the data folder.
    pub clean: String,
    /// Noisy mesh, relative to the data folder.
    pub noisy: String,
    /// Noise mode: `normal`, `iso` or `impulsive`.
    pub mode: String,
    /// Noise std in units of the clean mesh's mean edge length.
    pub sigma: f64,
    /// Share of displaced vertices (impulsive noise only).
    #[serde(default)]
    pub fraction: Option<f64>,
    /// Seed of the noise generator.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// Where the manifest of a data folder lives: `DIR/noisy/manifest.json`.
pub fn manifest_path(data_dir: &Path) -> PathBuf {
    data_dir.join("noisy").join("manifest.json")
}

/// Reads and checks `DIR/noisy/manifest.json`. Errors name the folder or the manifest: a
/// missing folder, a missing or malformed manifest, an empty list, duplicate ids, or an entry
/// whose mesh files do not exist.
pub fn read_manifest(data_dir: &Path) -> Result<Vec<ManifestEntry>> {
    if !data_dir.is_dir() {
        return Err(Error::io(
            data_dir,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "data folder not found (expected clean/, noisy/ and noisy/manifest.json)",
            ),
        ));
    }
    let path = manifest_path(data_dir);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let entries: Vec<ManifestEntry> = serde_json::from_str(&text).map_err(|e| {
        Error::parse(
            &path,
            Some(format!("line {}", e.line())),
            format!(
                "not a manifest (a JSON list of {{id, mesh, clean, noisy, mode, sigma, ...}}): {e}"
            ),
        )
    })?;
    if entries.is_empty() {
        return Err(Error::parse(&path, None, "the manifest lists no inputs"));
    }
    let mut seen = std::collections::HashSet::new();
    for e in &entries {
        if !seen.insert(e.id.as_str()) {
            return Err(Error::parse(
                &path,
                None,
                format!("duplicate id '{}'", e.id),
            ));
        }
        for (what, rel) in [("clean", &e.clean), ("noisy", &e.noisy)] {
            let p = data_dir.join(rel);
            if !p.is_file() {
                return Err(Error::parse(
                    &path,
                    None,
                    format!(
                        "entry '{}': {what} mesh {} does not exist",
                        e.id,
                        p.display()
                    ),
                ));
            }
        }
    }
    Ok(entries)
}

/// Where the best-tuned-peer figures come from.
pub const PEER_SOURCE: &str = "../shared/paper/NOTES.md, table \"The same prototype and rule on all 21 inputs of \
     ../shared/data/noisy, against the best peer at its best setting for that input\" (MSAE = mean face-normal \
     angle in degrees against the clean mesh)";

/// The best tuned peer on one input of the shared data set, with the notes' prototype figure
/// and the noisy input's own error (all mean face-normal angles in degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeerReference {
    pub id: &'static str,
    /// The reference prototype (SciPy, same parameter rule) on this input.
    pub prototype_msae_deg: f64,
    /// The best peer at its best setting.
    pub peer_msae_deg: f64,
    /// Which peer that was.
    pub peer: &'static str,
    /// The noisy input against the clean mesh.
    pub noisy_msae_deg: f64,
}

const fn peer(
    id: &'static str,
    prototype_msae_deg: f64,
    peer_msae_deg: f64,
    peer: &'static str,
    noisy_msae_deg: f64,
) -> PeerReference {
    PeerReference {
        id,
        prototype_msae_deg,
        peer_msae_deg,
        peer,
        noisy_msae_deg,
    }
}

/// The notes' table, verbatim (see [`PEER_SOURCE`]).
pub const PEER_TABLE: &[PeerReference] = &[
    peer("bunny_normal_s0.1", 4.547, 4.444, "Open3D Taubin", 11.56),
    peer("bunny_normal_s0.2", 5.712, 5.677, "Open3D Taubin", 21.38),
    peer("bunny_normal_s0.3", 7.423, 6.492, "Open3D Taubin", 29.73),
    peer("bunny_iso_s0.1", 4.688, 4.515, "Open3D Taubin", 12.24),
    peer("bunny_iso_s0.2", 9.215, 5.851, "Open3D Laplacian", 26.10),
    peer("bunny_iso_s0.3", 22.572, 6.695, "PyMeshLab Taubin", 41.01),
    peer(
        "bunny_impulsive_p0.1_s0.5",
        5.762,
        4.899,
        "Open3D Taubin",
        7.12,
    ),
    peer(
        "fandisk_normal_s0.1",
        2.422,
        1.344,
        "L0 minimisation",
        10.85,
    ),
    peer(
        "fandisk_normal_s0.2",
        2.002,
        1.762,
        "L0 minimisation",
        20.33,
    ),
    peer(
        "fandisk_normal_s0.3",
        3.067,
        2.219,
        "L0 minimisation",
        28.50,
    ),
    peer("fandisk_iso_s0.1", 1.710, 1.394, "L0 minimisation", 11.72),
    peer("fandisk_iso_s0.2", 4.742, 2.998, "L0 minimisation", 25.07),
    peer("fandisk_iso_s0.3", 16.857, 8.022, "L0 minimisation", 39.06),
    peer(
        "fandisk_impulsive_p0.1_s0.5",
        4.163,
        1.804,
        "bilateral normal filtering",
        6.48,
    ),
    peer("igea_normal_s0.1", 3.087, 3.051, "Open3D Taubin", 11.66),
    peer("igea_normal_s0.2", 4.040, 3.989, "Open3D Taubin", 21.62),
    peer(
        "igea_normal_s0.3",
        4.425,
        4.378,
        "guided normal filtering",
        29.82,
    ),
    peer("igea_iso_s0.1", 3.265, 3.138, "trimesh Humphrey", 12.31),
    peer("igea_iso_s0.2", 6.488, 4.045, "PyMeshLab Taubin", 26.27),
    peer("igea_iso_s0.3", 16.549, 4.524, "Open3D Laplacian", 41.07),
    peer(
        "igea_impulsive_p0.1_s0.5",
        5.456,
        3.415,
        "Open3D Taubin",
        7.22,
    ),
];

/// The peer reference for an input id, if the notes list it.
pub fn peer_for(id: &str) -> Option<&'static PeerReference> {
    PEER_TABLE.iter().find(|p| p.id == id)
}

/// One of the paper's own results on a mesh and noise level that the shared data set also
/// has (Tables 2-4, shown in the figures named by `source`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperReference {
    /// Clean mesh name as in the manifest.
    pub mesh: &'static str,
    /// Noise level σ (× mean edge length). The paper's noise is "Gaussian" with no direction
    /// stated; it is matched to the manifest's `normal` entries.
    pub sigma: f64,
    /// Where in the paper.
    pub source: &'static str,
    /// The paper's normal error ("MSAE"), the number as printed in units of 10⁻³. The unit is
    /// ambiguous: eq. 18 is a mean angle (radians or degrees unstated), the name says "mean
    /// square".
    pub normal_error_e3: f64,
    /// E_v2 (eq. 19) as printed; the paper's normalisation of the mesh is unstated.
    pub ev2: f64,
    /// E_v∞ (eq. 20) as printed.
    pub evinf: f64,
}

/// The paper rows that match the shared data set's meshes and noise levels.
pub const PAPER_TABLE: &[PaperReference] = &[
    PaperReference {
        mesh: "fandisk",
        sigma: 0.1,
        source: "Zhang et al. 2015, Fig. 8 Row 2 (Tables 2-4)",
        normal_error_e3: 1.5,
        ev2: 1.55e-4,
        evinf: 1.03e-3,
    },
    PaperReference {
        mesh: "bunny",
        sigma: 0.2,
        source: "Zhang et al. 2015, Fig. 10 Row 2 (Tables 2-4)",
        normal_error_e3: 17.8,
        ev2: 8.2e-4,
        evinf: 2.40e-3,
    },
];

/// The paper's figure for a manifest entry: same mesh, σ, and `normal` mode (see
/// [`PaperReference::sigma`]).
pub fn paper_for(mesh: &str, mode: &str, sigma: f64) -> Option<&'static PaperReference> {
    if mode != "normal" {
        return None;
    }
    PAPER_TABLE
        .iter()
        .find(|p| p.mesh == mesh && (p.sigma - sigma).abs() < 1e-9)
}

/// One (size, backend, solver) case of `benches/scaling.rs`. Seconds per stage; the mesh
/// generation is not timed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalingCase {
    /// The face count asked for (`generate::cad_part_with_faces`).
    pub target_faces: usize,
    pub faces: usize,
    pub vertices: usize,
    /// `cpu` or `gpu`.
    pub backend: String,
    /// `cg` or `cholesky` (the GPU always runs CG).
    pub solver: String,
    /// The device's description (`cpu`, or the GPU adapter).
    pub device: String,
    /// Writing the noisy mesh as OBJ (done once per size, in the parent).
    pub write_seconds: f64,
    /// Reading it back (in the child).
    pub read_seconds: f64,
    /// Topology, geometry and parameter estimate ([`crate::denoise::Problem::new`]).
    pub prepare_seconds: f64,
    /// Assembling / factoring the system, or the GPU upload and pipelines.
    pub setup_seconds: f64,
    /// The ALM iterations.
    pub filter_seconds: f64,
    /// The vertex update.
    pub vertex_seconds: f64,
    /// Opening the GPU device (not counted in `total_seconds`).
    #[serde(default)]
    pub device_seconds: f64,
    /// Sum of the stages above (write, read, prepare, setup, filter, vertex).
    pub total_seconds: f64,
    /// `faces / (setup + filter + vertex)`.
    pub faces_per_second: f64,
    pub iterations: usize,
    pub cg_iterations: usize,
    /// Peak resident memory of the child process that ran this case (VmHWM).
    pub peak_bytes: Option<u64>,
}

impl ScalingCase {
    /// Label of the case's series in tables and plots, e.g. `cpu/cg`.
    pub fn series(&self) -> String {
        format!("{}/{}", self.backend, self.solver)
    }

    /// Peak memory divided by the face count.
    pub fn bytes_per_face(&self) -> Option<f64> {
        self.peak_bytes.map(|b| b as f64 / self.faces.max(1) as f64)
    }
}

/// Whether one of the benchmark's goals is met (a printed figure, not an assertion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalCheck {
    pub goal: String,
    /// `None` when the cases run do not decide it.
    pub met: Option<bool>,
    pub detail: String,
}

/// The benchmark's `scaling.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalingReport {
    /// Threads available to the run and any other machine notes.
    pub machine: String,
    /// How the inputs were made.
    pub input: String,
    pub cases: Vec<ScalingCase>,
    /// Cases not run, each with its reason.
    pub skipped: Vec<String>,
    pub goals: Vec<GoalCheck>,
}

/// One line of a [`loglog_svg`] plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    /// (x, y) points, both > 0 (others are dropped).
    pub points: Vec<(f64, f64)>,
}

/// A point drawn as a cross with a label (e.g. a time goal).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub label: String,
    pub x: f64,
    pub y: f64,
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A short decade label: 10000 → "10k", 1e6 → "1M", 0.01 → "0.01".
fn decade_label(v: f64) -> String {
    if v >= 1e6 {
        format!("{}M", v / 1e6)
    } else if v >= 1e3 {
        format!("{}k", v / 1e3)
    } else {
        // Decades print exactly at this precision (0.001 .. 100).
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// A hand-written log-log line plot as a standalone SVG document: decade grid lines,
/// labelled axes, one polyline with dots per series, a legend, optional goal markers and a
/// dashed slope-1 guide ("∝ x") through the first point of the first series, which makes
/// linear growth easy to judge by eye. No plotting crate is needed.
pub fn loglog_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    markers: &[Marker],
) -> String {
    const W: f64 = 760.0;
    const H: f64 = 500.0;
    const L: f64 = 80.0; // left margin (y labels)
    const R: f64 = 190.0; // right margin (legend)
    const T: f64 = 40.0;
    const B: f64 = 60.0;
    const COLORS: [&str; 6] = [
        "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    ];
    let pos = |p: &(f64, f64)| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite();
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied().filter(pos))
        .chain(markers.iter().map(|m| (m.x, m.y)).filter(pos))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in &all {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y.log10());
        y1 = y1.max(y.log10());
    }
    if all.is_empty() {
        (x0, x1, y0, y1) = (3.0, 6.0, -2.0, 1.0);
    }
    // Whole decades around the data, at least one decade wide.
    let (x0, mut x1) = (x0.floor(), x1.ceil());
    let (y0, mut y1) = (y0.floor(), y1.ceil());
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pw = W - L - R;
    let ph = H - T - B;
    let px = |x: f64| L + (x.log10() - x0) / (x1 - x0) * pw;
    let py = |y: f64| T + ph - (y.log10() - y0) / (y1 - y0) * ph;

    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
        L + pw / 2.0,
        xml_escape(title)
    );
    // Grid: decades solid, 2..9 faint.
    for d in (x0 as i32)..=(x1 as i32) {
        let v = 10f64.powi(d);
        let x = px(v);
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{T}" x2="{x:.1}" y2="{:.1}" stroke="#bbb"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            T + ph,
            T + ph + 18.0,
            decade_label(v)
        );
        if d < x1 as i32 {
            for k in 2..10 {
                let x = px(v * k as f64);
                let _ = writeln!(
                    s,
                    r##"<line x1="{x:.1}" y1="{T}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/>"##,
                    T + ph
                );
            }
        }
    }
    for d in (y0 as i32)..=(y1 as i32) {
        let v = 10f64.powi(d);
        let y = py(v);
        let _ = writeln!(
            s,
            r##"<line x1="{L}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#bbb"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            L + pw,
            L - 6.0,
            y + 4.0,
            decade_label(v)
        );
        if d < y1 as i32 {
            for k in 2..10 {
                let y = py(v * k as f64);
                let _ = writeln!(
                    s,
                    r##"<line x1="{L}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#eee"/>"##,
                    L + pw
                );
            }
        }
    }
    let _ = writeln!(
        s,
        r#"<rect x="{L}" y="{T}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        L + pw / 2.0,
        H - 15.0,
        xml_escape(x_label)
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(20,{:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        T + ph / 2.0,
        xml_escape(y_label)
    );
    // Slope-1 guide through the first point of the first series, clipped to the plot.
    if let Some(&(gx, gy)) = series
        .first()
        .and_then(|s| s.points.iter().find(|p| pos(p)))
    {
        let (lo, hi) = (10f64.powf(x0), 10f64.powf(x1));
        let (ylo, yhi) = (10f64.powf(y0), 10f64.powf(y1));
        // y = gy * x / gx, clipped to [ylo, yhi].
        let xa = lo.max(ylo * gx / gy);
        let xb = hi.min(yhi * gx / gy);
        if xa < xb {
            let _ = writeln!(
                s,
                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#888" stroke-dasharray="5,4"/>"##,
                px(xa),
                py(gy * xa / gx),
                px(xb),
                py(gy * xb / gx)
            );
        }
    }
    for (i, ser) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        let pts: Vec<(f64, f64)> = ser.points.iter().copied().filter(pos).collect();
        let path: Vec<String> = pts
            .iter()
            .map(|&(x, y)| format!("{:.1},{:.1}", px(x), py(y)))
            .collect();
        if pts.len() > 1 {
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
                path.join(" ")
            );
        }
        for &(x, y) in &pts {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3.5" fill="{c}"/>"#,
                px(x),
                py(y)
            );
        }
        let ly = T + 10.0 + 20.0 * i as f64;
        let lx = L + pw + 15.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"/><text x="{}" y="{}">{}</text>"#,
            lx + 25.0,
            lx + 32.0,
            ly + 4.0,
            xml_escape(&ser.label)
        );
    }
    let n = series.len() as f64;
    let lx = L + pw + 15.0;
    let ly = T + 10.0 + 20.0 * n;
    let _ = writeln!(
        s,
        r##"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="#888" stroke-dasharray="5,4"/><text x="{}" y="{}">∝ faces (linear)</text>"##,
        lx + 25.0,
        lx + 32.0,
        ly + 4.0
    );
    for (j, m) in markers.iter().filter(|m| pos(&(m.x, m.y))).enumerate() {
        let (x, y) = (px(m.x), py(m.y));
        let _ = writeln!(
            s,
            r##"<path d="M{:.1},{:.1}L{:.1},{:.1}M{:.1},{:.1}L{:.1},{:.1}" stroke="#000" stroke-width="2"/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"##,
            x - 5.0,
            y - 5.0,
            x + 5.0,
            y + 5.0,
            x - 5.0,
            y + 5.0,
            x + 5.0,
            y - 5.0,
            x + 8.0,
            y - 6.0,
            xml_escape(&m.label)
        );
        let ly = T + 10.0 + 20.0 * (n + 1.0 + j as f64);
        let _ = writeln!(
            s,
            r##"<text x="{}" y="{}">× {}</text>"##,
            lx + 8.0,
            ly + 4.0,
            xml_escape(&m.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// The benchmark's time-vs-faces plot: total time per case, one line per backend/solver,
/// with the CPU time goals as markers.
pub fn scaling_svg(report: &ScalingReport) -> String {
    let mut series: Vec<Series> = Vec::new();
    for c in &report.cases {
        let label = c.series();
        let point = (c.faces as f64, c.total_seconds);
        match series.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(point),
            None => series.push(Series {
                label,
                points: vec![point],
            }),
        }
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let markers = [
        Marker {
            label: "goal: 70k faces, 1 s".into(),
            x: 7e4,
            y: 1.0,
        },
        Marker {
            label: "goal: 1M faces, 20 s".into(),
            x: 1e6,
            y: 20.0,
        },
    ];
    loglog_svg(
        "tvdenoise: total time vs faces (write + read + prepare + setup + filter + vertex)",
        "faces",
        "total time (s)",
        &series,
        &markers,
    )
}

/// A markdown table from a header and rows (cells are written as given; `|` is escaped).
pub fn markdown_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let esc = |c: &str| c.replace('|', "\\|");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| {} |",
        header
            .iter()
            .map(|h| esc(h))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for r in rows {
        let _ = writeln!(
            s,
            "| {} |",
            r.iter().map(|c| esc(c)).collect::<Vec<_>>().join(" | ")
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peer_table_has_all_21_inputs() {
        assert_eq!(PEER_TABLE.len(), 21);
        assert!(peer_for("fandisk_normal_s0.2").is_some_and(|p| p.peer_msae_deg == 1.762));
        assert!(peer_for("nope").is_none());
    }

    #[test]
    fn paper_matches_normal_mode_only() {
        assert!(paper_for("fandisk", "normal", 0.1).is_some());
        assert!(paper_for("fandisk", "iso", 0.1).is_none());
        assert!(paper_for("bunny", "normal", 0.2).is_some());
        assert!(paper_for("bunny", "normal", 0.1).is_none());
    }

    #[test]
    fn svg_is_well_formed_enough() {
        let s = loglog_svg(
            "t <&>",
            "faces",
            "s",
            &[Series {
                label: "cpu/cg".into(),
                points: vec![(1e4, 0.05), (1e5, 0.6), (1e6, 7.0)],
            }],
            &[Marker {
                label: "goal".into(),
                x: 7e4,
                y: 1.0,
            }],
        );
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert!(s.contains("t &lt;&amp;&gt;"));
        assert!(s.contains("polyline") && s.contains("10k") && s.contains("1M"));
        assert_eq!(decade_label(0.01), "0.01");
        assert_eq!(decade_label(1.0), "1");
        assert_eq!(decade_label(100.0), "100");
    }
}
