//! Scaling benchmark: time per stage and peak memory against the face count.
//!
//! `cargo bench --bench scaling [-- --sizes 10000,100000,1000000[,4000000]] [--backends
//! cpu,gpu] [--solvers cg,cholesky] [--out DIR] [--timeout SECS] [--gpu-max-faces N]`
//! (`--timeout` is per case: a child still running then is stopped and the case noted).
//!
//! For each size a CAD-like part is generated (`generate::cad_part_with_faces`, not timed),
//! noised (σ = 0.2 along the normals, fixed seed) and written as OBJ to a temporary file
//! (timed: the write half of I/O). Every (size, backend, solver) case then runs in a CHILD
//! process — this binary re-invoked with the hidden `--child` flag — that reads the OBJ back
//! (the read half of I/O), prepares the problem, sets up (assemble/factor, or GPU upload),
//! runs the ALM iterations and the vertex update, and reports its own peak resident memory
//! (VmHWM), so that the memory figure of one case is not the high-water mark of another.
//!
//! Output: a table on stdout, and DIR/scaling.{md,json,svg} (DIR defaults to target/bench).
//! The goals (linear growth; CPU ≤ 1 s at 70k faces and ≤ 20 s at 1M on a 2-core machine;
//! peak ≤ 1 KiB per face) are printed as met or not — figures, not assertions.

use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use tvdenoise::denoise::{run, Backend, DenoiseOptions, Problem};
use tvdenoise::generate::cad_part_with_faces;
use tvdenoise::gpu::GpuContext;
use tvdenoise::mesh::io::{read_mesh, write_mesh, WriteOptions};
use tvdenoise::noise::{add_noise, NoiseMode, NoiseOptions};
use tvdenoise::report::{markdown_table, scaling_svg, GoalCheck, ScalingCase, ScalingReport};
use tvdenoise::resources::{available_bytes, estimate_cpu_bytes, peak_rss_bytes};
use tvdenoise::solver::SolverKind;

/// Seed of the benchmark's noise (fixed so that runs are comparable).
const SEED: u64 = 2015;
/// Cholesky is skipped above this many faces (factor time and fill grow too fast here).
const CHOLESKY_MAX_FACES: usize = 1_000_000;
/// Exit code of a child that found no GPU adapter.
const NO_ADAPTER: i32 = 3;

/// Parent options.
struct Options {
    sizes: Vec<usize>,
    backends: Vec<String>,
    solvers: Vec<String>,
    out: PathBuf,
    timeout: Duration,
    /// GPU cases above this many faces are skipped (a software adapter is slow).
    gpu_max_faces: usize,
}

/// What a child reports on stdout.
#[derive(Debug, Serialize, Deserialize)]
struct ChildResult {
    faces: usize,
    vertices: usize,
    device: String,
    device_seconds: f64,
    read_seconds: f64,
    prepare_seconds: f64,
    setup_seconds: f64,
    filter_seconds: f64,
    vertex_seconds: f64,
    iterations: usize,
    cg_iterations: usize,
    peak_bytes: Option<u64>,
}

fn usage() -> String {
    "usage: cargo bench --bench scaling -- [--sizes 10000,100000,1000000] [--backends cpu,gpu] \
     [--solvers cg,cholesky] [--out DIR] [--timeout SECS] [--gpu-max-faces N]"
        .into()
}

