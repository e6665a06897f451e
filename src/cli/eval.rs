//! `tvdenoise eval --data DIR`: the denoiser with default parameters over every noisy input
//! of a data folder (`clean/`, `noisy/`, `noisy/manifest.json`), scored against the clean
//! meshes and set beside the paper's and the best tuned peers' figures, written as
//! `report.md` and `report.json`.
//!
//! Each input is denoised by a child process of this same binary (`denoise ... --json`), so
//! that every run's peak memory and stage times are its own and not inflated by the previous
//! ones; the metrics are computed here. Comparison images are rendered by `render --compare`
//! children, and a rendering failure (no GPU adapter) is noted in the report, not fatal.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use tvdenoise::denoise::Backend;
use tvdenoise::mesh::io::read_mesh;
use tvdenoise::metrics::{compare, Metrics};
use tvdenoise::report::{
    manifest_path, markdown_table, paper_for, peer_for, read_manifest, scaling_svg, ManifestEntry,
    PaperReference, PeerReference, ScalingReport, PAPER_TABLE, PEER_SOURCE,
};
use tvdenoise::{Error, Mesh, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Data folder laid out like ../shared/data: clean/, noisy/ and noisy/manifest.json
    /// (paths in the manifest are relative to this folder).
    #[arg(long)]
    pub data: PathBuf,
    /// Where report.md, report.json and img/ go (created if missing; existing reports there
    /// are replaced).
    #[arg(long, default_value = "target/eval")]
    pub out: PathBuf,
    /// Backend of the denoising runs: cpu, gpu or auto.
    #[arg(long, default_value = "cpu")]
    pub backend: Backend,
    /// Only the inputs whose id contains this text.
    #[arg(long)]
    pub only: Option<String>,
    /// Do not render the comparison images.
    #[arg(long)]
    pub no_images: bool,
    /// The benchmark's scaling.json whose time-vs-faces plot to embed. Default: OUT/../bench/
    /// scaling.json when it exists.
    #[arg(long)]
    pub bench: Option<PathBuf>,
    /// Also run `stability` on every input (α and r each 5% lower and higher, against the
    /// run at the default's α, r, ε and passes): the report gives each input's largest
    /// change of the MSAE and counts the inputs within 5% (five more runs each).
    #[arg(long)]
    pub stability: bool,
}

/// What a `denoise --json` child printed (the fields the report uses).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
struct RunSummary {
    n_vertices: usize,
    n_faces: usize,
    x: f64,
    alpha: f64,
    r: f64,
    backend: String,
    solver: String,
    iterations: usize,
    converged: bool,
    cg_iterations: usize,
    read_seconds: f64,
    prepare_seconds: f64,
    setup_seconds: f64,
    filter_seconds: f64,
    vertex_seconds: f64,
    write_seconds: f64,
    total_seconds: f64,
    peak_memory_bytes: Option<u64>,
    /// Wall time of the child process as seen from here (start-up included).
    process_seconds: f64,
    /// The child's `coarse` ([`tvdenoise::DenoiseReport::coarse`]).
    coarse: bool,
    /// The child's `reads_clean` ([`tvdenoise::DenoiseReport::reads_clean`]): the input was
    /// left as it is.
    reads_clean: Option<f64>,
}

/// What a `stability --json` child printed (the fields the report uses).
#[derive(Debug, Clone, Deserialize)]
struct StabilityChild {
    base: StabilityChildRun,
    perturbed: Vec<StabilityChildRun>,
    /// The input read clean and was left as it is: no α or r to perturb.
    #[serde(default)]
    left_clean: bool,
}

#[derive(Debug, Clone, Deserialize)]
struct StabilityChildRun {
    parameter: String,
    factor: f64,
    msae_deg: Option<f64>,
    msae_change: Option<f64>,
}

/// One input's α, r ± 5% check ([`tvdenoise::stability`]).
#[derive(Debug, Clone, Serialize)]
struct StabilityResult {
    /// MSAE of the run at the default's α, r, ε and passes given explicitly.
    base_msae_deg: f64,
    /// The perturbed run that moved the MSAE most: which parameter, its factor, and
    /// `msae / base − 1`.
    worst_parameter: String,
    worst_factor: f64,
    worst_msae_change: f64,
    /// Whether every perturbed run moved the MSAE by under 5%.
    stable: bool,
}

