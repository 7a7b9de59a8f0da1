//! The reflection a bundle's manifest records (bindings, entry points, workgroup sizes, render
//! targets, GLSL / HLSL / MSL slots) against what every emitted module file really declares:
//! naga's own reflection of the WGSL and SPIR-V files (parsed back with naga's front ends) and
//! text checks of the GLSL, HLSL, MSL and SPIR-V disassembly files, in naga's exact forms.
//! The manifest cannot drift from what was emitted without this test failing.
//!
//! naga's GLSL and MSL back ends declare only the resources an entry point uses, so those
//! checks take the used set from naga's validator run on the module's WGSL: a binding the entry
//! point uses must be declared with the manifest's slot, and nothing else may be declared.

use assao_compiler::bundle::{ModuleEntry, TargetEntry, MODULES_DIR};
use assao_compiler::reflect::{msl_table, BindingClass, BindingReflection};
use assao_compiler::{Bundle, BundleInputs, ShaderStage, Target};
use assao_model::bindings::{BindingKind, StorageFormat, TextureDim};
use assao_model::Stage;
use std::collections::{BTreeMap, BTreeSet};

type Gb = (u32, u32);

fn naga_stage(s: ShaderStage) -> naga::ShaderStage {
    match s {
        ShaderStage::Compute => naga::ShaderStage::Compute,
        ShaderStage::Vertex => naga::ShaderStage::Vertex,
        ShaderStage::Fragment => naga::ShaderStage::Fragment,
    }
}

/// Collects failures with the module, target and file they are about.
struct Report<'a> {
    slug: &'a str,
    target: Target,
    file: &'a str,
    failures: &'a mut Vec<String>,
}

impl Report<'_> {
    fn fail(&mut self, msg: impl AsRef<str>) {
        self.failures.push(format!(
            "{} [{}] {}: {}",
            self.slug,
            self.target.name(),
            self.file,
            msg.as_ref()
        ));
    }

    fn expect_eq<T: PartialEq + std::fmt::Debug>(&mut self, what: &str, got: T, want: T) {
        if got != want {
            self.fail(format!(
                "{what}: the file has {got:?}, the manifest says {want:?}"
            ));
        }
    }
}

/// What naga's validator says about the module's template WGSL: the bindings each entry point
/// uses (by stage), the reference for the back ends that drop unused resources.
struct Usage {
    used: BTreeMap<ShaderStage, BTreeSet<Gb>>,
}

impl Usage {
    fn of(wgsl: &str) -> Result<Usage, String> {
        let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .map_err(|e| e.emit_to_string(wgsl))?;
        let mut used = BTreeMap::new();
        for (i, ep) in module.entry_points.iter().enumerate() {
            let stage = match ep.stage {
                naga::ShaderStage::Compute => ShaderStage::Compute,
                naga::ShaderStage::Vertex => ShaderStage::Vertex,
                naga::ShaderStage::Fragment => ShaderStage::Fragment,
                other => return Err(format!("unexpected stage {other:?}")),
            };
            let fi = info.get_entry_point(i);
            let set: BTreeSet<Gb> = module
                .global_variables
                .iter()
                .filter(|(h, _)| !fi[*h].is_empty())
                .filter_map(|(_, v)| v.binding.as_ref().map(|b| (b.group, b.binding)))
                .collect();
            used.insert(stage, set);
        }
        Ok(Usage { used })
    }

    fn used(&self, stage: ShaderStage) -> BTreeSet<Gb> {
        self.used.get(&stage).cloned().unwrap_or_default()
    }
}

fn gb(b: &BindingReflection) -> Gb {
    (b.group, b.binding)
}

fn text(bytes: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8: {e}"))
}

/// A WGSL name as a naga back end writes it. naga's namer appends `_` to an identifier that
/// ends in a digit (so its own `_1`, `_2` suffixes cannot collide), e.g. the output member
/// `slice0` becomes `slice0_` in naga's WGSL, HLSL and MSL; the template WGSL keeps the name.
fn backend_name(target: Target, name: &str) -> String {
    if target != Target::Wgsl && name.ends_with(|c: char| c.is_ascii_digit()) {
        format!("{name}_")
    } else {
        name.to_owned()
    }
}

// ---------------------------------------------------------------------------------------------
// naga modules (WGSL and SPIR-V parsed back)

