//! The manifest's entries for what the compiler made: each module (bindings, render targets,
//! reads and writes, target files and hashes), each object and the uniform layout's fields.

use crate::bundle::{
    hash_entry, hex, Access, FieldEntry, ModuleEntry, RenderTargetEntry, TargetEntry,
};
use crate::compile::CompiledModule;
use crate::targets::Emitted;
use assao_manifest::MODULES_DIR;
use assao_model::bindings::{BindingKind, ObjectInfo, Resource};
use assao_model::constants::{self, Field};
use assao_model::Stage;
use sha2::{Digest, Sha256};

pub(crate) fn field_entries(fields: &[Field]) -> Vec<FieldEntry> {
    fields
        .iter()
        .zip(constants::offsets(fields))
        .map(|(f, offset)| FieldEntry {
            name: f.name.to_owned(),
            offset,
            wgsl_type: f.ty.wgsl(),
            doc: f.doc.to_owned(),
        })
        .collect()
}

fn access(resource: Resource) -> Access {
    let (object, part) = resource.object();
    Access {
        resource,
        object: object.to_owned(),
        part: part.to_owned(),
    }
}

/// Reads and writes of a module, from its bindings and render targets.
fn accesses(m: &CompiledModule) -> (Vec<Access>, Vec<Access>) {
    let mut reads = Vec::new();
    let mut writes = Vec::new();
    for b in &m.layout.bindings {
        match b.kind {
            BindingKind::StorageTexture { .. } => writes.push(access(b.resource)),
            BindingKind::LoadCounter { read_write: true } => {
                reads.push(access(b.resource));
                writes.push(access(b.resource));
            }
            _ => reads.push(access(b.resource)),
        }
    }
    for t in &m.layout.render_targets {
        let a = access(t.resource);
        if !writes.contains(&a) {
            writes.push(a);
        }
    }
    (reads, writes)
}

pub(crate) fn object_entry(o: &ObjectInfo) -> assao_manifest::ObjectEntry {
    assao_manifest::ObjectEntry {
        name: o.name.to_owned(),
        owner: o.owner,
        kind: o.kind,
        size: o.size,
        layers: o.layers,
        mips: o.mips,
        format: o.format,
        init: o.init,
        format_notes: o.format_notes.to_owned(),
        notes: o.notes.to_owned(),
    }
}

pub(crate) fn module_entry(m: &CompiledModule) -> ModuleEntry {
    let slug = m.key.slug();
    let mut h = Sha256::new();
    let mut targets = Vec::new();
    for (&target, emitted) in &m.outputs {
        targets.push(match emitted {
            Emitted::File {
                bytes,
                entry_points,
            } => {
                hash_entry(&mut h, target.name(), bytes);
                TargetEntry {
                    target,
                    file: Some(format!("{MODULES_DIR}/{slug}.{}", target.extension())),
                    entry_points: entry_points.clone(),
                    sha256: Some(hex(&Sha256::digest(bytes))),
                    skipped: None,
                }
            }
            Emitted::Skipped { reason } => TargetEntry {
                target,
                file: None,
                entry_points: Vec::new(),
                sha256: None,
                skipped: Some(reason.clone()),
            },
        });
    }
    let dispatch = m.key.dispatch();
    let (reads, writes) = accesses(m);
    ModuleEntry {
        slug,
        stage: m.key.stage,
        pass: m.key.pass,
        template: format!("templates/{}", m.key.pass.template()),
        quality: m.key.quality,
        features: m.key.features,
        normals: m.key.normals,
        depth: m.key.depth,
        dispatch,
        dispatch_formula: match m.key.stage {
            Stage::Compute => dispatch.formula(),
            Stage::Fragment => dispatch.draw_formula(),
        },
        bindings: m.layout.bindings.clone(),
        render_targets: m
            .layout
            .render_targets
            .iter()
            .map(|t| RenderTargetEntry {
                location: t.location,
                name: t.name.to_owned(),
                resource: t.resource,
                format: t.format,
                layer: t.layer,
            })
            .collect(),
        reads,
        writes,
        targets,
        hash: hex(&h.finalize()),
    }
}
