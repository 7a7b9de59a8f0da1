//! Scene files: RON parsing, validation, located errors and the built-in scenes.

use super::{Camera, Primitive, Scene};
use assao_model::locate::SpanIndex;
use glam::DVec3;
use std::path::Path;

/// A scene file that could not be used, with where and why.
///
/// The position is that of the offending value (type errors, as ron reports them), of the
/// field's name (unknown, repeated and invalid fields), or of the struct that lacks a
/// required field. `field` is a path such as `camera.near` or `primitives[2].radius`.
pub type SceneError = assao_model::locate::LocatedError;

/// A value that breaks a rule of [`Scene::validate`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct InvalidScene {
    /// Path of the field, as in [`SceneError::field`].
    pub field: String,
    pub message: String,
}

/// The built-in scenes (file stem, source), compiled in from the repository's `scenes/`,
/// sorted by name.
pub const BUILTIN_SOURCES: &[(&str, &str)] = &[
    (
        "ball_on_floor",
        include_str!("../../scenes/ball_on_floor.ron"),
    ),
    ("clutter", include_str!("../../scenes/clutter.ron")),
    (
        "oblique_plane",
        include_str!("../../scenes/oblique_plane.ron"),
    ),
    ("pillars", include_str!("../../scenes/pillars.ron")),
    ("room_corner", include_str!("../../scenes/room_corner.ron")),
    ("sky", include_str!("../../scenes/sky.ron")),
    ("stairs", include_str!("../../scenes/stairs.ron")),
];

/// Fields whose value is a vector `(x, y, z)`, for a hint when one is written otherwise.
const VECTOR_FIELDS: &[&str] = &[
    "position",
    "look_at",
    "up",
    "point",
    "normal",
    "center",
    "half_extents",
    "rotation_degrees",
];

impl Scene {
    /// Parses and validates a scene. `file` only names the file in errors.
    pub fn parse(file: &str, source: &str) -> Result<Scene, SceneError> {
        let source = assao_model::locate::without_bom(source);
        let scene: Scene = assao_model::locate::parse_ron_with_hint(file, source, vector_hint)?;
        scene
            .validate()
            .map_err(|e| SpanIndex::scan(source).at(file, &e.field, e.message))?;
        Ok(scene)
    }

    /// Reads and parses a scene file; errors name the file as `path` displays.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let source = std::fs::read_to_string(path).map_err(|e| {
            SceneError::new(&file, (1, 1), None, format!("cannot read the file: {e}"))
        })?;
        Scene::parse(&file, &source)
    }

    /// Every scene of the repository's `scenes/`, sorted by name.
    pub fn builtin() -> Vec<Scene> {
        let mut scenes: Vec<Scene> = BUILTIN_SOURCES
            .iter()
            .map(|(name, source)| {
                Scene::parse(&format!("scenes/{name}.ron"), source)
                    .unwrap_or_else(|e| panic!("built-in scene is invalid (a tool bug): {e}"))
            })
            .collect();
        scenes.sort_by(|a, b| a.name.cmp(&b.name));
        scenes
    }

    /// The built-in scene with that name.
    pub fn builtin_named(name: &str) -> Option<Scene> {
        Scene::builtin().into_iter().find(|s| s.name == name)
    }

    /// Checks every rule a scene file must follow: a name of lower-case letters, digits,
    /// `_` and `-`; finite numbers; `look_at` ≠ `position`; `up` non-zero and not parallel
    /// to the view direction; fov in (0, 180); near > 0; far > near; plane normals non-zero;
    /// radii and half extents > 0. (The tracer never hits a primitive that breaks these
    /// rules; the camera rules keep the view basis and the projection well defined.)
    pub fn validate(&self) -> Result<(), InvalidScene> {
        let bad = |field: &str, message: String| InvalidScene {
            field: field.to_owned(),
            message,
        };
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-')
        {
            return Err(bad(
                "name",
                format!(
                    "`{}` must be lower-case letters, digits, `_` or `-`",
                    self.name
                ),
            ));
        }
        check_camera(&self.camera)
            .map_err(|(field, message)| bad(&format!("camera.{field}"), message))?;
        for (i, p) in self.primitives.iter().enumerate() {
            check_primitive(p)
                .map_err(|(field, message)| bad(&format!("primitives[{i}].{field}"), message))?;
        }
        Ok(())
    }
}