/// Our figures next to the paper's, for the two inputs the paper also has.
#[derive(Debug, Clone, Serialize)]
struct PaperComparison {
    paper: &'static PaperReference,
    /// Our mean face-normal angle in radians ×10⁻³ (one reading of the paper's unit).
    ours_mean_angle_rad_e3: f64,
    /// Our mean face-normal angle in degrees (another reading).
    ours_mean_angle_deg: f64,
    /// Our mean squared angle in rad² ×10⁻³ (the reading the name "mean square" suggests).
    ours_mean_sq_angle_rad2_e3: f64,
    ours_ev2: f64,
    ours_evinf: f64,
}

/// One input's row of the report.
#[derive(Debug, Clone, Serialize)]
struct EntryResult {
    #[serde(flatten)]
    input: ManifestEntry,
    denoise: Option<RunSummary>,
    /// Denoised mesh against the clean one.
    metrics: Option<Metrics>,
    /// Noisy input against the clean one (for reference).
    noisy_metrics: Option<Metrics>,
    peer: Option<&'static PeerReference>,
    /// Our MSAE (mean angle, °) over the best tuned peer's: below 1 beats the peer.
    ratio_to_peer: Option<f64>,
    paper: Option<PaperComparison>,
    /// With `--stability`: the α, r ± 5% check, or why it failed.
    stability: Option<std::result::Result<StabilityResult, String>>,
    error: Option<String>,
}

/// A comparison image, or why there is none.
#[derive(Debug, Clone, Serialize)]
struct ImageResult {
    mesh: String,
    input_id: String,
    /// Relative to the report folder.
    path: Option<String>,
    error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
struct Summary {
    inputs: usize,
    failed: usize,
    better_than_noisy: usize,
    /// Inputs flagged coarse ([`tvdenoise::params::COARSE_VERTICES`]), and of those the ones
    /// better than their noisy input.
    coarse: usize,
    coarse_better_than_noisy: usize,
    /// Inputs that read clean and were left as they are (each its own input, so not better
    /// than it).
    left_clean: usize,
    /// Inputs that have a tuned peer in `NOTES.md` (none in a generated folder).
    with_peer: usize,
    beats_peer: usize,
    /// Geometric mean of ours/peer over the inputs that have both.
    geomean_ratio_to_peer: Option<f64>,
    /// With `--stability`: inputs checked, and those whose MSAE moved by under 5% at every
    /// perturbed α and r.
    stability_checked: Option<usize>,
    stable: Option<usize>,
}

#[derive(Debug, Clone, Serialize)]
struct EvalReport {
    tool: String,
    data_dir: String,
    backend: String,
    threads: usize,
    unix_time: u64,
    metric_notes: Vec<&'static str>,
    peer_source: &'static str,
    paper_notes: Vec<&'static str>,
    summary: Summary,
    entries: Vec<EntryResult>,
    images: Vec<ImageResult>,
    bench: Option<String>,
    notes: Vec<String>,
}

const METRIC_NOTES: [&str; 4] = [
    "MSAE (deg): eq. 18 as printed, the MEAN angle between denoised and clean face normals, in degrees (the figure the peers' table quotes).",
    "MSAE^2 (rad^2): the mean SQUARED face-normal angle, in rad^2 (what the name 'mean square' suggests).",
    "E_v2 (eq. 19, area-weighted RMS vertex-to-surface distance) and E_v_inf (eq. 20, max distance) are for the clean mesh scaled to bounding-box diagonal 1; distances are exact point-to-triangle.",
    "The denoiser runs with DEFAULT parameters (alpha and r estimated from the input, two passes, the second at 4 alpha (three, the third at 16 alpha, for a shape of planes or largely tangential noise), K = 70 and eps = 1e-5 per pass, 35 vertex iterations, the CPU solver chosen per pass). 'iters' is the ALM iterations of all passes; '(cap)' marks a run where a pass stopped at K.",
];

const PAPER_NOTES: [&str; 4] = [
    "The paper's noise is 'Gaussian' with no direction stated; its rows are matched to this data set's `normal` mode inputs (noise along the vertex normal).",
    "The paper's normal error prints as 'x 10^-3' without a unit: eq. 18 is a mean angle (radians or degrees not said) while the name says mean square. Our mean angle in rad x 10^-3, in degrees, and our mean squared angle in rad^2 x 10^-3 are all given; none is claimed to be the paper's quantity.",
    "The paper's E_v2 / E_v_inf are for meshes 'normalized' in an unstated way; ours are for bounding-box diagonal 1.",
    "The paper's Bunny has 34,817 V / 69,630 F, this data set's 34,834 V / 69,451 F (a different copy of the scan); Fandisk has the same counts (6,475 V / 12,946 F). The noise samples differ in any case.",
];

/// Removes its folder when dropped (temporary outputs of the children).
struct TempDir(PathBuf);

impl TempDir {
    fn new() -> Result<Self> {
        let nanos = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let dir =
            std::env::temp_dir().join(format!("tvdenoise-eval-{}-{nanos}", std::process::id()));
        std::fs::create_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn backend_name(b: Backend) -> &'static str {
    match b {
        Backend::Cpu => "cpu",
        Backend::Gpu => "gpu",
        Backend::Auto => "auto",
    }
}

/// The last non-empty line of a child's stderr (its `error: ...` line), or its exit status.
fn child_failure(what: &str, status: std::process::ExitStatus, stderr: &[u8]) -> String {
    let text = String::from_utf8_lossy(stderr);
    let line = text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .trim();
    if line.is_empty() {
        format!("{what} failed ({status})")
    } else {
        format!("{what} failed ({status}): {line}")
    }
}

/// Runs `exe denoise IN -o OUT --json --force -q --backend B` and parses its summary.
fn denoise_child(
    exe: &Path,
    input: &Path,
    output: &Path,
    backend: Backend,
) -> std::result::Result<RunSummary, String> {
    let t = Instant::now();
    let out = Command::new(exe)
        .arg("denoise")
        .arg(input)
        .arg("-o")
        .arg(output)
        .args([
            "--json",
            "--force",
            "-q",
            "--backend",
            backend_name(backend),
        ])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("could not start {}: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(child_failure("denoise", out.status, &out.stderr));
    }
    let mut s: RunSummary = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("denoise printed no readable JSON summary: {e}"))?;
    s.process_seconds = t.elapsed().as_secs_f64();
    Ok(s)
}

/// Runs `exe stability IN --clean CLEAN --json --backend B` and reads its largest change.
fn stability_child(
    exe: &Path,
    input: &Path,
    clean: &Path,
    backend: Backend,
) -> std::result::Result<StabilityResult, String> {
    let out = Command::new(exe)
        .arg("stability")
        .arg(input)
        .arg("--clean")
        .arg(clean)
        .args(["--json", "--backend", backend_name(backend)])
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("could not start {}: {e}", exe.display()))?;
    if !out.status.success() {
        return Err(child_failure("stability", out.status, &out.stderr));
    }
    let s: StabilityChild = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("stability printed no readable JSON: {e}"))?;
    let base_msae_deg = s
        .base
        .msae_deg
        .ok_or("stability printed no MSAE of its base run")?;
    if s.left_clean {
        return Ok(StabilityResult {
            base_msae_deg,
            worst_parameter: "none".into(),
            worst_factor: 1.0,
            worst_msae_change: 0.0,
            stable: true,
        });
    }
    let changes: Vec<(&StabilityChildRun, f64)> = s
        .perturbed
        .iter()
        .map(|p| (p, p.msae_change.unwrap_or(f64::NAN)))
        .collect();
    let (worst, change) = changes
        .iter()
        .copied()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .ok_or("stability printed no perturbed run")?;
    Ok(StabilityResult {
        base_msae_deg,
        worst_parameter: worst.parameter.clone(),
        worst_factor: worst.factor,
        worst_msae_change: change,
        stable: changes
            .iter()
            .all(|(_, c)| c.abs() < tvdenoise::stability::STABLE_MSAE_CHANGE),
    })
}