fn parse_list(v: &str) -> Vec<String> {
    v.split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The command line: the parent's options, or the child flag and its `--name value` pairs.
struct Parsed {
    opts: Options,
    child: bool,
    pairs: Vec<(String, String)>,
}

/// Reads `--name VALUE` / `--name=VALUE` pairs; `--bench` (passed by cargo) is ignored.
fn parse_args(args: &[String]) -> Result<Parsed, String> {
    let mut opts = Options {
        sizes: vec![10_000, 100_000, 1_000_000],
        backends: vec!["cpu".into(), "gpu".into()],
        solvers: vec!["cg".into(), "cholesky".into()],
        out: Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join("bench"),
        timeout: Duration::from_secs(600),
        gpu_max_faces: usize::MAX,
    };
    let mut child = false;
    let mut pairs = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        i += 1;
        if a == "--bench" {
            continue;
        }
        if a == "--child" {
            child = true;
            continue;
        }
        if a == "--help" || a == "-h" {
            return Err(usage());
        }
        let Some(name) = a.strip_prefix("--") else {
            return Err(format!("unexpected argument '{a}'\n{}", usage()));
        };
        let (name, value) = match name.split_once('=') {
            Some((n, v)) => (n.to_string(), v.to_string()),
            None => {
                let v = args
                    .get(i)
                    .ok_or_else(|| format!("--{name} needs a value\n{}", usage()))?;
                i += 1;
                (name.to_string(), v.clone())
            }
        };
        match name.as_str() {
            "sizes" => {
                opts.sizes = parse_list(&value)
                    .iter()
                    .map(|s| {
                        s.replace('_', "")
                            .parse::<usize>()
                            .map_err(|e| format!("--sizes: '{s}': {e}"))
                    })
                    .collect::<Result<_, _>>()?;
            }
            "backends" => opts.backends = parse_list(&value),
            "solvers" => opts.solvers = parse_list(&value),
            "out" => opts.out = PathBuf::from(value),
            "gpu-max-faces" => {
                opts.gpu_max_faces = value
                    .replace('_', "")
                    .parse()
                    .map_err(|e| format!("--gpu-max-faces: '{value}': {e}"))?;
            }
            "timeout" => {
                let s: u64 = value
                    .parse()
                    .map_err(|e| format!("--timeout: '{value}': {e}"))?;
                opts.timeout = Duration::from_secs(s);
            }
            _ => pairs.push((name, value)),
        }
    }
    if !child {
        if let Some((n, _)) = pairs.first() {
            return Err(format!("unknown option --{n}\n{}", usage()));
        }
        for b in &opts.backends {
            if b != "cpu" && b != "gpu" {
                return Err(format!("--backends: '{b}' is not cpu or gpu"));
            }
        }
        for s in &opts.solvers {
            if s != "cg" && s != "cholesky" {
                return Err(format!("--solvers: '{s}' is not cg or cholesky"));
            }
        }
        if opts.sizes.is_empty() || opts.sizes.contains(&0) {
            return Err("--sizes: give face counts > 0".into());
        }
    }
    Ok(Parsed { opts, child, pairs })
}

/// The child: read the mesh, prepare, run one backend/solver, print a [`ChildResult`].
fn child_main(pairs: &[(String, String)]) -> ExitCode {
    let get = |k: &str| pairs.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
    let (Some(mesh), Some(backend), Some(solver)) = (get("mesh"), get("backend"), get("solver"))
    else {
        eprintln!("child: needs --mesh, --backend and --solver");
        return ExitCode::from(2);
    };
    let solver = match solver.parse::<SolverKind>() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("child: {e}");
            return ExitCode::from(2);
        }
    };
    let t = Instant::now();
    let input = match read_mesh(Path::new(mesh)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("child: {e}");
            return ExitCode::from(1);
        }
    };
    let read_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let problem = match Problem::new(&input, mesh) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("child: {e}");
            return ExitCode::from(1);
        }
    };
    let prepare_seconds = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let ctx = if backend == "gpu" {
        match GpuContext::new() {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("child: {e}");
                return ExitCode::from(NO_ADAPTER as u8);
            }
        }
    } else {
        None
    };
    let device_seconds = t.elapsed().as_secs_f64();
    // The method's scaling: the hold-out check (nine more runs up to 150k faces, README
    // "The hold-out check") is left out, so that every size times the same work.
    let opts = DenoiseOptions {
        solver,
        backend: if ctx.is_some() {
            Backend::Gpu
        } else {
            Backend::Cpu
        },
        holdout: false,
        ..DenoiseOptions::default()
    };
    let out = match run(&problem, &opts, ctx.as_ref(), &mut |_| {}) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("child: {e}");
            return ExitCode::from(1);
        }
    };
    let r = out.report;
    let res = ChildResult {
        faces: r.n_faces,
        vertices: r.n_vertices,
        device: r.backend,
        device_seconds,
        read_seconds,
        prepare_seconds,
        setup_seconds: r.setup_seconds,
        filter_seconds: r.filter_seconds,
        vertex_seconds: r.vertex_seconds,
        iterations: r.iterations,
        cg_iterations: r.cg_iterations,
        peak_bytes: peak_rss_bytes(),
    };
    match serde_json::to_string(&res) {
        Ok(s) => {
            println!("{s}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("child: {e}");
            ExitCode::from(1)
        }
    }
}

