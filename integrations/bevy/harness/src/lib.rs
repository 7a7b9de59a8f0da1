//! The toolkit's built-in scenes rebuilt from Bevy primitives, rendered headless (into an
//! image, no window) with assao-bevy or Bevy's own SSAO, and read back. Used by the `scene`
//! and `compare` examples and by the in-engine test.

use assao_bevy::{Assao, AssaoCapture, AssaoCaptures, AssaoPlugin, Capture};
use assao_reference::scene::{Primitive, Scene};
use bevy::camera::RenderTarget;
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::pbr::ScreenSpaceAmbientOcclusion;
use bevy::prelude::*;
use bevy::render::gpu_readback::{Readback, ReadbackComplete};
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::settings::{RenderCreation, WgpuFeatures, WgpuSettings};
use bevy::render::RenderPlugin;
use bevy::window::ExitCondition;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// The bundle this workspace's plugin runs: `assao build --manifest integrations/bevy/bevy.ron`,
/// kept in the repository (the main workspace's tests check it is up to date). The variable
/// `ASSAO_BEVY_BUNDLE` names another directory (a binary run away from its checkout).
pub fn bundle_dir() -> PathBuf {
    match std::env::var_os("ASSAO_BEVY_BUNDLE") {
        Some(dir) => PathBuf::from(dir),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../bundle"),
    }
}

/// The scenes the examples render (built-in scenes of the toolkit without sky or a surface
/// Bevy cannot draw as is).
pub const SCENES: [&str; 4] = ["ball_on_floor", "room_corner", "stairs", "clutter"];

/// Which AO a render uses.
#[derive(Clone, Debug, PartialEq)]
pub enum Effect {
    None,
    Assao(Assao),
    Bevy(ScreenSpaceAmbientOcclusion),
}

/// Side of the square that stands in for an infinite plane, in metres.
const PLANE_SIZE: f32 = 2000.0;

/// The lights of every scene: ambient light (the only light SSAO occludes, as in any engine
/// with screen-space AO) and a dim directional light, so that the image is not flat.
const AMBIENT_BRIGHTNESS: f32 = 900.0;

