//! Run-time settings (spec §2.1): defaults, valid ranges and validation, from one table.

use serde::Serialize;

/// One setting's name (as in presets), default, inclusive valid range and meaning.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SettingSpec {
    pub name: &'static str,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub integer: bool,
    pub doc: &'static str,
}

/// A setting outside its valid range, or not finite.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("setting `{name}` = {} is outside its valid range [{}, {}]{extra}", readable(*.value), readable(*.min), readable(*.max))]
pub struct SettingError {
    pub name: &'static str,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    /// Extra explanation (empty or starting with "; ").
    pub extra: String,
}

/// A number as a person reads it: plain (`0.5`, `100000`), or in exponent form past a
/// million or below 10^-4 (`1e30` rather than 31 digits, `1e308` rather than 309).
fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Why [`Settings::set`] refused a value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetError {
    #[error("unknown setting `{0}`")]
    Unknown(String),
    #[error(transparent)]
    Value(SettingError),
}

macro_rules! define_settings {
    ($($name:ident : $ty:ty = $default:expr, [$min:expr, $max:expr], $doc:literal;)+) => {
        /// ASSAO settings. Parameters that do not change code: they go to the uniform buffer.
        #[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Settings {
            $(#[doc = $doc] pub $name: $ty,)+
        }

        impl Default for Settings {
            fn default() -> Self {
                Settings { $($name: $default,)+ }
            }
        }

        impl Settings {
            /// Every setting, in declaration order.
            pub const TABLE: &'static [SettingSpec] = &[$(SettingSpec {
                name: stringify!($name),
                default: $default as f64,
                min: $min as f64,
                max: $max as f64,
                integer: stringify!($ty).as_bytes()[0] == b'u',
                doc: $doc,
            },)+];

            /// The value of a setting by name, as f64.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name { $(stringify!($name) => Some(self.$name as f64),)+ _ => None }
            }

            /// Sets a setting by name, after checking the value against its own range (finite,
            /// whole for integers; [`Settings::validate`] checks the settings together).
            pub fn set(&mut self, name: &str, value: f64) -> Result<(), SetError> {
                let spec = Self::spec(name).ok_or_else(|| SetError::Unknown(name.to_owned()))?;
                check_value(spec, value).map_err(SetError::Value)?;
                match name {
                    $(stringify!($name) => self.$name = value as $ty,)+
                    _ => unreachable!("`{name}` is in Settings::TABLE"),
                }
                Ok(())
            }
        }
    };
}

define_settings! {
    radius: f32 = 1.2, [0.0, 100000.0], "World-space radius of the occlusion sphere.";
    shadow_multiplier: f32 = 1.0, [0.0, 5.0], "Linear strength (x4.3, clamped to 10).";
    shadow_power: f32 = 1.5, [0.0, 10.0], "Exponent applied to visibility.";
    shadow_clamp: f32 = 0.98, [0.0, 1.0], "Cap on obscurance after the multiplier.";
    horizon_angle_threshold: f32 = 0.06, [0.0, 1.0], "Subtracted from cos(angle) per sample.";
    fade_out_from: f32 = 50.0, [0.0, 1.0e30], "View depth where the fade starts.";
    fade_out_to: f32 = 300.0, [0.0, 1.0e30], "View depth where AO is gone (>= fade_out_from).";
    adaptive_quality_limit: f32 = 0.45, [0.0, 1.0], "Cap on the mean importance (Highest only).";
    blur_pass_count: u32 = 2, [0, 6], "Edge-aware blur iterations.";
    sharpness: f32 = 0.98, [0.0, 1.0], "1 never blurs across edges, 0 ignores edges.";
    temporal_supersampling_angle_offset: f32 = 0.0, [0.0, std::f64::consts::PI], "Added to every kernel rotation angle (radians).";
    temporal_supersampling_radius_offset: f32 = 1.0, [0.0, 2.0], "Multiplies every kernel scale.";
    detail_shadow_strength: f32 = 0.5, [0.0, 5.0], "Strength of the 2-pixel detail AO.";
}

impl Settings {
    /// Checks every setting is finite and in range, and that the fade is ordered.
    pub fn validate(&self) -> Result<(), SettingError> {
        for spec in Self::TABLE {
            let value = self.get(spec.name).unwrap_or(f64::NAN);
            check_value(spec, value)?;
        }
        if self.fade_out_to < self.fade_out_from {
            return Err(SettingError {
                name: "fade_out_to",
                value: self.fade_out_to as f64,
                min: self.fade_out_from as f64,
                max: 1.0e30,
                extra: "; it must not be less than fade_out_from".into(),
            });
        }
        Ok(())
    }

    /// The table entry for a setting name.
    pub fn spec(name: &str) -> Option<&'static SettingSpec> {
        Self::TABLE.iter().find(|s| s.name == name)
    }
}

/// Checks one value against its spec (finite, in range, whole for integer settings).
pub fn check_value(spec: &SettingSpec, value: f64) -> Result<(), SettingError> {
    let whole = !spec.integer || value.fract() == 0.0;
    // Settings are stored as f32: compare with the limits as f32 would hold them, so the
    // documented ends (π, 1e30) are accepted after rounding.
    let (min, max) = (spec.min as f32 as f64, spec.max as f32 as f64);
    if value.is_finite() && value >= min && value <= max && whole {
        return Ok(());
    }
    Err(SettingError {
        name: spec.name,
        value,
        min: spec.min,
        max: spec.max,
        extra: if whole {
            String::new()
        } else {
            "; it must be a whole number".into()
        },
    })
}
