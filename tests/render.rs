//! Headless rendering through wgpu (lavapipe on CI): shading, orientation, comparisons and
//! PNG output. Every test skips loudly without an adapter (fails with
//! TVDENOISE_REQUIRE_GPU=1).

use std::collections::HashMap;

use tvdenoise::gpu::context::context_for_tests;
use tvdenoise::render::{render_compare, render_mesh, RenderOptions, RgbaImage, View};
use tvdenoise::{Error, Mesh};

/// The 12-triangle cube [-1, 1]³, counter-clockwise seen from outside.
fn cube() -> Mesh {
    let p = |i: u32| {
        [
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        ]
    };
    let positions = (0..8).map(p).collect();
    let quads = [
        [0, 2, 3, 1], // z = -1
        [4, 5, 7, 6], // z = +1
        [0, 1, 5, 4], // y = -1
        [2, 6, 7, 3], // y = +1
        [0, 4, 6, 2], // x = -1
        [1, 3, 7, 5], // x = +1
    ];
    let faces = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Mesh::new(positions, faces)
}

const WHITE: [u8; 4] = [255, 255, 255, 255];

/// Distinct colours covering at least `min_share` of the pixels, background excluded.
fn main_shades(img: &RgbaImage, min_share: f64) -> Vec<[u8; 4]> {
    let mut count: HashMap<[u8; 4], usize> = HashMap::new();
    for px in img.pixels.chunks_exact(4) {
        *count.entry([px[0], px[1], px[2], px[3]]).or_default() += 1;
    }
    let total = (img.width * img.height) as f64;
    let mut shades: Vec<_> = count
        .into_iter()
        .filter(|&(c, n)| c != WHITE && n as f64 >= min_share * total)
        .map(|(c, _)| c)
        .collect();
    shades.sort();
    shades
}

fn background_share(img: &RgbaImage) -> f64 {
    let white = img.pixels.chunks_exact(4).filter(|p| *p == WHITE).count();
    white as f64 / (img.width * img.height) as f64
}

/// Non-background pixels in the left/right and top/bottom halves.
fn halves(img: &RgbaImage) -> ([usize; 2], [usize; 2]) {
    let (mut lr, mut tb) = ([0; 2], [0; 2]);
    for y in 0..img.height {
        for x in 0..img.width {
            if img.pixel(x, y) != Some(WHITE) {
                lr[(2 * x >= img.width) as usize] += 1;
                tb[(2 * y >= img.height) as usize] += 1;
            }
        }
    }
    (lr, tb)
}

/// Vulkan loaders want a private runtime directory; set one once if the environment has none.
fn xdg() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        let dir = std::env::temp_dir().join(format!("tvdenoise-xdg-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        std::env::set_var("XDG_RUNTIME_DIR", dir);
    });
}

fn small(view: View) -> RenderOptions {
    RenderOptions {
        width: 256,
        height: 200,
        view,
        msaa: true,
    }
}

#[test]
fn cube_shows_three_lit_sides_on_white() {
    xdg();
    let Some(ctx) = context_for_tests("cube_shows_three_lit_sides_on_white") else {
        return;
    };
    let img = render_mesh(&ctx, &cube(), &small(View::Iso)).unwrap();
    assert_eq!((img.width, img.height), (256, 200));
    assert_eq!(img.pixels.len(), 256 * 200 * 4);
    let bg = background_share(&img);
    assert!(bg > 0.2 && bg < 0.9, "background share {bg}");
    // Corners are background (the cube is framed with a margin).
    assert_eq!(img.pixel(0, 0), Some(WHITE));
    assert_eq!(img.pixel(255, 199), Some(WHITE));
    let shades = main_shades(&img, 0.02);
    assert_eq!(
        shades.len(),
        3,
        "three visible sides, three shades: {shades:?}"
    );
    for s in &shades {
        assert!(s[0] > 40 && s[0] < 235, "grey, not black or white: {s:?}");
    }
    let path = std::env::temp_dir().join("tvdenoise-test-cube-iso.png");
    img.save_png(&path, true).unwrap();
}

#[test]
fn front_view_of_a_cube_is_one_shade() {
    xdg();
    let Some(ctx) = context_for_tests("front_view_of_a_cube_is_one_shade") else {
        return;
    };
    let opts = RenderOptions {
        msaa: false,
        ..small(View::Front)
    };
    let img = render_mesh(&ctx, &cube(), &opts).unwrap();
    let shades = main_shades(&img, 0.001);
    assert_eq!(shades.len(), 1, "{shades:?}");
}

#[test]
fn image_is_upright_and_not_mirrored() {
    xdg();
    let Some(ctx) = context_for_tests("image_is_upright_and_not_mirrored") else {
        return;
    };
    // A big square in the upper right (x > 0, y > 0) and a tiny triangle at the far lower
    // left; seen from the front (+Z), the square must land in the upper right of the image.
    let m = Mesh::new(
        vec![
            [0.1, 0.1, 0.0],
            [1.0, 0.1, 0.0],
            [1.0, 1.0, 0.0],
            [0.1, 1.0, 0.0],
            [-1.0, -1.0, 0.0],
            [-0.99, -1.0, 0.0],
            [-1.0, -0.99, 0.0],
        ],
        vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]],
    );
    let img = render_mesh(&ctx, &m, &small(View::Front)).unwrap();
    let (lr, tb) = halves(&img);
    assert!(lr[1] > 20 * lr[0].max(1), "left/right {lr:?}");
    assert!(tb[0] > 20 * tb[1].max(1), "top/bottom {tb:?}");
    // Seen from the back the square is on the left, still on top, and lit (two-sided).
    let img = render_mesh(&ctx, &m, &small(View::Back)).unwrap();
    let (lr, tb) = halves(&img);
    assert!(lr[0] > 20 * lr[1].max(1), "back: left/right {lr:?}");
    assert!(tb[0] > 20 * tb[1].max(1), "back: top/bottom {tb:?}");
}