/// How a child run ended.
enum ChildOutcome {
    Done(ChildResult),
    NoAdapter(String),
    Failed(String),
}

/// Runs one case in a child process, killing it after `timeout`.
fn run_child(mesh: &Path, backend: &str, solver: &str, timeout: Duration) -> ChildOutcome {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return ChildOutcome::Failed(format!("no executable path: {e}")),
    };
    let spawned = Command::new(exe)
        .arg("--child")
        .arg("--mesh")
        .arg(mesh)
        .args(["--backend", backend, "--solver", solver])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn();
    let mut child = match spawned {
        Ok(c) => c,
        Err(e) => return ChildOutcome::Failed(format!("could not start the child: {e}")),
    };
    let t = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break s,
            Ok(None) if t.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return ChildOutcome::Failed(format!(
                    "stopped after the {} s timeout",
                    timeout.as_secs()
                ));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(50)),
            Err(e) => return ChildOutcome::Failed(format!("waiting for the child: {e}")),
        }
    };
    let mut stdout = String::new();
    let mut stderr = String::new();
    if let Some(mut o) = child.stdout.take() {
        let _ = o.read_to_string(&mut stdout);
    }
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut stderr);
    }
    let last = stderr
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .to_string();
    if status.code() == Some(NO_ADAPTER) {
        return ChildOutcome::NoAdapter(last);
    }
    if !status.success() {
        return ChildOutcome::Failed(format!("{status}: {last}"));
    }
    match serde_json::from_str(stdout.trim()) {
        Ok(r) => ChildOutcome::Done(r),
        Err(e) => ChildOutcome::Failed(format!("unreadable child output: {e}")),
    }
}

/// A temporary folder, removed when dropped.
struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The CPU time goal at `faces`: from a case within 15 % of it, else interpolated log-log
/// between the nearest cases on either side.
fn time_at(cases: &[&ScalingCase], faces: f64) -> Option<(f64, String)> {
    if let Some(c) = cases
        .iter()
        .find(|c| ((c.faces as f64) / faces - 1.0).abs() <= 0.15)
    {
        return Some((c.total_seconds, format!("measured at {} faces", c.faces)));
    }
    let below = cases
        .iter()
        .filter(|c| (c.faces as f64) < faces)
        .max_by_key(|c| c.faces)?;
    let above = cases
        .iter()
        .filter(|c| (c.faces as f64) > faces)
        .min_by_key(|c| c.faces)?;
    let (f0, f1) = ((below.faces as f64).ln(), (above.faces as f64).ln());
    let (t0, t1) = (below.total_seconds.ln(), above.total_seconds.ln());
    let t = (t0 + (faces.ln() - f0) / (f1 - f0) * (t1 - t0)).exp();
    Some((
        t,
        format!(
            "interpolated log-log between {} and {} faces",
            below.faces, above.faces
        ),
    ))
}

