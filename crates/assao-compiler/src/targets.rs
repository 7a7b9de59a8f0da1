//! The output targets and the naga calls that produce them from one validated module.

use crate::reflect;
use crate::Error;
use naga::back::{glsl, hlsl, msl, spv, wgsl};
use naga::valid::ModuleInfo;
use serde::Serialize;
use std::collections::BTreeMap;

/// One emitted file kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Target {
    /// The template output, as written for review (with a header).
    Wgsl,
    /// naga's re-emitted WGSL (normalised: what a WebGPU implementation sees after naga).
    NagaWgsl,
    /// SPIR-V 1.0 binary (Vulkan 1.1 environment).
    Spirv,
    /// Text disassembly of [`Target::Spirv`], for review.
    SpirvAsm,
    /// GLSL 4.50 core, compute.
    Glsl450,
    /// GLSL ES 3.10, compute.
    GlslEs310,
    /// HLSL shader model 5.1.
    HlslSm51,
    /// HLSL shader model 6.0.
    HlslSm60,
    /// Metal Shading Language 2.1.
    Msl21,
}

impl Target {
    pub const ALL: &'static [Target] = &[
        Target::Wgsl,
        Target::NagaWgsl,
        Target::Spirv,
        Target::SpirvAsm,
        Target::Glsl450,
        Target::GlslEs310,
        Target::HlslSm51,
        Target::HlslSm60,
        Target::Msl21,
    ];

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
        }
    }

    /// Whether the file is text (everything but the SPIR-V binary).
    pub const fn is_text(self) -> bool {
        !matches!(self, Target::Spirv)
    }

    /// The line-comment prefix of the target's language.
    const fn comment(self) -> &'static str {
        match self {
            Target::SpirvAsm => ";",
            _ => "//",
        }
    }
}

/// What one target produced: the file, or why it was not emitted.
#[derive(Clone, Debug)]
pub enum Emitted {
    File { bytes: Vec<u8>, entry_point: String },
    Skipped { reason: String },
}

/// Prefixes `header` lines as comments of the target's language; for GLSL after `#version`,
/// which must come first (GLSL ES allows nothing before it).
pub(crate) fn with_header(target: Target, header: &[String], body: &str) -> Vec<u8> {
    let mut text = String::new();
    let mut body = body;
    if matches!(target, Target::Glsl450 | Target::GlslEs310) {
        let (version, rest) = body.split_once('\n').unwrap_or((body, ""));
        text.push_str(version);
        text.push('\n');
        body = rest;
    }
    for line in header {
        text.push_str(target.comment());
        text.push(' ');
        text.push_str(line);
        text.push('\n');
    }
    text.push_str(body);
    text.into_bytes()
}

/// The entry point every pass module declares.
pub const ENTRY_POINT: &str = "main";

fn backend_error(slug: &str, target: Target, e: impl std::fmt::Display) -> Error {
    Error::Backend {
        slug: slug.to_owned(),
        target: target.name(),
        message: e.to_string(),
    }
}

