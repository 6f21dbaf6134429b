// Per-vertex collision of B against A's sampled SDF: move the vertex by B's placement, look up
// phi and the VFF in A's grid (trilinear, or the study's inverse-distance weights), flag phi < 0
// and write the penalty force F = -k * phi * VFF. A workgroup reduction sums the forces, the
// moments p x F and B's moved box, one partial per workgroup. Mirrors geometry::collide::sdf.
// Two entry points: the grid in storage buffers (collide_buffer) or in 3D textures
// (collide_texture).

struct Params {
    // Affine map local -> world: columns of the 3x3 part and the translation.
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    t: vec4<f32>,
    origin: vec3<f32>,
    spacing: f32,
    dims: vec3<u32>,
    count: u32,
    k: f32,
    // 0 = trilinear, 1 = inverse distance
    interp: u32,
    // 1 / spacing: cells are located by a product, as geometry::grid::CellLookup does.
    inv_spacing: f32,
    _pad1: u32,
}

struct Partial {
    force: vec4<f32>,   // xyz sum of F, w number of inside vertices
    moment: vec4<f32>,  // xyz sum of p x F
    bmin: vec4<f32>,
    bmax: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> verts: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> per_vertex: array<vec4<f32>>;   // xyz F, w phi (or 1e30 outside the grid)
@group(0) @binding(3) var<storage, read_write> partials: array<Partial>;
@group(0) @binding(4) var<storage, read> phi_buf: array<f32>;
@group(0) @binding(5) var<storage, read> vx_buf: array<f32>;
@group(0) @binding(6) var<storage, read> vy_buf: array<f32>;
@group(0) @binding(7) var<storage, read> vz_buf: array<f32>;
@group(0) @binding(8) var phi_tex: texture_3d<f32>;
@group(0) @binding(9) var vff_tex: texture_3d<f32>;

const WG: u32 = 256u;
var<workgroup> s_force: array<vec4<f32>, 256>;
var<workgroup> s_moment: array<vec3<f32>, 256>;
var<workgroup> s_min: array<vec3<f32>, 256>;
var<workgroup> s_max: array<vec3<f32>, 256>;

struct Cell {
    ok: bool,
    base: vec3<u32>,
    // The fractions within the cell.
    f: vec3<f32>,
    // Inverse-distance weights (interp 1 only).
    w: array<f32, 8>,
}

// Corner order: bit 2 = +x, bit 1 = +y, bit 0 = +z, as geometry::grid::CellLookup::corners.
fn locate(p: vec3<f32>) -> Cell {
    var c: Cell;
    let g = (p - params.origin) * params.inv_spacing;
    let mx = vec3<f32>(params.dims - vec3<u32>(1u));
    c.ok = all(g >= vec3<f32>(0.0)) && all(g <= mx);
    if (!c.ok) { return c; }
    let cell = max(min(floor(g), mx - vec3<f32>(1.0)), vec3<f32>(0.0));
    c.base = vec3<u32>(cell);
    let f = g - cell;
    c.f = f;
    if (params.interp == 1u) {
        var sum = 0.0;
        var exact = 8u;
        for (var k = 0u; k < 8u; k = k + 1u) {
            let corner = vec3<f32>(f32((k >> 2u) & 1u), f32((k >> 1u) & 1u), f32(k & 1u));
            let d = length((f - corner) * params.spacing);
            if (d == 0.0) { exact = k; }
            c.w[k] = select(0.0, 1.0 / d, d > 0.0);
            sum = sum + c.w[k];
        }
        for (var k = 0u; k < 8u; k = k + 1u) {
            if (exact < 8u) { c.w[k] = select(0.0, 1.0, k == exact); } else { c.w[k] = c.w[k] / sum; }
        }
    }
    return c;
}

// a + (b − a)·t, the CPU's lerp (WGSL's mix is a·(1 − t) + b·t, other roundings).
fn lerp(a: f32, b: f32, t: f32) -> f32 { return a + (b - a) * t; }
fn lerpv(a: vec3<f32>, b: vec3<f32>, t: f32) -> vec3<f32> { return a + (b - a) * t; }

// Trilinear as geometry::grid::CellLookup::lerp: seven lerps, z first, then y, then x.
fn lerp7(v: array<f32, 8>, f: vec3<f32>) -> f32 {
    let c00 = lerp(v[0], v[1], f.z);
    let c01 = lerp(v[2], v[3], f.z);
    let c10 = lerp(v[4], v[5], f.z);
    let c11 = lerp(v[6], v[7], f.z);
    return lerp(lerp(c00, c01, f.y), lerp(c10, c11, f.y), f.x);
}

fn lerp7v(v: array<vec3<f32>, 8>, f: vec3<f32>) -> vec3<f32> {
    let c00 = lerpv(v[0], v[1], f.z);
    let c01 = lerpv(v[2], v[3], f.z);
    let c10 = lerpv(v[4], v[5], f.z);
    let c11 = lerpv(v[6], v[7], f.z);
    return lerpv(lerpv(c00, c01, f.y), lerpv(c10, c11, f.y), f.x);
}

// The corners' values blended by the cell's rule.
fn blend(c: Cell, v: array<f32, 8>) -> f32 {
    if (params.interp == 0u) { return lerp7(v, c.f); }
    let w = c.w;
    // In order, as geometry::baseline::idw::weighted_sum adds them.
    return v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3] + v[4] * w[4] + v[5] * w[5] + v[6] * w[6] + v[7] * w[7];
}