#[test]
fn compare_places_panels_side_by_side_with_one_camera() {
    xdg();
    let Some(ctx) = context_for_tests("compare_places_panels_side_by_side_with_one_camera") else {
        return;
    };
    let a = cube();
    let mut b = cube();
    for p in &mut b.positions {
        *p = p.map(|c| 0.5 * c);
    }
    let opts = small(View::Iso);
    let single = render_mesh(&ctx, &a, &opts).unwrap();
    let two = render_compare(&ctx, &[("a", &a), ("b", &b)], &opts).unwrap();
    assert_eq!((two.width, two.height), (2 * opts.width, opts.height));
    let three = render_compare(&ctx, &[("a", &a), ("b", &b), ("a", &a)], &opts).unwrap();
    assert_eq!((three.width, three.height), (3 * opts.width, opts.height));
    // Panel 1 is the single render; panel 2, the half-size cube under the same camera,
    // covers about a quarter of the pixels.
    let panel = |img: &RgbaImage, k: u32| {
        let mut p = Vec::new();
        for y in 0..img.height {
            let s = ((y * img.width + k * opts.width) * 4) as usize;
            p.extend_from_slice(&img.pixels[s..s + (opts.width * 4) as usize]);
        }
        RgbaImage {
            width: opts.width,
            height: opts.height,
            pixels: p,
        }
    };
    assert_eq!(panel(&three, 0), single);
    assert_eq!(panel(&three, 2), single);
    let cover = |img: &RgbaImage| 1.0 - background_share(img);
    let ratio = cover(&panel(&two, 1)) / cover(&single);
    assert!((ratio - 0.25).abs() < 0.03, "coverage ratio {ratio}");
    three
        .save_png(
            &std::env::temp_dir().join("tvdenoise-test-compare.png"),
            true,
        )
        .unwrap();
}

#[test]
fn png_is_written_atomically_and_not_overwritten() {
    xdg();
    let Some(ctx) = context_for_tests("png_is_written_atomically_and_not_overwritten") else {
        return;
    };
    let img = render_mesh(&ctx, &cube(), &small(View::Iso)).unwrap();
    let dir = std::env::temp_dir().join(format!("tvdenoise-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("out.png");
    let _ = std::fs::remove_file(&path);
    img.save_png(&path, false).unwrap();
    let e = img.save_png(&path, false).unwrap_err();
    assert!(matches!(e, Error::OutputRefused { .. }), "{e}");
    img.save_png(&path, true).unwrap();
    // Decodes back to the same pixels, and no temporary file is left behind.
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (img.width, img.height));
    assert_eq!(&buf[..info.buffer_size()], &img.pixels[..]);
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
    assert_eq!(names.len(), 1, "{names:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_sizes_and_meshes_are_refused() {
    xdg();
    let Some(ctx) = context_for_tests("bad_sizes_and_meshes_are_refused") else {
        return;
    };
    let bad = RenderOptions {
        width: 0,
        ..Default::default()
    };
    assert!(matches!(
        render_mesh(&ctx, &cube(), &bad),
        Err(Error::InvalidParameter { .. })
    ));
    let huge = RenderOptions {
        width: ctx.limits.max_texture_dimension_2d + 1,
        ..Default::default()
    };
    assert!(render_mesh(&ctx, &cube(), &huge).is_err());
    let empty = Mesh::new(vec![], vec![]);
    assert!(render_mesh(&ctx, &empty, &RenderOptions::default()).is_err());
    let mut nan = cube();
    nan.positions[2][1] = f64::NAN;
    assert!(render_mesh(&ctx, &nan, &RenderOptions::default()).is_err());
    assert!(render_compare(&ctx, &[], &RenderOptions::default()).is_err());
}

/// An image wider than 64 pixels whose row is not a multiple of 256 bytes, and an odd
/// height: checks that the padded read-back is unpadded correctly (a shear would move the
/// cube off-centre row by row).
#[test]
fn odd_sizes_read_back_without_shear() {
    xdg();
    let Some(ctx) = context_for_tests("odd_sizes_read_back_without_shear") else {
        return;
    };
    let opts = RenderOptions {
        width: 203,
        height: 157,
        view: View::Front,
        msaa: false,
    };
    let img = render_mesh(&ctx, &cube(), &opts).unwrap();
    // The front face is a centred square: each covered row starts and ends at the same
    // columns, symmetric about the centre.
    let mut spans = Vec::new();
    for y in 0..img.height {
        let xs: Vec<u32> = (0..img.width)
            .filter(|&x| img.pixel(x, y) != Some(WHITE))
            .collect();
        if let (Some(&a), Some(&b)) = (xs.first(), xs.last()) {
            spans.push((a, b));
        }
    }
    assert!(spans.len() > 50);
    assert!(spans.iter().all(|&s| s == spans[0]), "{spans:?}");
    let (a, b) = spans[0];
    assert!(
        (a as i64 + b as i64 - (img.width as i64 - 1)).abs() <= 1,
        "{a}..{b}"
    );
}
