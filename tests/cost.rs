//! The static cost count (`assao_compiler::cost`) against fetch counts derived by hand from
//! the specification's kernels (spec §4.3-§4.7, §5, §6, §7.1), for every module of both stages:
//! the bench's cost model rests on these numbers.

use assao_compiler::cost::{key_cost, Cost};
use assao_compiler::TemplateSet;
use assao_model::{kernel, Features, NormalSource, Pass, PassKey, Stage};
use std::collections::BTreeMap;

fn map(entries: &[(&str, u32)]) -> BTreeMap<String, u32> {
    entries
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(k, n)| (k.to_string(), *n))
        .collect()
}

/// What a pass must fetch and store per invocation, from the spec.
fn expected(key: &PassKey) -> Cost {
    let f = key.features;
    let compute = key.stage == Stage::Compute;
    let slices = key.slice_count();
    let flag = |b: bool| u32::from(b);
    // A bilinear tap: one filtered sample (compute), or four loads filtered by hand (fragment).
    let bilinear = |name: &str,
                    taps: u32,
                    loads: &mut Vec<(String, u32)>,
                    samples: &mut Vec<(String, u32)>| {
        if compute {
            samples.push((name.to_owned(), taps));
        } else {
            loads.push((name.to_owned(), 4 * taps));
        }
    };
    let mut loads: Vec<(String, u32)> = Vec::new();
    let mut samples: Vec<(String, u32)> = Vec::new();
    let mut stores: Vec<(&str, u32)> = Vec::new();
    let mut atomics = 0;
    let out = |name: &'static str, n: u32, stores: &mut Vec<(&str, u32)>| {
        if compute {
            stores.push((name, n));
        }
    };
    let reconstructed = key.normals == Some(NormalSource::Reconstructed);
    match key.pass {
        Pass::PrepareDepths => {
            // One depth per slice; when the compute pass also reconstructs normals (§7.1) its
            // workgroup loads its 16x16 pixels and a one-pixel border once (18 x 18 = 324
            // depths over 64 invocations: at most 6 each) and shares them.
            let n = if compute && reconstructed {
                (18 * 18u32).div_ceil(64)
            } else {
                slices
            };
            loads.push(("source_depth".into(), n));
            out("depths_out", slices, &mut stores);
            if compute && reconstructed {
                stores.push(("normals_out", slices));
            }
        }
        Pass::PrepareNormals => loads.push(("source_depth".into(), 5)),
        Pass::DepthMip => {
            // 2x2 texels of the level above for each of the four slices' texels. The compute
            // chain's deeper levels read workgroup memory: one texel of one slice of each
            // level per invocation (level 3: a quarter of them).
            loads.push(("mip_source".into(), 16));
            out("mip_target", 4, &mut stores);
            if compute {
                stores.extend([("mip_target_2", 1), ("mip_target_3", 1)]);
            }
        }
        Pass::AdaptiveBase | Pass::Generate => {
            let adaptive = f.contains(Features::ADAPTIVE);
            let taps = if key.pass == Pass::AdaptiveBase {
                kernel::ADAPTIVE_BASE_TAPS
            } else if adaptive {
                // Every extra tap (the count is for a texel that takes them all).
                kernel::ADAPTIVE_EXTRA_TAPS
            } else {
                key.quality.unwrap().fixed_taps()
            };
            let neighbours = key.pass == Pass::Generate
                && f.intersects(Features::DEPTH_EDGES | Features::DETAIL_AO);
            // Centre, the four neighbours for edges or detail (§4.5, §4.7), two sides a tap.
            // With neighbours the compute pass loads its workgroup's 8x8 texels and a one-texel
            // border once (10 x 10 = 100 depths over 64 invocations: at most 2 each) and shares
            // them, centre included.
            let own = if compute && neighbours {
                (10 * 10u32).div_ceil(64)
            } else {
                1 + 4 * flag(neighbours)
            };
            loads.push(("depths".into(), own + 2 * taps));
            let normal_edges = key.pass == Pass::Generate && f.contains(Features::NORMAL_EDGES);
            loads.push(("normals".into(), 1 + 4 * flag(normal_edges)));
            if key.pass == Pass::Generate && adaptive {
                loads.push(("base_ao".into(), 1));
                bilinear("importance", 1, &mut loads, &mut samples);
            }
            out("ao_out", 1, &mut stores);
        }
        Pass::ImportanceGenerate => {
            loads.push(("base_ao".into(), 16));
            out("importance_out", 1, &mut stores);
        }
        Pass::ImportancePostA | Pass::ImportancePostB => {
            bilinear("importance_in", 4, &mut loads, &mut samples);
            out("importance_out", 1, &mut stores);
            atomics = flag(key.pass == Pass::ImportancePostB);
        }
        Pass::BlurSmart | Pass::BlurWide => {
            loads.push(("ao_in".into(), 5));
            out("ao_out", 1, &mut stores);
        }
        // The compute-only pair loads its 16 x 16 texels and a two-texel border once
        // (20 x 20 = 400 over 256 invocations: at most 2 each); both iterations read the tile.
        Pass::BlurSmartPair => {
            loads.push(("ao_in".into(), (20 * 20u32).div_ceil(256)));
            out("ao_out", 1, &mut stores);
        }
        // The compute blur loads its 16 x 16 texels and a two-texel border once (400 over 256
        // invocations: at most 2 each) and filters its four taps by hand from there; the
        // fragment blur filters each tap from four loads.
        Pass::BlurNonSmart => {
            let taps = if compute {
                (20 * 20u32).div_ceil(256)
            } else {
                4 * 4
            };
            loads.push(("ao_in".into(), 1 + taps));
            out("ao_out", 1, &mut stores);
        }
        // The compute apply loads, for its 16 x 16 pixels, 11 x 11 texels of each slice it
        // reads once (at most 2 each over 256 invocations with 4 slices, 1 with 2) and filters
        // by hand from there; the fragment apply filters each tap from four loads.
        Pass::ApplySmart | Pass::ApplyNonSmart | Pass::ApplyNonSmartHalf => {
            let (layers, taps, centre) = match key.pass {
                Pass::ApplySmart => (4, 3, 1),
                Pass::ApplyNonSmart => (4, 4, 0),
                _ => (2, 2, 0),
            };
            let n = if compute {
                (11 * 11 * layers as u32).div_ceil(256)
            } else {
                centre + 4 * taps
            };
            loads.push(("final_ao".into(), n));
            out("output", 1, &mut stores);
        }
    }
    let merge = |v: Vec<(String, u32)>| {
        let mut m = BTreeMap::new();
        for (k, n) in v {
            if n > 0 {
                *m.entry(k).or_insert(0) += n;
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
