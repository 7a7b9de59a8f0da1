//! The intermediate textures: created when first needed, re-created only when the viewport
//! size, the depth storage format, the normal source or the adaptive path change.

use assao_model::uniforms::sizes;
use assao_model::{DepthPrecision, Stage};

/// Indices of the three AO arrays (R = AO, G = packed edges; 4 layers, Hw×Hh).
pub(crate) const PING: usize = 0;
pub(crate) const PONG: usize = 1;
pub(crate) const FINAL: usize = 2;
const AO_NAMES: [&str; 3] = ["assao_ao_ping", "assao_ao_pong", "assao_ao_final"];

/// What decides the set of intermediates and their sizes and formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Shape {
    pub viewport: [u32; 2],
    pub depth: DepthPrecision,
    pub reconstruct_normals: bool,
    /// Prepare deinterleaves the supplied normals (`bindings::slice_normals_in`).
    pub slice_normals: bool,
    pub adaptive: bool,
    /// Compute: storage textures; fragment: render attachments with single-layer views.
    pub stage: Stage,
}

pub(crate) struct Resources {
    pub shape: Shape,
    pub depths: wgpu::Texture,
    /// Every MIP level, for reading.
    pub depths_all: wgpu::TextureView,
    /// One view per MIP level (0..4), each a single-level array of the 4 slices.
    pub depths_level: Vec<wgpu::TextureView>,
    /// Fragment stage: `[level][slice]` single-layer views, the render targets.
    pub depth_targets: Vec<[wgpu::TextureView; 4]>,
    /// Compute stage with fewer than 4 depth levels: the 1×1 array the MIP chain binds for
    /// the levels it lacks (and never writes).
    pub depths_spare: Option<(wgpu::Texture, wgpu::TextureView)>,
    pub ao: [wgpu::Texture; 3],
    pub ao_views: [wgpu::TextureView; 3],
    /// Single-layer views of the AO arrays (`array * 4 + slice`): the one-time clear and the
    /// fragment stage's render targets.
    pub ao_layer_views: Vec<wgpu::TextureView>,
    pub normals: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// The decoded supplied normals, deinterleaved (4 layers, Hw×Hh): compute stage, normal
    /// edges.
    pub slice_normals: Option<(wgpu::Texture, wgpu::TextureView)>,
    /// Importance map and its pong (Qw×Qh), adaptive only.
    pub importance: Option<[(wgpu::Texture, wgpu::TextureView); 2]>,
    pub output: wgpu::Texture,
    pub output_view: wgpu::TextureView,
    /// Bytes of texture memory allocated (all MIP levels and layers).
    pub bytes: u64,
}

/// What one intermediate texture is.
struct Spec<'a> {
    label: &'a str,
    size: [u32; 2],
    layers: u32,
    mips: u32,
    format: wgpu::TextureFormat,
    /// Also a render attachment (for the one-time clear).
    render: bool,
    stage: Stage,
}