/// Denoises one input in a child and scores the output and the noisy input.
fn evaluate(
    exe: &Path,
    data: &Path,
    tmp: &Path,
    backend: Backend,
    entry: &ManifestEntry,
    clean_cache: &mut HashMap<String, Mesh>,
) -> EntryResult {
    let peer = peer_for(&entry.id);
    let mut res = EntryResult {
        input: entry.clone(),
        denoise: None,
        metrics: None,
        noisy_metrics: None,
        peer,
        ratio_to_peer: None,
        paper: None,
        stability: None,
        error: None,
    };
    let noisy_path = data.join(&entry.noisy);
    let out_path = denoised_path(tmp, &entry.id);
    let mut step = || -> std::result::Result<(RunSummary, Metrics, Metrics), String> {
        let summary = denoise_child(exe, &noisy_path, &out_path, backend)?;
        if !clean_cache.contains_key(&entry.clean) {
            let clean = read_mesh(&data.join(&entry.clean)).map_err(|e| e.to_string())?;
            clean_cache.insert(entry.clean.clone(), clean);
        }
        let clean = clean_cache
            .get(&entry.clean)
            .ok_or_else(|| format!("clean mesh {} not loaded", entry.clean))?;
        let denoised = read_mesh(&out_path).map_err(|e| e.to_string())?;
        let m = compare(&denoised, clean).map_err(|e| format!("metrics of the output: {e}"))?;
        let noisy = read_mesh(&noisy_path).map_err(|e| e.to_string())?;
        let mn = compare(&noisy, clean).map_err(|e| format!("metrics of the noisy input: {e}"))?;
        Ok((summary, m, mn))
    };
    match step() {
        Ok((summary, m, mn)) => {
            res.ratio_to_peer = peer.map(|p| m.msae_deg / p.peer_msae_deg);
            res.paper = paper_for(&entry.mesh, &entry.mode, entry.sigma).map(|p| PaperComparison {
                paper: p,
                ours_mean_angle_rad_e3: m.msae_deg.to_radians() * 1e3,
                ours_mean_angle_deg: m.msae_deg,
                ours_mean_sq_angle_rad2_e3: m.msae_sq_rad2 * 1e3,
                ours_ev2: m.ev2,
                ours_evinf: m.evinf,
            });
            res.denoise = Some(summary);
            res.metrics = Some(m);
            res.noisy_metrics = Some(mn);
        }
        Err(e) => res.error = Some(e),
    }
    res
}

