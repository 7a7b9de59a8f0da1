//! Static cost of a module: texture fetches, storage writes and atomics per invocation, by
//! binding, counted on naga's IR of the validated module. The templates have no loops (per-slice
//! work is a function called once per slice), so a straight walk is exact; a branch counts its
//! costlier side, which makes the count that of a texel that takes every branch (a non-sky
//! texel, every adaptive tap). `assao bench` turns these counts into its cost model.

use crate::compile::{parse_and_validate, render};
use crate::Error;
use assao_model::PassKey;
use assao_templates::TemplateSet;
use naga::{Expression, Handle, Statement};
use serde::Serialize;
use std::collections::BTreeMap;

/// Per-invocation counts of one entry point, keyed by binding name.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Cost {
    /// `textureLoad` calls per binding.
    pub loads: BTreeMap<String, u32>,
    /// `textureSample*` calls per binding (one filtered fetch each).
    pub samples: BTreeMap<String, u32>,
    /// `textureStore` calls per binding.
    pub stores: BTreeMap<String, u32>,
    /// Atomic operations (the load counter).
    pub atomics: u32,
}

impl Cost {
    /// Every fetch (loads and samples).
    pub fn fetches(&self) -> u32 {
        self.loads.values().chain(self.samples.values()).sum()
    }

    fn add(&mut self, other: &Cost) {
        for (into, from) in [
            (&mut self.loads, &other.loads),
            (&mut self.samples, &other.samples),
            (&mut self.stores, &other.stores),
        ] {
            for (k, v) in from {
                *into.entry(k.clone()).or_default() += v;
            }
        }
        self.atomics += other.atomics;
    }

    /// The costlier of two branches (by fetches, then stores and atomics).
    fn max(a: Cost, b: Cost) -> Cost {
        let weight = |c: &Cost| (c.fetches(), c.stores.values().sum::<u32>(), c.atomics);
        if weight(&b) > weight(&a) {
            b
        } else {
            a
        }
    }
}

struct Walker<'a> {
    module: &'a naga::Module,
    functions: BTreeMap<Handle<naga::Function>, Cost>,
}

impl Walker<'_> {
    fn global_name(&self, f: &naga::Function, e: Handle<Expression>) -> Result<String, String> {
        match f.expressions[e] {
            Expression::GlobalVariable(g) => Ok(self.module.global_variables[g]
                .name
                .clone()
                .unwrap_or_default()),
            ref other => Err(format!(
                "an image operand that is not a global variable ({other:?}): textures must not \
                 be passed as function arguments for the cost count"
            )),
        }
    }

    fn block(&mut self, f: &naga::Function, block: &naga::Block) -> Result<Cost, String> {
        let mut cost = Cost::default();
        for s in block.iter() {
            match s {
                Statement::Emit(range) => {
                    for e in range.clone() {
                        match f.expressions[e] {
                            Expression::ImageLoad { image, .. } => {
                                *cost.loads.entry(self.global_name(f, image)?).or_default() += 1
                            }
                            Expression::ImageSample { image, .. } => {
                                *cost.samples.entry(self.global_name(f, image)?).or_default() += 1
                            }
                            _ => {}
                        }
                    }
                }
                Statement::ImageStore { image, .. } => {
                    *cost.stores.entry(self.global_name(f, *image)?).or_default() += 1
                }
                Statement::Atomic { .. } => cost.atomics += 1,
                Statement::Call { function, .. } => {
                    let callee = self.function(*function)?;
                    cost.add(&callee);
                }
                Statement::Block(b) => cost.add(&self.block(f, b)?),
                Statement::If { accept, reject, .. } => {
                    let (a, r) = (self.block(f, accept)?, self.block(f, reject)?);
                    cost.add(&Cost::max(a, r));
                }
                Statement::Switch { cases, .. } => {
                    let mut worst = Cost::default();
                    for c in cases {
                        worst = Cost::max(worst, self.block(f, &c.body)?);
                    }
                    cost.add(&worst);
                }
                Statement::Loop { .. } => {
                    return Err(
                        "a loop: the templates must stay loop-free for an exact count".into(),
                    )
                }
                _ => {}
            }
        }
        Ok(cost)
    }

    fn function(&mut self, h: Handle<naga::Function>) -> Result<Cost, String> {
        if let Some(c) = self.functions.get(&h) {
            return Ok(c.clone());
        }
        let f = &self.module.functions[h];
        let c = self.block(f, &f.body)?;
        self.functions.insert(h, c.clone());
        Ok(c)
    }
}

/// The cost of each entry point of a validated module, by entry point name.
pub fn module_cost(module: &naga::Module) -> Result<BTreeMap<String, Cost>, String> {
    let mut w = Walker {
        module,
        functions: BTreeMap::new(),
    };
    module
        .entry_points
        .iter()
        .map(|ep| Ok((ep.name.clone(), w.block(&ep.function, &ep.function.body)?)))
        .collect()
}

/// Renders, validates and counts one pass key: the cost of its per-texel entry point (the
/// compute entry, or the fragment entry of a fragment module).
pub fn key_cost(templates: &TemplateSet, key: &PassKey) -> Result<Cost, Error> {
    let rendered = render(templates, key)?;
    let (module, _) = parse_and_validate(key, &rendered)?;
    let entry = match key.stage {
        assao_model::Stage::Compute => assao_model::COMPUTE_ENTRY,
        assao_model::Stage::Fragment => assao_model::FRAGMENT_ENTRY,
    };
    let mut costs =
        module_cost(&module).map_err(|e| Error::Internal(format!("{}: {e}", key.slug())))?;
    costs
        .remove(entry)
        .ok_or_else(|| Error::Internal(format!("{}: no entry point `{entry}`", key.slug())))
}
