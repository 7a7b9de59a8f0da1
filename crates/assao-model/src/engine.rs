//! Engine manifests: what an engine has and uses, as RON, so that a bundle holds exactly the
//! permutations that engine can reach (`assao build --manifest FILE`).
//!
//! ```ron
//! // A deferred renderer with a G-buffer normal target, on Vulkan and D3D12.
//! (
//!     presets: ["high", "highest"],                   // built-in presets
//!     custom_presets: ["../presets/high-nomips.ron"], // files, relative to this manifest
//!     inline_presets: {"soft": (base: "medium", settings: (radius: 2.0))},
//!     normals: Supplied(encoding: (mul: 2.0, add: -1.0)), // space: World; or Reconstructed, Both(..)
//!     depth: (
//!         format: Depth32Float,                       // Depth24Plus, R32Float
//!         convention: (handedness: Right, z: Reversed, far: Infinite), // clip: ZeroToOne
//!     ),
//!     targets: [Vulkan, D3D12],                       // D3D11, Metal, WebGpu, WebGl2, OpenGl, OpenGlEs
//!     capabilities: (r16float_storage: true, f16_arithmetic: false),
//! )
//! ```
//!
//! What it selects: every listed preset × the normal sources the engine uses × the depth
//! precisions its capabilities allow ([`EngineManifest::permutations`]); what it leaves out is
//! said with a reason ([`EngineManifest::left_out`]), and what it only records (depth format and
//! convention, normal encoding: no key axis reads them) in [`EngineManifest::recorded`]. Which
//! compiler targets each [`Api`] needs is the compiler's business (it owns the targets).
//!
//! Every error names the file, line, column and field (`targets[1]`, `normals.encoding.mul`,
//! `inline_presets.soft.settings.radius`). No IO here: `custom_presets` come back as paths
//! ([`PresetFile`]) for the caller to read, with a located error to report if it cannot.

use crate::axes::named_enum;
use crate::locate::{Pos, SpanIndex};
use crate::{DepthPrecision, NormalSource, Permutation, Preset, PresetError, BUILTIN_SOURCES};
use serde::de::IgnoredAny;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A graphics API an engine ships on. Each implies one shading language and its limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Api {
    /// Vulkan 1.1: SPIR-V 1.0 compute.
    Vulkan,
    /// Direct3D 12: HLSL shader model 6.0.
    D3D12,
    /// Direct3D 11: HLSL shader model 5.0 (no register spaces).
    D3D11,
    /// Metal: MSL 2.1.
    Metal,
    /// WebGPU: WGSL.
    WebGpu,
    /// WebGL2: GLSL ES 3.00, which has no compute shaders.
    WebGl2,
    /// OpenGL 4.5: GLSL 4.50 compute.
    OpenGl,
    /// OpenGL ES 3.1: GLSL ES 3.10 compute.
    OpenGlEs,
}

named_enum!(Api {
    Vulkan => "vulkan",
    D3D12 => "d3d12",
    D3D11 => "d3d11",
    Metal => "metal",
    WebGpu => "webgpu",
    WebGl2 => "webgl2",
    OpenGl => "opengl",
    OpenGlEs => "opengl-es",
});

impl Api {
    /// The shading language and limit the API implies, for messages.
    pub const fn shading_language(self) -> &'static str {
        match self {
            Api::Vulkan => "SPIR-V 1.0 (Vulkan 1.1)",
            Api::D3D12 => "HLSL shader model 6.0",
            Api::D3D11 => "HLSL shader model 5.0",
            Api::Metal => "MSL 2.1",
            Api::WebGpu => "WGSL",
            Api::WebGl2 => "GLSL ES 3.00",
            Api::OpenGl => "GLSL 4.50",
            Api::OpenGlEs => "GLSL ES 3.10",
        }
    }

    /// Whether the API runs compute shaders, which every ASSAO pass here is.
    pub const fn has_compute(self) -> bool {
        !matches!(self, Api::WebGl2)
    }
}

