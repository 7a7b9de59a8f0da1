//! Checks of the GLSL files (4.50 and ES 3.10 compute, ES 3.00 vertex and fragment).

use super::*;

// ---------------------------------------------------------------------------------------------
// GLSL

pub(crate) fn split_digits(s: &str) -> Option<(u32, &str)> {
    let end = s.find(|c: char| !c.is_ascii_digit()).unwrap_or(s.len());
    Some((s[..end].parse().ok()?, &s[end..]))
}

/// The `(group, binding)` of naga's GLSL name `_group_G_binding_B_<suffix>` in `line`.
pub(crate) fn glsl_resource_name(line: &str, suffix: &str) -> Option<Gb> {
    let i = line.find("_group_")?;
    let (g, rest) = split_digits(&line[i + "_group_".len()..])?;
    let (b, rest) = split_digits(rest.strip_prefix("_binding_")?)?;
    let rest = rest.strip_prefix('_')?.strip_prefix(suffix)?;
    rest.starts_with(|c: char| !c.is_ascii_alphanumeric() && c != '_')
        .then_some((g, b))
}

/// The qualifiers of a leading `layout(...)`, and the rest of the line.
pub(crate) fn layout_qualifiers(line: &str) -> (Vec<String>, &str) {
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

pub(crate) fn glsl_storage_format(format: StorageFormat) -> &'static str {
    match format {
        StorageFormat::R16Float => "r16f",
        StorageFormat::R32Float => "r32f",
        StorageFormat::Rgba8Unorm => "rgba8",
        StorageFormat::Rgba16Float => "rgba16f",
    }
}

/// Whether a GLSL resource declaration has the shape of the binding's kind.
pub(crate) fn glsl_shape(quals: &[String], rest: &str, kind: BindingKind) -> Result<(), String> {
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

pub(crate) fn check_glsl(
    r: &mut Report,
    m: &ModuleEntry,
    t: &TargetEntry,
    src: &str,
    usage: &Usage,
) {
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
