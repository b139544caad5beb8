//! The GPU scorer: pipelines and dispatch of `shaders/score.wgsl`, whose CPU twin is
//! `cpu.rs`; the structs it shares with the shader are in `layout.rs`. A [`GpuScorer`]
//! keeps its device, pipelines and buffers, so that a planner can score new clouds and new
//! pose sets without rebuilding them.

use glam::Vec3;

mod layout;

pub use layout::{
    GpuChunk, GpuHoldTerm, GpuNode, GpuParams, GpuPose, GpuResult, GpuState, STATUS_CODES,
    WORKGROUP_SIZE,
};

use super::cpu::Regions;
use super::measures::Derived;
use super::robust::Noise;
use super::scene::{Scene, Tree, BLOCK};
pub use super::scene::{DEFAULT_CHUNK_BLOCKS, KIND_OBJECT};
use super::{PoseResult, ScoreParams};
use crate::error::{Error, Result};
use crate::gpu::{AdapterFilter, AdapterSummary, Gpu};
use crate::poses::Pose;
use crate::views::depth::{Camera, FAR, MAX_CAMERAS};

/// The WGSL source of the scorer.
pub const SHADER: &str = include_str!("../../../shaders/score.wgsl");

/// A locality key for a pose: the approach and closing axes, 5 bits per component,
/// interleaved (a 30-bit Morton code), so that sorted poses have similar frames.
fn frame_key(pose: &Pose) -> u32 {
    let f = pose.frame();
    let q = |v: f32| (((v + 1.0) * 15.99) as u32).min(31);
    let parts = [q(f.a.x), q(f.a.y), q(f.a.z), q(f.c.x), q(f.c.y), q(f.c.z)];
    let mut key = 0u32;
    for bit in (0..5).rev() {
        for p in parts {
            key = (key << 1) | ((p >> bit) & 1);
        }
    }
    key
}

/// Slots (poses and noise samples, one invocation each; results read back per batch) per
/// batch at most by default: about a million evaluations in flight, enough to fill a large
/// card, clamped to the adapter's binding and dispatch limits (≈ 932 000 on lavapipe).
pub const DEFAULT_BATCH_POSES: u32 = 1 << 20;
/// A batch holds at most this many slot-point pairs (but never fewer than
/// [`MIN_BATCH_SLOTS`] slots), so that a batch of a dense cloud on a slow adapter still ends
/// well inside the device's wait limit.
pub const BATCH_PAIRS: u64 = 1 << 34;
/// Slots per batch at least (unless the batch size asked for is smaller).
pub const MIN_BATCH_SLOTS: u32 = 32768;
/// Slots the pose buffers are first made for; they grow to a batch as maps need.
const INITIAL_SLOTS: u32 = 4096;

struct SceneBuffers {
    params: GpuParams,
    points: usize,
    params_buffer: wgpu::Buffer,
    blocks_buffer: wgpu::Buffer,
    group0: wgpu::BindGroup,
    chunks: Vec<wgpu::BindGroup>,
    views: wgpu::BindGroup,
}

/// The per-slot buffers of a batch (a slot is a pose or one of its noise samples).
struct PoseBuffers {
    capacity: u32,
    poses: wgpu::Buffer,
    states: wgpu::Buffer,
    results: wgpu::Buffer,
    reach: wgpu::Buffer,
}

impl PoseBuffers {
    fn new(gpu: &Gpu, capacity: u32) -> Result<Self> {
        let buffer = |label: &str, size: usize, usage: wgpu::BufferUsages| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: capacity as u64 * size as u64,
                usage,
                mapped_at_creation: false,
            })
        };
        gpu.checked("allocating pose buffers", || {
            let st = wgpu::BufferUsages::STORAGE;
            let dst = wgpu::BufferUsages::COPY_DST;
            PoseBuffers {
                capacity,
                poses: buffer("poses", std::mem::size_of::<GpuPose>(), st | dst),
                states: buffer("states", std::mem::size_of::<GpuState>(), st),
                results: buffer(
                    "results",
                    std::mem::size_of::<GpuResult>(),
                    st | wgpu::BufferUsages::COPY_SRC,
                ),
                reach: buffer("reach", 4, st | dst),
            }
        })
    }
}

