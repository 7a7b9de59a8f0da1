//! A permutation's frames as the manifest records them: the model's frame schedule
//! ([`Permutation::frame_steps`]) with each step's bindings and render targets resolved to
//! objects ([`Resource::view`]) and its size to constants fields, for every blur-pass setting.

use assao_manifest::{Area, Bind, FramePlan, StagePlan, StepEntry, Work};
use assao_model::bindings::{self, StorageFormat, TargetLayer};
use assao_model::objects::View;
use assao_model::{kernel, DepthPrecision, Extent, FrameStep, Layers, Pass, Permutation, Stage};

/// The format of the depths objects in permutations of `depth` precision.
pub fn depth_format(depth: DepthPrecision) -> StorageFormat {
    match depth {
        DepthPrecision::F16 => StorageFormat::R16Float,
        DepthPrecision::F32 => StorageFormat::R32Float,
    }
}

/// A permutation's passes and frames in one stage; blur-pass settings whose frames are the
/// same share one [`FramePlan`].
pub fn stage_plan(perm: &Permutation, stage: Stage) -> StagePlan {
    let mut frames: Vec<FramePlan> = Vec::new();
    for blur_passes in 0..=kernel::MAX_BLUR_PASSES {
        let steps: Vec<StepEntry> = perm
            .frame_steps(stage, blur_passes, kernel::DEPTH_MIP_LEVELS)
            .iter()
            .map(|s| step_entry(perm, stage, s))
            .collect();
        match frames.iter_mut().find(|f| f.steps == steps) {
            Some(f) => f.blur_passes.push(blur_passes),
            None => frames.push(FramePlan {
                blur_passes: vec![blur_passes],
                steps,
            }),
        }
    }
    StagePlan {
        stage,
        passes: perm
            .pass_keys(stage)
            .iter()
            .map(|k| (k.pass, k.slug()))
            .collect(),
        frames,
    }
}

fn bind(at: u32, v: View) -> Bind {
    Bind {
        at,
        object: v.object.to_owned(),
        level: v.level,
        fallback: v.fallback.map(str::to_owned),
        layer: v.layer,
        block: v.block,
    }
}

fn size(field: &str) -> Area {
    Area::Size(field.to_owned())
}

fn rect(min: &str, max: &str) -> Area {
    Area::Rect(min.to_owned(), max.to_owned())
}

fn area(extent: Extent, mip: u32) -> Area {
    match extent {
        Extent::Full => size("viewport_size"),
        Extent::Half => size("half_size"),
        Extent::Quarter => size("quarter_size"),
        Extent::MipLevel => Area::Level("depths".to_owned(), mip),
        Extent::HalfScissor => rect("half_scissor_min", "half_scissor_max"),
        Extent::FullScissor => rect("full_scissor_min", "full_scissor_max"),
    }
}

fn step_entry(perm: &Permutation, stage: Stage, step: &FrameStep) -> StepEntry {
    let key = perm
        .pass_key(step.pass, stage)
        .expect("frame_steps lists passes the permutation runs");
    let dispatch = key.dispatch();
    let work = match stage {
        Stage::Compute => Work::Dispatch {
            extent: area(dispatch.extent, step.mip),
            per_group: dispatch.workgroup_texels(),
            z: match dispatch.layers {
                Layers::One => 1,
                Layers::Slices => perm.slice_count(),
            },
        },
        // A pass over a scissor draws into targets of the whole size, under the scissor.
        Stage::Fragment => match dispatch.extent {
            Extent::HalfScissor => Work::Draw {
                size: size("half_size"),
                scissor: Some(area(Extent::HalfScissor, 0)),
            },
            Extent::FullScissor => Work::Draw {
                size: size("viewport_size"),
                scissor: Some(area(Extent::FullScissor, 0)),
            },
            extent => Work::Draw {
                size: area(extent, step.mip),
                scissor: None,
            },
        },
    };
    let normals = perm.normals();
    let binds = bindings::bindings(&key)
        .iter()
        .map(|b| {
            debug_assert_eq!(b.group, 0, "the manifest's binds are of group 0");
            bind(b.binding, b.resource.view(step, normals, TargetLayer::None))
        })
        .collect();
    let targets = bindings::render_targets(&key)
        .iter()
        .map(|t| bind(t.location, t.resource.view(step, normals, t.layer)))
        .collect();
    StepEntry {
        module: key.slug(),
        needs_levels: (step.pass == Pass::DepthMip).then_some(step.mip + 1),
        work,
        binds,
        targets,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use assao_model::{NormalSource, Preset};

    #[test]
    fn frames_cover_every_blur_setting_once() {
        for preset in Preset::builtin() {
            let perm = preset.permutation(NormalSource::Supplied, DepthPrecision::F32);
            for stage in [Stage::Compute, Stage::Fragment] {
                let plan = stage_plan(&perm, stage);
                let mut all: Vec<u32> = plan
                    .frames
                    .iter()
                    .flat_map(|f| f.blur_passes.clone())
                    .collect();
                all.sort();
                assert_eq!(all, (0..=kernel::MAX_BLUR_PASSES).collect::<Vec<_>>());
            }
        }
    }
}
