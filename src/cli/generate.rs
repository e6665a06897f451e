//! `tvdenoise generate SHAPE -o OUT`: the project's own test meshes.

use clap::ValueEnum;
use std::path::PathBuf;
use tvdenoise::generate;
use tvdenoise::mesh::io::{check_output, write_mesh, WriteOptions};
use tvdenoise::Result;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Shape {
    /// A 2 × 1 × 0.6 block with sharp creases, a shallow step and a smooth bulge.
    CadPart,
    /// A unit cube.
    Cube,
    /// A 2 × 1 × 0.6 block of planes only (the cad-part without its step and bulge).
    Block,
    /// A unit sphere.
    Sphere,
    /// A unit sphere as modelling tools make it, a latitude-longitude grid (2n vertices
    /// around n − 1 rings, and two poles): thin triangles near the poles. Not in
    /// `generate-set`, whose shapes are the tables'; give it there with --from.
    UvSphere,
    /// A unit sphere with bumps (--bump-height, --bumps): smooth, with detail.
    BumpySphere,
    /// The front half (z ≥ 0) of the bumpy sphere, open along its rim: a surface that faces
    /// one way, as a single-view scan does.
    Scan,
    /// A torus of radii 1 and --tube (--n cells around the tube, 2.5 n around the axis):
    /// smooth, no detail, curvature that varies.
    Torus,
    /// A capped cylinder of radius 1 and height 2 (--n vertices around, n / π rows up the
    /// side): CAD, its smooth side two thirds of it, two sharp rims.
    Cylinder,
    /// A cone of base radius 1 and height 1 on a flat base (--n: edges per unit length): a
    /// curved side, an apex, a sharp rim.
    Cone,
    /// Two spherical caps of radius 1.5 meeting at a sharp rim of radius 1: smooth but for one
    /// crease.
    Lens,
    /// A hemisphere on a cylinder (radius 1, joined smoothly) on a flat base: one sharp rim.
    Bullet,
    /// Two stacked cylinders (radii 1 and 0.6, height 0.8 each) with flat ends and a shoulder:
    /// two curved sides, three planes, four sharp rims.
    Shaft,
}

/// The defaults of `--bump-height`, `--bumps` and `--tube` (also `generate-set`'s shapes).
pub const BUMP_HEIGHT: f64 = 0.03;
pub const BUMPS: f64 = 12.0;
pub const TUBE: f64 = 0.4;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which shape.
    #[arg(value_enum)]
    pub shape: Shape,
    /// Output mesh (.obj, .off, .ply).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Grid cells per unit length (cube/sphere: per side; torus: around the tube; cone, lens,
    /// bullet, shaft: edges per unit length; uv-sphere: 2n around, n − 1 rings).
    #[arg(long, default_value_t = 24)]
    pub n: usize,
    /// Instead of --n, aim for about this many faces.
    #[arg(long)]
    pub faces: Option<usize>,
    /// bumpy-sphere, scan: height of the bumps (radius 1).
    #[arg(long, default_value_t = BUMP_HEIGHT)]
    pub bump_height: f64,
    /// bumpy-sphere, scan: their frequency f (bumps about π / f wide).
    #[arg(long, default_value_t = BUMPS)]
    pub bumps: f64,
    /// torus: radius of the tube (the torus's own radius is 1).
    #[arg(long, default_value_t = TUBE)]
    pub tube: f64,
    /// Move the vertices along the surface by this many mean edge lengths (Gaussian; planes
    /// stay planes, creases stay): irregular triangles instead of the lattice's. 0: off.
    #[arg(long, default_value_t = 0.0)]
    pub jitter: f64,
    /// Seed of --jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
}

/// The surfaces of revolution at `n` edges per unit length (`None` for the other shapes).
fn revolved(shape: Shape, n: usize) -> Option<tvdenoise::Mesh> {
    let edge = 1.0 / n as f64;
    match shape {
        Shape::Cone => Some(generate::cone(edge)),
        Shape::Lens => Some(generate::lens(edge)),
        Shape::Bullet => Some(generate::bullet(edge)),
        Shape::Shaft => Some(generate::shaft(edge)),
        _ => None,
    }
}

