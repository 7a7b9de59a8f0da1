//! Boolean feature toggles of a permutation (spec §1.4 rows), as bitflags with stable names.

use bitflags::bitflags;

bitflags! {
    /// Code-changing toggles. Parameters that do not change code (radius, sharpness, fade, ...)
    /// live in the uniform buffer instead (see [`crate::constants`]).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
    pub struct Features: u32 {
        /// Compute only slices 0 and 3, a diagonal checkerboard of half the pixels (Lowest).
        const HALF_SLICES = 1 << 0;
        /// Build 3 extra MIP levels of the deinterleaved depths and pick a level per tap (§4.4, §4.8).
        const DEPTH_MIPS = 1 << 1;
        /// Lower the weight of samples far in front of the centre (§4.4 step 6).
        const HALO_REDUCTION = 1 << 2;
        /// Depth-discontinuity edges for the smart blur and apply (§4.5).
        const DEPTH_EDGES = 1 << 3;
        /// Normal-discontinuity edges, multiplied into the depth edges (§4.6).
        const NORMAL_EDGES = 1 << 4;
        /// The 2-pixel detail AO term (§4.7).
        const DETAIL_AO = 1 << 5;
        /// Edge-aware (smart) blur; otherwise the 5-tap non-smart blur, at most one pass (§5.1–5.4).
        const SMART_BLUR = 1 << 6;
        /// Edge-aware re-interleave in the apply pass (§5.5); otherwise a plain average (§5.6).
        const SMART_APPLY = 1 << 7;
        /// Adaptive tap count driven by the importance map (§6); needs quality Highest.
        const ADAPTIVE = 1 << 8;
        /// The base pass and importance map passes that feed [`Features::ADAPTIVE`] (§6.1–6.3).
        const IMPORTANCE_MAP = 1 << 9;
        /// Border handling: a tap side whose sample leaves the viewport is skipped (weight 0,
        /// so the taps on screen are renormalised) instead of reading the edge texel at the
        /// sample's own ray, the original's clamp, which puts an occluder beyond the edge of
        /// a receding surface. Not part of the original: a variant, off in every built-in
        /// preset.
        const SKIP_OFFSCREEN = 1 << 10;
    }
}

impl Features {
    /// `(flag, stable name, preset field name)` for every flag, in bit order. Slugs use the
    /// stable name, preset files the field name.
    pub const TABLE: &'static [(Features, &'static str, &'static str)] = &[
        (Features::HALF_SLICES, "half", "half_slices"),
        (Features::DEPTH_MIPS, "mips", "depth_mips"),
        (Features::HALO_REDUCTION, "halo", "halo_reduction"),
        (Features::DEPTH_EDGES, "dedge", "depth_edges"),
        (Features::NORMAL_EDGES, "nedge", "normal_edges"),
        (Features::DETAIL_AO, "detail", "detail_ao"),
        (Features::SMART_BLUR, "sblur", "smart_blur"),
        (Features::SMART_APPLY, "sapply", "smart_apply"),
        (Features::ADAPTIVE, "adaptive", "adaptive"),
        (Features::IMPORTANCE_MAP, "imap", "importance_map"),
        (Features::SKIP_OFFSCREEN, "offskip", "skip_offscreen_taps"),
    ];

    /// The variants (not in the original ASSAO): a preset file may leave them out, which
    /// means off; the original's features must all be listed.
    pub const VARIANTS: Features = Features::SKIP_OFFSCREEN;

    /// Canonical text: stable names joined by `-` in bit order, or `none`.
    pub fn slug(self) -> String {
        let names: Vec<&str> = Self::TABLE
            .iter()
            .filter(|(f, _, _)| self.contains(*f))
            .map(|(_, n, _)| *n)
            .collect();
        if names.is_empty() {
            "none".to_owned()
        } else {
            names.join("-")
        }
    }

    /// Parses [`Self::slug`]. Only the canonical order is accepted, so a slug has one spelling.
    pub fn from_slug(text: &str) -> Option<Self> {
        if text == "none" {
            return Some(Features::empty());
        }
        let mut out = Features::empty();
        let mut next = 0;
        for part in text.split('-') {
            let pos = Self::TABLE[next..]
                .iter()
                .position(|(_, n, _)| *n == part)?
                + next;
            out |= Self::TABLE[pos].0;
            next = pos + 1;
        }
        Some(out)
    }

    /// Any edge detection at all (depth or normal based).
    pub fn any_edges(self) -> bool {
        self.intersects(Features::DEPTH_EDGES | Features::NORMAL_EDGES)
    }
}

/// Serialised as its slug (`mips-halo`), so manifests read like file names.
impl serde::Serialize for Features {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.slug())
    }
}

impl<'de> serde::Deserialize<'de> for Features {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Features::from_slug(&text)
            .ok_or_else(|| serde::de::Error::custom(format!("`{text}` is not a feature slug")))
    }
}
