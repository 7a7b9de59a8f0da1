//! Encoding a planned frame: the steps into compute and render passes, with the debug groups
//! and timestamps asked for. Planning (`plan.rs`) made every object; this only records.

use super::{Step, Timestamps, Work};
use crate::pipelines::{Pipeline, PipelineCache};

/// Records `steps` into `encoder`. Consecutive dispatches share one compute pass (wgpu still
/// orders each dispatch after the writes it reads), unless every pass is timed: then each step
/// is its own pass. Frame timestamps go at the beginning of the first pass and the end of the
/// last.
pub(super) fn encode(
    encoder: &mut wgpu::CommandEncoder,
    pipelines: &PipelineCache,
    steps: &[Step],
    timestamps: Option<Timestamps>,
    groups: bool,
) {
    let every_pass = timestamps.is_some_and(|t| t.every_pass);
    let mut i = 0;
    while i < steps.len() {
        let dispatches = if every_pass {
            1
        } else {
            steps[i..]
                .iter()
                .take_while(|s| matches!(s.info.work, Work::Dispatch(_)))
                .count()
                .max(1)
        };
        let run = &steps[i..i + dispatches];
        let (begin, end) = match timestamps {
            Some(t) if t.every_pass => (
                Some(t.first + 2 * i as u32),
                Some(t.first + 2 * i as u32 + 1),
            ),
            Some(t) => (
                (i == 0).then_some(t.first),
                (i + dispatches == steps.len()).then_some(t.first + 1),
            ),
            None => (None, None),
        };
        // A pass with neither timestamp gets no timestamp writes at all.
        let query_set = timestamps
            .filter(|_| begin.is_some() || end.is_some())
            .map(|t| t.query_set);
        let step = &run[0];
        match step.info.work {
            Work::Dispatch(_) => {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: groups.then_some(if dispatches == 1 { step.label } else { "assao" }),
                    timestamp_writes: query_set.map(|query_set| wgpu::ComputePassTimestampWrites {
                        query_set,
                        beginning_of_pass_write_index: begin,
                        end_of_pass_write_index: end,
                    }),
                });
                for step in run {
                    let (Pipeline::Compute(p), Work::Dispatch([x, y, z])) =
                        (&pipelines.get(&step.info.key).pipeline, step.info.work)
                    else {
                        unreachable!("a dispatch step has a compute pipeline");
                    };
                    if groups {
                        pass.push_debug_group(step.label);
                    }
                    pass.set_pipeline(p);
                    pass.set_bind_group(0, &step.bind_group, &[]);
                    pass.dispatch_workgroups(x, y, z);
                    if groups {
                        pass.pop_debug_group();
                    }
                }
            }
            Work::Draw { scissor, .. } => {
                let Pipeline::Render(p) = &pipelines.get(&step.info.key).pipeline else {
                    unreachable!("a draw step has a render pipeline");
                };
                // At most 4 targets (the four slices): a fixed array, no allocation.
                let attachments: [Option<wgpu::RenderPassColorAttachment>; 4] =
                    std::array::from_fn(|i| {
                        step.targets
                            .get(i)
                            .map(|view| wgpu::RenderPassColorAttachment {
                                view,
                                depth_slice: None,
                                resolve_target: None,
                                // Load: texels outside the scissor keep their values (§5.9).
                                ops: wgpu::Operations {
                                    load: wgpu::LoadOp::Load,
                                    store: wgpu::StoreOp::Store,
                                },
                            })
                    });
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: groups.then_some(step.label),
                    color_attachments: &attachments[..step.targets.len()],
                    depth_stencil_attachment: None,
                    timestamp_writes: query_set.map(|query_set| wgpu::RenderPassTimestampWrites {
                        query_set,
                        beginning_of_pass_write_index: begin,
                        end_of_pass_write_index: end,
                    }),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                if groups {
                    pass.push_debug_group(step.label);
                }
                pass.set_pipeline(p);
                pass.set_bind_group(0, &step.bind_group, &[]);
                let [l, t, r, b] = scissor;
                pass.set_scissor_rect(l, t, r - l, b - t);
                pass.draw(0..3, 0..1);
                if groups {
                    pass.pop_debug_group();
                }
            }
        }
        i += dispatches;
    }
}
