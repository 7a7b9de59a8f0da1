//! Presets as data: the built-ins reproduce spec §1.4 and every bad file gets file, line, field.

use assao_model::{
    kernel, DepthPrecision, Features, NormalSource, Pass, Preset, Quality, Settings,
};

fn builtin(name: &str) -> Preset {
    Preset::builtin_named(name).unwrap_or_else(|| panic!("no built-in preset {name}"))
}

/// Spec §1.4, one row per preset: quality, slices, taps, depth MIPs, halo, depth edges, normal
/// edges, detail, smart blur, apply pass, radius multiplier, near-limit multiplier.
#[test]
fn builtins_reproduce_the_spec_table() {
    #[allow(clippy::type_complexity)]
    let table: [(&str, Quality, u32, (u32, u32), [bool; 6], Pass, f32, f32); 5] = [
        (
            "lowest",
            Quality::Lowest,
            2,
            (3, 3),
            [false; 6],
            Pass::ApplyNonSmartHalf,
            0.8,
            1.5,
        ),
        (
            "low",
            Quality::Low,
            4,
            (3, 3),
            [false; 6],
            Pass::ApplyNonSmart,
            1.0,
            1.5,
        ),
        (
            "medium",
            Quality::Medium,
            4,
            (5, 5),
            [false, true, true, false, true, true],
            Pass::ApplySmart,
            1.0,
            1.0,
        ),
        (
            "high",
            Quality::High,
            4,
            (12, 12),
            [true, true, true, true, true, true],
            Pass::ApplySmart,
            1.0,
            1.0,
        ),
        (
            "highest",
            Quality::Highest,
            4,
            (5, 32),
            [true, true, true, true, true, true],
            Pass::ApplySmart,
            1.0,
            1.0,
        ),
    ];
    for (name, quality, slices, (min_taps, max_taps), flags, apply, radius, near) in table {
        let p = builtin(name);
        assert_eq!(p.quality, quality, "{name}");
        let perm = p.permutation(NormalSource::Supplied, DepthPrecision::F32);
        assert_eq!(perm.slice_count(), slices, "{name}");
        let adaptive = p.features.contains(Features::ADAPTIVE);
        let taps = if adaptive {
            (kernel::ADAPTIVE_BASE_TAPS, kernel::MAX_TAPS)
        } else {
            (quality.fixed_taps(), quality.fixed_taps())
        };
        assert_eq!(taps, (min_taps, max_taps), "{name}: taps");
        // The article's sample counts (Table 2): 6 / 6 / 10 / 24 / 10-64.
        let want = [
            Features::DEPTH_MIPS,
            Features::HALO_REDUCTION,
            Features::DEPTH_EDGES,
            Features::NORMAL_EDGES,
            Features::DETAIL_AO,
            Features::SMART_BLUR,
        ];
        for (flag, on) in want.iter().zip(flags) {
            assert_eq!(p.features.contains(*flag), on, "{name}: {flag:?}");
        }
        assert_eq!(adaptive, name == "highest");
        assert!(perm.passes().contains(&apply), "{name}: apply");
        assert_eq!(p.radius_multiplier, radius, "{name}");
        assert_eq!(p.near_limit_multiplier, near, "{name}");
        assert_eq!(
            p.settings,
            Settings::default(),
            "{name}: settings are the §2.1 defaults"
        );
    }
}

#[test]
fn settings_defaults_are_spec_2_1() {
    let s = Settings::default();
    assert_eq!(
        (
            s.radius,
            s.shadow_multiplier,
            s.shadow_power,
            s.shadow_clamp,
            s.horizon_angle_threshold
        ),
        (1.2, 1.0, 1.5, 0.98, 0.06)
    );
    assert_eq!(
        (s.fade_out_from, s.fade_out_to, s.adaptive_quality_limit),
        (50.0, 300.0, 0.45)
    );
    assert_eq!(
        (s.blur_pass_count, s.sharpness, s.detail_shadow_strength),
        (2, 0.98, 0.5)
    );
    assert_eq!(
        (
            s.temporal_supersampling_angle_offset,
            s.temporal_supersampling_radius_offset
        ),
        (0.0, 1.0)
    );
}

#[test]
fn custom_presets_toggle_features_from_a_base() {
    let p = Preset::parse(
        "high-nomips",
        "x.ron",
        r#"(base: "high", features: (depth_mips: false))"#,
    )
    .unwrap();
    assert_eq!(p.quality, Quality::High);
    assert!(!p.features.contains(Features::DEPTH_MIPS));
    assert!(p.features.contains(Features::NORMAL_EDGES));
    let perm = p.permutation(NormalSource::Supplied, DepthPrecision::F32);
    assert!(!perm.passes().contains(&Pass::DepthMip));

    let p = Preset::parse(
        "medium-nedges",
        "y.ron",
        "(base: \"medium\", features: (normal_edges: true), settings: (radius: 0.5, blur_pass_count: 4))",
    )
    .unwrap();
    assert!(p
        .features
        .contains(Features::NORMAL_EDGES | Features::DEPTH_EDGES));
    assert_eq!((p.settings.radius, p.settings.blur_pass_count), (0.5, 4));

    // A byte-order mark is skipped, and an error's position counts from after it.
    let p = Preset::parse("bom", "bom.ron", "\u{feff}(base: \"low\")").unwrap();
    assert_eq!(p.quality, Quality::Low);
    let err = Preset::parse("bom", "bom.ron", "\u{feff}(base: \"low\", radius: 1)").unwrap_err();
    assert_eq!((err.line, err.column), (1, 15), "{err}");
}

