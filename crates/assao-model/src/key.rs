//! Typed permutation keys, their canonical slugs, per-pass projection and enumeration.
//!
//! A [`Permutation`] is what a preset plus the caller's inputs select (everything but the pass).
//! A [`Key`] adds the pass. [`Key::project`] keeps only the axes the pass reads, giving a
//! [`PassKey`]: one compiled module per distinct `PassKey`.
//!
//! Slugs are `.`-separated axis values in a fixed order; an axis a pass does not read is `any`:
//! `generate.high.mips-halo-dedge-nedge-detail.supplied.any`. A fragment-stage module adds a
//! sixth part, `fragment` (compute slugs predate the fragment path and stay as they were):
//! `generate.high.mips-halo-dedge-nedge-detail.supplied.any.fragment`.

use crate::{DepthPrecision, Dispatch, Features, NormalSource, Pass, Quality, Stage};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Why a combination of axes is not a valid permutation.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KeyError {
    #[error("`adaptive` needs `importance_map`: the adaptive tap count is driven by the importance map (spec §6)")]
    AdaptiveWithoutImportanceMap,
    #[error("`importance_map` is only consumed by `adaptive`; enable both or neither")]
    ImportanceMapWithoutAdaptive,
    #[error("`adaptive` needs quality `highest` (its tap schedule is 5 base + up to 27 adaptive taps), not `{0}`")]
    AdaptiveNeedsHighest(Quality),
    #[error("`adaptive` cannot be combined with `half_slices`: the importance map reads all four slices")]
    AdaptiveWithHalfSlices,
    #[error("`smart_apply` cannot be combined with `half_slices`: the edge-aware re-interleave needs all four slices (half slices use the non-smart half apply)")]
    SmartApplyWithHalfSlices,
    #[error("malformed slug `{slug}`: {why}")]
    Slug { slug: String, why: String },
}

/// Everything but the pass: the code-changing choices of one effect configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Permutation {
    quality: Quality,
    features: Features,
    normals: NormalSource,
    depth: DepthPrecision,
}

impl Permutation {
    /// Builds a permutation, rejecting impossible combinations.
    pub fn new(
        quality: Quality,
        features: Features,
        normals: NormalSource,
        depth: DepthPrecision,
    ) -> Result<Self, KeyError> {
        check_features(quality, features)?;
        Ok(Permutation {
            quality,
            features,
            normals,
            depth,
        })
    }

    pub fn quality(&self) -> Quality {
        self.quality
    }
    pub fn features(&self) -> Features {
        self.features
    }
    pub fn normals(&self) -> NormalSource {
        self.normals
    }
    pub fn depth(&self) -> DepthPrecision {
        self.depth
    }

    /// Number of deinterleaved slices computed: 4, or 2 (slices 0 and 3) with half slices.
    pub fn slice_count(&self) -> u32 {
        if self.features.contains(Features::HALF_SLICES) {
            2
        } else {
            4
        }
    }

    /// The slices computed, in order: 0..3, or 0 and 3 with half slices (spec §1.4).
    pub fn slices(&self) -> impl Iterator<Item = u32> {
        let half = self.features.contains(Features::HALF_SLICES);
        (0..4).filter(move |s| !half || *s == 0 || *s == 3)
    }

    /// The passes this permutation runs in the compute stage, in pipeline order. The blur
    /// passes are those that may run; how many iterations of each is a run-time setting
    /// (spec §5.4).
    pub fn passes(&self) -> Vec<Pass> {
        self.passes_in(Stage::Compute)
    }

