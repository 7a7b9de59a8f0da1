//! The handlebars templates: loading (embedded or from a directory), strict rendering with no
//! escaping, and a source map from every rendered line back to its template file and line.
//!
//! The source map works by construction: before registration, every template line that emits
//! text gets an invisible marker `\u{1}FILE:LINE\u{2}`; after rendering the markers are stripped
//! and remembered per output line. Lines that only hold block tags (`{{#if}}`, `{{/if}}`,
//! `{{else}}`, `{{> partial}}`, comments) are left unmarked so handlebars still treats them as
//! standalone and removes them. Output lines without a marker (text produced by a `{{{value}}}`
//! spanning several lines) belong to the last marked line.

use crate::Error;
use std::collections::BTreeMap;
use std::path::Path;

/// Every template file, in a fixed order. The first part of each name is the partial name.
pub const TEMPLATE_FILES: &[&str] = &[
    "common.wgsl.hbs",
    "view.wgsl.hbs",
    "edges.wgsl.hbs",
    "fragment.wgsl.hbs",
    "bilinear.wgsl.hbs",
    "supplied_normal.wgsl.hbs",
    "non_smart_blur.wgsl.hbs",
    "prepare_depths.wgsl.hbs",
    "depth_mip.wgsl.hbs",
    "generate.wgsl.hbs",
    "importance.wgsl.hbs",
    "blur.wgsl.hbs",
    "apply.wgsl.hbs",
];

const EMBEDDED: &[&str] = &[
    include_str!("../templates/common.wgsl.hbs"),
    include_str!("../templates/view.wgsl.hbs"),
    include_str!("../templates/edges.wgsl.hbs"),
    include_str!("../templates/fragment.wgsl.hbs"),
    include_str!("../templates/bilinear.wgsl.hbs"),
    include_str!("../templates/supplied_normal.wgsl.hbs"),
    include_str!("../templates/non_smart_blur.wgsl.hbs"),
    include_str!("../templates/prepare_depths.wgsl.hbs"),
    include_str!("../templates/depth_mip.wgsl.hbs"),
    include_str!("../templates/generate.wgsl.hbs"),
    include_str!("../templates/importance.wgsl.hbs"),
    include_str!("../templates/blur.wgsl.hbs"),
    include_str!("../templates/apply.wgsl.hbs"),
];

const MARK_START: char = '\u{1}';
const MARK_END: char = '\u{2}';

/// Where a line of generated WGSL came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SourceLocation {
    pub file: &'static str,
    /// 1-based.
    pub line: usize,
}

/// Rendered WGSL plus, for each of its lines, the template line that produced it.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub text: String,
    pub lines: Vec<SourceLocation>,
    /// The directory the templates came from (`templates` for the embedded ones), for
    /// naming a line's file in errors.
    pub dir: String,
}

impl Rendered {
    /// The template location of a 1-based line of the rendered text.
    pub fn location(&self, line: usize) -> Option<&SourceLocation> {
        self.lines.get(line.checked_sub(1)?)
    }
}

/// A registered set of templates.
pub struct TemplateSet {
    registry: handlebars::Handlebars<'static>,
    /// Raw sources, by file name, for hashing (`--check`).
    sources: BTreeMap<&'static str, String>,
    /// Where the files came from, as errors name it.
    dir: String,
}

impl TemplateSet {
    /// The templates compiled into this crate from the repository's `templates/`.
    pub fn embedded() -> Result<Self, Error> {
        Self::from_sources(
            "templates",
            TEMPLATE_FILES
                .iter()
                .copied()
                .zip(EMBEDDED.iter().map(|s| s.to_string())),
        )
    }

    /// Templates read from a directory holding every file of [`TEMPLATE_FILES`].
    pub fn from_dir(dir: &Path) -> Result<Self, Error> {
        let mut sources = Vec::new();
        for name in TEMPLATE_FILES {
            let path = dir.join(name);
            let text = std::fs::read_to_string(&path).map_err(|e| Error::Io {
                path: path.display().to_string(),
                error: e,
            })?;
            sources.push((*name, text));
        }
        Self::from_sources(&dir.display().to_string(), sources)
    }

