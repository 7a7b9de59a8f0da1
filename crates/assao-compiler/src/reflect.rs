//! Reflection: how each binding of a module lands in every target, derived from the model's
//! binding table and checked against naga's view of the compiled module.

use crate::Error;
use assao_model::bindings::{self, Binding, BindingKind, RenderTarget, StorageFormat};
use assao_model::{constants, PassKey, Stage, COMPUTE_ENTRY, FRAGMENT_ENTRY, VERTEX_ENTRY};
use serde::Serialize;
use std::collections::BTreeMap;

pub use assao_manifest::{BindingClass, BindingReflection, SamplerHeap};

/// The length of naga's HLSL sampler heap (`SamplerState nagaSamplerHeap[2048]`), fixed by its
/// HLSL writer; `tests/reflection/` checks it against every emitted file.
pub const NAGA_SAMPLER_HEAP_SIZE: u32 = 2048;

/// The binding layout of one module.
#[derive(Clone, Debug, Serialize)]
pub struct Layout {
    pub bindings: Vec<BindingReflection>,
    /// Fragment stage: the colour outputs by location (empty for compute).
    pub render_targets: Vec<RenderTarget>,
}

/// The MSL argument table a class of binding is numbered in.
pub fn msl_table(class: BindingClass) -> &'static str {
    match class {
        BindingClass::Uniform | BindingClass::StorageBuffer => "buffer",
        BindingClass::SampledTexture | BindingClass::StorageTexture => "texture",
        BindingClass::Sampler => "sampler",
    }
}

fn class(kind: BindingKind) -> BindingClass {
    match kind {
        BindingKind::Uniform { .. } => BindingClass::Uniform,
        BindingKind::Texture { .. } => BindingClass::SampledTexture,
        BindingKind::StorageTexture { .. } => BindingClass::StorageTexture,
        BindingKind::Sampler => BindingClass::Sampler,
        BindingKind::LoadCounter { .. } => BindingClass::StorageBuffer,
    }
}

impl Layout {
    pub fn new(key: &PassKey) -> Layout {
        let table = bindings::bindings(key);
        let mut glsl_next: BTreeMap<&'static str, u8> = BTreeMap::new();
        let mut msl_next: BTreeMap<&'static str, u8> = BTreeMap::new();
        let next = |map: &mut BTreeMap<&'static str, u8>, space: &'static str| {
            let slot = map.entry(space).or_insert(0);
            let out = *slot;
            *slot += 1;
            out
        };
        let bindings = table
            .iter()
            .map(|b: &Binding| {
                let c = class(b.kind);
                let glsl_binding = match c {
                    BindingClass::Uniform => Some(next(&mut glsl_next, "ubo")),
                    BindingClass::SampledTexture => Some(next(&mut glsl_next, "texture")),
                    BindingClass::StorageTexture => Some(next(&mut glsl_next, "image")),
                    BindingClass::StorageBuffer => Some(next(&mut glsl_next, "ssbo")),
                    BindingClass::Sampler => None,
                };
                // As naga writes it: the space only when it is not 0 (shader model 5.0 has none).
                let space = if b.group == 0 {
                    String::new()
                } else {
                    format!(", space{}", b.group)
                };
                let hlsl_register = match (c, b.kind) {
                    (BindingClass::Uniform, _) => format!("b{}{space}", b.binding),
                    (BindingClass::SampledTexture, _)
                    | (_, BindingKind::LoadCounter { read_write: false }) => {
                        format!("t{}{space}", b.binding)
                    }
                    (BindingClass::StorageTexture | BindingClass::StorageBuffer, _) => {
                        format!("u{}{space}", b.binding)
                    }
                    (BindingClass::Sampler, _) => format!(
                        "sampler heap nagaSamplerHeap[nagaGroup{}SamplerIndexArray[{}]] (SM 5.1+)",
                        b.group, b.binding
                    ),
                };
                let hlsl_sampler_heap = (c == BindingClass::Sampler).then(|| {
                    // naga's defaults: the heap at `s0, space0` (comparison samplers at
                    // `s0, space1`), a group's index buffer at `t<group>, space255`.
                    let heap =
                        naga::back::hlsl::SamplerHeapBindTargets::default().standard_samplers;
                    SamplerHeap {
                        heap: "nagaSamplerHeap".into(),
                        size: NAGA_SAMPLER_HEAP_SIZE,
                        heap_register: format!("s{}, space{}", heap.register, heap.space),
                        index_buffer: format!("nagaGroup{}SamplerIndexArray", b.group),
                        index_register: format!("t{}, space{}", b.group, u8::MAX),
                        index: b.binding,
                    }
                });
                let msl_slot = next(&mut msl_next, msl_table(c));
                BindingReflection {
                    group: b.group,
                    binding: b.binding,
                    name: b.name.to_owned(),
                    resource: b.resource,
                    kind: b.kind,
                    wgsl_type: bindings::wgsl_type(b),
                    class: c,
                    glsl_binding,
                    hlsl_register,
                    hlsl_sampler_heap,
                    msl_slot,
                }
            })
            .collect();
        Layout {
            bindings,
            render_targets: bindings::render_targets(key),
        }
    }

