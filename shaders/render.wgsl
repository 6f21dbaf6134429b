// The 3D view: lit meshes with per-vertex colours (smooth normals, or flat ones from the
// screen-space derivatives of the position), unlit coloured lines (ground grid, axes), and
// instanced arrows (a unit arrow along +z stretched from each instance's start to its end).
// Drawn into an offscreen colour and depth target that the window, the tests and `render` share.

struct Camera {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,   // direction toward the light (xyz)
}

struct Object {
    model: mat4x4<f32>,
    // x: 1 = flat normals, y: 1 = unlit, z: colour multiplier, w: unused
    flags: vec4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;
@group(1) @binding(0) var<uniform> object: Object;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
}

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
}

@vertex
fn mesh_vs(v: MeshIn) -> MeshOut {
    var o: MeshOut;
    let w = object.model * vec4<f32>(v.position, 1.0);
    o.world = w.xyz;
    o.clip = camera.view_proj * w;
    o.normal = (object.model * vec4<f32>(v.normal, 0.0)).xyz;
    o.color = v.color;
    return o;
}

fn shade(world: vec3<f32>, n_in: vec3<f32>, color: vec4<f32>) -> vec4<f32> {
    var n = n_in;
    if (object.flags.x > 0.5) {
        n = cross(dpdx(world), dpdy(world));
    }
    let len = length(n);
    if (object.flags.y > 0.5 || len == 0.0) {
        return vec4<f32>(color.rgb * object.flags.z, color.a);
    }
    n = n / len;
    let to_eye = normalize(camera.eye.xyz - world);
    // Two-sided: open meshes show their inside lit too.
    if (dot(n, to_eye) < 0.0) { n = -n; }
    let l = normalize(camera.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
    let ambient = 0.28;
    let c = color.rgb * object.flags.z * (ambient + 0.72 * diffuse) + vec3<f32>(spec);
    return vec4<f32>(c, color.a);
}

@fragment
fn mesh_fs(i: MeshOut) -> @location(0) vec4<f32> {
    return shade(i.world, i.normal, i.color);
}

struct LineIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
}

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn line_vs(v: LineIn) -> LineOut {
    var o: LineOut;
    o.clip = camera.view_proj * vec4<f32>(v.position, 1.0);
    o.color = v.color;
    return o;
}

@fragment
fn line_fs(i: LineOut) -> @location(0) vec4<f32> {
    return i.color;
}

struct ArrowIn {
    @location(0) position: vec3<f32>,   // the unit arrow: along +z from 0 to 1, radius about 1
    @location(1) normal: vec3<f32>,
    @location(2) start: vec3<f32>,      // per instance
    @location(3) end: vec3<f32>,
    @location(4) color: vec4<f32>,
    @location(5) width: f32,
}

@vertex
fn arrow_vs(v: ArrowIn) -> MeshOut {
    var o: MeshOut;
    let d = v.end - v.start;
    let len = length(d);
    var z = vec3<f32>(0.0, 0.0, 1.0);
    if (len > 0.0) { z = d / len; }
    var up = vec3<f32>(0.0, 1.0, 0.0);
    if (abs(z.y) > 0.9) { up = vec3<f32>(1.0, 0.0, 0.0); }
    let x = normalize(cross(up, z));
    let y = cross(z, x);
    // The head keeps its size (a fraction of the width) unless the arrow is shorter than it.
    let head = min(4.0 * v.width, 0.5 * len);
    var along = v.position.z * (len - head);
    if (v.position.z > 1.0) { along = len - head + (v.position.z - 1.0) * head; }
    let r = v.width;
    let w = v.start + x * (v.position.x * r) + y * (v.position.y * r) + z * along;
    o.world = w;
    o.clip = camera.view_proj * vec4<f32>(w, 1.0);
    o.normal = x * v.normal.x + y * v.normal.y + z * v.normal.z;
    o.color = v.color;
    return o;
}

// A mesh's edges: its own vertices, through its model matrix, darkened.
@vertex
fn wire_vs(v: LineIn) -> LineOut {
    var o: LineOut;
    o.clip = camera.view_proj * (object.model * vec4<f32>(v.position, 1.0));
    o.color = vec4<f32>(v.color.rgb * object.flags.z, v.color.a);
    return o;
}
