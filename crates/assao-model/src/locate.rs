//! Where each field of a RON document is: a small tolerant scanner that records, for every
//! `name: value` of a struct, every `"key": value` of a map and every element of a list, its
//! path (`camera.near`, `primitives[2].radius`, `inline_presets.soft`) and the span from the
//! name (or the element's first character) to the value's last character. It reads any text
//! without failing, so that errors of malformed files can be given a field too. Every RON
//! input of the toolkit (engine manifests here, scene files in `assao-reference`) locates its
//! errors with it.
//!
//! Lines and columns are 1-based and count characters, as ron's error positions do.

use ron::error::{Error, SpannedError};

/// (line, column).
pub type Pos = (usize, usize);

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entry {
    pub path: String,
    pub depth: usize,
    pub start: Pos,
    /// Inclusive.
    pub end: Pos,
    /// Where the value starts (after `name:`).
    pub value_start: Pos,
    /// Byte range of the value in the source.
    pub value_bytes: (usize, usize),
}

#[derive(Debug, Default)]
pub struct SpanIndex {
    pub entries: Vec<Entry>,
    /// Where the top-level value starts, (1, 1) for an empty document.
    pub root: Pos,
    /// (start, end) of every token, in order.
    tokens: Vec<(Pos, Pos)>,
}

/// The byte-order mark some editors (on Windows) put before a text: not RON, nor CSV.
pub const BOM: char = '\u{feff}';

/// `text` without a leading [`BOM`], which every RON parser of the toolkit skips, so that
/// positions count from after it.
pub fn without_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// Deeper nesting is not indexed (ron refuses it anyway).
const MAX_DEPTH: usize = 128;

impl SpanIndex {
    pub fn scan(source: &str) -> SpanIndex {
        let tokens = tokenize(source);
        let mut scanner = Scanner {
            tokens: &tokens,
            at: 0,
            last_end: (1, 1),
            last_end_byte: 0,
            nesting: 0,
            entries: Vec::new(),
        };
        scanner.skip_attributes();
        let root = scanner.peek().map_or((1, 1), |t| t.start);
        scanner.value("", 0);
        SpanIndex {
            entries: scanner.entries,
            root,
            tokens: tokens.iter().map(|t| (t.start, t.end)).collect(),
        }
    }

    /// `at`, or if it falls between tokens (ron reports some errors at the blank before a
    /// value), the start of the next token.
    pub fn snap(&self, at: Pos) -> Pos {
        match self.tokens.iter().find(|&&(_, end)| end >= at) {
            Some(&(start, _)) if start > at => start,
            _ => at,
        }
    }

    /// The first entry with this path.
    pub fn find(&self, path: &str) -> Option<&Entry> {
        self.entries.iter().find(|e| e.path == path)
    }

    /// Where `path` is, or the nearest enclosing entry that exists (a defaulted field has
    /// no text of its own), or the document's start.
    pub fn position_of(&self, path: &str) -> Pos {
        let mut p = path;
        loop {
            if let Some(e) = self.find(p) {
                return e.start;
            }
            match p.rfind(['.', '[']) {
                Some(cut) => p = &p[..cut],
                None => return self.root,
            }
        }
    }

    /// The deepest entry whose span contains `at`.
    pub fn innermost(&self, at: Pos) -> Option<&Entry> {
        self.entries
            .iter()
            .filter(|e| e.start <= at && at <= e.end)
            .max_by_key(|e| e.depth)
    }

