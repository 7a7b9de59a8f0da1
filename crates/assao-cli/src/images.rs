//! Reading depth and normal buffers dumped by an engine (EXR, 16-bit PNG) and writing AO
//! images. Every error names the file.

use anyhow::{bail, Context as _, Result};
use std::path::Path;

#[cfg(test)]
mod fuzz;

/// A PNG (or another format `image` reads), its size checked against the effect's limit
/// before its pixels are decoded (a header can claim any size).
fn open(path: &Path) -> Result<image::DynamicImage> {
    let reader = || {
        image::ImageReader::open(path)
            .with_context(|| format!("{}: cannot open", path.display()))?
            .with_guessed_format()
            .with_context(|| format!("{}: cannot read", path.display()))
    };
    // `image`'s message already includes its source's, which `{:#}` would print again.
    let unreadable = |e: image::ImageError| {
        anyhow::anyhow!("{}: not a readable EXR or PNG image: {e}", path.display())
    };
    let (w, h) = reader()?.into_dimensions().map_err(unreadable)?;
    assao_model::uniforms::check_viewport([w, h])
        .with_context(|| format!("{}: the image is {w}x{h}", path.display()))?;
    reader()?.decode().map_err(unreadable)
}

/// True when the file starts with the OpenEXR magic number; an error for anything but a
/// regular file (a FIFO would block here for ever).
fn is_exr(path: &Path) -> Result<bool> {
    use std::io::Read as _;
    assao_compiler::files::regular_file(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let mut magic = [0u8; 4];
    let mut file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let n = file
        .read(&mut magic)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    Ok(n == 4 && magic == [0x76, 0x2f, 0x31, 0x01])
}

/// The bit depth a PNG file's header gives (its first chunk, IHDR, must say it), or None for
/// anything else.
fn png_bit_depth(path: &Path) -> Option<u8> {
    use std::io::Read as _;
    let mut head = [0u8; 25];
    std::fs::File::open(path).ok()?.read_exact(&mut head).ok()?;
    (head[..8] == *b"\x89PNG\r\n\x1a\n" && head[12..16] == *b"IHDR").then_some(head[24])
}

/// An EXR layer's channels: name and samples (as f32), in the file's (alphabetical) order.
type Channels = Vec<(String, Vec<f32>)>;

/// The channels of an EXR's first layer (any sample type) and its size, which is checked
/// against the effect's limit before a pixel is read.
fn open_exr(path: &Path) -> Result<(Channels, [u32; 2])> {
    let unreadable = || format!("{}: not a readable EXR image", path.display());
    let meta = exr::meta::MetaData::read_from_file(path, false).with_context(unreadable)?;
    let header = meta.headers.first().with_context(unreadable)?;
    let (w, h) = (header.layer_size.0, header.layer_size.1);
    let side = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    assao_model::uniforms::check_viewport([side(w), side(h)])
        .with_context(|| format!("{}: the image is {w}x{h}", path.display()))?;
    let image = exr::prelude::read_first_flat_layer_from_file(path).with_context(unreadable)?;
    let size = image.layer_data.size;
    let mut channels = Channels::new();
    for c in &image.layer_data.channel_data.list {
        let values: Vec<f32> = c.sample_data.values_as_f32().collect();
        if values.len() != size.0 * size.1 {
            bail!(
                "{}: channel {} has {} samples for a {}x{} image (subsampled channels are not supported)",
                path.display(),
                c.name,
                values.len(),
                size.0,
                size.1
            );
        }
        channels.push((c.name.to_string(), values));
    }
    Ok((channels, [size.0 as u32, size.1 as u32]))
}

fn channel_names(channels: &Channels) -> String {
    let names: Vec<&str> = channels.iter().map(|(n, _)| n.as_str()).collect();
    names.join(", ")
}

/// The EXR channel depth is read from: R, Y, Z or D, else the only channel.
fn exr_depth(path: &Path) -> Result<(Vec<f32>, [u32; 2])> {
    let (mut channels, size) = open_exr(path)?;
    let at = ["R", "Y", "Z", "D"]
        .iter()
        .find_map(|want| channels.iter().position(|(n, _)| n == want))
        .or((channels.len() == 1).then_some(0));
    match at {
        Some(i) => Ok((channels.swap_remove(i).1, size)),
        None => bail!(
            "{}: depth is read from the EXR channel R, Y, Z or D, or from its only channel; it has {}",
            path.display(),
            channel_names(&channels)
        ),
    }
}

/// The R, G and B channels of an EXR as normals.
fn exr_normals(path: &Path) -> Result<(Vec<[f32; 3]>, [u32; 2])> {
    let (channels, size) = open_exr(path)?;
    let get = |want: &str| channels.iter().find(|(n, _)| n == want).map(|(_, v)| v);
    let (Some(r), Some(g), Some(b)) = (get("R"), get("G"), get("B")) else {
        bail!(
            "{}: normals are read from the EXR channels R, G and B; it has {}",
            path.display(),
            channel_names(&channels)
        );
    };
    let rgb = r
        .iter()
        .zip(g)
        .zip(b)
        .map(|((&r, &g), &b)| [r, g, b])
        .collect();
    Ok((rgb, size))
}

/// Warns (once each) of NaN depth, which the effect treats as sky, and of depth outside
/// [0, 1], which no depth buffer stores (±∞, negative): a dump in view units, say, not
/// device depth.
fn warn_odd_depth(path: &Path, values: &[f32], size: [u32; 2]) {
    let at = |i| pixel(i, size);
    if let Some(i) = values.iter().position(|v| v.is_nan()) {
        eprintln!(
            "warning: {}: NaN depth at pixel {}; treated as sky",
            path.display(),
            at(i)
        );
    }
    let outside = |v: &f32| !(0.0..=1.0).contains(v) && !v.is_nan();
    if let Some(i) = values.iter().position(outside) {
        eprintln!(
            "warning: {}: depth {} at pixel {} ({} pixels outside [0, 1]); --depth takes raw \
             device depth, not view-space distance",
            path.display(),
            values[i],
            at(i),
            values.iter().filter(|v| outside(v)).count()
        );
    }
}

/// A depth buffer: an EXR's R, Y, Z or D channel or its only channel (raw floats of any
/// sample type), or a 16-bit greyscale PNG (value / 65535). 8-bit images are refused: 256
/// depth levels are far too coarse.
pub fn load_depth(path: &Path) -> Result<(Vec<f32>, [u32; 2])> {
    if is_exr(path)? {
        let (values, size) = exr_depth(path)?;
        warn_odd_depth(path, &values, size);
        return Ok((values, size));
    }
    let img = open(path)?;
    let size = [img.width(), img.height()];
    let values: Vec<f32> = match &img {
        image::DynamicImage::ImageRgb32F(_) | image::DynamicImage::ImageRgba32F(_) => {
            img.to_rgba32f().pixels().map(|p| p.0[0]).collect()
        }
        image::DynamicImage::ImageLuma16(i) => {
            i.pixels().map(|p| p.0[0] as f32 / 65535.0).collect()
        }
        image::DynamicImage::ImageLumaA16(_)
        | image::DynamicImage::ImageRgb16(_)
        | image::DynamicImage::ImageRgba16(_) => img
            .to_rgba16()
            .pixels()
            .map(|p| p.0[0] as f32 / 65535.0)
            .collect(),
        other => {
            // A PNG of 1, 2 or 4 bits decodes to 8: the file's own depth is named.
            let color = other.color();
            let bits = png_bit_depth(path).map_or(
                color.bits_per_pixel() / u16::from(color.channel_count()),
                u16::from,
            );
            let unit = if bits == 1 { "bit" } else { "bits" };
            bail!(
                "{}: depth must be an EXR or a 16-bit PNG; this has {bits} {unit} per channel \
                 ({color:?} decoded), too coarse for depth",
                path.display(),
            )
        }
    };
    warn_odd_depth(path, &values, size);
    Ok((values, size))
}

/// Encoded normals: the R, G and B channels of an EXR (raw floats) or RGB of an 8- or 16-bit
/// PNG (value / max).
pub fn load_normals(path: &Path) -> Result<(Vec<[f32; 3]>, [u32; 2])> {
    let (normals, size) = if is_exr(path)? {
        exr_normals(path)?
    } else {
        let img = open(path)?;
        let size = [img.width(), img.height()];
        let rgb = img.to_rgb32f();
        (rgb.pixels().map(|p| p.0).collect(), size)
    };
    warn_odd_normals(path, &normals, size);
    Ok((normals, size))
}

/// `(x, y)` of pixel `i` (a row-major index) of an image of `size`, for warnings.
fn pixel(i: usize, size: [u32; 2]) -> String {
    format!("({}, {})", i as u32 % size[0], i as u32 / size[0])
}

/// Warns of non-finite normal components (an EXR can hold NaN and ±∞): the effect has no
/// meaningful AO for such a pixel.
fn warn_odd_normals(path: &Path, normals: &[[f32; 3]], size: [u32; 2]) {
    let odd = |n: &[f32; 3]| n.iter().any(|c| !c.is_finite());
    if let Some(i) = normals.iter().position(odd) {
        eprintln!(
            "warning: {}: normal {:?} at pixel {} is not finite ({} pixels); the AO of those \
             pixels is meaningless",
            path.display(),
            normals[i],
            pixel(i, size),
            normals.iter().filter(|n| odd(n)).count()
        );
    }
}

/// Writes one byte per pixel as greyscale: PNG, or EXR (float) by extension. Written to a
/// temporary file first and renamed ([`crate::output`]).
pub fn save_grey(path: &Path, size: [u32; 2], bytes: &[u8]) -> Result<()> {
    let format = output_format(path)?;
    // Encoded in memory, then written in one call that reports every error: `image`'s own
    // file writer buffers, and an error of the last buffer's write (a full disk) is lost
    // when the buffer is dropped, leaving a short file and a success.
    let encoded = encode_grey(size, bytes, format)
        .map_err(|e| anyhow::anyhow!("encoding {}: {e}", path.display()))?;
    crate::output::write_bytes(path, encoded)
}

/// One byte per pixel as the bytes of a greyscale image file: 8-bit PNG, or EXR of floats
/// (byte / 255 in R, G and B).
pub fn encode_grey(size: [u32; 2], bytes: &[u8], format: image::ImageFormat) -> Result<Vec<u8>> {
    let img: image::DynamicImage = if format == image::ImageFormat::OpenExr {
        let floats: Vec<f32> = bytes.iter().flat_map(|&b| [b as f32 / 255.0; 3]).collect();
        image::Rgb32FImage::from_raw(size[0], size[1], floats)
            .context("image size")?
            .into()
    } else {
        image::GrayImage::from_raw(size[0], size[1], bytes.to_vec())
            .context("image size")?
            .into()
    };
    let mut encoded = std::io::Cursor::new(Vec::new());
    // `image`'s message already includes its source's, which `{:#}` would print again.
    img.write_to(&mut encoded, format)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    Ok(encoded.into_inner())
}

/// Checks, before any work, that `path` can take an image output: a writable file name
/// ([`crate::output::check`]) with a format's extension ([`output_format`]).
pub fn check_output(path: &Path) -> Result<()> {
    crate::output::check(path)?;
    output_format(path).map(drop)
}

/// The format an image output is written in, from its extension: `.png` (8-bit grey) or
/// `.exr`; any other name is refused rather than written as PNG under it.
pub fn output_format(path: &Path) -> Result<image::ImageFormat> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(image::ImageFormat::Png),
        Some("exr") => Ok(image::ImageFormat::OpenExr),
        _ => bail!(
            "{}: an image output is PNG (name it .png, 8-bit grey) or EXR (.exr)",
            path.display()
        ),
    }
}