/// Spawns `scene`'s primitives: planes as large squares, spheres, rotated boxes; one grey
/// material.
pub fn spawn_scene(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
    scene: &Scene,
) {
    let material = materials.add(StandardMaterial {
        base_color: Color::srgb(0.7, 0.66, 0.6),
        perceptual_roughness: 0.9,
        ..default()
    });
    let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    for p in &scene.primitives {
        let (mesh, transform) = match p {
            Primitive::Plane { point, normal } => (
                meshes.add(Plane3d::new(Vec3::Y, Vec2::splat(PLANE_SIZE / 2.0)).mesh()),
                Transform::from_translation(v(*point))
                    .with_rotation(Quat::from_rotation_arc(Vec3::Y, v(*normal).normalize())),
            ),
            Primitive::Sphere { center, radius } => (
                meshes.add(Sphere::new(*radius as f32).mesh().uv(128, 64)),
                Transform::from_translation(v(*center)),
            ),
            Primitive::Box {
                center,
                half_extents,
                rotation_degrees: r,
            } => (
                meshes.add(Cuboid::from_size(2.0 * v(*half_extents))),
                Transform::from_translation(v(*center)).with_rotation(Quat::from_euler(
                    EulerRot::XYZ,
                    (r[0] as f32).to_radians(),
                    (r[1] as f32).to_radians(),
                    (r[2] as f32).to_radians(),
                )),
            ),
        };
        commands.spawn((Mesh3d(mesh), MeshMaterial3d(material.clone()), transform));
    }
    commands.spawn((
        DirectionalLight {
            illuminance: 600.0,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::from_xyz(2.0, 6.0, 4.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// The camera of `scene` as Bevy's: the same position, orientation, vertical field of view
/// and near plane (Bevy's perspective is right-handed with reversed, infinite Z).
pub fn camera_of(scene: &Scene, size: UVec2) -> (Transform, Projection) {
    let c = &scene.camera;
    let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32);
    let transform = Transform::from_translation(v(c.position)).looking_at(v(c.look_at), v(c.up));
    let projection = Projection::Perspective(PerspectiveProjection {
        fov: (c.fov_y_degrees as f32).to_radians(),
        near: c.near as f32,
        aspect_ratio: size.x as f32 / size.y as f32,
        ..default()
    });
    (transform, projection)
}

/// One headless app rendering one scene with one camera into an image.
pub struct Headless {
    pub app: App,
    pub size: UVec2,
    camera: Entity,
    lit: Arc<Mutex<Option<Vec<u8>>>>,
    reads_lit: bool,
}

/// How a headless app is made.
pub struct Options {
    pub size: UVec2,
    pub hdr: bool,
    /// GPU timestamps for Bevy's render diagnostics (the compare example).
    pub timestamps: bool,
    /// Read the lit image back every frame (costs a copy and a map per frame).
    pub read_lit: bool,
}

impl Headless {
    /// An app with Bevy's default plugins (no window), the plugin for `bundle`, `scene` and a
    /// camera running `effect`.
    pub fn new(plugin: AssaoPlugin, scene: &Scene, effect: Effect, options: Options) -> Headless {
        let mut features = WgpuFeatures::empty();
        if options.timestamps {
            features |=
                WgpuFeatures::TIMESTAMP_QUERY | WgpuFeatures::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        }
        // One global logger per process: the first app installs it.
        static LOGGER: std::sync::Once = std::sync::Once::new();
        let mut first = false;
        LOGGER.call_once(|| first = true);
        let mut defaults = DefaultPlugins.build();
        if !first {
            defaults = defaults.disable::<bevy::log::LogPlugin>();
        }
        let mut app = App::new();
        app.add_plugins((
            defaults
                .set(WindowPlugin {
                    primary_window: None,
                    exit_condition: ExitCondition::DontExit,
                    close_when_requested: false,
                    ..default()
                })
                .set(RenderPlugin {
                    render_creation: RenderCreation::from(WgpuSettings {
                        features,
                        ..default()
                    }),
                    synchronous_pipeline_compilation: true,
                    ..default()
                }),
            plugin,
        ));
        if options.timestamps {
            app.add_plugins(bevy::render::diagnostic::RenderDiagnosticsPlugin);
        }
        let size = options.size;
        let mut image =
            Image::new_target_texture(size.x, size.y, TextureFormat::Rgba8UnormSrgb, None);
        image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
        let world = app.world_mut();
        let target = world.resource_mut::<Assets<Image>>().add(image);
        let (transform, projection) = camera_of(scene, size);
        let camera = {
            let mut commands = world.commands();
            let mut camera = commands.spawn((
                Camera3d::default(),
                Camera {
                    clear_color: ClearColorConfig::Custom(Color::BLACK),
                    ..default()
                },
                RenderTarget::Image(target.clone().into()),
                Msaa::Off,
                Tonemapping::AcesFitted,
                transform,
                projection,
                AmbientLight {
                    color: Color::WHITE,
                    brightness: AMBIENT_BRIGHTNESS,
                    ..default()
                },
            ));
            if options.hdr {
                camera.insert(bevy::camera::Hdr);
            }
            camera.id()
        };
        world.flush();
        let mut meshes = world
            .remove_resource::<Assets<Mesh>>()
            .expect("mesh assets");
        let mut materials = world
            .remove_resource::<Assets<StandardMaterial>>()
            .expect("material assets");
        spawn_scene(&mut world.commands(), &mut meshes, &mut materials, scene);
        world.insert_resource(meshes);
        world.insert_resource(materials);
        let lit = Arc::new(Mutex::new(None));
        let sink = lit.clone();
        // Rows come back padded to wgpu's copy alignment.
        let row = size.x as usize * 4;
        let padded = row.next_multiple_of(256);
        if options.read_lit {
            world.commands().spawn(Readback::texture(target)).observe(
                move |event: On<ReadbackComplete>| {
                    let rows = event.data.chunks(padded).map(|r| &r[..row]);
                    *sink.lock().unwrap() = Some(rows.flatten().copied().collect());
                },
            );
        }
        world.flush();
        app.finish();
        app.cleanup();
        let mut headless = Headless {
            app,
            size,
            camera,
            lit,
            reads_lit: options.read_lit,
        };
        headless.set_effect(&effect);
        headless
    }

    /// Replaces the camera's AO effect.
    pub fn set_effect(&mut self, effect: &Effect) {
        let mut camera = self.app.world_mut().entity_mut(self.camera);
        camera.remove::<(Assao, ScreenSpaceAmbientOcclusion)>();
        match effect {
            Effect::None => {}
            Effect::Assao(a) => {
                camera.insert(a.clone());
            }
            Effect::Bevy(s) => {
                camera.insert(s.clone());
            }
        }
    }

    /// Runs one frame.
    pub fn frame(&mut self) {
        self.app.update();
    }

    /// Runs one frame and waits until the GPU has finished it. Without a window nothing
    /// throttles Bevy, so a fast CPU runs ahead of the GPU by any number of frames, and
    /// timings read back (render diagnostics) then belong to frames submitted long before.
    pub fn frame_synced(&mut self) {
        self.app.update();
        let device = self
            .app
            .world()
            .resource::<bevy::render::renderer::RenderDevice>();
        let _ = device.poll(bevy::render::render_resource::PollType::wait_indefinitely());
    }

    /// The camera entity.
    pub fn camera(&self) -> Entity {
        self.camera
    }

    /// The last lit image read back (RGBA8, sRGB), if one arrived.
    pub fn lit(&self) -> Option<Vec<u8>> {
        self.lit.lock().unwrap().clone()
    }

    /// Runs frames until the scene is on screen (a lit image came back, meshes and pipelines
    /// are ready; without lit readback, 10 frames), then until the plugin has read back a
    /// frame (at most `max_frames`).
    pub fn capture(&mut self, max_frames: u32) -> Option<Capture> {
        if self.reads_lit {
            self.lit_after(2)?;
        } else {
            for _ in 0..10 {
                self.frame();
            }
        }
        self.app
            .world_mut()
            .entity_mut(self.camera)
            .insert(AssaoCapture);
        for _ in 0..max_frames {
            self.frame();
            let captures = self.app.world().resource::<AssaoCaptures>().take();
            if let Some(c) = captures.into_iter().find(|c| c.camera == self.camera) {
                return Some(c);
            }
        }
        None
    }

    /// Runs frames until a lit image arrives that was rendered after `frames` more frames.
    pub fn lit_after(&mut self, frames: u32) -> Option<Vec<u8>> {
        for _ in 0..frames {
            self.frame();
        }
        *self.lit.lock().unwrap() = None;
        for _ in 0..10 {
            self.frame();
            if let Some(lit) = self.lit() {
                return Some(lit);
            }
        }
        None
    }
}

/// Writes an RGBA8 image as PNG.
pub fn write_rgba_png(path: &std::path::Path, size: UVec2, rgba: &[u8]) -> Result<(), String> {
    image::save_buffer(path, rgba, size.x, size.y, image::ColorType::Rgba8)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes one 8-bit channel as a grey PNG.
pub fn write_grey_png(path: &std::path::Path, size: UVec2, grey: &[u8]) -> Result<(), String> {
    image::save_buffer(path, grey, size.x, size.y, image::ColorType::L8)
        .map_err(|e| format!("{}: {e}", path.display()))
}
