//! Checks of the WGSL and SPIR-V files, parsed back with naga, and of the SPIR-V disassembly.

use super::*;

// ---------------------------------------------------------------------------------------------
// naga modules (WGSL and SPIR-V parsed back)

/// Whether a global's naga type and address space is what the manifest's binding kind says.
pub(crate) fn kind_mismatch(
    module: &naga::Module,
    var: &naga::GlobalVariable,
    kind: BindingKind,
) -> Option<String> {
    use naga::{AddressSpace, ImageClass, ImageDimension, ScalarKind, StorageAccess, TypeInner};
    let inner = &module.types[var.ty].inner;
    let arrayed = |dim: TextureDim| dim == TextureDim::D2Array;
    let ok = match kind {
        BindingKind::Uniform { size } => {
            var.space == AddressSpace::Uniform
                && matches!(inner, TypeInner::Struct { span, .. } if *span == size)
        }
        BindingKind::Texture { dim, .. } => {
            var.space == AddressSpace::Handle
                && matches!(inner, TypeInner::Image {
                    dim: ImageDimension::D2,
                    arrayed: a,
                    class: ImageClass::Sampled { kind: ScalarKind::Float, multi: false },
                } if *a == arrayed(dim))
        }
        BindingKind::StorageTexture { dim, format } => {
            let want = match format {
                StorageFormat::R16Float => naga::StorageFormat::R16Float,
                StorageFormat::R32Float => naga::StorageFormat::R32Float,
                StorageFormat::Rgba8Unorm => naga::StorageFormat::Rgba8Unorm,
                StorageFormat::Rgba16Float => naga::StorageFormat::Rgba16Float,
            };
            var.space == AddressSpace::Handle
                && matches!(inner, TypeInner::Image {
                    dim: ImageDimension::D2,
                    arrayed: a,
                    class: ImageClass::Storage { format: f, access },
                } if *a == arrayed(dim) && *f == want && access.contains(StorageAccess::STORE))
        }
        BindingKind::Sampler => {
            var.space == AddressSpace::Handle
                && matches!(inner, TypeInner::Sampler { comparison: false })
        }
        BindingKind::LoadCounter { read_write } => {
            let want = if read_write {
                StorageAccess::LOAD | StorageAccess::STORE
            } else {
                StorageAccess::LOAD
            };
            var.space == AddressSpace::Storage { access: want }
                && matches!(inner, TypeInner::Struct { .. })
        }
    };
    (!ok).then(|| format!("{:?} in {:?}", inner, var.space))
}

/// Checks a naga module read back from an emitted file. `names`: whether global and output
/// names survive the format (WGSL: yes; SPIR-V without debug info: no).
pub(crate) fn check_naga_module(
    r: &mut Report,
    m: &ModuleEntry,
    t: &TargetEntry,
    module: &naga::Module,
) {
    let names = matches!(t.target, Target::Wgsl | Target::NagaWgsl);
    // Bindings.
    let mut declared: BTreeMap<Gb, (String, &naga::GlobalVariable)> = BTreeMap::new();
    for (_, v) in module.global_variables.iter() {
        if let Some(rb) = &v.binding {
            let name = v.name.clone().unwrap_or_default();
            if declared.insert((rb.group, rb.binding), (name, v)).is_some() {
                r.fail(format!(
                    "@group({}) @binding({}) declared twice",
                    rb.group, rb.binding
                ));
            }
        }
    }
    if names {
        let got: BTreeSet<(u32, u32, String)> = declared
            .iter()
            .map(|(&(g, b), (n, _))| (g, b, n.clone()))
            .collect();
        let want: BTreeSet<(u32, u32, String)> = m
            .bindings
            .iter()
            .map(|b| (b.group, b.binding, backend_name(t.target, &b.name)))
            .collect();
        r.expect_eq("bindings (group, binding, name)", got, want);
    } else {
        let got: BTreeSet<Gb> = declared.keys().copied().collect();
        let want: BTreeSet<Gb> = m.bindings.iter().map(gb).collect();
        r.expect_eq("bindings (group, binding)", got, want);
    }
    for b in &m.bindings {
        if let Some((_, var)) = declared.get(&gb(b)) {
            if let Some(got) = kind_mismatch(module, var, b.kind) {
                r.fail(format!(
                    "binding `{}` ({}, {}): naga type {got}, the manifest says {:?}",
                    b.name, b.group, b.binding, b.kind
                ));
            }
        }
    }
    // Entry points.
    let got: Vec<(naga::ShaderStage, String)> = module
        .entry_points
        .iter()
        .map(|e| (e.stage, e.name.clone()))
        .collect();
    let want: Vec<(naga::ShaderStage, String)> = t
        .entry_points
        .iter()
        .map(|e| (naga_stage(e.stage), e.name.clone()))
        .collect();
    r.expect_eq("entry points (stage, name)", got, want);
    for ep in &module.entry_points {
        match ep.stage {
            naga::ShaderStage::Compute => r.expect_eq(
                "workgroup size",
                ep.workgroup_size,
                m.dispatch.workgroup_size,
            ),
            naga::ShaderStage::Fragment => {
                // `(name, location)` of the outputs: the result struct's members, or (naga's
                // SPIR-V front end, one output) the result itself.
                let location = |b: &Option<naga::Binding>| match b {
                    Some(naga::Binding::Location { location, .. }) => Some(*location),
                    _ => None,
                };
                let outputs: Vec<(String, Option<u32>)> = match &ep.function.result {
                    Some(res) => match &module.types[res.ty].inner {
                        naga::TypeInner::Struct { members, .. } if res.binding.is_none() => members
                            .iter()
                            .map(|mm| (mm.name.clone().unwrap_or_default(), location(&mm.binding)))
                            .collect(),
                        _ if res.binding.is_some() => {
                            vec![(String::new(), location(&res.binding))]
                        }
                        other => {
                            r.fail(format!(
                                "fragment entry `{}` returns {other:?} without a binding",
                                ep.name
                            ));
                            continue;
                        }
                    },
                    None => {
                        r.fail(format!("fragment entry `{}` returns nothing", ep.name));
                        continue;
                    }
                };
                if names {
                    let want: Vec<(String, Option<u32>)> = m
                        .render_targets
                        .iter()
                        .map(|rt| (backend_name(t.target, &rt.name), Some(rt.location)))
                        .collect();
                    r.expect_eq("fragment outputs (name, location)", outputs, want);
                } else {
                    let got: BTreeSet<Option<u32>> = outputs.iter().map(|o| o.1).collect();
                    let want: BTreeSet<Option<u32>> = m
                        .render_targets
                        .iter()
                        .map(|rt| Some(rt.location))
                        .collect();
                    r.expect_eq("fragment output locations", got, want);
                }
            }
            _ => {}
        }
    }
    if m.stage == Stage::Compute && !m.render_targets.is_empty() {
        r.fail("a compute module with render targets");
    }
}