    fn resource_binding(b: &BindingReflection) -> naga::ResourceBinding {
        naga::ResourceBinding {
            group: b.group,
            binding: b.binding,
        }
    }

    /// naga GLSL binding map.
    pub fn glsl_binding_map(&self) -> naga::back::glsl::BindingMap {
        self.bindings
            .iter()
            .filter_map(|b| Some((Self::resource_binding(b), b.glsl_binding?)))
            .collect()
    }

    /// naga MSL binding map, from the slots in [`BindingReflection::msl_slot`].
    pub fn msl_binding_map(&self) -> naga::back::msl::BindingMap {
        use naga::back::msl::{BindSamplerTarget, BindTarget};
        self.bindings
            .iter()
            .map(|b| {
                let slot = b.msl_slot;
                let mut target = BindTarget::default();
                match b.class {
                    BindingClass::Uniform | BindingClass::StorageBuffer => {
                        target.buffer = Some(slot)
                    }
                    BindingClass::SampledTexture | BindingClass::StorageTexture => {
                        target.texture = Some(slot)
                    }
                    BindingClass::Sampler => {
                        target.sampler = Some(BindSamplerTarget::Resource(slot))
                    }
                }
                target.mutable = matches!(
                    b.kind,
                    BindingKind::StorageTexture { .. }
                        | BindingKind::LoadCounter { read_write: true }
                );
                (Self::resource_binding(b), target)
            })
            .collect()
    }

    /// Why GLSL ES `version` (310 or 300) cannot take this module, if it cannot.
    pub fn es_incompatibility(&self, version: u16) -> Option<String> {
        self.bindings.iter().find_map(|b| match b.kind {
            BindingKind::StorageTexture {
                format: StorageFormat::R16Float,
                ..
            } => Some(format!(
                "binding `{}` is an r16float storage image, which GLSL ES 3.10 allows only with \
                 GL_NV_image_formats; use the f32 depth permutation on GLES",
                b.name
            )),
            BindingKind::LoadCounter { .. } if version < 310 => Some(format!(
                "binding `{}` is the adaptive load counter, a storage buffer, which GLSL ES 3.00 \
                 (WebGL2) does not have; adaptive quality needs compute (GLES 3.1, WebGPU)",
                b.name
            )),
            _ => None,
        })
    }

