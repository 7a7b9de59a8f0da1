//! Compiling a bundle: every module its inputs reach, on all cores, and the manifest that
//! describes them.

use super::{
    Bundle, BundleInputs, ConstantsLayout, Manifest, PermutationEntry, PresetEntry, FORMAT,
    FORMAT_VERSION, MANIFEST, MANIFEST_JSON, MODULES_DIR,
};
use crate::compile::{compile, generator, CompiledModule};
use crate::entries::{field_entries, module_entry, object_entry};
use crate::targets::{Emitted, Target};
use crate::{Error, TemplateSet};
use assao_model::bindings::OBJECTS;
use assao_model::constants;
use assao_model::{PassKey, Stage};
use std::collections::BTreeMap;

/// Compiles `keys` on all cores, calling `progress` after each; results in `keys` order.
pub fn compile_all(
    templates: &TemplateSet,
    keys: &[PassKey],
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<CompiledModule>, Error> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<CompiledModule, Error>>>> =
        Mutex::new((0..keys.len()).map(|_| None).collect());
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(keys.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(key) = keys.get(i) else { break };
                let r = compile(templates, key);
                let failed = r.is_err();
                results.lock().unwrap_or_else(|p| p.into_inner())[i] = Some(r);
                progress();
                if failed {
                    next.store(keys.len(), Ordering::Relaxed);
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_else(|p| p.into_inner());
    // The first error in key order, so the message is deterministic too.
    let mut out = Vec::with_capacity(keys.len());
    for r in results {
        match r {
            Some(Ok(m)) => out.push(m),
            Some(Err(e)) => return Err(e),
            None => {}
        }
    }
    if out.len() != keys.len() {
        return Err(Error::Internal(
            "a module was neither compiled nor failed".into(),
        ));
    }
    Ok(out)
}

impl Bundle {
    /// Compiles every module the inputs reach into an in-memory bundle.
    pub fn build(inputs: &BundleInputs, progress: &(dyn Fn() + Sync)) -> Result<Bundle, Error> {
        let keys: Vec<PassKey> = inputs.modules().into_iter().collect();
        let compiled = compile_all(&inputs.templates, &keys, progress)?;
        let stages = inputs.stages();
        let targets: BTreeMap<Stage, Vec<Target>> =
            stages.iter().map(|&s| (s, inputs.targets_for(s))).collect();
        let (sources, depths) = (inputs.normal_sources(), inputs.depth_precisions());
        let mut files = BTreeMap::new();
        let mut modules = Vec::new();
        for mut m in compiled {
            let keep = &targets[&m.key.stage];
            m.outputs.retain(|t, _| keep.contains(t));
            let m = &m;
            let slug = m.key.slug();
            for (target, emitted) in &m.outputs {
                if let Emitted::File { bytes, .. } = emitted {
                    files.insert(
                        format!("{MODULES_DIR}/{slug}.{}", target.extension()),
                        bytes.clone(),
                    );
                }
            }
            modules.push(module_entry(m));
        }
        let presets = inputs
            .presets
            .iter()
            .map(|(file, p)| PresetEntry {
                name: p.name.clone(),
                file: file.clone(),
                quality: p.quality,
                features: p.features,
                radius_multiplier: p.radius_multiplier,
                near_limit_multiplier: p.near_limit_multiplier,
                settings: p.settings,
                permutations: sources
                    .iter()
                    .flat_map(|&n| depths.iter().map(move |&d| (n, d)))
                    .map(|(normals, depth)| {
                        let perm = p.permutation(normals, depth);
                        PermutationEntry {
                            slug: perm.slug(),
                            normals,
                            depth,
                            depth_format: crate::schedule::depth_format(depth),
                            slices: perm.slice_count(),
                            stages: stages
                                .iter()
                                .map(|&stage| crate::schedule::stage_plan(&perm, stage))
                                .collect(),
                        }
                    })
                    .collect(),
            })
            .collect();
        let manifest = Manifest {
            format: FORMAT.to_owned(),
            format_version: FORMAT_VERSION,
            generator: generator(),
            inputs_hash: inputs.inputs_hash(),
            engine: inputs.engine_entry(),
            constants: ConstantsLayout {
                size: constants::constants_size(),
                fields: field_entries(constants::FIELDS),
                slice_struct_size: constants::struct_size_align(constants::SLICE_FIELDS).0,
                slice_fields: field_entries(constants::SLICE_FIELDS),
            },
            objects: OBJECTS.iter().map(object_entry).collect(),
            presets,
            modules,
        };
        files.insert(MANIFEST.to_owned(), manifest.to_text().into_bytes());
        files.insert(MANIFEST_JSON.to_owned(), manifest.to_json().into_bytes());
        files.insert(
            crate::document::REFLECTION.to_owned(),
            crate::document::reflection_markdown(&manifest).into_bytes(),
        );
        Ok(Bundle { manifest, files })
    }
}
