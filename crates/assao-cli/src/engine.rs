//! Where the AO is computed: the GPU through the runtime, or the CPU oracle (`--cpu`); and the
//! preset and setting options every rendering command shares.

use anyhow::{bail, Context as _, Result};
use assao_reference::oracle;
use assao_runtime::offline::{self, OfflineInput};
use assao_runtime::{gpu, Effect, Preset, Settings};
use std::path::Path;

/// `--preset` and `--set` of a rendering command.
#[derive(clap::Args, Clone, Debug)]
pub struct EffectArgs {
    /// A built-in preset (lowest, low, medium, high, highest) or a preset RON file.
    #[arg(long, default_value = "high")]
    pub preset: String,
    /// Override a setting of the preset: `--set radius=2 --set blur_pass_count=4`.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Run the CPU reference instead of the GPU.
    #[arg(long)]
    pub cpu: bool,
}

impl EffectArgs {
    pub fn preset(&self) -> Result<Preset> {
        load_preset(&self.preset)
    }

    /// The preset's settings with the `--set` overrides, validated.
    pub fn settings(&self, preset: &Preset) -> Result<Settings> {
        let mut settings = preset.settings;
        for item in &self.set {
            let Some((name, value)) = item.split_once('=') else {
                bail!("--set {item}: expected NAME=VALUE");
            };
            let name = name.trim();
            let value: f64 = value
                .trim()
                .parse()
                .with_context(|| format!("--set {item}: `{}` is not a number", value.trim()))?;
            if !settings.set(name, value) {
                let names: Vec<_> = Settings::TABLE.iter().map(|s| s.name).collect();
                bail!(
                    "--set {item}: unknown setting `{name}`; settings are {}",
                    names.join(", ")
                );
            }
        }
        settings.validate().context("--set")?;
        Ok(settings)
    }
}

pub fn load_preset(name: &str) -> Result<Preset> {
    if let Some(p) = Preset::builtin_named(name) {
        return Ok(p);
    }
    let path = Path::new(name);
    if path.is_file() {
        let source =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("preset");
        return Ok(Preset::parse(stem, &path.display().to_string(), &source)?);
    }
    bail!("--preset {name}: not a built-in preset (lowest, low, medium, high, highest) nor a file")
}

/// The GPU (with an effect kept across frames) or the CPU oracle.
pub enum Engine {
    Gpu {
        device: wgpu::Device,
        queue: wgpu::Queue,
        effect: Box<Effect>,
    },
    Cpu,
}

impl Engine {
    pub fn new(cpu: bool) -> Result<Engine> {
        if cpu {
            eprintln!("computing on the CPU reference");
            return Ok(Engine::Cpu);
        }
        let (adapter, device, queue) = gpu::request_device()?;
        eprintln!("GPU: {}", gpu::summary(&adapter));
        let effect = Box::new(offline::effect(&device, &queue)?);
        Ok(Engine::Gpu {
            device,
            queue,
            effect,
        })
    }

    /// The AO of one frame, one byte per pixel.
    pub fn ao(
        &mut self,
        input: &OfflineInput,
        preset: &Preset,
        settings: &Settings,
    ) -> Result<Vec<u8>> {
        match self {
            Engine::Gpu {
                device,
                queue,
                effect,
            } => Ok(offline::run(
                device, queue, effect, input, preset, settings,
            )?),
            Engine::Cpu => {
                let matrix = input
                    .normals_world_to_view
                    .unwrap_or(glam::Mat3::IDENTITY)
                    .to_cols_array_2d();
                let projection = input
                    .clip_depth
                    .zero_to_one(input.projection.to_cols_array_2d());
                let out = oracle::run(&oracle::Input {
                    depth: input.depth,
                    depth_size: input.size,
                    viewport: input.size,
                    normals: input.normals,
                    normals_unpack: input.normals_unpack,
                    normals_world_to_view: matrix,
                    projection,
                    scissor: input.scissor,
                    preset,
                    settings,
                    depth_precision: assao_runtime::DepthPrecision::F32,
                    f16_rounding: Default::default(),
                    // As the GPU engine's compute effect stores them.
                    f16_normals: assao_model::bindings::slice_normals_in(
                        assao_model::Stage::Compute,
                        assao_model::NormalSource::Supplied,
                        preset.features,
                    ),
                })?;
                Ok(out.output.data)
            }
        }
    }
}
