//! The output targets and the naga calls that produce them from one validated module.

use crate::reflect;
use crate::Error;
use assao_model::{Stage, COMPUTE_ENTRY};
use naga::back::{glsl, hlsl, msl, spv, wgsl};
use naga::valid::ModuleInfo;
use std::collections::BTreeMap;

pub use assao_manifest::{EntryPoint, GlName, ShaderStage, Target};

/// Whether the file is GLSL (`#version` must come first).
const fn is_glsl(t: Target) -> bool {
    matches!(
        t,
        Target::Glsl450 | Target::GlslEs310 | Target::GlslEs300Vertex | Target::GlslEs300Fragment
    )
}

/// The line-comment prefix of the target's language.
const fn comment(t: Target) -> &'static str {
    match t {
        Target::SpirvAsm => ";",
        _ => "//",
    }
}

fn naga_stage(s: ShaderStage) -> naga::ShaderStage {
    match s {
        ShaderStage::Compute => naga::ShaderStage::Compute,
        ShaderStage::Vertex => naga::ShaderStage::Vertex,
        ShaderStage::Fragment => naga::ShaderStage::Fragment,
    }
}

fn gl_names(module: &naga::Module, info: &glsl::ReflectionInfo) -> Vec<GlName> {
    let binding = |h: naga::Handle<naga::GlobalVariable>| {
        module.global_variables[h]
            .binding
            .as_ref()
            .map_or(u32::MAX, |b| b.binding)
    };
    let mut out: Vec<GlName> = info
        .texture_mapping
        .iter()
        .map(|(name, m)| GlName {
            binding: binding(m.texture),
            name: name.clone(),
            sampler: m.sampler.map(binding),
        })
        .chain(info.uniforms.iter().map(|(&h, name)| GlName {
            binding: binding(h),
            name: name.clone(),
            sampler: None,
        }))
        .collect();
    out.sort();
    out
}

/// What one target produced: the file, or why it was not emitted.
#[derive(Clone, Debug)]
pub enum Emitted {
    /// The file and the entry points it holds, in declaration order.
    File {
        bytes: Vec<u8>,
        entry_points: Vec<EntryPoint>,
    },
    Skipped {
        reason: String,
    },
}

/// Prefixes `header` lines as comments of the target's language; for GLSL after `#version`,
/// which must come first (GLSL ES allows nothing before it).
pub(crate) fn with_header(target: Target, header: &[String], body: &str) -> Vec<u8> {
    let mut text = String::new();
    let mut body = body;
    if is_glsl(target) {
        let (version, rest) = body.split_once('\n').unwrap_or((body, ""));
        text.push_str(version);
        text.push('\n');
        body = rest;
    }
    for line in header {
        text.push_str(comment(target));
        text.push(' ');
        text.push_str(line);
        text.push('\n');
    }
    text.push_str(body);
    text.into_bytes()
}

fn backend_error(slug: &str, target: Target, e: impl std::fmt::Display) -> Error {
    Error::Backend {
        slug: slug.to_owned(),
        target: target.name(),
        message: e.to_string(),
    }
}

/// The WGSL entry points of a module of `stage`, with their WGSL names.
pub fn wgsl_entry_points(stage: Stage) -> Vec<EntryPoint> {
    ShaderStage::of(stage)
        .iter()
        .map(|&s| EntryPoint {
            stage: s,
            name: s.wgsl_entry().to_owned(),
            gl_names: Vec::new(),
        })
        .collect()
}

