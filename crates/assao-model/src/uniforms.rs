//! Packing the `Constants` uniform buffer (see [`crate::constants`]) from a preset, settings and
//! per-frame inputs: the CPU-side derivations of spec §3, with the §8 guards. Every field is
//! written by name at the offset the layout table gives, so the bytes cannot drift from the
//! WGSL struct.

use crate::constants::{self, FieldType};
use crate::settings::SettingError;
use crate::{kernel, DepthPrecision, NormalSource, Preset, Settings};

/// Why a projection matrix cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProjectionError {
    #[error("the projection matrix has a non-finite element")]
    NotFinite,
    #[error("the projection is orthographic (row 3 is (0, 0, 0, 1)); ASSAO needs a perspective projection (spec §3.2)")]
    Orthographic,
    #[error("the projection flips Y or X (P00 = {0}, P11 = {1}); both must be positive (spec §8 item 2)")]
    Flipped(f32, f32),
    #[error("the projection's depth terms are degenerate (P22 = {0}, P23 = {1})")]
    DegenerateDepth(f32, f32),
    #[error("the projection's {what} is {value:e}, outside 2^-60..=2^60 ({:e} to {:e}), where the effect's f32 arithmetic (which squares view-space distances) stays normal", VIEW_RANGE.0, VIEW_RANGE.1)]
    OutOfRange { what: &'static str, value: f32 },
}

/// The magnitudes a view-space quantity may have (the tangents of the half field of view, the
/// near plane's depth): their squares, which the effect forms, stay normal f32 numbers.
pub const VIEW_RANGE: (f32, f32) = (1.0 / (1u64 << 60) as f32, (1u64 << 60) as f32);

/// What the shaders need of a perspective projection with [0, 1] clip depth (D3D, Vulkan,
/// WebGPU, Metal): left- or right-handed, standard or reversed Z, finite or infinite far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// View depth of a stored depth d: `mul / (add - d)` (spec §3.2).
    pub depth_mul: f32,
    pub depth_add: f32,
    /// (1/P00, 1/P11) = tan of the half field of view.
    pub tan_half_fov: [f32; 2],
}

/// The clip-space depth range a projection matrix produces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ClipDepth {
    /// D3D, Vulkan, Metal, WebGPU: z/w in [0, 1], stored as is.
    #[default]
    ZeroToOne,
    /// OpenGL's default: z/w in [-1, 1], stored as 0.5 z/w + 0.5 (glDepthRange(0, 1)).
    NegativeOneToOne,
}

impl ClipDepth {
    /// The [0, 1] matrix (four columns) that yields the depth stored by a matrix of this
    /// convention: unchanged for [`ClipDepth::ZeroToOne`]; for OpenGL's [−1, 1], row 2 becomes
    /// (row 2 + row 3) / 2 (stored depth = 0.5 z/w + 0.5).
    pub fn zero_to_one(self, mut m: [[f32; 4]; 4]) -> [[f32; 4]; 4] {
        if self == ClipDepth::NegativeOneToOne {
            for column in &mut m {
                column[2] = 0.5 * (column[2] + column[3]);
            }
        }
        m
    }
}

impl Projection {
    /// As [`Projection::from_columns`], for a matrix of either clip-depth convention: an
    /// OpenGL-style matrix is first turned into the [0, 1] matrix that yields the stored depth
    /// (row 2 becomes (row 2 + row 3) / 2).
    pub fn from_columns_clip(
        m: [[f32; 4]; 4],
        clip: ClipDepth,
    ) -> Result<Projection, ProjectionError> {
        Self::from_columns(clip.zero_to_one(m))
    }

