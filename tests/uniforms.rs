//! The uniform buffer packing against spec §3's numbers.

use assao_model::constants::{self, FIELDS};
use assao_model::uniforms::{
    pack_constants, scissors, sizes, FrameInputs, InputError, Projection, ProjectionError,
    VIEW_RANGE,
};
use assao_model::{kernel, DepthPrecision, NormalSource, Preset, Settings};

/// D3DX-style perspective for column vectors (clip = P * v): `lh` looks down +z, else -z.
fn perspective(lh: bool, near: f32, far: f32, tan_half: [f32; 2]) -> [[f32; 4]; 4] {
    let s = if lh { 1.0 } else { -1.0 };
    let (a, b) = if far.is_infinite() {
        (1.0, -near)
    } else {
        (far / (far - near), -near * far / (far - near))
    };
    // Columns: x, y, z, w.
    [
        [1.0 / tan_half[0], 0.0, 0.0, 0.0],
        [0.0, 1.0 / tan_half[1], 0.0, 0.0],
        [0.0, 0.0, s * a, s],
        [0.0, 0.0, b, 0.0],
    ]
}

/// Reversed Z: d' = 1 - d, i.e. rows 2 ← row 3 - row 2.
fn reversed(m: [[f32; 4]; 4]) -> [[f32; 4]; 4] {
    let mut out = m;
    for col in &mut out {
        col[2] = col[3] - col[2];
    }
    out
}

#[test]
fn depth_linearisation_handles_both_handednesses_and_reversed_and_infinite_z() {
    // Spec §3.2: n = 0.1, f = 100: d = 0.900901 -> 1.0 (standard), d = 0.099099 -> 1.0 (reversed).
    for lh in [true, false] {
        let p = Projection::from_columns(perspective(lh, 0.1, 100.0, [1.0, 1.0])).unwrap();
        assert!(
            (p.view_depth(0.900901) - 1.0).abs() < 1e-4,
            "lh={lh}: {}",
            p.view_depth(0.900901)
        );
        assert!((p.view_depth(0.0) - 0.1).abs() < 1e-6);
        assert!((p.view_depth(1.0) - 100.0).abs() < 1e-2);
        let r =
            Projection::from_columns(reversed(perspective(lh, 0.1, 100.0, [1.0, 1.0]))).unwrap();
        assert!(
            (r.view_depth(0.099099) - 1.0).abs() < 1e-4,
            "lh={lh}: {}",
            r.view_depth(0.099099)
        );
        // Infinite far: n / (1 - d) standard, n / d reversed; +inf at the clear value.
        let inf =
            Projection::from_columns(perspective(lh, 0.1, f32::INFINITY, [1.0, 1.0])).unwrap();
        assert!((inf.view_depth(0.5) - 0.2).abs() < 1e-6);
        assert!(inf.view_depth(1.0).is_infinite());
        let rinf =
            Projection::from_columns(reversed(perspective(lh, 0.1, f32::INFINITY, [1.0, 1.0])))
                .unwrap();
        assert!((rinf.view_depth(0.25) - 0.4).abs() < 1e-6);
    }
}