#[test]
fn a_full_preset_may_leave_the_variants_out_but_not_the_originals_features() {
    // presets/high.ron lists the original's features only: the variants are off.
    let full = include_str!("../presets/high.ron");
    let p = Preset::parse("high-copy", "high-copy.ron", full).unwrap();
    assert!(p.features.intersection(Features::VARIANTS).is_empty());
    assert_eq!(p.features, builtin("high").features);
    // Listed, a variant is on.
    let with = full.replace(
        "importance_map: false,",
        "importance_map: false,\n        skip_offscreen_taps: true,",
    );
    let p = Preset::parse("high-variants", "v.ron", &with).unwrap();
    assert!(p.features.contains(Features::VARIANTS));
    // Leaving out one of the original's features is still an error that names it.
    let without = full.replace("        detail_ao: true,\n", "");
    let err = Preset::parse("high-less", "l.ron", &without).unwrap_err();
    assert_eq!(err.field.as_deref(), Some("features.detail_ao"), "{err}");
}

/// (source, expected line, expected field, a word the message must contain)
#[test]
fn bad_presets_name_file_line_and_field() {
    let cases: &[(&str, usize, Option<&str>, &str)] = &[
        (
            "(base: \"high\",\n  colour: 3)",
            2,
            Some("colour"),
            "colour",
        ),
        (
            "(base: \"high\",\n features: (depth_mipz: true))",
            2,
            Some("features.depth_mipz"),
            "depth_mipz",
        ),
        (
            "(base: \"high\",\n  settings: (\n    radius: -1.0))",
            3,
            Some("settings.radius"),
            "[0, 100000]",
        ),
        (
            "(base: \"high\",\n  settings: (blur_pass_count: 7))",
            2,
            Some("settings.blur_pass_count"),
            "[0, 6]",
        ),
        (
            "(base: \"high\",\n  settings: (blur_pass_count: 2.5))",
            2,
            Some("settings.blur_pass_count"),
            "whole",
        ),
        (
            "(base: \"high\",\n  settings: (fade_out_from: 10.0,\n  fade_out_to: 5.0))",
            3,
            Some("settings.fade_out_to"),
            "fade_out_from",
        ),
        (
            "(base: \"highest\",\n  features: (importance_map: false))",
            2,
            Some("features.adaptive"),
            "importance map",
        ),
        (
            "(base: \"high\",\n  features: (\n    adaptive: true, importance_map: true))",
            3,
            Some("features.adaptive"),
            "highest",
        ),
        (
            "(base: \"lowest\",\n  features: (smart_apply: true))",
            2,
            Some("features.smart_apply"),
            "four slices",
        ),
        ("(base: \"ultra\")", 1, Some("base"), "unknown base"),
        (
            "(quality: High)",
            1,
            Some("features.half_slices"),
            "missing",
        ),
        (
            "(base: \"high\",\n  radius_multiplier: 0.0)",
            2,
            Some("radius_multiplier"),
            "(0, 10]",
        ),
        (
            "(base: \"high\", quality: Ultra)",
            1,
            Some("quality"),
            "Ultra",
        ),
        (
            "(base: \"high\",\n  settings: (radius: 1.0, radius: 2.0))",
            2,
            Some("settings.radius"),
            "given twice",
        ),
        // Cut off after a field's colon: the error is past the last token, in that field.
        (
            "(base: \"high\", features: (depth_mips: ",
            1,
            Some("features.depth_mips"),
            "boolean",
        ),
    ];
    for (source, line, field, word) in cases {
        let err = Preset::parse("custom", "presets/custom.ron", source).expect_err(source);
        let text = err.to_string();
        assert!(text.starts_with("presets/custom.ron:"), "{text}");
        assert_eq!(err.line, *line, "{source}\n{text}");
        assert_eq!(err.field.as_deref(), *field, "{source}\n{text}");
        assert!(text.contains(word), "{source}\n{text}");
    }
}

#[test]
fn preset_names_must_be_file_safe() {
    let err = Preset::parse("My Preset", "My Preset.ron", "(base: \"high\")").unwrap_err();
    assert!(err.to_string().contains("lower-case"), "{err}");
}

/// A malformed preset, scene, engine manifest or bundle manifest is reported in the RON a user
/// writes: the one located-error type (`assao_model::locate::LocatedError`) for all four, and
/// never a name of the toolkit's own Rust types (`RawPreset`, `RawEngine`, ...).
#[test]
fn malformed_inputs_name_the_ron_form_not_an_internal_type() {
    use assao_model::locate::LocatedError;
    let inputs = [
        "oops",
        "Thing(radius: 1.0)",
        "[1, 2]",
        "\"text\"",
        "(features: 3)",
        "(camera: 3)",
        "(presets: (3))",
        "",
    ];
    let internal = [
        "Raw", "Header", "Engine", "Scene", "Preset", "Camera", "Settings", "Features", "Manifest",
        "struct `", "struct R",
    ];
    for text in inputs {
        let errors: [(&str, LocatedError); 4] = [
            ("preset", Preset::parse("p", "p.ron", text).unwrap_err()),
            (
                "scene",
                assao_reference::scene::Scene::parse("s.ron", text).unwrap_err(),
            ),
            (
                "engine manifest",
                assao_model::EngineManifest::parse("e.ron", text).unwrap_err(),
            ),
            (
                "bundle manifest",
                assao_manifest::Manifest::parse("m.ron", text).unwrap_err(),
            ),
        ];
        for (what, e) in errors {
            let message = e.to_string();
            for name in internal {
                assert!(
                    !e.message.contains(name),
                    "{what} `{text}`: `{message}` names `{name}`"
                );
            }
            assert!(e.line >= 1 && e.column >= 1, "{what} `{text}`: {message}");
        }
    }
}