    /// From a matrix mapping column vectors, `clip = m * view`, given as four columns (glam's
    /// and WGSL's layout). Only P00, P11, P22, P23 and row 3 are read; off-centre terms are
    /// ignored (spec §3.2).
    pub fn from_columns(m: [[f32; 4]; 4]) -> Result<Projection, ProjectionError> {
        if m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(ProjectionError::NotFinite);
        }
        let at = |row: usize, col: usize| m[col][row];
        if at(3, 2) == 0.0 {
            return Err(ProjectionError::Orthographic);
        }
        let (p00, p11) = (at(0, 0), at(1, 1));
        if !(p00 > 0.0 && p11 > 0.0) {
            return Err(ProjectionError::Flipped(p00, p11));
        }
        let (a, b) = (at(2, 2), at(2, 3));
        let mul = -b;
        let mut add = a;
        if mul * add < 0.0 {
            add = -add;
        }
        if mul == 0.0 {
            return Err(ProjectionError::DegenerateDepth(a, b));
        }
        let projection = Projection {
            depth_mul: mul,
            depth_add: add,
            tan_half_fov: [1.0 / p00, 1.0 / p11],
        };
        let in_range = |what, value: f32| {
            if value.is_finite() && (VIEW_RANGE.0..=VIEW_RANGE.1).contains(&value.abs()) {
                Ok(())
            } else {
                Err(ProjectionError::OutOfRange { what, value })
            }
        };
        in_range("tan(fov x / 2) (1 / P00)", projection.tan_half_fov[0])?;
        in_range("tan(fov y / 2) (1 / P11)", projection.tan_half_fov[1])?;
        // The near plane is the nearer of the two depth ends (0 and 1) in front of the camera;
        // the other is the far plane, which may be infinite.
        let near = [0.0, 1.0]
            .map(|d| projection.view_depth(d))
            .into_iter()
            .filter(|z| *z > 0.0)
            .fold(f32::INFINITY, f32::min);
        in_range("near plane's view depth", near)?;
        Ok(projection)
    }

    /// Linear view depth of a stored depth (the shader's formula, without the sky guard).
    pub fn view_depth(&self, d: f32) -> f32 {
        self.depth_mul / (self.depth_add - d)
    }
}

/// Per-frame inputs that reach the uniform buffer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameInputs {
    /// W, H in pixels.
    pub viewport: [u32; 2],
    /// (left, top, right, bottom) in full-resolution pixels; `None` (or right or bottom 0)
    /// means the whole viewport (spec §2.2).
    pub scissor: Option<[u32; 4]>,
    pub projection: Projection,
    pub normals: NormalSource,
    /// Supplied normals decode as `enc * mul + add`; ignored when reconstructed.
    pub normals_unpack: [f32; 2],
    /// Applied to supplied normals, as three columns; ignored when reconstructed.
    pub normals_world_to_view: [[f32; 3]; 3],
    pub depth: DepthPrecision,
}

/// The largest supported viewport side: keeps the load counter below 2^32 (spec §8 item 14).
pub const MAX_VIEWPORT: u32 = 16384;

/// An input outside what the effect supports.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InputError {
    #[error(transparent)]
    Setting(#[from] SettingError),
    #[error("viewport {0}x{1} is outside the supported range 1..={MAX_VIEWPORT} on each side")]
    Viewport(u32, u32),
    #[error("scissor {0:?} (left, top, right, bottom) has left > right or top > bottom; right or bottom 0 means the whole viewport (spec §2.2)")]
    Scissor([u32; 4]),
}

/// The scissor, if any, is in order: left ≤ right and top ≤ bottom, unless right or bottom
/// is 0 (the whole viewport, spec §2.2).
pub fn check_scissor(scissor: Option<[u32; 4]>) -> Result<(), InputError> {
    match scissor {
        Some(s @ [l, t, r, b]) if r != 0 && b != 0 && (l > r || t > b) => {
            Err(InputError::Scissor(s))
        }
        _ => Ok(()),
    }
}

/// The viewport is in the supported range, 1..=[`MAX_VIEWPORT`] a side.
pub fn check_viewport(viewport: [u32; 2]) -> Result<(), InputError> {
    let [w, h] = viewport;
    if (1..=MAX_VIEWPORT).contains(&w) && (1..=MAX_VIEWPORT).contains(&h) {
        Ok(())
    } else {
        Err(InputError::Viewport(w, h))
    }
}

/// Sizes derived from the viewport: full, half (⌈/2⌉) and quarter (⌈half/2⌉).
pub fn sizes(viewport: [u32; 2]) -> [[u32; 2]; 3] {
    let half = [viewport[0].div_ceil(2), viewport[1].div_ceil(2)];
    let quarter = [half[0].div_ceil(2), half[1].div_ceil(2)];
    [viewport, half, quarter]
}

/// MIP levels of the deinterleaved depths: [`kernel::DEPTH_MIP_LEVELS`], or fewer when the
/// half size is below 8 texels (a texture's MIP chain ends at 1×1).
pub fn depth_mip_levels(viewport: [u32; 2]) -> u32 {
    let [_, half, _] = sizes(viewport);
    let full_chain = 32 - half[0].max(half[1]).leading_zeros();
    kernel::DEPTH_MIP_LEVELS.min(full_chain)
}

