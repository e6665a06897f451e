//! Backend choice: `gpu` runs on whatever adapter exists, `auto` takes only a real GPU.

use tvdenoise::denoise::{run, Backend, DenoiseOptions, Problem};
use tvdenoise::generate;
use tvdenoise::gpu::context::context_for_tests;

#[test]
fn auto_prefers_a_real_gpu_and_says_why_not() {
    let Some(ctx) = context_for_tests("auto_prefers_a_real_gpu_and_says_why_not") else {
        return;
    };
    let mesh = generate::cube(4);
    let problem = Problem::new(&mesh, "cube").unwrap();
    let opts = DenoiseOptions {
        backend: Backend::Auto,
        max_iterations: 3,
        ..Default::default()
    };
    let out = run(&problem, &opts, Some(&ctx), &mut |_| {}).unwrap();
    if ctx.is_software() {
        assert!(
            out.report.backend.starts_with("cpu (auto:"),
            "{}",
            out.report.backend
        );
        assert!(out.report.backend.contains("software"));
    } else {
        assert!(
            out.report.backend.starts_with("gpu:"),
            "{}",
            out.report.backend
        );
    }
    let opts = DenoiseOptions {
        backend: Backend::Gpu,
        max_iterations: 3,
        ..Default::default()
    };
    let out = run(&problem, &opts, Some(&ctx), &mut |_| {}).unwrap();
    assert!(
        out.report.backend.starts_with("gpu:"),
        "{}",
        out.report.backend
    );
}