/// The mesh of `shape` at `n` (see [`Args::n`]) with the bumpy shapes' and the torus's
/// parameters; an error names a parameter out of its domain.
pub fn shape_mesh(
    shape: Shape,
    n: usize,
    bump_height: f64,
    bumps: f64,
    tube: f64,
) -> Result<tvdenoise::Mesh> {
    Ok(match shape {
        Shape::CadPart => generate::cad_part(n),
        Shape::Cube => generate::cube(n),
        Shape::Block => generate::block(n),
        Shape::Sphere => generate::sphere(n),
        Shape::UvSphere => generate::uv_sphere(n),
        Shape::BumpySphere | Shape::Scan => {
            let height_ok = bump_height.is_finite() && bump_height.abs() < 0.5;
            let bumps_ok = bumps.is_finite() && bumps > 0.0;
            if !height_ok || !bumps_ok {
                return Err(tvdenoise::Error::param(
                    "bump-height/bumps",
                    format!(
                        "need |height| < 0.5 and a positive frequency, got {} and {}",
                        bump_height, bumps
                    ),
                ));
            }
            if matches!(shape, Shape::Scan) {
                generate::scan(n, bump_height, bumps)
            } else {
                generate::bumpy_sphere(n, bump_height, bumps)
            }
        }
        Shape::Torus => {
            if !(tube.is_finite() && tube > 0.0 && tube < 1.0) {
                return Err(tvdenoise::Error::param(
                    "tube",
                    format!("must be in (0, 1) (the torus's radius is 1), got {}", tube),
                ));
            }
            generate::torus((5 * n).div_ceil(2), n, tube)
        }
        Shape::Cylinder => generate::cylinder(
            n.max(6),
            ((n as f64 / std::f64::consts::PI).round() as usize).max(1),
            1.0,
            2.0,
        ),
        Shape::Cone | Shape::Lens | Shape::Bullet | Shape::Shaft => revolved(shape, n.max(2))
            .ok_or_else(|| tvdenoise::Error::param("shape", "not a surface of revolution"))?,
    })
}

pub fn run(args: Args) -> Result<()> {
    check_output(None, &args.output, args.force)?;
    let n = match (args.shape, args.faces) {
        (Shape::CadPart | Shape::Block, Some(f)) => {
            ((f as f64 / 15.2).sqrt().round() as usize).max(4)
        }
        (Shape::Torus, Some(f)) => ((f as f64 / 5.0).sqrt().round() as usize).max(3),
        // Side 2 n²/π faces, caps about n²/π together.
        (Shape::Cylinder, Some(f)) => {
            ((f as f64 * std::f64::consts::PI / 3.0).sqrt().round() as usize).max(6)
        }
        // Surfaces of revolution: faces grow as n², so scale n from a trial at n = 24.
        (Shape::Cone | Shape::Lens | Shape::Bullet | Shape::Shaft, Some(f)) => {
            let trial = revolved(args.shape, 24).map_or(1, |m| m.n_faces()).max(1);
            ((24.0 * (f as f64 / trial as f64).sqrt()).round() as usize).max(2)
        }
        // 2n around, n − 1 rings: 4n(n − 1) faces.
        (Shape::UvSphere, Some(f)) => ((f as f64 / 4.0).sqrt().round() as usize).max(2),
        // Half of the sphere's 12 n² faces.
        (Shape::Scan, Some(f)) => ((f as f64 / 6.0).sqrt().round() as usize).max(1),
        (_, Some(f)) => ((f as f64 / 12.0).sqrt().round() as usize).max(1),
        (_, None) => args.n,
    };
    let mesh = shape_mesh(args.shape, n, args.bump_height, args.bumps, args.tube)?;
    if !(args.jitter.is_finite() && (0.0..=1.0).contains(&args.jitter)) {
        return Err(tvdenoise::Error::param(
            "jitter",
            format!("must be 0 to 1 (mean edge lengths), got {}", args.jitter),
        ));
    }
    let mesh = if args.jitter > 0.0 {
        generate::jitter(&mesh, args.jitter, args.seed)
    } else {
        mesh
    };
    write_mesh(
        &args.output,
        &mesh,
        &WriteOptions {
            force: args.force,
            ..Default::default()
        },
    )?;
    println!(
        "{}: {} vertices, {} faces",
        args.output.display(),
        mesh.n_vertices(),
        mesh.n_faces()
    );
    Ok(())
}