pub(crate) fn check_wgsl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, bytes: &[u8]) {
    let src = match text(bytes) {
        Ok(s) => s,
        Err(e) => return r.fail(e),
    };
    match naga::front::wgsl::parse_str(src) {
        Ok(module) => check_naga_module(r, m, t, &module),
        Err(e) => r.fail(format!("naga cannot parse it: {}", e.emit_to_string(src))),
    }
}

pub(crate) fn check_spirv(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, bytes: &[u8]) {
    let word = |i: usize| {
        bytes
            .get(i * 4..i * 4 + 4)
            .map(|w| u32::from_le_bytes(w.try_into().unwrap()))
    };
    r.expect_eq("SPIR-V magic (little-endian)", word(0), Some(0x0723_0203));
    r.expect_eq("SPIR-V version word (1.0)", word(1), Some(0x0001_0000));
    match naga::front::spv::parse_u8_slice(bytes, &naga::front::spv::Options::default()) {
        Ok(module) => check_naga_module(r, m, t, &module),
        Err(e) => r.fail(format!("naga's SPIR-V front end cannot parse it: {e}")),
    }
}

/// The disassembly: descriptor decorations, entry points, local size and output locations.
pub(crate) fn check_spirv_asm(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str) {
    let mut sets: BTreeMap<&str, u32> = BTreeMap::new();
    let mut bindings: BTreeMap<&str, u32> = BTreeMap::new();
    let mut locations = BTreeSet::new();
    let mut entries = Vec::new();
    let mut local_sizes = Vec::new();
    for line in src.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let num = |i: usize| words.get(i).and_then(|w| w.parse::<u32>().ok());
        match words.as_slice() {
            ["OpDecorate", id, "DescriptorSet", _] => {
                sets.insert(id, num(3).unwrap_or(u32::MAX));
            }
            ["OpDecorate", id, "Binding", _] => {
                bindings.insert(id, num(3).unwrap_or(u32::MAX));
            }
            ["OpDecorate", _, "Location", _] => {
                locations.insert(num(3).unwrap_or(u32::MAX));
            }
            ["OpEntryPoint", model, _, name, ..] => {
                let stage = match *model {
                    "GLCompute" => Some(ShaderStage::Compute),
                    "Vertex" => Some(ShaderStage::Vertex),
                    "Fragment" => Some(ShaderStage::Fragment),
                    _ => None,
                };
                entries.push((stage, name.trim_matches('"').to_owned()));
            }
            ["OpExecutionMode", _, "LocalSize", ..] => {
                local_sizes.push([num(3), num(4), num(5)].map(|n| n.unwrap_or(u32::MAX)));
            }
            _ => {}
        }
    }
    let ids: BTreeSet<&str> = sets.keys().chain(bindings.keys()).copied().collect();
    let got: BTreeSet<Gb> = ids
        .iter()
        .map(|id| {
            (
                sets.get(id).copied().unwrap_or(u32::MAX),
                bindings.get(id).copied().unwrap_or(u32::MAX),
            )
        })
        .collect();
    let want: BTreeSet<Gb> = m.bindings.iter().map(gb).collect();
    r.expect_eq("OpDecorate DescriptorSet/Binding pairs", got, want);
    let want: Vec<(Option<ShaderStage>, String)> = t
        .entry_points
        .iter()
        .map(|e| (Some(e.stage), e.name.clone()))
        .collect();
    r.expect_eq("OpEntryPoint (stage, name)", entries, want);
    let want: Vec<[u32; 3]> = match m.stage {
        Stage::Compute => vec![m.dispatch.workgroup_size],
        Stage::Fragment => Vec::new(),
    };
    r.expect_eq("OpExecutionMode LocalSize", local_sizes, want);
    let want: BTreeSet<u32> = m.render_targets.iter().map(|rt| rt.location).collect();
    r.expect_eq("Location decorations (fragment outputs)", locations, want);
}
