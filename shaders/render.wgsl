// graspmap's headless renderer: the map sphere, the points (the object's, or a plan's
// scene) and solid boxes (a plan's grippers).
//
// CPU twin: src/render/cpu.rs with src/render/view.rs (sphere_hit, depth_of, project,
// shade_sphere, shade_point), src/render/field.rs (field_at) and src/render/colormap.rs
// (lut_index). Pass 1 ray-casts the sphere at every pixel centre of a full-screen
// triangle and writes its depth (a plan's pictures skip it); pass 2 draws one disc per
// point, depth-tested; pass 3 the boxes' triangles, flat-coloured, depth-tested.

const PI: f32 = 3.14159265358979;
const FIELD_WIDTH: i32 = 720;
const FIELD_HEIGHT: i32 = 360;
const SPLAT_MIN_PX: f32 = 1.0;
const SPLAT_MAX_PX: f32 = 24.0;

// Rust twin: render::view::GpuView.
struct View {
    center: vec3<f32>,
    radius: f32,
    right: vec3<f32>,
    half_width: f32,
    up: vec3<f32>,
    half_height: f32,
    view: vec3<f32>,
    pixels_per_m: f32,
    light: vec3<f32>,
    cut: u32,
    background: vec3<f32>,
    width: f32,
    grey: vec3<f32>,
    height: f32,
}

@group(0) @binding(0) var<uniform> cam: View;
@group(0) @binding(1) var<storage, read> field: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> lut: array<vec4<f32>, 256>;
@group(0) @binding(3) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> normals: array<vec4<f32>>;
// Each point's base colour (the object's colour on a map, its segment's on a plan).
@group(0) @binding(5) var<storage, read> colors: array<vec4<f32>>;
// Four entries a triangle: its three corners (xyz), then its colour, already shaded (rgb).
@group(0) @binding(6) var<storage, read> triangles: array<vec4<f32>>;

fn lut_index(v: f32) -> u32 {
    return u32(clamp(v, 0.0, 1.0) * 255.0 + 0.5);
}

fn cell(x: i32, y: i32) -> vec2<f32> {
    let xw = ((x % FIELD_WIDTH) + FIELD_WIDTH) % FIELD_WIDTH;
    let yc = clamp(y, 0, FIELD_HEIGHT - 1);
    return field[yc * FIELD_WIDTH + xw];
}

// The field at a unit direction: (value, 1) where it has data, (0, 0) where it is grey.
fn field_at(u: vec3<f32>) -> vec2<f32> {
    let lon = atan2(u.y, u.x);
    let lat = asin(clamp(u.z, -1.0, 1.0));
    let fx = (lon + PI) / (2.0 * PI) * f32(FIELD_WIDTH) - 0.5;
    let fy = (PI / 2.0 - lat) / PI * f32(FIELD_HEIGHT) - 0.5;
    let x0 = floor(fx);
    let y0 = floor(fy);
    let tx = fx - x0;
    let ty = fy - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let top = mix(cell(xi, yi), cell(xi + 1, yi), tx);
    let bottom = mix(cell(xi, yi + 1), cell(xi + 1, yi + 1), tx);
    let c = mix(top, bottom, ty);
    if (c.y >= 0.5) {
        return vec2<f32>(clamp(c.x / c.y, 0.0, 1.0), 1.0);
    }
    return vec2<f32>(0.0, 0.0);
}

fn depth_of(offset: vec3<f32>) -> f32 {
    return clamp(dot(offset, cam.view) / (2.2 * cam.radius) + 0.5, 0.0, 1.0);
}

fn shade_sphere(base: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return base * (0.45 + 0.55 * max(dot(n, cam.light), 0.0));
}

fn shade_point(base: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return base * (0.35 + 0.65 * abs(dot(n, cam.light)));
}

struct Hit {
    found: bool,
    offset: vec3<f32>,
    normal: vec3<f32>,
    depth: f32,
}

fn sphere_hit(px: f32, py: f32) -> Hit {
    let x = (px / cam.width) * 2.0 - 1.0;
    let y = 1.0 - (py / cam.height) * 2.0;
    let lateral = cam.right * (x * cam.half_width) + cam.up * (y * cam.half_height);
    let d2 = dot(lateral, lateral);
    let r2 = cam.radius * cam.radius;
    if (d2 > r2) {
        return Hit(false, vec3<f32>(0.0), vec3<f32>(0.0), 1.0);
    }
    let h = sqrt(r2 - d2);
    if (cam.cut == 1u) {
        let p = lateral + cam.view * h;
        return Hit(true, p, -p / cam.radius, depth_of(p));
    }
    let p = lateral - cam.view * h;
    return Hit(true, p, p / cam.radius, depth_of(p));
}

@vertex
fn sphere_vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

struct SphereOut {
    @location(0) color: vec4<f32>,
    @builtin(frag_depth) depth: f32,
}

@fragment
fn sphere_fragment(@builtin(position) pos: vec4<f32>) -> SphereOut {
    let hit = sphere_hit(pos.x, pos.y);
    if (!hit.found) {
        discard;
    }
    let f = field_at(hit.offset / cam.radius);
    var base = cam.grey;
    if (f.y > 0.5) {
        base = lut[lut_index(f.x)].xyz;
    }
    return SphereOut(vec4<f32>(shade_sphere(base, hit.normal), 1.0), hit.depth);
}

struct PointOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) center: vec2<f32>,
    @location(1) @interpolate(flat) color: vec3<f32>,
    @location(2) @interpolate(flat) radius: f32,
}

// A disc's radius in pixels for a point disc of `radius` metres (points[k].w).
fn splat_px(radius: f32) -> f32 {
    return clamp(radius * cam.pixels_per_m, SPLAT_MIN_PX, SPLAT_MAX_PX);
}

fn project(p: vec3<f32>) -> vec3<f32> {
    let offset = p - cam.center;
    let x = dot(offset, cam.right) / cam.half_width;
    let y = dot(offset, cam.up) / cam.half_height;
    return vec3<f32>((x + 1.0) * 0.5 * cam.width, (1.0 - y) * 0.5 * cam.height, depth_of(offset));
}

@vertex
fn point_vertex(@builtin(vertex_index) v: u32, @builtin(instance_index) k: u32) -> PointOut {
    let s = project(points[k].xyz);
    let corner = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    )[v];
    let r = splat_px(points[k].w);
    let pixel = s.xy + corner * (r + 1.0);
    let ndc = vec2<f32>(pixel.x / cam.width * 2.0 - 1.0, 1.0 - pixel.y / cam.height * 2.0);
    return PointOut(vec4<f32>(ndc, s.z, 1.0), s.xy, shade_point(colors[k].xyz, normals[k].xyz), r);
}

@fragment
fn point_fragment(in: PointOut) -> @location(0) vec4<f32> {
    let d = in.pos.xy - in.center;
    if (dot(d, d) > in.radius * in.radius) {
        discard;
    }
    return vec4<f32>(in.color, 1.0);
}

struct BoxOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) color: vec3<f32>,
}

// Corner `v % 3` of triangle `v / 3`, projected like the points.
@vertex
fn box_vertex(@builtin(vertex_index) v: u32) -> BoxOut {
    let t = v / 3u;
    let s = project(triangles[4u * t + v % 3u].xyz);
    let ndc = vec2<f32>(s.x / cam.width * 2.0 - 1.0, 1.0 - s.y / cam.height * 2.0);
    return BoxOut(vec4<f32>(ndc, s.z, 1.0), triangles[4u * t + 3u].xyz);
}

@fragment
fn box_fragment(in: BoxOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.color, 1.0);
}
