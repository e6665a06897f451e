//! Memory accounting: peak resident memory of this process, memory available on the
//! machine, and an up-front estimate of what a CPU run will need.

/// Peak resident set size of this process in bytes (Linux `VmHWM`), if known.
pub fn peak_rss_bytes() -> Option<u64> {
    proc_status_kib("VmHWM:").map(|k| k * 1024)
}

/// Memory the kernel reports as available for new allocations, in bytes (`MemAvailable`).
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    text.lines()
        .find(|l| l.starts_with("MemAvailable:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
        .map(|k| k * 1024)
}

fn proc_status_kib(key: &str) -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    text.lines()
        .find(|l| l.starts_with(key))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<u64>().ok())
}

/// Bytes a CPU run is expected to need at its peak for a mesh of `n_vertices` and
/// `n_faces`, measured per face on generated meshes (see README "Memory"). The Cholesky
/// factor is counted with a fill of ~40 entries per row, typical for surface meshes under
/// AMD ordering.
pub fn estimate_cpu_bytes(n_vertices: usize, n_faces: usize, cholesky: bool) -> u64 {
    let per_face: u64 = if cholesky { 1400 } else { 800 };
    per_face * n_faces as u64 + 120 * n_vertices as u64
}

/// Formats bytes as MiB with one decimal.
pub fn mib(bytes: u64) -> String {
    format!("{:.1} MiB", bytes as f64 / (1024.0 * 1024.0))
}
