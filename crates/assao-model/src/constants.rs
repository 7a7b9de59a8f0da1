//! The uniform buffer every pass binds (adapted from spec §3.1): one table of fields from which
//! the WGSL struct is generated and byte offsets are computed. A test checks the offsets against
//! naga's layouter, so the runtime's packing and the shaders cannot disagree.

use serde::{Deserialize, Serialize};

/// WGSL type of one uniform field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FieldType {
    F32,
    Vec2F32,
    Vec2U32,
    Vec2I32,
    Vec4F32,
    /// `mat3x3<f32>`: three 16-byte columns.
    Mat3x3F32,
    /// `array<vec4<f32>, N>`.
    ArrayVec4F32(u32),
    /// `array<SliceConstants, 4>`, see [`SLICE_FIELDS`].
    SliceArray,
}

impl FieldType {
    /// WGSL spelling.
    pub fn wgsl(self) -> String {
        match self {
            FieldType::F32 => "f32".into(),
            FieldType::Vec2F32 => "vec2<f32>".into(),
            FieldType::Vec2U32 => "vec2<u32>".into(),
            FieldType::Vec2I32 => "vec2<i32>".into(),
            FieldType::Vec4F32 => "vec4<f32>".into(),
            FieldType::Mat3x3F32 => "mat3x3<f32>".into(),
            FieldType::ArrayVec4F32(n) => format!("array<vec4<f32>, {n}>"),
            FieldType::SliceArray => format!("array<SliceConstants, {SLICES}>"),
        }
    }

    /// (size, alignment) in bytes under WGSL uniform layout rules.
    pub fn size_align(self) -> (u32, u32) {
        match self {
            FieldType::F32 => (4, 4),
            FieldType::Vec2F32 | FieldType::Vec2U32 | FieldType::Vec2I32 => (8, 8),
            FieldType::Vec4F32 => (16, 16),
            FieldType::Mat3x3F32 => (48, 16),
            FieldType::ArrayVec4F32(n) => (16 * n, 16),
            FieldType::SliceArray => {
                let (size, align) = struct_size_align(SLICE_FIELDS);
                (size * SLICES, align)
            }
        }
    }
}

/// One field of a uniform struct.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Field {
    pub name: &'static str,
    pub ty: FieldType,
    pub doc: &'static str,
}

const SLICES: u32 = 4;

const fn f(name: &'static str, ty: FieldType, doc: &'static str) -> Field {
    Field { name, ty, doc }
}

use FieldType::*;

