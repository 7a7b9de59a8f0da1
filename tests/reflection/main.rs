//! The reflection a bundle's manifest records (bindings, entry points, workgroup sizes, render
//! targets, GLSL / HLSL / MSL slots) against what every emitted module file really declares:
//! naga's own reflection of the WGSL and SPIR-V files (parsed back with naga's front ends) and
//! text checks of the GLSL, HLSL, MSL and SPIR-V disassembly files, in naga's exact forms.
//! The manifest cannot drift from what was emitted without this test failing.
//!
//! naga's GLSL and MSL back ends declare only the resources an entry point uses, so those
//! checks take the used set from naga's validator run on the module's WGSL: a binding the entry
//! point uses must be declared with the manifest's slot, and nothing else may be declared.
//!
//! The checks per target language are in `wgsl_spirv.rs` (parsed back with naga), `glsl.rs`, `hlsl.rs` and
//! `msl.rs`; the bundle walk and the tests are here.

mod glsl;
mod hlsl;
mod msl;
mod wgsl_spirv;

use assao_compiler::bundle::{ModuleEntry, TargetEntry, MODULES_DIR};
use assao_compiler::reflect::{msl_table, BindingClass, BindingReflection};
use assao_compiler::{Bundle, BundleInputs, ShaderStage, Target};
use assao_model::bindings::{BindingKind, StorageFormat, TextureDim};
use assao_model::Stage;
use glsl::*;
use hlsl::*;
use msl::*;
use std::collections::{BTreeMap, BTreeSet};
use wgsl_spirv::*;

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