    /// Where a ron error is and which field it is about: a missing field at the struct that
    /// lacks it (ron points at the closing bracket), anything else at ron's position (or the
    /// next token, when that falls between tokens) in the innermost field around it.
    pub fn ron_error(&self, e: &SpannedError) -> LocatedRonError {
        let at = self.snap((e.span.start.line, e.span.start.col));
        // Past the last token (a document cut off after `name:`), the field is the one the
        // last token belongs to.
        let inner = self.innermost(at).or_else(|| {
            let &(_, last) = self.tokens.last()?;
            (at > last).then(|| self.innermost(last)).flatten()
        });
        let inner_path = inner.map(|e| e.path.clone());
        let list = |names: &[&str]| {
            names
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (at, field, message) = match &e.code {
            Error::MissingStructField { field, .. } => (
                inner.map_or(self.root, |e| e.start),
                Some(match &inner_path {
                    Some(p) => child_path(p, field),
                    None => field.to_string(),
                }),
                "missing".to_owned(),
            ),
            Error::NoSuchStructField {
                expected, found, ..
            } => (
                at,
                inner_path,
                format!(
                    "unknown field `{found}`; expected one of {}",
                    list(expected)
                ),
            ),
            Error::DuplicateStructField { .. } => (at, inner_path, "given twice".to_owned()),
            Error::NoSuchEnumVariant {
                expected, found, ..
            } => (
                at,
                inner_path,
                format!(
                    "unknown variant `{found}`; expected one of {}",
                    list(expected)
                ),
            ),
            // The messages that would name one of the toolkit's Rust types name the RON form.
            Error::ExpectedDifferentStructName { found, .. } => (
                at,
                inner_path,
                format!(
                    "expected `(` opening a struct (its name may be left out), found `{found}`"
                ),
            ),
            Error::ExpectedNamedStructLike(_) => (at, inner_path, "expected `(`".to_owned()),
            Error::InvalidValueForType { expected, found } => (
                at,
                inner_path,
                format!("expected {} but found {found}", user_type(expected)),
            ),
            code => (at, inner_path, code.to_string()),
        };
        LocatedRonError { at, field, message }
    }

    /// An error at the field `path` (at its name; the document's start if it has no such field).
    pub fn at(&self, file: &str, path: &str, message: impl Into<String>) -> LocatedError {
        LocatedError::new(file, self.position_of(path), Some(path), message)
    }

    /// A ron error of this document, at the innermost field around it ([`Self::ron_error`]).
    pub fn located(&self, file: &str, e: &SpannedError) -> LocatedError {
        let l = self.ron_error(e);
        LocatedError {
            file: file.to_owned(),
            line: l.at.0,
            column: l.at.1,
            field: l.field.filter(|f| !f.is_empty()),
            message: l.message,
        }
    }
}

/// serde's name of an expected type (`struct RawEngine`, `enum Quality`) as the RON a user
/// writes: the toolkit's type names mean nothing in a preset file.
fn user_type(expected: &str) -> String {
    if expected.starts_with("struct ") || expected.starts_with("tuple struct ") {
        "a struct `( ... )`".to_owned()
    } else if expected.starts_with("enum ") {
        "one of the field's variants".to_owned()
    } else {
        expected.to_owned()
    }
}

/// A RON input of the toolkit (a preset, a scene, an engine manifest, a bundle manifest) that
/// could not be used: the file as the caller names it, the 1-based line and column, the
/// field's path where there is one (`settings.radius`, `primitives[2].radius`), and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {}{message}", field.as_ref().map(|f| format!("field `{f}`: ")).unwrap_or_default())]
pub struct LocatedError {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub field: Option<String>,
    pub message: String,
}

impl LocatedError {
    pub fn new(file: &str, at: Pos, field: Option<&str>, message: impl Into<String>) -> Self {
        LocatedError {
            file: file.to_owned(),
            line: at.0,
            column: at.1,
            field: field.map(str::to_owned),
            message: message.into(),
        }
    }
}

/// Parses one RON document of the toolkit: a leading [`BOM`] is skipped and `Option` fields
/// may leave out `Some(...)`; an error is located at its field ([`SpanIndex::located`]).
pub fn parse_ron<T: serde::de::DeserializeOwned>(
    file: &str,
    source: &str,
) -> Result<T, LocatedError> {
    parse_ron_with_hint(file, source, |_, _| {})
}

/// [`parse_ron`], with `hint` given ron's error and the located one to reword (a scene's vector
/// fields say how a vector is written).
pub fn parse_ron_with_hint<T: serde::de::DeserializeOwned>(
    file: &str,
    source: &str,
    hint: impl Fn(&Error, &mut LocatedError),
) -> Result<T, LocatedError> {
    let source = without_bom(source);
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(source)
        .map_err(|e| {
            let mut located = SpanIndex::scan(source).located(file, &e);
            hint(&e.code, &mut located);
            located
        })
}

/// A ron error as the toolkit reports it (see [`SpanIndex::ron_error`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LocatedRonError {
    pub at: Pos,
    /// The field's path, `None` outside every field.
    pub field: Option<String>,
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Ident(String),
    /// A plain `"..."` string, its text between the quotes (a map key).
    Str(String),
    Punct(char),
    /// Numbers, other strings, characters and anything unexpected.
    Atom,
}

#[derive(Clone, Debug)]
struct Token {
    kind: Kind,
    start: Pos,
    end: Pos,
    /// Byte range in the source.
    bytes: (usize, usize),
}

