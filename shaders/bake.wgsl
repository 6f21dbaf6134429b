// Whole-grid exact signed distance and vector force field, one invocation per sample; and the
// same at given points with the closest triangle (`query`, the per-point records).
// Mirrors geometry::grid::bake: the closest point on the BVH (nearer child first, boxes pruned
// against the best squared distance plus the rounding slack, Ericson's point-triangle test),
// then the sign by watertight parity rays along the shortest ways out of the box with a
// majority vote (closed meshes) or by the winding number w > 1/2, summed exactly where the
// hierarchical value's certified error bound does not exclude 1/2 (open meshes).
//
// The constants shared with the CPU (SLACK_*, RAY_DIRECTIONS, SOLID_ANGLE_ROUNDING, ATAN_ERROR,
// STACK, F32_*) are not
// written here: compute::shaders::bake prepends them, generated from the Rust definitions.
//
// Where the GPU can differ from the CPU, and why (tests hold the signs equal on the shared
// meshes and on samples on the edges, vertices and face planes of a cube and an icosahedron):
// - WGSL has no f64. Where an edge function of the watertight test is exactly zero in f32, the
//   CPU recomputes the three in f64 (exact for products of f32 values); here each is recomputed
//   as a difference of products with fma (Kahan's algorithm, whose sign is exact when fma is
//   fused, as on current GPUs and on llvmpipe with FMA; unfused it falls back to plain f32).
//   The hit parameter t is then summed in f32, so a ray origin within rounding of a triangle's
//   plane may see that triangle differently; such a sample lies within rounding of the surface.
// - WGSL's division and sqrt are not correctly rounded (2.5 ulp in Vulkan), so distances can
//   differ in the last bits and two exit distances that tie within that can order the rays
//   differently; on a closed mesh every ray has the same parity.
// - The exact winding sum is taken in f32 (the CPU's refinement in f64), and the near field uses
//   WGSL's atan2 (the CPU's a polynomial), budgeted ATAN_ERROR in the bound; where the bound
//   excludes 1/2 both sides have the exact sum's sign. The CPU carries w from sample to sample
//   (geometry::sign::walk) where the GPU evaluates each: the same certified rule.

struct Node {
    min: vec3<f32>,
    prim_count: u32,
    max: vec3<f32>,
    first_index: u32,
}

struct Params {
    origin: vec3<f32>,
    spacing: f32,
    dims: vec3<u32>,
    // 0 = parity, 1 = winding
    sign_mode: u32,
    first_row: u32,   // slab start, in rows of nz samples: row = i * ny + j
    sample_count: u32,
    with_vff: u32,
    _pad: u32,
    box_min: vec3<f32>,
    extent: f32,      // largest |coordinate| of the mesh: the scale of the pruning's slack
    box_max: vec3<f32>,
    _pad2: f32,
}

@group(0) @binding(0) var<storage, read> nodes: array<Node>;
@group(0) @binding(1) var<storage, read> tris: array<vec4<f32>>;       // 3 per triangle, leaf order
@group(0) @binding(2) var<storage, read> wind: array<vec4<f32>>;       // 5 per node: (N, far2), (centre, 0), M's columns
@group(0) @binding(3) var<uniform> params: Params;
@group(0) @binding(4) var<storage, read_write> values: array<f32>;
@group(0) @binding(5) var<storage, read_write> vff: array<vec4<f32>>;


fn box_d2(p: vec3<f32>, mn: vec3<f32>, mx: vec3<f32>) -> f32 {
    let d = max(max(mn - p, p - mx), vec3<f32>(0.0));
    return dot(d, d);
}

fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) { return a; }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) { return b; }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) { return a + (d1 / (d1 - d3)) * ab; }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) { return c; }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) { return a + (d2 / (d2 - d6)) * ac; }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    }
    let denom = va + vb + vc;
    if (abs(denom) <= F32_MIN_POSITIVE || abs(denom) > F32_MAX) {
        // Collinear corners: the best of the three edges.
        var best = a;
        var bd = F32_MAX;
        for (var e = 0u; e < 3u; e = e + 1u) {
            var s = a; var t = b;
            if (e == 1u) { s = b; t = c; }
            if (e == 2u) { s = c; t = a; }
            let d = t - s;
            let l = dot(d, d);
            var u = 0.0;
            if (l > 0.0) { u = clamp(dot(p - s, d) / l, 0.0, 1.0); }
            let q = s + d * u;
            let qd = dot(q - p, q - p);
            if (qd < bd) { bd = qd; best = q; }
        }
        return best;
    }
    let inv = 1.0 / denom;
    return a + ab * (vb * inv) + ac * (vc * inv);
}

// The leaf-order triangle of the last closest_point's answer.
var<private> found_leaf: u32;

// Closest surface point to p (its triangle in found_leaf).
fn closest_point(p: vec3<f32>) -> vec3<f32> {
    var stack: array<u32, STACK>;
    var sp = 1u;
    stack[0] = 0u;
    var best_d2 = F32_MAX;
    var best = p;
    // The CPU search's rounding slack (geometry::query::slack::Slack).
    let b = SLACK_REL * (max(abs(p.x), max(abs(p.y), abs(p.z))) + params.extent);
    let floor = b * b * SLACK_FLOOR_FACTOR;
    var open = F32_MAX;
    loop {
        if (sp == 0u) { break; }
        sp = sp - 1u;
        let node = nodes[stack[sp]];
        if (box_d2(p, node.min, node.max) > open) { continue; }
        if (node.prim_count > 0u) {
            for (var k = node.first_index; k < node.first_index + node.prim_count; k = k + 1u) {
                let q = closest_on_triangle(p, tris[3u * k].xyz, tris[3u * k + 1u].xyz, tris[3u * k + 2u].xyz);
                let d2 = dot(q - p, q - p);
                if (d2 <= best_d2) {
                    best_d2 = d2; best = q; found_leaf = k;
                    open = min(best_d2 * SLACK_GROW + floor, F32_MAX);
                }
            }
            continue;
        }
        let l = node.first_index;
        let r = l + 1u;
        let dl = box_d2(p, nodes[l].min, nodes[l].max);
        let dr = box_d2(p, nodes[r].min, nodes[r].max);
        var near = l; var far = r; var dn = dl; var df = dr;
        if (dr < dl) { near = r; far = l; dn = dr; df = dl; }
        if (df <= open && sp < STACK) { stack[sp] = far; sp = sp + 1u; }
        if (dn <= open && sp < STACK) { stack[sp] = near; sp = sp + 1u; }
    }
    return best;
}

struct WRay {
    origin: vec3<f32>,
    inv_dir: vec3<f32>,
    k: vec3<u32>,
    shear: vec3<f32>,
}

fn comp(v: vec3<f32>, i: u32) -> f32 {
    if (i == 0u) { return v.x; }
    if (i == 1u) { return v.y; }
    return v.z;
}

fn make_ray(o: vec3<f32>, d: vec3<f32>) -> WRay {
    let ad = abs(d);
    var kz = 2u;
    if (ad.x >= ad.y && ad.x >= ad.z) { kz = 0u; } else if (ad.y >= ad.z) { kz = 1u; }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    if (comp(d, kz) < 0.0) { let t = kx; kx = ky; ky = t; }
    var r: WRay;
    r.origin = o;
    r.inv_dir = vec3<f32>(1.0) / d;
    r.k = vec3<u32>(kx, ky, kz);
    let dz = comp(d, kz);
    r.shear = vec3<f32>(comp(d, kx) / dz, comp(d, ky) / dz, 1.0 / dz);
    return r;
}

// Top-left rule on an edge whose edge function is exactly zero (see geometry::sign::parity).
fn top_left(d: vec2<f32>) -> bool {
    return d.y > 0.0 || (d.y == 0.0 && d.x > 0.0);
}

