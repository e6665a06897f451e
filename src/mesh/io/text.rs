//! Helpers shared by the text readers (OBJ, OFF, ASCII PLY): a line reader that counts lines
//! and bounds line length, tokenising, and number parsing with messages that quote the token.

use std::io::BufRead;
use std::path::Path;

use crate::error::{Error, Result};

/// The longest line the text readers accept. A text mesh line is rarely longer than a few
/// hundred bytes (a polygon with 100 000 corners is about 2.5 MB); the bound keeps a binary
/// file without newlines from being read into one huge buffer.
pub(crate) const MAX_LINE: usize = 64 << 20;

/// Reads `\n`-terminated lines (a trailing `\r` is dropped) into one reused buffer, counting
/// them so that errors can say "line N".
pub(crate) struct LineReader<'p, R> {
    inner: R,
    buf: Vec<u8>,
    line: u64,
    consumed: u64,
    path: &'p Path,
}

impl<'p, R: BufRead> LineReader<'p, R> {
    /// A reader over `inner`; `path` names the file in errors.
    pub(crate) fn new(inner: R, path: &'p Path) -> Self {
        LineReader {
            inner,
            buf: Vec::with_capacity(256),
            line: 0,
            consumed: 0,
            path,
        }
    }

    /// The number of the line last returned by [`LineReader::next_line`] (1-based).
    pub(crate) fn line_no(&self) -> u64 {
        self.line
    }

    /// Bytes consumed from the underlying reader so far (terminators included).
    pub(crate) fn consumed(&self) -> u64 {
        self.consumed
    }

    /// The next line without its terminator, with its number (1-based), or `None` at the end
    /// of the file. A UTF-8 byte order mark at the start of the file is dropped.
    pub(crate) fn next_line(&mut self) -> Result<Option<(u64, &[u8])>> {
        if self.advance()? {
            Ok(Some((self.line, self.current())))
        } else {
            Ok(None)
        }
    }

    /// The next line that has content once a `#` comment is removed, without the comment,
    /// with its number; `None` at the end of the file.
    pub(crate) fn next_significant(&mut self) -> Result<Option<(u64, &[u8])>> {
        loop {
            if !self.advance()? {
                return Ok(None);
            }
            if tokens(strip_comment(self.current())).next().is_some() {
                break;
            }
        }
        Ok(Some((self.line, strip_comment(self.current()))))
    }

    /// The line read by the last successful [`LineReader::advance`].
    fn current(&self) -> &[u8] {
        let start = if self.line == 1 && self.buf.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        &self.buf[start..]
    }

    /// Reads the next line into the buffer; `false` at the end of the file.
    fn advance(&mut self) -> Result<bool> {
        self.buf.clear();
        let mut saw_any = false;
        loop {
            let avail = match self.inner.fill_buf() {
                Ok(a) => a,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(Error::io(self.path, e)),
            };
            if avail.is_empty() {
                break;
            }
            saw_any = true;
            let (chunk, done) = match avail.iter().position(|&b| b == b'\n') {
                Some(i) => (&avail[..i], Some(i + 1)),
                None => (avail, None),
            };
            if self.buf.len() + chunk.len() > MAX_LINE {
                return Err(Error::parse(
                    self.path,
                    Some(format!("line {}", self.line + 1)),
                    format!(
                        "line is longer than {} MiB: not a text mesh file",
                        MAX_LINE >> 20
                    ),
                ));
            }
            self.buf.extend_from_slice(chunk);
            let used = done.unwrap_or(chunk.len());
            self.inner.consume(used);
            self.consumed += used as u64;
            if done.is_some() {
                break;
            }
        }
        if !saw_any {
            return Ok(false);
        }
        self.line += 1;
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        Ok(true)
    }

    /// Gives back the underlying reader (used by PLY to read a binary payload after the
    /// header).
    pub(crate) fn into_inner(self) -> R {
        self.inner
    }
}

/// The part of `line` before a `#` comment.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Whitespace-separated tokens of `line`.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// `tok` as text for an error message: lossy, and cut to 40 characters.
pub(crate) fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 40 {
        let cut: String = s.chars().take(40).collect();
        format!("{cut}...")
    } else {
        s.into_owned()
    }
}

/// Parses a floating-point number; the error message quotes the token.
pub(crate) fn parse_f64(tok: &[u8]) -> std::result::Result<f64, String> {
    std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .ok_or_else(|| format!("'{}' is not a number", show(tok)))
}

