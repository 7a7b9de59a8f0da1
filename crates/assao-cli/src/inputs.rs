//! `assao inputs`: one frame of a scene as plain files a foreign host reads without this
//! toolkit (the web page, a port in another language): device depth, encoded normals, the
//! uniform buffer of every preset for each normal source, and the CPU oracle's AO of each, to
//! compare against. `frame.json` lists them.
//!
//! Files (all little-endian, row-major, top row first):
//! - `depth.f32`: W×H f32 device depth;
//! - `normals.rgba8`: W×H RGBA8 view-space normals, `n × 0.5 + 0.5` (decode with the
//!   constants' unpack terms, 2 and −1), A = 255;
//! - `constants/<preset>.<normals>.bin`: the uniform buffer (f32 depths, the manifest's
//!   `constants` layout);
//! - `oracle/<preset>.<normals>.<stage>.u8`: W×H bytes, the oracle's AO for that stage (the
//!   compute stage stores supplied normals as f16 where normal edges read them; the fragment
//!   stage decodes them in every pass).

use crate::output;
use crate::render::{load_scene, parse_size, SceneArgs};
use anyhow::{Context as _, Result};
use assao_model::bindings::slice_normals_in;
use assao_model::uniforms::{pack_constants, FrameInputs, Projection};
use assao_model::{DepthPrecision, NormalSource, Stage};
use assao_reference::oracle;
use assao_reference::scene::Handedness;
use assao_runtime::Preset;
use serde::Serialize;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct InputsArgs {
    /// A built-in scene name or a scene RON file.
    #[arg(long)]
    pub scene: String,
    #[arg(long, default_value = "160x90", value_name = "WxH")]
    pub size: String,
    #[command(flatten)]
    pub scene_args: SceneArgs,
    /// The directory to write (created if missing; its files replaced one by one).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Serialize)]
struct FrameFile {
    scene: String,
    width: u32,
    height: u32,
    /// Right-handed view space (the normals' z was flipped to ASSAO's view space by the
    /// constants' world-to-view matrix).
    right_handed: bool,
    reversed_z: bool,
    infinite_far: bool,
    /// Column-major 4×4, clip = P · view, clip depth in [0, 1].
    projection: [f32; 16],
    depth: &'static str,
    normals: &'static str,
    presets: Vec<PresetFiles>,
}

#[derive(Serialize)]
struct PresetFiles {
    name: String,
    blur_pass_count: u32,
    supplied: SourceFiles,
    reconstructed: SourceFiles,
}

#[derive(Serialize)]
struct SourceFiles {
    constants: String,
    oracle_compute: String,
    oracle_fragment: String,
}

fn bytes_of(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|f| f.to_le_bytes()).collect()
}

pub fn inputs(args: InputsArgs) -> Result<()> {
    let size = parse_size("--size", &args.size)?;
    crate::memory::check(
        "--size",
        size,
        crate::memory::INPUTS_BYTES_PER_PX,
        0,
        crate::memory::available(),
    )?;
    let scene = load_scene(&args.scene)?;
    let conv = args.scene_args.convention();
    let render = scene.render(size, conv);
    let rh = conv.handedness == Handedness::Right;
    let normals = render.engine_normals();
    let (bytes, encoded, matrix) = (&normals.bytes, &normals.encoded, normals.world_to_view);
    let projection = render.projection.to_cols_array_2d();
    let dir = &args.out;
    std::fs::create_dir_all(dir.join("constants"))
        .and_then(|()| std::fs::create_dir_all(dir.join("oracle")))
        .with_context(|| format!("creating {}", dir.display()))?;
    output::write_bytes(&dir.join("depth.f32"), bytes_of(&render.device_depth))?;
    let rgba: Vec<u8> = bytes.iter().flat_map(|b| [b[0], b[1], b[2], 255]).collect();
    output::write_bytes(&dir.join("normals.rgba8"), rgba)?;

    let mut presets = Vec::new();
    for preset in Preset::builtin() {
        let mut files = Vec::new();
        for normals in [NormalSource::Supplied, NormalSource::Reconstructed] {
            let stem = format!("{}.{normals}", preset.name);
            let constants = pack_constants(
                &preset,
                &preset.settings,
                &FrameInputs {
                    viewport: size,
                    scissor: None,
                    projection: Projection::from_columns(projection)?,
                    normals,
                    normals_unpack: [2.0, -1.0],
                    normals_world_to_view: matrix,
                    depth: DepthPrecision::F32,
                },
            )?;
            let constants_file = format!("constants/{stem}.bin");
            output::write_bytes(&dir.join(&constants_file), constants)?;
            let mut oracle_files = Vec::new();
            for stage in [Stage::Compute, Stage::Fragment] {
                let out = oracle::run(&oracle::Input {
                    normals: (normals == NormalSource::Supplied).then_some(encoded.as_slice()),
                    normals_world_to_view: matrix,
                    f16_normals: slice_normals_in(stage, NormalSource::Supplied, preset.features),
                    ..oracle::Input::new(&render.device_depth, size, projection, &preset)
                })?;
                let file = format!("oracle/{stem}.{stage}.u8");
                output::write_bytes(&dir.join(&file), &out.output.data)?;
                oracle_files.push(file);
            }
            let [oracle_compute, oracle_fragment]: [String; 2] =
                oracle_files.try_into().expect("two stages");
            files.push(SourceFiles {
                constants: constants_file,
                oracle_compute,
                oracle_fragment,
            });
        }
        let [supplied, reconstructed]: [SourceFiles; 2] =
            files.try_into().ok().expect("two normal sources");
        presets.push(PresetFiles {
            name: preset.name.clone(),
            blur_pass_count: preset.settings.blur_pass_count,
            supplied,
            reconstructed,
        });
    }
    let frame = FrameFile {
        scene: scene.name.clone(),
        width: size[0],
        height: size[1],
        right_handed: rh,
        reversed_z: args.scene_args.reversed_z,
        infinite_far: args.scene_args.infinite,
        projection: render.projection.to_cols_array(),
        depth: "depth.f32",
        normals: "normals.rgba8",
        presets,
    };
    let text = serde_json::to_string_pretty(&frame).context("frame.json")?;
    output::write_bytes(&dir.join("frame.json"), format!("{text}\n"))?;
    println!(
        "wrote {} ({} x {} {}, {} presets x 2 normal sources)",
        dir.display(),
        size[0],
        size[1],
        scene.name,
        frame.presets.len()
    );
    Ok(())
}