    /// The passes this permutation runs in a stage: the fragment stage reconstructs normals in
    /// its own pass ([`Pass::PrepareNormals`]) right after the depths.
    pub fn passes_in(&self, stage: Stage) -> Vec<Pass> {
        let f = self.features;
        let mut out = vec![Pass::PrepareDepths];
        if stage == Stage::Fragment && self.normals == NormalSource::Reconstructed {
            out.push(Pass::PrepareNormals);
        }
        if f.contains(Features::DEPTH_MIPS) {
            out.push(Pass::DepthMip);
        }
        if f.contains(Features::ADAPTIVE) {
            out.extend([
                Pass::AdaptiveBase,
                Pass::ImportanceGenerate,
                Pass::ImportancePostA,
                Pass::ImportancePostB,
            ]);
        }
        out.push(Pass::Generate);
        let fused = self.fuses_last_blur(stage);
        if f.contains(Features::SMART_BLUR) {
            out.extend([Pass::BlurWide, Pass::BlurSmart]);
            if Pass::BlurSmartPair.runs_in(stage) {
                out.push(Pass::BlurSmartPair);
            }
        } else if !fused {
            out.push(Pass::BlurNonSmart);
        }
        out.push(self.apply());
        if fused {
            out.push(Pass::BlurApplyNonSmartHalf);
        }
        out
    }

    /// The apply pass (spec §5.5, §5.6).
    fn apply(&self) -> Pass {
        let f = self.features;
        if f.contains(Features::SMART_APPLY) {
            Pass::ApplySmart
        } else if f.contains(Features::HALF_SLICES) {
            Pass::ApplyNonSmartHalf
        } else {
            Pass::ApplyNonSmart
        }
    }

    /// Whether `stage` runs a non-smart blur iteration and the half apply as one
    /// [`Pass::BlurApplyNonSmartHalf`] dispatch: compute, the half apply, the non-smart blur
    /// (of which a frame runs at most one iteration) and no adaptive sampling (whose generate
    /// reads the blurred base). Measured faster at Lowest (docs/performance.md, "Measured
    /// design choices").
    pub fn fuses_last_blur(&self, stage: Stage) -> bool {
        let f = self.features;
        Pass::BlurApplyNonSmartHalf.runs_in(stage)
            && self.apply() == Pass::ApplyNonSmartHalf
            && !f.contains(Features::SMART_BLUR)
            && !f.contains(Features::ADAPTIVE)
    }

    /// The pass that ends a frame of `blur_pass_count` blur passes in `stage`: the apply, or
    /// [`Pass::BlurApplyNonSmartHalf`] where the blur is fused into it.
    pub fn apply_step(&self, stage: Stage, blur_pass_count: u32) -> Pass {
        if self.fused_at(stage, blur_pass_count) {
            Pass::BlurApplyNonSmartHalf
        } else {
            self.apply()
        }
    }

    /// Whether a frame of `blur_pass_count` blur passes in `stage` runs its last blur
    /// iteration inside the apply: the one decision [`Self::blur_steps`] and
    /// [`Self::apply_step`] follow.
    fn fused_at(&self, stage: Stage, blur_pass_count: u32) -> bool {
        self.fuses_last_blur(stage)
            && self.blur_schedule(blur_pass_count).last() == Some(Pass::BlurNonSmart)
    }

    /// The blur iterations a blur-pass setting runs, in order (spec §5.4): at most 6; at most
    /// one non-smart pass without smart blur; at least one with adaptive sampling (the adaptive
    /// generate reads its base values from the array the last blur writes); with smart blur the
    /// first `n - 2` iterations are wide.
    pub fn blur_schedule(&self, blur_pass_count: u32) -> impl Iterator<Item = Pass> {
        let f = self.features;
        let mut n = blur_pass_count.min(crate::kernel::MAX_BLUR_PASSES);
        if !f.contains(Features::SMART_BLUR) {
            n = n.min(1);
        }
        if f.contains(Features::ADAPTIVE) {
            n = n.max(1);
        }
        let smart = f.contains(Features::SMART_BLUR);
        let wide = n.saturating_sub(2);
        (0..n).map(move |i| match (smart, i < wide) {
            (false, _) => Pass::BlurNonSmart,
            (true, true) => Pass::BlurWide,
            (true, false) => Pass::BlurSmart,
        })
    }