/// (full-resolution scissor, half-resolution scissor), each `[min x, min y, max x, max y]`
/// with exclusive maxima (spec §5.9).
pub fn scissors(viewport: [u32; 2], scissor: Option<[u32; 4]>) -> ([u32; 4], [u32; 4]) {
    let [w, h] = viewport;
    let [_, [hw, hh], _] = sizes(viewport);
    let full = match scissor {
        Some([l, t, r, b]) if r != 0 && b != 0 => {
            let (r, b) = (r.min(w), b.min(h));
            [l.min(r), t.min(b), r, b]
        }
        _ => [0, 0, w, h],
    };
    let g = kernel::HALF_SCISSOR_GROWTH;
    let half = [
        (full[0] / 2).saturating_sub(g),
        (full[1] / 2).saturating_sub(g),
        (full[2].div_ceil(2) + g).min(hw),
        (full[3].div_ceil(2) + g).min(hh),
    ];
    (full, half)
}

struct Writer<'a> {
    bytes: &'a mut [u8],
    /// `constants::offsets(FIELDS)`, computed once per process.
    offsets: &'static [u32],
    written: usize,
}

/// Field offsets of `Constants`, computed once.
fn field_offsets() -> &'static [u32] {
    static OFFSETS: std::sync::OnceLock<Vec<u32>> = std::sync::OnceLock::new();
    OFFSETS.get_or_init(|| constants::offsets(constants::FIELDS))
}

/// Field offsets of one `SliceConstants`, computed once.
fn slice_offsets() -> &'static [u32] {
    static OFFSETS: std::sync::OnceLock<Vec<u32>> = std::sync::OnceLock::new();
    OFFSETS.get_or_init(|| constants::offsets(constants::SLICE_FIELDS))
}

impl Writer<'_> {
    fn offset(&mut self, name: &'static str, ty: FieldType) -> usize {
        let (field, &offset) = constants::FIELDS
            .iter()
            .zip(self.offsets)
            .find(|(f, _)| f.name == name)
            .unwrap_or_else(|| {
                panic!("uniform field `{name}` is not in the layout table (a tool bug)")
            });
        assert_eq!(
            field.ty, ty,
            "uniform field `{name}` written with the wrong type (a tool bug)"
        );
        self.written += 1;
        offset as usize
    }

    fn put(&mut self, at: usize, words: &[[u8; 4]]) {
        for (i, w) in words.iter().enumerate() {
            self.bytes[at + 4 * i..at + 4 * i + 4].copy_from_slice(w);
        }
    }

    fn put_f32s(&mut self, at: usize, values: &[f32]) {
        for (i, v) in values.iter().enumerate() {
            self.bytes[at + 4 * i..at + 4 * i + 4].copy_from_slice(&v.to_le_bytes());
        }
    }

    fn f32(&mut self, name: &'static str, v: f32) {
        let at = self.offset(name, FieldType::F32);
        self.put(at, &[v.to_le_bytes()]);
    }

    fn vec2(&mut self, name: &'static str, v: [f32; 2]) {
        let at = self.offset(name, FieldType::Vec2F32);
        self.put(at, &[v[0].to_le_bytes(), v[1].to_le_bytes()]);
    }

    fn uvec2(&mut self, name: &'static str, v: [u32; 2]) {
        let at = self.offset(name, FieldType::Vec2U32);
        self.put(at, &[v[0].to_le_bytes(), v[1].to_le_bytes()]);
    }
}

/// The uniform buffer contents for one frame, in a new vector.
pub fn pack_constants(
    preset: &Preset,
    settings: &Settings,
    inputs: &FrameInputs,
) -> Result<Vec<u8>, InputError> {
    let mut bytes = vec![0; constants::constants_size() as usize];
    pack_constants_into(preset, settings, inputs, &mut bytes)?;
    Ok(bytes)
}

