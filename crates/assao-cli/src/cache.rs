//! The reference images `assao bench` and `assao fit` keep on disk (ray-traced visibility,
//! converged estimates): one file of little-endian f32 per image, named by a hash of what
//! made it, so the two commands share the ray tracing they have in common.

use anyhow::Result;
use assao_reference::scene::Scene;
use assao_reference::truth::{self, TruthParams};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Stable file name of a reference of `kind` made from `parts`.
pub fn path(dir: &Path, kind: &str, parts: &[String]) -> PathBuf {
    let mut h = Sha256::new();
    h.update(format!(
        "assao-bench-reference v1 {}\n",
        env!("CARGO_PKG_VERSION")
    ));
    for p in parts {
        h.update(p.as_bytes());
        h.update([0]);
    }
    let hex: String = h.finalize()[..12]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    dir.join(format!("{kind}-{hex}.f32"))
}

/// A cached reference, or `None` (made again) when there is none or it cannot be one: the
/// wrong length, or a value outside [0, 1] (every reference is a visibility or an AO; NaN
/// marks a pixel without one, sky). A damaged file is reported, not used.
pub fn load(path: &Path, len: usize) -> Option<Vec<f32>> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() != 4 * len {
        return None;
    }
    let values: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if let Some(v) = values
        .iter()
        .find(|v| !(v.is_nan() || (0.0..=1.0).contains(*v)))
    {
        eprintln!(
            "warning: {}: a cached reference holds {v}, outside [0, 1]; making it again",
            path.display()
        );
        return None;
    }
    Some(values)
}

pub fn store(path: &Path, values: &[f32]) -> Result<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    crate::output::write_bytes(path, bytes)
}

/// Radius-limited visibility of every pixel of `scene` at `size` within world radius
/// `radius`, `rays` a pixel: from the cache in `dir`, or ray traced (on every core) and
/// stored there.
pub fn truth(
    scene: &Scene,
    size: [u32; 2],
    radius: f64,
    rays: u32,
    dir: &Path,
) -> Result<Vec<f32>> {
    let text = ron::to_string(scene).unwrap_or_else(|_| scene.name.clone());
    let path = path(
        dir,
        "truth",
        &[
            text,
            format!("{size:?}"),
            format!("{radius:e}"),
            rays.to_string(),
        ],
    );
    if let Some(v) = load(&path, size[0] as usize * size[1] as usize) {
        return Ok(v);
    }
    eprintln!(
        "ray tracing {} at {}x{} (radius {radius:.3}, {rays} rays)",
        scene.name, size[0], size[1]
    );
    let params = TruthParams {
        radius,
        rays,
        ..TruthParams::default()
    };
    let t = truth::render_truth(scene, size, &params);
    store(&path, &t.visibility)?;
    Ok(t.visibility)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cached_reference_is_used_only_if_it_can_be_one() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("truth.f32");
        let write = |values: &[f32]| store(&path, values).unwrap();
        write(&[0.0, 0.5, f32::NAN, 1.0]);
        let read = load(&path, 4).unwrap();
        assert_eq!(read[..2], [0.0, 0.5]);
        assert!(read[2].is_nan());
        assert_eq!(load(&path, 5), None, "the wrong length");
        for bad in [1.5, -0.25, f32::INFINITY] {
            write(&[0.5, bad, 0.5, 0.5]);
            assert_eq!(load(&path, 4), None, "{bad}");
        }
        assert_eq!(load(&tmp.path().join("none.f32"), 4), None);
    }
}