// a * b - c * d with its sign exact when fma is fused (Kahan): w = c d rounded, e = w - c d
// exactly, f = a b - w rounded; the sum has a relative error of a few ulp and is zero only when
// a b = c d.
fn diff_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let w = c * d;
    let e = fma(-c, d, w);
    let f = fma(a, b, -w);
    return f + e;
}

// Whether the ray's half line t > 0 crosses the triangle: geometry::query::ray_triangle's
// WatertightRay::crossing, with the tie rules of its top-left convention.
fn crosses(r: WRay, a0: vec3<f32>, b0: vec3<f32>, c0: vec3<f32>) -> bool {
    let a = a0 - r.origin;
    let b = b0 - r.origin;
    let c = c0 - r.origin;
    let ax = comp(a, r.k.x) - r.shear.x * comp(a, r.k.z);
    let ay = comp(a, r.k.y) - r.shear.y * comp(a, r.k.z);
    let bx = comp(b, r.k.x) - r.shear.x * comp(b, r.k.z);
    let by = comp(b, r.k.y) - r.shear.y * comp(b, r.k.z);
    let cx = comp(c, r.k.x) - r.shear.x * comp(c, r.k.z);
    let cy = comp(c, r.k.y) - r.shear.y * comp(c, r.k.z);
    var u = cx * by - cy * bx;
    var v = ax * cy - ay * cx;
    var w = bx * ay - by * ax;
    // Mixed signs: the ray passes outside (decided in f32, as on the CPU).
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) { return false; }
    let az = r.shear.z * comp(a, r.k.z);
    let bz = r.shear.z * comp(b, r.k.z);
    let cz = r.shear.z * comp(c, r.k.z);
    if (u != 0.0 && v != 0.0 && w != 0.0) {
        let det = u + v + w;
        let t = u * az + v * bz + w * cz;
        return (t > 0.0) == (det > 0.0) && t != 0.0;
    }
    // An edge function is exactly zero: recompute the three with their signs exact (the CPU
    // does this in f64), then break ties on the edges' directions.
    u = diff_of_products(cx, by, cy, bx);
    v = diff_of_products(ax, cy, ay, cx);
    w = diff_of_products(bx, ay, by, ax);
    let det = u + v + w;
    if (det == 0.0) { return false; }
    let s = sign(det);
    let pa = vec2<f32>(ax, ay);
    let pb = vec2<f32>(bx, by);
    let pc = vec2<f32>(cx, cy);
    let us = u * s; let vs = v * s; let ws = w * s;
    if (us < 0.0 || vs < 0.0 || ws < 0.0) { return false; }
    if (us == 0.0 && !top_left((pc - pb) * s)) { return false; }
    if (vs == 0.0 && !top_left((pa - pc) * s)) { return false; }
    if (ws == 0.0 && !top_left((pb - pa) * s)) { return false; }
    let t = u * az + v * bz + w * cz;
    return t * s > 0.0;
}

fn hits_box(r: WRay, mn: vec3<f32>, mx: vec3<f32>) -> bool {
    let t1 = (mn - r.origin) * r.inv_dir;
    let t2 = (mx - r.origin) * r.inv_dir;
    let lo = min(t1, t2);
    let hi = max(t1, t2);
    let tmin = max(max(max(lo.x, lo.y), lo.z), 0.0);
    let tmax = min(min(hi.x, hi.y), hi.z);
    return tmin <= tmax * (1.0 + 4.0 * F32_EPSILON);
}

fn crossings(r: WRay) -> u32 {
    var stack: array<u32, STACK>;
    var sp = 1u;
    stack[0] = 0u;
    var count = 0u;
    loop {
        if (sp == 0u) { break; }
        sp = sp - 1u;
        let node = nodes[stack[sp]];
        if (!hits_box(r, node.min, node.max)) { continue; }
        if (node.prim_count > 0u) {
            for (var k = node.first_index; k < node.first_index + node.prim_count; k = k + 1u) {
                if (crosses(r, tris[3u * k].xyz, tris[3u * k + 1u].xyz, tris[3u * k + 2u].xyz)) { count = count + 1u; }
            }
        } else if (sp + 2u <= STACK) {
            stack[sp] = node.first_index;
            stack[sp + 1u] = node.first_index + 1u;
            sp = sp + 2u;
        }
    }
    return count;
}

