//! Reading depth and normal buffers dumped by an engine (EXR, 16-bit PNG) and writing AO
//! images. Every error names the file.

use anyhow::{bail, Context as _, Result};
use std::path::Path;

fn open(path: &Path) -> Result<image::DynamicImage> {
    image::ImageReader::open(path)
        .with_context(|| format!("{}: cannot open", path.display()))?
        .with_guessed_format()
        .with_context(|| format!("{}: cannot read", path.display()))?
        .decode()
        .with_context(|| format!("{}: not a readable EXR or PNG image", path.display()))
}

/// A depth buffer: the first channel of an EXR (raw floats), or a 16-bit greyscale PNG
/// (value / 65535). 8-bit images are refused: 256 depth levels are far too coarse.
pub fn load_depth(path: &Path) -> Result<(Vec<f32>, [u32; 2])> {
    let img = open(path)?;
    let size = [img.width(), img.height()];
    let values: Vec<f32> = match &img {
        image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_) => img
            .to_rgba32f()
            .pixels()
            .map(|p| p.0[0])
            .collect(),
        image::DynamicImage::ImageLuma16(i) => i.pixels().map(|p| p.0[0] as f32 / 65535.0).collect(),
        image::DynamicImage::ImageLumaA16(_)
        | image::DynamicImage::ImageRgb16(_)
        | image::DynamicImage::ImageRgba16(_) => img
            .to_rgba16()
            .pixels()
            .map(|p| p.0[0] as f32 / 65535.0)
            .collect(),
        other => bail!(
            "{}: depth must be an EXR or a 16-bit PNG, this is {:?} (8 bits per channel are too coarse for depth)",
            path.display(),
            other.color()
        ),
    };
    if let Some(i) = values.iter().position(|v| v.is_nan()) {
        eprintln!(
            "warning: {}: NaN depth at pixel ({}, {}); treated as sky",
            path.display(),
            i as u32 % size[0],
            i as u32 / size[0]
        );
    }
    Ok((values, size))
}

/// Encoded normals: RGB of an EXR (raw floats) or of an 8- or 16-bit PNG (value / max).
pub fn load_normals(path: &Path) -> Result<(Vec<[f32; 3]>, [u32; 2])> {
    let img = open(path)?;
    let size = [img.width(), img.height()];
    let rgb = img.to_rgb32f();
    Ok((rgb.pixels().map(|p| p.0).collect(), size))
}

/// Writes one byte per pixel as greyscale: PNG, or EXR (float) by extension. Written to a
/// temporary file first and renamed, so a failed write leaves nothing half-written.
pub fn save_grey(path: &Path, size: [u32; 2], bytes: &[u8]) -> Result<()> {
    let exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let img: image::DynamicImage = if exr {
        let floats: Vec<f32> = bytes.iter().flat_map(|&b| [b as f32 / 255.0; 3]).collect();
        image::Rgb32FImage::from_raw(size[0], size[1], floats)
            .context("image size")?
            .into()
    } else {
        image::GrayImage::from_raw(size[0], size[1], bytes.to_vec())
            .context("image size")?
            .into()
    };
    let format = if exr {
        image::ImageFormat::OpenExr
    } else {
        image::ImageFormat::Png
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file name", path.display()))?;
    let temp = dir.join(format!(".{}.partial", name.to_string_lossy()));
    img.save_with_format(&temp, format)
        .with_context(|| format!("writing {}", path.display()))?;
    std::fs::rename(&temp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Lays tiles (all `tile` sized, row-major) out in a grid with a 2-pixel grey gutter.
pub fn grid(tiles: &[Vec<u8>], tile: [u32; 2], columns: u32) -> (Vec<u8>, [u32; 2]) {
    const GUTTER: u32 = 2;
    let rows = (tiles.len() as u32).div_ceil(columns);
    let size = [
        columns * tile[0] + (columns + 1) * GUTTER,
        rows * tile[1] + (rows + 1) * GUTTER,
    ];
    let mut out = vec![96u8; (size[0] * size[1]) as usize];
    for (i, t) in tiles.iter().enumerate() {
        let (c, r) = (i as u32 % columns, i as u32 / columns);
        let x0 = GUTTER + c * (tile[0] + GUTTER);
        let y0 = GUTTER + r * (tile[1] + GUTTER);
        for y in 0..tile[1] {
            let src = &t[(y * tile[0]) as usize..((y + 1) * tile[0]) as usize];
            let at = ((y0 + y) * size[0] + x0) as usize;
            out[at..at + tile[0] as usize].copy_from_slice(src);
        }
    }
    (out, size)
}
