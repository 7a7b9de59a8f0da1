//! Static cost of a module: texture fetches, storage writes and atomics per invocation, by
//! binding, counted on naga's IR of the validated module. The templates have no loops (per-slice
//! work is a function called once per slice), so a straight walk is exact; a branch counts its
//! costlier side, which makes the count that of a texel that takes every branch (a non-sky
//! texel, every adaptive tap). A branch on the invocation's index in its workgroup
//! (`index + c < t` or `== t`: how a workgroup shares a tile's loads or elects one
//! invocation) counts both sides, weighted by the share of the workgroup's invocations that
//! take each: the workgroup's mean, exact, so a tile of 400 entries loaded by 256 invocations
//! counts 1.5625 loads, not the busiest invocation's 2. `assao bench` turns these counts into
//! its cost model.

use crate::compile::{parse_and_validate, render};
use crate::Error;
use assao_model::PassKey;
use assao_templates::TemplateSet;
use naga::{Expression, Handle, Statement};
use serde::Serialize;
use std::collections::BTreeMap;

/// Per-invocation counts of one entry point (the mean over a workgroup's invocations where
/// they share work by their index), keyed by binding name.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Cost {
    /// `textureLoad` calls per binding.
    pub loads: BTreeMap<String, f64>,
    /// `textureSample*` calls per binding (one filtered fetch each).
    pub samples: BTreeMap<String, f64>,
    /// `textureStore` calls per binding.
    pub stores: BTreeMap<String, f64>,
    /// Atomic operations on storage buffers (the load counter); those on workgroup memory
    /// (a workgroup's partial sum) are not memory traffic and are not counted.
    pub atomics: f64,
}

impl Cost {
    /// Every fetch (loads and samples).
    pub fn fetches(&self) -> f64 {
        self.loads.values().chain(self.samples.values()).sum()
    }

    /// Adds `other` times `weight`.
    fn add(&mut self, other: &Cost, weight: f64) {
        for (into, from) in [
            (&mut self.loads, &other.loads),
            (&mut self.samples, &other.samples),
            (&mut self.stores, &other.stores),
        ] {
            for (k, v) in from {
                *into.entry(k.clone()).or_default() += v * weight;
            }
        }
        self.atomics += other.atomics * weight;
    }

    /// The costlier of two branches (by fetches, then stores and atomics).
    fn max(a: Cost, b: Cost) -> Cost {
        let weight = |c: &Cost| [c.fetches(), c.stores.values().sum::<f64>(), c.atomics];
        if weight(&b) > weight(&a) {
            b
        } else {
            a
        }
    }
}

/// Which arguments of a function hold the invocation's index in its workgroup (bit k:
/// argument k).
type IndexArgs = u64;

