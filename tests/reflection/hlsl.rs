//! Checks of the HLSL files (SM 5.1 and 6.0 compute, SM 5.0 vertex and pixel shaders).

use super::*;

// ---------------------------------------------------------------------------------------------
// HLSL

pub(crate) fn check_hlsl(r: &mut Report, m: &ModuleEntry, t: &TargetEntry, src: &str) {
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