/// Writes the uniform buffer contents for one frame into `out`, which must be
/// [`constants::constants_size`] bytes long. Allocates nothing.
pub fn pack_constants_into(
    preset: &Preset,
    settings: &Settings,
    inputs: &FrameInputs,
    out: &mut [u8],
) -> Result<(), InputError> {
    assert_eq!(
        out.len(),
        constants::constants_size() as usize,
        "uniform buffer size (a caller bug)"
    );
    settings.validate()?;
    check_viewport(inputs.viewport)?;
    let [w, h] = inputs.viewport;
    check_scissor(inputs.scissor)?;
    let [full, half, quarter] = sizes(inputs.viewport);
    let (full_scissor, half_scissor) = scissors(inputs.viewport, inputs.scissor);
    let recip = |v: [u32; 2], k: f32| [k / v[0] as f32, k / v[1] as f32];
    let [tx, ty] = inputs.projection.tan_half_fov;
    let s = settings;

    out.fill(0);
    let mut out = Writer {
        bytes: out,
        offsets: field_offsets(),
        written: 0,
    };
    out.uvec2("viewport_size", full);
    out.uvec2("half_size", half);
    out.uvec2("quarter_size", quarter);
    out.uvec2("full_scissor_min", [full_scissor[0], full_scissor[1]]);
    out.uvec2("full_scissor_max", [full_scissor[2], full_scissor[3]]);
    out.uvec2("half_scissor_min", [half_scissor[0], half_scissor[1]]);
    out.uvec2("half_scissor_max", [half_scissor[2], half_scissor[3]]);
    out.vec2("viewport_pixel_size", recip(full, 1.0));
    out.vec2("half_viewport_pixel_size", recip(half, 1.0));
    out.vec2("quarter_pixel_size", recip(quarter, 1.0));
    out.vec2("viewport_2x_pixel_size", recip(full, 2.0));
    out.vec2(
        "depth_unpack",
        [inputs.projection.depth_mul, inputs.projection.depth_add],
    );
    out.vec2("ndc_to_view_mul", [2.0 * tx, -2.0 * ty]);
    out.vec2("ndc_to_view_add", [-tx, ty]);
    // Spec §2.1 clamps, §3.3 near limit; a zero radius is floored (spec §8 item 4).
    let radius = s.radius.clamp(0.0, 100_000.0);
    out.f32(
        "effect_radius",
        (radius * preset.radius_multiplier).max(kernel::MIN_RADIUS),
    );
    out.f32(
        "effect_shadow_strength",
        (kernel::SHADOW_STRENGTH_SCALE * s.shadow_multiplier).clamp(0.0, 10.0),
    );
    out.f32("effect_shadow_pow", s.shadow_power.clamp(0.0, 10.0));
    out.f32("effect_shadow_clamp", s.shadow_clamp.clamp(0.0, 1.0));
    out.f32("effect_fade_out_from", s.fade_out_from);
    out.f32("effect_fade_out_to", s.fade_out_to);
    out.f32(
        "effect_horizon_angle_threshold",
        s.horizon_angle_threshold.clamp(0.0, 1.0),
    );
    let near_limit = (1.2 * s.radius * preset.near_limit_multiplier / ty).max(kernel::MIN_RADIUS);
    out.f32("effect_sampling_radius_near_limit_rec", 1.0 / near_limit);
    out.f32(
        "depth_precision_offset_mod",
        inputs.depth.precision_offset_mod(),
    );
    out.f32("max_view_depth", inputs.depth.max_view_depth());
    out.f32(
        "depth_mip_max_level",
        (depth_mip_levels(inputs.viewport) - 1) as f32,
    );
    out.f32(
        "load_counter_avg_div",
        (kernel::LOAD_COUNTER_STRIDE * kernel::LOAD_COUNTER_STRIDE) as f32
            / (quarter[0] as f32 * quarter[1] as f32 * 255.0),
    );
    out.f32("adaptive_sample_count_limit", s.adaptive_quality_limit);
    out.f32("inv_sharpness", (1.0 - s.sharpness).clamp(0.0, 1.0));
    out.f32("detail_ao_strength", s.detail_shadow_strength);
    let (unpack, matrix) = match inputs.normals {
        NormalSource::Supplied => (inputs.normals_unpack, inputs.normals_world_to_view),
        NormalSource::Reconstructed => (
            [2.0, -1.0],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        ),
    };
    out.f32("normals_unpack_mul", unpack[0]);
    out.f32("normals_unpack_add", unpack[1]);
    let at = out.offset("normals_world_to_view", FieldType::Mat3x3F32);
    for (c, column) in matrix.iter().enumerate() {
        out.put_f32s(at + 16 * c, column);
    }
    let at = out.offset("slices", FieldType::SliceArray);
    let slice_offsets = slice_offsets();
    let slice_size = constants::struct_size_align(constants::SLICE_FIELDS).0 as usize;
    for p in 0..4u32 {
        let base = at + slice_size * p as usize;
        let (x, y) = (p % 2, p / 2);
        out.put(
            base + slice_offsets[0] as usize,
            &[(x as i32).to_le_bytes(), (y as i32).to_le_bytes()],
        );
        out.put(
            base + slice_offsets[1] as usize,
            &[
                (x as f32 / w as f32).to_le_bytes(),
                (y as f32 / h as f32).to_le_bytes(),
            ],
        );
        let rot = kernel::pattern_rot_scale(
            p,
            s.temporal_supersampling_angle_offset,
            s.temporal_supersampling_radius_offset,
        );
        for (i, m) in rot.iter().enumerate() {
            out.put_f32s(base + slice_offsets[2] as usize + 16 * i, m);
        }
    }
    debug_assert_eq!(
        out.written,
        constants::FIELDS.len(),
        "every uniform field is written"
    );
    Ok(())
}
