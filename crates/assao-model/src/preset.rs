//! Presets as data: RON files in `presets/` (spec §1.4 and the settings defaults of §2.1).
//!
//! A preset either lists every feature, or starts from a built-in preset with `base` and
//! overrides some fields:
//!
//! ```ron
//! // High without depth MIPs.
//! (base: "high", features: (depth_mips: false), settings: (radius: 0.8))
//! ```
//!
//! Every error names the file, line, column and field.

use crate::locate::SpanIndex;
use crate::settings::{SettingError, Settings};
use crate::{DepthPrecision, Features, KeyError, NormalSource, Permutation, Quality};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A parsed, validated preset.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Preset {
    /// The file stem; also the name used in bundles.
    pub name: String,
    pub quality: Quality,
    pub features: Features,
    /// Multiplies the radius in the shaders (0.8 at Lowest, spec §2.1).
    pub radius_multiplier: f32,
    /// Multiplies the near-limit distance (1.5 at Lowest and Low, spec §3.3).
    pub near_limit_multiplier: f32,
    /// The preset's default settings.
    pub settings: Settings,
}

/// A preset file that could not be used, with where and why.
pub type PresetError = crate::locate::LocatedError;

/// The valid range of `radius_multiplier` and `near_limit_multiplier`: (0, 10].
pub fn multiplier_in_range(v: f32) -> bool {
    v.is_finite() && v > 0.0 && v <= 10.0
}

/// Why a [`Preset`] built in code (its fields are public) cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PresetFieldError {
    #[error("preset `{name}`: features: {error}")]
    Features { name: String, error: KeyError },
    #[error("preset `{name}`: {field} = {value} is outside its valid range (0, 10]")]
    Multiplier {
        name: String,
        field: &'static str,
        value: f32,
    },
    #[error("preset `{name}`: {error}")]
    Setting { name: String, error: SettingError },
}

/// The built-in presets, compiled in from the repository's `presets/` directory.
pub const BUILTIN_SOURCES: &[(&str, &str)] = &[
    ("lowest", include_str!("../presets/lowest.ron")),
    ("low", include_str!("../presets/low.ron")),
    ("medium", include_str!("../presets/medium.ron")),
    ("high", include_str!("../presets/high.ron")),
    ("highest", include_str!("../presets/highest.ron")),
];

impl Preset {
    /// The five built-in presets, Lowest to Highest.
    pub fn builtin() -> Vec<Preset> {
        BUILTIN_SOURCES
            .iter()
            .map(|(name, src)| {
                Preset::parse(name, &format!("presets/{name}.ron"), src)
                    .unwrap_or_else(|e| panic!("built-in preset is invalid (a tool bug): {e}"))
            })
            .collect()
    }

    /// Looks a built-in preset up by name.
    pub fn builtin_named(name: &str) -> Option<Preset> {
        Preset::builtin().into_iter().find(|p| p.name == name)
    }

    /// The permutation this preset selects for the given inputs. For a preset from
    /// [`Preset::parse`] or [`Preset::builtin`]; one built in code may be invalid: use
    /// [`Preset::try_permutation`].
    pub fn permutation(&self, normals: NormalSource, depth: DepthPrecision) -> Permutation {
        self.try_permutation(normals, depth)
            .unwrap_or_else(|e| panic!("validated preset became invalid: {e}"))
    }

    /// The permutation this preset selects, or why it cannot: a multiplier out of range or
    /// features that make no permutation (the preset's own settings are not looked at: the
    /// effect takes its settings separately). Allocates only on error.
    pub fn try_permutation(
        &self,
        normals: NormalSource,
        depth: DepthPrecision,
    ) -> Result<Permutation, PresetFieldError> {
        let multipliers = [
            ("radius_multiplier", self.radius_multiplier),
            ("near_limit_multiplier", self.near_limit_multiplier),
        ];
        if let Some(&(field, value)) = multipliers.iter().find(|(_, v)| !multiplier_in_range(*v)) {
            return Err(PresetFieldError::Multiplier {
                name: self.name.clone(),
                field,
                value,
            });
        }
        Permutation::new(self.quality, self.features, normals, depth).map_err(|error| {
            PresetFieldError::Features {
                name: self.name.clone(),
                error,
            }
        })
    }

    /// Checks what [`Preset::parse`] checks of the fields (for a preset built in code): the
    /// multipliers' range, that the features make a permutation, and the settings.
    pub fn check(&self) -> Result<(), PresetFieldError> {
        self.try_permutation(NormalSource::Supplied, DepthPrecision::F32)?;
        self.settings
            .validate()
            .map_err(|error| PresetFieldError::Setting {
                name: self.name.clone(),
                error,
            })
    }

