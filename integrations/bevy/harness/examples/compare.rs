//! ASSAO (assao-bevy, every preset of the bundle) against Bevy's own SSAO (every quality
//! level), in the same app and GPU, on the toolkit's scenes:
//!
//! - GPU time per effect at `--size`: Bevy's render diagnostics (timestamp queries around
//!   Bevy's `ssao` span and this plugin's `assao` span, which includes the copy into Bevy's AO
//!   texture), the median of `--frames` frames after `--warmup` frames, per scene;
//! - error at `--error-size`, as `assao bench` measures it: RMSE of the AO the PBR shader read
//!   against ray-traced radius-limited visibility (`--rays` per pixel, at the effect's own
//!   radius) and, for ASSAO, against its converged estimator on the same inputs (`--taps`),
//!   over pixels that are not sky and at least `--border` pixels from the edge, pooled over
//!   the scenes; ASSAO runs with the settings that make it comparable with visibility
//!   (effective strength 1, power 1, clamp 1, no fade).
//!
//! Writes `compare.md`, `compare.csv` and one side-by-side PNG per scene (the AO of every
//! effect at its default settings, at the error size) into `--out`.
//!
//! `cargo run --release --example compare -- --size 3840x2160 [--out DIR] [--frames N]`

use assao_bevy::{Assao, AssaoPlugin, Capture};
use assao_bevy_harness::{bundle_dir, write_grey_png, Effect, Headless, Options, SCENES};
use assao_model::{DepthPrecision, NormalSource, Stage};
use assao_reference::metrics::{self, comparable, Stats};
use assao_reference::oracle;
use assao_reference::scene::Scene;
use assao_reference::truth::{self, TruthParams};
use bevy::diagnostic::DiagnosticsStore;
use bevy::math::UVec2;
use bevy::pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel as Q};
use bevy::render::renderer::RenderAdapterInfo;
use bevy::render::RenderApp;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Bevy's SSAO world radius: `effect_radius = 0.5 * 1.457` in bevy_pbr 0.19's `ssao.wgsl`
/// (not a setting). Its ray-traced reference is visibility within this distance.
const BEVY_RADIUS: f64 = 0.5 * 1.457;

struct Args {
    size: UVec2,
    error_size: UVec2,
    frames: usize,
    warmup: u32,
    rays: u32,
    taps: u32,
    border: u32,
    out: PathBuf,
    /// Only these effects (by name, e.g. `ASSAO low`), in the table's order.
    effects: Option<Vec<String>>,
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        size: UVec2::new(3840, 2160),
        error_size: UVec2::new(256, 144),
        frames: 120,
        warmup: 30,
        rays: 1024,
        taps: 512,
        border: 8,
        out: PathBuf::from("target/bevy-compare"),
        effects: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let number = |v: &str, min: u32| -> Result<u32, String> {
            v.parse::<u32>()
                .ok()
                .filter(|n| *n >= min)
                .ok_or_else(|| format!("{flag} {v}: expected a whole number >= {min}"))
        };
        match flag.as_str() {
            "--size" => a.size = parse_size(&flag, &value)?,
            "--error-size" => a.error_size = parse_size(&flag, &value)?,
            "--frames" => a.frames = number(&value, 100)? as usize,
            "--warmup" => a.warmup = number(&value, 1)?,
            "--rays" => a.rays = number(&value, 1)?,
            "--taps" => {
                a.taps = number(&value, 1)?.min(oracle::MAX_CONVERGED_TAPS);
            }
            "--border" => a.border = number(&value, 0)?,
            "--out" => a.out = PathBuf::from(value),
            "--effects" => {
                a.effects = Some(value.split(',').map(|v| v.trim().to_owned()).collect())
            }
            _ => {
                return Err(format!(
                    "unknown argument `{flag}` (--size, --error-size, --frames, --warmup, \
                     --rays, --taps, --border, --out, --effects)"
                ))
            }
        }
    }
    let limit = metrics::border_limit(a.error_size.to_array());
    if a.border >= limit {
        return Err(format!(
            "--border {} leaves no pixel of the {}x{} error images (it must be below {limit})",
            a.border, a.error_size.x, a.error_size.y
        ));
    }
    Ok(a)
}

fn parse_size(flag: &str, s: &str) -> Result<UVec2, String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("{flag} {s}: expected WxH"))?;
    let side = |v: &str| v.parse::<u32>().ok().filter(|v| (16..=16384).contains(v));
    match (side(w), side(h)) {
        (Some(w), Some(h)) => Ok(UVec2::new(w, h)),
        _ => Err(format!("{flag} {s}: each side must be 16..=16384")),
    }
}

