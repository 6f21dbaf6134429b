// SIREN on the GPU: the passes of `neural::pass` (forward, ∇ₓf, the second-order adjoint), the
// loss (the paper's terms and the robust sign term) and Adam, as small kernels over one storage arena. Each dispatch reads its operand
// offsets from an `Op` record bound at a dynamic offset; `compute::siren` records the sequence.
// The element-wise kernels and sin/cos follow `neural::kernels` operation for operation.

struct Op {
    m: u32, n: u32, k: u32, acc: u32,
    a: u32, a_rs: u32, a_cs: u32, b: u32,
    b_rs: u32, b_cs: u32, c: u32, d: u32,
    e: u32, count: u32, _p0: u32, _p1: u32,
    f0: f32, f1: f32, f2: f32, f3: f32,
    f4: f32, f5: f32, f6: f32, f7: f32,
}

@group(0) @binding(0) var<storage, read_write> arena: array<f32>;
@group(1) @binding(0) var<uniform> op: Op;

// FRAC_2_PI, PIO2_1..3, SIN_P0..2 and COS_P0..2 are prepended from neural::kernels by
// compute::shaders::siren_constants.

// (sin x, cos x): Cody–Waite reduction by π/2 and Cephes' polynomials, as on the CPU.
fn sincos(x: f32) -> vec2<f32> {
    let j = round(x * FRAC_2_PI);
    let q = u32(i32(j)) & 3u;
    let r = ((x - j * PIO2_1) - j * PIO2_2) - j * PIO2_3;
    let r2 = r * r;
    let s = r + r * r2 * (SIN_P0 + r2 * (SIN_P1 + r2 * SIN_P2));
    let c = 1.0 - 0.5 * r2 + r2 * r2 * (COS_P0 + r2 * (COS_P1 + r2 * COS_P2));
    var sv = s;
    var cv = c;
    if ((q & 1u) != 0u) { sv = c; cv = s; }
    if ((q & 2u) != 0u) { sv = -sv; }
    if (((q + 1u) & 2u) != 0u) { cv = -cv; }
    return vec2<f32>(sv, cv);
}

fn linear(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * nwg.x * 256u;
}

var<workgroup> ta: array<array<f32, 16>, 16>;
var<workgroup> tb: array<array<f32, 16>, 16>;

// C (m × n, row-major at c) = [C +] A·B, A element (i, k) at a + i·a_rs + k·a_cs, B's (k, j) at
// b + k·b_rs + j·b_cs. 16 × 16 tiles through workgroup memory.
@compute @workgroup_size(16, 16)
fn gemm(@builtin(local_invocation_id) l: vec3<u32>, @builtin(workgroup_id) wg: vec3<u32>) {
    let i = wg.y * 16u + l.y;
    let j = wg.x * 16u + l.x;
    var acc = 0.0;
    for (var k0 = 0u; k0 < op.k; k0 += 16u) {
        let ka = k0 + l.x;
        var va = 0.0;
        if (i < op.m && ka < op.k) { va = arena[op.a + i * op.a_rs + ka * op.a_cs]; }
        ta[l.y][l.x] = va;
        let kb = k0 + l.y;
        var vb = 0.0;
        if (kb < op.k && j < op.n) { vb = arena[op.b + kb * op.b_rs + j * op.b_cs]; }
        tb[l.y][l.x] = vb;
        workgroupBarrier();
        for (var kk = 0u; kk < 16u; kk++) {
            acc = acc + ta[l.y][kk] * tb[kk][l.x];
        }
        workgroupBarrier();
    }
    if (i < op.m && j < op.n) {
        let o = op.c + i * op.n + j;
        if (op.acc != 0u) { arena[o] = arena[o] + acc; } else { arena[o] = acc; }
    }
}

// h ← sin(ω0 (h + b)), s ← ω0 cos(ω0 (h + b)); h at c, s at d, b at a, n per row, ω0 = f0.
@compute @workgroup_size(256)
fn sine(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    let w0 = op.f0;
    let sc = sincos(w0 * (arena[op.c + e] + arena[op.a + e % op.n]));
    arena[op.c + e] = sc.x;
    arena[op.d + e] = w0 * sc.y;
}

// c[e] = a[e mod n]: a row broadcast over the rows.
@compute @workgroup_size(256)
fn broadcast(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    arena[op.c + e] = arena[op.a + e % op.n];
}

// c = a ⊙ b.
@compute @workgroup_size(256)
fn hadamard(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    arena[op.c + e] = arena[op.a + e] * arena[op.b + e];
}

// The adjoint of A = G ⊙ S given Ā (at a): G (at c) ← Ā ⊙ S, A (at d) ← −ω0² (Ā ⊙ G) ⊙ H;
// S at b, H at e, ω0 = f0.
@compute @workgroup_size(256)
fn gradient_adjoint(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear(gid, nwg);
    if (i >= op.count) { return; }
    let w0 = op.f0;
    let ab = arena[op.a + i];
    let gold = arena[op.c + i];
    arena[op.c + i] = ab * arena[op.b + i];
    arena[op.d + i] = -(w0 * (w0 * (ab * gold))) * arena[op.e + i];
}

// Z̄ (at c) += H̄ (at a) ⊙ S (at b).
@compute @workgroup_size(256)
fn forward_adjoint(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    arena[op.c + e] = arena[op.c + e] + arena[op.a + e] * arena[op.b + e];
}

// c[j] += Σ_{r < m} a[r·n + j]: a bias gradient.
@compute @workgroup_size(256)
fn column_sum(@builtin(global_invocation_id) gid: vec3<u32>) {
    let j = gid.x;
    if (j >= op.n) { return; }
    var s = 0.0;
    for (var r = 0u; r < op.m; r++) { s = s + arena[op.a + r * op.n + j]; }
    arena[op.c + j] = arena[op.c + j] + s;
}

