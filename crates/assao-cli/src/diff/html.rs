//! `assao diff --html DIR`: the comparison as one self-contained page, `DIR/index.html`: the
//! summary counts, then per preset and scene the OLD and NEW AO and their difference side by
//! side, then the text diff of every changed file. The images are PNGs inside the page
//! (`data:` URLs) and the styles are inline, so the file can be mailed or attached to a CI run
//! and opened anywhere. A script marks the page once every image has decoded
//! (`<p id="status">`), which the tests read back from a headless browser.

use crate::images::encode_grey;
use crate::markup::escape;
use anyhow::{Context as _, Result};
use std::fmt::Write as _;
use std::path::Path;

/// One changed, added or removed file.
pub struct FileSection {
    pub file: String,
    pub what: String,
    /// The unified diff (text targets), if there is one.
    pub diff: Option<String>,
}

/// One preset on one scene.
pub struct RenderRow {
    pub preset: String,
    pub scene: String,
    /// How it was rendered, when not compute with supplied normals.
    pub path: String,
    pub rmse: f64,
    pub max: u8,
    pub differing: usize,
    pub pixels: usize,
    /// 8-bit grey images: OLD's AO, NEW's AO, |NEW − OLD| × 8.
    pub old: Vec<u8>,
    pub new: Vec<u8>,
    pub difference: Vec<u8>,
}

/// What the page shows.
#[derive(Default)]
pub struct Page {
    pub old: String,
    pub new: String,
    /// The report's summary lines (file counts, render counts, the verdict).
    pub summary: Vec<String>,
    /// Lines about presets that were not rendered or whose definitions differ.
    pub notes: Vec<String>,
    pub files: Vec<FileSection>,
    pub size: [u32; 2],
    pub renders: Vec<RenderRow>,
}

/// Writes `dir/index.html` (atomically; `dir` is created).
pub fn write(dir: &Path, page: &Page) -> Result<()> {
    let path = dir.join("index.html");
    crate::output::write_bytes(&path, render(page)?)
}

const STYLE: &str = "body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222}\
h1{font-size:20px}h2{font-size:17px;margin-top:1.5em}code,pre{font:12px/1.35 monospace}\
table{border-collapse:collapse}td,th{padding:3px 8px;border-bottom:1px solid #ddd;text-align:left;vertical-align:middle}\
td.n{text-align:right}img{image-rendering:pixelated;border:1px solid #999;display:block}\
pre{background:#f6f6f6;padding:6px;overflow-x:auto}\
.add{background:#e6ffec}.del{background:#ffebe9}.hunk{color:#0550ae}\
details{margin:4px 0}summary{cursor:pointer}#status{color:#555}";

/// Sets `#status` once every image has decoded (or says which did not).
const SCRIPT: &str = "window.addEventListener('load',()=>{const i=[...document.images];\
const bad=i.filter(x=>!(x.complete&&x.naturalWidth>0));\
document.getElementById('status').textContent=bad.length?`${bad.length} of ${i.length} images did not decode`:`all ${i.length} images decoded`;});";

fn render(page: &Page) -> Result<String> {
    let mut h = String::new();
    let (w, hh) = (page.size[0], page.size[1]);
    // Small renders are shown at twice their size, larger ones as they are.
    let scale = if w <= 256 { 2 } else { 1 };
    write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>assao diff: {} → {}</title><style>{STYLE}</style></head><body>",
        escape(&page.old),
        escape(&page.new)
    )?;
    write!(
        h,
        "<h1>assao diff</h1><p>OLD <code>{}</code><br>NEW <code>{}</code></p><ul>",
        escape(&page.old),
        escape(&page.new)
    )?;
    for line in &page.summary {
        write!(h, "<li>{}</li>", escape(line))?;
    }
    h.push_str("</ul>");
    for line in &page.notes {
        write!(h, "<p>{}</p>", escape(line))?;
    }
    if !page.renders.is_empty() {
        write!(
            h,
            "<h2>Renders</h2><p>{w}×{hh} per scene, shown at {scale}×; difference = |NEW − OLD| × 8 in 1/255 steps.</p>"
        )?;
        let (differ, same): (Vec<&RenderRow>, Vec<&RenderRow>) =
            page.renders.iter().partition(|r| r.differing > 0);
        write!(h, "<h3>Renders that differ ({})</h3>", differ.len())?;
        render_table(&mut h, page.size, scale, &differ)?;
        write!(
            h,
            "<details><summary>Identical renders ({})</summary>",
            same.len()
        )?;
        render_table(&mut h, page.size, scale, &same)?;
        h.push_str("</details>");
    }
    write!(h, "<h2>Changed files ({})</h2>", page.files.len())?;
    for f in &page.files {
        write!(
            h,
            "<details open><summary><code>{}</code>: {}</summary>",
            escape(&f.file),
            escape(&f.what)
        )?;
        if let Some(diff) = f.diff.as_deref().filter(|d| !d.is_empty()) {
            h.push_str("<pre>");
            for line in diff.lines() {
                let class = match line.as_bytes().first() {
                    Some(b'+') if !line.starts_with("+++") => "add",
                    Some(b'-') if !line.starts_with("---") => "del",
                    Some(b'@') => "hunk",
                    _ => "",
                };
                if class.is_empty() {
                    writeln!(h, "{}", escape(line))?;
                } else {
                    writeln!(h, "<span class=\"{class}\">{}</span>", escape(line))?;
                }
            }
            h.push_str("</pre>");
        }
        h.push_str("</details>");
    }
    write!(
        h,
        "<p id=\"status\">images not decoded yet</p><script>{SCRIPT}</script></body></html>"
    )?;
    Ok(h)
}

/// A table of renders, one row each: the numbers, then OLD, NEW and the difference.
fn render_table(h: &mut String, size: [u32; 2], scale: u32, rows: &[&RenderRow]) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    h.push_str(
        "<table><tr><th>preset</th><th>scene</th><th>RMSE</th><th>max</th><th>differing</th>\
         <th>OLD</th><th>NEW</th><th>difference</th></tr>",
    );
    for r in rows {
        write!(
            h,
            "<tr><td>{}{}</td><td>{}</td><td class=\"n\">{:.4}</td><td class=\"n\">{}</td><td class=\"n\">{}/{}</td>",
            escape(&r.preset),
            escape(&r.path),
            escape(&r.scene),
            r.rmse,
            r.max,
            r.differing,
            r.pixels
        )?;
        for (what, bytes) in [
            ("OLD", &r.old),
            ("NEW", &r.new),
            ("difference", &r.difference),
        ] {
            write!(
                h,
                "<td><img alt=\"{what}: {} on {}\" width=\"{}\" height=\"{}\" src=\"data:image/png;base64,{}\"></td>",
                escape(&r.preset),
                escape(&r.scene),
                size[0] * scale,
                size[1] * scale,
                base64(&encode_grey(size, bytes, image::ImageFormat::Png)
                    .context("encoding a render as PNG")?)
            )?;
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
    Ok(())
}

/// Standard base64 (RFC 4648, with padding), for `data:` URLs.
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648s_examples() {
        for (plain, encoded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), encoded);
        }
    }
}