/// One effect of the comparison.
struct Entry {
    name: String,
    effect: Effect,
    /// The effect under which its error is measured.
    measured: Effect,
    radius: f64,
    /// ASSAO's preset, for the converged estimator.
    preset: Option<assao_model::Preset>,
}

fn entries(plugin: &AssaoPlugin) -> Result<Vec<Entry>, String> {
    let mut out = Vec::new();
    for (name, q) in [
        ("low", Q::Low),
        ("medium", Q::Medium),
        ("high", Q::High),
        ("ultra", Q::Ultra),
    ] {
        let ssao = ScreenSpaceAmbientOcclusion {
            quality_level: q,
            ..Default::default()
        };
        out.push(Entry {
            name: format!("Bevy SSAO {name}"),
            effect: Effect::Bevy(ssao.clone()),
            measured: Effect::Bevy(ssao),
            radius: BEVY_RADIUS,
            preset: None,
        });
    }
    for name in ["lowest", "low", "medium", "high", "highest"] {
        let entry = plugin
            .bundle()
            .manifest()
            .preset(name)
            .ok_or_else(|| format!("the bundle has no preset `{name}`"))?;
        let preset = entry.preset().map_err(|e| e.to_string())?;
        let mut measured = Assao::preset(name);
        measured.settings = Some(comparable(&preset.settings));
        out.push(Entry {
            name: format!("ASSAO {name}"),
            effect: Effect::Assao(Assao::preset(name)),
            measured: Effect::Assao(measured),
            radius: preset.settings.radius as f64 * preset.radius_multiplier as f64,
            preset: Some(preset),
        });
    }
    Ok(out)
}

fn plugin() -> Result<AssaoPlugin, String> {
    AssaoPlugin::from_dir(bundle_dir()).map_err(|e| e.to_string())
}

