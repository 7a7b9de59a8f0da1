//! The compiler targets a bundle holds files of, the shader stages of their entry points and
//! the names each back end gave them.

use assao_model::{Stage, COMPUTE_ENTRY, FRAGMENT_ENTRY, VERTEX_ENTRY};
use serde::{Deserialize, Serialize};

/// One emitted file kind. A compute-stage module has the first nine, a fragment-stage module
/// [`Target::FRAGMENT`] ([`Target::for_stage`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Target {
    /// The template output, as written for review (with a header).
    Wgsl,
    /// naga's re-emitted WGSL (normalised: what a WebGPU implementation sees after naga).
    NagaWgsl,
    /// SPIR-V 1.0 binary (Vulkan 1.1 environment); a fragment module holds both entry points.
    Spirv,
    /// Text disassembly of [`Target::Spirv`], for review.
    SpirvAsm,
    /// GLSL 4.50 core, compute.
    Glsl450,
    /// GLSL ES 3.10, compute.
    GlslEs310,
    /// HLSL shader model 5.1, compute.
    HlslSm51,
    /// HLSL shader model 6.0, compute.
    HlslSm60,
    /// Metal Shading Language 2.1.
    Msl21,
    /// GLSL ES 3.00 (WebGL2), the vertex shader of a fragment module.
    GlslEs300Vertex,
    /// GLSL ES 3.00 (WebGL2), the fragment shader of a fragment module.
    GlslEs300Fragment,
    /// HLSL shader model 5.0 (D3D11), vertex and pixel shader of a fragment module.
    HlslSm50,
}

impl Target {
    /// Every target, in the order bundles list and hash them.
    pub const ALL: &'static [Target] = &Target::select::<12>(true, true);

    /// The targets of a compute-stage module.
    pub const COMPUTE: &'static [Target] = &Target::select::<9>(true, false);

    /// The targets of a fragment-stage module: the APIs without compute shaders (WebGL2) or
    /// whose compute HLSL naga cannot emit for (D3D11: naga's sampler heap needs SM 5.1), plus
    /// the portable ones, so every API can run the fragment path.
    pub const FRAGMENT: &'static [Target] = &Target::select::<8>(false, true);

    /// Which stages' modules each target is emitted for, (compute, fragment): the one table
    /// the three lists above are drawn from, in [`Target::ALL`]'s order.
    const STAGES: [(Target, bool, bool); 12] = [
        (Target::Wgsl, true, true),
        (Target::NagaWgsl, true, true),
        (Target::Spirv, true, true),
        (Target::SpirvAsm, true, true),
        (Target::Glsl450, true, false),
        (Target::GlslEs310, true, false),
        (Target::HlslSm51, true, false),
        (Target::HlslSm60, true, false),
        (Target::Msl21, true, true),
        (Target::GlslEs300Vertex, false, true),
        (Target::GlslEs300Fragment, false, true),
        (Target::HlslSm50, false, true),
    ];

    /// The targets of [`Target::STAGES`] emitted for compute modules (`compute`) or fragment
    /// ones (`fragment`); `N` must be their count (checked when the constant is evaluated).
    const fn select<const N: usize>(compute: bool, fragment: bool) -> [Target; N] {
        let mut out = [Target::Wgsl; N];
        let (mut i, mut n) = (0, 0);
        while i < Target::STAGES.len() {
            let (target, c, f) = Target::STAGES[i];
            if (compute && c) || (fragment && f) {
                assert!(n < N, "more targets than the list's length");
                out[n] = target;
                n += 1;
            }
            i += 1;
        }
        assert!(n == N, "fewer targets than the list's length");
        out
    }

    pub const fn for_stage(stage: Stage) -> &'static [Target] {
        match stage {
            Stage::Compute => Target::COMPUTE,
            Stage::Fragment => Target::FRAGMENT,
        }
    }

    /// The target whose [`Target::name`] is `name`.
    pub fn named(name: &str) -> Option<Target> {
        Target::ALL.iter().copied().find(|t| t.name() == name)
    }

    /// Stable name, used in manifests.
    pub const fn name(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::NagaWgsl => "naga-wgsl",
            Target::Spirv => "spirv",
            Target::SpirvAsm => "spirv-asm",
            Target::Glsl450 => "glsl-450",
            Target::GlslEs310 => "glsl-es-310",
            Target::HlslSm51 => "hlsl-sm51",
            Target::HlslSm60 => "hlsl-sm60",
            Target::Msl21 => "msl-21",
            Target::GlslEs300Vertex => "glsl-es-300-vertex",
            Target::GlslEs300Fragment => "glsl-es-300-fragment",
            Target::HlslSm50 => "hlsl-sm50",
        }
    }

    /// File name suffix after the module slug.
    pub const fn extension(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::NagaWgsl => "naga.wgsl",
            Target::Spirv => "spv",
            Target::SpirvAsm => "spvasm",
            Target::Glsl450 => "450.comp",
            Target::GlslEs310 => "es310.comp",
            Target::HlslSm51 => "sm51.hlsl",
            Target::HlslSm60 => "sm60.hlsl",
            Target::Msl21 => "msl",
            Target::GlslEs300Vertex => "es300.vert",
            Target::GlslEs300Fragment => "es300.frag",
            Target::HlslSm50 => "sm50.hlsl",
        }
    }

    /// Whether the file is text (everything but the SPIR-V binary).
    pub const fn is_text(self) -> bool {
        !matches!(self, Target::Spirv)
    }
}

/// A shader stage of an emitted entry point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum ShaderStage {
    Compute,
    Vertex,
    Fragment,
}

impl ShaderStage {
    /// The WGSL entry point of this stage (crate assao-model's names).
    pub const fn wgsl_entry(self) -> &'static str {
        match self {
            ShaderStage::Compute => COMPUTE_ENTRY,
            ShaderStage::Vertex => VERTEX_ENTRY,
            ShaderStage::Fragment => FRAGMENT_ENTRY,
        }
    }

    /// The entry points a module of `stage` declares, in declaration order.
    pub const fn of(stage: Stage) -> &'static [ShaderStage] {
        match stage {
            Stage::Compute => &[ShaderStage::Compute],
            Stage::Fragment => &[ShaderStage::Vertex, ShaderStage::Fragment],
        }
    }
}

/// An entry point as a back end named it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct EntryPoint {
    pub stage: ShaderStage,
    pub name: String,
    /// GLSL only: the names naga gave the bindings this entry point uses, from its GLSL
    /// reflection (what `glGetUniformBlockIndex` / `glGetUniformLocation` take; GLSL ES 3.00
    /// has no binding qualifiers). Empty for the other targets.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gl_names: Vec<GlName>,
}

/// One GLSL name of a binding: a uniform or storage block, an image, or a combined
/// texture-sampler (`sampler` is the sampler's binding then).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct GlName {
    pub binding: u32,
    pub name: String,
    pub sampler: Option<u32>,
}