    /// The blur passes a blur-pass setting dispatches in `stage` before the apply step
    /// ([`Self::apply_step`]), in order: the iterations of [`Self::blur_schedule`], where the
    /// compute stage runs the last two smart iterations as one [`Pass::BlurSmartPair`] and
    /// fuses a non-smart iteration into the half apply ([`Self::fuses_last_blur`]).
    pub fn blur_steps(&self, stage: Stage, blur_pass_count: u32) -> Vec<Pass> {
        let mut steps: Vec<Pass> = self.blur_schedule(blur_pass_count).collect();
        if self.fused_at(stage, blur_pass_count) {
            steps.pop();
        }
        let n = steps.len();
        if Pass::BlurSmartPair.runs_in(stage)
            && n >= 2
            && steps[n - 2..] == [Pass::BlurSmart, Pass::BlurSmart]
        {
            steps.truncate(n - 2);
            steps.push(Pass::BlurSmartPair);
        }
        steps
    }

    /// The module of one of this permutation's passes in `stage`, or `None` if it does not run
    /// that pass there.
    pub fn pass_key(&self, pass: Pass, stage: Stage) -> Option<PassKey> {
        self.passes_in(stage).contains(&pass).then(|| {
            Key {
                permutation: *self,
                pass,
            }
            .project_in(stage)
        })
    }

    /// The key of one of this permutation's passes, or `None` if it does not run that pass.
    pub fn key(&self, pass: Pass) -> Option<Key> {
        self.passes().contains(&pass).then_some(Key {
            permutation: *self,
            pass,
        })
    }

    /// The modules of all passes this permutation runs in a stage, in pipeline order.
    pub fn pass_keys(&self, stage: Stage) -> Vec<PassKey> {
        self.passes_in(stage)
            .into_iter()
            .map(|pass| {
                Key {
                    permutation: *self,
                    pass,
                }
                .project_in(stage)
            })
            .collect()
    }

    /// Keys of all passes this permutation runs (compute stage), in pipeline order.
    pub fn keys(&self) -> Vec<Key> {
        self.passes()
            .into_iter()
            .map(|pass| Key {
                permutation: *self,
                pass,
            })
            .collect()
    }

    /// Canonical slug: `quality.features.normals.depth`.
    pub fn slug(&self) -> String {
        format!(
            "{}.{}.{}.{}",
            self.quality,
            self.features.slug(),
            self.normals,
            self.depth
        )
    }

    /// Parses [`Self::slug`].
    pub fn from_slug(slug: &str) -> Result<Self, KeyError> {
        let parts: Vec<&str> = slug.split('.').collect();
        let [q, f, n, d] = parts[..] else {
            return Err(slug_error(slug, "expected 4 `.`-separated axes"));
        };
        Permutation::new(
            parse_axis(slug, q, Quality::from_name, "quality")?,
            parse_axis(slug, f, Features::from_slug, "features")?,
            parse_axis(slug, n, NormalSource::from_name, "normal source")?,
            parse_axis(slug, d, DepthPrecision::from_name, "depth precision")?,
        )
    }

    /// Every valid permutation, in canonical (sorted) order.
    pub fn all() -> Vec<Permutation> {
        let mut out = Vec::new();
        for &quality in Quality::ALL {
            for bits in 0..=Features::all().bits() {
                // Only sets of defined flags: a bit no flag has (a gap left by a deleted
                // flag) would otherwise repeat every set below it.
                let Some(features) = Features::from_bits(bits) else {
                    continue;
                };
                if check_features(quality, features).is_err() {
                    continue;
                }
                for &normals in NormalSource::ALL {
                    for &depth in DepthPrecision::ALL {
                        out.push(Permutation {
                            quality,
                            features,
                            normals,
                            depth,
                        });
                    }
                }
            }
        }
        out.sort();
        out
    }
}