fn denoised_path(tmp: &Path, id: &str) -> PathBuf {
    // Ids come from the manifest: keep only file-name-safe characters.
    let safe: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    tmp.join(format!("{safe}.obj"))
}

/// One comparison image per mesh, from its `normal` σ = 0.2 input (else its first input that
/// ran), rendered by a `render --compare NOISY DENOISED CLEAN` child.
fn render_images(
    exe: &Path,
    data: &Path,
    tmp: &Path,
    report_dir: &Path,
    results: &[EntryResult],
) -> Vec<ImageResult> {
    let mut meshes: Vec<&str> = Vec::new();
    for r in results {
        if !meshes.contains(&r.input.mesh.as_str()) {
            meshes.push(&r.input.mesh);
        }
    }
    let img_dir = report_dir.join("img");
    let mut images = Vec::new();
    for mesh in meshes {
        let ok = |r: &&EntryResult| r.input.mesh == mesh && r.error.is_none();
        let pick = results
            .iter()
            .filter(ok)
            .find(|r| r.input.mode == "normal" && (r.input.sigma - 0.2).abs() < 1e-9)
            .or_else(|| results.iter().find(ok));
        let Some(r) = pick else {
            images.push(ImageResult {
                mesh: mesh.to_string(),
                input_id: String::new(),
                path: None,
                error: Some("no input of this mesh was denoised".into()),
            });
            continue;
        };
        let name = format!(
            "{}.png",
            denoised_path(Path::new(""), &r.input.id)
                .with_extension("")
                .display()
        );
        let out = img_dir.join(&name);
        eprintln!("eval: rendering {} -> {}", r.input.id, out.display());
        let mut img = ImageResult {
            mesh: mesh.to_string(),
            input_id: r.input.id.clone(),
            path: None,
            error: None,
        };
        if let Err(e) = std::fs::create_dir_all(&img_dir) {
            img.error = Some(format!("{}: {e}", img_dir.display()));
            images.push(img);
            continue;
        }
        let run = Command::new(exe)
            .arg("render")
            .arg("--compare")
            .arg(data.join(&r.input.noisy))
            .arg(denoised_path(tmp, &r.input.id))
            .arg(data.join(&r.input.clean))
            .arg("-o")
            .arg(&out)
            .arg("--force")
            .stdin(Stdio::null())
            .output();
        match run {
            Ok(o) if o.status.success() => img.path = Some(format!("img/{name}")),
            Ok(o) => img.error = Some(child_failure("render", o.status, &o.stderr)),
            Err(e) => img.error = Some(format!("could not start {}: {e}", exe.display())),
        }
        if let Some(e) = &img.error {
            eprintln!("eval: no image for {}: {e}", r.input.id);
        }
        images.push(img);
    }
    images
}

fn fmt_opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "–".into())
}

fn mib(b: Option<u64>) -> String {
    fmt_opt(b.map(|b| b as f64), |b| {
        format!("{:.1}", b / (1024.0 * 1024.0))
    })
}

fn noise_label(e: &ManifestEntry) -> String {
    match e.fraction {
        Some(f) => format!("{} σ={} p={}", e.mode, e.sigma, f),
        None => format!("{} σ={}", e.mode, e.sigma),
    }
}

