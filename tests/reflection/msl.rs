//! Checks of the MSL files.

use super::*;

// ---------------------------------------------------------------------------------------------
// MSL

pub(crate) fn check_msl(
    r: &mut Report,
    m: &ModuleEntry,
    t: &TargetEntry,
    src: &str,
    usage: &Usage,
) {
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