const GUTTER: u32 = 2;
/// The largest sheet [`grid`] lays out: 2²⁸ pixels (a 256 MiB greyscale image).
const MAX_SHEET_PIXELS: u64 = 1 << 28;

/// The size of the grid [`grid`] makes of `count` tiles of `tile` in `columns` columns, or an
/// error naming `--size` when the sheet would exceed [`MAX_SHEET_PIXELS`].
pub fn grid_size(tile: [u32; 2], count: usize, columns: u32) -> Result<[u32; 2]> {
    let columns = u64::from(columns.max(1));
    let rows = (count as u64).div_ceil(columns);
    let side = |n: u64, t: u32| n * u64::from(t) + (n + 1) * u64::from(GUTTER);
    let (w, h) = (side(columns, tile[0]), side(rows, tile[1]));
    if w * h > MAX_SHEET_PIXELS {
        bail!(
            "--size {}x{}: the sheet of {columns}×{rows} tiles would be {w}x{h} pixels, over {MAX_SHEET_PIXELS}; use a smaller --size",
            tile[0],
            tile[1]
        );
    }
    Ok([w as u32, h as u32])
}

/// Lays tiles (all `tile` sized, row-major) out in a grid with a 2-pixel grey gutter.
pub fn grid(tiles: &[Vec<u8>], tile: [u32; 2], columns: u32) -> Result<(Vec<u8>, [u32; 2])> {
    let size = grid_size(tile, tiles.len(), columns)?;
    let [w, t] = [size[0] as usize, tile[0] as usize];
    let mut out = vec![96u8; w * size[1] as usize];
    for (i, tile_bytes) in tiles.iter().enumerate() {
        let (c, r) = (i % columns as usize, i / columns as usize);
        let x0 = (GUTTER as usize) + c * (t + GUTTER as usize);
        let y0 = (GUTTER as usize) + r * (tile[1] as usize + GUTTER as usize);
        for (y, src) in tile_bytes.chunks_exact(t).enumerate() {
            let at = (y0 + y) * w + x0;
            out[at..at + t].copy_from_slice(src);
        }
    }
    Ok((out, size))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_places_tiles_between_gutters_and_refuses_a_sheet_too_large() {
        let tiles = vec![vec![1u8; 6], vec![2u8; 6], vec![3u8; 6]];
        let (bytes, size) = grid(&tiles, [3, 2], 2).unwrap();
        // 2 columns × 2 rows of 3×2 tiles with 2-pixel gutters.
        assert_eq!(size, [2 * 3 + 3 * 2, 2 * 2 + 3 * 2]);
        let at = |x: u32, y: u32| bytes[(y * size[0] + x) as usize];
        assert_eq!((at(2, 2), at(4, 3), at(7, 2), at(2, 6)), (1, 1, 2, 3));
        assert_eq!((at(0, 0), at(5, 2), at(7, 6)), (96, 96, 96));
        // 5 × 7 tiles of 16384² would overflow u32 pixel counts: an error naming --size.
        let e = grid_size([16384, 16384], 35, 5).unwrap_err().to_string();
        assert!(e.starts_with("--size 16384x16384"), "{e}");
    }
}
