//! ASSAO in Bevy 0.19, run from a bundle.
//!
//! The plugin does not link the toolkit's wgpu runtime: it reads a bundle made by
//! `assao build --manifest integrations/bevy/bevy.ron` through the typed manifest reader
//! (`assao-manifest`, which pulls in neither wgpu nor naga) and runs the bundle's WGSL compute
//! modules through Bevy's renderer: shader assets, the pipeline cache, bind groups made from
//! the manifest's reflection, and a system in Bevy's `Core3d` schedule. Objects, formats, MIP
//! counts, layers, initial contents, pass order, bindings and dispatch sizes all come from the
//! manifest; the uniform buffer is packed by `assao-model` into the manifest's layout.
//!
//! ```no_run
//! use assao_bevy::{Assao, AssaoPlugin};
//! use bevy::prelude::*;
//!
//! let plugin = AssaoPlugin::from_dir("assets/assao").expect("a bundle made for Bevy");
//! App::new()
//!     .add_plugins((DefaultPlugins, plugin))
//!     .add_systems(Startup, |mut commands: Commands| {
//!         commands.spawn((Camera3d::default(), Msaa::Off, Assao::preset("high")));
//!     })
//!     .run();
//! ```
//!
//! # Where the AO goes
//!
//! Bevy's PBR shader reads screen-space AO from one texture: binding 17 of the mesh view bind
//! group, `screen_space_ambient_occlusion_texture`, bound when the view has
//! `ScreenSpaceAmbientOcclusionResources` and compiled in (`SCREEN_SPACE_AMBIENT_OCCLUSION`)
//! when the view has `ScreenSpaceAmbientOcclusion`. It takes the minimum of that value (after
//! Bevy's multibounce) and the material's occlusion as the diffuse occlusion of *indirect*
//! light (ambient, environment maps, irradiance volumes), and derives specular occlusion from
//! it; direct lights are not occluded. This plugin uses exactly that input:
//!
//! 1. Its extract system gives each camera's render-world view a
//!    `ScreenSpaceAmbientOcclusion` (so meshes are specialised with SSAO, and Bevy's
//!    `prepare_ssao_textures` allocates the AO texture, once per size, from the texture cache).
//! 2. Its prepare system removes the view's `SsaoPipelineId`, so Bevy's own SSAO passes skip
//!    that view (their system's `ViewQuery` no longer matches).
//! 3. Its render system runs after the prepass and before the main pass: the bundle's frame,
//!    then a copy of the AO (`output`, rgba8unorm) into
//!    `ScreenSpaceAmbientOcclusionResources::screen_space_ambient_occlusion_texture`
//!    (r16float or r32float, Bevy's choice).
//!
//! What breaks if Bevy changes it: a renamed or private `screen_space_ambient_occlusion_texture`
//! field, or `SsaoPipelineId`, stops the build (not silently); a different AO texture format
//! is followed (the copy is made per format); if Bevy's SSAO system stopped requiring
//! `SsaoPipelineId`, its passes would run too and overwrite this plugin's AO — the in-engine
//! test (`tests/oracle.rs`) compares the texture the PBR shader reads with the CPU oracle and
//! would fail. Bevy's SSAO preparation still runs for the view (its intermediate textures are
//! allocated once, and it makes four bind groups and a 4-byte buffer per frame); this
//! plugin's own systems create no GPU object per frame after warm-up: a view's textures,
//! views, bind groups and pipelines are made when its size, permutation or one of Bevy's
//! textures changes ([`Capture::view_builds`] counts), and a steady frame only packs the
//! uniform buffer into a kept vector and writes it.
//!
//! Where that input cannot be reached (another renderer, a custom material without PBR
//! lighting), multiply the lit image by the AO as the original article does: add
//! [`AssaoDebugView::Multiply`] to the camera, which multiplies the main pass's colour by the
//! AO (a fallback that also darkens direct light).
//!
//! # Requirements
//!
//! A `Camera3d` with `Msaa::Off` (as Bevy's SSAO requires); `Assao` adds the depth and normal
//! prepasses. HDR and non-HDR cameras both work. The camera's viewport must cover its whole
//! target (the prepass textures are read from texel (0, 0)). A bad preset name, setting or a
//! bundle without the permutation is reported once through `bevy::log::error!` and leaves
//! that camera without AO; it never panics.

mod bundle;
mod capture;
mod debug_view;
mod objects;
mod render;

pub use assao_manifest::{DepthPrecision, NormalSource, Settings};
pub use bundle::{Bundle, BundleError};
pub use capture::{AssaoCapture, AssaoCaptures, Capture};
pub use debug_view::AssaoDebugView;

use bevy::core_pipeline::prepass::{DepthPrepass, NormalPrepass};
use bevy::prelude::*;
use bevy::render::sync_component::{SyncComponent, SyncComponentPlugin};
use std::sync::Arc;

/// ASSAO on a 3D camera: the preset (a name of the bundle's), the settings (the preset's own
/// when `None`) and which permutation to run.
#[derive(Component, Clone, Debug, PartialEq)]
#[require(DepthPrepass, NormalPrepass)]
pub struct Assao {
    pub preset: String,
    /// Overrides the preset's settings; checked against every setting's range each frame.
    pub settings: Option<Settings>,
    /// Bevy's normal prepass (`Supplied`, the default) or normals reconstructed from depth
    /// (which needs a bundle built with `normals: Both(..)`; `bevy.ron`'s has supplied only).
    pub normals: NormalSource,
    /// Precision of the deinterleaved depths (`F16` needs r16float storage and the bundle's
    /// f16 permutations).
    pub depth_precision: DepthPrecision,
}

impl Assao {
    /// `preset` with its own settings, Bevy's prepass normals and f32 depths.
    pub fn preset(preset: impl Into<String>) -> Assao {
        Assao {
            preset: preset.into(),
            settings: None,
            normals: NormalSource::Supplied,
            depth_precision: DepthPrecision::F32,
        }
    }
}

impl Default for Assao {
    /// The High preset (Bevy's SSAO also defaults to High).
    fn default() -> Assao {
        Assao::preset("high")
    }
}

impl SyncComponent for Assao {
    type Target = (
        render::ExtractedAssao,
        bevy::pbr::ScreenSpaceAmbientOcclusion,
        render::ViewState,
    );
}

/// Runs ASSAO from a bundle on every camera with [`Assao`].
pub struct AssaoPlugin {
    bundle: Arc<Bundle>,
}

impl AssaoPlugin {
    /// The plugin for the bundle in `dir`; the error says why the bundle cannot drive Bevy.
    pub fn from_dir(dir: impl AsRef<std::path::Path>) -> Result<AssaoPlugin, BundleError> {
        Ok(AssaoPlugin::new(Bundle::load(dir)?))
    }

    pub fn new(bundle: Bundle) -> AssaoPlugin {
        AssaoPlugin {
            bundle: Arc::new(bundle),
        }
    }

    /// The bundle it runs.
    pub fn bundle(&self) -> &Bundle {
        &self.bundle
    }
}

impl Plugin for AssaoPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(SyncComponentPlugin::<Assao>::default());
        capture::build(app);
        debug_view::build(app);
    }

    fn finish(&self, app: &mut App) {
        render::finish(app, self.bundle.clone());
        capture::finish(app);
        debug_view::finish(app);
    }
}
