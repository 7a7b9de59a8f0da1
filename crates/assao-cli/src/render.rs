//! `assao render` (one scene) and `assao sheet` (every built-in scene × every built-in preset).

use crate::engine::{EffectArgs, Engine};
use crate::images;
use anyhow::{bail, Context as _, Result};
use assao_reference::scene::{DepthConvention, FarPlane, Handedness, Render, Scene, ZRange};
use assao_runtime::offline::OfflineInput;
use assao_runtime::Preset;
use std::path::{Path, PathBuf};

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalsChoice {
    /// The scene's exact normals, given to the effect (the deferred-renderer path).
    Supplied,
    /// Reconstructed from depth by the effect.
    Reconstructed,
}

/// Options shared by `render` and `sheet`: how the scene is rasterised.
#[derive(clap::Args, Clone, Debug)]
pub struct SceneArgs {
    #[arg(long, value_enum, default_value = "supplied")]
    pub normals: NormalsChoice,
    /// Right-handed view space and projection.
    #[arg(long)]
    pub rh: bool,
    /// Reversed Z depth.
    #[arg(long)]
    pub reversed_z: bool,
    /// Infinite far plane.
    #[arg(long)]
    pub infinite: bool,
}

impl SceneArgs {
    pub fn convention(&self) -> DepthConvention {
        DepthConvention {
            handedness: if self.rh {
                Handedness::Right
            } else {
                Handedness::Left
            },
            z: if self.reversed_z {
                ZRange::Reversed
            } else {
                ZRange::Standard
            },
            far: if self.infinite {
                FarPlane::Infinite
            } else {
                FarPlane::Finite
            },
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// A built-in scene name or a scene RON file.
    #[arg(long)]
    pub scene: String,
    #[arg(long, default_value = "640x360", value_name = "WxH")]
    pub size: String,
    #[command(flatten)]
    pub scene_args: SceneArgs,
    #[command(flatten)]
    pub effect: EffectArgs,
    /// Output image: .png (8-bit grey) or .exr.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct SheetArgs {
    /// Size of one tile.
    #[arg(long, default_value = "256x144", value_name = "WxH")]
    pub size: String,
    #[command(flatten)]
    pub scene_args: SceneArgs,
    /// Override a setting of every preset: `--set radius=2`.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Run the CPU reference instead of the GPU.
    #[arg(long)]
    pub cpu: bool,
    #[arg(long, default_value = "contact-sheet.png")]
    pub out: PathBuf,
}

/// `WxH` of the option `option` (named in the error), a viewport the effect supports
/// (`check_viewport`: 1..=`MAX_VIEWPORT` a side).
pub fn parse_size(option: &str, text: &str) -> Result<[u32; 2]> {
    use assao_model::uniforms::MAX_VIEWPORT;
    let parsed = text
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some([w.trim().parse().ok()?, h.trim().parse().ok()?]));
    match parsed {
        Some(size) if assao_model::uniforms::check_viewport(size).is_ok() => Ok(size),
        _ => bail!(
            "{option} {text}: expected WxH with each side in 1..={MAX_VIEWPORT}, e.g. 640x360"
        ),
    }
}

pub fn load_scene(name: &str) -> Result<Scene> {
    let path = Path::new(name);
    if path.is_file() {
        let source = assao_compiler::files::read_text_file(path)
            .with_context(|| format!("reading {}", path.display()))?;
        return Ok(Scene::parse(&path.display().to_string(), &source)?);
    }
    Scene::builtin_named(name).with_context(|| {
        let names: Vec<String> = Scene::builtin().into_iter().map(|s| s.name).collect();
        let what = if path.exists() {
            "not a regular file"
        } else {
            "no such file"
        };
        format!(
            "--scene {name}: {what} and not a built-in scene ({})",
            names.join(", ")
        )
    })
}

/// Encoded (n × 0.5 + 0.5) normals of a render, for the supplied-normals path.
pub fn encoded(render: &Render) -> Vec<[f32; 3]> {
    render
        .normals_view
        .iter()
        .map(|n| n.map(|c| c * 0.5 + 0.5))
        .collect()
}

fn ao_of(
    engine: &mut Engine,
    render: &Render,
    args: &SceneArgs,
    preset: &Preset,
    settings: &assao_runtime::Settings,
) -> Result<Vec<u8>> {
    let normals = (args.normals == NormalsChoice::Supplied).then(|| encoded(render));
    engine.ao(&scene_input(render, normals.as_deref()), preset, settings)
}

/// The frame of a scene render: its depth and projection, the given encoded normals (decoded
/// with the default 2, −1) or `None` to reconstruct them, the whole viewport.
pub fn scene_input<'a>(render: &'a Render, normals: Option<&'a [[f32; 3]]>) -> OfflineInput<'a> {
    OfflineInput {
        depth: &render.device_depth,
        size: render.size,
        normals,
        normals_unpack: [2.0, -1.0],
        normals_world_to_view: None,
        projection: render.projection,
        clip_depth: Default::default(),
        scissor: None,
    }
}

pub fn render(args: RenderArgs) -> Result<()> {
    let size = parse_size("--size", &args.size)?;
    images::check_output(&args.out)?;
    let scene = load_scene(&args.scene)?;
    let preset = args.effect.preset()?;
    let settings = args.effect.settings(&preset)?;
    let mut engine = Engine::new(args.effect.cpu)?;
    engine.check_memory("--size", size, 0)?;
    let frame = scene.render(size, args.scene_args.convention());
    let ao = ao_of(&mut engine, &frame, &args.scene_args, &preset, &settings)?;
    images::save_grey(&args.out, size, &ao)?;
    println!(
        "wrote {} (scene {}, preset {}, {}x{})",
        args.out.display(),
        scene.name,
        preset.name,
        size[0],
        size[1]
    );
    Ok(())
}

pub fn sheet(args: SheetArgs) -> Result<()> {
    let size = parse_size("--size", &args.size)?;
    images::check_output(&args.out)?;
    let presets = Preset::builtin();
    let scenes = Scene::builtin();
    // Before the GPU is opened: a grid too large fails at once.
    let grid = images::grid_size(size, presets.len() * scenes.len(), presets.len() as u32)?;
    let mut engine = Engine::new(args.cpu)?;
    // Beside each frame: the tiles so far (a byte a pixel) and the sheet they make.
    let tiles_bytes = 2 * u64::from(grid[0]) * u64::from(grid[1]);
    engine.check_memory("--size", size, tiles_bytes)?;
    let mut tiles = Vec::new();
    for scene in &scenes {
        let frame = scene.render(size, args.scene_args.convention());
        for preset in &presets {
            let effect = EffectArgs {
                preset: preset.name.clone(),
                set: args.set.clone(),
                cpu: args.cpu,
            };
            let settings = effect.settings(preset)?;
            tiles.push(ao_of(
                &mut engine,
                &frame,
                &args.scene_args,
                preset,
                &settings,
            )?);
        }
    }
    let (bytes, sheet) = images::grid(&tiles, size, presets.len() as u32)?;
    images::save_grey(&args.out, sheet, &bytes)?;
    let names: Vec<&str> = scenes.iter().map(|s| s.name.as_str()).collect();
    println!(
        "wrote {} ({}x{}): rows = scenes ({}), columns = presets (lowest .. highest)",
        args.out.display(),
        sheet[0],
        sheet[1],
        names.join(", ")
    );
    Ok(())
}
