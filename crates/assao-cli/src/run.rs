//! `assao run`: ASSAO on a user's own depth (and normal) buffers.

use crate::engine::{EffectArgs, Engine};
use crate::images;
use crate::projection::ProjectionArgs;
use anyhow::{bail, Context as _, Result};
use assao_runtime::offline::OfflineInput;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Depth buffer: EXR (channel R, Y, Z or D, or its only channel; raw device depth, any sample type) or 16-bit greyscale PNG (/65535).
    #[arg(long)]
    pub depth: PathBuf,
    /// View-space normals: EXR or PNG RGB, decoded as value × MUL + ADD (see --normals-unpack).
    /// Without it normals are reconstructed from depth.
    #[arg(long)]
    pub normals: Option<PathBuf>,
    /// MUL,ADD of the normal decoding.
    #[arg(long, default_value = "2,-1", value_name = "MUL,ADD")]
    pub normals_unpack: String,
    /// The normals are right-handed (z out of the screen): flip z.
    #[arg(long)]
    pub normals_rh: bool,
    #[command(flatten)]
    pub projection: ProjectionArgs,
    /// Full-resolution scissor LEFT,TOP,RIGHT,BOTTOM (exclusive); AO is computed inside only.
    #[arg(long, value_name = "L,T,R,B")]
    pub scissor: Option<String>,
    #[command(flatten)]
    pub effect: EffectArgs,
    /// Output image: .png (8-bit grey) or .exr.
    #[arg(long)]
    pub out: PathBuf,
}

/// `N` comma-separated values of option `what` (`kind` names them in errors).
fn numbers<T: std::str::FromStr, const N: usize>(
    what: &str,
    text: &str,
    kind: &str,
) -> Result<[T; N]> {
    let values: Vec<T> = text
        .split(',')
        .map(|v| v.trim().parse::<T>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("{what} {text}: expected {N} comma-separated {kind}"))?;
    values
        .try_into()
        .map_err(|v: Vec<T>| anyhow::anyhow!("{what} {text}: expected {N} {kind}, got {}", v.len()))
}

pub fn run(args: RunArgs) -> Result<()> {
    images::check_output(&args.out)?;
    let preset = args.effect.preset()?;
    let settings = args.effect.settings(&preset)?;
    // The options first: a mistake in one is reported before the images are decoded.
    let unpack: [f32; 2] = numbers("--normals-unpack", &args.normals_unpack, "numbers")?;
    if unpack.iter().any(|v| !v.is_finite()) {
        bail!(
            "--normals-unpack {}: both numbers must be finite",
            args.normals_unpack
        );
    }
    if unpack[0] == 0.0 {
        // As an engine manifest's `normals.encoding.mul`.
        bail!(
            "--normals-unpack {}: MUL 0 would decode every normal to the same vector",
            args.normals_unpack
        );
    }
    let scissor = match &args.scissor {
        // The effect checks the order (spec §2.2).
        Some(s) => Some(numbers(
            "--scissor",
            s,
            "whole numbers of pixels (0 or more)",
        )?),
        None => None,
    };
    assao_model::uniforms::check_scissor(scissor)
        .with_context(|| format!("--scissor {}", args.scissor.as_deref().unwrap_or("")))?;
    let (depth, size) = images::load_depth(&args.depth)?;
    assao_model::uniforms::check_viewport(size).with_context(|| {
        format!(
            "{}: the depth is {}x{}",
            args.depth.display(),
            size[0],
            size[1]
        )
    })?;
    let normals = match &args.normals {
        Some(path) => {
            let (n, nsize) = images::load_normals(path)?;
            if nsize != size {
                bail!(
                    "{}: normals are {}x{} but the depth is {}x{}",
                    path.display(),
                    nsize[0],
                    nsize[1],
                    size[0],
                    size[1]
                );
            }
            Some(n)
        }
        None => None,
    };
    let (projection, clip_depth) = args.projection.build(size)?;
    let input = OfflineInput {
        depth: &depth,
        size,
        normals: normals.as_deref(),
        normals_unpack: unpack,
        normals_world_to_view: args
            .normals_rh
            .then(|| glam::Mat3::from_diagonal(glam::Vec3::new(1.0, 1.0, -1.0))),
        projection,
        clip_depth,
        scissor,
    };
    let mut engine = Engine::new(args.effect.cpu)?;
    engine.check_memory(&args.depth.display().to_string(), size, 0)?;
    let ao = engine.ao(&input, &preset, &settings)?;
    images::save_grey(&args.out, size, &ao)?;
    println!(
        "wrote {} ({}x{}, preset {})",
        args.out.display(),
        size[0],
        size[1],
        preset.name
    );
    Ok(())
}