    /// The fragment entry point's outputs are exactly the model's render targets.
    fn verify_outputs(&self, key: &PassKey, module: &naga::Module) -> Result<(), Error> {
        let slug = key.slug();
        let fs = &module.entry_points[1].function;
        let members = fs
            .result
            .as_ref()
            .and_then(|r| match &module.types[r.ty].inner {
                naga::TypeInner::Struct { members, .. } => Some(members),
                _ => None,
            })
            .ok_or_else(|| Error::interface(&slug, "fragment output is not a struct".into()))?;
        let got: Vec<(String, Option<u32>)> = members
            .iter()
            .map(|m| {
                let location = match m.binding {
                    Some(naga::Binding::Location { location, .. }) => Some(location),
                    _ => None,
                };
                (m.name.clone().unwrap_or_default(), location)
            })
            .collect();
        let want: Vec<(String, Option<u32>)> = self
            .render_targets
            .iter()
            .map(|t| (t.name.to_owned(), Some(t.location)))
            .collect();
        if got != want {
            return Err(Error::interface(
                &slug,
                format!("fragment outputs {got:?} differ from the render-target table {want:?}"),
            ));
        }
        Ok(())
    }

    /// Checks that naga's module declares exactly these bindings, the table's workgroup size and
    /// the uniform layout of [`assao_model::constants`]. A mismatch is an [`Error::Interface`]:
    /// templates may change a module's code, not its interface.
    pub fn verify(&self, key: &PassKey, module: &naga::Module) -> Result<(), Error> {
        let slug = key.slug();
        let mut declared: Vec<(u32, u32, String)> = module
            .global_variables
            .iter()
            .filter_map(|(_, v)| {
                let rb = v.binding.as_ref()?;
                Some((rb.group, rb.binding, v.name.clone().unwrap_or_default()))
            })
            .collect();
        declared.sort();
        let expected: Vec<(u32, u32, String)> = self
            .bindings
            .iter()
            .map(|b| (b.group, b.binding, b.name.to_owned()))
            .collect();
        if declared != expected {
            return Err(Error::interface(&slug, format!("bindings declared by the template {declared:?} differ from the binding table {expected:?}"
            )));
        }
        let entries: Vec<(naga::ShaderStage, &str)> = module
            .entry_points
            .iter()
            .map(|e| (e.stage, e.name.as_str()))
            .collect();
        let expected: Vec<(naga::ShaderStage, &str)> = match key.stage {
            Stage::Compute => vec![(naga::ShaderStage::Compute, COMPUTE_ENTRY)],
            Stage::Fragment => vec![
                (naga::ShaderStage::Vertex, VERTEX_ENTRY),
                (naga::ShaderStage::Fragment, FRAGMENT_ENTRY),
            ],
        };
        if entries != expected {
            return Err(Error::interface(
                &slug,
                format!("entry points {entries:?} differ from the model's {expected:?}"),
            ));
        }
        if key.stage == Stage::Compute {
            let wg = key.dispatch().workgroup_size;
            let got = module.entry_points[0].workgroup_size;
            if got != wg {
                return Err(Error::interface(
                    &slug,
                    format!("workgroup size {got:?} differs from the table's {wg:?}"),
                ));
            }
        } else {
            self.verify_outputs(key, module)?;
        }
        let (_, constants_var) = module
            .global_variables
            .iter()
            .find(|(_, v)| v.name.as_deref() == Some("constants"))
            .ok_or_else(|| Error::interface(&slug, "no `constants` binding".into()))?;
        let naga::TypeInner::Struct { members, span } = &module.types[constants_var.ty].inner
        else {
            return Err(Error::interface(
                &slug,
                "`constants` is not a struct".into(),
            ));
        };
        let got: Vec<(String, u32)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
            .collect();
        let want: Vec<(String, u32)> = constants::FIELDS
            .iter()
            .zip(constants::offsets(constants::FIELDS))
            .map(|(f, o)| (f.name.to_owned(), o))
            .collect();
        if got != want || *span != constants::constants_size() {
            return Err(Error::interface(
                &slug,
                format!("uniform layout {got:?} (size {span}) differs from the model's {want:?}"),
            ));
        }
        Ok(())
    }
}
