//! Every `shaders/*.wgsl` parses and validates with naga, and every GPU-shared struct has
//! the size and field offsets of its WGSL twin (WGSL's vec3 aligns to 16).

use std::mem::{offset_of, size_of};

use graspmap::score::gpu::{GpuChunk, GpuNode, GpuParams, GpuPose, GpuResult, GpuState, SHADER};
use graspmap::views::depth::Camera;
use wgpu::naga;

fn parse(source: &str, name: &str) -> naga::Module {
    naga::front::wgsl::parse_str(source)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)))
}

#[test]
fn every_shader_parses_and_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "wgsl") {
            continue;
        }
        let source = std::fs::read_to_string(&path).unwrap();
        let module = parse(&source, &path.display().to_string());
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.emit_to_string(&source)));
        seen += 1;
    }
    assert!(seen >= 1, "no shader found in {}", dir.display());
    assert_eq!(
        std::fs::read_to_string(dir.join("score.wgsl")).unwrap(),
        SHADER,
        "the embedded shader is shaders/score.wgsl"
    );
}

/// The WGSL struct `name`'s size and its members' (name, offset).
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    for (_, ty) in module.types.iter() {
        if ty.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &ty.inner {
                return (
                    *span,
                    members
                        .iter()
                        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                        .collect(),
                );
            }
        }
    }
    panic!("no struct {name} in score.wgsl");
}

macro_rules! check_layout {
    ($module:expr, $rust:ty, $wgsl:literal, [$($field:ident),*]) => {{
        let (span, members) = wgsl_layout(&$module, $wgsl);
        assert_eq!(size_of::<$rust>() as u32, span, "size of {} vs WGSL {}", stringify!($rust), $wgsl);
        $(
            let offset = members.iter().find(|(n, _)| n == stringify!($field)).map(|(_, o)| *o)
                .unwrap_or_else(|| panic!("WGSL {} has no member {}", $wgsl, stringify!($field)));
            assert_eq!(offset_of!($rust, $field) as u32, offset, "{}.{}", $wgsl, stringify!($field));
        )*
    }};
}

#[test]
fn the_shader_block_size_is_the_scenes() {
    let line = SHADER
        .lines()
        .find(|l| l.starts_with("const BLOCK: u32 = "))
        .expect("BLOCK in score.wgsl");
    let value: usize = line
        .trim_start_matches("const BLOCK: u32 = ")
        .trim_end_matches("u;")
        .parse()
        .unwrap();
    assert_eq!(value, graspmap::score::scene::BLOCK);
}

#[test]
fn gpu_structs_match_their_wgsl_twins() {
    let module = parse(SHADER, "score.wgsl");
    check_layout!(
        module,
        GpuParams,
        "Params",
        [
            h,
            outer,
            half_finger_width,
            half_palm_width,
            length,
            palm_depth,
            friction,
            depth,
            com,
            half_feature,
            peduncle,
            pose_count,
            camera_count,
            margin,
            strict,
            samples,
            z0,
            box_count,
            has_plane,
            plane,
            gravity,
            hold_bias,
            grip_ratio,
            torque_scale,
            tips,
            hold_terms,
            terms
        ]
    );
    check_layout!(
        module,
        graspmap::score::gpu::GpuHoldTerm,
        "HoldTerm",
        [feature, transform, offset, lo, hi, mean, scale, weight]
    );
    check_layout!(
        module,
        graspmap::gripper::SolidBox,
        "SolidBox",
        [x, y, z, hi, aabb_lo, aabb_hi]
    );
    check_layout!(
        module,
        graspmap::gripper::BoxGroup,
        "BoxGroup",
        [lo, first, hi, end]
    );
    check_layout!(
        module,
        Camera,
        "Camera",
        [
            position,
            alpha,
            w,
            width,
            e1,
            height,
            e2,
            depth_offset,
            i0,
            j0,
            tiles_x,
            tile_offset
        ]
    );
    check_layout!(
        module,
        GpuChunk,
        "Chunk",
        [block_begin, block_end, first, root]
    );
    check_layout!(
        module,
        GpuNode,
        "Node",
        [center, radius, right, skip, block, blocks, points, kind]
    );
    check_layout!(module, GpuPose, "PoseFrame", [c, b, a]);
    check_layout!(
        module,
        GpuState,
        "State",
        [
            hit,
            count,
            x_max,
            x_min,
            sum_p1,
            count1,
            sum_n1,
            occluded,
            sum_p2,
            count2,
            sum_n2,
            pairs,
            nodes,
            patch_pairs
        ]
    );
    check_layout!(
        module,
        GpuResult,
        "PoseResult",
        [
            p1,
            status,
            n1,
            width,
            p2,
            theta1,
            n2,
            theta2,
            fca,
            sd,
            sdw,
            sdl,
            pao,
            q_fs,
            q_fsp,
            fc,
            mu_min,
            q_fw,
            p_ok,
            p_fc,
            fca_mean,
            q_fs_mean,
            q_fsp_mean,
            tau_g,
            grip_ratio,
            tip_depth,
            opposition,
            torque_ratio,
            p_hold,
            pairs,
            nodes,
            patch_pairs,
            evaluations
        ]
    );
}

