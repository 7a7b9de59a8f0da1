//! Where the AO is computed: the GPU through the runtime, or the CPU oracle (`--cpu`); and the
//! preset and setting options every rendering command shares.

use crate::memory;
use anyhow::{bail, Context as _, Result};
use assao_model::settings::SetError;
use assao_model::{NormalSource, PassKey, Stage};
use assao_reference::oracle;
use assao_runtime::offline::{self, OfflineInput};
use assao_runtime::{
    gpu, shaders, DepthPrecision, Effect, EffectDesc, Preset, Settings, ShaderSource,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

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
            match settings.set(name, value) {
                Ok(()) => {}
                Err(SetError::Unknown(_)) => {
                    let names: Vec<_> = Settings::TABLE.iter().map(|s| s.name).collect();
                    bail!(
                        "--set {item}: unknown setting `{name}`; settings are {}",
                        names.join(", ")
                    );
                }
                Err(SetError::Value(e)) => bail!("--set {item}: {e}"),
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
        let source = assao_compiler::files::read_text_file(path)
            .with_context(|| format!("reading {}", path.display()))?;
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
        /// Where `effect`'s modules come from.
        shaders: ShaderSource,
        /// The passes `shaders` was chosen for, so that a run of frames with one preset
        /// renders and validates a custom preset's modules once, not per frame.
        keys: Vec<PassKey>,
        /// The adapter's memory is host memory (a CPU adapter such as lavapipe).
        on_cpu: bool,
    },
    Cpu,
}

/// The passes a preset needs on the GPU engine: compute stage, f32 depths, either normal
/// source.
fn pass_keys_for(preset: &Preset) -> Result<Vec<PassKey>> {
    let mut keys = Vec::new();
    for normals in [NormalSource::Supplied, NormalSource::Reconstructed] {
        let permutation = preset.try_permutation(normals, DepthPrecision::F32)?;
        keys.extend(permutation.pass_keys(Stage::Compute));
    }
    Ok(keys)
}

/// The modules for `keys`: the embedded ones where they cover them (the built-in presets),
/// else every module rendered from the built-in templates and validated by naga, so that a
/// custom preset runs without a bundle.
pub(crate) fn shaders_for(keys: &[PassKey]) -> Result<ShaderSource> {
    if keys
        .iter()
        .all(|k| shaders::embedded_wgsl(&k.slug()).is_some())
    {
        return Ok(ShaderSource::Embedded);
    }
    let templates = assao_compiler::TemplateSet::embedded()?;
    let mut modules = BTreeMap::new();
    for key in keys {
        let rendered = assao_compiler::render(&templates, key)?;
        assao_compiler::parse_and_validate(key, &rendered)?;
        modules.insert(key.slug(), rendered.text);
    }
    Ok(ShaderSource::Modules(Arc::new(modules)))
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
            shaders: ShaderSource::Embedded,
            keys: Vec::new(),
            on_cpu: memory::device_memory_is_host(&adapter),
        })
    }

    /// Refuses a frame of `size` (the value of `option`) that would not fit in the host's
    /// available memory on this engine, with `extra` bytes held beside it (a sheet's tiles).
    pub fn check_memory(&self, option: &str, size: [u32; 2], extra: u64) -> Result<()> {
        let per_px = match self {
            Engine::Cpu => memory::CPU_ORACLE_BYTES_PER_PX,
            Engine::Gpu { on_cpu: true, .. } => memory::CPU_ADAPTER_BYTES_PER_PX,
            Engine::Gpu { .. } => memory::GPU_HOST_BYTES_PER_PX,
        };
        memory::check(option, size, per_px, extra, memory::available())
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
                shaders,
                keys,
                ..
            } => {
                let wanted_keys = pass_keys_for(preset)?;
                if *keys != wanted_keys {
                    let wanted = shaders_for(&wanted_keys)?;
                    if *shaders != wanted {
                        let desc = EffectDesc {
                            shaders: wanted.clone(),
                            ..Default::default()
                        };
                        **effect = Effect::new(device, queue, desc)?;
                        *shaders = wanted;
                    }
                    *keys = wanted_keys;
                }
                Ok(offline::run(
                    device, queue, effect, input, preset, settings,
                )?)
            }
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