/// Which normals the engine gives the effect (spec §7).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum NormalsUse {
    /// A normal buffer (deferred, or a normal prepass), decoded with `encoding`.
    Supplied { encoding: NormalEncoding },
    /// No normal buffer: normals are reconstructed from depth (forward).
    Reconstructed,
    /// Some views supply normals, others do not.
    Both { encoding: NormalEncoding },
}

/// `n = enc * mul + add`, per channel (the runtime's `unpack_mul`, `unpack_add`), in `space`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalEncoding {
    pub mul: f32,
    pub add: f32,
    /// The space the decoded normals are in (view space when absent).
    #[serde(default)]
    pub space: NormalSpace,
}

/// The space of a supplied normal buffer. The shaders always work in view space: a host
/// whose engine stores world-space normals passes its view rotation as the uniform
/// `normals_world_to_view` (identity for view-space normals); no key axis reads this.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum NormalSpace {
    #[default]
    View,
    World,
}

/// The engine's depth buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthInput {
    pub format: DepthFormat,
    pub convention: DepthConvention,
}

/// The depth texture format the engine hands over.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DepthFormat {
    Depth32Float,
    Depth24Plus,
    R32Float,
}

/// How the engine's projection maps view depth to device depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthConvention {
    pub handedness: Handedness,
    pub z: DepthZ,
    pub far: FarPlane,
    /// Clip-space depth range; OpenGL-style matrices use `NegativeOneToOne`.
    #[serde(default)]
    pub clip: ClipRange,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Handedness {
    Left,
    Right,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DepthZ {
    /// Near maps to 0, far to 1.
    Standard,
    /// Near maps to 1, far to 0.
    Reversed,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FarPlane {
    Finite,
    Infinite,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ClipRange {
    #[default]
    ZeroToOne,
    NegativeOneToOne,
}

/// Optional device capabilities the engine can rely on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Capabilities {
    /// r16float storage textures: enables the `f16` depth-precision axis.
    #[serde(default)]
    pub r16float_storage: bool,
    /// f16 arithmetic in shaders. No axis uses it yet.
    #[serde(default)]
    pub f16_arithmetic: bool,
}

/// Something left out (or only recorded), and why.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reason {
    pub what: String,
    pub why: String,
}

impl Reason {
    pub fn new(what: impl Into<String>, why: impl Into<String>) -> Reason {
        Reason {
            what: what.into(),
            why: why.into(),
        }
    }
}

/// An engine manifest that could not be used, with where and why.
pub type EngineError = crate::locate::LocatedError;

/// A `custom_presets` entry: a path as written (relative to the manifest's directory) and
/// where it is written, for errors about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PresetFile {
    pub path: String,
    location: EngineError,
}

impl PresetFile {
    /// An error located at this entry (it cannot be read, its name is taken, ...).
    pub fn error(&self, message: impl Into<String>) -> EngineError {
        EngineError {
            message: message.into(),
            ..self.location.clone()
        }
    }
}

/// A parsed, validated engine manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineManifest {
    /// How errors name the file.
    pub file: String,
    /// The built-in presets listed in `presets`, in that order.
    pub presets: Vec<Preset>,
    /// `custom_presets`: files for the caller to read and parse with [`Preset::parse`].
    pub custom_presets: Vec<PresetFile>,
    /// `inline_presets`, parsed, by name.
    pub inline_presets: Vec<Preset>,
    pub normals: NormalsUse,
    pub depth: DepthInput,
    /// The target APIs, in the order listed.
    pub targets: Vec<Api>,
    pub capabilities: Capabilities,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEngine {
    #[serde(default)]
    presets: Vec<String>,
    #[serde(default)]
    custom_presets: Vec<String>,
    #[serde(default)]
    inline_presets: BTreeMap<String, IgnoredAny>,
    normals: NormalsUse,
    depth: DepthInput,
    targets: Vec<Api>,
    #[serde(default)]
    capabilities: Capabilities,
}

