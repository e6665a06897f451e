//! Headless flat-shaded previews of meshes, to PNG, through wgpu's render pipeline.
//!
//! Meant for looking at denoising results (the paper's figures are flat-shaded renders, which
//! show the facets that normal noise tilts and that the TV filter of eq. 8 flattens). Runs on
//! whatever adapter [`GpuContext`] found, Mesa lavapipe included.
//!
//! * Flat shading: triangles are drawn non-indexed, every corner carrying its face's unit
//!   normal, lit by one directional light plus ambient; two-sided, so open meshes and flipped
//!   faces show too. Light grey on white, no wireframe.
//! * Camera: orthographic, looking at the first mesh from a named side or from an
//!   azimuth/elevation, framing the extent of its vertices across the view with an 8% margin.
//!   The camera transform is applied on the CPU in f64 and only clip-space coordinates go to
//!   the GPU (f32), so meshes far from the origin lose no precision.
//! * Depth buffer, optional 4× MSAA (on by default).
//! * Limits: the image must fit `max_texture_dimension_2d`; vertex data is split into buffers
//!   of at most min(`max_buffer_size`, 128 MiB) (lavapipe's per-binding cap) and drawn in
//!   several calls; read-back honours `COPY_BYTES_PER_ROW_ALIGNMENT` (rows padded to 256
//!   bytes) and goes in bands when the padded image exceeds the buffer limit.
//!
//! [`render_compare`] draws several meshes with the same camera, side by side. It writes no
//! labels (that would need a font); the panels are in the order given.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::gpu::GpuContext;
use crate::mesh::Mesh;

/// An 8-bit RGBA image, rows top to bottom, 4 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    /// `width × height × 4` bytes.
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// The pixel at column `x`, row `y` (row 0 at the top), or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = ((y as usize) * (self.width as usize) + x as usize) * 4;
        let p = self.pixels.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }

    /// Writes the image as PNG to `path`, atomically: the data go to a temporary file in the
    /// same directory, which is then renamed (with `force`) or hard-linked (without, so that an
    /// existing file is never replaced, even one that appeared meanwhile) onto `path`.
    ///
    /// Errors with [`Error::OutputRefused`] when `path` exists and `force` is false.
    pub fn save_png(&self, path: &Path, force: bool) -> Result<()> {
        if !force && path.exists() {
            return Err(refused(path));
        }
        let tmp = temp_path(path);
        let result = self
            .write_png_file(&tmp)
            .and_then(|()| publish(&tmp, path, force));
        if tmp.exists() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    fn write_png_file(&self, tmp: &Path) -> Result<()> {
        let file = std::fs::File::create(tmp).map_err(|e| Error::io(tmp, e))?;
        let w = std::io::BufWriter::new(file);
        let png_err = |e: png::EncodingError| Error::io(tmp, std::io::Error::other(e));
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(png_err)?;
        writer.write_image_data(&self.pixels).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
        Ok(())
    }
}

fn refused(path: &Path) -> Error {
    Error::OutputRefused {
        path: path.to_path_buf(),
        message: "exists; pass --force to overwrite".into(),
    }
}

/// `dir/.name.PID.tmp` next to `path` (same file system, so the rename is atomic).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "render.png".into());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

fn publish(tmp: &Path, path: &Path, force: bool) -> Result<()> {
    if force {
        return std::fs::rename(tmp, path).map_err(|e| Error::io(path, e));
    }
    match std::fs::hard_link(tmp, path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(refused(path)),
        // File systems without hard links: check, then rename (a small race window).
        Err(_) => {
            if path.exists() {
                return Err(refused(path));
            }
            std::fs::rename(tmp, path).map_err(|e| Error::io(path, e))
        }
    }
}