#[test]
fn the_hold_model_constants_are_the_cpu_twins() {
    use graspmap::score::hold::{MAX_HOLD_TERMS, MODEL_FEATURES, TRANSFORMS};
    assert_eq!(
        wgsl_const("MAX_HOLD_TERMS").parse::<usize>().unwrap(),
        MAX_HOLD_TERMS
    );
    assert_eq!(
        wgsl_const("TRANSFORM_LOG").parse::<usize>().unwrap(),
        TRANSFORMS.iter().position(|t| *t == "log").unwrap()
    );
    // The WGSL feature array is laid out as MODEL_FEATURES: its length, and the order in
    // which `holding` fills it.
    assert!(
        SHADER.contains(&format!("x: array<f32, {}>", MODEL_FEATURES.len())),
        "hold_probability takes MODEL_FEATURES.len() features"
    );
    let fill = SHADER
        .lines()
        .find(|l| l.contains("h.p_hold = hold_probability(array<f32"))
        .expect("holding fills the features");
    let args = fill.split(">(").nth(1).unwrap().trim_end_matches("));");
    let names: Vec<&str> = args
        .split(',')
        .map(|a| a.trim().trim_start_matches("h."))
        .collect();
    assert_eq!(names, MODEL_FEATURES, "the order of the features");
}

/// The value of `const NAME: TYPE = VALUE;` in score.wgsl, as text.
fn wgsl_const(name: &str) -> String {
    const_in(SHADER, name)
}

/// The value of `const NAME: TYPE = VALUE;` in `source`, as text.
fn const_in(source: &str, name: &str) -> String {
    let prefix = format!("const {name}: ");
    let line = source
        .lines()
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("{name} in the shader"));
    line.split('=')
        .nth(1)
        .unwrap()
        .trim()
        .trim_end_matches(';')
        .trim_end_matches('u')
        .to_string()
}

#[test]
fn the_shader_occlusion_constants_are_the_cpu_twins() {
    use graspmap::score::cpu;
    use graspmap::views::depth as views;
    assert_eq!(wgsl_const("TILE").parse::<u32>().unwrap(), views::TILE);
    assert_eq!(
        wgsl_const("MAX_CAMERAS").parse::<usize>().unwrap(),
        views::MAX_CAMERAS
    );
    assert_eq!(
        wgsl_const("MIN_AXIS_COSINE").parse::<f32>().unwrap(),
        views::MIN_AXIS_COSINE
    );
    assert_eq!(wgsl_const("FAR").parse::<f32>().unwrap(), views::FAR);
    assert_eq!(
        wgsl_const("OCCLUSION_BUDGET").parse::<u32>().unwrap(),
        cpu::OCCLUSION_BUDGET
    );
    assert_eq!(
        wgsl_const("OCCLUSION_STACK").parse::<usize>().unwrap(),
        cpu::OCCLUSION_STACK
    );
    assert_eq!(
        wgsl_const("OCCLUSION_BOXES").parse::<usize>().unwrap(),
        cpu::OCCLUSION_BOXES
    );
    assert_eq!(
        wgsl_const("HALF_DIAGONAL").parse::<f32>().unwrap(),
        cpu::HALF_DIAGONAL
    );
    assert_eq!(
        wgsl_const("REACH_SLACK").parse::<f32>().unwrap(),
        cpu::REACH_SLACK
    );
}

