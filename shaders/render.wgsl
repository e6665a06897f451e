// Flat-shaded preview of a triangle mesh (src/render.rs).
//
// The camera is applied on the CPU in f64: each vertex arrives in clip space already, with its
// face's unit normal in view space (x right, y up, z towards the viewer). Triangles are not
// indexed, so the three corners of a face carry the same normal and the shading is flat.

struct VertexIn {
    @location(0) clip: vec3<f32>,
    @location(1) normal: vec3<f32>,
};

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) @interpolate(flat) normal: vec3<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.position = vec4<f32>(v.clip, 1.0);
    out.normal = v.normal;
    return out;
}

// Light grey surface; a directional light from the upper left, slightly in front of the
// viewer, plus ambient.
const BASE: vec3<f32> = vec3<f32>(0.85, 0.85, 0.87);
const LIGHT: vec3<f32> = vec3<f32>(-0.35, 0.55, 0.76);
const AMBIENT: f32 = 0.30;

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    // Two-sided: a face seen from behind (orthographic view, so normal.z < 0) is lit as if
    // it faced the viewer.
    var n = normalize(in.normal);
    if (n.z < 0.0) {
        n = -n;
    }
    let diffuse = max(dot(n, normalize(LIGHT)), 0.0);
    let shade = BASE * (AMBIENT + (1.0 - AMBIENT) * diffuse);
    return vec4<f32>(shade, 1.0);
}
