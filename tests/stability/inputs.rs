//! The inputs of the stability cases: scenes rendered or parsed, supplied normals as both
//! sides receive them.

use super::*;

/// Supplied normals as the GPU and the oracle receive them.
#[derive(Clone)]
pub(crate) enum Supplied {
    /// rgba8unorm bytes of `n · 0.5 + 0.5` in the convention's own view space, decoded with
    /// (2, −1) and the world-to-view matrix (a z flip for right-handed conventions).
    Bytes {
        rgb: Vec<[u8; 3]>,
        world_to_view: glam::Mat3,
    },
    /// rgba32float holding the view-space normal itself (decode (1, 0), identity): can carry
    /// NaN, ±Inf, denormals and huge values.
    Floats(Vec<[f32; 3]>),
}

/// One frame's inputs plus what the case knows about them.
#[derive(Clone)]
pub(crate) struct Input {
    /// What distinguishes this input within its case (size, convention, variant).
    pub(crate) variant: String,
    pub(crate) preset: Preset,
    pub(crate) settings: Settings,
    pub(crate) precision: DepthPrecision,
    /// The depth texture's size; the viewport is its top-left part.
    pub(crate) depth_size: [u32; 2],
    pub(crate) viewport: [u32; 2],
    /// Device depth, `depth_size`, row-major.
    pub(crate) depth: Vec<f32>,
    pub(crate) projection: glam::Mat4,
    /// `depth_size` entries when supplied.
    pub(crate) normals: Option<Supplied>,
    /// Linear view depth of each viewport pixel as rendered (infinite for sky), for checks.
    pub(crate) view_depth: Vec<f32>,
    /// Viewport pixels that must come out unoccluded (graceful degradation, spec §8).
    pub(crate) unoccluded: Vec<bool>,
    /// Why the settings are invalid, if they are (see `Input::with`).
    pub(crate) invalid: Option<String>,
}

impl Input {
    pub(crate) fn normals_name(&self) -> &'static str {
        if self.normals.is_some() {
            "supplied"
        } else {
            "reconstructed"
        }
    }

    pub(crate) fn name(&self, case: &str) -> String {
        format!(
            "{case}[{}/{}/{}]",
            self.preset.name,
            self.normals_name(),
            self.variant
        )
    }

    pub(crate) fn pixels(&self) -> usize {
        (self.viewport[0] * self.viewport[1]) as usize
    }

    /// Marks every viewport pixel for which `f(pixel index)` holds as must-be-unoccluded.
    pub(crate) fn mark_unoccluded(&mut self, f: impl Fn(usize) -> bool) {
        for i in 0..self.pixels() {
            if f(i) {
                self.unoccluded[i] = true;
            }
        }
    }

    /// Changes the settings and says so in the variant. Settings the model rejects are
    /// recorded and reported by `run` as a failure of the input.
    pub(crate) fn with(mut self, label: &str, change: impl FnOnce(&mut Settings)) -> Input {
        change(&mut self.settings);
        if let Err(e) = self.settings.validate() {
            self.invalid = Some(e.to_string());
        }
        self.variant = format!("{} {label}", self.variant);
        self
    }
}

/// A scene rendered at `size` in `conv`; supplied normals as 8-bit bytes (as an engine holds
/// them, right-handed ones through a z flip) or reconstructed; sky pixels must be unoccluded.
pub(crate) fn scene_input(
    scene: &Scene,
    size: [u32; 2],
    conv: DepthConvention,
    preset: &Preset,
    supplied: bool,
) -> Input {
    let render = scene.render(size, conv);
    let rh = conv.handedness == Handedness::Right;
    let native = if rh {
        &render.normals_view_native
    } else {
        &render.normals_view
    };
    let rgb = native.iter().map(|n| encode_normal_unorm8(*n)).collect();
    let world_to_view = if rh {
        glam::Mat3::from_diagonal(glam::Vec3::new(1.0, 1.0, -1.0))
    } else {
        glam::Mat3::IDENTITY
    };
    from_render(
        &scene.name,
        render,
        preset,
        supplied.then_some(Supplied::Bytes { rgb, world_to_view }),
    )
}

/// As `scene_input`, but the supplied normals are the exact internal view-space normals as
/// floats.
pub(crate) fn scene_input_float_normals(
    scene: &Scene,
    size: [u32; 2],
    conv: DepthConvention,
    preset: &Preset,
) -> Input {
    let render = scene.render(size, conv);
    let normals = Supplied::Floats(render.normals_view.clone());
    from_render(&scene.name, render, preset, Some(normals))
}

pub(crate) fn from_render(
    name: &str,
    render: Render,
    preset: &Preset,
    normals: Option<Supplied>,
) -> Input {
    let size = render.size;
    Input {
        variant: format!(
            "{name} {}x{} {}",
            size[0],
            size[1],
            render.convention.name()
        ),
        preset: preset.clone(),
        settings: preset.settings,
        precision: DepthPrecision::F32,
        depth_size: size,
        viewport: size,
        unoccluded: (0..render.primitive.len())
            .map(|i| render.is_sky(i))
            .collect(),
        depth: render.device_depth,
        projection: render.projection,
        normals,
        view_depth: render.view_depth,
        invalid: None,
    }
}

pub(crate) fn conv(handedness: Handedness, z: ZRange, far: FarPlane) -> DepthConvention {
    DepthConvention { handedness, z, far }
}

pub(crate) const LH: DepthConvention = DepthConvention {
    handedness: Handedness::Left,
    z: ZRange::Standard,
    far: FarPlane::Finite,
};

pub(crate) fn builtin(name: &str) -> Scene {
    Scene::builtin_named(name).unwrap_or_else(|| panic!("no built-in scene {name}"))
}

pub(crate) fn parse(name: &str, source: &str) -> Scene {
    Scene::parse(&format!("tests/stability:{name}"), source).unwrap_or_else(|e| panic!("{e}"))
}

pub(crate) const FACING_PLANE: &str = r#"(
    name: "facing_plane",
    camera: (position: (0.0, 0.0, 0.0), look_at: (0.0, 0.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, -5.0), normal: (0.0, 0.0, 1.0))],
)"#;

pub(crate) const ALL_SKY: &str = r#"(
    name: "all_sky",
    camera: (position: (0.0, 1.0, 0.0), look_at: (0.0, 5.0, -1.0), fov_y_degrees: 60.0, near: 0.1),
    primitives: [Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))],
)"#;