/// Emits every target but [`Target::Wgsl`] (the template output) for a validated module.
/// `header` lines are prefixed with each language's comment marker.
pub fn emit_all(
    slug: &str,
    module: &naga::Module,
    info: &ModuleInfo,
    header: &[String],
    layout: &reflect::Layout,
) -> Result<BTreeMap<Target, Emitted>, Error> {
    let mut out = BTreeMap::new();
    let with_header = |target: Target, body: String| with_header(target, header, &body);
    let file = |bytes: Vec<u8>, entry_point: &str| Emitted::File {
        bytes,
        entry_point: entry_point.to_owned(),
    };

    let naga_wgsl = wgsl::write_string(module, info, wgsl::WriterFlags::empty())
        .map_err(|e| backend_error(slug, Target::NagaWgsl, e))?;
    out.insert(
        Target::NagaWgsl,
        file(with_header(Target::NagaWgsl, naga_wgsl), ENTRY_POINT),
    );

    let spv_options = spv::Options {
        lang_version: (1, 0),
        flags: spv::WriterFlags::empty(),
        ..Default::default()
    };
    let spv_pipeline = spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: ENTRY_POINT.to_owned(),
    };
    let words = spv::write_vec(module, info, &spv_options, Some(&spv_pipeline))
        .map_err(|e| backend_error(slug, Target::Spirv, e))?;
    let asm = disassemble(&words).map_err(|e| backend_error(slug, Target::SpirvAsm, e))?;
    out.insert(
        Target::Spirv,
        file(
            words.iter().flat_map(|w| w.to_le_bytes()).collect(),
            ENTRY_POINT,
        ),
    );
    out.insert(
        Target::SpirvAsm,
        file(with_header(Target::SpirvAsm, asm), ENTRY_POINT),
    );

    for (target, version) in [
        (Target::Glsl450, glsl::Version::Desktop(450)),
        (
            Target::GlslEs310,
            glsl::Version::Embedded {
                version: 310,
                is_webgl: false,
            },
        ),
    ] {
        if let glsl::Version::Embedded { .. } = version {
            if let Some(reason) = layout.es_incompatibility() {
                out.insert(target, Emitted::Skipped { reason });
                continue;
            }
        }
        let options = glsl::Options {
            version,
            writer_flags: glsl::WriterFlags::empty(),
            binding_map: layout.glsl_binding_map(),
            zero_initialize_workgroup_memory: true,
        };
        let pipeline = glsl::PipelineOptions {
            shader_stage: naga::ShaderStage::Compute,
            entry_point: ENTRY_POINT.to_owned(),
            multiview: None,
        };
        let mut text = String::new();
        let mut writer = glsl::Writer::new(
            &mut text,
            module,
            info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .map_err(|e| backend_error(slug, target, e))?;
        writer.write().map_err(|e| backend_error(slug, target, e))?;
        out.insert(target, file(with_header(target, text), "main"));
    }

    for (target, shader_model) in [
        (Target::HlslSm51, hlsl::ShaderModel::V5_1),
        (Target::HlslSm60, hlsl::ShaderModel::V6_0),
    ] {
        let options = hlsl::Options {
            shader_model,
            ..Default::default()
        };
        let pipeline = hlsl::PipelineOptions { entry_point: None };
        let mut text = String::new();
        let reflection = hlsl::Writer::new(&mut text, &options, &pipeline)
            .write(module, info, None)
            .map_err(|e| backend_error(slug, target, e))?;
        let name = reflection
            .entry_point_names
            .into_iter()
            .next()
            .ok_or_else(|| Error::Internal(format!("{slug}: no HLSL entry point")))?
            .map_err(|e| backend_error(slug, target, e))?;
        out.insert(target, file(with_header(target, text), &name));
    }

    let mut per_entry_point_map = msl::EntryPointResourceMap::default();
    per_entry_point_map.insert(
        ENTRY_POINT.to_owned(),
        msl::EntryPointResources {
            resources: layout.msl_binding_map(),
            immediates_buffer: None,
            sizes_buffer: None,
        },
    );
    let msl_options = msl::Options {
        lang_version: (2, 1),
        per_entry_point_map,
        fake_missing_bindings: false,
        ..Default::default()
    };
    let msl_pipeline = msl::PipelineOptions {
        entry_point: Some((naga::ShaderStage::Compute, ENTRY_POINT.to_owned())),
        ..Default::default()
    };
    let (text, translation) = msl::write_string(module, info, &msl_options, &msl_pipeline)
        .map_err(|e| backend_error(slug, Target::Msl21, e))?;
    let name = translation
        .entry_point_names
        .into_iter()
        .next()
        .ok_or_else(|| Error::Internal(format!("{slug}: no MSL entry point")))?
        .map_err(|e| backend_error(slug, Target::Msl21, e))?;
    out.insert(Target::Msl21, file(with_header(Target::Msl21, text), &name));
    Ok(out)
}

/// SPIR-V binary to text, one instruction a line.
pub fn disassemble(words: &[u32]) -> Result<String, String> {
    use rspirv::binary::Disassemble;
    let module = rspirv::dr::load_words(words).map_err(|e| e.to_string())?;
    let mut text = module.disassemble();
    text.push('\n');
    Ok(text)
}