/// Parses a single-precision number (colours, texture coordinates) directly, so that a
/// value written by [`super::fmt_f32`] reads back bit-exactly.
pub(crate) fn parse_f32(tok: &[u8]) -> std::result::Result<f32, String> {
    std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<f32>().ok())
        .ok_or_else(|| format!("'{}' is not a number", show(tok)))
}

/// Parses a finite coordinate: NaN and infinities (including overflowing literals such as
/// `1e999`) are refused because they poison every later computation.
pub(crate) fn parse_coord(tok: &[u8]) -> std::result::Result<f64, String> {
    let v = parse_f64(tok)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!(
            "coordinate '{}' is not finite (NaN and infinity are not allowed)",
            show(tok)
        ))
    }
}

/// Parses a signed integer; the error message quotes the token.
pub(crate) fn parse_i64(tok: &[u8]) -> std::result::Result<i64, String> {
    std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.strip_prefix('+').unwrap_or(s).parse::<i64>().ok())
        .ok_or_else(|| format!("'{}' is not an integer", show(tok)))
}

/// Parses a count (a non-negative integer) from a header.
pub(crate) fn parse_count(tok: &[u8], what: &str) -> std::result::Result<u64, String> {
    let s = std::str::from_utf8(tok).unwrap_or_default();
    if let Ok(v) = s.strip_prefix('+').unwrap_or(s).parse::<u64>() {
        return Ok(v);
    }
    match parse_i64(tok) {
        Ok(v) => Err(format!("{what} is negative ({v})")),
        Err(e) => Err(format!("{what}: {e}")),
    }
}

/// What the first bytes of a file look like, for telling a user that a file's content does
/// not match its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sniffed {
    /// Starts with the `ply` magic line.
    Ply,
    /// The first significant token is an OFF header keyword.
    Off,
    /// The first significant token is a common OBJ keyword.
    Obj,
    /// Starts with `solid`: an ASCII STL file.
    Stl,
    /// NUL bytes or many control characters: not a text file.
    Binary,
    /// Text, but none of the above.
    Other,
}

impl Sniffed {
    /// A phrase for error messages ("a PLY file").
    pub(crate) fn describe(self) -> &'static str {
        match self {
            Sniffed::Ply => "a PLY file (it starts with a 'ply' header)",
            Sniffed::Off => "an OFF file (it starts with an OFF header)",
            Sniffed::Obj => "an OBJ file",
            Sniffed::Stl => "an ASCII STL file, which is not supported",
            Sniffed::Binary => "binary data, not text",
            Sniffed::Other => "neither OBJ, OFF nor PLY",
        }
    }
}

/// Whether `tok` is an OFF header keyword: `[ST][C][N][4][n]OFF`.
pub(crate) fn is_off_keyword(tok: &[u8]) -> bool {
    let Some(mut rest) = tok.strip_suffix(b"OFF") else {
        return false;
    };
    for prefix in [&b"ST"[..], b"C", b"N", b"4", b"n"] {
        if let Some(r) = rest.strip_prefix(prefix) {
            rest = r;
        }
    }
    rest.is_empty()
}

/// Classifies a file from its first bytes (`head`, a few KiB).
pub(crate) fn sniff(head: &[u8]) -> Sniffed {
    let body = head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(head);
    if body.starts_with(b"ply\n") || body.starts_with(b"ply\r\n") || body == b"ply" {
        return Sniffed::Ply;
    }
    let controls = body
        .iter()
        .filter(|&&b| b < 0x20 && !matches!(b, b'\n' | b'\r' | b'\t' | 0x0c))
        .count();
    if body.contains(&0) || controls * 20 > body.len() {
        return Sniffed::Binary;
    }
    for line in body.split(|&b| b == b'\n') {
        let Some(first) = tokens(line).next() else {
            continue;
        };
        if first.starts_with(b"#") {
            continue;
        }
        if is_off_keyword(first) {
            return Sniffed::Off;
        }
        if first == b"solid" {
            return Sniffed::Stl;
        }
        const OBJ_KEYWORDS: [&[u8]; 13] = [
            b"v", b"vt", b"vn", b"vp", b"f", b"o", b"g", b"s", b"l", b"p", b"mtllib", b"usemtl",
            b"fo",
        ];
        if OBJ_KEYWORDS.contains(&first) {
            return Sniffed::Obj;
        }
        return Sniffed::Other;
    }
    Sniffed::Other
}