/// GPU milliseconds of the span `name` (`render/.../<name>/elapsed_gpu`) for `frames` frames.
fn time(app: &mut Headless, name: &str, frames: usize) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    let mut last = None;
    for _ in 0..frames * 3 + 60 {
        app.frame_synced();
        let store = app.app.world().resource::<DiagnosticsStore>();
        let found = store.iter().find(|d| {
            let parts: Vec<&str> = d.path().as_str().split('/').collect();
            parts.len() >= 3
                && parts[0] == "render"
                && parts[parts.len() - 2] == name
                && parts[parts.len() - 1] == "elapsed_gpu"
        });
        if let Some(m) = found.and_then(|d| d.measurement()) {
            if last != Some(m.time) {
                last = Some(m.time);
                out.push(m.value);
            }
        }
        if out.len() >= frames {
            return Ok(out);
        }
    }
    Err(format!(
        "{} GPU timings of `{name}` in {} frames (does the adapter have timestamp queries?)",
        out.len(),
        frames * 3 + 60
    ))
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn run() -> Result<(), String> {
    let args = parse_args()?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let mut list = entries(&plugin()?)?;
    if let Some(only) = &args.effects {
        list.retain(|e| only.iter().any(|o| e.name.eq_ignore_ascii_case(o)));
        if list.is_empty() {
            return Err(format!("--effects {only:?} selects none of the effects"));
        }
    }
    let scenes: Vec<Scene> = SCENES
        .iter()
        .map(|n| Scene::builtin_named(n).ok_or_else(|| format!("no built-in scene `{n}`")))
        .collect::<Result<_, _>>()?;

    // GPU time, one app per scene, the effects swapped on its camera: every effect in order,
    // then again in reverse order, so that a drift (clocks, a frame of another effect read
    // back late) shows as a difference between the two passes.
    let mut times: BTreeMap<(usize, usize), [Vec<f64>; 2]> = BTreeMap::new();
    let mut adapter = String::new();
    for (s, scene) in scenes.iter().enumerate() {
        let mut app = Headless::new(
            plugin()?,
            scene,
            Effect::None,
            Options {
                size: args.size,
                hdr: false,
                timestamps: true,
                read_lit: false,
            },
        );
        if adapter.is_empty() {
            let info = app
                .app
                .sub_app(RenderApp)
                .world()
                .resource::<RenderAdapterInfo>();
            adapter = format!(
                "{} ({:?}), driver {} {}",
                info.name, info.backend, info.driver, info.driver_info
            );
        }
        let order: Vec<(usize, usize)> = (0..list.len())
            .map(|e| (0, e))
            .chain((0..list.len()).rev().map(|e| (1, e)))
            .collect();
        for (pass, e) in order {
            let entry = &list[e];
            app.set_effect(&entry.effect);
            for _ in 0..args.warmup {
                app.frame_synced();
            }
            let span = if matches!(entry.effect, Effect::Bevy(_)) {
                "ssao"
            } else {
                "assao"
            };
            let t = time(&mut app, span, args.frames)?;
            eprintln!(
                "{} {} (pass {}): {:.3} ms (median of {})",
                scene.name,
                entry.name,
                pass + 1,
                median(&t),
                t.len()
            );
            times.entry((s, e)).or_default()[pass] = t;
        }
    }

    // Errors at the error size: each effect's AO as the PBR shader read it, its inputs, and
    // the references on those inputs.
    let size = args.error_size;
    let mut measured: BTreeMap<(usize, usize), Capture> = BTreeMap::new();
    let mut shown: BTreeMap<(usize, usize), Vec<u8>> = BTreeMap::new();
    for (s, scene) in scenes.iter().enumerate() {
        let mut app = Headless::new(
            plugin()?,
            scene,
            Effect::None,
            Options {
                size,
                hdr: false,
                timestamps: false,
                read_lit: false,
            },
        );
        for (e, entry) in list.iter().enumerate() {
            for (effect, into) in [(&entry.measured, 0), (&entry.effect, 1)] {
                app.set_effect(effect);
                let c = app
                    .capture(100)
                    .ok_or_else(|| format!("{} {}: no frame read back", scene.name, entry.name))?;
                if into == 0 {
                    measured.insert((s, e), c);
                } else {
                    shown.insert((s, e), c.ao);
                }
            }
        }
    }
    let px = (size.x * size.y) as usize;
    let mut truths: BTreeMap<(usize, u64), Vec<f32>> = BTreeMap::new();
    let mut errors: Vec<(Stats, Option<Stats>)> = Vec::new();
    for (e, entry) in list.iter().enumerate() {
        let (mut ao, mut vis, mut conv, mut mask) = (vec![], vec![], vec![], vec![]);
        for (s, scene) in scenes.iter().enumerate() {
            let c = &measured[&(s, e)];
            let truth = truths
                .entry((s, entry.radius.to_bits()))
                .or_insert_with(|| {
                    eprintln!(
                        "ray tracing {} at {}x{} (radius {:.3}, {} rays)",
                        scene.name, size.x, size.y, entry.radius, args.rays
                    );
                    let params = TruthParams {
                        radius: entry.radius,
                        rays: args.rays,
                        ..TruthParams::default()
                    };
                    truth::render_truth(scene, size.to_array(), &params).visibility
                });
            // Sky: Bevy's reversed infinite depth is 0 there.
            let view_depth: Vec<f32> = c
                .depth
                .iter()
                .map(|&d| if d > 0.0 { 1.0 / d } else { f32::INFINITY })
                .collect();
            mask.extend(metrics::valid_mask(
                &view_depth,
                size.to_array(),
                args.border,
            ));
            ao.extend(c.ao.iter().map(|&v| v as f32 / 255.0));
            vis.extend_from_slice(truth);
            if let Some(preset) = &entry.preset {
                let settings = comparable(&preset.settings);
                let input = oracle::Input {
                    normals: Some(&c.normals),
                    normals_world_to_view: c.normals_world_to_view,
                    settings: &settings,
                    f16_normals: assao_model::bindings::slice_normals_in(
                        Stage::Compute,
                        NormalSource::Supplied,
                        preset.features,
                    ),
                    depth_precision: DepthPrecision::F32,
                    ..oracle::Input::new(&c.depth, c.viewport, c.clip_from_view, preset)
                };
                let plane = oracle::converged(&input, args.taps).map_err(|e| e.to_string())?;
                conv.extend(plane.data);
            }
        }
        assert_eq!(ao.len(), px * scenes.len());
        let vs_truth = metrics::compare(&ao, &vis, &mask).map_err(|e| e.to_string())?;
        let vs_conv = if conv.is_empty() {
            None
        } else {
            Some(metrics::compare(&ao, &conv, &mask).map_err(|e| e.to_string())?)
        };
        errors.push((vs_truth, vs_conv));
    }

    write_report(&args, &adapter, &scenes, &list, &times, &errors)?;
    // Side by side: every effect's AO (default settings) per scene, in the table's order.
    for (s, scene) in scenes.iter().enumerate() {
        let cols = 5u32;
        let rows = (list.len() as u32).div_ceil(cols);
        let (w, h) = (size.x, size.y);
        let mut grid = vec![255u8; (w * cols * h * rows) as usize];
        for e in 0..list.len() {
            let (gx, gy) = (e as u32 % cols, e as u32 / cols);
            let ao = &shown[&(s, e)];
            for y in 0..h {
                let at = ((gy * h + y) * w * cols + gx * w) as usize;
                grid[at..at + w as usize]
                    .copy_from_slice(&ao[(y * w) as usize..((y + 1) * w) as usize]);
            }
        }
        let file = args.out.join(format!("{}.png", scene.name));
        write_grey_png(&file, UVec2::new(w * cols, h * rows), &grid)?;
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

fn write_report(
    args: &Args,
    adapter: &str,
    scenes: &[Scene],
    list: &[Entry],
    times: &BTreeMap<(usize, usize), [Vec<f64>; 2]>,
    errors: &[(Stats, Option<Stats>)],
) -> Result<(), String> {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let threads = std::thread::available_parallelism().map_or(0, |n| n.get());
    let mut md = String::new();
    let _ = writeln!(md, "# ASSAO in Bevy against Bevy's SSAO\n");
    let command: Vec<String> = std::env::args().skip(1).collect();
    let _ = writeln!(
        md,
        "Measured by `cargo run --release --example compare -- {}` in `integrations/bevy` \
         (Bevy 0.19.1, wgpu 29). GPU: {adapter}. CPU: {cpu} ({threads} threads).\n",
        command.join(" ")
    );
    let _ = writeln!(
        md,
        "GPU time: each effect's span in Bevy's render diagnostics (timestamp queries), at \
         {}x{}, per scene, each frame waited for before the next; the median of two passes \
         of {} frames after {} warm-up frames, the effects timed in order and then in \
         reverse order (`pass 1` and `pass 2` in the CSV; the largest difference between \
         the passes' medians is {:.1} %). Bevy's span covers its depth preprocessing, AO and \
         denoise passes; ASSAO's covers the bundle's passes and the copy into Bevy's AO \
         texture.\n",
        args.size.x,
        args.size.y,
        args.frames,
        args.warmup,
        100.0
            * times
                .values()
                .map(|[a, b]| (median(a) - median(b)).abs() / median(a).min(median(b)))
                .fold(0.0, f64::max)
    );
    let _ = writeln!(
        md,
        "Error: RMSE at {}x{}, pixels not sky and at least {} px from the edge, pooled over \
         the scenes, of the AO the PBR shader read, against ray-traced visibility within the \
         effect's radius ({} rays per pixel; Bevy's SSAO radius is fixed at {BEVY_RADIUS} in \
         its shader, ASSAO's is the preset's) and, for ASSAO, against its converged estimator \
         on the same inputs ({} taps: sampling error only). ASSAO's errors are measured with \
         the settings that make it comparable with visibility (strength 1, power 1, clamp 1, \
         no fade), its timings with the preset's own.\n",
        args.error_size.x, args.error_size.y, args.border, args.rays, args.taps
    );
    let mut header = "| effect |".to_owned();
    let mut rule = "|---|".to_owned();
    for s in scenes {
        let _ = write!(header, " {} ms |", s.name);
        rule.push_str("---:|");
    }
    header.push_str(" RMSE vs ray-traced | RMSE vs converged |");
    rule.push_str("---:|---:|");
    let _ = writeln!(md, "{header}\n{rule}");
    let mut csv =
        "effect,scene,size,frames,median_ms,min_ms,max_ms,rmse_vs_truth,radius,rmse_vs_converged\n"
            .to_owned();
    for (e, entry) in list.iter().enumerate() {
        let mut row = format!("| {} |", entry.name);
        let (truth, conv) = &errors[e];
        for (s, scene) in scenes.iter().enumerate() {
            let [p1, p2] = &times[&(s, e)];
            let t: Vec<f64> = p1.iter().chain(p2).copied().collect();
            let _ = write!(row, " {:.3} |", median(&t));
            let (lo, hi) = t
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
            let _ = writeln!(
                csv,
                "{},{},{}x{},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{}",
                entry.name,
                scene.name,
                args.size.x,
                args.size.y,
                t.len(),
                median(&t),
                median(p1),
                median(p2),
                lo,
                hi,
                truth.rmse,
                entry.radius,
                conv.as_ref()
                    .map_or(String::new(), |c| format!("{:.5}", c.rmse))
            );
        }
        let _ = writeln!(
            row,
            " {:.4} | {} |",
            truth.rmse,
            conv.as_ref()
                .map_or("—".into(), |c| format!("{:.4}", c.rmse))
        );
        md.push_str(&row);
    }
    let _ = writeln!(
        md,
        "\nSide by side (`<scene>.png`, at {}x{}, default settings): row 1 Bevy SSAO low, \
         medium, high, ultra, ASSAO lowest; row 2 ASSAO low, medium, high, highest.",
        args.error_size.x, args.error_size.y
    );
    let write = |name: &str, text: &str| {
        let path = args.out.join(name);
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    };
    write("compare.md", &md)?;
    write("compare.csv", &csv)
}