/// The report as markdown.
fn markdown(rep: &EvalReport, bench_svg: Option<&str>, bench: Option<&ScalingReport>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# tvdenoise evaluation\n");
    let _ = writeln!(
        s,
        "{} on `{}`, backend `{}`, {} threads, {} inputs ({} failed). Unix time {}.\n",
        rep.tool,
        rep.data_dir,
        rep.backend,
        rep.threads,
        rep.summary.inputs,
        rep.summary.failed,
        rep.unix_time
    );
    for n in &rep.metric_notes {
        let _ = writeln!(s, "- {n}");
    }
    let _ = writeln!(
        s,
        "- Best tuned peer: from {}. Ratio = our MSAE / peer MSAE (below 1 beats the peer).",
        rep.peer_source
    );
    let peers = if rep.summary.with_peer == 0 {
        "no input has a tuned peer".to_string()
    } else {
        format!(
            "beats the best tuned peer on {}/{}; geometric mean of ours/peer {}",
            rep.summary.beats_peer,
            rep.summary.with_peer,
            fmt_opt(rep.summary.geomean_ratio_to_peer, |v| format!("{v:.3}"))
        )
    };
    let coarse = if rep.summary.coarse == 0 {
        String::new()
    } else {
        format!(
            " (of the {} flagged coarse, under {} vertices: {})",
            rep.summary.coarse,
            tvdenoise::params::COARSE_VERTICES,
            rep.summary.coarse_better_than_noisy
        )
    };
    let clean = match rep.summary.left_clean {
        0 => String::new(),
        n => format!("; {n} read clean and were left as they are"),
    };
    let _ = writeln!(
        s,
        "\n**Summary**: better than the noisy input on {}/{}{coarse}{clean}; {peers}.\n",
        rep.summary.better_than_noisy, rep.summary.inputs,
    );
    if let (Some(checked), Some(stable)) = (rep.summary.stability_checked, rep.summary.stable) {
        let worst = rep
            .entries
            .iter()
            .filter_map(|e| match &e.stability {
                Some(Ok(st)) => Some((e, st)),
                _ => None,
            })
            .max_by(|a, b| {
                a.1.worst_msae_change
                    .abs()
                    .total_cmp(&b.1.worst_msae_change.abs())
            });
        let _ = write!(
            s,
            "**α, r ± 5%** (against the run at the default's α, r, ε and passes): the MSAE moved by under 5% on {stable}/{checked}"
        );
        if let Some((e, st)) = worst {
            let _ = write!(
                s,
                "; the largest move {:+.1}%, {} with {} × {:.2}",
                100.0 * st.worst_msae_change,
                e.input.id,
                st.worst_parameter,
                st.worst_factor
            );
        }
        let _ = writeln!(s, ".\n");
    }

    let _ = writeln!(s, "## Results\n");
    let with_stability = rep.summary.stability_checked.is_some();
    let mut header = vec![
        "id",
        "noise",
        "x",
        "α",
        "r",
        "iters",
        "MSAE (°)",
        "MSAE² (rad²)",
        "noisy MSAE (°)",
        "peer MSAE (°)",
        "peer",
        "ours/peer",
        "E_v2",
        "E_v∞",
        "total (s)",
        "peak (MiB)",
    ];
    let rows: Vec<Vec<String>> = rep
        .entries
        .iter()
        .map(|e| {
            let d = e.denoise.as_ref();
            let m = e.metrics.as_ref();
            let mut row = vec![
                e.input.id.clone(),
                noise_label(&e.input),
                fmt_opt(d.map(|d| d.x), |v| format!("{v:.0}")),
                fmt_opt(d.map(|d| d.alpha), |v| format!("{v:.1}")),
                fmt_opt(d.map(|d| d.r), |v| format!("{v:.3}")),
                d.map(|d| {
                    format!(
                        "{}{}",
                        d.iterations,
                        if d.converged { "" } else { " (cap)" }
                    )
                })
                .unwrap_or_else(|| "–".into()),
                fmt_opt(m.map(|m| m.msae_deg), |v| format!("{v:.3}")),
                fmt_opt(m.map(|m| m.msae_sq_rad2), |v| format!("{v:.3e}")),
                fmt_opt(e.noisy_metrics.map(|m| m.msae_deg), |v| format!("{v:.2}")),
                fmt_opt(e.peer.map(|p| p.peer_msae_deg), |v| format!("{v:.3}")),
                e.peer
                    .map(|p| p.peer.to_string())
                    .unwrap_or_else(|| "–".into()),
                fmt_opt(e.ratio_to_peer, |v| format!("{v:.2}")),
                fmt_opt(m.map(|m| m.ev2), |v| format!("{v:.2e}")),
                fmt_opt(m.map(|m| m.evinf), |v| format!("{v:.2e}")),
                fmt_opt(d.map(|d| d.total_seconds), |v| format!("{v:.2}")),
                mib(d.and_then(|d| d.peak_memory_bytes)),
            ];
            if with_stability {
                row.push(match &e.stability {
                    Some(Ok(st)) => format!(
                        "{:+.1}% ({} × {:.2})",
                        100.0 * st.worst_msae_change,
                        st.worst_parameter,
                        st.worst_factor
                    ),
                    Some(Err(_)) => "failed".into(),
                    None => "–".into(),
                });
            }
            row
        })
        .collect();
    if with_stability {
        header.push("α, r ± 5%: largest MSAE change");
    }
    s.push_str(&markdown_table(&header, &rows));

    let _ = writeln!(
        s,
        "\n## Time per stage (seconds, inside each `denoise` child) and peak memory\n"
    );
    let header = [
        "id",
        "faces",
        "backend / solver",
        "read",
        "prepare",
        "setup",
        "filter",
        "vertex",
        "write",
        "total",
        "process wall",
        "peak (MiB)",
        "CG its",
    ];
    let rows: Vec<Vec<String>> = rep
        .entries
        .iter()
        .filter_map(|e| e.denoise.as_ref().map(|d| (e, d)))
        .map(|(e, d)| {
            let t = |v: f64| format!("{v:.3}");
            vec![
                e.input.id.clone(),
                d.n_faces.to_string(),
                format!("{} / {}", d.backend, d.solver),
                t(d.read_seconds),
                t(d.prepare_seconds),
                t(d.setup_seconds),
                t(d.filter_seconds),
                t(d.vertex_seconds),
                t(d.write_seconds),
                t(d.total_seconds),
                t(d.process_seconds),
                mib(d.peak_memory_bytes),
                d.cg_iterations.to_string(),
            ]
        })
        .collect();
    s.push_str(&markdown_table(&header, &rows));

    let _ = writeln!(s, "\n## Against the paper (Tables 2-4)\n");
    let papers: Vec<&EntryResult> = rep.entries.iter().filter(|e| e.paper.is_some()).collect();
    if papers.is_empty() {
        let _ = writeln!(
            s,
            "None of the inputs run matches the paper's rows ({}).\n",
            PAPER_TABLE
                .iter()
                .map(|p| format!("{} σ={} normal, {}", p.mesh, p.sigma, p.source))
                .collect::<Vec<_>>()
                .join("; ")
        );
    } else {
        let header = [
            "id",
            "source",
            "paper normal error (×10⁻³, as printed)",
            "ours: mean angle (rad ×10⁻³)",
            "ours: mean angle (°)",
            "ours: mean sq. angle (rad² ×10⁻³)",
            "paper E_v2",
            "ours E_v2",
            "paper E_v∞",
            "ours E_v∞",
        ];
        let rows: Vec<Vec<String>> = papers
            .iter()
            .filter_map(|e| e.paper.as_ref().map(|p| (e, p)))
            .map(|(e, p)| {
                vec![
                    e.input.id.clone(),
                    p.paper.source.to_string(),
                    format!("{}", p.paper.normal_error_e3),
                    format!("{:.2}", p.ours_mean_angle_rad_e3),
                    format!("{:.3}", p.ours_mean_angle_deg),
                    format!("{:.3}", p.ours_mean_sq_angle_rad2_e3),
                    format!("{:.2e}", p.paper.ev2),
                    format!("{:.2e}", p.ours_ev2),
                    format!("{:.2e}", p.paper.evinf),
                    format!("{:.2e}", p.ours_evinf),
                ]
            })
            .collect();
        s.push_str(&markdown_table(&header, &rows));
        s.push('\n');
    }
    for n in &rep.paper_notes {
        let _ = writeln!(s, "- {n}");
    }

    if !rep.images.is_empty() {
        let _ = writeln!(s, "\n## Images (noisy | denoised | clean)\n");
        for img in &rep.images {
            match (&img.path, &img.error) {
                (Some(p), _) => {
                    let _ = writeln!(
                        s,
                        "**{}** (`{}`)\n\n![{} noisy / denoised / clean]({p})\n",
                        img.mesh, img.input_id, img.input_id
                    );
                }
                (None, e) => {
                    let _ = writeln!(
                        s,
                        "**{}**: no image ({}).\n",
                        img.mesh,
                        e.as_deref().unwrap_or("not rendered")
                    );
                }
            }
        }
    }

    if let (Some(svg), Some(b)) = (bench_svg, bench) {
        let _ = writeln!(s, "\n## Scaling benchmark\n");
        let _ = writeln!(
            s,
            "From `{}` ({}; {}).\n",
            rep.bench.as_deref().unwrap_or("?"),
            b.machine,
            b.input
        );
        let _ = writeln!(s, "![total time vs faces]({svg})\n");
        let header = [
            "faces",
            "backend / solver",
            "total (s)",
            "faces/s",
            "ALM its",
            "peak (MiB)",
            "bytes/face",
        ];
        let rows: Vec<Vec<String>> = b
            .cases
            .iter()
            .map(|c| {
                vec![
                    c.faces.to_string(),
                    c.series(),
                    format!("{:.2}", c.total_seconds),
                    format!("{:.0}", c.faces_per_second),
                    c.iterations.to_string(),
                    mib(c.peak_bytes),
                    fmt_opt(c.bytes_per_face(), |v| format!("{v:.0}")),
                ]
            })
            .collect();
        s.push_str(&markdown_table(&header, &rows));
        s.push('\n');
        for g in &b.goals {
            let met = match g.met {
                Some(true) => "met",
                Some(false) => "NOT met",
                None => "not decided",
            };
            let _ = writeln!(s, "- {}: **{met}** ({})", g.goal, g.detail);
        }
    }

    let failures: Vec<&EntryResult> = rep.entries.iter().filter(|e| e.error.is_some()).collect();
    if !failures.is_empty() || !rep.notes.is_empty() {
        let _ = writeln!(s, "\n## Notes\n");
        for e in failures {
            let _ = writeln!(s, "- {}: {}", e.input.id, e.error.as_deref().unwrap_or(""));
        }
        for n in &rep.notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    s
}

fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}