impl EngineManifest {
    /// Parses and validates a manifest. `file` is how errors name the file.
    pub fn parse(file: &str, source: &str) -> Result<EngineManifest, EngineError> {
        let source = crate::locate::without_bom(source);
        let index = SpanIndex::scan(source);
        let at = |path: &str, message: String| index.at(file, path, message);
        let raw: RawEngine = crate::locate::parse_ron(file, source)?;

        let mut names: Vec<String> = Vec::new();
        let mut taken = |name: &str, path: &str| {
            if names.iter().any(|n| n == name) {
                return Err(at(path, format!("a preset named `{name}` is given twice")));
            }
            names.push(name.to_owned());
            Ok(())
        };

        let mut presets = Vec::new();
        for (i, name) in raw.presets.iter().enumerate() {
            let path = format!("presets[{i}]");
            let preset = Preset::builtin_named(name).ok_or_else(|| {
                at(
                    &path,
                    format!(
                        "unknown built-in preset `{name}`; expected one of {} (a custom preset goes in `custom_presets` or `inline_presets`)",
                        BUILTIN_SOURCES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                    ),
                )
            })?;
            taken(name, &path)?;
            presets.push(preset);
        }

        let mut inline_presets = Vec::new();
        for name in raw.inline_presets.keys() {
            let path = format!("inline_presets.{name}");
            if index.entries.iter().filter(|e| e.path == path).count() > 1 {
                return Err(at(&path, "given twice".into()));
            }
            taken(name, &path)?;
            let entry = index
                .find(&path)
                .ok_or_else(|| at("inline_presets", format!("cannot find `{name}`")))?;
            let body = &source[entry.value_bytes.0..entry.value_bytes.1];
            let preset =
                Preset::parse(name, file, body).map_err(|e| shift(e, entry.value_start, &path))?;
            inline_presets.push(preset);
        }

        let mut custom_presets = Vec::new();
        for (i, rel) in raw.custom_presets.iter().enumerate() {
            let path = format!("custom_presets[{i}]");
            if !rel.ends_with(".ron") {
                return Err(at(
                    &path,
                    format!("`{rel}` is not a preset file path (expected a `*.ron` file, relative to this manifest)"),
                ));
            }
            custom_presets.push(PresetFile {
                path: rel.clone(),
                location: at(&path, String::new()),
            });
        }
        if presets.is_empty() && inline_presets.is_empty() && custom_presets.is_empty() {
            return Err(at(
                "presets",
                "no presets: list built-in `presets`, `custom_presets` files or `inline_presets`"
                    .into(),
            ));
        }

        if let NormalsUse::Supplied { encoding } | NormalsUse::Both { encoding } = raw.normals {
            for (name, v) in [("mul", encoding.mul), ("add", encoding.add)] {
                if !v.is_finite() {
                    return Err(at(
                        &format!("normals.encoding.{name}"),
                        format!("{v} is not finite"),
                    ));
                }
            }
            if encoding.mul == 0.0 {
                return Err(at(
                    "normals.encoding.mul",
                    "0 would decode every normal to the same vector".into(),
                ));
            }
        }

        if raw.targets.is_empty() {
            return Err(at("targets", "no target API; list at least one".into()));
        }
        for (i, api) in raw.targets.iter().enumerate() {
            if raw.targets[..i].contains(api) {
                return Err(at(
                    &format!("targets[{i}]"),
                    format!("`{api:?}` is given twice"),
                ));
            }
        }

        Ok(EngineManifest {
            file: file.to_owned(),
            presets,
            custom_presets,
            inline_presets,
            normals: raw.normals,
            depth: raw.depth,
            targets: raw.targets,
            capabilities: raw.capabilities,
        })
    }

    /// The normal sources the engine uses, in canonical order.
    pub fn normal_sources(&self) -> Vec<NormalSource> {
        match self.normals {
            NormalsUse::Supplied { .. } => vec![NormalSource::Supplied],
            NormalsUse::Reconstructed => vec![NormalSource::Reconstructed],
            NormalsUse::Both { .. } => NormalSource::ALL.to_vec(),
        }
    }

    /// The depth precisions the capabilities allow, in canonical order.
    pub fn depth_precisions(&self) -> Vec<DepthPrecision> {
        if self.capabilities.r16float_storage {
            DepthPrecision::ALL.to_vec()
        } else {
            vec![DepthPrecision::F32]
        }
    }