type Problem = (&'static str, String);

fn finite(field: &'static str, v: [f64; 3]) -> Result<DVec3, Problem> {
    let v = DVec3::from(v);
    if v.is_finite() {
        Ok(v)
    } else {
        Err((field, format!("{v} is not finite")))
    }
}

/// `v` must be finite and in (lo, hi), `what` naming the range in the message.
fn in_range(field: &'static str, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), Problem> {
    if v > lo && v < hi {
        Ok(())
    } else {
        Err((field, format!("{v} is outside its valid range {what}")))
    }
}

fn check_camera(c: &Camera) -> Result<(), Problem> {
    let position = finite("position", c.position)?;
    let look_at = finite("look_at", c.look_at)?;
    let up = finite("up", c.up)?;
    let forward = look_at - position;
    if forward == DVec3::ZERO {
        return Err((
            "look_at",
            "equals `position`, so the camera has no view direction".into(),
        ));
    }
    if forward.normalize_or_zero() == DVec3::ZERO {
        return Err(("look_at", "is too far from `position`".into()));
    }
    if up.length() == 0.0 {
        return Err(("up", "is zero".into()));
    }
    // The sine of the angle between up and the view direction; below this the image's
    // orientation is numerically meaningless.
    let sine = forward.normalize().cross(up.normalize()).length();
    if sine.is_nan() || sine <= 1e-6 {
        return Err(("up", "is parallel to the view direction".into()));
    }
    in_range(
        "fov_y_degrees",
        c.fov_y_degrees,
        0.0,
        180.0,
        "(0, 180) degrees",
    )?;
    in_range("near", c.near, 0.0, f64::INFINITY, "(0, inf)")?;
    if let Some(far) = c.far {
        if !(far > c.near && far.is_finite()) {
            return Err((
                "far",
                format!("{far} must be finite and greater than near ({})", c.near),
            ));
        }
    } else if !c.far_plane().is_finite() {
        return Err((
            "near",
            format!(
                "{} × near, the default far plane, is not finite",
                Camera::DEFAULT_FAR_OVER_NEAR
            ),
        ));
    }
    check_camera_in_f32(c)
}

/// The renders and the effect work in f32: the view depths from `near` to the far plane and
/// the projection of every depth convention must be finite and non-degenerate there.
fn check_camera_in_f32(c: &Camera) -> Result<(), Problem> {
    let p11 = (1.0 / (c.fov_y_degrees.to_radians() / 2.0).tan()) as f32;
    if !(p11.is_finite() && p11 > 0.0) {
        return Err((
            "fov_y_degrees",
            format!("{} is too small for f32 arithmetic", c.fov_y_degrees),
        ));
    }
    let field = if c.far.is_some() { "far" } else { "near" };
    let (near, far) = (c.near as f32, c.far_plane() as f32);
    if !(near >= f32::MIN_POSITIVE && far.is_finite()) {
        return Err((
            field,
            format!(
                "near {} to far {}: view depths outside f32's normal range ({:e} to {:e})",
                c.near,
                c.far_plane(),
                f32::MIN_POSITIVE,
                f32::MAX
            ),
        ));
    }
    for conv in super::DepthConvention::ALL {
        let m = c.projection([1, 1], conv).to_cols_array_2d();
        if let Err(e) = assao_model::uniforms::Projection::from_columns(m) {
            return Err((
                field,
                format!(
                    "near {} to far {}: in f32 the {} projection fails: {e}",
                    c.near,
                    c.far_plane(),
                    conv.name()
                ),
            ));
        }
    }
    Ok(())
}

fn check_primitive(p: &Primitive) -> Result<(), Problem> {
    match p {
        Primitive::Plane { point, normal } => {
            finite("point", *point)?;
            let n = finite("normal", *normal)?;
            if n.normalize_or_zero() == DVec3::ZERO {
                let why = if n == DVec3::ZERO {
                    "must be non-zero"
                } else {
                    "has a length f64 cannot hold (too large or too small to normalise); scale it"
                };
                return Err(("normal", why.into()));
            }
        }
        Primitive::Sphere { center, radius } => {
            finite("center", *center)?;
            in_range("radius", *radius, 0.0, f64::INFINITY, "(0, inf)")?;
        }
        Primitive::Box {
            center,
            half_extents,
            rotation_degrees,
        } => {
            finite("center", *center)?;
            let h = finite("half_extents", *half_extents)?;
            if h.min_element() <= 0.0 {
                return Err((
                    "half_extents",
                    format!("{h} must be positive on every axis"),
                ));
            }
            finite("rotation_degrees", *rotation_degrees)?;
        }
    }
    Ok(())
}

/// A ron error in a vector field (`position`, `normal`, ...) that wanted a struct or a list
/// says what a vector is written as.
fn vector_hint(code: &ron::error::Error, located: &mut SceneError) {
    use ron::error::Error;
    let in_vector = located
        .field
        .as_deref()
        .is_some_and(|p| VECTOR_FIELDS.contains(&p.rsplit('.').next().unwrap_or(p)));
    if in_vector && matches!(code, Error::ExpectedStructLike | Error::ExpectedArray) {
        located.message = "expected a vector `(x, y, z)`".to_owned();
    }
}