pub fn run(args: Args) -> Result<()> {
    let mut entries = read_manifest(&args.data)?;
    if let Some(only) = &args.only {
        entries.retain(|e| e.id.contains(only.as_str()));
        if entries.is_empty() {
            return Err(Error::param(
                "only",
                format!(
                    "no input id in {} contains '{only}'",
                    manifest_path(&args.data).display()
                ),
            ));
        }
    }
    if let Some(p) = args.bench.as_ref().filter(|p| !p.is_file()) {
        return Err(Error::io(
            p,
            std::io::Error::new(std::io::ErrorKind::NotFound, "benchmark JSON not found"),
        ));
    }
    let exe = std::env::current_exe().map_err(|e| Error::io("current executable", e))?;
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let tmp = TempDir::new()?;
    // Looked up once OUT exists, so that OUT/.. resolves.
    let bench_path = args.bench.clone().or_else(|| {
        Some(args.out.join("..").join("bench").join("scaling.json")).filter(|p| p.is_file())
    });

    let mut clean_cache: HashMap<String, Mesh> = HashMap::new();
    let mut results = Vec::with_capacity(entries.len());
    let t_all = Instant::now();
    for (i, entry) in entries.iter().enumerate() {
        eprintln!(
            "eval: [{}/{}] {} ({}) ...",
            i + 1,
            entries.len(),
            entry.id,
            noise_label(entry)
        );
        let mut r = evaluate(
            &exe,
            &args.data,
            &tmp.0,
            args.backend,
            entry,
            &mut clean_cache,
        );
        if args.stability && r.error.is_none() {
            let st = stability_child(
                &exe,
                &args.data.join(&entry.noisy),
                &args.data.join(&entry.clean),
                args.backend,
            );
            match &st {
                Ok(st) => eprintln!(
                    "eval:   alpha, r +-5%: largest MSAE change {:+.1}% ({} x {:.2})",
                    100.0 * st.worst_msae_change,
                    st.worst_parameter,
                    st.worst_factor
                ),
                Err(e) => eprintln!("eval:   stability FAILED: {e}"),
            }
            r.stability = Some(st);
        }
        match (&r.metrics, &r.denoise, &r.error) {
            (Some(m), Some(d), _) => eprintln!(
                "eval:   MSAE {:.3}° (noisy {:.2}°, peer {}), E_v2 {:.2e}, {} its, total {:.2} s, peak {} MiB",
                m.msae_deg,
                r.noisy_metrics.map(|n| n.msae_deg).unwrap_or(f64::NAN),
                fmt_opt(r.peer.map(|p| p.peer_msae_deg), |v| format!("{v:.3}°")),
                m.ev2,
                d.iterations,
                d.total_seconds,
                mib(d.peak_memory_bytes)
            ),
            (_, _, Some(e)) => eprintln!("eval:   FAILED: {e}"),
            _ => {}
        }
        results.push(r);
    }
    eprintln!(
        "eval: {} inputs in {:.1} s",
        results.len(),
        t_all.elapsed().as_secs_f64()
    );

    let mut notes = Vec::new();
    for r in &results {
        if let (Some(p), Some(n)) = (r.peer, r.noisy_metrics) {
            if (n.msae_deg - p.noisy_msae_deg).abs() > 0.01 * p.noisy_msae_deg + 0.01 {
                notes.push(format!(
                    "{}: the noisy input's MSAE here ({:.2}°) differs from the notes' ({:.2}°): the data may not be the set the peer figures were measured on.",
                    r.input.id, n.msae_deg, p.noisy_msae_deg
                ));
            }
        }
    }
    let images = if args.no_images {
        Vec::new()
    } else {
        render_images(&exe, &args.data, &tmp.0, &args.out, &results)
    };
    if images.iter().any(|i| i.error.is_some()) {
        notes.push("Some images could not be rendered (rendering needs a Vulkan adapter; lavapipe will do); see above.".into());
    }

    let mut bench: Option<ScalingReport> = None;
    let mut bench_svg: Option<&str> = None;
    if let Some(p) = &bench_path {
        let parsed = std::fs::read_to_string(p)
            .map_err(|e| e.to_string())
            .and_then(|t| serde_json::from_str::<ScalingReport>(&t).map_err(|e| e.to_string()));
        match parsed {
            Ok(b) => {
                let svg_path = args.out.join("scaling.svg");
                write_file(&svg_path, &scaling_svg(&b))?;
                bench = Some(b);
                bench_svg = Some("scaling.svg");
            }
            Err(e) => {
                if args.bench.is_some() {
                    return Err(Error::parse(
                        p,
                        None,
                        format!("not the benchmark's scaling.json: {e}"),
                    ));
                }
                notes.push(format!("{}: not embedded ({e})", p.display()));
            }
        }
    }

    let ok: Vec<&EntryResult> = results.iter().filter(|r| r.error.is_none()).collect();
    let ratios: Vec<f64> = ok.iter().filter_map(|r| r.ratio_to_peer).collect();
    let better = |r: &&&EntryResult| matches!((r.metrics, r.noisy_metrics), (Some(m), Some(n)) if m.msae_deg < n.msae_deg);
    let coarse: Vec<&EntryResult> = ok
        .iter()
        .copied()
        .filter(|r| r.denoise.as_ref().is_some_and(|d| d.coarse))
        .collect();
    let summary = Summary {
        inputs: results.len(),
        failed: results.len() - ok.len(),
        better_than_noisy: ok.iter().filter(better).count(),
        coarse: coarse.len(),
        coarse_better_than_noisy: coarse.iter().filter(better).count(),
        left_clean: ok
            .iter()
            .filter(|r| r.denoise.as_ref().is_some_and(|d| d.reads_clean.is_some()))
            .count(),
        with_peer: ratios.len(),
        beats_peer: ratios.iter().filter(|&&q| q < 1.0).count(),
        geomean_ratio_to_peer: (!ratios.is_empty())
            .then(|| (ratios.iter().map(|q| q.ln()).sum::<f64>() / ratios.len() as f64).exp()),
        stability_checked: args.stability.then(|| {
            ok.iter()
                .filter(|r| matches!(r.stability, Some(Ok(_))))
                .count()
        }),
        stable: args.stability.then(|| {
            ok.iter()
                .filter(|r| matches!(&r.stability, Some(Ok(s)) if s.stable))
                .count()
        }),
    };
    if let Some(e) = ok.iter().find_map(|r| match &r.stability {
        Some(Err(e)) => Some(format!("{}: {e}", r.input.id)),
        _ => None,
    }) {
        notes.push(format!(
            "The stability check failed on some inputs, first {e}."
        ));
    }
    let report = EvalReport {
        tool: format!("tvdenoise {}", env!("CARGO_PKG_VERSION")),
        data_dir: args.data.display().to_string(),
        backend: backend_name(args.backend).into(),
        threads: std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
        unix_time: SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0),
        metric_notes: METRIC_NOTES.to_vec(),
        peer_source: PEER_SOURCE,
        paper_notes: PAPER_NOTES.to_vec(),
        summary,
        entries: results,
        images,
        bench: bench_path
            .as_ref()
            .filter(|_| bench.is_some())
            .map(|p| p.display().to_string()),
        notes,
    };
    let json = serde_json::to_string_pretty(&report)
        .map_err(|e| Error::io(args.out.join("report.json"), std::io::Error::other(e)))?;
    write_file(&args.out.join("report.json"), &json)?;
    write_file(
        &args.out.join("report.md"),
        &markdown(&report, bench_svg, bench.as_ref()),
    )?;
    eprintln!(
        "eval: wrote {} and {}",
        args.out.join("report.md").display(),
        args.out.join("report.json").display()
    );
    drop(tmp);
    if report.summary.failed > 0 {
        return Err(Error::invalid_mesh(
            "eval",
            format!(
                "{} of {} inputs failed (see {})",
                report.summary.failed,
                report.summary.inputs,
                args.out.join("report.md").display()
            ),
        ));
    }
    Ok(())
}
