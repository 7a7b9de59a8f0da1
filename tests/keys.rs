//! Permutation keys: slugs round-trip, projection, enumeration and rejected combinations.

use assao_model::{
    DepthPrecision, Features, Key, KeyError, NormalSource, PassKey, Permutation, Quality,
};

/// A permutation with supplied normals and f32 depths.
fn perm(q: Quality, f: Features) -> Result<Permutation, KeyError> {
    Permutation::new(q, f, NormalSource::Supplied, DepthPrecision::F32)
}

#[test]
fn every_slug_round_trips() {
    let all = Permutation::all();
    assert!(
        all.len() > 1000,
        "enumeration suspiciously small: {}",
        all.len()
    );
    assert!(
        all.windows(2).all(|w| w[0] != w[1]),
        "each permutation once"
    );
    for p in &all {
        assert_eq!(
            Permutation::from_slug(&p.slug()).as_ref(),
            Ok(p),
            "{}",
            p.slug()
        );
        for key in p.keys() {
            assert_eq!(Key::from_slug(&key.slug()), Ok(key));
            let projected = key.project();
            assert_eq!(PassKey::from_slug(&projected.slug()), Ok(projected));
        }
    }
}

#[test]
fn projection_compiles_each_pass_once_per_axes_read() {
    let modules = PassKey::all();
    let count = |pass: &str| modules.iter().filter(|k| k.pass.name() == pass).count();
    // Reads nothing: one module whatever the permutation.
    for pass in [
        "importance-generate",
        "importance-post-a",
        "importance-post-b",
        "apply-smart",
        "apply-non-smart",
        "apply-non-smart-half",
    ] {
        assert_eq!(count(pass), 1, "{pass}");
    }
    // Depth precision only.
    assert_eq!(count("depth-mip"), 2);
    // Half slices x depth precision, for reconstructed normals and, times normal edges (which
    // decide whether prepare deinterleaves them), for supplied ones: 4 + 8.
    assert_eq!(count("prepare-depths"), 12);
    // Half slices only (the slice of each dispatch layer).
    assert_eq!(count("blur-smart"), 2);
    // Halo x MIPs, for reconstructed normals and, times normal edges, for supplied ones; times
    // the variant it reads (skipped offscreen taps).
    assert_eq!(count("adaptive-base"), 12 * 2);
    // Unread axes are `any` and read axes are not.
    let mip = modules
        .iter()
        .find(|k| k.pass.name() == "depth-mip")
        .unwrap();
    assert_eq!(mip.slug(), "depth-mip.any.none.any.f16");
}

#[test]
fn slugs_reject_values_for_unread_axes_and_noncanonical_order() {
    assert!(PassKey::from_slug("depth-mip.high.none.any.f16").is_err());
    assert!(PassKey::from_slug("depth-mip.any.halo.any.f16").is_err());
    // Normal edges matter to prepare only with supplied normals.
    assert!(PassKey::from_slug("prepare-depths.any.nedge.supplied.f32").is_ok());
    assert!(PassKey::from_slug("prepare-depths.any.nedge.reconstructed.f32").is_err());
    assert!(PassKey::from_slug("prepare-depths.any.nedge.any.f32.fragment").is_err());
    assert!(PassKey::from_slug("adaptive-base.any.nedge.supplied.any.fragment").is_err());
    assert!(
        Features::from_slug("halo-mips").is_none(),
        "order must be canonical"
    );
    assert_eq!(
        Features::from_slug("mips-halo"),
        Some(Features::DEPTH_MIPS | Features::HALO_REDUCTION)
    );
    assert!(
        Key::from_slug("depth-mip.low.none.supplied.f32").is_err(),
        "low does not run depth MIPs"
    );
}

#[test]
fn impossible_combinations_are_rejected_with_reasons() {
    let adaptive = Features::ADAPTIVE | Features::IMPORTANCE_MAP;
    assert_eq!(
        perm(Quality::Highest, Features::ADAPTIVE),
        Err(KeyError::AdaptiveWithoutImportanceMap)
    );
    assert_eq!(
        perm(Quality::High, Features::IMPORTANCE_MAP),
        Err(KeyError::ImportanceMapWithoutAdaptive)
    );
    assert_eq!(
        perm(Quality::High, adaptive),
        Err(KeyError::AdaptiveNeedsHighest(Quality::High))
    );
    assert_eq!(
        perm(Quality::Highest, adaptive | Features::HALF_SLICES),
        Err(KeyError::AdaptiveWithHalfSlices)
    );
    assert_eq!(
        perm(Quality::Low, Features::SMART_APPLY | Features::HALF_SLICES),
        Err(KeyError::SmartApplyWithHalfSlices)
    );
    assert!(perm(Quality::Highest, adaptive).is_ok());
    // Highest without adaptive is a fixed 32-tap kernel.
    assert!(perm(Quality::Highest, Features::empty()).is_ok());
    let message = KeyError::AdaptiveWithoutImportanceMap.to_string();
    assert!(message.contains("importance"), "{message}");
}

#[test]
fn pass_lists_follow_the_features() {
    let perm = Permutation::new(
        Quality::Highest,
        Features::all() - Features::HALF_SLICES,
        NormalSource::Reconstructed,
        DepthPrecision::F16,
    )
    .unwrap();
    let names: Vec<&str> = perm.passes().iter().map(|p| p.name()).collect();
    assert_eq!(
        names,
        [
            "prepare-depths",
            "depth-mip",
            "adaptive-base",
            "importance-generate",
            "importance-post-a",
            "importance-post-b",
            "generate",
            "blur-wide",
            "blur-smart",
            "blur-smart-pair",
            "apply-smart"
        ]
    );
}