struct Walker<'a> {
    module: &'a naga::Module,
    /// Invocations per workgroup of the entry point walked.
    invocations: u32,
    functions: BTreeMap<(Handle<naga::Function>, IndexArgs), Cost>,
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

    /// The address space of the global variable that pointer `e` points into, if it does.
    fn pointer_space(
        &self,
        f: &naga::Function,
        e: Handle<Expression>,
    ) -> Option<naga::AddressSpace> {
        match f.expressions[e] {
            Expression::GlobalVariable(g) => Some(self.module.global_variables[g].space),
            Expression::AccessIndex { base, .. } | Expression::Access { base, .. } => {
                self.pointer_space(f, base)
            }
            _ => None,
        }
    }

    /// Whether `e` is the invocation's index in its workgroup (possibly converted).
    fn is_index(f: &naga::Function, index: IndexArgs, e: Handle<Expression>) -> bool {
        match f.expressions[e] {
            Expression::FunctionArgument(k) => k < 64 && index & (1 << k) != 0,
            Expression::As { expr, .. } => Self::is_index(f, index, expr),
            _ => false,
        }
    }

    /// The share of a workgroup's invocations for which `condition` holds, where it is
    /// `index + c < t` or `index + c == t` (`+ c` optional) with literal `c` and `t`.
    fn index_share(
        &self,
        f: &naga::Function,
        index: IndexArgs,
        condition: Handle<Expression>,
    ) -> Option<f64> {
        use naga::BinaryOperator::{Add, Equal, Less};
        let literal = |e: Handle<Expression>| match f.expressions[e] {
            Expression::Literal(naga::Literal::I32(v)) => Some(i64::from(v)),
            Expression::Literal(naga::Literal::U32(v)) => Some(i64::from(v)),
            _ => None,
        };
        let Expression::Binary { op, left, right } = f.expressions[condition] else {
            return None;
        };
        let t = literal(right)?;
        let c = if Self::is_index(f, index, left) {
            0
        } else {
            match f.expressions[left] {
                Expression::Binary {
                    op: Add,
                    left: a,
                    right: b,
                } if Self::is_index(f, index, a) => literal(b)?,
                _ => return None,
            }
        };
        // Invocations 0..n hold index + c in c..c + n.
        let n = i64::from(self.invocations);
        let taking = match op {
            Less => (t - c).clamp(0, n),
            Equal => i64::from((c..c + n).contains(&t)),
            _ => return None,
        };
        Some(taking as f64 / n as f64)
    }

    fn block(
        &mut self,
        f: &naga::Function,
        index: IndexArgs,
        block: &naga::Block,
    ) -> Result<Cost, String> {
        let mut cost = Cost::default();
        for s in block.iter() {
            match s {
                Statement::Emit(range) => {
                    for e in range.clone() {
                        match f.expressions[e] {
                            Expression::ImageLoad { image, .. } => {
                                *cost.loads.entry(self.global_name(f, image)?).or_default() += 1.0
                            }
                            Expression::ImageSample { image, .. } => {
                                *cost.samples.entry(self.global_name(f, image)?).or_default() += 1.0
                            }
                            _ => {}
                        }
                    }
                }
                Statement::ImageStore { image, .. } => {
                    *cost.stores.entry(self.global_name(f, *image)?).or_default() += 1.0
                }
                Statement::Atomic { pointer, .. } => {
                    if matches!(
                        self.pointer_space(f, *pointer),
                        Some(naga::AddressSpace::Storage { .. })
                    ) {
                        cost.atomics += 1.0
                    }
                }
                Statement::Call {
                    function,
                    arguments,
                    ..
                } => {
                    let callee_index = arguments
                        .iter()
                        .enumerate()
                        .filter(|&(k, &a)| k < 64 && Self::is_index(f, index, a))
                        .fold(0, |m, (k, _)| m | 1 << k);
                    let callee = self.function(*function, callee_index)?;
                    cost.add(&callee, 1.0);
                }
                Statement::Block(b) => cost.add(&self.block(f, index, b)?, 1.0),
                Statement::If {
                    condition,
                    accept,
                    reject,
                } => {
                    let (a, r) = (self.block(f, index, accept)?, self.block(f, index, reject)?);
                    match self.index_share(f, index, *condition) {
                        Some(share) => {
                            cost.add(&a, share);
                            cost.add(&r, 1.0 - share);
                        }
                        None => cost.add(&Cost::max(a, r), 1.0),
                    }
                }
                Statement::Switch { cases, .. } => {
                    let mut worst = Cost::default();
                    for c in cases {
                        worst = Cost::max(worst, self.block(f, index, &c.body)?);
                    }
                    cost.add(&worst, 1.0);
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

    fn function(&mut self, h: Handle<naga::Function>, index: IndexArgs) -> Result<Cost, String> {
        if let Some(c) = self.functions.get(&(h, index)) {
            return Ok(c.clone());
        }
        let f = &self.module.functions[h];
        let c = self.block(f, index, &f.body)?;
        self.functions.insert((h, index), c.clone());
        Ok(c)
    }
}

/// The cost of each entry point of a validated module, by entry point name.
pub fn module_cost(module: &naga::Module) -> Result<BTreeMap<String, Cost>, String> {
    module
        .entry_points
        .iter()
        .map(|ep| {
            let mut w = Walker {
                module,
                invocations: ep.workgroup_size.iter().product::<u32>().max(1),
                functions: BTreeMap::new(),
            };
            let index = ep
                .function
                .arguments
                .iter()
                .enumerate()
                .filter(|(k, a)| {
                    *k < 64
                        && a.binding
                            == Some(naga::Binding::BuiltIn(naga::BuiltIn::LocalInvocationIndex))
                })
                .fold(0, |m, (k, _)| m | 1 << k);
            Ok((
                ep.name.clone(),
                w.block(&ep.function, index, &ep.function.body)?,
            ))
        })
        .collect()
}

/// Renders, validates and counts one pass key: the cost of its per-texel entry point (the
/// compute entry, or the fragment entry of a fragment module), per texel of its extent (an
/// invocation's count divided by the texels it computes).
pub fn key_cost(templates: &TemplateSet, key: &PassKey) -> Result<Cost, Error> {
    let rendered = render(templates, key)?;
    let (module, _) = parse_and_validate(key, &rendered)?;
    let entry = match key.stage {
        assao_model::Stage::Compute => assao_model::COMPUTE_ENTRY,
        assao_model::Stage::Fragment => assao_model::FRAGMENT_ENTRY,
    };
    let mut costs =
        module_cost(&module).map_err(|e| Error::Internal(format!("{}: {e}", key.slug())))?;
    let per_invocation = costs
        .remove(entry)
        .ok_or_else(|| Error::Internal(format!("{}: no entry point `{entry}`", key.slug())))?;
    // Per texel: an invocation of a quad pass computes four.
    let [x, y] = key.dispatch().texels_per_invocation;
    let mut per_texel = Cost::default();
    per_texel.add(&per_invocation, 1.0 / f64::from(x * y));
    Ok(per_texel)
}