    fn from_sources(
        dir: &str,
        sources: impl IntoIterator<Item = (&'static str, String)>,
    ) -> Result<Self, Error> {
        let in_dir = |name: &str| format!("{dir}/{name}");
        let mut registry = handlebars::Handlebars::new();
        registry.set_strict_mode(true);
        registry.register_escape_fn(handlebars::no_escape);
        let mut raw = BTreeMap::new();
        for (index, (name, text)) in sources.into_iter().enumerate() {
            // Before handlebars parses it: parsing recurses too.
            if let Some((line, message)) = unsupported_construct(&text) {
                return Err(Error::Template {
                    file: in_dir(name),
                    line,
                    message,
                });
            }
            registry
                .register_template_string(partial_name(name), instrument(index, &text))
                .map_err(|e| Error::Template {
                    file: in_dir(name),
                    line: e.pos().map_or(0, |(line, _)| line),
                    message: e.reason().to_string(),
                })?;
            raw.insert(name, text);
        }
        if let Some((name, line, message)) = partial_cycle(&raw) {
            return Err(Error::Template {
                file: in_dir(name),
                line,
                message,
            });
        }
        Ok(TemplateSet {
            registry,
            sources: raw,
            dir: dir.to_owned(),
        })
    }

    /// The raw template sources by file name.
    pub fn sources(&self) -> &BTreeMap<&'static str, String> {
        &self.sources
    }

    /// Renders template `file` with `context` and strips the markers into a source map.
    pub fn render(&self, file: &str, context: &impl serde::Serialize) -> Result<Rendered, Error> {
        let text = self
            .registry
            .render(partial_name(file), context)
            .map_err(|e| {
                let file = e.template_name.clone().map_or_else(
                    || file.to_owned(),
                    |p| file_of_partial(&p).map_or(p, str::to_owned),
                );
                Error::Template {
                    file: format!("{}/{file}", self.dir),
                    line: e.line_no.unwrap_or(0),
                    message: e.reason().to_string(),
                }
            })?;
        Ok(strip_markers(&text, &self.dir))
    }
}

/// The name a template file is registered under, and included by as a partial: its stem
/// (`edges` for `edges.wgsl.hbs`).
fn partial_name(file: &str) -> &str {
    file.split('.').next().unwrap_or(file)
}

/// The file of [`TEMPLATE_FILES`] registered as partial `partial`.
fn file_of_partial(partial: &str) -> Option<&'static str> {
    TEMPLATE_FILES
        .iter()
        .copied()
        .find(|f| partial_name(f) == partial)
}

/// Every handlebars tag of `text` with its 1-based line: what follows `{{` (and the further
/// `{` of a triple stash, a `~` and spaces), to the end of the line.
fn tags(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines().enumerate().flat_map(|(i, line)| {
        line.split("{{").skip(1).map(move |rest| {
            let tag = rest
                .trim_start_matches('{')
                .trim_start_matches('~')
                .trim_start();
            (i + 1, tag)
        })
    })
}

/// What a partial tag (`> name`, or `#> name` for a partial block) names, trimmed; `None`
/// for any other tag.
fn partial_of(tag: &str) -> Option<&str> {
    let tag = tag.strip_prefix('#').unwrap_or(tag).trim_start();
    tag.strip_prefix('>').map(str::trim_start)
}

/// The partials a template includes (`{{> name}}`, `{{~> name}}`, and partial blocks
/// `{{#> name}}`), with their 1-based lines.
fn includes(text: &str) -> Vec<(&str, usize)> {
    tags(text)
        .filter_map(|(line, tag)| {
            let after = partial_of(tag)?;
            let end = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
                .unwrap_or(after.len());
            Some((&after[..end], line))
        })
        .collect()
}

/// The deepest block nesting a template may have. Handlebars parses and renders blocks by
/// recursion, so thousands of levels overflow the stack; the templates here nest 3 deep.
const MAX_NESTING: usize = 32;

/// What handlebars could recurse on without end or too deep, which the templates do not
/// need: inline partials (`{{#*inline}}`, which may include themselves), dynamic partials
/// (`{{> (expr)}}`, whose target is not known before rendering) and blocks nested deeper than
/// [`MAX_NESTING`] (each `{{else if}}` of a chain counts as one more level, as handlebars nests
/// it). The 1-based line and a message.
fn unsupported_construct(text: &str) -> Option<(usize, String)> {
    // Levels each open block adds: 1, plus 1 for each `else <helper>` of its chain.
    let mut open: Vec<usize> = Vec::new();
    for (line, tag) in tags(text) {
        if tag.starts_with("#*") {
            return Some((
                line,
                "inline partials (`{{#*inline}}`) are not supported: write the text where it is used, or in one of the template files as a partial".into(),
            ));
        }
        if partial_of(tag).is_some_and(|p| p.starts_with('(')) {
            return Some((
                line,
                "dynamic partials (`{{> (...)}}`) are not supported: name the partial".into(),
            ));
        }
        if tag.starts_with('!') {
            continue;
        }
        if tag.starts_with('#') {
            open.push(1);
        } else if tag.starts_with('/') {
            open.pop();
        } else if let Some(after) = tag.strip_prefix("else") {
            let helper = after.trim_start();
            if !helper.is_empty() && !helper.starts_with('}') && !helper.starts_with('~') {
                if let Some(top) = open.last_mut() {
                    *top += 1;
                }
            }
        }
        let depth: usize = open.iter().sum();
        if depth > MAX_NESTING {
            return Some((
                line,
                format!("blocks nest {depth} deep here, more than the {MAX_NESTING} supported (count each `else if` of a chain as one level)"),
            ));
        }
    }
    None
}