fn blend_v(c: Cell, v: array<vec3<f32>, 8>) -> vec3<f32> {
    if (params.interp == 0u) { return lerp7v(v, c.f); }
    let w = c.w;
    // In order, as geometry::baseline::idw::weighted_sum adds them.
    return v[0] * w[0] + v[1] * w[1] + v[2] * w[2] + v[3] * w[3] + v[4] * w[4] + v[5] * w[5] + v[6] * w[6] + v[7] * w[7];
}

fn corner(c: Cell, k: u32) -> vec3<u32> {
    return c.base + vec3<u32>((k >> 2u) & 1u, (k >> 1u) & 1u, k & 1u);
}

fn linear(ijk: vec3<u32>) -> u32 {
    return (ijk.x * params.dims.y + ijk.y) * params.dims.z + ijk.z;
}

fn world(i: u32) -> vec3<f32> {
    let p = verts[i].xyz;
    return params.c0.xyz * p.x + params.c1.xyz * p.y + params.c2.xyz * p.z + params.t.xyz;
}

// Writes the vertex's result and its contribution to the workgroup's shared slots.
fn finish(lid: u32, live: bool, i: u32, p: vec3<f32>, ok: bool, phi: f32, v: vec3<f32>) {
    var f = vec3<f32>(0.0);
    var inside = 0.0;
    if (live && ok && phi < 0.0) {
        f = -params.k * phi * v;
        inside = 1.0;
    }
    if (live) {
        per_vertex[i] = vec4<f32>(f, select(1e30, phi, ok));
    }
    s_force[lid] = vec4<f32>(f, inside);
    s_moment[lid] = cross(p, f);
    s_min[lid] = select(vec3<f32>(3.4e38), p, live);
    s_max[lid] = select(vec3<f32>(-3.4e38), p, live);
}

fn reduce(lid: u32, group: u32) {
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s >> 1u) {
        if (lid < s) {
            s_force[lid] = s_force[lid] + s_force[lid + s];
            s_moment[lid] = s_moment[lid] + s_moment[lid + s];
            s_min[lid] = min(s_min[lid], s_min[lid + s]);
            s_max[lid] = max(s_max[lid], s_max[lid + s]);
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        partials[group] = Partial(s_force[0], vec4<f32>(s_moment[0], 0.0), vec4<f32>(s_min[0], 0.0), vec4<f32>(s_max[0], 0.0));
    }
}

// What both entry points start from: the vertex, whether it exists, where it moved, its cell.
struct Start {
    i: u32,
    live: bool,
    p: vec3<f32>,
    c: Cell,
}

fn start(gid: vec3<u32>, nwg: vec3<u32>) -> Start {
    var s: Start;
    s.i = gid.x + gid.y * nwg.x * WG;
    s.live = s.i < params.count;
    s.p = vec3<f32>(0.0);
    s.c.ok = false;
    if (s.live) {
        s.p = world(s.i);
        s.c = locate(s.p);
    }
    return s;
}

@compute @workgroup_size(256)
fn collide_buffer(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32,
                  @builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = start(gid, nwg);
    var phi = 0.0;
    var v = vec3<f32>(0.0);
    if (s.c.ok) {
        var vals: array<f32, 8>;
        for (var k = 0u; k < 8u; k = k + 1u) { vals[k] = phi_buf[linear(corner(s.c, k))]; }
        phi = blend(s.c, vals);
        if (phi < 0.0) {
            var vecs: array<vec3<f32>, 8>;
            for (var k = 0u; k < 8u; k = k + 1u) {
                let l = linear(corner(s.c, k));
                vecs[k] = vec3<f32>(vx_buf[l], vy_buf[l], vz_buf[l]);
            }
            v = blend_v(s.c, vecs);
        }
    }
    finish(lid, s.live, s.i, s.p, s.c.ok, phi, v);
    reduce(lid, wid.x + wid.y * nwg.x);
}

// Texel (x, y, z) = grid (k, j, i): the texture's x runs along the grid's fastest axis.
fn texel(c: Cell, k: u32) -> vec3<i32> {
    let g = corner(c, k);
    return vec3<i32>(i32(g.z), i32(g.y), i32(g.x));
}

@compute @workgroup_size(256)
fn collide_texture(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) lid: u32,
                   @builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = start(gid, nwg);
    var phi = 0.0;
    var v = vec3<f32>(0.0);
    if (s.c.ok) {
        var vals: array<f32, 8>;
        for (var k = 0u; k < 8u; k = k + 1u) { vals[k] = textureLoad(phi_tex, texel(s.c, k), 0).x; }
        phi = blend(s.c, vals);
        if (phi < 0.0) {
            var vecs: array<vec3<f32>, 8>;
            for (var k = 0u; k < 8u; k = k + 1u) { vecs[k] = textureLoad(vff_tex, texel(s.c, k), 0).xyz; }
            v = blend_v(s.c, vecs);
        }
    }
    finish(lid, s.live, s.i, s.p, s.c.ok, phi, v);
    reduce(lid, wid.x + wid.y * nwg.x);
}