/// Emits every target of [`Target::for_stage`] but [`Target::Wgsl`] (the template output)
/// for a validated module. `header` lines are prefixed with each language's comment marker.
pub fn emit_all(
    slug: &str,
    stage: Stage,
    module: &naga::Module,
    info: &ModuleInfo,
    header: &[String],
    layout: &reflect::Layout,
) -> Result<BTreeMap<Target, Emitted>, Error> {
    let mut out = BTreeMap::new();
    let with_header = |target: Target, body: String| with_header(target, header, &body);
    let stages = ShaderStage::of(stage);
    let named = |names: Vec<String>| -> Vec<EntryPoint> {
        stages
            .iter()
            .zip(names)
            .map(|(&stage, name)| EntryPoint {
                stage,
                name,
                gl_names: Vec::new(),
            })
            .collect()
    };
    let file = |bytes: Vec<u8>, entry_points: Vec<EntryPoint>| Emitted::File {
        bytes,
        entry_points,
    };
    let targets = Target::for_stage(stage);

    let naga_wgsl = wgsl::write_string(module, info, wgsl::WriterFlags::empty())
        .map_err(|e| backend_error(slug, Target::NagaWgsl, e))?;
    out.insert(
        Target::NagaWgsl,
        file(
            with_header(Target::NagaWgsl, naga_wgsl),
            wgsl_entry_points(stage),
        ),
    );

    let spv_options = spv::Options {
        lang_version: (1, 0),
        flags: spv::WriterFlags::empty(),
        ..Default::default()
    };
    // A fragment module holds both its entry points (no pipeline options: all of them).
    let spv_pipeline = spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: COMPUTE_ENTRY.to_owned(),
    };
    let spv_pipeline = (stage == Stage::Compute).then_some(&spv_pipeline);
    let words = spv::write_vec(module, info, &spv_options, spv_pipeline)
        .map_err(|e| backend_error(slug, Target::Spirv, e))?;
    let asm = disassemble(&words).map_err(|e| backend_error(slug, Target::SpirvAsm, e))?;
    out.insert(
        Target::Spirv,
        file(
            words.iter().flat_map(|w| w.to_le_bytes()).collect(),
            wgsl_entry_points(stage),
        ),
    );
    out.insert(
        Target::SpirvAsm,
        file(with_header(Target::SpirvAsm, asm), wgsl_entry_points(stage)),
    );

    let es = |version| glsl::Version::Embedded {
        version,
        is_webgl: version == 300,
    };
    for (target, version, shader_stage) in [
        (
            Target::Glsl450,
            glsl::Version::Desktop(450),
            ShaderStage::Compute,
        ),
        (Target::GlslEs310, es(310), ShaderStage::Compute),
        (Target::GlslEs300Vertex, es(300), ShaderStage::Vertex),
        (Target::GlslEs300Fragment, es(300), ShaderStage::Fragment),
    ] {
        if !targets.contains(&target) {
            continue;
        }
        if let glsl::Version::Embedded { version, .. } = version {
            if let Some(reason) = layout.es_incompatibility(version) {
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
            shader_stage: naga_stage(shader_stage),
            entry_point: shader_stage.wgsl_entry().to_owned(),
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
        let reflection = writer.write().map_err(|e| backend_error(slug, target, e))?;
        // A GLSL shader's entry point is always `main`.
        let entry = vec![EntryPoint {
            stage: shader_stage,
            name: "main".to_owned(),
            gl_names: gl_names(module, &reflection),
        }];
        out.insert(target, file(with_header(target, text), entry));
    }

    for (target, shader_model) in [
        (Target::HlslSm50, hlsl::ShaderModel::V5_0),
        (Target::HlslSm51, hlsl::ShaderModel::V5_1),
        (Target::HlslSm60, hlsl::ShaderModel::V6_0),
    ] {
        if !targets.contains(&target) {
            continue;
        }
        let options = hlsl::Options {
            shader_model,
            // Every workgroup variable (the tiles, importance smoothing B's sum) is written
            // before a barrier and read after it, so naga's zero-initialisation (`tile =
            // (float3[324])0;` and a barrier) is not needed, and glslang's HLSL front end
            // rejects that array cast.
            zero_initialize_workgroup_memory: false,
            ..Default::default()
        };
        let pipeline = hlsl::PipelineOptions { entry_point: None };
        let mut text = String::new();
        let reflection = hlsl::Writer::new(&mut text, &options, &pipeline)
            .write(module, info, None)
            .map_err(|e| backend_error(slug, target, e))?;
        let names = reflection
            .entry_point_names
            .into_iter()
            .collect::<Result<Vec<String>, _>>()
            .map_err(|e| backend_error(slug, target, e))?;
        out.insert(target, file(with_header(target, text), named(names)));
    }

    let mut per_entry_point_map = msl::EntryPointResourceMap::default();
    for s in stages {
        per_entry_point_map.insert(
            s.wgsl_entry().to_owned(),
            msl::EntryPointResources {
                resources: layout.msl_binding_map(),
                immediates_buffer: None,
                sizes_buffer: None,
            },
        );
    }
    let msl_options = msl::Options {
        lang_version: (2, 1),
        per_entry_point_map,
        fake_missing_bindings: false,
        ..Default::default()
    };
    let msl_pipeline = msl::PipelineOptions {
        entry_point: match stage {
            Stage::Compute => Some((naga::ShaderStage::Compute, COMPUTE_ENTRY.to_owned())),
            Stage::Fragment => None,
        },
        ..Default::default()
    };
    let (text, translation) = msl::write_string(module, info, &msl_options, &msl_pipeline)
        .map_err(|e| backend_error(slug, Target::Msl21, e))?;
    let names = translation
        .entry_point_names
        .into_iter()
        .collect::<Result<Vec<String>, _>>()
        .map_err(|e| backend_error(slug, Target::Msl21, e))?;
    out.insert(
        Target::Msl21,
        file(with_header(Target::Msl21, text), named(names)),
    );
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
