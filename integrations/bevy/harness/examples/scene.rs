//! Renders the toolkit's scenes in Bevy with ASSAO, headless, and writes for each the lit
//! image (`<scene>.lit.png`, Bevy's PBR lighting with the AO on its ambient light) and the AO
//! the plugin computed (`<scene>.ao.png`).
//!
//! `cargo run --release --example scene -- [--size WxH] [--preset NAME] [--out DIR] [--hdr]`

use assao_bevy::{Assao, AssaoPlugin};
use assao_bevy_harness::{
    bundle_dir, write_grey_png, write_rgba_png, Effect, Headless, Options, SCENES,
};
use assao_reference::scene::Scene;
use bevy::math::UVec2;
use std::path::PathBuf;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let mut size = UVec2::new(640, 360);
    let mut preset = "high".to_owned();
    let mut out = PathBuf::from("target/bevy-scenes");
    let mut hdr = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--size" => size = parse_size(&value()?)?,
            "--preset" => preset = value()?,
            "--out" => out = PathBuf::from(value()?),
            "--hdr" => hdr = true,
            _ => {
                return Err(format!(
                    "unknown argument `{a}` (--size WxH, --preset NAME, --out DIR, --hdr)"
                ))
            }
        }
    }
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    for name in SCENES {
        let scene =
            Scene::builtin_named(name).ok_or_else(|| format!("no built-in scene `{name}`"))?;
        let plugin = AssaoPlugin::from_dir(bundle_dir()).map_err(|e| e.to_string())?;
        if !plugin.bundle().presets().any(|p| p == preset) {
            return Err(format!(
                "preset `{preset}` is not in the bundle (it has {})",
                plugin.bundle().presets().collect::<Vec<_>>().join(", ")
            ));
        }
        let mut app = Headless::new(
            plugin,
            &scene,
            Effect::Assao(Assao::preset(preset.clone())),
            Options {
                size,
                hdr,
                timestamps: false,
                read_lit: true,
            },
        );
        let capture = app
            .capture(200)
            .ok_or_else(|| format!("{name}: the plugin produced no frame in 200 frames"))?;
        let lit = app
            .lit_after(2)
            .ok_or_else(|| format!("{name}: no lit image came back"))?;
        let lit_file = out.join(format!("{name}.lit.png"));
        let ao_file = out.join(format!("{name}.ao.png"));
        write_rgba_png(&lit_file, size, &lit)?;
        write_grey_png(&ao_file, size, &capture.ao)?;
        println!("{name}: {} and {}", lit_file.display(), ao_file.display());
    }
    Ok(())
}

fn parse_size(s: &str) -> Result<UVec2, String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("size `{s}`: expected WxH"))?;
    let side = |v: &str| v.parse::<u32>().ok().filter(|v| (1..=16384).contains(v));
    match (side(w), side(h)) {
        (Some(w), Some(h)) => Ok(UVec2::new(w, h)),
        _ => Err(format!("size `{s}`: each side must be 1..=16384")),
    }
}