// The six directions (RAY_DIRECTIONS and their opposites) in order of the distance along each
// from p to the exit of the root's box, stably sorted (geometry::sign::parity::exit_directions).
fn exit_directions(p: vec3<f32>) -> array<vec3<f32>, 6> {
    let lo = nodes[0].min;
    let hi = nodes[0].max;
    var t: array<f32, 6>;
    var d: array<vec3<f32>, 6>;
    for (var k = 0u; k < 6u; k = k + 1u) {
        var dir = RAY_DIRECTIONS[k / 2u];
        if (k % 2u == 1u) { dir = -dir; }
        let e = select((lo - p) / dir, (hi - p) / dir, dir > vec3<f32>(0.0));
        let tk = min(min(e.x, e.y), e.z);
        // Insertion: later candidates go after equal ones, as a stable sort keeps them.
        var at = k;
        while (at > 0u && t[at - 1u] > tk) {
            t[at] = t[at - 1u];
            d[at] = d[at - 1u];
            at = at - 1u;
        }
        t[at] = tk;
        d[at] = dir;
    }
    return d;
}

// Odd crossings along at least two of the three shortest rays out of the box
// (geometry::sign::parity::inside_by_parity).
fn inside_parity(p: vec3<f32>) -> bool {
    if (any(p < params.box_min) || any(p > params.box_max)) { return false; }
    let dirs = exit_directions(p);
    var odd = 0u;
    for (var k = 0u; k < 3u; k = k + 1u) {
        odd = odd + (crossings(make_ray(p, dirs[k])) & 1u);
        if (odd >= 2u || (odd == 0u && k == 1u)) { break; }
    }
    return odd >= 2u;
}

// Omega/4pi of one triangle and the bound on its error (geometry::sign::winding::
// solid_angle_fast_bounded, with this GPU's arctangent budget).
fn solid_angle(q: vec3<f32>, a0: vec3<f32>, b0: vec3<f32>, c0: vec3<f32>) -> vec2<f32> {
    let a = a0 - q;
    let b = b0 - q;
    let c = c0 - q;
    let la = length(a);
    let lb = length(b);
    let lc = length(c);
    let det = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    let h = sqrt(det * det + den * den);
    // No bound where (det, den) vanishes or q lies within rounding of the triangle itself.
    let round = SOLID_ANGLE_ROUNDING * F32_EPSILON * la * lb * lc;
    var err = F32_MAX;
    if (h > F32_MIN_POSITIVE * 1e8 && !(den < 0.0 && abs(det) <= round)) {
        err = (round / h + ATAN_ERROR) / (2.0 * PI);
    }
    return vec2<f32>(atan2(det, den) / (2.0 * PI), err);
}

