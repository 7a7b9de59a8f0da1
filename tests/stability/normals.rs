//! Cases: supplied normals (`docs/stability.md`).

use super::*;

/// `ball_on_floor` (40×30, LH standard) with exact float normals, then the same with
/// `f(normal, pixel)` applied at a scattered set of pixels and a 6×6 block. `unoccluded`:
/// those pixels must generate visibility 1.
fn poisoned_normals(
    preset: &Preset,
    label: &str,
    unoccluded: bool,
    f: impl Fn([f32; 3], usize) -> [f32; 3],
) -> [Input; 2] {
    let clean = scene_input_float_normals(&builtin("ball_on_floor"), [40, 30], LH, preset);
    let mut input = clean.clone();
    let w = input.viewport[0] as usize;
    let Some(Supplied::Floats(normals)) = &mut input.normals else {
        unreachable!("float normals")
    };
    for (i, n) in normals.iter_mut().enumerate() {
        if poisoned_pixel(i, w) {
            *n = f(*n, i);
            input.unoccluded[i] |= unoccluded;
        }
    }
    input.variant = format!("{} normals={label}", input.variant);
    [clean, input]
}

fn poisoned_pixel(i: usize, w: usize) -> bool {
    let (x, y) = (i % w, i / w);
    (x * 5 + y * 3) % 17 == 0 || ((16..22).contains(&x) && (16..22).contains(&y))
}

#[test]
fn nan_normals() {
    // No direction at all: like the sky for depth (spec §8 item 3), such a pixel must come out
    // unoccluded rather than rely on NaN semantics WGSL does not define.
    case(
        "nan_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "nan", true, |_, _| [f32::NAN; 3]));
            v.push(
                poisoned_normals(p, "one-nan-component", true, |n, _| [n[0], f32::NAN, n[2]])[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}

#[test]
fn infinite_normals() {
    case(
        "infinite_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "+inf", true, |_, _| [f32::INFINITY; 3]));
            v.push(poisoned_normals(p, "-inf", true, |_, _| [f32::NEG_INFINITY; 3])[1].clone());
            v.push(
                poisoned_normals(p, "mixed-inf", true, |n, i| {
                    if i % 2 == 0 {
                        [n[0], f32::INFINITY, n[2]]
                    } else {
                        [f32::NEG_INFINITY, n[1], f32::INFINITY]
                    }
                })[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}

#[test]
fn zero_and_denormal_normals() {
    // No direction: every tap's cosine is 0 (spec §4.4 step 5), so the pixel is unoccluded;
    // a denormal normal (which a GPU may flush to zero) likewise.
    case(
        "zero_and_denormal_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "zero", true, |_, _| [0.0; 3]));
            v.push(poisoned_normals(p, "denormal", true, |n, _| n.map(|c| c * 1.0e-40))[1].clone());
            v
        },
        no_check,
    );
}

#[test]
fn huge_normals() {
    // Finite, but |n|² overflows f32: n·Δ and the cosine overflow towards ±∞ and ∞·0 = NaN
    // inside a tap. The port must stay finite (GPU = oracle in every stage, adaptive base
    // included) and such a pixel must not come out darker than with the unit normal.
    case(
        "huge_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "1e30", false, |n, _| {
                n.map(|c| c * 1.0e30)
            }));
            v.extend(poisoned_normals(p, "f32-max", false, |n, _| {
                n.map(|c| c * f32::MAX)
            }));
            v
        },
        |input, out, prev, f| {
            let Some((clean, reference)) = prev.filter(|_| input.variant.contains("normals="))
            else {
                return;
            };
            let w = input.viewport[0] as usize;
            let now = generated_at(input, out, |i| poisoned_pixel(i, w));
            let before = generated_at(clean, reference, |i| poisoned_pixel(i, w));
            let darker: Vec<String> = now
                .iter()
                .zip(&before)
                .filter(|(a, b)| a.2 as i32 + 1 < b.2 as i32 || a.3 as i32 + 1 < b.3 as i32)
                .map(|(a, b)| {
                    format!(
                        "slice {} texel {}: gpu {} cpu {} (unit normal: gpu {} cpu {})",
                        a.0, a.1, a.2, a.3, b.2, b.3
                    )
                })
                .collect();
            if !darker.is_empty() {
                f.push(format!(
                    "{} huge-normal texels are darker than with the unit normal: {}",
                    darker.len(),
                    darker
                        .iter()
                        .take(4)
                        .cloned()
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
        },
    );
}

#[test]
fn non_normalised_normals() {
    // Lengths 0.3 and 3 and unnormalised random vectors: the original does not normalise
    // (spec §4.1, §7.2, §8 item 13) and neither does the port: the AO scales with the length.
    // Defined behaviour, so GPU = oracle and nothing NaN or below the darkest byte.
    case(
        "non_normalised_normals",
        ALL,
        SUPPLIED,
        |p, _| {
            let mut v = Vec::from(poisoned_normals(p, "x0.3", false, |n, _| {
                n.map(|c| c * 0.3)
            }));
            v.push(poisoned_normals(p, "x3", false, |n, _| n.map(|c| c * 3.0))[1].clone());
            v.push(
                poisoned_normals(p, "random", false, |_, i| {
                    let f = |k: usize| ((i * 7919 + k * 104729) % 1000) as f32 / 500.0 - 1.0;
                    [f(1), f(2), f(3)]
                })[1]
                    .clone(),
            );
            v
        },
        no_check,
    );
}
