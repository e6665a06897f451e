//! Every WGSL file in `shaders/` parses and validates with naga (no device needed), and the
//! binding table `tvdenoise::gpu::kernels::KERNELS` agrees with the WGSL: same files and
//! entry points, the kernel files declare no bindings of their own (they are generated from
//! the table), the generated declarations have the slots, names and access modes that the
//! host binds (`kernels::slots`), unsplit and with every array binding split into windows —
//! which also proves that no kernel indexes a binding directly instead of through its
//! `x_at` / `x_put` accessors — and the shared structs have the sizes of their Rust twins in
//! `src/gpu/layout.rs`.

use std::path::Path;
use tvdenoise::gpu::kernels::{compose, slots, Access, KERNELS};
use tvdenoise::gpu::layout::{Params, Reduce, Steer};

fn validate(name: &str, source: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}: parse error:\n{}", e.emit_to_string(source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{name}: validation error:\n{}", e.emit_to_string(source)));
    module
}

#[test]
fn every_shader_file_validates() {
    let dir = Path::new("shaders");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("shaders/ exists")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .collect();
    files.sort();
    assert!(!files.is_empty());
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let text = std::fs::read_to_string(path).unwrap();
        // Kernel files are compiled with common.wgsl in front; every other file (common.wgsl
        // itself, render.wgsl) stands alone.
        let source = if let Some(k) = KERNELS.iter().find(|k| k.file == name) {
            assert_eq!(
                text, k.source,
                "{name}: embedded source differs from the file"
            );
            compose(k, &[], 256)
        } else {
            assert!(
                name == "common.wgsl" || name == "render.wgsl",
                "{name} is neither in the binding table (src/gpu/kernels.rs) nor a known standalone shader"
            );
            text
        };
        validate(&name, &source);
        eprintln!("validated {name}");
    }
}

#[test]
fn binding_table_matches_the_wgsl() {
    for k in KERNELS {
        // The embedded source is the file on disk.
        let on_disk = std::fs::read_to_string(Path::new("shaders").join(k.file))
            .unwrap_or_else(|e| panic!("{}: {e}", k.file));
        assert_eq!(
            on_disk, k.source,
            "{}: embedded source differs from the file",
            k.file
        );
        assert!(
            !k.source.contains("@binding") && !k.source.contains("@group"),
            "{}: bindings are generated from the table, not declared in the file",
            k.file
        );
        // Unsplit, every array binding in 3 windows, and a mix (2 windows for every other).
        let n = k.bindings.len();
        let layouts: [Vec<u32>; 3] = [
            vec![1; n],
            vec![3; n],
            (0..n as u32).map(|i| 1 + i % 2).collect(),
        ];
        for chunks in &layouts {
            let label = format!("{} with windows {chunks:?}", k.file);
            let module = validate(&label, &compose(k, chunks, 1 << 12));
            let entries: Vec<_> = module
                .entry_points
                .iter()
                .map(|e| e.name.as_str())
                .collect();
            assert_eq!(entries, vec![k.entry], "{label}: entry points");
            let mut declared: Vec<(u32, String, Access)> = module
                .global_variables
                .iter()
                .filter_map(|(_, g)| {
                    let b = g.binding.as_ref()?;
                    assert_eq!(b.group, 0, "{label}: only group 0 is used");
                    let access = match g.space {
                        naga::AddressSpace::Uniform => Access::Uniform,
                        naga::AddressSpace::Storage { access } => {
                            if access.contains(naga::StorageAccess::STORE) {
                                Access::ReadWrite
                            } else {
                                Access::Read
                            }
                        }
                        other => panic!("{label}: unexpected address space {other:?}"),
                    };
                    Some((b.binding, g.name.clone().unwrap_or_default(), access))
                })
                .collect();
            declared.sort_by_key(|d| d.0);
            let table: Vec<(u32, String, Access)> = slots(k, chunks)
                .into_iter()
                .enumerate()
                .map(|(i, d)| (i as u32, d.name, k.bindings[d.binding].access))
                .collect();
            assert_eq!(declared, table, "{label}: WGSL bindings vs the table");
        }
    }
}

#[test]
fn shared_structs_match_their_rust_twins() {
    let module = validate("common.wgsl", tvdenoise::gpu::kernels::COMMON);
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let size_of = |name: &str| {
        let (h, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("struct {name} not in common.wgsl"));
        layouter[h].size as usize
    };
    assert_eq!(size_of("Params"), std::mem::size_of::<Params>());
    assert_eq!(size_of("Reduce"), std::mem::size_of::<Reduce>());
    assert_eq!(size_of("Steer"), std::mem::size_of::<Steer>());
}

#[test]
fn the_vertex_trust_angle_matches_its_rust_twin() {
    let common = std::fs::read_to_string("shaders/common.wgsl").expect("common.wgsl");
    let line = common
        .lines()
        .find(|l| l.starts_with("const TRUST_ANGLE: f32 = "))
        .expect("TRUST_ANGLE in common.wgsl");
    let value: f64 = line
        .trim_start_matches("const TRUST_ANGLE: f32 = ")
        .trim_end_matches(';')
        .parse()
        .expect("a number");
    let rust = tvdenoise::vertex_update::TRUST_ANGLE_DEG.to_radians();
    assert!((value - rust).abs() < 1e-7, "wgsl {value} rust {rust}");
}
