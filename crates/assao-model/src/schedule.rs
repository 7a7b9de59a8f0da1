//! The frame schedule: every dispatch (compute) or draw (fragment) of one frame, in order, with
//! the arrays each reads and writes ([`Permutation::frame_steps`]). The runtime records it, the
//! compiler writes it into bundle manifests for foreign hosts, and [`crate::bindings::Resource::view`]
//! turns a step's binding roles into objects.

use crate::pass::Layers;
use crate::{Features, NormalSource, Pass, Permutation, Stage};
use serde::{Deserialize, Serialize};

/// One of the three AO arrays (spec §5.4's ping-pong, and the array the apply reads).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum AoArray {
    #[default]
    Ping,
    Pong,
    Final,
}

impl AoArray {
    /// Its object in [`crate::objects::OBJECTS`].
    pub const fn object(self) -> &'static str {
        match self {
            AoArray::Ping => "ao_ping",
            AoArray::Pong => "ao_pong",
            AoArray::Final => "ao_final",
        }
    }
}

/// One of the two importance maps of the adaptive path.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ImportanceMap {
    #[default]
    Map,
    Pong,
}

impl ImportanceMap {
    /// Its object in [`crate::objects::OBJECTS`].
    pub const fn object(self) -> &'static str {
        match self {
            ImportanceMap::Map => "importance",
            ImportanceMap::Pong => "importance_pong",
        }
    }
}

/// One dispatch or draw of a frame. Fields a pass does not bind keep those of
/// [`FrameStep::new`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameStep {
    pub pass: Pass,
    /// The array [`crate::bindings::Resource::AoIn`] takes (a blur's input).
    pub ao_in: AoArray,
    /// The array [`crate::bindings::Resource::AoOut`] takes (generate's or a blur's output).
    pub ao_out: AoArray,
    pub importance_in: ImportanceMap,
    pub importance_out: ImportanceMap,
    /// The depth MIP level a depth-mip step writes (its first, in compute); 0 otherwise.
    /// The step runs only when the depths have more than `mip` levels.
    pub mip: u32,
    /// Fragment stage, per-slice passes: the slice this draw writes (its `DrawParams` block).
    pub slice: Option<u32>,
}

impl FrameStep {
    /// A step of `pass` reading and writing ping, the first importance map and level 0.
    pub const fn new(pass: Pass) -> FrameStep {
        FrameStep {
            pass,
            ao_in: AoArray::Ping,
            ao_out: AoArray::Ping,
            importance_in: ImportanceMap::Map,
            importance_out: ImportanceMap::Map,
            mip: 0,
            slice: None,
        }
    }
}

impl Permutation {
    /// Every step of one frame of `blur_pass_count` blur passes in `stage`, in order, for
    /// depths of `mip_levels` MIP levels ([`crate::uniforms::depth_mip_levels`]; pass
    /// [`crate::kernel::DEPTH_MIP_LEVELS`] for the schedule of any viewport: each depth-mip
    /// step says in `mip` which level count it needs).
    ///
    /// Generate writes ping, or final with no blur; blurs alternate ping and pong and the last
    /// writes final; the apply reads final. Compute writes depth levels 1.. in one dispatch,
    /// the fragment stage draws each level; fragment per-slice passes draw once per slice.
    pub fn frame_steps(
        &self,
        stage: Stage,
        blur_pass_count: u32,
        mip_levels: u32,
    ) -> Vec<FrameStep> {
        let step = FrameStep::new;
        let mut order = vec![step(Pass::PrepareDepths)];
        if stage == Stage::Fragment && self.normals() == NormalSource::Reconstructed {
            order.push(step(Pass::PrepareNormals));
        }
        let f = self.features();
        if f.contains(Features::DEPTH_MIPS) {
            let last = match stage {
                Stage::Compute => mip_levels.min(2),
                Stage::Fragment => mip_levels,
            };
            order.extend((1..last).map(|mip| FrameStep {
                mip,
                ..step(Pass::DepthMip)
            }));
        }
        if f.contains(Features::ADAPTIVE) {
            let importance = |pass, importance_in, importance_out| FrameStep {
                importance_in,
                importance_out,
                ..step(pass)
            };
            order.extend([
                FrameStep {
                    ao_out: AoArray::Final,
                    ..step(Pass::AdaptiveBase)
                },
                importance(
                    Pass::ImportanceGenerate,
                    ImportanceMap::Pong,
                    ImportanceMap::Map,
                ),
                importance(
                    Pass::ImportancePostA,
                    ImportanceMap::Map,
                    ImportanceMap::Pong,
                ),
                importance(
                    Pass::ImportancePostB,
                    ImportanceMap::Pong,
                    ImportanceMap::Map,
                ),
            ]);
        }
        let blurs = self.blur_steps(stage, blur_pass_count);
        let mut current = if blurs.is_empty() {
            AoArray::Final
        } else {
            AoArray::Ping
        };
        order.push(FrameStep {
            ao_out: current,
            ..step(Pass::Generate)
        });
        for (i, &blur) in blurs.iter().enumerate() {
            let out = match (i + 1 == blurs.len(), current) {
                (true, _) => AoArray::Final,
                (false, AoArray::Ping) => AoArray::Pong,
                (false, _) => AoArray::Ping,
            };
            order.push(FrameStep {
                ao_in: current,
                ao_out: out,
                ..step(blur)
            });
            current = out;
        }
        // The apply reads the final array: the last blur's, or with the blur fused into it
        // (`fuses_last_blur`) generate's.
        order.push(step(self.apply_step(stage, blur_pass_count)));

        let per_slice = |pass: Pass| {
            stage == Stage::Fragment
                && self
                    .pass_key(pass, stage)
                    .is_some_and(|k| k.dispatch().layers == Layers::Slices)
        };
        let mut out = Vec::with_capacity(order.len() + 16);
        for s in order {
            if per_slice(s.pass) {
                out.extend(self.slices().map(|slice| FrameStep {
                    slice: Some(slice),
                    ..s
                }));
            } else {
                out.push(s);
            }
        }
        out
    }
}