fn goals(cases: &[ScalingCase]) -> Vec<GoalCheck> {
    let mut out = Vec::new();
    // Linear growth, judged on the default CPU path (cpu/cg): the exponent k of t ∝ F^k
    // between consecutive sizes, for the total time and for the ALM time per iteration (the
    // iteration count depends on the input, so the total alone can hide superlinear work).
    // Per CG iteration and the other series' totals are listed for information.
    let exponent = |a: &ScalingCase, b: &ScalingCase, f: &dyn Fn(&ScalingCase) -> f64| {
        (f(b) / f(a)).ln() / (b.faces as f64 / a.faces as f64).ln()
    };
    let total = |c: &ScalingCase| c.total_seconds;
    let per_alm = |c: &ScalingCase| c.filter_seconds / c.iterations.max(1) as f64;
    let per_cg = |c: &ScalingCase| c.filter_seconds / c.cg_iterations.max(1) as f64;
    let mut series: Vec<String> = Vec::new();
    for c in cases {
        if !series.contains(&c.series()) {
            series.push(c.series());
        }
    }
    let mut judged = Vec::new();
    let mut detail = Vec::new();
    for s in &series {
        let mut cs: Vec<&ScalingCase> = cases.iter().filter(|c| &c.series() == s).collect();
        cs.sort_by_key(|c| c.faces);
        for w in cs.windows(2) {
            let (a, b) = (w[0], w[1]);
            let et = exponent(a, b, &total);
            if s == "cpu/cg" {
                let ea = exponent(a, b, &per_alm);
                judged.extend([et, ea]);
                let ec = if a.cg_iterations > 0 && b.cg_iterations > 0 {
                    format!(", per CG iteration F^{:.2}", exponent(a, b, &per_cg))
                } else {
                    String::new()
                };
                detail.push(format!(
                    "{s} {}→{}: total F^{et:.2}, ALM per iteration F^{ea:.2}{ec}",
                    a.faces, b.faces
                ));
            } else {
                detail.push(format!("({s} {}→{}: total F^{et:.2})", a.faces, b.faces));
            }
        }
    }
    out.push(GoalCheck {
        goal: "linear growth: cpu/cg total time and ALM time per iteration grow at most as F^1.2 between sizes".into(),
        met: (!judged.is_empty()).then(|| judged.iter().all(|&e| e <= 1.2)),
        detail: if detail.is_empty() {
            "needs two sizes".into()
        } else {
            detail.join("; ")
        },
    });
    let cpu: Vec<&ScalingCase> = cases
        .iter()
        .filter(|c| c.backend == "cpu" && c.solver == "cg")
        .collect();
    for (faces, limit, name) in [
        (7e4, 1.0, "CPU (cg) total ≤ 1 s for 70k faces"),
        (1e6, 20.0, "CPU (cg) total ≤ 20 s for 1M faces"),
    ] {
        let (met, detail) = match time_at(&cpu, faces) {
            Some((t, how)) => (
                Some(t <= limit),
                format!(
                    "{t:.2} s, {how}; total = write + read + prepare + setup + filter + vertex"
                ),
            ),
            None => (None, "no CPU cg case at or around this size".into()),
        };
        out.push(GoalCheck {
            goal: name.into(),
            met,
            detail,
        });
    }
    // Peak memory per face, judged where the fixed process baseline (~10 MiB) no longer
    // dominates.
    let big: Vec<&ScalingCase> = cases
        .iter()
        .filter(|c| c.faces >= 100_000 && c.peak_bytes.is_some())
        .collect();
    let detail: Vec<String> = cases
        .iter()
        .filter_map(|c| {
            c.bytes_per_face()
                .map(|b| format!("{} {}: {b:.0} B", c.series(), c.faces))
        })
        .collect();
    out.push(GoalCheck {
        goal: "peak memory ≤ 1 KiB per face (judged at ≥ 100k faces)".into(),
        met: (!big.is_empty()).then(|| {
            big.iter()
                .all(|c| c.bytes_per_face().is_some_and(|b| b <= 1024.0))
        }),
        detail: detail.join("; "),
    });
    out
}

fn table(cases: &[ScalingCase]) -> (Vec<&'static str>, Vec<Vec<String>>) {
    let header = vec![
        "faces",
        "backend",
        "solver",
        "I/O (s)",
        "prepare (s)",
        "setup (s)",
        "ALM (s)",
        "vertex (s)",
        "total (s)",
        "faces/s",
        "ALM its",
        "CG its",
        "peak (MiB)",
        "B/face",
    ];
    let t = |v: f64| format!("{v:.3}");
    let rows = cases
        .iter()
        .map(|c| {
            vec![
                c.faces.to_string(),
                c.backend.clone(),
                c.solver.clone(),
                t(c.write_seconds + c.read_seconds),
                t(c.prepare_seconds),
                t(c.setup_seconds),
                t(c.filter_seconds),
                t(c.vertex_seconds),
                t(c.total_seconds),
                format!("{:.0}", c.faces_per_second),
                c.iterations.to_string(),
                c.cg_iterations.to_string(),
                c.peak_bytes
                    .map(|b| format!("{:.1}", b as f64 / 1048576.0))
                    .unwrap_or_else(|| "–".into()),
                c.bytes_per_face()
                    .map(|b| format!("{b:.0}"))
                    .unwrap_or_else(|| "–".into()),
            ]
        })
        .collect();
    (header, rows)
}