#[test]
fn compute_pairs_the_last_two_smart_blurs() {
    use assao_model::{Pass::*, Stage};
    let high = perm(Quality::High, Features::SMART_BLUR | Features::SMART_APPLY).unwrap();
    for (n, compute, fragment) in [
        (0, vec![], vec![]),
        (1, vec![BlurSmart], vec![BlurSmart]),
        (2, vec![BlurSmartPair], vec![BlurSmart, BlurSmart]),
        (
            3,
            vec![BlurWide, BlurSmartPair],
            vec![BlurWide, BlurSmart, BlurSmart],
        ),
        (
            9,
            vec![BlurWide, BlurWide, BlurWide, BlurWide, BlurSmartPair],
            vec![BlurWide, BlurWide, BlurWide, BlurWide, BlurSmart, BlurSmart],
        ),
    ] {
        assert_eq!(high.blur_steps(Stage::Compute, n), compute, "{n} passes");
        assert_eq!(high.blur_steps(Stage::Fragment, n), fragment, "{n} passes");
        // Either way, the spec's iterations.
        let iterations: u32 = compute.iter().map(|p| p.blur_iterations()).sum();
        assert_eq!(iterations as usize, high.blur_schedule(n).count());
    }
    let low = perm(Quality::Low, Features::empty()).unwrap();
    assert_eq!(low.blur_steps(Stage::Compute, 2), vec![BlurNonSmart]);
    assert!(!BlurSmartPair.runs_in(Stage::Fragment));
    assert!(assao_model::PassKey::from_slug("blur-smart-pair.any.none.any.any.fragment").is_err());
    assert!(assao_model::PassKey::from_slug("blur-smart-pair.any.none.any.any").is_ok());
}

#[test]
fn compute_fuses_the_non_smart_blur_into_the_half_apply() {
    use assao_model::{Pass::*, Stage};
    let lowest = perm(Quality::Lowest, Features::HALF_SLICES).unwrap();
    assert!(lowest.fuses_last_blur(Stage::Compute));
    assert!(!lowest.fuses_last_blur(Stage::Fragment));
    for n in [1, 2, 6] {
        // The one non-smart iteration (spec §5.4) runs inside the apply's dispatch.
        assert_eq!(lowest.blur_steps(Stage::Compute, n), vec![]);
        assert_eq!(lowest.apply_step(Stage::Compute, n), BlurApplyNonSmartHalf);
        assert_eq!(lowest.blur_steps(Stage::Fragment, n), vec![BlurNonSmart]);
        assert_eq!(lowest.apply_step(Stage::Fragment, n), ApplyNonSmartHalf);
    }
    // Without blur the plain half apply reads generate's output.
    assert_eq!(lowest.apply_step(Stage::Compute, 0), ApplyNonSmartHalf);
    // The compute modules: both applies, no separate non-smart blur.
    let compute = lowest.passes_in(Stage::Compute);
    assert_eq!(
        &compute[compute.len() - 2..],
        [ApplyNonSmartHalf, BlurApplyNonSmartHalf]
    );
    assert!(!compute.contains(&BlurNonSmart));
    assert!(lowest.passes_in(Stage::Fragment).contains(&BlurNonSmart));
    // Only the half apply with the non-smart blur and no adaptive sampling fuses.
    let low = perm(Quality::Low, Features::empty()).unwrap();
    assert!(!low.fuses_last_blur(Stage::Compute));
    assert_eq!(low.apply_step(Stage::Compute, 2), ApplyNonSmart);
    let smart = perm(
        Quality::Lowest,
        Features::HALF_SLICES | Features::SMART_BLUR,
    )
    .unwrap();
    assert!(!smart.fuses_last_blur(Stage::Compute));
    assert!(!BlurApplyNonSmartHalf.runs_in(Stage::Fragment));
    let slug = "blur-apply-non-smart-half.any.none.any.any";
    assert!(assao_model::PassKey::from_slug(&format!("{slug}.fragment")).is_err());
    assert_eq!(
        assao_model::PassKey::from_slug(slug)
            .unwrap()
            .dispatch()
            .workgroups([1920, 1080], 2),
        [60, 34, 1]
    );
}

#[test]
fn a_quad_pass_dispatches_a_workgroup_per_block_of_its_invocations_texels() {
    let key = |stage| PassKey::from_slug(&format!("apply-smart.any.none.any.any{stage}")).unwrap();
    let compute = key("").dispatch();
    assert_eq!(compute.workgroup_size, [8, 8, 1]);
    assert_eq!(compute.texels_per_invocation, assao_model::QUAD);
    // 16x16 pixels a workgroup: 1920/16 = 120, 1080/16 = 67.5 rounded up; the last row of
    // workgroups covers the image's last 8 rows with half its quads.
    assert_eq!(compute.workgroups([1920, 1080], 4), [120, 68, 1]);
    assert_eq!(compute.workgroups([1, 1], 4), [1, 1, 1]);
    assert_eq!(
        compute.formula(),
        "ceil(scissor_w/16) x ceil(scissor_h/16) x 1"
    );
    // A fragment invocation shades one texel.
    assert_eq!(key(".fragment").dispatch().texels_per_invocation, [1, 1]);
    // Every other compute pass computes one texel an invocation.
    let one = PassKey::from_slug("apply-non-smart.any.none.any.any")
        .unwrap()
        .dispatch();
    assert_eq!(one.texels_per_invocation, [1, 1]);
    assert_eq!(one.workgroups([1920, 1080], 4), [240, 135, 1]);
}