#[test]
fn unsupported_projections_are_rejected() {
    let mut ortho = perspective(true, 0.1, 100.0, [1.0, 1.0]);
    ortho[2][3] = 0.0;
    ortho[3][3] = 1.0;
    assert_eq!(
        Projection::from_columns(ortho),
        Err(ProjectionError::Orthographic)
    );
    let mut flipped = perspective(true, 0.1, 100.0, [1.0, 1.0]);
    flipped[1][1] = -1.0;
    assert!(matches!(
        Projection::from_columns(flipped),
        Err(ProjectionError::Flipped(..))
    ));
    let mut nan = perspective(true, 0.1, 100.0, [1.0, 1.0]);
    nan[0][0] = f32::NAN;
    assert_eq!(
        Projection::from_columns(nan),
        Err(ProjectionError::NotFinite)
    );
    // Finite, but out of f32's reach once squared: a near plane too close or too far, a field
    // of view whose tangent overflows. The range's ends themselves are accepted, both
    // conventions, finite and infinite far planes.
    let out = |m| {
        matches!(
            Projection::from_columns(m),
            Err(ProjectionError::OutOfRange { .. })
        )
    };
    for lh in [true, false] {
        for far in [1e3, f32::INFINITY] {
            assert!(out(perspective(lh, 1e-20, far, [1.0, 1.0])), "near 1e-20");
            assert!(out(reversed(perspective(lh, 1e-20, far, [1.0, 1.0]))));
            assert!(!out(perspective(lh, VIEW_RANGE.0, far, [1.0, 1.0])));
            assert!(!out(reversed(perspective(lh, 1e-3, far, [1.0, 1.0]))));
        }
        assert!(
            out(perspective(lh, 1e19, f32::INFINITY, [1.0, 1.0])),
            "near 1e19"
        );
        assert!(!out(perspective(lh, 1e17, f32::INFINITY, [1.0, 1.0])));
    }
    let mut wide = perspective(true, 0.1, 100.0, [1.0, 1.0]);
    wide[0][0] = 1e-40;
    assert!(out(wide), "1 / P00 = inf");
}

#[test]
fn odd_sizes_and_scissors() {
    assert_eq!(sizes([67, 45]), [[67, 45], [34, 23], [17, 12]]);
    assert_eq!(sizes([1920, 1080]), [[1920, 1080], [960, 540], [480, 270]]);
    // Whole viewport when absent or right/bottom = 0 (spec §2.2).
    assert_eq!(scissors([67, 45], None), ([0, 0, 67, 45], [0, 0, 34, 23]));
    assert_eq!(scissors([67, 45], Some([5, 5, 0, 30])).0, [0, 0, 67, 45]);
    // Halved, grown by 10 half-resolution texels, clamped (spec §5.9).
    assert_eq!(
        scissors([200, 100], Some([41, 30, 151, 99])),
        ([41, 30, 151, 99], [10, 5, 86, 50])
    );
    assert_eq!(
        scissors([200, 100], Some([0, 0, 500, 500])),
        ([0, 0, 200, 100], [0, 0, 100, 50])
    );
}

fn field(bytes: &[u8], name: &str) -> Vec<f32> {
    let (f, offset) = FIELDS
        .iter()
        .zip(constants::offsets(FIELDS))
        .find(|(f, _)| f.name == name)
        .unwrap();
    let words = (f.ty.size_align().0 / 4) as usize;
    (0..words)
        .map(|i| {
            let at = offset as usize + 4 * i;
            f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
        })
        .collect()
}

