// One Laplacian pass on the CSR one-ring: dst_i = src_i - factor * delta_i(src), where
// delta_i = src_i - mean of the ring. factor = lambda shrinks, factor = -mu inflates.
// Mirrors geometry::taubin::laplacian_pass. Positions are vec4 (w unused) for aligned loads.

struct Pass {
    factor: f32,
    count: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<storage, read> offsets: array<u32>;
@group(0) @binding(1) var<storage, read> neighbors: array<u32>;
@group(0) @binding(2) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;
@group(1) @binding(0) var<uniform> pass_params: Pass;

@compute @workgroup_size(256)
fn laplacian_pass(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    // 2D dispatch so more than 65535 workgroups fit.
    let i = gid.x + gid.y * nwg.x * 256u;
    if (i >= pass_params.count) {
        return;
    }
    let p = src[i].xyz;
    let begin = offsets[i];
    let end = offsets[i + 1u];
    if (end == begin) {
        dst[i] = vec4<f32>(p, 0.0);
        return;
    }
    var sum = vec3<f32>(0.0);
    for (var k = begin; k < end; k = k + 1u) {
        sum = sum + src[neighbors[k]].xyz;
    }
    let delta = p - sum / f32(end - begin);
    dst[i] = vec4<f32>(p - pass_params.factor * delta, 0.0);
}