struct Scanner<'t> {
    tokens: &'t [Token],
    at: usize,
    last_end: Pos,
    last_end_byte: usize,
    /// Open brackets around the current token.
    nesting: usize,
    entries: Vec<Entry>,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.at)
    }

    fn peek_kind(&self, ahead: usize) -> Option<&Kind> {
        self.tokens.get(self.at + ahead).map(|t| &t.kind)
    }

    fn bump(&mut self) {
        if let Some(t) = self.tokens.get(self.at) {
            self.last_end = t.end;
            self.last_end_byte = t.bytes.1;
            self.at += 1;
        }
    }

    fn is_punct(&self, ahead: usize, c: char) -> bool {
        self.peek_kind(ahead) == Some(&Kind::Punct(c))
    }

    /// `#![enable(...)]` lines before the value.
    fn skip_attributes(&mut self) {
        while self.is_punct(0, '#') {
            self.bump();
            if self.is_punct(0, '!') {
                self.bump();
            }
            if self.is_punct(0, '[') {
                self.skip_group('[', ']');
            }
        }
    }

    /// Skips a balanced group starting at `open`.
    fn skip_group(&mut self, open: char, close: char) {
        let mut level = 0usize;
        while let Some(t) = self.peek() {
            let kind = t.kind.clone();
            self.bump();
            if kind == Kind::Punct(open) {
                level += 1;
            } else if kind == Kind::Punct(close) {
                level = level.saturating_sub(1);
                if level == 0 {
                    return;
                }
            }
        }
    }

    /// One value at `path`; consumes nothing if the next token cannot start one.
    fn value(&mut self, path: &str, depth: usize) {
        if self.nesting > MAX_DEPTH {
            self.bump();
            return;
        }
        self.nesting += 1;
        match self.peek_kind(0) {
            Some(Kind::Ident(_)) if self.is_punct(1, '(') => {
                self.bump();
                self.parens(path, depth);
            }
            Some(Kind::Punct('(')) => self.parens(path, depth),
            Some(Kind::Punct('[')) => self.list(path, depth),
            Some(Kind::Punct('{')) => self.map(path, depth),
            Some(Kind::Ident(_) | Kind::Str(_) | Kind::Atom) => self.bump(),
            _ => {}
        }
        self.nesting -= 1;
    }

    /// `( ... )`: named fields (recorded), or tuple elements and `Some(..)` contents (part of
    /// the enclosing entry).
    fn parens(&mut self, path: &str, depth: usize) {
        self.named(path, depth, ')', false);
    }

    /// `{ ... }`: each `key: value` recorded as `path.key` (a string key without its quotes).
    fn map(&mut self, path: &str, depth: usize) {
        self.named(path, depth, '}', true);
    }

    /// A bracketed group up to `close` whose `name: value` entries are recorded as
    /// `path.name` (string names too where `string_keys`); anything else is an element of the
    /// enclosing entry.
    fn named(&mut self, path: &str, depth: usize, close: char, string_keys: bool) {
        self.bump();
        while let Some(t) = self.peek() {
            let start = t.start;
            let name = match &t.kind {
                Kind::Punct(c) if *c == close => {
                    self.bump();
                    return;
                }
                Kind::Punct(',') => {
                    self.bump();
                    continue;
                }
                Kind::Ident(name) => Some(name),
                Kind::Str(key) if string_keys => Some(key),
                _ => None,
            };
            match name {
                Some(name) if self.is_punct(1, ':') => {
                    let child = child_path(path, name);
                    self.bump();
                    self.bump();
                    self.recorded(child, start, depth + 1);
                }
                _ => self.element(path, depth),
            }
        }
    }

    /// `[ ... ]`, each element recorded as `path[i]`.
    fn list(&mut self, path: &str, depth: usize) {
        self.bump();
        let mut index = 0;
        while let Some(t) = self.peek() {
            let start = t.start;
            match t.kind {
                Kind::Punct(']') => {
                    self.bump();
                    return;
                }
                Kind::Punct(',') => self.bump(),
                _ => {
                    self.recorded(format!("{path}[{index}]"), start, depth + 1);
                    index += 1;
                }
            }
        }
    }

    fn recorded(&mut self, path: String, start: Pos, depth: usize) {
        let slot = self.entries.len();
        let (value_start, value_byte) = self
            .peek()
            .map_or((self.last_end, self.last_end_byte), |t| {
                (t.start, t.bytes.0)
            });
        self.entries.push(Entry {
            path: path.clone(),
            depth,
            start,
            end: start,
            value_start,
            value_bytes: (value_byte, value_byte),
        });
        self.element(&path, depth);
        let entry = &mut self.entries[slot];
        entry.end = self.last_end.max(start);
        entry.value_bytes.1 = self.last_end_byte.max(value_byte);
    }

    /// A value, making progress even on a token that cannot start one.
    fn element(&mut self, path: &str, depth: usize) {
        let before = self.at;
        self.value(path, depth);
        if self.at == before {
            self.bump();
        }
    }
}

