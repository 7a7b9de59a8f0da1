//! The depth conventions a render can be made in: handedness of view space, standard or
//! reversed Z, finite or infinite far plane. Clip depth is always [0, 1] (D3D, Vulkan,
//! Metal, WebGPU) and NDC y points up.

use std::fmt;

/// Which way view space looks: x is right and y up in both.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Handedness {
    /// +z forward (D3D style).
    #[default]
    Left,
    /// −z forward (OpenGL / glTF style).
    Right,
}

/// Where the near and far planes land in device depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ZRange {
    /// near → 0, far → 1.
    #[default]
    Standard,
    /// near → 1, far → 0.
    Reversed,
}

/// Whether the projection has a far plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FarPlane {
    /// At [`Camera::far_plane`](super::Camera::far_plane); geometry beyond it is clipped.
    #[default]
    Finite,
    /// At infinity; nothing is clipped behind the near plane.
    Infinite,
}

/// One of the eight supported depth conventions. The default is left-handed, standard Z,
/// finite far plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DepthConvention {
    pub handedness: Handedness,
    pub z: ZRange,
    pub far: FarPlane,
}

impl Handedness {
    /// Stable name: `lh` or `rh`.
    pub fn name(self) -> &'static str {
        match self {
            Handedness::Left => "lh",
            Handedness::Right => "rh",
        }
    }
}

impl ZRange {
    /// Stable name: `standard` or `reversed`.
    pub fn name(self) -> &'static str {
        match self {
            ZRange::Standard => "standard",
            ZRange::Reversed => "reversed",
        }
    }
}

impl FarPlane {
    /// Stable name: `finite` or `infinite`.
    pub fn name(self) -> &'static str {
        match self {
            FarPlane::Finite => "finite",
            FarPlane::Infinite => "infinite",
        }
    }
}

impl DepthConvention {
    /// All eight conventions, in a fixed order (handedness, then Z range, then far plane).
    pub const ALL: [DepthConvention; 8] = {
        let hs = [Handedness::Left, Handedness::Right];
        let zs = [ZRange::Standard, ZRange::Reversed];
        let fs = [FarPlane::Finite, FarPlane::Infinite];
        let mut out = [DepthConvention {
            handedness: Handedness::Left,
            z: ZRange::Standard,
            far: FarPlane::Finite,
        }; 8];
        let mut i = 0;
        while i < 8 {
            out[i] = DepthConvention {
                handedness: hs[i / 4],
                z: zs[(i / 2) % 2],
                far: fs[i % 2],
            };
            i += 1;
        }
        out
    };

    /// The depth of sky pixels: what a depth buffer is cleared to (1 for standard Z, 0 for
    /// reversed Z).
    pub fn clear_depth(self) -> f32 {
        match self.z {
            ZRange::Standard => 1.0,
            ZRange::Reversed => 0.0,
        }
    }

    /// Stable name, e.g. `lh-standard-finite`; parses back with [`DepthConvention::from_name`].
    pub fn name(self) -> String {
        format!(
            "{}-{}-{}",
            self.handedness.name(),
            self.z.name(),
            self.far.name()
        )
    }

    /// The convention with that [`DepthConvention::name`].
    pub fn from_name(name: &str) -> Option<DepthConvention> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

impl fmt::Display for DepthConvention {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_lists_every_combination_once_with_distinct_names() {
        let mut names: Vec<String> = DepthConvention::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(DepthConvention::ALL[0], DepthConvention::default());
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 8);
        for c in DepthConvention::ALL {
            assert_eq!(DepthConvention::from_name(&c.name()), Some(c));
        }
        assert_eq!(DepthConvention::from_name("lh-standard"), None);
    }
}
