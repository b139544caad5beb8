//! The GPU renderer: `shaders/render.wgsl` drawn by wgpu's render pipeline into an
//! offscreen texture (no window, no surface) and read back. Its CPU twin is `cpu.rs`.

use super::view::{GpuView, Layers};
use crate::error::Result;
use crate::gpu::{AdapterFilter, AdapterSummary, Gpu};

/// The WGSL source of the renderer.
pub const SHADER: &str = include_str!("../../shaders/render.wgsl");

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A renderer that keeps its device and pipelines.
pub struct GpuRenderer {
    gpu: Gpu,
    layout: wgpu::BindGroupLayout,
    sphere: wgpu::RenderPipeline,
    points: wgpu::RenderPipeline,
    boxes: wgpu::RenderPipeline,
}

fn storage(binding: u32) -> wgpu::BindGroupLayoutEntry {
    crate::gpu::buffer_entry(
        binding,
        wgpu::ShaderStages::VERTEX_FRAGMENT,
        wgpu::BufferBindingType::Storage { read_only: true },
    )
}

impl GpuRenderer {
    /// Opens an adapter (see [`Gpu::open`]) and builds the three pipelines.
    pub fn new(filter: AdapterFilter, adapter: Option<&str>) -> Result<Self> {
        let gpu = Gpu::open(filter, adapter)?;
        let device = &gpu.device;
        let (layout, sphere, points, boxes) =
            gpu.checked("building the render pipelines", || {
                let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("render.wgsl"),
                    source: wgpu::ShaderSource::Wgsl(SHADER.into()),
                });
                let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("render"),
                    entries: &[
                        crate::gpu::buffer_entry(
                            0,
                            wgpu::ShaderStages::VERTEX_FRAGMENT,
                            wgpu::BufferBindingType::Uniform,
                        ),
                        storage(1),
                        storage(2),
                        storage(3),
                        storage(4),
                        storage(5),
                        storage(6),
                    ],
                });
                let pipeline_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("render"),
                        bind_group_layouts: &[Some(&layout)],
                        immediate_size: 0,
                    });
                let pipeline = |vs: &str, fs: &str, compare: wgpu::CompareFunction| {
                    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                        label: Some(vs),
                        layout: Some(&pipeline_layout),
                        vertex: wgpu::VertexState {
                            module: &module,
                            entry_point: Some(vs),
                            compilation_options: Default::default(),
                            buffers: &[],
                        },
                        primitive: wgpu::PrimitiveState {
                            cull_mode: None,
                            ..Default::default()
                        },
                        depth_stencil: Some(wgpu::DepthStencilState {
                            format: DEPTH_FORMAT,
                            depth_write_enabled: Some(true),
                            depth_compare: Some(compare),
                            stencil: Default::default(),
                            bias: Default::default(),
                        }),
                        multisample: Default::default(),
                        fragment: Some(wgpu::FragmentState {
                            module: &module,
                            entry_point: Some(fs),
                            compilation_options: Default::default(),
                            targets: &[Some(wgpu::ColorTargetState {
                                format: COLOR_FORMAT,
                                blend: None,
                                write_mask: wgpu::ColorWrites::ALL,
                            })],
                        }),
                        multiview_mask: None,
                        cache: None,
                    })
                };
                (
                    layout.clone(),
                    pipeline(
                        "sphere_vertex",
                        "sphere_fragment",
                        wgpu::CompareFunction::Always,
                    ),
                    pipeline(
                        "point_vertex",
                        "point_fragment",
                        wgpu::CompareFunction::Less,
                    ),
                    pipeline("box_vertex", "box_fragment", wgpu::CompareFunction::Less),
                )
            })?;
        Ok(GpuRenderer {
            gpu,
            layout,
            sphere,
            points,
            boxes,
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.gpu.adapter
    }

    /// One view of `layers` as RGBA bytes, `width × height`, the picture `cpu::draw` draws.
    pub fn draw(&self, view: &GpuView, layers: &Layers<'_>) -> Result<Vec<u8>> {
        let (lut, points) = (layers.lut, layers.points);
        let empty = super::field::Field::empty();
        let field = layers.field.unwrap_or(&empty);
        let (w, h) = (view.width as u32, view.height as u32);
        let device = &self.gpu.device;
        let padded = (w * 4).div_ceil(256) * 256;
        let output = self.gpu.checked("rendering", || {
            let init =
                |label: &str, contents: &[u8], usage| self.gpu.buffer_init(label, contents, usage);
            let lut4: Vec<[f32; 4]> = lut.iter().map(|c| [c[0], c[1], c[2], 1.0]).collect();
            let mut p4: Vec<[f32; 4]> = points
                .iter()
                .zip(layers.radii)
                .map(|(p, r)| p.extend(*r).to_array())
                .collect();
            let mut n4: Vec<[f32; 4]> = layers
                .normals
                .iter()
                .map(|n| n.extend(0.0).to_array())
                .collect();
            let mut c4: Vec<[f32; 4]> = layers
                .colors
                .iter()
                .map(|c| [c[0], c[1], c[2], 1.0])
                .collect();
            if p4.is_empty() {
                p4.push([0.0; 4]);
                n4.push([0.0; 4]);
                c4.push([0.0; 4]);
            }
            let mut t4: Vec<[f32; 4]> = layers.triangles.iter().flat_map(|t| t.to_gpu()).collect();
            if t4.is_empty() {
                t4.extend([[0.0; 4]; 4]);
            }
            let uniform = init(
                "view",
                bytemuck::bytes_of(view),
                wgpu::BufferUsages::UNIFORM,
            );
            let field_buffer = init(
                "field",
                bytemuck::cast_slice(&field.cells),
                wgpu::BufferUsages::STORAGE,
            );
            let lut_buffer = init(
                "lut",
                bytemuck::cast_slice(&lut4),
                wgpu::BufferUsages::STORAGE,
            );
            let point_buffer = init(
                "points",
                bytemuck::cast_slice(&p4),
                wgpu::BufferUsages::STORAGE,
            );
            let normal_buffer = init(
                "normals",
                bytemuck::cast_slice(&n4),
                wgpu::BufferUsages::STORAGE,
            );
            let color_buffer = init(
                "colors",
                bytemuck::cast_slice(&c4),
                wgpu::BufferUsages::STORAGE,
            );
            let triangle_buffer = init(
                "triangles",
                bytemuck::cast_slice(&t4),
                wgpu::BufferUsages::STORAGE,
            );
            let group = self.gpu.bind_buffers(
                "render",
                &self.layout,
                &[
                    &uniform,
                    &field_buffer,
                    &lut_buffer,
                    &point_buffer,
                    &normal_buffer,
                    &color_buffer,
                    &triangle_buffer,
                ],
            );
            let size = wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            };
            let texture = |format, usage| {
                device.create_texture(&wgpu::TextureDescriptor {
                    label: None,
                    size,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
            };
            let color = texture(
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            );
            let depth = texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT);
            let (color_view, depth_view) = (
                color.create_view(&Default::default()),
                depth.create_view(&Default::default()),
            );
            let output = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("picture"),
                size: (padded * h) as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("render"),
            });
            {
                let bg = view.background;
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("render"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &color_view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: bg[0] as f64,
                                g: bg[1] as f64,
                                b: bg[2] as f64,
                                a: 1.0,
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_bind_group(0, &group, &[]);
                if layers.field.is_some() {
                    pass.set_pipeline(&self.sphere);
                    pass.draw(0..3, 0..1);
                }
                if !points.is_empty() {
                    pass.set_pipeline(&self.points);
                    pass.draw(0..6, 0..points.len() as u32);
                }
                if !layers.triangles.is_empty() {
                    pass.set_pipeline(&self.boxes);
                    pass.draw(0..3 * layers.triangles.len() as u32, 0..1);
                }
            }
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &color,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &output,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded),
                        rows_per_image: Some(h),
                    },
                },
                size,
            );
            self.gpu.queue.submit([encoder.finish()]);
            output
        })?;
        let bytes = self.gpu.read_back(&output, (padded * h) as u64)?;
        Ok(bytes
            .chunks(padded as usize)
            .flat_map(|row| row[..(w * 4) as usize].to_vec())
            .collect())
    }
}