fn child_path(parent: &str, name: &str) -> String {
    if parent.is_empty() {
        name.to_owned()
    } else {
        format!("{parent}.{name}")
    }
}

fn tokenize(source: &str) -> Vec<Token> {
    let (byte_of, chars): (Vec<usize>, Vec<char>) = source.char_indices().unzip();
    let byte = |i: usize| byte_of.get(i).copied().unwrap_or(source.len());
    let mut positions = Vec::with_capacity(chars.len() + 1);
    let (mut line, mut col) = (1, 1);
    for &c in &chars {
        positions.push((line, col));
        if c == '\n' {
            (line, col) = (line + 1, 1);
        } else {
            col += 1;
        }
    }
    positions.push((line, col));

    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let next = chars.get(i + 1).copied();
        let kind = if c.is_whitespace() {
            i += 1;
            continue;
        } else if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            continue;
        } else if c == '/' && next == Some('*') {
            i = skip_block_comment(&chars, i);
            continue;
        } else if let Some(end) = string_end(&chars, i) {
            i = end;
            let text: String = chars[start..end].iter().collect();
            if c == '"' && end >= start + 2 && chars[end - 1] == '"' {
                // The key as serde sees it: escapes (`\u{6f}`, `\"`) decoded, so that a
                // path built from a deserialized key finds it.
                Kind::Str(
                    ron::from_str::<String>(&text)
                        .unwrap_or_else(|_| text[1..text.len() - 1].to_owned()),
                )
            } else if c == 'r' {
                // A raw string (`r"soft"`, `r#"a "b""#`) is a string key too.
                ron::from_str::<String>(&text).map_or(Kind::Atom, Kind::Str)
            } else {
                Kind::Atom
            }
        } else if c.is_alphabetic() || c == '_' {
            i += 1;
            if c == 'r' && chars.get(i) == Some(&'#') {
                i += 1;
            }
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            Kind::Ident(chars[start..i].iter().collect::<String>().replace("r#", ""))
        } else if c.is_ascii_digit() || matches!(c, '-' | '+' | '.') {
            i += 1;
            while i < chars.len() {
                let d = chars[i];
                let exponent_sign = matches!(d, '+' | '-') && matches!(chars[i - 1], 'e' | 'E');
                if d.is_alphanumeric() || d == '_' || d == '.' || exponent_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            Kind::Atom
        } else if "()[]{}:,#!".contains(c) {
            i += 1;
            Kind::Punct(c)
        } else {
            i += 1;
            Kind::Atom
        };
        tokens.push(Token {
            kind,
            start: positions[start],
            end: positions[i - 1],
            bytes: (byte(start), byte(i)),
        });
    }
    tokens
}

/// Index after a (nested) block comment starting at `i`.
fn skip_block_comment(chars: &[char], mut i: usize) -> usize {
    let mut level = 0usize;
    while i < chars.len() {
        if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
            level += 1;
            i += 2;
        } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
            level -= 1;
            i += 2;
            if level == 0 {
                return i;
            }
        } else {
            i += 1;
        }
    }
    i
}