fn check_features(quality: Quality, f: Features) -> Result<(), KeyError> {
    let adaptive = f.contains(Features::ADAPTIVE);
    if adaptive && !f.contains(Features::IMPORTANCE_MAP) {
        return Err(KeyError::AdaptiveWithoutImportanceMap);
    }
    if !adaptive && f.contains(Features::IMPORTANCE_MAP) {
        return Err(KeyError::ImportanceMapWithoutAdaptive);
    }
    if adaptive && quality != Quality::Highest {
        return Err(KeyError::AdaptiveNeedsHighest(quality));
    }
    if adaptive && f.contains(Features::HALF_SLICES) {
        return Err(KeyError::AdaptiveWithHalfSlices);
    }
    if f.contains(Features::SMART_APPLY | Features::HALF_SLICES) {
        return Err(KeyError::SmartApplyWithHalfSlices);
    }
    Ok(())
}

fn slug_error(slug: &str, why: impl Into<String>) -> KeyError {
    KeyError::Slug {
        slug: slug.to_owned(),
        why: why.into(),
    }
}

fn parse_axis<T>(
    slug: &str,
    text: &str,
    parse: impl Fn(&str) -> Option<T>,
    axis: &str,
) -> Result<T, KeyError> {
    parse(text).ok_or_else(|| slug_error(slug, format!("`{text}` is not a valid {axis}")))
}

/// A permutation plus the pass: the full typed key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Key {
    permutation: Permutation,
    pass: Pass,
}

impl Key {
    pub fn permutation(&self) -> Permutation {
        self.permutation
    }
    pub fn pass(&self) -> Pass {
        self.pass
    }

    /// Canonical slug: `pass.quality.features.normals.depth`.
    pub fn slug(&self) -> String {
        format!("{}.{}", self.pass, self.permutation.slug())
    }

    /// Parses [`Self::slug`]; the pass must be one the permutation runs.
    pub fn from_slug(slug: &str) -> Result<Self, KeyError> {
        let (pass, rest) = slug
            .split_once('.')
            .ok_or_else(|| slug_error(slug, "missing pass"))?;
        let pass = parse_axis(slug, pass, Pass::from_name, "pass")?;
        let permutation = Permutation::from_slug(rest).map_err(|e| match e {
            KeyError::Slug { why, .. } => slug_error(slug, why),
            other => other,
        })?;
        permutation
            .key(pass)
            .ok_or_else(|| slug_error(slug, format!("permutation does not run pass `{pass}`")))
    }

    /// Keeps only the axes this key's pass reads (compute stage).
    pub fn project(&self) -> PassKey {
        self.project_in(Stage::Compute)
    }

    /// Keeps only the axes this key's pass reads in `stage`.
    pub fn project_in(&self, stage: Stage) -> PassKey {
        let reads = self.pass.reads_in(stage);
        let p = &self.permutation;
        PassKey {
            stage,
            pass: self.pass,
            quality: reads.quality.then_some(p.quality),
            features: p.features & self.pass.features_read(stage, Some(p.normals)),
            normals: reads.normals.then_some(p.normals),
            depth: reads.depth.then_some(p.depth),
        }
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.slug())
    }
}

/// A key projected onto the axes its pass reads: the identity of one compiled module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PassKey {
    /// Sorted first, so a bundle lists the compute modules, then the fragment ones.
    pub stage: Stage,
    pub pass: Pass,
    /// `None` when the pass does not read the quality.
    pub quality: Option<Quality>,
    /// Only the flags the pass reads.
    pub features: Features,
    /// `None` when the pass does not read the normal source.
    pub normals: Option<NormalSource>,
    /// `None` when the pass does not read the depth precision.
    pub depth: Option<DepthPrecision>,
}

const ANY: &str = "any";

impl PassKey {
    /// How this module is dispatched ([`crate::module_dispatch`], where every workgroup
    /// size and extent is decided).
    pub fn dispatch(&self) -> Dispatch {
        crate::pass::module_dispatch(self)
    }