/// Fields of `Constants`, in declaration order.
pub const FIELDS: &[Field] = &[
    f(
        "viewport_size",
        Vec2U32,
        "W, H: the viewport in full-resolution pixels",
    ),
    f("half_size", Vec2U32, "Hw, Hh = ceil(W/2), ceil(H/2)"),
    f("quarter_size", Vec2U32, "Qw, Qh = ceil(Hw/2), ceil(Hh/2)"),
    f(
        "full_scissor_min",
        Vec2U32,
        "user scissor, inclusive minimum (full resolution)",
    ),
    f(
        "full_scissor_max",
        Vec2U32,
        "user scissor, exclusive maximum (full resolution)",
    ),
    f(
        "half_scissor_min",
        Vec2U32,
        "half-resolution scissor, inclusive minimum (spec §5.9)",
    ),
    f(
        "half_scissor_max",
        Vec2U32,
        "half-resolution scissor, exclusive maximum",
    ),
    f("viewport_pixel_size", Vec2F32, "1/W, 1/H"),
    f("half_viewport_pixel_size", Vec2F32, "1/Hw, 1/Hh"),
    f("quarter_pixel_size", Vec2F32, "1/Qw, 1/Qh"),
    f("viewport_2x_pixel_size", Vec2F32, "2/W, 2/H"),
    f(
        "depth_unpack",
        Vec2F32,
        "(mul, add): view z = mul / (add - d) (spec §3.2)",
    ),
    f(
        "ndc_to_view_mul",
        Vec2F32,
        "(2 tx, -2 ty) with tx = 1/P00, ty = 1/P11",
    ),
    f("ndc_to_view_add", Vec2F32, "(-tx, ty)"),
    f(
        "effect_radius",
        F32,
        "world-space radius (x0.8 at Lowest), at least MIN_RADIUS",
    ),
    f(
        "effect_shadow_strength",
        F32,
        "clamp(4.3 * ShadowMultiplier, 0, 10)",
    ),
    f("effect_shadow_pow", F32, "clamp(ShadowPower, 0, 10)"),
    f("effect_shadow_clamp", F32, "clamp(ShadowClamp, 0, 1)"),
    f(
        "effect_fade_out_from",
        F32,
        "FadeOutFrom: view depth where the fade starts",
    ),
    f(
        "effect_fade_out_to",
        F32,
        "FadeOutTo: view depth where AO is gone (a step when equal to From)",
    ),
    f(
        "effect_horizon_angle_threshold",
        F32,
        "clamp(HorizonAngleThreshold, 0, 1)",
    ),
    f(
        "effect_sampling_radius_near_limit_rec",
        F32,
        "1 / L_near (spec §3.3)",
    ),
    f(
        "depth_precision_offset_mod",
        F32,
        "centre pull-in: 0.9992 (f16) or 0.9999 (f32)",
    ),
    f(
        "max_view_depth",
        F32,
        "largest stored view depth; at or beyond it a pixel is sky",
    ),
    f(
        "depth_mip_max_level",
        F32,
        "the last depth MIP level: 3, or less for half sizes below 8 texels",
    ),
    f("load_counter_avg_div", F32, "9 / (Qw * Qh * 255)"),
    f("adaptive_sample_count_limit", F32, "AdaptiveQualityLimit"),
    f("inv_sharpness", F32, "clamp(1 - Sharpness, 0, 1)"),
    f("detail_ao_strength", F32, "DetailShadowStrength"),
    f(
        "normals_unpack_mul",
        F32,
        "n = enc * mul + add (2 for reconstructed normals)",
    ),
    f("normals_unpack_add", F32, "(-1 for reconstructed normals)"),
    f(
        "slices",
        SliceArray,
        "per-slice constants, indexed by slice 0..3",
    ),
    // Last: HLSL packs a `float3x3` into 44 bytes (its last row leaves a register's fourth
    // component free) where glslang's HLSL front end, like std140, takes 48, so a field after it
    // would sit at different offsets for the two compilers.
    f(
        "normals_world_to_view",
        Mat3x3F32,
        "applied to supplied normals (column vectors); identity otherwise",
    ),
];

/// Fields of `SliceConstants`.
pub const SLICE_FIELDS: &[Field] = &[
    f("full_res_coord_offset", Vec2I32, "(p mod 2, p / 2)"),
    f("full_res_uv_offset", Vec2F32, "((p mod 2)/W, (p / 2)/H)"),
    f(
        "pattern_rot_scale",
        ArrayVec4F32(5),
        "the slice's 5 rotation/scale matrices (spec §3.4)",
    ),
];

fn round_up(x: u32, align: u32) -> u32 {
    x.div_ceil(align) * align
}

/// Byte offset of each field of `fields`, under WGSL uniform layout rules.
pub fn offsets(fields: &[Field]) -> Vec<u32> {
    let mut at = 0;
    fields
        .iter()
        .map(|field| {
            let (size, align) = field.ty.size_align();
            let offset = round_up(at, align);
            at = offset + size;
            offset
        })
        .collect()
}

/// (size, alignment) of a struct of `fields`. Allocation-free: the runtime calls it per frame.
pub fn struct_size_align(fields: &[Field]) -> (u32, u32) {
    let mut end = 0;
    let mut align = 4;
    for f in fields {
        let (size, a) = f.ty.size_align();
        end = round_up(end, a) + size;
        align = align.max(a);
    }
    (round_up(end, align), align)
}

/// Size in bytes of the `Constants` uniform buffer.
pub fn constants_size() -> u32 {
    struct_size_align(FIELDS).0
}

/// The WGSL declarations of `SliceConstants` and `Constants`, with offsets as comments.
pub fn wgsl_structs() -> String {
    let mut out = String::new();
    for (name, fields) in [("SliceConstants", SLICE_FIELDS), ("Constants", FIELDS)] {
        out.push_str(&format!("struct {name} {{\n"));
        for (field, offset) in fields.iter().zip(offsets(fields)) {
            out.push_str(&format!(
                "    {}: {}, // @{offset}: {}\n",
                field.name,
                field.ty.wgsl(),
                field.doc
            ));
        }
        out.push_str("}\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_struct_is_96_bytes() {
        assert_eq!(struct_size_align(SLICE_FIELDS), (96, 16));
    }

    #[test]
    fn fields_are_unique() {
        let mut names: Vec<_> = FIELDS.iter().map(|f| f.name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), FIELDS.len());
    }
}