// f[r] (at c) = H_L[r] (at a) · w_o (at b) + b_o (at b + n).
@compute @workgroup_size(256)
fn output(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let r = linear(gid, nwg);
    if (r >= op.m) { return; }
    var s = 0.0;
    for (var j = 0u; j < op.n; j++) { s = s + arena[op.a + r * op.n + j] * arena[op.b + j]; }
    arena[op.c + r] = s + arena[op.b + op.n];
}

// The output layer's gradients: w̄_o[j] (at c) += Σ_r (Ḡ_L[r, j] (at a) + f̄[r] (at d)·H_L[r, j]
// (at b)), and b̄_o (at c + n) += Σ_r f̄[r]; m rows.
@compute @workgroup_size(256)
fn output_adjoint(@builtin(global_invocation_id) gid: vec3<u32>) {
    let j = gid.x;
    if (j > op.n) { return; }
    var s = 0.0;
    if (j == op.n) {
        for (var r = 0u; r < op.m; r++) { s = s + arena[op.d + r]; }
    } else {
        for (var r = 0u; r < op.m; r++) {
            s = s + arena[op.a + r * op.n + j] + arena[op.d + r] * arena[op.b + r * op.n + j];
        }
    }
    arena[op.c + j] = arena[op.c + j] + s;
}

// H̄_L[r, j] (at c) = f̄[r] (at a)·w_o[j] (at b).
@compute @workgroup_size(256)
fn outer(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    arena[op.c + e] = arena[op.a + e / op.n] * arena[op.b + e % op.n];
}

fn sgn(x: f32) -> f32 {
    if (x > 0.0) { return 1.0; }
    if (x < 0.0) { return -1.0; }
    return 0.0;
}

// The loss per row (`neural::loss::point_loss`): f at a, ∇f at c (rows × 3, replaced by ∂/∂∇f),
// normals at b, flags at d (2 on the surface; off it the known sign: +1 outside, −1 inside,
// 0 unknown), f̄ out at e, terms out at k (rows × 5); weights f0..f4 = sdf, inter, α, normal,
// eikonal, f5 = 1 / batch, f6 = sign.
@compute @workgroup_size(256)
fn loss(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let r = linear(gid, nwg);
    if (r >= op.m) { return; }
    let inv = op.f5;
    let f = arena[op.a + r];
    let g = vec3<f32>(arena[op.c + 3u * r], arena[op.c + 3u * r + 1u], arena[op.c + 3u * r + 2u]);
    let gn = sqrt(g.x * g.x + g.y * g.y + g.z * g.z);
    var t = vec4<f32>(0.0, 0.0, 0.0, op.f4 * abs(gn - 1.0) * inv);
    var ts = 0.0;
    var ke = 0.0;
    if (gn > 0.0) { ke = op.f4 * sgn(gn - 1.0) * inv / gn; }
    var gbar = ke * g;
    var fbar = 0.0;
    let flag = arena[op.d + r];
    if (flag == 2.0) {
        t.x = op.f0 * abs(f) * inv;
        fbar = op.f0 * sgn(f) * inv;
        let n = vec3<f32>(arena[op.b + 3u * r], arena[op.b + 3u * r + 1u], arena[op.b + 3u * r + 2u]);
        let nn = max(sqrt(n.x * n.x + n.y * n.y + n.z * n.z), 1e-8);
        let gc = max(gn, 1e-8);
        let cosv = (g.x * n.x + g.y * n.y + g.z * n.z) / (gc * nn);
        t.z = op.f3 * (1.0 - cosv) * inv;
        let kn = -op.f3 * inv;
        var kg = 0.0;
        if (gn > 1e-8) { kg = cosv / (gn * gn); }
        gbar = gbar + kn * (n / (gc * nn) - kg * g);
    } else {
        let ex = exp(-op.f2 * abs(f));
        t.y = op.f1 * ex * inv;
        fbar = -op.f1 * op.f2 * sgn(f) * ex * inv;
        if (flag * f < 0.0) {
            ts = -op.f6 * flag * f * inv;
            fbar = fbar - op.f6 * flag * inv;
        }
    }
    arena[op.e + r] = fbar;
    arena[op.c + 3u * r] = gbar.x;
    arena[op.c + 3u * r + 1u] = gbar.y;
    arena[op.c + 3u * r + 2u] = gbar.z;
    arena[op.k + 5u * r] = t.x;
    arena[op.k + 5u * r + 1u] = t.y;
    arena[op.k + 5u * r + 2u] = t.z;
    arena[op.k + 5u * r + 3u] = t.w;
    arena[op.k + 5u * r + 4u] = ts;
}

// Adam on `count` parameters at a (gradient at b, moments at c and d): neural::adam::AdamStep's
// update, its scalars from AdamStep::kernel_constants (f0 = lr / (1 − β1^t), f1 = √(1 − β2^t),
// f2 = β1, f3 = β2, f4 = ε).
@compute @workgroup_size(256)
fn adam(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear(gid, nwg);
    if (i >= op.count) { return; }
    let g = arena[op.b + i];
    let m = op.f2 * arena[op.c + i] + (1.0 - op.f2) * g;
    let v = op.f3 * arena[op.d + i] + (1.0 - op.f3) * g * g;
    arena[op.c + i] = m;
    arena[op.d + i] = v;
    arena[op.a + i] = arena[op.a + i] - op.f0 * m / (sqrt(v) / op.f1 + op.f4);
}

// c[0..count] = 0.
@compute @workgroup_size(256)
fn zero(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let e = linear(gid, nwg);
    if (e >= op.count) { return; }
    arena[op.c + e] = 0.0;
}