#[test]
fn status_codes_kinds_and_caps_are_the_cpu_twins() {
    use graspmap::score::gpu::{KIND_OBJECT, STATUS_CODES};
    for (status, code) in STATUS_CODES {
        let name = format!("STATUS_{}", status.name().to_uppercase());
        assert_eq!(wgsl_const(&name).parse::<u32>().unwrap(), code, "{name}");
    }
    // Every status constant of the shader is one the Rust side decodes.
    let in_shader = SHADER
        .lines()
        .filter(|l| l.starts_with("const STATUS_"))
        .count();
    assert_eq!(in_shader, STATUS_CODES.len());
    assert_eq!(
        wgsl_const("KIND_OBJECT").parse::<u32>().unwrap(),
        KIND_OBJECT
    );
    assert_eq!(
        wgsl_const("MU_MIN_CAP").parse::<f32>().unwrap(),
        graspmap::score::measures::MU_MIN_CAP
    );
    assert_eq!(
        wgsl_const("SKIP_SLACK").parse::<f32>().unwrap(),
        graspmap::score::cpu::SKIP_SLACK
    );
    assert_eq!(
        wgsl_const("NONE").parse::<u32>().unwrap(),
        u32::MAX,
        "NONE is the u32 the CPU twin uses for no leaf"
    );
}

#[test]
fn every_compute_entry_point_has_the_dispatch_workgroup_size() {
    use graspmap::score::gpu::WORKGROUP_SIZE;
    let module = parse(SHADER, "score.wgsl");
    let mut names = Vec::new();
    for ep in &module.entry_points {
        assert_eq!(ep.stage, naga::ShaderStage::Compute, "{}", ep.name);
        assert_eq!(ep.workgroup_size, [WORKGROUP_SIZE, 1, 1], "{}", ep.name);
        names.push(ep.name.as_str());
    }
    assert_eq!(
        names,
        ["extremes", "occlusion", "patches", "finish", "reduce"],
        "the passes the dispatch runs"
    );
}

#[test]
fn the_render_view_and_field_match_their_rust_twins() {
    use graspmap::render::field::{FIELD_HEIGHT, FIELD_WIDTH};
    use graspmap::render::gpu::SHADER as RENDER;
    use graspmap::render::view::GpuView;
    let module = parse(RENDER, "render.wgsl");
    check_layout!(
        module,
        GpuView,
        "View",
        [
            center,
            radius,
            right,
            half_width,
            up,
            half_height,
            view,
            pixels_per_m,
            light,
            cut,
            background,
            width,
            grey,
            height
        ]
    );
    assert_eq!(
        const_in(RENDER, "FIELD_WIDTH").parse::<usize>().unwrap(),
        FIELD_WIDTH
    );
    assert_eq!(
        const_in(RENDER, "SPLAT_MIN_PX").parse::<f32>().unwrap(),
        graspmap::render::view::SPLAT_MIN_PX
    );
    assert_eq!(
        const_in(RENDER, "SPLAT_MAX_PX").parse::<f32>().unwrap(),
        graspmap::render::view::SPLAT_MAX_PX
    );
    assert_eq!(
        const_in(RENDER, "FIELD_HEIGHT").parse::<usize>().unwrap(),
        FIELD_HEIGHT
    );
}