    /// The permutations reachable from `presets` (the manifest's, once the caller has read the
    /// custom ones): each × [`Self::normal_sources`] × [`Self::depth_precisions`], sorted.
    pub fn permutations<'a>(
        &self,
        presets: impl IntoIterator<Item = &'a Preset>,
    ) -> Vec<Permutation> {
        let mut out = std::collections::BTreeSet::new();
        for p in presets {
            for &n in &self.normal_sources() {
                for &d in &self.depth_precisions() {
                    out.insert(p.permutation(n, d));
                }
            }
        }
        out.into_iter().collect()
    }

    /// The axis values this engine does not reach, with why. `preset_names` are the names of
    /// every preset used (built-in, custom and inline).
    pub fn left_out(&self, preset_names: &[&str]) -> Vec<Reason> {
        let mut out = Vec::new();
        for (name, _) in BUILTIN_SOURCES {
            if !preset_names.contains(name) {
                out.push(Reason::new(
                    format!("preset {name}"),
                    "a built-in preset the manifest does not list",
                ));
            }
        }
        match self.normals {
            NormalsUse::Supplied { .. } => out.push(Reason::new(
                "normals reconstructed",
                "the engine supplies its normals (`normals: Supplied`); the reconstructing modules are not needed",
            )),
            NormalsUse::Reconstructed => out.push(Reason::new(
                "normals supplied",
                "the engine has no normal buffer (`normals: Reconstructed`); normals are reconstructed from depth",
            )),
            NormalsUse::Both { .. } => {}
        }
        if !self.capabilities.r16float_storage {
            out.push(Reason::new(
                "depth precision f16",
                "`capabilities.r16float_storage` is false: the f16 axis stores the deinterleaved depths in r16float storage textures (not core WebGPU), so only f32 (r32float) is emitted",
            ));
        }
        out.push(Reason::new(
            "f16 arithmetic",
            if self.capabilities.f16_arithmetic {
                "`capabilities.f16_arithmetic` is true, but no permutation axis uses f16 arithmetic yet (every pass computes in f32): recorded, no module added"
            } else {
                "`capabilities.f16_arithmetic` is false, and no permutation axis uses f16 arithmetic yet (every pass computes in f32)"
            },
        ));
        out
    }

    /// What the manifest says that selects nothing, and why: validated and recorded only.
    pub fn recorded(&self) -> Vec<Reason> {
        let c = self.depth.convention;
        let mut out = vec![Reason::new(
            format!(
                "depth {:?}, {:?}-handed, {:?} Z, {:?} far, clip {:?}",
                self.depth.format, c.handedness, c.z, c.far, c.clip
            ),
            "validated and recorded for the engine; the depth format and convention do not change the shader code today (no key axis reads them: the prepare pass loads device depth as a float and linearises it with `depth_unpack` from the uniform buffer), so every permutation serves them all",
        )];
        if let NormalsUse::Supplied { encoding } | NormalsUse::Both { encoding } = self.normals {
            out.push(Reason::new(
                format!(
                    "normal encoding n = enc * {} + {}, {:?} space",
                    encoding.mul, encoding.add, encoding.space
                ),
                match encoding.space {
                    NormalSpace::View => "run-time uniforms (`unpack_mul`, `unpack_add`; `normals_world_to_view` is the identity), not a key axis",
                    NormalSpace::World => "run-time uniforms (`unpack_mul`, `unpack_add`; the host passes its view rotation as `normals_world_to_view`), not a key axis",
                },
            ));
        }
        out
    }
}

/// A preset error inside an inline body, moved to its place in the manifest.
fn shift(e: PresetError, (line, column): Pos, path: &str) -> EngineError {
    EngineError {
        file: e.file,
        line: line + e.line - 1,
        column: if e.line == 1 {
            column + e.column - 1
        } else {
            e.column
        },
        field: Some(match e.field {
            Some(f) => format!("{path}.{f}"),
            None => path.to_owned(),
        }),
        message: e.message,
    }
}