/// Binding 0 of group 0, over the scene's parameters and blocks and the slot buffers.
fn bind_run(
    gpu: &Gpu,
    layout: &wgpu::BindGroupLayout,
    params: &wgpu::Buffer,
    blocks: &wgpu::Buffer,
    b: &PoseBuffers,
) -> wgpu::BindGroup {
    gpu.bind_buffers(
        "score: run",
        layout,
        &[params, blocks, &b.poses, &b.states, &b.results, &b.reach],
    )
}

/// Storage buffers the scorer binds per shader stage (one more than WebGPU's default 8).
pub const STORAGE_BINDINGS: u32 = 9;

/// Loop iterations one invocation may take in a dispatch of a box gripper's `extremes`,
/// far below the 65 535 after which llvmpipe silently stops an invocation.
pub const BOX_LOOP_BUDGET: u32 = 40_000;

/// Blocks per chunk for a gripper of `boxes` boxes (`u32::MAX` for the jaw): per block, two
/// walk steps, the three groups' and every box's sphere test, the jaw's point loop (which
/// llvmpipe may step through under an empty mask) and every point's loop over every box,
/// worst case, within [`BOX_LOOP_BUDGET`].
pub fn box_chunk_blocks(boxes: u32) -> u32 {
    if boxes == 0 {
        return u32::MAX;
    }
    let block = BLOCK as u32;
    (BOX_LOOP_BUDGET / (2 + 3 + boxes + block + block * (1 + boxes))).max(1)
}

/// The `hand` binding's bytes: the box gripper's groups and boxes (SPEC §14), or one empty
/// box for the jaw (a binding cannot be empty).
fn hand_bytes(solid: Option<&crate::gripper::Solid>) -> Vec<u8> {
    use crate::gripper::{BoxGroup, SolidBox};
    let (groups, boxes) = match solid {
        Some(s) => (s.groups, s.boxes.clone()),
        None => (
            [BoxGroup::default(); crate::gripper::GROUPS],
            vec![SolidBox::default()],
        ),
    };
    let mut bytes = bytemuck::cast_slice(&groups).to_vec();
    bytes.extend_from_slice(bytemuck::cast_slice(&boxes));
    bytes
}

/// A GPU scorer that keeps its device, pipelines and pose buffers between calls.
pub struct GpuScorer {
    gpu: Gpu,
    layout1: wgpu::BindGroupLayout,
    layout0: wgpu::BindGroupLayout,
    layout2: wgpu::BindGroupLayout,
    extremes: wgpu::ComputePipeline,
    occlusion: wgpu::ComputePipeline,
    patches: wgpu::ComputePipeline,
    finish: wgpu::ComputePipeline,
    reduce: wgpu::ComputePipeline,
    chunk_blocks: u32,
    batch: u32,
    buffers: PoseBuffers,
    scene: Option<SceneBuffers>,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    crate::gpu::buffer_entry(
        binding,
        wgpu::ShaderStages::COMPUTE,
        wgpu::BufferBindingType::Storage { read_only },
    )
}

fn uniform(binding: u32) -> wgpu::BindGroupLayoutEntry {
    crate::gpu::buffer_entry(
        binding,
        wgpu::ShaderStages::COMPUTE,
        wgpu::BufferBindingType::Uniform,
    )
}

