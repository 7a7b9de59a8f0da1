//! The static cost count (`assao_compiler::cost`) against fetch counts derived by hand from
//! the specification's kernels (spec §4.3-§4.7, §5, §6, §7.1), for every module of both stages:
//! the bench's cost model rests on these numbers.

use assao_compiler::cost::{key_cost, Cost};
use assao_compiler::TemplateSet;
use assao_model::{kernel, Features, NormalSource, Pass, PassKey, Stage};
use std::collections::BTreeMap;

fn map(entries: &[(&str, f64)]) -> BTreeMap<String, f64> {
    entries
        .iter()
        .filter(|(_, n)| *n > 0.0)
        .map(|(k, n)| (k.to_string(), *n))
        .collect()
}

/// What a pass must fetch and store per invocation (the mean over a workgroup's invocations
/// where they share a tile's loads), from the spec. Every count is a dyadic fraction, so the
/// comparison is exact.
fn expected(key: &PassKey) -> Cost {
    let f = key.features;
    let compute = key.stage == Stage::Compute;
    let slices = f64::from(key.slice_count());
    let flag = |b: bool| f64::from(u8::from(b));
    // A bilinear tap: one filtered sample (compute), or four loads filtered by hand (fragment).
    let bilinear = |name: &str,
                    taps: f64,
                    loads: &mut Vec<(String, f64)>,
                    samples: &mut Vec<(String, f64)>| {
        if compute {
            samples.push((name.to_owned(), taps));
        } else {
            loads.push((name.to_owned(), 4.0 * taps));
        }
    };
    let mut loads: Vec<(String, f64)> = Vec::new();
    let mut samples: Vec<(String, f64)> = Vec::new();
    let mut stores: Vec<(&str, f64)> = Vec::new();
    let mut atomics = 0.0;
    let out = |name: &'static str, n: f64, stores: &mut Vec<(&str, f64)>| {
        if compute {
            stores.push((name, n));
        }
    };
    let reconstructed = key.normals == Some(NormalSource::Reconstructed);
    let slice_normals = compute
        && key.normals == Some(NormalSource::Supplied)
        && f.contains(Features::NORMAL_EDGES);
    match key.pass {
        Pass::PrepareDepths => {
            // One depth per slice; the compute pass also reconstructs each slice pixel's normal
            // from its own and four neighbours' depths (§7.1).
            let per_slice = 1.0 + if compute && reconstructed { 5.0 } else { 0.0 };
            loads.push(("source_depth".into(), slices * per_slice));
            out("depths_out", slices, &mut stores);
            if compute && reconstructed {
                stores.push(("normals_out", slices));
            }
            // With normal edges the compute pass decodes each slice pixel's supplied normal
            // once, for the AO passes.
            if slice_normals {
                loads.push(("normals".into(), slices));
                stores.push(("slice_normals_out", slices));
            }
        }
        Pass::PrepareNormals => loads.push(("source_depth".into(), 5.0)),
        Pass::DepthMip => {
            // 2x2 texels of the level above for each of the four slices' texels. The compute
            // chain's deeper levels read workgroup memory: one texel of one slice of each
            // level per invocation (level 3: one for each of a quarter of them).
            loads.push(("mip_source".into(), 16.0));
            out("mip_target", 4.0, &mut stores);
            if compute {
                stores.extend([("mip_target_2", 1.0), ("mip_target_3", 0.25)]);
            }
        }
        Pass::AdaptiveBase | Pass::Generate => {
            let adaptive = f.contains(Features::ADAPTIVE);
            let taps = f64::from(if key.pass == Pass::AdaptiveBase {
                kernel::ADAPTIVE_BASE_TAPS
            } else if adaptive {
                // Every extra tap (the count is for a texel that takes them all).
                kernel::ADAPTIVE_EXTRA_TAPS
            } else {
                key.quality.unwrap().fixed_taps()
            });
            let neighbours = key.pass == Pass::Generate
                && f.intersects(Features::DEPTH_EDGES | Features::DETAIL_AO);
            // Centre, the four neighbours for edges or detail (§4.5, §4.7), two sides a tap.
            loads.push((
                "depths".into(),
                1.0 + 4.0 * flag(neighbours) + f64::from(kernel::TAP_DEPTH_LOADS) * taps,
            ));
            let normal_edges = key.pass == Pass::Generate && f.contains(Features::NORMAL_EDGES);
            // The slice's normals that prepare decoded, where it did.
            let normals = if slice_normals {
                "slice_normals"
            } else {
                "normals"
            };
            loads.push((normals.into(), 1.0 + 4.0 * flag(normal_edges)));
            if key.pass == Pass::Generate && adaptive {
                loads.push(("base_ao".into(), 1.0));
                bilinear("importance", 1.0, &mut loads, &mut samples);
            }
            out("ao_out", 1.0, &mut stores);
        }
        Pass::ImportanceGenerate => {
            loads.push(("base_ao".into(), 16.0));
            out("importance_out", 1.0, &mut stores);
        }
        Pass::ImportancePostA | Pass::ImportancePostB => {
            bilinear("importance_in", 4.0, &mut loads, &mut samples);
            out("importance_out", 1.0, &mut stores);
            // Smoothing B adds to the load counter: each contributing fragment, or one
            // invocation a compute workgroup (its partial sum in workgroup memory).
            if key.pass == Pass::ImportancePostB {
                atomics = if compute {
                    let [x, y, z] = key.dispatch().workgroup_size;
                    1.0 / f64::from(x * y * z)
                } else {
                    1.0
                };
            }
        }
        Pass::BlurSmart | Pass::BlurWide => {
            loads.push(("ao_in".into(), 5.0));
            out("ao_out", 1.0, &mut stores);
        }
        // The compute-only pair loads its 16 x 16 texels and a two-texel border once
        // (20 x 20 = 400 over 256 invocations: 1.5625 each on average); both iterations read
        // the tile.
        Pass::BlurSmartPair => {
            loads.push(("ao_in".into(), 400.0 / 256.0));
            out("ao_out", 1.0, &mut stores);
        }
        Pass::BlurNonSmart => {
            loads.push(("ao_in".into(), 1.0));
            bilinear("ao_in", 4.0, &mut loads, &mut samples);
            out("ao_out", 1.0, &mut stores);
        }
        Pass::ApplySmart => {
            loads.push(("final_ao".into(), 1.0));
            bilinear("final_ao", 3.0, &mut loads, &mut samples);
            out("output", 1.0, &mut stores);
        }
        Pass::ApplyNonSmart => {
            bilinear("final_ao", 4.0, &mut loads, &mut samples);
            out("output", 1.0, &mut stores);
        }
        // The compute half apply loads, for its 16 x 16 pixels, 11 x 11 texels of slices 0
        // and 3 once (242 over 256 invocations) and filters by hand from there; the fragment
        // apply filters each tap from four loads.
        Pass::ApplyNonSmartHalf => {
            let n = if compute { 242.0 / 256.0 } else { 4.0 * 2.0 };
            loads.push(("final_ao".into(), n));
            out("output", 1.0, &mut stores);
        }
        // The fused blur and half apply: for its 32 x 32 pixels, 19 x 19 texels of slices 0
        // and 3 (722 tile entries over 256 invocations, each computing 4 pixels), each entry
        // blurred from its centre load and four bilinear taps (spec §5.3).
        Pass::BlurApplyNonSmartHalf => {
            let entries = 722.0 / 256.0 / 4.0;
            loads.push(("final_ao".into(), entries));
            bilinear("final_ao", 4.0 * entries, &mut loads, &mut samples);
            out("output", 1.0, &mut stores);
        }
    }
    let merge = |v: Vec<(String, f64)>| {
        let mut m = BTreeMap::new();
        for (k, n) in v {
            if n > 0.0 {
                *m.entry(k).or_insert(0.0) += n;
            }
        }
        m
    };
    Cost {
        loads: merge(loads),
        samples: merge(samples),
        stores: map(&stores),
        atomics,
    }
}

#[test]
fn every_module_fetches_what_the_spec_says() {
    let templates = TemplateSet::embedded().unwrap();
    let mut failures = Vec::new();
    let mut checked = 0;
    for stage in Stage::ALL {
        for key in PassKey::all_in(*stage) {
            let got = key_cost(&templates, &key).unwrap_or_else(|e| panic!("{e}"));
            let want = expected(&key);
            if got != want {
                failures.push(format!(
                    "{}: counted {got:?}, expected {want:?}",
                    key.slug()
                ));
            }
            checked += 1;
        }
    }
    assert!(checked > 1400, "{checked}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