/// Whether a global's naga type and address space is what the manifest's binding kind says.
fn kind_mismatch(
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
fn check_naga_module(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, module: &naga::Module) {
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

fn check_wgsl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, bytes: &[u8]) {
    let src = match text(bytes) {
        Ok(s) => s,
        Err(e) => return r.fail(e),
    };
    match naga::front::wgsl::parse_str(src) {
        Ok(module) => check_naga_module(r, m, t, &module),
        Err(e) => r.fail(format!("naga cannot parse it: {}", e.emit_to_string(src))),
    }
}

fn check_spirv(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, bytes: &[u8]) {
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
fn check_spirv_asm(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str) {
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

// ---------------------------------------------------------------------------------------------
// GLSL

fn split_digits(s: &str) -> Option<(u32, &str)> {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    Some((s[..end].parse().ok()?, &s[end..]))
}

/// The `(group, binding)` of naga's GLSL name `_group_G_binding_B_<suffix>` in `line`.
fn glsl_resource_name(line: &str, suffix: &str) -> Option<Gb> {
    let i = line.find("_group_")?;
    let (g, rest) = split_digits(&line[i + "_group_".len()..])?;
    let (b, rest) = split_digits(rest.strip_prefix("_binding_")?)?;
    let rest = rest.strip_prefix('_')?.strip_prefix(suffix)?;
    rest.starts_with(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .then_some((g, b))
}

/// The qualifiers of a leading `layout(...)`, and the rest of the line.
fn layout_qualifiers(line: &str) -> (Vec<String>, &str) {
    let Some(rest) = line.strip_prefix("layout(") else {
        return (Vec::new(), line);
    };
    let Some(end) = rest.find(')') else {
        return (Vec::new(), line);
    };
    let quals = rest[..end]
        .split(',')
        .map(|q| q.split_whitespace().collect::<Vec<_>>().join(" "))
        .collect();
    (quals, rest[end + 1..].trim_start())
}

fn glsl_storage_format(format: StorageFormat) -> &'static str {
    match format {
        StorageFormat::R16Float => "r16f",
        StorageFormat::R32Float => "r32f",
        StorageFormat::Rgba8Unorm => "rgba8",
        StorageFormat::Rgba16Float => "rgba16f",
    }
}

/// Whether a GLSL resource declaration has the shape of the binding's kind.
fn glsl_shape(quals: &[String], rest: &str, kind: BindingKind) -> Result<(), String> {
    let has = |q: &str| quals.iter().any(|x| x == q);
    let dim = |d: TextureDim| {
        if d == TextureDim::D2Array {
            "2DArray "
        } else {
            "2D "
        }
    };
    let ok = match kind {
        BindingKind::Uniform { .. } => {
            has("std140") && rest.starts_with("uniform ") && rest.contains("_block_")
        }
        BindingKind::LoadCounter { read_write } => {
            has("std430")
                && rest.starts_with(if read_write {
                    "buffer "
                } else {
                    "readonly buffer "
                })
                && rest.contains("_block_")
        }
        BindingKind::Texture { dim: d, .. } => {
            rest.starts_with("uniform ") && rest.contains(&format!("sampler{}", dim(d)))
        }
        BindingKind::StorageTexture { dim: d, format } => {
            has(glsl_storage_format(format))
                && rest.starts_with("writeonly uniform ")
                && rest.contains(&format!("image{}", dim(d)))
        }
        BindingKind::Sampler => false,
    };
    if ok {
        Ok(())
    } else {
        Err(format!("not the declaration of a {kind:?}"))
    }
}

fn check_glsl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str, usage: &Usage) {
    let (stage, version, suffix, es300) = match t.target {
        Target::Glsl450 => (ShaderStage::Compute, "#version 450 core", "cs", false),
        Target::GlslEs310 => (ShaderStage::Compute, "#version 310 es", "cs", false),
        Target::GlslEs300Vertex => (ShaderStage::Vertex, "#version 300 es", "vs", true),
        Target::GlslEs300Fragment => (ShaderStage::Fragment, "#version 300 es", "fs", true),
        other => unreachable!("{other:?} is not GLSL"),
    };
    r.expect_eq("first line", src.lines().next(), Some(version));
    let want = vec![(stage, "main".to_owned())];
    let got: Vec<(ShaderStage, String)> = t
        .entry_points
        .iter()
        .map(|e| (e.stage, e.name.clone()))
        .collect();
    r.expect_eq("manifest entry points of a GLSL file", got, want);
    if !src.lines().any(|l| l == "void main() {") {
        r.fail("no `void main() {`");
    }
    if !ShaderStage::of(m.stage).contains(&stage) {
        r.fail(format!("a {stage:?} GLSL file for a {:?} module", m.stage));
    }

    // The resource declarations naga wrote: top-level lines naming `_group_G_binding_B_<sfx>`.
    let mut decls: BTreeMap<Gb, &str> = BTreeMap::new();
    for line in src.lines() {
        if line.starts_with(char::is_whitespace) || !line.ends_with(';') {
            continue;
        }
        if let Some(key) = glsl_resource_name(line, suffix) {
            if decls.insert(key, line).is_some() {
                r.fail(format!("{key:?} declared twice"));
            }
        }
    }
    let used = usage.used(stage);
    let by_gb: BTreeMap<Gb, &BindingReflection> = m.bindings.iter().map(|b| (gb(b), b)).collect();
    for (&key, line) in &decls {
        if !by_gb.contains_key(&key) {
            r.fail(format!(
                "declares {key:?}, which is not a manifest binding: `{line}`"
            ));
        }
    }
    for b in &m.bindings {
        let decl = decls.get(&gb(b)).copied();
        let which = format!("binding `{}` ({}, {})", b.name, b.group, b.binding);
        if b.class == BindingClass::Sampler {
            if b.glsl_binding.is_some() {
                r.fail(format!(
                    "{which}: a sampler with glsl_binding {:?}",
                    b.glsl_binding
                ));
            }
            if let Some(line) = decl {
                r.fail(format!("{which}: a sampler declared on its own: `{line}`"));
            }
            continue;
        }
        let Some(line) = decl else {
            if used.contains(&gb(b)) {
                r.fail(format!(
                    "{which}: the {stage:?} entry point uses it but the file does not declare it"
                ));
            }
            continue;
        };
        if !used.contains(&gb(b)) {
            r.fail(format!(
                "{which}: declared though naga says the {stage:?} entry point does not use it"
            ));
        }
        let (quals, rest) = layout_qualifiers(line);
        if let Err(e) = glsl_shape(&quals, rest, b.kind) {
            r.fail(format!("{which}: {e}: `{line}`"));
        }
        let binding_q: Vec<&String> = quals.iter().filter(|q| q.starts_with("binding")).collect();
        if es300 {
            if !binding_q.is_empty() {
                r.fail(format!(
                    "{which}: GLSL ES 3.00 has no binding qualifiers: `{line}`"
                ));
            }
        } else {
            let Some(n) = b.glsl_binding else {
                r.fail(format!("{which}: glsl_binding is None for a {:?}", b.class));
                continue;
            };
            let want = format!("binding = {n}");
            if binding_q != [&want] {
                r.fail(format!(
                    "{which}: glsl_binding {n} but the declaration has {binding_q:?}: `{line}`"
                ));
            }
        }
    }
    if es300 {
        // WebGL2 takes textures as plain `uniform highp samplerXX` (no binding qualifier); they
        // are exactly the texture bindings the entry point uses.
        let samplers = src
            .lines()
            .filter(|l| l.starts_with("uniform highp sampler"))
            .count();
        let textures = m
            .bindings
            .iter()
            .filter(|b| b.class == BindingClass::SampledTexture && used.contains(&gb(b)))
            .count();
        r.expect_eq("`uniform highp sampler` lines", samplers, textures);
        if src.contains("binding =") || src.contains("binding=") {
            r.fail("GLSL ES 3.00 text contains a binding qualifier");
        }
    }
    // Compute: local size. Fragment: one `layout(location = n) out` per render target.
    let local: Vec<&str> = src
        .lines()
        .filter(|l| l.starts_with("layout(local_size_x"))
        .collect();
    if stage == ShaderStage::Compute {
        let [x, y, z] = m.dispatch.workgroup_size;
        let want =
            format!("layout(local_size_x = {x}, local_size_y = {y}, local_size_z = {z}) in;");
        r.expect_eq("local size", local, vec![want.as_str()]);
    } else if !local.is_empty() {
        r.fail("a local size in a graphics shader");
    }
    if stage == ShaderStage::Fragment {
        let mut got = BTreeSet::new();
        for line in src.lines().filter(|l| l.starts_with("layout(location = ")) {
            let (quals, rest) = layout_qualifiers(line);
            let loc = quals
                .first()
                .and_then(|q| q.strip_prefix("location = "))
                .and_then(|n| n.parse::<u32>().ok());
            match loc {
                Some(n) if rest.starts_with("out ") => {
                    got.insert(n);
                }
                _ => r.fail(format!("unexpected location declaration `{line}`")),
            }
        }
        let want: BTreeSet<u32> = m.render_targets.iter().map(|rt| rt.location).collect();
        r.expect_eq("`layout(location = n) out` declarations", got, want);
    }
}

// ---------------------------------------------------------------------------------------------
// HLSL

fn check_hlsl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str) {
    let top: Vec<&str> = src
        .lines()
        .filter(|l| !l.starts_with(char::is_whitespace))
        .collect();
    let has_sampler = m.bindings.iter().any(|b| b.class == BindingClass::Sampler);
    let sm50 = t.target == Target::HlslSm50;
    if sm50 {
        if m.stage != Stage::Fragment {
            r.fail("SM 5.0 HLSL for a compute module");
        }
        if has_sampler {
            r.fail("SM 5.0 HLSL for a module with a sampler (naga's heap needs SM 5.1)");
        }
        if src.contains("nagaSamplerHeap") {
            r.fail("SM 5.0 file uses nagaSamplerHeap");
        }
        let spaces: BTreeSet<&str> = src
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .filter(|w| {
                w.strip_prefix("space")
                    .is_some_and(|n| !n.is_empty() && n.bytes().all(|c| c.is_ascii_digit()))
            })
            .collect();
        if !spaces.is_empty() || src.contains(", space") {
            r.fail(format!(
                "SM 5.0 has no register spaces, the file names {spaces:?}"
            ));
        }
    } else {
        r.expect_eq(
            "nagaSamplerHeap present (iff the module has a sampler)",
            src.contains("nagaSamplerHeap"),
            has_sampler,
        );
    }
    for b in &m.bindings {
        let which = format!("binding `{}` ({}, {})", b.name, b.group, b.binding);
        if b.class == BindingClass::Sampler {
            // `sampler heap nagaSamplerHeap[nagaGroupGSamplerIndexArray[B]]` (+ a note).
            let heap = b.hlsl_register.find("nagaSamplerHeap[").and_then(|at| {
                let rest = &b.hlsl_register[at..];
                let mut depth = 0;
                for (i, c) in rest.char_indices() {
                    match c {
                        '[' => depth += 1,
                        ']' if depth == 1 => return Some(&rest[..=i]),
                        ']' => depth -= 1,
                        _ => {}
                    }
                }
                None
            });
            let Some(heap) = heap else {
                r.fail(format!(
                    "{which}: sampler hlsl_register `{}` does not name the sampler heap",
                    b.hlsl_register
                ));
                continue;
            };
            let index = format!(
                "nagaSamplerHeap[nagaGroup{}SamplerIndexArray[{}]]",
                b.group, b.binding
            );
            if heap != index {
                r.fail(format!(
                    "{which}: hlsl_register `{}` is not this binding's heap slot `{index}`",
                    b.hlsl_register
                ));
            }
            let want = format!(
                "static const SamplerState {} = {heap};",
                backend_name(t.target, &b.name)
            );
            if !top.contains(&want.as_str()) {
                r.fail(format!("{which}: no line `{want}`"));
            }
            // The structured record an engine binds by: the heap and the index buffer as
            // declared, and this binding's entry.
            match &b.hlsl_sampler_heap {
                None => r.fail(format!("{which}: no hlsl_sampler_heap")),
                Some(h) => {
                    for want in [
                        format!(
                            "SamplerState {}[{}]: register({});",
                            h.heap, h.size, h.heap_register
                        ),
                        format!(
                            "StructuredBuffer<uint> {} : register({});",
                            h.index_buffer, h.index_register
                        ),
                    ] {
                        if !top.contains(&want.as_str()) {
                            r.fail(format!("{which}: no line `{want}`"));
                        }
                    }
                    if heap != format!("{}[{}[{}]]", h.heap, h.index_buffer, h.index) {
                        r.fail(format!("{which}: hlsl_sampler_heap {h:?} is not `{heap}`"));
                    }
                }
            }
            continue;
        }
        let reg = b
            .hlsl_register
            .strip_suffix(", space0")
            .unwrap_or(&b.hlsl_register);
        let decl: Vec<&&str> = top
            .iter()
            .filter(|l| l.contains(&format!(" {} : register(", backend_name(t.target, &b.name))))
            .collect();
        let [line] = decl.as_slice() else {
            r.fail(format!(
                "{which}: {} declarations `{} : register(..)`, want one",
                decl.len(),
                b.name
            ));
            continue;
        };
        if !line.contains(&format!("register({reg})")) {
            r.fail(format!(
                "{which}: hlsl_register `{}` but the declaration is `{line}`",
                b.hlsl_register
            ));
        }
        let shape = match b.kind {
            BindingKind::Uniform { .. } => {
                line.starts_with(&format!("cbuffer {} ", backend_name(t.target, &b.name)))
            }
            BindingKind::Texture { dim, .. } => line.starts_with(if dim == TextureDim::D2Array {
                "Texture2DArray<"
            } else {
                "Texture2D<"
            }),
            BindingKind::StorageTexture { dim, .. } => {
                line.starts_with(if dim == TextureDim::D2Array {
                    "RWTexture2DArray<"
                } else {
                    "RWTexture2D<"
                })
            }
            BindingKind::LoadCounter { read_write } => line.starts_with(if read_write {
                "RWByteAddressBuffer "
            } else {
                "ByteAddressBuffer "
            }),
            BindingKind::Sampler => unreachable!(),
        };
        if !shape {
            r.fail(format!(
                "{which}: not the declaration of a {:?}: `{line}`",
                b.kind
            ));
        }
    }
    // Nothing else is bound: every register declaration is a manifest binding or naga's
    // sampler heap (and its index buffers), every heap sampler a manifest sampler.
    let names: BTreeSet<String> = m
        .bindings
        .iter()
        .map(|b| backend_name(t.target, &b.name))
        .collect();
    let samplers: BTreeSet<String> = m
        .bindings
        .iter()
        .filter(|b| b.class == BindingClass::Sampler)
        .map(|b| backend_name(t.target, &b.name))
        .collect();
    for line in &top {
        let declared = if let Some((head, _)) = line.split_once(": register(") {
            head.split_whitespace()
                .last()
                .map(|n| n.split('[').next().unwrap_or(n))
        } else if let Some(rest) = line.strip_prefix("static const SamplerState ") {
            let name = rest.split_whitespace().next();
            if !name.is_some_and(|n| samplers.contains(n)) {
                r.fail(format!(
                    "a heap sampler that is no manifest sampler: `{line}`"
                ));
            }
            continue;
        } else {
            continue;
        };
        let Some(name) = declared else { continue };
        let heap = has_sampler
            && (name == "nagaSamplerHeap"
                || name == "nagaComparisonSamplerHeap"
                || (name.starts_with("nagaGroup") && name.ends_with("SamplerIndexArray")));
        if !heap && !names.contains(name) {
            r.fail(format!(
                "declares `{name}`, which is not a manifest binding: `{line}`"
            ));
        }
    }
    // Entry points: function definitions; compute ones right after their `[numthreads]`.
    let got: Vec<ShaderStage> = t.entry_points.iter().map(|e| e.stage).collect();
    r.expect_eq(
        "manifest entry point stages",
        got,
        ShaderStage::of(m.stage).to_vec(),
    );
    for ep in &t.entry_points {
        let at = top.iter().position(|l| {
            !l.ends_with(';')
                && l.split_once('(')
                    .is_some_and(|(head, _)| head.split_whitespace().last() == Some(&ep.name))
                && l.split_whitespace().count() >= 2
        });
        let Some(at) = at else {
            r.fail(format!("no definition of entry point `{}`", ep.name));
            continue;
        };
        if ep.stage == ShaderStage::Compute {
            let [x, y, z] = m.dispatch.workgroup_size;
            let want = format!("[numthreads({x}, {y}, {z})]");
            r.expect_eq(
                &format!("attribute before `{}`", ep.name),
                at.checked_sub(1).map(|i| top[i]),
                Some(want.as_str()),
            );
        }
    }
    if sm50 {
        // The pixel shader's output struct: `float4 <name> : SV_Target<n>;`.
        let got = named_outputs(src.lines(), " : SV_Target", ";");
        r.expect_eq(
            "SV_Target outputs (name, n)",
            got,
            wanted_outputs(m, t.target),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// MSL

fn check_msl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str, usage: &Usage) {
    let lines: Vec<&str> = src.lines().collect();
    let got: Vec<ShaderStage> = t.entry_points.iter().map(|e| e.stage).collect();
    r.expect_eq(
        "manifest entry point stages",
        got,
        ShaderStage::of(m.stage).to_vec(),
    );
    let by_name: BTreeMap<String, &BindingReflection> = m
        .bindings
        .iter()
        .map(|b| (backend_name(t.target, &b.name), b))
        .collect();
    for ep in &t.entry_points {
        let keyword = match ep.stage {
            ShaderStage::Compute => "kernel",
            ShaderStage::Vertex => "vertex",
            ShaderStage::Fragment => "fragment",
        };
        let open = format!(" {}(", ep.name);
        let at = lines.iter().position(|l| {
            !l.starts_with(char::is_whitespace)
                && l.ends_with(&open[1..])
                && l.contains(&open)
                && (l.starts_with(&format!("{keyword} ")) || l.contains(&format!("]] {keyword} ")))
        });
        let Some(at) = at else {
            r.fail(format!("no `{keyword} ... {}(` definition", ep.name));
            continue;
        };
        if ep.stage == ShaderStage::Compute {
            let [x, y, z] = m.dispatch.workgroup_size;
            let want = format!("[[max_total_threads_per_threadgroup({})]]", x * y * z);
            if !lines[at].starts_with(&want) {
                r.fail(format!("`{}` is not `{want} ...`", lines[at]));
            }
        }
        // Parameters: `  type name [[attr]]` then `, type name [[attr]]` up to `) {`.
        let mut params: BTreeMap<String, String> = BTreeMap::new();
        for line in &lines[at + 1..] {
            if line.starts_with(')') {
                break;
            }
            let p = line.trim_start_matches([' ', ',']);
            // Workgroup memory (the prepare pass's tile) is passed as a `threadgroup` reference
            // without an attribute: not a binding.
            if p.starts_with("threadgroup ") {
                continue;
            }
            let Some((decl, attr)) = p.split_once(" [[") else {
                r.fail(format!(
                    "`{}`: parameter without attribute `{line}`",
                    ep.name
                ));
                continue;
            };
            let name = decl.split_whitespace().last().unwrap_or_default();
            params.insert(name.to_owned(), format!("[[{attr}"));
        }
        let used = usage.used(ep.stage);
        for b in &m.bindings {
            let which = format!(
                "`{}`: binding `{}` ({}, {})",
                ep.name, b.name, b.group, b.binding
            );
            let want = format!("[[{}({})]]", msl_table(b.class), b.msl_slot);
            match (
                params.get(&backend_name(t.target, &b.name)),
                used.contains(&gb(b)),
            ) {
                (Some(attr), _) if *attr != want => r.fail(format!(
                    "{which}: msl_slot says {want}, the parameter has {attr}"
                )),
                (Some(_), false) => r.fail(format!(
                    "{which}: a parameter though naga says the entry point does not use it"
                )),
                (None, true) => r.fail(format!(
                    "{which}: used by the entry point but not a parameter"
                )),
                _ => {}
            }
        }
        for (name, attr) in &params {
            let resource = ["[[buffer(", "[[texture(", "[[sampler("]
                .iter()
                .any(|p| attr.starts_with(p));
            if resource && !by_name.contains_key(name) {
                r.fail(format!(
                    "`{}`: parameter `{name} {attr}` is not a manifest binding",
                    ep.name
                ));
            }
        }
        if ep.stage == ShaderStage::Fragment {
            // `struct <ep>Output { metal::float4 <name> [[color(n)]]; ... };`
            let head = format!("struct {}Output {{", ep.name);
            let Some(start) = lines.iter().position(|l| *l == head) else {
                r.fail(format!("no `{head}`"));
                continue;
            };
            let body = lines[start + 1..]
                .iter()
                .copied()
                .take_while(|l| !l.starts_with('}'));
            let got = named_outputs(body, " [[color(", ")]];");
            r.expect_eq(
                "[[color(n)]] outputs (name, n)",
                got,
                wanted_outputs(m, t.target),
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------

/// What [`check_bundle`] found.
struct Checked {
    failures: Vec<String>,
    /// Files checked and targets skipped (with a reason), per target.
    checked: BTreeMap<Target, usize>,
    skipped: BTreeMap<Target, usize>,
    /// The bundle's module files (under `modules/`).
    module_files: usize,
}

/// Checks every module's manifest entry against every file it names, and that the manifest
/// names every module file of the bundle.
fn check_bundle(modules: &[ModuleEntry], files: &BTreeMap<String, Vec<u8>>) -> Checked {
    let mut failures = Vec::new();
    let mut checked: BTreeMap<Target, usize> = BTreeMap::new();
    let mut skipped: BTreeMap<Target, usize> = BTreeMap::new();
    let mut checked_files: BTreeSet<String> = BTreeSet::new();

    if modules.is_empty() {
        failures.push("the bundle has no modules".to_owned());
    }
    for m in modules {
        let got: Vec<Target> = m.targets.iter().map(|t| t.target).collect();
        if got != Target::for_stage(m.stage) {
            failures.push(format!(
                "{}: targets {got:?}, want every {:?} target {:?}",
                m.slug,
                m.stage,
                Target::for_stage(m.stage)
            ));
        }
        // The template WGSL is the reference for which bindings each entry point uses.
        let wgsl = m
            .targets
            .iter()
            .find(|t| t.target == Target::Wgsl)
            .and_then(|t| t.file.as_ref())
            .and_then(|f| files.get(f));
        let usage = match wgsl.map(|b| text(b).and_then(Usage::of)) {
            Some(Ok(u)) => u,
            Some(Err(e)) => {
                failures.push(format!(
                    "{}: the template WGSL does not validate: {e}",
                    m.slug
                ));
                continue;
            }
            None => {
                failures.push(format!("{}: no template WGSL file", m.slug));
                continue;
            }
        };
        for b in &m.bindings {
            if !usage.used.values().any(|u| u.contains(&gb(b))) {
                failures.push(format!(
                    "{}: binding `{}` ({}, {}) is used by no entry point",
                    m.slug, b.name, b.group, b.binding
                ));
            }
        }
        for t in &m.targets {
            let Some(file) = &t.file else {
                let reason = t.skipped.as_deref().unwrap_or("");
                if reason.trim().is_empty() {
                    failures.push(format!(
                        "{} [{}]: skipped without a reason",
                        m.slug,
                        t.target.name()
                    ));
                }
                if !t.entry_points.is_empty() || t.sha256.is_some() {
                    failures.push(format!(
                        "{} [{}]: skipped but has entry points or a hash",
                        m.slug,
                        t.target.name()
                    ));
                }
                *skipped.entry(t.target).or_default() += 1;
                continue;
            };
            let mut r = Report {
                slug: &m.slug,
                target: t.target,
                file,
                failures: &mut failures,
            };
            if t.skipped.is_some() {
                r.fail("has both a file and a skip reason");
            }
            let Some(bytes) = files.get(file) else {
                r.fail("the manifest names a file the bundle does not hold");
                continue;
            };
            match t.target {
                Target::Wgsl | Target::NagaWgsl => check_wgsl(&mut r, m, t, bytes),
                Target::Spirv => check_spirv(&mut r, m, t, bytes),
                Target::SpirvAsm
                | Target::Glsl450
                | Target::GlslEs310
                | Target::GlslEs300Vertex
                | Target::GlslEs300Fragment
                | Target::HlslSm50
                | Target::HlslSm51
                | Target::HlslSm60
                | Target::Msl21 => match text(bytes) {
                    Err(e) => r.fail(e),
                    Ok(src) => match t.target {
                        Target::SpirvAsm => check_spirv_asm(&mut r, m, t, src),
                        Target::HlslSm50 | Target::HlslSm51 | Target::HlslSm60 => {
                            check_hlsl(&mut r, m, t, src)
                        }
                        Target::Msl21 => check_msl(&mut r, m, t, src, &usage),
                        _ => check_glsl(&mut r, m, t, src, &usage),
                    },
                },
            }
            *checked.entry(t.target).or_default() += 1;
            if !checked_files.insert(file.to_owned()) {
                failures.push(format!("{file}: named by two targets"));
            }
        }
    }

    // Every module file of the bundle was checked: nothing skipped silently. (The other files,
    // `manifest.ron` and the documents generated from it, are not module outputs.)
    let all: BTreeSet<String> = files
        .keys()
        .filter(|p| p.starts_with(&format!("{MODULES_DIR}/")))
        .cloned()
        .collect();
    for p in all.difference(&checked_files) {
        failures.push(format!(
            "{p}: in the bundle but no manifest target names it"
        ));
    }

    Checked {
        failures,
        checked,
        skipped,
        module_files: all.len(),
    }
}

fn build() -> Bundle {
    Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap()
}

#[test]
fn manifest_reflection_matches_every_emitted_file() {
    let bundle = build();
    let Checked {
        mut failures,
        checked,
        skipped,
        module_files,
    } = check_bundle(&bundle.manifest.modules, &bundle.files);
    println!("reflection checks per target (files checked / skipped with a reason):");
    for &t in Target::ALL {
        println!(
            "  {:<22} {:>3} checked, {:>2} skipped",
            t.name(),
            checked.get(&t).copied().unwrap_or(0),
            skipped.get(&t).copied().unwrap_or(0)
        );
    }
    let total: usize = checked.values().sum();
    println!(
        "  {} modules, {total} files checked, {} module files in the bundle",
        bundle.manifest.modules.len(),
        module_files
    );
    if total != module_files {
        failures.push(format!(
            "{total} files checked but the bundle holds {} module files",
            module_files
        ));
    }
    for &t in Target::ALL {
        assert!(
            checked.get(&t).copied().unwrap_or(0) > 0,
            "no {} file was checked",
            t.name()
        );
    }
    assert!(
        failures.is_empty(),
        "{} reflection mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn binding(m: &mut ModuleEntry, class: BindingClass) -> &mut BindingReflection {
    m.bindings
        .iter_mut()
        .find(|b| b.class == class)
        .expect("a binding of that class")
}

fn target(m: &mut ModuleEntry, t: Target) -> &mut TargetEntry {
    m.targets
        .iter_mut()
        .find(|e| e.target == t)
        .expect("the target")
}

/// The check is not vacuous: each kind of drift between the manifest and the files, made on a
/// copy of the manifest, is reported for the module and the targets it affects, and only there.
#[test]
fn drift_in_any_field_is_reported() {
    let bundle = build();
    let modules = &bundle.manifest.modules;
    let find = |stage: Stage, pred: &dyn Fn(&ModuleEntry) -> bool| {
        modules
            .iter()
            .position(|m| m.stage == stage && pred(m))
            .expect("a module to mutate")
    };
    let has =
        |class: BindingClass| move |m: &ModuleEntry| m.bindings.iter().any(|b| b.class == class);
    let compute_tex = find(Stage::Compute, &has(BindingClass::SampledTexture));
    let compute_sampler = find(Stage::Compute, &has(BindingClass::Sampler));
    let fragment = find(Stage::Fragment, &|m| {
        m.targets.iter().all(|t| t.file.is_some())
    });
    type Mutation<'a> = (&'a str, usize, Box<dyn Fn(&mut ModuleEntry)>, &'a [Target]);
    let mutations: Vec<Mutation> = vec![
        (
            "glsl_binding",
            compute_tex,
            Box::new(|m| {
                let b = binding(m, BindingClass::SampledTexture);
                b.glsl_binding = b.glsl_binding.map(|n| n + 7);
            }),
            &[Target::Glsl450],
        ),
        (
            "msl_slot",
            compute_tex,
            Box::new(|m| binding(m, BindingClass::SampledTexture).msl_slot += 7),
            &[Target::Msl21],
        ),
        (
            "hlsl_register",
            compute_tex,
            Box::new(|m| binding(m, BindingClass::SampledTexture).hlsl_register = "t99".into()),
            &[Target::HlslSm51, Target::HlslSm60],
        ),
        (
            "sampler heap slot",
            compute_sampler,
            Box::new(|m| {
                binding(m, BindingClass::Sampler).hlsl_register =
                    "sampler heap nagaSamplerHeap[nagaGroup0SamplerIndexArray[9]]".into()
            }),
            &[Target::HlslSm51, Target::HlslSm60],
        ),
        (
            "binding name",
            compute_tex,
            Box::new(|m| binding(m, BindingClass::SampledTexture).name = "renamed".into()),
            &[
                Target::Wgsl,
                Target::NagaWgsl,
                Target::HlslSm60,
                Target::Msl21,
            ],
        ),
        (
            "texture dimension",
            compute_tex,
            Box::new(|m| {
                let b = binding(m, BindingClass::SampledTexture);
                if let BindingKind::Texture { dim, filterable } = b.kind {
                    let dim = match dim {
                        TextureDim::D2 => TextureDim::D2Array,
                        TextureDim::D2Array => TextureDim::D2,
                    };
                    b.kind = BindingKind::Texture { dim, filterable };
                }
            }),
            &[
                Target::Wgsl,
                Target::Spirv,
                Target::Glsl450,
                Target::HlslSm60,
            ],
        ),
        (
            "a binding left out",
            compute_tex,
            Box::new(|m| {
                m.bindings.pop();
            }),
            &[Target::Wgsl, Target::Spirv, Target::SpirvAsm],
        ),
        (
            "workgroup size",
            compute_tex,
            Box::new(|m| m.dispatch.workgroup_size = [16, 8, 1]),
            &[
                Target::NagaWgsl,
                Target::Spirv,
                Target::SpirvAsm,
                Target::Glsl450,
                Target::HlslSm51,
                Target::Msl21,
            ],
        ),
        (
            "MSL entry point name",
            compute_tex,
            Box::new(|m| target(m, Target::Msl21).entry_points[0].name = "main".into()),
            &[Target::Msl21],
        ),
        (
            "render target location",
            fragment,
            Box::new(|m| m.render_targets[0].location += 5),
            &[
                Target::Wgsl,
                Target::Spirv,
                Target::SpirvAsm,
                Target::GlslEs300Fragment,
                Target::HlslSm50,
                Target::Msl21,
            ],
        ),
        (
            "fragment binding left out",
            fragment,
            Box::new(|m| {
                m.bindings.pop();
            }),
            &[
                Target::Wgsl,
                Target::Spirv,
                Target::GlslEs300Fragment,
                Target::HlslSm50,
            ],
        ),
        (
            "a file dropped without a reason",
            fragment,
            Box::new(|m| {
                let t = target(m, Target::HlslSm50);
                t.file = None;
                t.skipped = None;
            }),
            &[Target::HlslSm50],
        ),
    ];
    for (what, index, mutate, targets) in mutations {
        let mut copy = modules.clone();
        mutate(&mut copy[index]);
        let slug = &copy[index].slug;
        let found = check_bundle(&copy, &bundle.files).failures;
        assert!(!found.is_empty(), "{what}: drift in {slug} went unreported");
        for f in &found {
            assert!(
                f.contains(slug.as_str()),
                "{what}: a failure about another module: {f}"
            );
        }
        for t in targets {
            assert!(
                found.iter().any(|f| f.contains(&format!("[{}]", t.name()))
                    || (f.contains(t.extension()) && f.contains("skipped without a reason"))),
                "{what}: nothing reported for {} in {slug}; found:\n{}",
                t.name(),
                found.join("\n")
            );
        }
    }
}

/// `(name, n)` of declarations `... <name><marker><n><suffix>` (HLSL `: SV_Target<n>;`, MSL
/// `[[color(<n>)]];`).
fn named_outputs<'a>(
    lines: impl Iterator<Item = &'a str>,
    marker: &str,
    suffix: &str,
) -> BTreeSet<(String, u32)> {
    lines
        .filter_map(|l| {
            let (decl, tail) = l.trim().split_once(marker)?;
            let n = tail.strip_suffix(suffix)?.parse().ok()?;
            Some((decl.split_whitespace().last()?.to_owned(), n))
        })
        .collect()
}

/// The module's render targets as (back-end name, location).
fn wanted_outputs(m: &ModuleEntry, target: Target) -> BTreeSet<(String, u32)> {
    m.render_targets
        .iter()
        .map(|rt| (backend_name(target, &rt.name), rt.location))
        .collect()
}

/// naga's GLSL names recorded per entry point (`gl_names`) are the names the GLSL files
/// declare, each for a binding of the module (a combined texture-sampler naming its sampler).
#[test]
fn glsl_names_in_the_manifest_are_declared_in_the_files() {
    let bundle = Bundle::build(&BundleInputs::builtin().unwrap(), &|| {}).unwrap();
    let mut checked = 0;
    for m in &bundle.manifest.modules {
        for t in &m.targets {
            let Some(file) = &t.file else { continue };
            let names: Vec<_> = t.entry_points.iter().flat_map(|e| &e.gl_names).collect();
            let glsl = matches!(
                t.target,
                Target::Glsl450
                    | Target::GlslEs310
                    | Target::GlslEs300Vertex
                    | Target::GlslEs300Fragment
            );
            assert_eq!(
                glsl,
                !names.is_empty() || t.target == Target::GlslEs300Vertex,
                "{} {:?}",
                m.slug,
                t.target
            );
            let text = String::from_utf8_lossy(&bundle.files[file]);
            for n in names {
                assert!(
                    text.contains(&n.name),
                    "{}: `{}` not in {file}",
                    m.slug,
                    n.name
                );
                let b = m
                    .bindings
                    .iter()
                    .find(|b| b.binding == n.binding)
                    .unwrap_or_else(|| panic!("{}: `{}` names no binding", m.slug, n.name));
                if let Some(s) = n.sampler {
                    let sampler = m.bindings.iter().find(|b| b.binding == s).unwrap();
                    assert_eq!(sampler.class, BindingClass::Sampler, "{}", m.slug);
                    assert_eq!(b.class, BindingClass::SampledTexture, "{}", m.slug);
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 250, "{checked}");
}
