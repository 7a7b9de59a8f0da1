//! A bundle as the plugin uses it: the typed manifest, checked against what Bevy hands over,
//! and the WGSL source of every compute module, read once when the plugin is made.

use assao_manifest::{DepthPrecision, Manifest, NormalSource, NormalsUse, Stage, Target};
use assao_model::{
    ClipRange, DepthFormat, DepthZ, FarPlane, Handedness, NormalEncoding, NormalSpace,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why a bundle cannot drive the plugin. Every message names the file and what it lacks.
#[derive(Debug, thiserror::Error)]
pub enum BundleError {
    #[error(transparent)]
    Manifest(#[from] assao_manifest::ManifestError),
    #[error("{file}: {message}")]
    Mismatch { file: String, message: String },
    #[error("{file}: cannot read module `{module}` ({path}): {error}")]
    Module {
        file: String,
        module: String,
        path: String,
        error: std::io::Error,
    },
}

/// What Bevy 0.19's 3D renderer hands over; a bundle's engine entry must say the same.
pub(crate) mod bevy_conventions {
    use super::*;
    /// `CORE_3D_DEPTH_FORMAT`.
    pub const DEPTH_FORMAT: DepthFormat = DepthFormat::Depth32Float;
    /// `Projection::Perspective`: right-handed, reversed Z, infinite far, clip depth [0, 1].
    pub const HANDEDNESS: Handedness = Handedness::Right;
    pub const Z: DepthZ = DepthZ::Reversed;
    pub const FAR: FarPlane = FarPlane::Infinite;
    pub const CLIP: ClipRange = ClipRange::ZeroToOne;
    /// The normal prepass (`NORMAL_PREPASS_FORMAT`, Rgb10a2Unorm) stores `n * 0.5 + 0.5` of the
    /// world-space normal.
    pub const NORMALS: NormalEncoding = NormalEncoding {
        mul: 2.0,
        add: -1.0,
        space: NormalSpace::World,
    };
}

/// One compute module: its WGSL and entry point.
pub(crate) struct ModuleSource {
    /// The bundle-relative path, which names the shader asset.
    pub path: String,
    pub source: String,
    pub entry_point: String,
}

/// A bundle the plugin can run.
pub struct Bundle {
    pub(crate) dir: PathBuf,
    pub(crate) manifest: Manifest,
    pub(crate) modules: BTreeMap<String, ModuleSource>,
    /// How supplied normals decode, from the engine entry.
    pub(crate) normals: NormalEncoding,
    pub(crate) handedness: Handedness,
}

impl Bundle {
    /// Reads and checks the bundle in `dir` (made by `assao build --manifest bevy.ron`).
    pub fn load(dir: impl AsRef<Path>) -> Result<Bundle, BundleError> {
        let dir = dir.as_ref().to_path_buf();
        let manifest = Manifest::read_dir(&dir)?;
        let file = dir.join(assao_manifest::MANIFEST).display().to_string();
        let mismatch = |message: String| BundleError::Mismatch {
            file: file.clone(),
            message,
        };
        let engine = manifest.engine.as_ref().ok_or_else(|| {
            mismatch(
                "the bundle has no engine entry, so it does not say which depth and normal \
                 conventions it was built for; build it with `assao build --manifest \
                 integrations/bevy/bevy.ron`"
                    .into(),
            )
        })?;
        use bevy_conventions as bevy;
        let d = engine.depth;
        let c = d.convention;
        if (d.format, c.handedness, c.z, c.far, c.clip)
            != (
                bevy::DEPTH_FORMAT,
                bevy::HANDEDNESS,
                bevy::Z,
                bevy::FAR,
                bevy::CLIP,
            )
        {
            return Err(mismatch(format!(
                "engine depth {:?}, {:?}-handed, {:?} Z, {:?} far, clip {:?}; Bevy's is {:?}, \
                 {:?}-handed, {:?} Z, {:?} far, clip {:?}",
                d.format,
                c.handedness,
                c.z,
                c.far,
                c.clip,
                bevy::DEPTH_FORMAT,
                bevy::HANDEDNESS,
                bevy::Z,
                bevy::FAR,
                bevy::CLIP
            )));
        }
        let normals = match engine.normals {
            NormalsUse::Supplied { encoding } | NormalsUse::Both { encoding } => encoding,
            NormalsUse::Reconstructed => bevy::NORMALS,
        };
        if normals != bevy::NORMALS {
            return Err(mismatch(format!(
                "engine normals decode as n = enc * {} + {} in {:?} space; Bevy's normal \
                 prepass needs n = enc * {} + {} in {:?} space",
                normals.mul,
                normals.add,
                normals.space,
                bevy::NORMALS.mul,
                bevy::NORMALS.add,
                bevy::NORMALS.space
            )));
        }

        let mut modules = BTreeMap::new();
        for m in manifest
            .modules
            .iter()
            .filter(|m| m.stage == Stage::Compute)
        {
            let (path, entry_points) = m
                .file(Target::Wgsl)
                .map_err(|why| mismatch(format!("module `{}` has no WGSL file: {why}", m.slug)))?;
            let entry_point = entry_points
                .first()
                .ok_or_else(|| mismatch(format!("module `{}` has no entry point", m.slug)))?
                .name
                .clone();
            let source =
                std::fs::read_to_string(dir.join(path)).map_err(|error| BundleError::Module {
                    file: file.clone(),
                    module: m.slug.clone(),
                    path: path.to_owned(),
                    error,
                })?;
            modules.insert(
                m.slug.clone(),
                ModuleSource {
                    path: path.to_owned(),
                    source,
                    entry_point,
                },
            );
        }
        if modules.is_empty() {
            return Err(mismatch(
                "the bundle has no compute modules (Bevy runs the compute path)".into(),
            ));
        }
        Ok(Bundle {
            dir,
            manifest,
            modules,
            normals,
            handedness: c.handedness,
        })
    }

    /// The typed manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The directory the bundle was read from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The names of the presets the bundle holds, in its order.
    pub fn presets(&self) -> impl Iterator<Item = &str> {
        self.manifest.presets.iter().map(|p| p.name.as_str())
    }

    /// Whether the bundle runs `preset` with `normals` and `depth`, and why not.
    pub fn check(
        &self,
        preset: &str,
        normals: NormalSource,
        depth: DepthPrecision,
        blur_pass_count: u32,
    ) -> Result<(), String> {
        let (_, frame) = self
            .manifest
            .frame(preset, normals, depth, Stage::Compute, blur_pass_count)
            .map_err(|what| {
                format!(
                    "the bundle has no {what} (its presets: {})",
                    self.presets().collect::<Vec<_>>().join(", ")
                )
            })?;
        for step in &frame.steps {
            if !self.modules.contains_key(&step.module) {
                return Err(format!("module `{}` is not in the bundle", step.module));
            }
        }
        Ok(())
    }
}