/// A template that includes itself through its partials (handlebars would recurse until the
/// stack overflows): the file, the line of the include that closes the cycle, and a message.
fn partial_cycle(
    sources: &BTreeMap<&'static str, String>,
) -> Option<(&'static str, usize, String)> {
    // Depth-first from every file, with the current path on a stack.
    fn visit(
        file: &'static str,
        sources: &BTreeMap<&'static str, String>,
        path: &mut Vec<&'static str>,
        done: &mut Vec<&'static str>,
    ) -> Option<(&'static str, usize, String)> {
        if done.contains(&file) {
            return None;
        }
        path.push(file);
        for (partial, line) in includes(&sources[file]) {
            let Some(next) = file_of_partial(partial).filter(|f| sources.contains_key(f)) else {
                continue;
            };
            if let Some(start) = path.iter().position(|f| *f == next) {
                let cycle: Vec<&str> = path[start..].iter().copied().chain([next]).collect();
                return Some((
                    file,
                    line,
                    format!(
                        "partial `{partial}` includes itself ({}); recursive partials are not supported",
                        cycle.join(" -> ")
                    ),
                ));
            }
            if let Some(found) = visit(next, sources, path, done) {
                return Some(found);
            }
        }
        path.pop();
        done.push(file);
        None
    }
    let (mut path, mut done) = (Vec::new(), Vec::new());
    sources
        .keys()
        .find_map(|f| visit(f, sources, &mut path, &mut done))
}

/// A line that only holds block-level handlebars tags (and so must stay standalone).
fn is_tag_only(line: &str) -> bool {
    let t = line.trim();
    if t.is_empty() {
        return true;
    }
    if !(t.starts_with("{{") && t.ends_with("}}")) || t.matches("{{").count() != 1 {
        return false;
    }
    let inner = t.trim_start_matches('{').trim_start_matches('~');
    inner.starts_with('#')
        || inner.starts_with('/')
        || inner.starts_with('!')
        || inner.starts_with('>')
        || inner.starts_with("else")
}

fn instrument(file_index: usize, text: &str) -> String {
    let mut out = String::with_capacity(text.len() * 2);
    for (i, line) in text.lines().enumerate() {
        if !is_tag_only(line) {
            out.push(MARK_START);
            out.push_str(&format!("{file_index}:{}", i + 1));
            out.push(MARK_END);
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

fn strip_markers(text: &str, dir: &str) -> Rendered {
    let mut clean = String::with_capacity(text.len());
    let mut lines = Vec::new();
    let mut last = SourceLocation {
        file: TEMPLATE_FILES[0],
        line: 0,
    };
    for line in text.split_inclusive('\n') {
        let mut rest = line;
        let mut first: Option<SourceLocation> = None;
        while let Some(start) = rest.find(MARK_START) {
            clean.push_str(&rest[..start]);
            let after = &rest[start + 1..];
            let end = after.find(MARK_END).unwrap_or(after.len());
            if first.is_none() {
                first = parse_marker(&after[..end]);
            }
            rest = after.get(end + 1..).unwrap_or("");
        }
        clean.push_str(rest);
        if let Some(loc) = first {
            last = loc;
        }
        lines.push(last.clone());
    }
    Rendered {
        text: clean,
        lines,
        dir: dir.to_owned(),
    }
}

fn parse_marker(text: &str) -> Option<SourceLocation> {
    let (file, line) = text.split_once(':')?;
    Some(SourceLocation {
        file: TEMPLATE_FILES.get(file.parse::<usize>().ok()?)?,
        line: line.parse().ok()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_round_trip() {
        let r = strip_markers(
            "\u{1}3:7\u{2}fn a() {}\n  more\n\u{1}4:2\u{2}x\n",
            "templates",
        );
        assert_eq!(r.text, "fn a() {}\n  more\nx\n");
        assert_eq!(r.lines[0].line, 7);
        assert_eq!(r.lines[1].line, 7);
        assert_eq!(r.lines[2].file, TEMPLATE_FILES[4]);
    }

    #[test]
    fn block_tags_stay_standalone() {
        assert!(is_tag_only("{{#if f.halo}}"));
        assert!(is_tag_only("  {{/if}}"));
        assert!(is_tag_only("{{> common}}"));
        assert!(!is_tag_only("{{{bindings}}}"));
        assert!(!is_tag_only("let x = {{k.a}};"));
    }
}