/// Where the camera looks from. Named views look at the model along an axis (`Front` from
/// +Z, `Right` from +X, `Top` from +Y); screen-up is +Y, except for `Top` (−Z) and `Bottom`
/// (+Z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum View {
    Front,
    Back,
    Left,
    Right,
    Top,
    Bottom,
    /// Azimuth 45°, elevation 35.26° (the cube's diagonal): three sides of a box visible.
    #[default]
    Iso,
    /// Camera direction from the centre: azimuth about +Y from +Z towards +X, elevation above
    /// the XZ plane, both in degrees.
    Angles {
        azimuth_deg: f64,
        elevation_deg: f64,
    },
}

impl View {
    /// Unit vector from the scene's centre towards the camera, and screen-up.
    fn basis(self) -> ([f64; 3], [f64; 3]) {
        let (az, el) = match self {
            View::Front => return ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
            View::Back => return ([0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            View::Left => return ([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            View::Right => return ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            View::Top => return ([0.0, 1.0, 0.0], [0.0, 0.0, -1.0]),
            View::Bottom => return ([0.0, -1.0, 0.0], [0.0, 0.0, 1.0]),
            View::Iso => (45.0f64, (1.0f64 / 2.0f64.sqrt()).atan().to_degrees()),
            View::Angles {
                azimuth_deg,
                elevation_deg,
            } => (azimuth_deg, elevation_deg),
        };
        let (az, el) = (az.to_radians(), el.to_radians());
        let dir = [el.cos() * az.sin(), el.sin(), el.cos() * az.cos()];
        // Near the poles, screen-up follows the azimuth instead of +Y.
        let up = if el.cos().abs() < 1e-6 {
            let s = -el.sin().signum();
            [s * az.sin(), 0.0, s * az.cos()]
        } else {
            [0.0, 1.0, 0.0]
        };
        (dir, up)
    }
}

impl FromStr for View {
    type Err = Error;

    /// `front`, `back`, `left`, `right`, `top`, `bottom`, `iso`, or `AZIMUTH,ELEVATION` in
    /// degrees (e.g. `30,20`).
    fn from_str(s: &str) -> Result<Self> {
        let v = match s.trim().to_ascii_lowercase().as_str() {
            "front" => View::Front,
            "back" => View::Back,
            "left" => View::Left,
            "right" => View::Right,
            "top" => View::Top,
            "bottom" => View::Bottom,
            "iso" => View::Iso,
            other => {
                let bad = || {
                    Error::param(
                        "view",
                        format!(
                            "'{s}': expected front, back, left, right, top, bottom, iso or \
                             AZIMUTH,ELEVATION in degrees"
                        ),
                    )
                };
                let (a, e) = other.split_once(',').ok_or_else(bad)?;
                let a: f64 = a.trim().parse().map_err(|_| bad())?;
                let e: f64 = e.trim().parse().map_err(|_| bad())?;
                if !a.is_finite() || !e.is_finite() || e.abs() > 90.0 {
                    return Err(Error::param(
                        "view",
                        format!("'{s}': angles must be finite, elevation within [-90, 90]"),
                    ));
                }
                View::Angles {
                    azimuth_deg: a,
                    elevation_deg: e,
                }
            }
        };
        Ok(v)
    }
}

/// Parameters of [`render_mesh`] and [`render_compare`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Image (or, for a comparison, panel) width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    pub view: View,
    /// 4× multisampling (anti-aliased edges).
    pub msaa: bool,
}

impl Default for RenderOptions {
    /// 800 × 800, iso view, MSAA on.
    fn default() -> Self {
        RenderOptions {
            width: 800,
            height: 800,
            view: View::Iso,
            msaa: true,
        }
    }
}

/// Renders one mesh, framed on its own bounding box.
///
/// Errors with [`Error::InvalidParameter`] for an image size of zero or beyond the adapter's
/// `max_texture_dimension_2d`, [`Error::InvalidMesh`] for a mesh without faces, with an
/// out-of-range index or a non-finite coordinate, and [`Error::Gpu`] when the device fails.
pub fn render_mesh(ctx: &GpuContext, mesh: &Mesh, opts: &RenderOptions) -> Result<RgbaImage> {
    let renderer = Renderer::new(ctx, opts)?;
    let cam = Camera::framing(mesh, opts)?;
    renderer.draw(&cam.vertices(mesh)?)
}

/// Renders the meshes side by side, left to right, with the same camera, framed on the first
/// mesh (so that noisy, denoised and clean versions line up). The result is
/// `meshes.len() × width` wide. The labels are not drawn (no font rendering); they name the
/// meshes in error messages only.
pub fn render_compare(
    ctx: &GpuContext,
    meshes: &[(&str, &Mesh)],
    opts: &RenderOptions,
) -> Result<RgbaImage> {
    let Some(&(_, first)) = meshes.first() else {
        return Err(Error::param("compare", "no mesh to render"));
    };
    let renderer = Renderer::new(ctx, opts)?;
    let cam = Camera::framing(first, opts)?;
    let panels = meshes
        .iter()
        .map(|&(label, m)| {
            let verts = cam.vertices(m).map_err(|e| match e {
                Error::InvalidMesh { message, .. } => Error::invalid_mesh(label, message),
                other => other,
            })?;
            renderer.draw(&verts)
        })
        .collect::<Result<Vec<_>>>()?;
    let (w, h) = (opts.width as usize, opts.height as usize);
    let total_w = w * panels.len();
    let mut pixels = vec![0u8; total_w * h * 4];
    for (k, p) in panels.iter().enumerate() {
        for y in 0..h {
            let src = &p.pixels[y * w * 4..(y + 1) * w * 4];
            let dst = (y * total_w + k * w) * 4;
            pixels[dst..dst + w * 4].copy_from_slice(src);
        }
    }
    Ok(RgbaImage {
        width: (total_w) as u32,
        height: opts.height,
        pixels,
    })
}

/// One vertex as the shader reads it: clip-space position and view-space face normal.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct GpuVertex {
    clip: [f32; 3],
    normal: [f32; 3],
}

/// An orthographic camera in f64.
struct Camera {
    center: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    dir: [f64; 3],
    half_w: f64,
    half_h: f64,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalized(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

/// Faces present, indices in range, coordinates of referenced vertices finite.
fn check_mesh(mesh: &Mesh) -> Result<()> {
    if mesh.faces.is_empty() {
        return Err(Error::invalid_mesh("render", "the mesh has no faces"));
    }
    let n = mesh.positions.len();
    for (fi, f) in mesh.faces.iter().enumerate() {
        for &v in f {
            let Some(p) = mesh.positions.get(v as usize) else {
                return Err(Error::invalid_mesh(
                    "render",
                    format!("face {fi} references vertex {v}, but the mesh has {n} vertices"),
                ));
            };
            if p.iter().any(|c| !c.is_finite()) {
                return Err(Error::invalid_mesh(
                    "render",
                    format!("vertex {v} has a non-finite coordinate"),
                ));
            }
        }
    }
    Ok(())
}

impl Camera {
    /// Looks at `mesh` from `opts.view`, centred on and fitting (with an 8% margin) the extent
    /// of its vertices across the view, so that the object fills the image whatever its
    /// shape.
    fn framing(mesh: &Mesh, opts: &RenderOptions) -> Result<Self> {
        check_mesh(mesh)?;
        let (lo, hi) = mesh.bounding_box();
        let bbox_center = [
            0.5 * (lo[0] + hi[0]),
            0.5 * (lo[1] + hi[1]),
            0.5 * (lo[2] + hi[2]),
        ];
        let (dir, up0) = opts.view.basis();
        let dir = normalized(dir);
        let right = normalized(cross(up0, dir));
        let up = cross(dir, right);
        // Extent across the view of the vertices that faces reference.
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for f in &mesh.faces {
            for &v in f {
                let p = mesh.positions[v as usize];
                let d = [
                    p[0] - bbox_center[0],
                    p[1] - bbox_center[1],
                    p[2] - bbox_center[2],
                ];
                let (x, y) = (dot(d, right), dot(d, up));
                (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
            }
        }
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let center = [
            bbox_center[0] + cx * right[0] + cy * up[0],
            bbox_center[1] + cx * right[1] + cy * up[1],
            bbox_center[2] + cx * right[2] + cy * up[2],
        ];
        let mut hw = 0.5 * (x1 - x0) * 1.08;
        let mut hh = 0.5 * (y1 - y0) * 1.08;
        let fallback = 0.5 * mesh.bbox_diagonal();
        let fallback = if fallback > 0.0 { fallback } else { 1.0 };
        // A mesh seen edge-on (a plane from the side) has no extent along one axis.
        if hw <= 0.0 && hh <= 0.0 {
            (hw, hh) = (fallback, fallback);
        }
        let aspect = opts.width as f64 / opts.height as f64;
        // Widen the tighter axis so that pixels stay square.
        let (half_w, half_h) = if hw > hh * aspect {
            (hw, hw / aspect)
        } else {
            (hh * aspect, hh)
        };
        Ok(Camera {
            center,
            right,
            up,
            dir,
            half_w,
            half_h,
        })
    }

    /// Non-indexed triangles of `mesh` in clip space with their view-space face normals.
    /// Degenerate faces (zero normal) are dropped: they cover no pixel.
    fn vertices(&self, mesh: &Mesh) -> Result<Vec<GpuVertex>> {
        check_mesh(mesh)?;
        let view = |p: [f64; 3]| {
            let d = [
                p[0] - self.center[0],
                p[1] - self.center[1],
                p[2] - self.center[2],
            ];
            [dot(d, self.right), dot(d, self.up), dot(d, self.dir)]
        };
        // Depth range from this mesh's own extent along the view axis.
        let zext = mesh
            .faces
            .par_iter()
            .flat_map_iter(|f| f.iter().map(|&v| view(mesh.positions[v as usize])[2].abs()))
            .reduce(|| 0.0f64, f64::max);
        let zext = if zext > 0.0 { zext * 1.01 } else { 1.0 };
        let verts: Vec<GpuVertex> = mesh
            .faces
            .par_iter()
            .flat_map_iter(|f| {
                let q = f.map(|v| view(mesh.positions[v as usize]));
                let e1 = [q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]];
                let e2 = [q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]];
                let n = cross(e1, e2);
                let len = dot(n, n).sqrt();
                let tri = if len > 0.0 && len.is_finite() {
                    let n = [
                        (n[0] / len) as f32,
                        (n[1] / len) as f32,
                        (n[2] / len) as f32,
                    ];
                    Some(q.map(|p| GpuVertex {
                        clip: [
                            (p[0] / self.half_w) as f32,
                            (p[1] / self.half_h) as f32,
                            (0.5 - 0.5 * p[2] / zext) as f32,
                        ],
                        normal: n,
                    }))
                } else {
                    None
                };
                tri.into_iter().flatten()
            })
            .collect();
        Ok(verts)
    }
}

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// lavapipe caps a storage binding at 128 MiB; vertex buffers are kept under it as well.
const MAX_CHUNK_BYTES: u64 = 128 << 20;

/// Pipeline and render targets for one image size, reused across the panels of a comparison.
struct Renderer<'a> {
    ctx: &'a GpuContext,
    pipeline: wgpu::RenderPipeline,
    /// Multisampled colour target (MSAA only).
    msaa_view: Option<wgpu::TextureView>,
    /// Single-sampled colour target: drawn into, or resolved into, and copied out.
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    width: u32,
    height: u32,
    /// Largest vertex buffer and largest read-back buffer, in bytes.
    chunk_bytes: u64,
}

async fn pop_scope(scope: wgpu::ErrorScopeGuard) -> Option<wgpu::Error> {
    scope.pop().await
}

impl<'a> Renderer<'a> {
    fn new(ctx: &'a GpuContext, opts: &RenderOptions) -> Result<Self> {
        let max = ctx.limits.max_texture_dimension_2d;
        for (name, v) in [("width", opts.width), ("height", opts.height)] {
            if v == 0 || v > max {
                return Err(Error::param(
                    name,
                    format!("must be in 1..={max} on {} (got {v})", ctx.describe()),
                ));
            }
        }
        let device = &ctx.device;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let samples = if opts.msaa { 4 } else { 1 };
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../shaders/render.wgsl").into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("flat shading"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<GpuVertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: COLOR_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let size = wgpu::Extent3d {
            width: opts.width,
            height: opts.height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = texture(
            "color",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let msaa_view = opts.msaa.then(|| {
            texture(
                "color msaa",
                COLOR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth = texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let color_view = color.create_view(&Default::default());
        let depth_view = depth.create_view(&Default::default());
        if let Some(e) = pollster::block_on(pop_scope(validation)) {
            return Err(Error::gpu(format!("render pipeline: {e}")));
        }
        if let Some(e) = pollster::block_on(pop_scope(oom)) {
            return Err(Error::gpu(format!("render targets: {e}")));
        }
        Ok(Renderer {
            ctx,
            pipeline,
            msaa_view,
            color,
            color_view,
            depth_view,
            width: opts.width,
            height: opts.height,
            chunk_bytes: ctx.limits.max_buffer_size.min(MAX_CHUNK_BYTES),
        })
    }

    /// Draws `verts` (a triangle list) on white and reads the image back.
    fn draw(&self, verts: &[GpuVertex]) -> Result<RgbaImage> {
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);

        // Vertex buffers of at most MAX_CHUNK_BYTES, whole triangles each.
        let stride = std::mem::size_of::<GpuVertex>() as u64;
        let per_chunk = ((self.chunk_bytes / (3 * stride)).max(1) * 3) as usize;
        let buffers: Vec<(wgpu::Buffer, u32)> = verts
            .chunks(per_chunk)
            .map(|chunk| {
                let buf = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("render vertices"),
                    size: std::mem::size_of_val(chunk) as u64,
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                queue.write_buffer(&buf, 0, bytemuck::cast_slice(chunk));
                (buf, chunk.len() as u32)
            })
            .collect();

        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let (view, resolve) = match &self.msaa_view {
                Some(m) => (m, Some(&self.color_view)),
                None => (&self.color_view, None),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("flat shading"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            for (buf, n) in &buffers {
                pass.set_vertex_buffer(0, buf.slice(..));
                pass.draw(0..*n, 0..1);
            }
        }
        queue.submit([encoder.finish()]);
        let pixels = self.read_back()?;
        if let Some(e) = pollster::block_on(pop_scope(validation)) {
            return Err(Error::gpu(format!("rendering: {e}")));
        }
        if let Some(e) = pollster::block_on(pop_scope(oom)) {
            return Err(Error::gpu(format!("rendering: {e}")));
        }
        Ok(RgbaImage {
            width: self.width,
            height: self.height,
            pixels,
        })
    }

    /// Copies the colour target out, in bands of rows when the padded image is larger than a
    /// buffer may be. Rows are padded to `COPY_BYTES_PER_ROW_ALIGNMENT` on the GPU side and
    /// unpadded here.
    fn read_back(&self) -> Result<Vec<u8>> {
        let device = &self.ctx.device;
        let row = self.width as u64 * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64;
        let padded = row.div_ceil(align) * align;
        let band_rows = (self.chunk_bytes / padded).clamp(1, self.height as u64) as u32;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render read-back"),
            size: padded * band_rows as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut out = Vec::with_capacity((row * self.height as u64) as usize);
        let mut y0 = 0u32;
        while y0 < self.height {
            let rows = band_rows.min(self.height - y0);
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &self.color,
                    mip_level: 0,
                    origin: wgpu::Origin3d { x: 0, y: y0, z: 0 },
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &staging,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded as u32),
                        rows_per_image: Some(rows),
                    },
                },
                wgpu::Extent3d {
                    width: self.width,
                    height: rows,
                    depth_or_array_layers: 1,
                },
            );
            self.ctx.queue.submit([encoder.finish()]);
            let len = padded * rows as u64;
            let slice = staging.slice(..len);
            let (tx, rx) = std::sync::mpsc::channel();
            slice.map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
            device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| Error::gpu(format!("waiting for the render: {e}")))?;
            rx.recv()
                .map_err(|_| Error::gpu("read-back callback never ran"))?
                .map_err(|e| Error::gpu(format!("mapping the read-back buffer: {e}")))?;
            {
                let data = slice
                    .get_mapped_range()
                    .map_err(|e| Error::gpu(format!("reading the read-back buffer: {e}")))?;
                for r in 0..rows as usize {
                    let start = r * padded as usize;
                    out.extend_from_slice(&data[start..start + row as usize]);
                }
            }
            staging.unmap();
            y0 += rows;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Splitting the vertices over many buffers and reading back in bands of a few rows
    /// give the same image as one buffer and one read-back.
    #[test]
    fn chunked_drawing_and_banded_read_back_agree() {
        let Some(ctx) = crate::gpu::context::context_for_tests(
            "render::tests::chunked_drawing_and_banded_read_back_agree",
        ) else {
            return;
        };
        let n = 12u32;
        let mut positions = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
                positions.push([x, y, 0.2 * (6.0 * x).sin() * (5.0 * y).cos()]);
            }
        }
        let id = |i: u32, j: u32| i * (n + 1) + j;
        let mut faces = Vec::new();
        for i in 0..n {
            for j in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let mesh = Mesh::new(positions, faces);
        let opts = RenderOptions {
            width: 70,
            height: 53,
            ..Default::default()
        };
        let cam = Camera::framing(&mesh, &opts).unwrap();
        let verts = cam.vertices(&mesh).unwrap();
        let mut r = Renderer::new(&ctx, &opts).unwrap();
        let whole = r.draw(&verts).unwrap();
        // A row of 70 pixels is 280 bytes, padded to 512 for the copy. 1,600 bytes: 7
        // triangles (216 bytes each) per vertex buffer and 3 rows per read-back band; 600
        // bytes: 2 triangles per buffer, 1 row per band.
        r.chunk_bytes = 1600;
        let banded = r.draw(&verts).unwrap();
        r.chunk_bytes = 600;
        let chunked = r.draw(&verts).unwrap();
        assert_eq!(whole, banded);
        assert_eq!(whole, chunked);
        assert!(whole.pixels.chunks_exact(4).any(|p| p[0] < 250));
    }

    #[test]
    fn view_parsing() {
        assert_eq!("Front".parse::<View>().unwrap(), View::Front);
        assert_eq!(
            "30, -20".parse::<View>().unwrap(),
            View::Angles {
                azimuth_deg: 30.0,
                elevation_deg: -20.0
            }
        );
        assert!("sideways".parse::<View>().is_err());
        assert!("0,91".parse::<View>().is_err());
    }

    #[test]
    fn view_bases_are_orthonormal() {
        for v in [
            View::Front,
            View::Back,
            View::Left,
            View::Right,
            View::Top,
            View::Bottom,
            View::Iso,
            View::Angles {
                azimuth_deg: 10.0,
                elevation_deg: 90.0,
            },
            View::Angles {
                azimuth_deg: -70.0,
                elevation_deg: -90.0,
            },
        ] {
            let (d, u) = v.basis();
            let r = cross(u, d);
            assert!((dot(d, d) - 1.0).abs() < 1e-12, "{v:?}");
            assert!(dot(r, r) > 0.5, "{v:?}: up parallel to the view direction");
        }
        // Named views agree with their angles.
        let (d, _) = View::Right.basis();
        let (a, _) = View::Angles {
            azimuth_deg: 90.0,
            elevation_deg: 0.0,
        }
        .basis();
        assert!((dot(d, a) - 1.0).abs() < 1e-12);
    }
}
