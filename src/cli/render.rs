//! `tvdenoise render IN -o OUT.png` and `tvdenoise render --compare A B [C] -o OUT.png`:
//! flat-shaded previews through the GPU (any adapter, lavapipe included).

use std::path::{Path, PathBuf};

use tvdenoise::gpu::GpuContext;
use tvdenoise::mesh::io::read_mesh;
use tvdenoise::render::{render_compare, render_mesh, RenderOptions, View};
use tvdenoise::{Error, Mesh, Result};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Mesh to render (.obj, .off, .ply); not with --compare.
    #[arg(required_unless_present = "compare", conflicts_with = "compare")]
    pub input: Option<PathBuf>,
    /// Render 2 or 3 meshes side by side with one camera, framed on the first (e.g. noisy,
    /// denoised, clean). No labels are drawn: the panels are in the order given.
    #[arg(long, num_args = 2..=3, value_name = "MESH")]
    pub compare: Vec<PathBuf>,
    /// Output image (.png); written atomically.
    #[arg(short, long)]
    pub output: PathBuf,
    /// front, back, left, right, top, bottom, iso, or AZIMUTH,ELEVATION in degrees.
    #[arg(long, default_value = "iso", allow_hyphen_values = true)]
    pub view: String,
    /// Image width in pixels (per panel with --compare).
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 800)]
    pub height: u32,
    /// Turn multisampling off.
    #[arg(long)]
    pub no_msaa: bool,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// Refuses, before any work, an output that is not .png, sits in a missing directory, or
/// exists without --force.
fn check_png_output(output: &Path, force: bool) -> Result<()> {
    let is_png = output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(Error::UnsupportedFormat {
            path: output.to_path_buf(),
            message: "renders are written as PNG: use a .png file name".into(),
        });
    }
    let refuse = |message: String| Error::OutputRefused {
        path: output.to_path_buf(),
        message,
    };
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(refuse(format!(
            "cannot write here: directory '{}' does not exist",
            dir.display()
        )));
    }
    if output.is_dir() {
        return Err(refuse("is a directory".into()));
    }
    if !force && output.exists() {
        return Err(refuse("exists; pass --force to overwrite".into()));
    }
    Ok(())
}

pub fn run(args: Args) -> Result<()> {
    let view: View = args.view.parse()?;
    check_png_output(&args.output, args.force)?;
    let opts = RenderOptions {
        width: args.width,
        height: args.height,
        view,
        msaa: !args.no_msaa,
    };
    let paths: Vec<PathBuf> = match &args.input {
        Some(p) => vec![p.clone()],
        None => args.compare.clone(),
    };
    let meshes: Vec<Mesh> = paths.iter().map(|p| read_mesh(p)).collect::<Result<_>>()?;
    let ctx = GpuContext::new()?;
    let img = if let (Some(_), [mesh]) = (&args.input, meshes.as_slice()) {
        render_mesh(&ctx, mesh, &opts)?
    } else {
        let labels: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
        let pairs: Vec<(&str, &Mesh)> = labels.iter().map(String::as_str).zip(&meshes).collect();
        render_compare(&ctx, &pairs, &opts)?
    };
    img.save_png(&args.output, args.force)?;
    eprintln!(
        "{}: {} x {} on {}",
        args.output.display(),
        img.width,
        img.height,
        ctx.describe()
    );
    Ok(())
}