/// A plain-text table with aligned columns.
fn text_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut w: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate() {
            if let Some(x) = w.get_mut(i) {
                *x = (*x).max(c.chars().count());
            }
        }
    }
    let mut s = String::new();
    let line = |cells: Vec<&str>, s: &mut String| {
        let parts: Vec<String> = cells
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{c:>width$}", width = w.get(i).copied().unwrap_or(0)))
            .collect();
        let _ = writeln!(s, "{}", parts.join("  "));
    };
    line(header.to_vec(), &mut s);
    for r in rows {
        line(r.iter().map(String::as_str).collect(), &mut s);
    }
    s
}

fn machine() -> String {
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let mem = available_bytes()
        .map(|b| format!(", {:.1} GiB available", b as f64 / 1073741824.0))
        .unwrap_or_default();
    format!("{cpu}, {threads} threads{mem}")
}

fn parent_main(opts: Options) -> Result<(), String> {
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let tmp = TempDir(std::env::temp_dir().join(format!("tvdenoise-bench-{}", std::process::id())));
    std::fs::create_dir_all(&tmp.0).map_err(|e| format!("{}: {e}", tmp.0.display()))?;
    let machine = machine();
    println!("scaling benchmark on {machine}");
    println!("input: generate::cad_part_with_faces(n) + noise σ = 0.2 × mean edge along the normals, seed {SEED}");
    println!("goals (printed, not asserted): linear growth; CPU ≤ 1 s at 70k faces and ≤ 20 s at 1M faces on 2 cores; peak ≤ 1 KiB per face");

    let mut cases: Vec<ScalingCase> = Vec::new();
    let mut skipped: Vec<String> = Vec::new();
    let mut gpu_missing: Option<String> = None;
    for &n in &opts.sizes {
        // Cases for this size, with their memory estimates.
        let mut todo: Vec<(String, String)> = Vec::new();
        for b in &opts.backends {
            if b == "gpu" {
                if let Some(why) = &gpu_missing {
                    skipped.push(format!("{n} faces gpu: no GPU adapter ({why})"));
                    continue;
                }
                if n > opts.gpu_max_faces {
                    skipped.push(format!(
                        "{n} faces gpu: above --gpu-max-faces {}",
                        opts.gpu_max_faces
                    ));
                    continue;
                }
                todo.push((b.clone(), "cg".into()));
                continue;
            }
            for s in &opts.solvers {
                if s == "cholesky" && n > CHOLESKY_MAX_FACES {
                    skipped.push(format!(
                        "{n} faces cpu/cholesky: skipped above {CHOLESKY_MAX_FACES} faces (factorisation time and fill)"
                    ));
                    continue;
                }
                todo.push((b.clone(), s.clone()));
            }
        }
        // Memory check: the generated mesh in this process plus the largest child.
        let need =
            |solver: &str| estimate_cpu_bytes(n / 2, n, solver == "cholesky") + 200 * n as u64;
        if let Some(avail) = available_bytes() {
            todo.retain(|(b, s)| {
                let bytes = need(s);
                let ok = bytes < avail;
                if !ok {
                    skipped.push(format!(
                        "{n} faces {b}/{s}: needs about {:.1} GiB, {:.1} GiB available",
                        bytes as f64 / 1073741824.0,
                        avail as f64 / 1073741824.0
                    ));
                }
                ok
            });
        }
        if todo.is_empty() {
            continue;
        }
        eprintln!("[{n}] generating ...");
        let clean = cad_part_with_faces(n);
        let noisy = add_noise(
            &clean,
            &NoiseOptions {
                sigma: 0.2,
                mode: NoiseMode::Normal,
                fraction: 0.3,
                seed: SEED,
            },
        )
        .map_err(|e| e.to_string())?;
        drop(clean);
        let path = tmp.0.join(format!("cad_{n}.obj"));
        let t = Instant::now();
        write_mesh(
            &path,
            &noisy,
            &WriteOptions {
                force: true,
                ..Default::default()
            },
        )
        .map_err(|e| e.to_string())?;
        let write_seconds = t.elapsed().as_secs_f64();
        eprintln!(
            "[{n}] {} faces, {} vertices; OBJ written in {write_seconds:.2} s",
            noisy.n_faces(),
            noisy.n_vertices()
        );
        drop(noisy);
        for (b, s) in todo {
            if b == "gpu" && gpu_missing.is_some() {
                skipped.push(format!("{n} faces gpu: no GPU adapter"));
                continue;
            }
            eprintln!("[{n}] {b}/{s} ...");
            match run_child(&path, &b, &s, opts.timeout) {
                ChildOutcome::Done(r) => {
                    let compute = r.setup_seconds + r.filter_seconds + r.vertex_seconds;
                    let case = ScalingCase {
                        target_faces: n,
                        faces: r.faces,
                        vertices: r.vertices,
                        backend: b.clone(),
                        solver: s.clone(),
                        device: r.device,
                        write_seconds,
                        read_seconds: r.read_seconds,
                        prepare_seconds: r.prepare_seconds,
                        setup_seconds: r.setup_seconds,
                        filter_seconds: r.filter_seconds,
                        vertex_seconds: r.vertex_seconds,
                        device_seconds: r.device_seconds,
                        total_seconds: write_seconds + r.read_seconds + r.prepare_seconds + compute,
                        faces_per_second: r.faces as f64 / compute.max(1e-9),
                        iterations: r.iterations,
                        cg_iterations: r.cg_iterations,
                        peak_bytes: r.peak_bytes,
                    };
                    eprintln!(
                        "[{n}] {b}/{s}: total {:.2} s (ALM {:.2} s, {} its), peak {:.0} MiB",
                        case.total_seconds,
                        case.filter_seconds,
                        case.iterations,
                        case.peak_bytes.unwrap_or(0) as f64 / 1048576.0
                    );
                    cases.push(case);
                }
                ChildOutcome::NoAdapter(why) => {
                    println!("note: no GPU adapter ({why}): GPU cases skipped");
                    skipped.push(format!("{n} faces gpu: no GPU adapter ({why})"));
                    gpu_missing = Some(why);
                }
                ChildOutcome::Failed(why) => {
                    println!("note: {n} faces {b}/{s} did not finish: {why}");
                    skipped.push(format!("{n} faces {b}/{s}: {why}"));
                }
            }
        }
        let _ = std::fs::remove_file(&path);
    }

    let goals = goals(&cases);
    let (header, rows) = table(&cases);
    println!();
    print!("{}", text_table(&header, &rows));
    if let Some(d) = cases
        .iter()
        .find(|c| c.backend == "gpu")
        .map(|c| c.device.clone())
    {
        println!("GPU device: {d} (device open time not counted)");
    }
    for s in &skipped {
        println!("skipped: {s}");
    }
    println!("goals (printed figures, not assertions):");
    for g in &goals {
        let met = match g.met {
            Some(true) => "MET",
            Some(false) => "NOT MET",
            None => "not decided",
        };
        println!("  {}: {met} — {}", g.goal, g.detail);
    }

    let report = ScalingReport {
        machine,
        input: format!("generate::cad_part_with_faces(n), noise sigma 0.2 x mean edge along normals, seed {SEED}"),
        cases,
        skipped,
        goals,
    };
    let json = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
    let write = |name: &str, text: &str| -> Result<PathBuf, String> {
        let p = opts.out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        Ok(p)
    };
    write("scaling.json", &json)?;
    write("scaling.svg", &scaling_svg(&report))?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Scaling benchmark\n\n{}; {}.\n",
        report.machine, report.input
    );
    let _ = writeln!(
        md,
        "Stages in seconds; I/O = OBJ write + read; total = I/O + prepare + setup + ALM + vertex (generation and GPU device opening not counted); faces/s = faces / (setup + ALM + vertex); peak = VmHWM of the child process that ran the case.\n"
    );
    md.push_str(&markdown_table(&header, &rows));
    let _ = writeln!(md, "\n![total time vs faces](scaling.svg)\n");
    for s in &report.skipped {
        let _ = writeln!(md, "- skipped: {s}");
    }
    let _ = writeln!(md, "\nGoals (printed figures, not assertions):\n");
    for g in &report.goals {
        let met = match g.met {
            Some(true) => "met",
            Some(false) => "NOT met",
            None => "not decided",
        };
        let _ = writeln!(md, "- {}: **{met}** ({})", g.goal, g.detail);
    }
    let p = write("scaling.md", &md)?;
    println!("wrote {}, scaling.json and scaling.svg", p.display());
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Parsed { opts, child, pairs } = match parse_args(&args) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    if child {
        return child_main(&pairs);
    }
    match parent_main(opts) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