    /// Parses and validates a preset. `file` is how errors name the file.
    pub fn parse(name: &str, file: &str, source: &str) -> Result<Preset, PresetError> {
        let source = crate::locate::without_bom(source);
        let at = |line: usize, column: usize, field: Option<&str>, message: String| {
            PresetError::new(file, (line, column), field, message)
        };
        let index = SpanIndex::scan(source);
        let located = |field: &str, message: String| index.at(file, field, message);
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_' || c == '-')
        {
            return Err(at(
                1,
                1,
                None,
                format!("preset name `{name}` (the file stem) must be lower-case letters, digits, `_` or `-`"),
            ));
        }
        let raw: RawPreset = crate::locate::parse_ron(file, source)?;

        let base = match &raw.base {
            Some(base) => Some(Preset::builtin_named(base).ok_or_else(|| {
                located(
                    "base",
                    format!(
                        "unknown base preset `{base}`; expected one of {}",
                        BUILTIN_SOURCES
                            .iter()
                            .map(|(n, _)| *n)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?),
            None => None,
        };

        let quality = match (raw.quality, &base) {
            (Some(q), _) => q,
            (None, Some(b)) => b.quality,
            (None, None) => {
                return Err(at(
                    1,
                    1,
                    Some("quality"),
                    "missing (give it, or start from `base`)".into(),
                ))
            }
        };

        let mut features = base.as_ref().map_or(Features::empty(), |b| b.features);
        let patch = raw.features.unwrap_or_default();
        for (flag, _, field) in Features::TABLE {
            match patch.get(field) {
                Some(on) => features.set(*flag, on),
                None if base.is_none() && !Features::VARIANTS.contains(*flag) => {
                    return Err(located(
                        &format!("features.{field}"),
                        "missing (list every feature, or start from `base`)".into(),
                    ))
                }
                None => {}
            }
        }

        let mut settings = base.as_ref().map_or_else(Settings::default, |b| b.settings);
        for (field, value) in raw.settings.unwrap_or_default().0 {
            settings
                .set(&field, value)
                .map_err(|e| located(&format!("settings.{field}"), format!("{e}")))?;
        }
        settings
            .validate()
            .map_err(|e| located(&format!("settings.{}", e.name), e.to_string()))?;

        let multiplier = |field: &str, value: Option<f32>, base: Option<f32>| {
            let v = value.or(base).unwrap_or(1.0);
            if multiplier_in_range(v) {
                Ok(v)
            } else {
                Err(located(
                    field,
                    format!("{v} is outside its valid range (0, 10]"),
                ))
            }
        };
        let radius_multiplier = multiplier(
            "radius_multiplier",
            raw.radius_multiplier,
            base.as_ref().map(|b| b.radius_multiplier),
        )?;
        let near_limit_multiplier = multiplier(
            "near_limit_multiplier",
            raw.near_limit_multiplier,
            base.as_ref().map(|b| b.near_limit_multiplier),
        )?;

        Permutation::new(
            quality,
            features,
            NormalSource::Supplied,
            DepthPrecision::F32,
        )
        .map_err(|e| {
            let field = match e {
                KeyError::AdaptiveWithoutImportanceMap
                | KeyError::AdaptiveNeedsHighest(_)
                | KeyError::AdaptiveWithHalfSlices => "features.adaptive",
                KeyError::ImportanceMapWithoutAdaptive => "features.importance_map",
                KeyError::SmartApplyWithHalfSlices => "features.smart_apply",
                KeyError::Slug { .. } => "features",
            };
            located(field, e.to_string())
        })?;

        Ok(Preset {
            name: name.to_owned(),
            quality,
            features,
            radius_multiplier,
            near_limit_multiplier,
            settings,
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPreset {
    base: Option<String>,
    quality: Option<Quality>,
    features: Option<FeaturePatch>,
    radius_multiplier: Option<f32>,
    near_limit_multiplier: Option<f32>,
    settings: Option<SettingsPatch>,
}

const FEATURE_FIELDS: [&str; Features::TABLE.len()] = {
    let mut out = [""; Features::TABLE.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = Features::TABLE[i].2;
        i += 1;
    }
    out
};

const SETTING_FIELDS: [&str; Settings::TABLE.len()] = {
    let mut out = [""; Settings::TABLE.len()];
    let mut i = 0;
    while i < out.len() {
        out[i] = Settings::TABLE[i].name;
        i += 1;
    }
    out
};

/// `(name: value, ...)` with names from a fixed list; unknown and repeated names are errors.
struct NamedValues<V> {
    fields: &'static [&'static str],
    entries: Vec<(String, V)>,
}

impl<'de, V: Deserialize<'de>> Visitor<'de> for NamedValues<V> {
    type Value = Vec<(String, V)>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a struct with fields among {}", self.fields.join(", "))
    }

    fn visit_map<A: MapAccess<'de>>(mut self, mut map: A) -> Result<Self::Value, A::Error> {
        while let Some(key) = map.next_key::<String>()? {
            let Some(&field) = self.fields.iter().find(|f| **f == key) else {
                return Err(de::Error::unknown_field(&key, self.fields));
            };
            if self.entries.iter().any(|(k, _)| k == field) {
                return Err(de::Error::duplicate_field(field));
            }
            let value = map.next_value::<V>()?;
            self.entries.push((field.to_owned(), value));
        }
        Ok(self.entries)
    }
}

fn named_values<'de, D: Deserializer<'de>, V: Deserialize<'de>>(
    d: D,
    name: &'static str,
    fields: &'static [&'static str],
) -> Result<Vec<(String, V)>, D::Error> {
    d.deserialize_struct(
        name,
        fields,
        NamedValues {
            fields,
            entries: Vec::new(),
        },
    )
}

#[derive(Default)]
struct FeaturePatch(Vec<(String, bool)>);

impl FeaturePatch {
    fn get(&self, field: &str) -> Option<bool> {
        self.0.iter().find(|(k, _)| k == field).map(|(_, v)| *v)
    }
}

impl<'de> Deserialize<'de> for FeaturePatch {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        named_values(d, "Features", &FEATURE_FIELDS).map(FeaturePatch)
    }
}

#[derive(Default)]
struct SettingsPatch(Vec<(String, f64)>);

impl<'de> Deserialize<'de> for SettingsPatch {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        named_values(d, "Settings", &SETTING_FIELDS).map(SettingsPatch)
    }
}
