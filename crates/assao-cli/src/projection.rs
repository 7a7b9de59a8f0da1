//! `--fov-y/--near/--far/--handedness/--reversed-z` or `--matrix`: the projection of a user's
//! depth buffer.

use anyhow::{bail, Context as _, Result};
use assao_runtime::ClipDepth;
use glam::camera::{lh, rh};
use glam::Mat4;

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Handedness {
    /// View space +z forward (D3D style).
    Lh,
    /// View space −z forward (OpenGL / Vulkan / glTF style).
    Rh,
}

#[derive(clap::Args, Clone, Debug)]
pub struct ProjectionArgs {
    /// Vertical field of view in degrees (builds a perspective matrix with --near, --far).
    #[arg(long, value_name = "DEGREES")]
    pub fov_y: Option<f32>,
    /// Near plane distance.
    #[arg(long)]
    pub near: Option<f32>,
    /// Far plane distance; omit for an infinite far plane.
    #[arg(long)]
    pub far: Option<f32>,
    #[arg(long, value_enum, default_value = "lh")]
    pub handedness: Handedness,
    /// Reversed Z: near maps to 1, far to 0.
    #[arg(long)]
    pub reversed_z: bool,
    /// The 16 elements of the projection matrix, row by row (clip = M × view), separated by
    /// commas, instead of --fov-y/--near/--far.
    #[arg(long, conflicts_with_all = ["fov_y", "near", "far", "reversed_z"])]
    pub matrix: Option<String>,
    /// The depth was produced with OpenGL's [−1, 1] clip depth (stored as 0.5 z/w + 0.5).
    #[arg(long)]
    pub gl: bool,
}

impl ProjectionArgs {
    pub fn build(&self, size: [u32; 2]) -> Result<(Mat4, ClipDepth)> {
        let clip = if self.gl {
            ClipDepth::NegativeOneToOne
        } else {
            ClipDepth::ZeroToOne
        };
        if let Some(text) = &self.matrix {
            let values: Vec<f32> = text
                .split(',')
                .map(|v| v.trim().parse::<f32>())
                .collect::<Result<_, _>>()
                .with_context(|| format!("--matrix {text}: expected 16 comma-separated numbers"))?;
            let Ok(rows) = <[f32; 16]>::try_from(values.as_slice()) else {
                bail!("--matrix: expected 16 numbers, got {}", values.len());
            };
            let m = Mat4::from_cols_array(&rows).transpose();
            return checked(m, clip, "--matrix");
        }
        let (Some(fov), Some(near)) = (self.fov_y, self.near) else {
            bail!("give the projection: --fov-y and --near (and --far), or --matrix");
        };
        if !(fov > 0.0 && fov < 180.0) {
            bail!("--fov-y {fov}: must be in (0, 180) degrees");
        }
        if !(near > 0.0 && near.is_finite()) {
            bail!("--near {near}: must be positive");
        }
        if let Some(far) = self.far {
            if !(far > near && far.is_finite()) {
                bail!("--far {far}: must be finite and greater than --near {near}");
            }
        }
        let fov = fov.to_radians();
        let aspect = size[0] as f32 / size[1] as f32;
        let lh = self.handedness == Handedness::Lh;
        let m = match (self.gl, self.far, self.reversed_z) {
            (true, _, true) => bail!("--gl with --reversed-z: give the matrix with --matrix"),
            (true, Some(far), false) if lh => lh::proj::opengl::perspective(fov, aspect, near, far),
            (true, Some(far), false) => rh::proj::opengl::perspective(fov, aspect, near, far),
            (true, None, false) => bail!("--gl needs --far (or --matrix)"),
            // A reversed finite projection is the standard one with near and far swapped.
            (false, Some(far), reversed) => {
                let (n, f) = if reversed { (far, near) } else { (near, far) };
                if lh {
                    lh::proj::directx::perspective(fov, aspect, n, f)
                } else {
                    rh::proj::directx::perspective(fov, aspect, n, f)
                }
            }
            (false, None, false) if lh => {
                lh::proj::directx::perspective_infinite(fov, aspect, near)
            }
            (false, None, false) => rh::proj::directx::perspective_infinite(fov, aspect, near),
            (false, None, true) if lh => {
                lh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
            (false, None, true) => {
                rh::proj::directx::perspective_infinite_reverse(fov, aspect, near)
            }
        };
        checked(m, clip, "--fov-y/--near/--far")
    }
}

/// `m` if the effect accepts it as a projection, else an error naming the options `what`.
fn checked(m: Mat4, clip: ClipDepth, what: &str) -> Result<(Mat4, ClipDepth)> {
    assao_model::uniforms::Projection::from_columns_clip(m.to_cols_array_2d(), clip)
        .map_err(|e| anyhow::anyhow!("{what}: {e}"))?;
    Ok((m, clip))
}
