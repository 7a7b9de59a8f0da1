//! Planning a frame: the steps of `Permutation::frame_steps` turned into pipelines, bind
//! groups and dispatch or draw sizes for this effect's resources and the caller's views (built
//! on a cache miss only; a steady frame replays them). What each binding and render target
//! takes is the model's `Resource::view`, the mapping bundle manifests record.

use super::{Effect, PlanKey, Step, StepInfo, Work, Written};
use crate::resources::{Resources, FINAL, PING, PONG};
use assao_model::bindings::{TargetLayer, DRAW_PARAMS_SIZE};
use assao_model::objects::View;
use assao_model::uniforms;
use assao_model::{AoArray, Extent, Layers, Pass, Stage};
use std::num::NonZeroU64;

impl Effect {
    pub(super) fn build_steps(&self, key: &PlanKey) -> Vec<Step> {
        let perm = key.permutation;
        let r = self
            .resources
            .as_ref()
            .expect("resources exist when planning");
        let [_, half, quarter] = uniforms::sizes(r.shape.viewport);
        let (full_scissor, half_scissor) = key.scissors;
        let extent_of = |extent: Extent, mip: u32| -> [u32; 2] {
            match extent {
                Extent::Full => r.shape.viewport,
                Extent::Half => half,
                Extent::Quarter => quarter,
                Extent::MipLevel => [(half[0] >> mip).max(1), (half[1] >> mip).max(1)],
                Extent::HalfScissor => [
                    half_scissor[2] - half_scissor[0],
                    half_scissor[3] - half_scissor[1],
                ],
                Extent::FullScissor => [
                    full_scissor[2] - full_scissor[0],
                    full_scissor[3] - full_scissor[1],
                ],
            }
        };
        // The frame's dispatches or draws in order, as the model schedules them (the same
        // schedule a bundle's manifest records for foreign hosts).
        let ao = |a: AoArray| match a {
            AoArray::Ping => PING,
            AoArray::Pong => PONG,
            AoArray::Final => FINAL,
        };
        let order = perm.frame_steps(
            self.desc.stage,
            key.blur_passes,
            uniforms::depth_mip_levels(r.shape.viewport),
        );
        let stage = self.desc.stage;
        let mut steps = Vec::new();
        for frame_step in order {
            let pass = frame_step.pass;
            let pass_key = perm.pass_key(pass, stage).expect("the permutation runs it");
            let pipeline = self.pipelines.get(&pass_key);
            let dispatch = pass_key.dispatch();
            let extent = extent_of(dispatch.extent, frame_step.mip);
            let writes = match pass {
                Pass::PrepareDepths => Written::Depths(0),
                Pass::PrepareNormals => Written::Normals,
                Pass::DepthMip => Written::Depths(frame_step.mip),
                Pass::ImportanceGenerate | Pass::ImportancePostB => Written::Importance,
                Pass::ImportancePostA => Written::ImportancePong,
                Pass::ApplySmart
                | Pass::ApplyNonSmart
                | Pass::ApplyNonSmartHalf
                | Pass::BlurApplyNonSmartHalf => Written::Output,
                _ => [Written::Ping, Written::Pong, Written::Final][ao(frame_step.ao_out)],
            };
            let label = label(pass);
            // Fragment per-slice passes are one step per slice (`FrameStep::slice`).
            {
                let slice = frame_step.slice;
                let normals = perm.normals();
                let entries: Vec<wgpu::BindGroupEntry> = pipeline
                    .bindings
                    .iter()
                    .map(|b| wgpu::BindGroupEntry {
                        binding: b.binding,
                        resource: self.resource(
                            r,
                            key,
                            &b.resource.view(&frame_step, normals, TargetLayer::None),
                        ),
                    })
                    .collect();
                let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(label),
                    layout: &pipeline.layout,
                    entries: &entries,
                });
                let area = |e: [u32; 2]| e[0] as u64 * e[1] as u64;
                let (work, targets) = match stage {
                    Stage::Compute => (
                        Work::Dispatch(dispatch.workgroups(extent, perm.slice_count())),
                        Vec::new(),
                    ),
                    Stage::Fragment => {
                        // The render targets' size, and the part of them the pass covers.
                        let (size, scissor) = match dispatch.extent {
                            Extent::HalfScissor => (half, half_scissor),
                            Extent::FullScissor => (r.shape.viewport, full_scissor),
                            _ => (extent, [0, 0, extent[0], extent[1]]),
                        };
                        let targets = pipeline
                            .render_targets
                            .iter()
                            .map(|t| {
                                self.target(r, key, &t.resource.view(&frame_step, normals, t.layer))
                            })
                            .collect();
                        (
                            Work::Draw {
                                size,
                                scissor,
                                slice,
                            },
                            targets,
                        )
                    }
                };
                let texels = match work {
                    Work::Dispatch(_) => {
                        let layers = match dispatch.layers {
                            Layers::One => 1,
                            Layers::Slices => perm.slice_count() as u64,
                        };
                        area(extent) * layers
                    }
                    Work::Draw { scissor, .. } => {
                        area([scissor[2] - scissor[0], scissor[3] - scissor[1]])
                    }
                };
                steps.push(Step {
                    info: StepInfo {
                        pass,
                        key: pass_key,
                        writes,
                        work,
                        texels,
                    },
                    label,
                    bind_group,
                    targets,
                });
            }
        }
        steps
    }

    /// The texture view of a [`View`] of one of the effect's textures or the caller's (every
    /// layer; `View::layer` is a render target's, see [`Self::target`]).
    fn texture<'a>(
        &'a self,
        r: &'a Resources,
        key: &'a PlanKey,
        v: &View,
    ) -> &'a wgpu::TextureView {
        let made = |o: Option<&'a (wgpu::Texture, wgpu::TextureView)>| {
            &o.unwrap_or_else(|| panic!("`{}` exists in this permutation's resources", v.object))
                .1
        };
        let importance = |i: usize| {
            &r.importance
                .as_ref()
                .expect("importance maps exist on the adaptive path")[i]
                .1
        };
        match v.object {
            "source_depth" => &key.depth,
            "normals" => key.normals.as_ref().expect("supplied normals are given"),
            "reconstructed_normals" => made(r.normals.as_ref()),
            "slice_normals" => made(r.slice_normals.as_ref()),
            "depths" => match v.level {
                None => &r.depths_all,
                Some(l) => r.depths_level.get(l as usize).unwrap_or_else(|| {
                    assert_eq!(v.fallback, Some("depths_spare"), "a level the depths lack");
                    made(r.depths_spare.as_ref())
                }),
            },
            "ao_ping" => &r.ao_views[PING],
            "ao_pong" => &r.ao_views[PONG],
            "ao_final" => &r.ao_views[FINAL],
            "importance" => importance(0),
            "importance_pong" => importance(1),
            "output" => &r.output_view,
            other => unreachable!("`{other}` is not a texture of the effect"),
        }
    }

    /// The view a fragment-stage render target writes: one level and layer.
    fn target(&self, r: &Resources, key: &PlanKey, v: &View) -> wgpu::TextureView {
        let layer = v.layer.unwrap_or(0) as usize;
        let ao = |i: usize| &r.ao_layer_views[i * 4 + layer];
        match v.object {
            "depths" => &r.depth_targets[v.level.unwrap_or(0) as usize][layer],
            "ao_ping" => ao(PING),
            "ao_pong" => ao(PONG),
            "ao_final" => ao(FINAL),
            _ => self.texture(r, key, v),
        }
        .clone()
    }

    /// What a binding takes, from its [`View`].
    fn resource<'a>(
        &'a self,
        r: &'a Resources,
        key: &'a PlanKey,
        v: &View,
    ) -> wgpu::BindingResource<'a> {
        use wgpu::BindingResource as B;
        match v.object {
            "constants" => self.uniforms.as_entire_binding(),
            "load_counter" => self.counter.as_entire_binding(),
            "linear_clamp" => B::Sampler(&self.sampler),
            "draw_params" => {
                let (buffer, stride) = self
                    .draw_params
                    .as_ref()
                    .expect("draw parameters exist in the fragment stage");
                B::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: v.block.expect("a per-slice pass has a slice") as u64 * stride,
                    size: NonZeroU64::new(DRAW_PARAMS_SIZE as u64),
                })
            }
            _ => B::TextureView(self.texture(r, key, v)),
        }
    }
}

fn label(pass: Pass) -> &'static str {
    match pass {
        Pass::PrepareDepths => "assao_prepare_depths",
        Pass::PrepareNormals => "assao_prepare_normals",
        Pass::DepthMip => "assao_depth_mip",
        Pass::AdaptiveBase => "assao_adaptive_base",
        Pass::ImportanceGenerate => "assao_importance_generate",
        Pass::ImportancePostA => "assao_importance_post_a",
        Pass::ImportancePostB => "assao_importance_post_b",
        Pass::Generate => "assao_generate",
        Pass::BlurSmart => "assao_blur_smart",
        Pass::BlurSmartPair => "assao_blur_smart_pair",
        Pass::BlurWide => "assao_blur_wide",
        Pass::BlurNonSmart => "assao_blur_non_smart",
        Pass::ApplySmart => "assao_apply_smart",
        Pass::ApplyNonSmart => "assao_apply_non_smart",
        Pass::ApplyNonSmartHalf => "assao_apply_non_smart_half",
        Pass::BlurApplyNonSmartHalf => "assao_blur_apply_non_smart_half",
    }
}