    /// Canonical slug: `pass.quality.features.normals.depth` with `any` for unread axes.
    pub fn slug(&self) -> String {
        fn opt<T: fmt::Display>(v: Option<T>) -> String {
            v.map_or_else(|| ANY.to_owned(), |v| v.to_string())
        }
        let stage = match self.stage {
            Stage::Compute => String::new(),
            Stage::Fragment => format!(".{}", Stage::Fragment),
        };
        format!(
            "{}.{}.{}.{}.{}{stage}",
            self.pass,
            opt(self.quality),
            self.features.slug(),
            opt(self.normals),
            opt(self.depth)
        )
    }

    /// Parses [`Self::slug`]. Rejects values for axes the pass does not read, so every module
    /// has exactly one slug.
    pub fn from_slug(slug: &str) -> Result<Self, KeyError> {
        let parts: Vec<&str> = slug.split('.').collect();
        let (stage, [p, q, f, n, d]) = (match parts[..] {
            [p, q, f, n, d] => Some((Stage::Compute, [p, q, f, n, d])),
            [p, q, f, n, d, "fragment"] => Some((Stage::Fragment, [p, q, f, n, d])),
            _ => None,
        })
        .ok_or_else(|| {
            slug_error(
                slug,
                "expected 5 `.`-separated axes, and `.fragment` for a fragment-stage module",
            )
        })?;
        let pass = parse_axis(slug, p, Pass::from_name, "pass")?;
        if !pass.runs_in(stage) {
            return Err(slug_error(
                slug,
                format!("`{pass}` does not exist in the {stage} stage"),
            ));
        }
        let reads = pass.reads_in(stage);
        fn opt<T>(
            slug: &str,
            text: &str,
            read: bool,
            parse: impl Fn(&str) -> Option<T>,
            axis: &str,
        ) -> Result<Option<T>, KeyError> {
            match (read, text) {
                (false, ANY) => Ok(None),
                (false, _) => Err(slug_error(
                    slug,
                    format!("this pass does not read the {axis}; expected `any`"),
                )),
                (true, _) => parse_axis(slug, text, parse, axis).map(Some),
            }
        }
        let features = parse_axis(slug, f, Features::from_slug, "features")?;
        if !reads.features.contains(features) {
            return Err(slug_error(
                slug,
                format!(
                    "this pass reads only the features `{}`",
                    reads.features.slug()
                ),
            ));
        }
        let normals = opt(
            slug,
            n,
            reads.normals,
            NormalSource::from_name,
            "normal source",
        )?;
        let read = pass.features_read(stage, normals);
        if !read.contains(features) {
            return Err(slug_error(
                slug,
                format!(
                    "with this normal source the pass reads only the features `{}`",
                    read.slug()
                ),
            ));
        }
        Ok(PassKey {
            stage,
            pass,
            quality: opt(slug, q, reads.quality, Quality::from_name, "quality")?,
            features,
            normals,
            depth: opt(
                slug,
                d,
                reads.depth,
                DepthPrecision::from_name,
                "depth precision",
            )?,
        })
    }

    /// Slices computed: 4, or 2 with half slices. Only meaningful for passes reading that flag.
    pub fn slice_count(&self) -> u32 {
        if self.features.contains(Features::HALF_SLICES) {
            2
        } else {
            4
        }
    }

    /// Every distinct compute module over all valid permutations, sorted.
    pub fn all() -> Vec<PassKey> {
        Self::all_in(Stage::Compute)
    }

    /// Every distinct module of a stage over all valid permutations, sorted.
    pub fn all_in(stage: Stage) -> Vec<PassKey> {
        let mut set = std::collections::BTreeSet::new();
        for p in Permutation::all() {
            set.extend(p.pass_keys(stage));
        }
        set.into_iter().collect()
    }
}

impl fmt::Display for PassKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.slug())
    }
}
