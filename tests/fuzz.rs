//! Property tests of the toolkit's user inputs (`proptest`, 10⁴ cases each, or
//! `ASSAO_FUZZ_CASES`: the long run of `docs/testing.md`): preset files, scene files, engine
//! manifests and bundle manifests mutated from real ones, settings set to any value, and
//! projection matrices of any elements. No input panics; every parse error is located (a line
//! and column inside the text or just past it) and names the RON form or the user's field,
//! never an internal type; every rejected setting names itself and its valid range; every
//! accepted projection gives the shaders finite terms in their range. (`assao run`'s image
//! readers have theirs in `crates/assao-cli/src/images/fuzz.rs`.)

use assao_model::locate::LocatedError;
use assao_model::uniforms::{ClipDepth, Projection, VIEW_RANGE};
use assao_model::{EngineManifest, Preset, Settings};
use assao_reference::scene::Scene;
use proptest::prelude::*;

fn cases() -> u32 {
    std::env::var("ASSAO_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// Names of the toolkit's own types that no message may show a user.
const INTERNAL: [&str; 6] = [
    "Raw",
    "struct `",
    "struct R",
    "Header",
    "RawEngine",
    "RawPreset",
];

/// One edit of a text.
#[derive(Clone, Debug)]
enum Edit {
    /// Delete `len` characters at `at` (a share of the text's length).
    Delete { at: f64, len: usize },
    /// Insert a piece of RON-looking text.
    Insert { at: f64, text: String },
    /// Replace the number that starts at or after `at` with a hostile one.
    Number { at: f64, with: &'static str },
}

fn edit() -> impl Strategy<Value = Edit> {
    let piece = prop_oneof![
        Just("(".to_owned()),
        Just(")".to_owned()),
        Just("[".to_owned()),
        Just("]".to_owned()),
        Just("{".to_owned()),
        Just(",".to_owned()),
        Just(":".to_owned()),
        Just("\"".to_owned()),
        Just("Some(".to_owned()),
        Just("base: \"high\",".to_owned()),
        Just("radius: ".to_owned()),
        Just("#![enable(implicit_some)]".to_owned()),
        Just("\u{feff}".to_owned()),
        Just("// comment\n".to_owned()),
        Just("/*".to_owned()),
        "[ -~]{0,12}",
        "\\PC{0,4}",
    ];
    let number = prop_oneof![
        Just("1e309"),
        Just("-1e309"),
        Just("NaN"),
        Just("inf"),
        Just("-0.0"),
        Just("18446744073709551616"),
        Just("-1"),
        Just("0"),
        Just("1e-45"),
        Just("3.4028236e38"),
    ];
    prop_oneof![
        (0.0..1.0f64, 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        (0.0..1.0f64, piece).prop_map(|(at, text)| Edit::Insert { at, text }),
        (0.0..1.0f64, number).prop_map(|(at, with)| Edit::Number { at, with }),
    ]
}

/// `source` with `edits` applied, at character boundaries.
fn mutate(source: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = source.chars().collect();
    for e in edits {
        let at = |share: f64, chars: &Vec<char>| {
            ((share * chars.len() as f64) as usize).min(chars.len())
        };
        match e {
            Edit::Delete { at: share, len } => {
                let start = at(*share, &chars);
                let end = (start + len).min(chars.len());
                chars.drain(start..end);
            }
            Edit::Insert { at: share, text } => {
                let start = at(*share, &chars);
                chars.splice(start..start, text.chars());
            }
            Edit::Number { at: share, with } => {
                let from = at(*share, &chars);
                let Some(start) = (from..chars.len()).find(|&i| chars[i].is_ascii_digit()) else {
                    continue;
                };
                let end = (start..chars.len())
                    .find(|&i| !(chars[i].is_ascii_alphanumeric() || chars[i] == '.'))
                    .unwrap_or(chars.len());
                chars.splice(start..end, with.chars());
            }
        }
    }
    chars.into_iter().collect()
}

/// What every located error must hold for `text`.
fn check_located(what: &str, text: &str, e: &LocatedError) -> Result<(), TestCaseError> {
    let lines = text.split('\n').count();
    prop_assert!(
        e.line >= 1 && e.column >= 1 && e.line <= lines + 1,
        "{what}: position {}:{} outside a text of {lines} lines: {e}",
        e.line,
        e.column
    );
    prop_assert!(!e.message.is_empty(), "{what}: an empty message");
    for name in INTERNAL {
        prop_assert!(!e.message.contains(name), "{what}: `{e}` names `{name}`");
    }
    Ok(())
}

/// The engine manifests of `manifests/`, sorted by name: read once, not once a case.
static ENGINE_MANIFESTS: std::sync::LazyLock<Vec<String>> = std::sync::LazyLock::new(|| {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/manifests");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| Some(e.ok()?.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap())
        .collect()
});

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_presets_parse_or_fail_located(
        seed in 0usize..64,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let sources: Vec<&str> = assao_model::BUILTIN_SOURCES.iter().map(|(_, s)| *s).collect();
        let text = mutate(sources[seed % sources.len()], &edits);
        if let Err(e) = Preset::parse("fuzzed", "fuzzed.ron", &text) {
            check_located("preset", &text, &e)?;
        }
    }

    #[test]
    fn mutated_scenes_parse_or_fail_located(
        seed in 0usize..64,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let sources: Vec<&str> = assao_reference::scene::BUILTIN_SOURCES.iter().map(|(_, s)| *s).collect();
        let text = mutate(sources[seed % sources.len()], &edits);
        if let Err(e) = Scene::parse("fuzzed.ron", &text) {
            check_located("scene", &text, &e)?;
        }
    }

    #[test]
    fn mutated_engine_manifests_parse_or_fail_located(
        seed in 0usize..64,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let sources = &*ENGINE_MANIFESTS;
        let text = mutate(&sources[seed % sources.len()], &edits);
        if let Err(e) = EngineManifest::parse("fuzzed.ron", &text) {
            check_located("engine manifest", &text, &e)?;
        }
    }

    #[test]
    fn mutated_bundle_manifests_parse_or_fail_located(
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        // The committed Bevy bundle's manifest, its first 4000 characters: the header, the
        // objects and the first permutations (the whole file is parsed too slowly for 10⁴
        // cases in a debug build, and a cut text is one more malformed input).
        let source: String = include_str!("../integrations/bevy/bundle/manifest.ron").chars().take(4000).collect();
        let text = mutate(&source, &edits);
        if let Err(e) = assao_manifest::Manifest::parse("fuzzed.ron", &text) {
            check_located("bundle manifest", &text, &e)?;
        }
    }

    #[test]
    fn any_setting_value_is_accepted_in_range_or_refused_by_name(
        index in 0usize..64,
        value in prop_oneof![
            any::<f64>(),
            -10.0..10.0f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(-0.0),
        ],
    ) {
        let spec = &Settings::TABLE[index % Settings::TABLE.len()];
        let mut settings = Settings::default();
        match settings.set(spec.name, value) {
            Ok(()) => {
                prop_assert!(value >= spec.min && value <= spec.max, "{} = {value} accepted", spec.name);
                // Alone in range, it may still break a rule between settings (the fade's
                // order): then the error names a setting too.
                if let Err(e) = settings.validate() {
                    prop_assert!(e.to_string().contains("fade_out"), "{e}");
                }
            }
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.contains(spec.name), "{message}");
                prop_assert!(!(value >= spec.min && value <= spec.max) || spec.integer, "{} = {value} refused: {message}", spec.name);
            }
        }
    }

    #[test]
    fn any_projection_is_classified_or_refused_with_a_reason(
        elements in proptest::collection::vec(projection_element(), 16),
        from_perspective in any::<bool>(),
        reversed in any::<bool>(),
        opengl in any::<bool>(),
        picks in proptest::collection::vec(0usize..16, 0..4),
    ) {
        // Either any 16 elements, or a real perspective matrix with a few elements replaced.
        let mut m = [[0f32; 4]; 4];
        if from_perspective {
            let p = if reversed {
                glam::camera::rh::proj::directx::perspective_infinite_reverse(1.0, 1.5, 0.1)
            } else {
                glam::camera::lh::proj::directx::perspective(1.0, 1.5, 0.1, 100.0)
            };
            m = p.to_cols_array_2d();
            for &i in &picks {
                m[i / 4][i % 4] = elements[i];
            }
        } else {
            for (i, v) in elements.iter().enumerate() {
                m[i / 4][i % 4] = *v;
            }
        }
        let clip = if opengl { ClipDepth::NegativeOneToOne } else { ClipDepth::ZeroToOne };
        match Projection::from_columns_clip(m, clip) {
            Ok(p) => {
                let in_range = |v: f32| v.is_finite() && (VIEW_RANGE.0..=VIEW_RANGE.1).contains(&v.abs());
                prop_assert!(p.depth_mul.is_finite() && p.depth_mul != 0.0 && p.depth_add.is_finite(), "{p:?} from {m:?}");
                prop_assert!(p.tan_half_fov.iter().all(|&t| in_range(t) && t > 0.0), "{p:?} from {m:?}");
                // The near plane: the nearer depth end in front of the camera.
                let near = [0.0, 1.0].map(|d| p.view_depth(d)).into_iter().filter(|z| *z > 0.0).fold(f32::INFINITY, f32::min);
                prop_assert!(in_range(near), "near {near} of {p:?} from {m:?}");
            }
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.starts_with("the projection"), "{message}");
            }
        }
    }
}

/// A matrix element: any f32 (NaN and infinities included), or a value a projection holds.
fn projection_element() -> impl Strategy<Value = f32> {
    prop_oneof![
        proptest::num::f32::ANY,
        -4.0..4.0f32,
        Just(0.0),
        Just(-0.0),
        Just(1.0),
        Just(-1.0),
        Just(f32::MIN_POSITIVE),
        Just(1e-30),
        Just(1e30),
        Just(f32::MAX),
    ]
}