/// Runs `pipeline` over `n` poses once per chunk of blocks.
fn dispatch_chunks(
    pass: &mut wgpu::ComputePass<'_>,
    pipeline: &wgpu::ComputePipeline,
    chunks: &[wgpu::BindGroup],
    n: u32,
) {
    pass.set_pipeline(pipeline);
    for chunk in chunks {
        pass.set_bind_group(1, chunk, &[]);
        pass.dispatch_workgroups(n.div_ceil(WORKGROUP_SIZE), 1, 1);
    }
}

impl GpuScorer {
    /// Opens an adapter (see [`Gpu::open`]) and builds the pipelines.
    pub fn new(filter: AdapterFilter, adapter: Option<&str>) -> Result<Self> {
        Self::with_sizes(filter, adapter, DEFAULT_CHUNK_BLOCKS, DEFAULT_BATCH_POSES)
    }

    /// Like [`GpuScorer::new`] with chosen chunk and batch sizes (both clamped to the
    /// device's limits); small sizes exercise the chunking in tests.
    pub fn with_sizes(
        filter: AdapterFilter,
        adapter: Option<&str>,
        chunk_blocks: u32,
        batch: u32,
    ) -> Result<Self> {
        let gpu = Gpu::open(filter, adapter)?;
        let limits = &gpu.limits;
        if limits.max_storage_buffers_per_shader_stage < STORAGE_BINDINGS {
            return Err(Error::Gpu(format!(
                "the adapter binds {} storage buffers per shader stage; the scorer needs {STORAGE_BINDINGS}",
                limits.max_storage_buffers_per_shader_stage
            )));
        }
        let point_bytes = (BLOCK * 16) as u64;
        let binding_limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let chunk_blocks = chunk_blocks.clamp(1, (binding_limit / point_bytes).max(1) as u32);
        let result_bytes = std::mem::size_of::<GpuResult>() as u64;
        let batch = batch
            .clamp(
                1,
                limits
                    .max_compute_workgroups_per_dimension
                    .saturating_mul(WORKGROUP_SIZE),
            )
            .min((binding_limit / result_bytes) as u32);
        let device = &gpu.device;
        let (layout0, layout1, layout2, extremes, occlusion, patches, finish, reduce) = gpu
            .checked("building the scorer pipelines", || {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("score.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(SHADER.into()),
                });
                let layout0 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("score: run"),
                    entries: &[
                        uniform(0),
                        storage(1, true),
                        storage(2, true),
                        storage(3, false),
                        storage(4, false),
                        storage(5, true),
                    ],
                });
                let layout1 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("score: chunk"),
                    entries: &[uniform(0), storage(1, true), storage(2, true)],
                });
                let layout2 = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("score: views"),
                    entries: &[uniform(0), storage(1, true), storage(2, true)],
                });
                let pipeline_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("score"),
                        bind_group_layouts: &[Some(&layout0), Some(&layout1), Some(&layout2)],
                        immediate_size: 0,
                    });
                let pipeline = |entry: &str| {
                    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(entry),
                        layout: Some(&pipeline_layout),
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: Default::default(),
                        cache: None,
                    })
                };
                (
                    layout0.clone(),
                    layout1.clone(),
                    layout2.clone(),
                    pipeline("extremes"),
                    pipeline("occlusion"),
                    pipeline("patches"),
                    pipeline("finish"),
                    pipeline("reduce"),
                )
            })?;
        let buffers = PoseBuffers::new(&gpu, batch.min(INITIAL_SLOTS))?;
        Ok(GpuScorer {
            gpu,
            layout0,
            layout1,
            layout2,
            extremes,
            occlusion,
            patches,
            finish,
            reduce,
            chunk_blocks,
            batch,
            buffers,
            scene: None,
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.gpu.adapter
    }

    /// Uploads a scene and its parameters; later calls to [`GpuScorer::score`] use them.
    pub fn set_scene(&mut self, scene: &Scene, params: &ScoreParams) -> Result<()> {
        params.validate()?;
        let r = Regions::new(params);
        let derived = Derived::new(params);
        let hold = crate::score::hold::HoldDerived::new(params.mu, &params.gripper, &params.hold);
        let mut terms = [GpuHoldTerm::default(); crate::score::hold::MAX_HOLD_TERMS];
        for (slot, t) in terms.iter_mut().zip(&params.hold.model.terms) {
            *slot = GpuHoldTerm::new(t);
        }
        let gpu_params = GpuParams {
            h: r.h,
            outer: r.outer,
            half_finger_width: r.half_finger_width,
            half_palm_width: r.half_palm_width,
            length: r.length,
            palm_depth: r.palm_depth,
            friction: derived.friction,
            depth: params.contact_depth,
            com: params.com.to_array(),
            half_feature: derived.half_feature,
            peduncle: params.peduncle.to_array(),
            pose_count: 0,
            camera_count: scene.views.cameras.len() as u32,
            margin: scene.views.margin,
            strict: scene.views.strict as u32,
            samples: 0,
            z0: r.z0,
            box_count: r.solid.map_or(0, |s| s.boxes.len() as u32),
            has_plane: scene.plane.is_some() as u32,
            _pad: 0,
            plane: scene.plane.map_or([0.0; 4], |p| p.to_array()),
            gravity: params.hold.gravity.to_array(),
            hold_bias: params.hold.model.bias,
            grip_ratio: hold.grip_ratio,
            torque_scale: hold.torque_scale,
            tips: hold.tips,
            hold_terms: params.hold.model.terms.len() as u32,
            terms,
        };
        let hand = hand_bytes(r.solid);
        let views = &scene.views;
        if views.cameras.len() > MAX_CAMERAS {
            return Err(Error::Gpu(format!(
                "at most {MAX_CAMERAS} cameras, got {}",
                views.cameras.len()
            )));
        }
        let limits = &self.gpu.limits;
        let image_bytes = (views.images.len() * 4) as u64;
        if image_bytes
            > limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size)
        {
            return Err(Error::Gpu(format!(
                "the cameras' depth images take {image_bytes} bytes, more than this adapter binds at once ({}); choose a larger `camera_pixel`",
                limits.max_storage_buffer_binding_size
            )));
        }
        let rebuilt;
        let chunk_blocks = self
            .chunk_blocks
            .min(box_chunk_blocks(gpu_params.box_count));
        let forest = if scene.forest.chunk == chunk_blocks
            || scene
                .forest
                .trees
                .iter()
                .all(|t| t.block_end - t.block_begin <= chunk_blocks)
        {
            &scene.forest
        } else {
            rebuilt = scene.forest(chunk_blocks);
            &rebuilt
        };
        let mut nodes: Vec<GpuNode> = forest.nodes.iter().map(GpuNode::new).collect();
        if nodes.is_empty() {
            // A scene without points still needs a non-empty binding.
            nodes.push(GpuNode::default());
        }
        // A scene without points still resets the states in one empty chunk.
        let trees: Vec<Tree> = if forest.trees.is_empty() {
            vec![Tree::default()]
        } else {
            forest.trees.clone()
        };
        let scene_buffers = self.gpu.checked("uploading the cloud", || {
            let init =
                |label: &str, contents: &[u8], usage| self.gpu.buffer_init(label, contents, usage);
            let params_buffer = init(
                "params",
                bytemuck::bytes_of(&gpu_params),
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            );
            let blocks_buffer = init(
                "nodes",
                bytemuck::cast_slice(&nodes),
                wgpu::BufferUsages::STORAGE,
            );
            let group0 = bind_run(
                &self.gpu,
                &self.layout0,
                &params_buffer,
                &blocks_buffer,
                &self.buffers,
            );
            let mut chunks = Vec::new();
            for (k, tree) in trees.iter().enumerate() {
                let (begin, end) = (tree.block_begin, tree.block_end);
                let slots = ((end - begin) as usize * BLOCK).max(BLOCK);
                let mut points = vec![[0f32; 4]; slots];
                let mut normals = vec![[0f32; 4]; slots];
                for (j, index) in (begin..end).enumerate() {
                    let b = scene.block(index);
                    for m in 0..b.len as usize {
                        let i = b.start as usize + m;
                        points[j * BLOCK + m] = [scene.x[i], scene.y[i], scene.z[i], 0.0];
                        if tree.kind == KIND_OBJECT {
                            normals[j * BLOCK + m] = scene.normals[i].extend(0.0).to_array();
                        }
                    }
                }
                let chunk = GpuChunk {
                    block_begin: begin,
                    block_end: end,
                    first: (k == 0) as u32,
                    root: tree.root,
                };
                let chunk_buffer = init(
                    "chunk",
                    bytemuck::bytes_of(&chunk),
                    wgpu::BufferUsages::UNIFORM,
                );
                let points_buffer = init(
                    "points",
                    bytemuck::cast_slice(&points),
                    wgpu::BufferUsages::STORAGE,
                );
                let normals_buffer = init(
                    "normals",
                    bytemuck::cast_slice(&normals),
                    wgpu::BufferUsages::STORAGE,
                );
                chunks.push(self.gpu.bind_buffers(
                    "score: chunk",
                    &self.layout1,
                    &[&chunk_buffer, &points_buffer, &normals_buffer],
                ));
            }
            let mut cameras = [Camera::default(); MAX_CAMERAS];
            cameras[..views.cameras.len()].copy_from_slice(&views.cameras);
            let cameras_buffer = init(
                "cameras",
                bytemuck::cast_slice(&cameras),
                wgpu::BufferUsages::UNIFORM,
            );
            let images: &[f32] = if views.images.is_empty() {
                &[FAR]
            } else {
                &views.images
            };
            let images_buffer = init(
                "depth images",
                bytemuck::cast_slice(images),
                wgpu::BufferUsages::STORAGE,
            );
            let hand_buffer = init("hand", &hand, wgpu::BufferUsages::STORAGE);
            let views = self.gpu.bind_buffers(
                "score: views",
                &self.layout2,
                &[&cameras_buffer, &images_buffer, &hand_buffer],
            );
            SceneBuffers {
                params: gpu_params,
                points: scene.total_points(),
                params_buffer,
                blocks_buffer,
                group0,
                chunks,
                views,
            }
        })?;
        self.scene = Some(scene_buffers);
        Ok(())
    }

    /// Makes room for `slots` slots per batch.
    fn ensure_capacity(&mut self, slots: u32) -> Result<()> {
        if slots <= self.buffers.capacity {
            return Ok(());
        }
        self.buffers = PoseBuffers::new(&self.gpu, slots)?;
        if let Some(scene) = &mut self.scene {
            scene.group0 = bind_run(
                &self.gpu,
                &self.layout0,
                &scene.params_buffer,
                &scene.blocks_buffer,
                &self.buffers,
            );
        }
        Ok(())
    }

    /// Scores `poses` against the current scene, batch by batch; `progress` gets the number
    /// of poses done. With `noise`, each pose's samples are scored in the same dispatches as
    /// extra slots and reduced on the device (`reduce`), so that only the poses' own results
    /// come back, their [`PoseResult::robust`] filled. Poses are dispatched in an order where
    /// neighbouring invocations have similar frames (so they skip the same blocks and stay
    /// coherent), and the results are returned in the input order.
    pub fn score(
        &mut self,
        poses: &[Pose],
        noise: Option<&Noise>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PoseResult>> {
        let mut order: Vec<u32> = (0..poses.len() as u32).collect();
        order.sort_by_cached_key(|&i| frame_key(&poses[i as usize]));
        let sorted: Vec<Pose> = order.iter().map(|&i| poses[i as usize]).collect();
        let results = self.score_in_order(&sorted, noise, progress)?;
        let mut out = vec![PoseResult::default(); poses.len()];
        for (&i, r) in order.iter().zip(results) {
            out[i as usize] = r;
        }
        Ok(out)
    }

    fn score_in_order(
        &mut self,
        poses: &[Pose],
        noise: Option<&Noise>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PoseResult>> {
        let samples = noise.map_or(0, Noise::samples);
        let points = self
            .scene
            .as_ref()
            .ok_or_else(|| Error::Gpu("no scene uploaded (call set_scene first)".into()))?
            .points;
        let slots = (BATCH_PAIRS / points.max(1) as u64)
            .clamp(MIN_BATCH_SLOTS as u64, u32::MAX as u64) as u32;
        let slots = slots.min(self.batch);
        let per_batch = (slots as usize / (samples + 1))
            .max(1)
            .min(poses.len().max(1));
        self.ensure_capacity((per_batch * (samples + 1)) as u32)?;
        let scene = self.scene.as_mut().expect("checked above");
        let com = Vec3::from(scene.params.com);
        let frame = |p: &Pose| {
            let f = p.frame();
            let o = f.origin;
            GpuPose {
                c: f.c.extend(f.c.dot(o)).to_array(),
                b: f.b.extend(f.b.dot(o)).to_array(),
                a: f.a.extend(f.a.dot(o)).to_array(),
            }
        };
        let mut out = Vec::with_capacity(poses.len());
        for batch in poses.chunks(per_batch) {
            let n = (batch.len() * (samples + 1)) as u32;
            let mut frames: Vec<GpuPose> = Vec::with_capacity(n as usize);
            let mut reach = vec![1u32; n as usize];
            frames.extend(batch.iter().map(frame));
            if let Some(noise) = noise {
                for pose in batch {
                    for perturbation in &noise.perturbations {
                        let sample = perturbation.apply(pose);
                        reach[frames.len()] = noise.reachable(com, &sample) as u32;
                        frames.push(frame(&sample));
                    }
                }
            }
            scene.params.pose_count = n;
            scene.params.samples = samples as u32;
            let gpu = &self.gpu;
            let b = &self.buffers;
            gpu.checked("scoring a batch of poses", || {
                gpu.queue
                    .write_buffer(&scene.params_buffer, 0, bytemuck::bytes_of(&scene.params));
                gpu.queue
                    .write_buffer(&b.poses, 0, bytemuck::cast_slice(&frames));
                gpu.queue
                    .write_buffer(&b.reach, 0, bytemuck::cast_slice(&reach));
                let mut encoder =
                    gpu.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("score"),
                        });
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("score"),
                        timestamp_writes: None,
                    });
                    pass.set_bind_group(0, &scene.group0, &[]);
                    pass.set_bind_group(2, &scene.views, &[]);
                    dispatch_chunks(&mut pass, &self.extremes, &scene.chunks, n);
                    if scene.params.camera_count > 0 {
                        pass.set_pipeline(&self.occlusion);
                        pass.dispatch_workgroups(n.div_ceil(WORKGROUP_SIZE), 1, 1);
                    }
                    dispatch_chunks(&mut pass, &self.patches, &scene.chunks, n);
                    pass.set_pipeline(&self.finish);
                    pass.dispatch_workgroups(n.div_ceil(WORKGROUP_SIZE), 1, 1);
                    if samples > 0 {
                        pass.set_pipeline(&self.reduce);
                        pass.dispatch_workgroups(
                            (batch.len() as u32).div_ceil(WORKGROUP_SIZE),
                            1,
                            1,
                        );
                    }
                }
                gpu.queue.submit([encoder.finish()]);
            })?;
            let bytes = gpu.read_back(
                &b.results,
                batch.len() as u64 * std::mem::size_of::<GpuResult>() as u64,
            )?;
            for r in bytemuck::cast_slice::<u8, GpuResult>(&bytes) {
                out.push(r.to_result()?);
            }
            progress(out.len());
        }
        Ok(out)
    }
}