// w(q) and its error bound: hierarchical (far clusters by their expansion, with the truncation
// and rounding bound of geometry::sign::winding::far_field) when `approximate`, else the plain
// sum over every triangle (geometry::sign::winding::WindingTree::evaluate).
fn winding_number(q: vec3<f32>, approximate: bool) -> vec2<f32> {
    var stack: array<u32, STACK>;
    var sp = 1u;
    stack[0] = 0u;
    var sum = 0.0;
    var err = 0.0;
    let rounding = max(params.extent, max(abs(q.x), max(abs(q.y), abs(q.z))));
    loop {
        if (sp == 0u) { break; }
        sp = sp - 1u;
        let i = stack[sp];
        let nf = wind[5u * i];
        let cr = wind[5u * i + 1u];
        let d = cr.xyz - q;
        let d2 = dot(d, d);
        if (approximate && d2 > nf.w) {
            // Dipole plus second order, as geometry::sign::winding::far_field.
            let m0 = wind[5u * i + 2u];
            let m1 = wind[5u * i + 3u].xyz;
            let m2i = wind[5u * i + 4u];
            let m2 = m2i.xyz;
            let r = sqrt(d2);
            let inv3 = 1.0 / (d2 * r);
            let md = m0.xyz * d.x + m1 * d.y + m2 * d.z;
            let second = (m0.x + m1.y + m2.z) * inv3 - 3.0 * dot(d, md) * inv3 / d2;
            sum = sum + (dot(d, nf.xyz) * inv3 + second) / (4.0 * PI);
            let gap = r - cr.w;
            let truncation = 3.0 * m2i.w / max(m0.w, F32_MIN_POSITIVE) * d2 / (gap * gap * gap * gap);
            let round = F32_EPSILON * (64.0 + 8.0 * rounding / r);
            err = err + m0.w / (4.0 * PI * d2) * (truncation + round) * 1.001;
            continue;
        }
        let node = nodes[i];
        if (node.prim_count > 0u) {
            for (var k = node.first_index; k < node.first_index + node.prim_count; k = k + 1u) {
                let s = solid_angle(q, tris[3u * k].xyz, tris[3u * k + 1u].xyz, tris[3u * k + 2u].xyz);
                sum = sum + s.x;
                err = err + s.y;
            }
        } else if (sp + 2u <= STACK) {
            stack[sp] = node.first_index;
            stack[sp + 1u] = node.first_index + 1u;
            sp = sp + 2u;
        }
    }
    // The f32 sums of many terms round too: a relative margin.
    return vec2<f32>(sum, err * 1.001 + abs(sum) * 64.0 * F32_EPSILON);
}

// w > 1/2: the hierarchical value decides where its certified bound excludes 1/2, else the
// exact sum (geometry::sign::winding::WindingTree::certified; f32 here, the CPU refines in f64).
fn inside_winding(q: vec3<f32>) -> bool {
    let w = winding_number(q, true);
    if (abs(w.x - 0.5) > w.y) { return w.x > 0.5; }
    return winding_number(q, false).x > 0.5;
}

// Whether p, at distance d from the surface, is inside (a point on the surface is outside).
fn is_inside(p: vec3<f32>, d: f32) -> bool {
    if (d <= 0.0) { return false; }
    if (params.sign_mode == 0u) { return inside_parity(p); }
    return inside_winding(p);
}

@compute @workgroup_size(64)
fn bake(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = gid.x + gid.y * nwg.x * 64u;
    if (s >= params.sample_count) { return; }
    let nz = params.dims.z;
    let ny = params.dims.y;
    let row = params.first_row + s / nz;
    let k = s % nz;
    let i = row / ny;
    let j = row % ny;
    let p = params.origin + params.spacing * vec3<f32>(f32(i), f32(j), f32(k));
    let q = closest_point(p);
    let d = length(q - p);
    let inside = is_inside(p, d);
    values[s] = select(d, -d, inside);
    if (params.with_vff != 0u) {
        var dir = vec3<f32>(0.0);
        if (inside && d > 0.0) { dir = (q - p) / d; }
        vff[s] = vec4<f32>(dir, 0.0);
    }
}

// Per-point queries (geometry::distance::record on the CPU): the point in vff[s].xyz, φ into
// values[s], the closest point and its leaf-order triangle (bits in w) back into vff[s]. The
// same search and sign as a grid sample.
@compute @workgroup_size(64)
fn query(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = gid.x + gid.y * nwg.x * 64u;
    if (s >= params.sample_count) { return; }
    let p = vff[s].xyz;
    found_leaf = 0u;
    let q = closest_point(p);
    let d = length(q - p);
    values[s] = select(d, -d, is_inside(p, d));
    vff[s] = vec4<f32>(q, bitcast<f32>(found_leaf));
}