fn inputs(normals: NormalSource) -> FrameInputs {
    FrameInputs {
        viewport: [67, 45],
        scissor: None,
        projection: Projection::from_columns(perspective(true, 0.1, 100.0, [0.75, 0.5])).unwrap(),
        normals,
        normals_unpack: [1.0, 0.0],
        normals_world_to_view: [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
        depth: DepthPrecision::F16,
    }
}

#[test]
fn packed_values_follow_spec_section_3() {
    let lowest = Preset::builtin_named("lowest").unwrap();
    let settings = Settings {
        shadow_multiplier: 3.0,
        ..Settings::default()
    };
    let bytes = pack_constants(&lowest, &settings, &inputs(NormalSource::Supplied)).unwrap();
    assert_eq!(bytes.len() as u32, constants::constants_size());
    let u = |name| {
        field(&bytes, name)
            .iter()
            .map(|v| v.to_bits())
            .collect::<Vec<u32>>()
    };
    assert_eq!(u("half_size"), [34, 23]);
    assert_eq!(u("quarter_size"), [17, 12]);
    // Radius x0.8 at Lowest; strength clamp(4.3 * 3, 0, 10) = 10.
    assert!((field(&bytes, "effect_radius")[0] - 1.2 * 0.8).abs() < 1e-6);
    assert_eq!(field(&bytes, "effect_shadow_strength"), [10.0]);
    // L_near = 1.2 * Radius * 1.5 / ty with the raw radius (spec §3.3).
    let want = 1.0 / (1.2 * 1.2 * 1.5 / 0.5);
    assert!((field(&bytes, "effect_sampling_radius_near_limit_rec")[0] - want).abs() < 1e-6);
    assert_eq!(field(&bytes, "ndc_to_view_mul"), [1.5, -1.0]);
    assert_eq!(field(&bytes, "ndc_to_view_add"), [-0.75, 0.5]);
    assert_eq!(field(&bytes, "depth_precision_offset_mod"), [0.9992]);
    assert_eq!(field(&bytes, "max_view_depth"), [65504.0]);
    assert!((field(&bytes, "load_counter_avg_div")[0] - 9.0 / (17.0 * 12.0 * 255.0)).abs() < 1e-9);
    assert!((field(&bytes, "inv_sharpness")[0] - 0.02).abs() < 1e-6);
    assert_eq!(field(&bytes, "normals_unpack_mul"), [1.0]);
    // mat3x3 columns are 16-byte aligned: (0, 1, 0, pad), (-1, 0, 0, pad), (0, 0, 1, pad).
    let m = field(&bytes, "normals_world_to_view");
    assert_eq!([m[0], m[1], m[4], m[5], m[10]], [0.0, 1.0, -1.0, 0.0, 1.0]);
    // Slice 3's matrices are those of spec §3.4.
    let slices = field(&bytes, "slices");
    let slice = 96 / 4;
    let s3 = &slices[3 * slice..4 * slice];
    assert_eq!(s3[0].to_bits(), 1, "coord offset x");
    assert_eq!(s3[1].to_bits(), 1, "coord offset y");
    assert_eq!(&s3[2..4], &[1.0 / 67.0, 1.0 / 45.0]);
    let rot = kernel::pattern_rot_scale(3, 0.0, 1.0);
    assert_eq!(&s3[4..8], &rot[0]);

    // Reconstructed normals ignore the caller's decode: 2 / -1 and identity.
    let bytes = pack_constants(&lowest, &settings, &inputs(NormalSource::Reconstructed)).unwrap();
    assert_eq!(field(&bytes, "normals_unpack_mul"), [2.0]);
    assert_eq!(field(&bytes, "normals_unpack_add"), [-1.0]);
    let m = field(&bytes, "normals_world_to_view");
    assert_eq!([m[0], m[5], m[10], m[1]], [1.0, 1.0, 1.0, 0.0]);
}

#[test]
fn zero_radius_is_floored_and_bad_inputs_are_named() {
    let high = Preset::builtin_named("high").unwrap();
    let zero = Settings {
        radius: 0.0,
        ..Settings::default()
    };
    let bytes = pack_constants(&high, &zero, &inputs(NormalSource::Supplied)).unwrap();
    assert_eq!(field(&bytes, "effect_radius"), [kernel::MIN_RADIUS]);
    assert!(field(&bytes, "effect_sampling_radius_near_limit_rec")[0].is_finite());

    let bad = Settings {
        shadow_power: f32::NAN,
        ..Settings::default()
    };
    let err = pack_constants(&high, &bad, &inputs(NormalSource::Supplied)).unwrap_err();
    assert!(
        err.to_string().contains("shadow_power") && err.to_string().contains("[0, 10]"),
        "{err}"
    );
    let mut big = inputs(NormalSource::Supplied);
    big.viewport = [20000, 10];
    assert_eq!(
        pack_constants(&high, &Settings::default(), &big),
        Err(InputError::Viewport(20000, 10))
    );
    let mut reversed = inputs(NormalSource::Supplied);
    reversed.scissor = Some([50, 30, 10, 5]);
    assert_eq!(
        pack_constants(&high, &Settings::default(), &reversed),
        Err(InputError::Scissor([50, 30, 10, 5]))
    );
    // Right or bottom 0 is the whole viewport, whatever left and top are (spec §2.2).
    reversed.scissor = Some([50, 30, 0, 5]);
    assert!(pack_constants(&high, &Settings::default(), &reversed).is_ok());
}

#[test]
fn slice_fields_are_in_the_order_the_packer_writes() {
    let names: Vec<&str> = constants::SLICE_FIELDS.iter().map(|f| f.name).collect();
    assert_eq!(
        names,
        [
            "full_res_coord_offset",
            "full_res_uv_offset",
            "pattern_rot_scale"
        ]
    );
}