fn texture(device: &wgpu::Device, spec: Spec, bytes: &mut u64) -> wgpu::Texture {
    let Spec {
        label,
        size,
        layers,
        mips,
        format,
        render,
        stage,
    } = spec;
    let mut usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC;
    usage |= match stage {
        Stage::Compute => wgpu::TextureUsages::STORAGE_BINDING,
        Stage::Fragment => wgpu::TextureUsages::RENDER_ATTACHMENT,
    };
    if render {
        usage |= wgpu::TextureUsages::RENDER_ATTACHMENT;
    }
    let texel = format.block_copy_size(None).unwrap_or(4) as u64;
    for level in 0..mips {
        let w = (size[0] >> level).max(1) as u64;
        let h = (size[1] >> level).max(1) as u64;
        *bytes += w * h * layers as u64 * texel;
    }
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size[0],
            height: size[1],
            depth_or_array_layers: layers,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// A texture of `spec` and one view of all of it, both labelled `spec.label`.
fn with_view(
    device: &wgpu::Device,
    spec: Spec,
    dimension: wgpu::TextureViewDimension,
    bytes: &mut u64,
) -> (wgpu::Texture, wgpu::TextureView) {
    let label = spec.label;
    let t = texture(device, spec, bytes);
    let v = view(&t, label, dimension, None, None);
    (t, v)
}

fn view(
    texture: &wgpu::Texture,
    label: &str,
    dimension: wgpu::TextureViewDimension,
    mip: Option<u32>,
    layer: Option<u32>,
) -> wgpu::TextureView {
    texture.create_view(&wgpu::TextureViewDescriptor {
        label: Some(label),
        dimension: Some(dimension),
        base_mip_level: mip.unwrap_or(0),
        mip_level_count: mip.map(|_| 1),
        base_array_layer: layer.unwrap_or(0),
        array_layer_count: layer.map(|_| 1),
        ..Default::default()
    })
}

impl Resources {
    pub fn new(device: &wgpu::Device, shape: Shape) -> Resources {
        use wgpu::TextureViewDimension::{D2Array, D2};
        let [full, half, quarter] = sizes(shape.viewport);
        let mut bytes = 0;
        let depth_format = match shape.depth {
            DepthPrecision::F16 => wgpu::TextureFormat::R16Float,
            DepthPrecision::F32 => wgpu::TextureFormat::R32Float,
        };
        // Four levels (spec §1.1), or as many as a tiny half size has.
        let mips = assao_model::uniforms::depth_mip_levels(shape.viewport);
        let spec = |label, size, layers, mips, format, render| Spec {
            label,
            size,
            layers,
            mips,
            format,
            render,
            stage: shape.stage,
        };
        let depths = texture(
            device,
            spec("assao_depths", half, 4, mips, depth_format, false),
            &mut bytes,
        );
        let depths_all = view(&depths, "assao_depths_all", D2Array, None, None);
        let depths_level = (0..mips)
            .map(|k| view(&depths, "assao_depths_level", D2Array, Some(k), None))
            .collect();
        let depth_targets = match shape.stage {
            Stage::Compute => Vec::new(),
            Stage::Fragment => (0..mips)
                .map(|k| {
                    [0, 1, 2, 3].map(|l| view(&depths, "assao_depths_target", D2, Some(k), Some(l)))
                })
                .collect(),
        };
        let depths_spare = (shape.stage == Stage::Compute
            && mips < assao_model::kernel::DEPTH_MIP_LEVELS)
            .then(|| {
                with_view(
                    device,
                    spec("assao_depths_spare", [1, 1], 4, 1, depth_format, false),
                    D2Array,
                    &mut bytes,
                )
            });
        let rgba8 = wgpu::TextureFormat::Rgba8Unorm;
        let ao =
            AO_NAMES.map(|name| texture(device, spec(name, half, 4, 1, rgba8, true), &mut bytes));
        let ao_views = [0, 1, 2].map(|i| view(&ao[i], AO_NAMES[i], D2Array, None, None));
        let ao_layer_views = ao
            .iter()
            .flat_map(|t| (0..4).map(move |l| view(t, "assao_ao_layer", D2, None, Some(l))))
            .collect();
        let normals = shape.reconstruct_normals.then(|| {
            with_view(
                device,
                spec("assao_normals", full, 1, 1, rgba8, false),
                D2,
                &mut bytes,
            )
        });
        let slice_normals = shape.slice_normals.then(|| {
            let format =
                crate::pipelines::storage_format(assao_model::bindings::SLICE_NORMALS_FORMAT);
            with_view(
                device,
                spec("assao_slice_normals", half, 4, 1, format, false),
                D2Array,
                &mut bytes,
            )
        });
        let importance = shape.adaptive.then(|| {
            ["assao_importance", "assao_importance_pong"].map(|name| {
                with_view(
                    device,
                    spec(name, quarter, 1, 1, rgba8, false),
                    D2,
                    &mut bytes,
                )
            })
        });
        let output = texture(
            device,
            spec("assao_output", full, 1, 1, rgba8, true),
            &mut bytes,
        );
        let output_view = view(&output, "assao_output", D2, None, None);
        Resources {
            shape,
            depths,
            depths_all,
            depths_level,
            depth_targets,
            depths_spare,
            ao,
            ao_views,
            ao_layer_views,
            normals,
            slice_normals,
            importance,
            output,
            output_view,
            bytes,
        }
    }

    /// Clears every AO array to (1, 1) (unoccluded, no edges) and the output to 1, so that
    /// texels outside the scissor hold defined values (spec §5.9).
    pub fn record_clear(&self, encoder: &mut wgpu::CommandEncoder) {
        for view in self.ao_layer_views.iter().chain([&self.output_view]) {
            encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("assao_clear"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
        }
    }
}