/// If a string, byte string, raw string or character literal starts at `i`, the index after
/// it (or the end of the text if it is unclosed).
fn string_end(chars: &[char], i: usize) -> Option<usize> {
    let mut j = i;
    if chars[j] == 'b' && matches!(chars.get(j + 1), Some('"' | '\'' | 'r')) {
        j += 1;
    }
    if chars[j] == 'r' && matches!(chars.get(j + 1), Some('"' | '#')) {
        let mut hashes = 0;
        j += 1;
        while chars.get(j) == Some(&'#') {
            hashes += 1;
            j += 1;
        }
        if chars.get(j) != Some(&'"') {
            return None;
        }
        j += 1;
        while j < chars.len() {
            if chars[j] == '"' && (1..=hashes).all(|k| chars.get(j + k) == Some(&'#')) {
                return Some(j + 1 + hashes);
            }
            j += 1;
        }
        return Some(chars.len());
    }
    let quote = chars[j];
    if quote != '"' && quote != '\'' {
        return None;
    }
    j += 1;
    while j < chars.len() {
        match chars[j] {
            '\\' => j += 2,
            c if c == quote => return Some(j + 1),
            _ => j += 1,
        }
    }
    Some(chars.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOURCE: &str = r#"// comment with (parens: and) a "quote
#![enable(implicit_some)]
(
    name: "a \" b", /* block ( */
    camera: (position: (1, -2.5e-3, 3), near: 0.1, far: Some(5)),
    primitives: [
        Sphere(center: (0, 0, 0), radius: 1),
        Box(center: (0, 0, 0), half_extents: (1, 1, 1)),
    ],
)"#;

    #[test]
    fn records_fields_and_elements_with_positions() {
        let index = SpanIndex::scan(SOURCE);
        let at = |path: &str| {
            let e = index.find(path).unwrap_or_else(|| panic!("{path} missing"));
            (e.start, e.end)
        };
        assert_eq!(index.root, (3, 1));
        assert_eq!(at("name"), ((4, 5), (4, 18)));
        assert_eq!(at("camera.position").0, (5, 14));
        assert_eq!(at("camera.near"), ((5, 41), (5, 49)));
        assert_eq!(at("camera.far"), ((5, 52), (5, 63)));
        assert_eq!(at("camera"), ((5, 5), (5, 64)));
        assert_eq!(at("primitives[0]").0, (7, 9));
        assert_eq!(at("primitives[0].radius").0, (7, 35));
        assert_eq!(at("primitives[1].half_extents").0, (8, 32));
        assert_eq!(index.find("primitives[2]"), None);
        assert_eq!(index.innermost((5, 47)).unwrap().path, "camera.near");
        assert_eq!(index.innermost((5, 64)).unwrap().path, "camera");
        assert_eq!(index.innermost((10, 1)), None);
        assert_eq!(index.position_of("camera.up"), (5, 5));
        assert_eq!(index.position_of("nothing.here"), (3, 1));
        assert_eq!(index.snap((5, 40)), (5, 41));
        assert_eq!(index.snap((5, 42)), (5, 42));
        assert_eq!(index.snap((4, 30)), (5, 5), "past a block comment");
        assert_eq!(index.snap((99, 1)), (99, 1));
    }

    #[test]
    fn records_map_keys_and_value_spans() {
        let source = "(\n    inline: {\n        \"soft\": (quality: Low),\n        plain: [1, 2],\n    },\n    n: 4,\n)";
        let index = SpanIndex::scan(source);
        let soft = index.find("inline.soft").expect("string key recorded");
        assert_eq!(soft.start, (3, 9));
        assert_eq!(soft.value_start, (3, 17));
        assert_eq!(
            &source[soft.value_bytes.0..soft.value_bytes.1],
            "(quality: Low)"
        );
        assert_eq!(index.find("inline.soft.quality").unwrap().start, (3, 18));
        let plain = index.find("inline.plain").expect("identifier key recorded");
        assert_eq!(&source[plain.value_bytes.0..plain.value_bytes.1], "[1, 2]");
        assert_eq!(index.find("inline.plain[1]").unwrap().start, (4, 20));
        let escaped = SpanIndex::scan("(inline: {\"s\\u{6f}ft\": 1, \"a\\\"b\": 2})");
        assert_eq!(escaped.find("inline.soft").unwrap().start, (1, 11));
        assert!(escaped.find("inline.a\"b").is_some());
        // Raw strings are keys too.
        let raw = SpanIndex::scan("(inline: {r\"soft\": 1, r#\"a\"b\"#: 2})");
        assert_eq!(raw.find("inline.soft").unwrap().start, (1, 11));
        assert!(raw.find("inline.a\"b").is_some());
        let n = index.find("n").unwrap();
        assert_eq!(&source[n.value_bytes.0..n.value_bytes.1], "4");
        // Multi-byte characters: columns count characters, byte ranges bytes.
        let source = "(name: \"é\", next: (a: 1))";
        let next = SpanIndex::scan(source);
        let next = next.find("next").unwrap();
        assert_eq!(next.start, (1, 13));
        assert_eq!(&source[next.value_bytes.0..next.value_bytes.1], "(a: 1)");
    }

    #[test]
    fn survives_malformed_text() {
        for source in [
            "",
            "(",
            ")))",
            "(a: (b: [1, 2, (c: ",
            "(a: \"unclosed",
            "/* unclosed",
            "(a: b: c:, :: ,, [)] )",
            "(a: ".repeat(100_000).as_str(),
            "[".repeat(100_000).as_str(),
            "(".repeat(100_000).as_str(),
            "S(".repeat(100_000).as_str(),
            "{".repeat(100_000).as_str(),
            "{\"a\": {\"b\": ",
        ] {
            let _ = SpanIndex::scan(source);
        }
        let index = SpanIndex::scan("(a: 1 b: 2)");
        assert_eq!(index.find("b").unwrap().start, (1, 7));
    }
}
