//! The small enumerated axes of a permutation key: quality, normal source and depth precision.
//!
//! Every value has one stable lower-case name; slugs, file names, manifests and presets use it.

use serde::{Deserialize, Serialize};

/// Generates `ALL`, `name()` and `from_name()` for a fieldless enum from one list of
/// `Variant => "name"` pairs, so the names are written exactly once.
macro_rules! named_enum {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every value, in canonical order.
            pub const ALL: &'static [$ty] = &[$($ty::$variant),+];

            /// The stable name used in slugs, file names and manifests.
            pub const fn name(self) -> &'static str {
                match self { $($ty::$variant => $name),+ }
            }

            /// Parses a name produced by [`Self::name`].
            pub fn from_name(name: &str) -> Option<Self> {
                match name { $($name => Some($ty::$variant),)+ _ => None }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use named_enum;

/// ASSAO quality level (spec §1.4). It selects the tap schedule of the generate pass; the
/// other per-preset differences are [`crate::Features`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum Quality {
    /// ASSAO −1: 3 taps (normally on the two checkerboard slices only).
    Lowest,
    /// ASSAO 0: 3 taps.
    Low,
    /// ASSAO 1: 5 taps.
    Medium,
    /// ASSAO 2: 12 taps.
    High,
    /// ASSAO 3: 32 taps, or 5 base + 0..27 adaptive taps with [`crate::Features::ADAPTIVE`].
    Highest,
}

named_enum!(Quality {
    Lowest => "lowest",
    Low => "low",
    Medium => "medium",
    High => "high",
    Highest => "highest",
});

impl Quality {
    /// ASSAO's numeric quality level (−1..3).
    pub const fn assao_level(self) -> i32 {
        match self {
            Quality::Lowest => -1,
            Quality::Low => 0,
            Quality::Medium => 1,
            Quality::High => 2,
            Quality::Highest => 3,
        }
    }

    /// Taps evaluated by the fixed (non-adaptive) generate kernel: the first N entries of the
    /// sample disk (spec §4.3). With [`crate::Features::ADAPTIVE`] Highest instead evaluates
    /// [`crate::kernel::ADAPTIVE_BASE_TAPS`] in the base pass and up to
    /// [`crate::kernel::MAX_TAPS`] in the main pass.
    pub const fn fixed_taps(self) -> u32 {
        match self {
            Quality::Lowest | Quality::Low => 3,
            Quality::Medium => 5,
            Quality::High => 12,
            Quality::Highest => 32,
        }
    }
}

/// Where the generate pass gets its view-space normals from (spec §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum NormalSource {
    /// The caller supplies a view-space normal texture (deferred path), decoded with
    /// `n = enc * mul + add` and an optional world-to-view 3×3 matrix.
    Supplied,
    /// The prepare pass reconstructs normals from depth into an rgba8unorm texture.
    Reconstructed,
}

named_enum!(NormalSource {
    Supplied => "supplied",
    Reconstructed => "reconstructed",
});

/// Storage precision of the deinterleaved linear view depths (spec §1.1, §8 item 1).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub enum DepthPrecision {
    /// `r16float`, as the original. Needs the adapter to support r16float storage textures
    /// (not core WebGPU); view depths are clamped to 65504.
    F16,
    /// `r32float`, a core WebGPU storage format: the portable default.
    #[default]
    F32,
}

named_enum!(DepthPrecision {
    F16 => "f16",
    F32 => "f32",
});

impl DepthPrecision {
    /// The WGSL storage texel format the depth passes write.
    pub const fn wgsl_format(self) -> &'static str {
        match self {
            DepthPrecision::F16 => "r16float",
            DepthPrecision::F32 => "r32float",
        }
    }

    /// Centre pull-in factor against self-occlusion from quantised depth (spec §3.5).
    pub const fn precision_offset_mod(self) -> f32 {
        match self {
            DepthPrecision::F16 => 0.9992,
            DepthPrecision::F32 => 0.9999,
        }
    }

    /// The largest view depth stored; anything farther (or non-finite) is sky (spec §8 items 1, 3).
    /// For f32 it keeps squared distances of positions finite in f32 arithmetic.
    pub const fn max_view_depth(self) -> f32 {
        match self {
            DepthPrecision::F16 => 65504.0,
            DepthPrecision::F32 => 1.0e15,
        }
    }
}

/// How a pass runs: as a compute dispatch writing storage textures (the port's main path), or
/// as a full-screen triangle whose fragment shader writes render targets (the original's
/// form, for APIs without compute shaders such as WebGL2, and for D3D11-class HLSL).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub enum Stage {
    #[default]
    Compute,
    Fragment,
}

named_enum!(Stage {
    Compute => "compute",
    Fragment => "fragment",
});
