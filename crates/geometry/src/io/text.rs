//! Whitespace tokens of a text file with their line numbers, shared by the OFF, OBJ, PLY and XYZ
//! readers so that every parse error names its line.

use super::error::{IoResult, MeshIoError};
use std::fmt::Display;

/// What a token is, as the errors name it ("vertex 12"), formatted only when one is reported.
#[derive(Clone, Copy)]
pub(crate) struct Item<'a>(pub &'a str, pub usize);

impl Display for Item<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.0, self.1)
    }
}

/// Splits `bytes` into lines (1-based numbers), dropping `#` comments and a leading UTF-8 byte
/// order mark. A line ends at `\n`, `\r\n` or a lone `\r` (old Mac files), so line numbers are
/// those an editor shows whatever the line endings, mixed ones included.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    let mut rest = Some(bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes));
    let mut n = 0;
    std::iter::from_fn(move || {
        let r = rest?;
        n += 1;
        let (line, next) = match r.iter().position(|&b| b == b'\n' || b == b'\r') {
            Some(p) => {
                let end = if r[p] == b'\r' && r.get(p + 1) == Some(&b'\n') { p + 2 } else { p + 1 };
                (&r[..p], Some(&r[end..]))
            }
            None => (r, None),
        };
        rest = next;
        let line = match line.iter().position(|&b| b == b'#') {
            Some(p) => &line[..p],
            None => line,
        };
        Some((n, line))
    })
}

/// The whitespace-separated tokens of one line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty())
}

/// A stream of tokens across lines, remembering the line of the last token.
pub(crate) struct Tokens<'a> {
    lines: Box<dyn Iterator<Item = (usize, &'a [u8])> + 'a>,
    /// The current line's tokens (the buffer is reused from line to line) and the next one's
    /// place in it.
    current: Vec<&'a [u8]>,
    next: usize,
    /// Line of the token last returned (or the last line read at the end).
    pub line: usize,
    offset: usize,
}

impl<'a> Tokens<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self::with_offset(bytes, 0)
    }

    /// Tokens of `bytes` whose first line is line `offset + 1` of the file.
    pub(crate) fn with_offset(bytes: &'a [u8], offset: usize) -> Self {
        Self { lines: Box::new(lines(bytes)), current: Vec::new(), next: 0, line: offset, offset }
    }

    /// The next token, or an error saying what was expected when the file ends.
    pub(crate) fn next_tok(&mut self, what: impl Display) -> IoResult<&'a [u8]> {
        loop {
            if let Some(&t) = self.current.get(self.next) {
                self.next += 1;
                return Ok(t);
            }
            match self.lines.next() {
                Some((n, l)) => self.start_line(n, l),
                None => {
                    return Err(MeshIoError::line(self.line, format!("file ends where {what} was expected")));
                }
            }
        }
    }

    fn start_line(&mut self, n: usize, l: &'a [u8]) {
        self.line = n + self.offset;
        self.current.clear();
        self.current.extend(tokens(l));
        self.next = 0;
    }

    /// The rest of the current line's tokens, consumed.
    pub(crate) fn rest_of_line(&mut self) -> &[&'a [u8]] {
        let rest = &self.current[self.next.min(self.current.len())..];
        self.next = self.current.len();
        rest
    }

    /// Whether any token remains.
    pub(crate) fn at_end(&mut self) -> bool {
        loop {
            if self.next < self.current.len() {
                return false;
            }
            match self.lines.next() {
                Some((n, l)) => self.start_line(n, l),
                None => return true,
            }
        }
    }
}

/// Parses a finite f32, naming the line and the token when it is not one.
pub(crate) fn parse_f32(tok: &[u8], line: usize, what: impl Display) -> IoResult<f32> {
    let s = std::str::from_utf8(tok).map_err(|_| MeshIoError::line(line, format!("{what}: not text")))?;
    let v: f32 = s.parse().map_err(|_| MeshIoError::line(line, format!("{what}: '{}' is not a number", clip(s))))?;
    if !v.is_finite() {
        return Err(MeshIoError::line(line, format!("{what}: '{}' is not finite", clip(s))));
    }
    Ok(v)
}

/// Parses an unsigned integer, naming the line and the token when it is not one.
pub(crate) fn parse_usize(tok: &[u8], line: usize, what: impl Display) -> IoResult<usize> {
    let s = std::str::from_utf8(tok).map_err(|_| MeshIoError::line(line, format!("{what}: not text")))?;
    s.parse().map_err(|_| MeshIoError::line(line, format!("{what}: '{}' is not a non-negative integer", clip(s))))
}

/// At most 32 characters of a token, for messages about binary garbage.
pub(crate) fn clip(s: &str) -> String {
    if s.chars().count() > 32 { format!("{}…", s.chars().take(32).collect::<String>()) } else { s.to_string() }
}

/// A capacity that never exceeds what `remaining` bytes could hold at `min_bytes` per item, so a
/// header claiming billions of elements allocates nothing before the data is seen.
pub(crate) fn bounded_capacity(claimed: usize, remaining: usize, min_bytes: usize) -> usize {
    claimed.min(remaining / min_bytes.max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_endings_of_every_kind_and_a_bom() {
        let got: Vec<(usize, &[u8])> = lines(b"\xef\xbb\xbfa\nb\r\nc\rd # x\n\ne").collect();
        let want: Vec<(usize, &[u8])> = vec![(1, b"a"), (2, b"b"), (3, b"c"), (4, b"d "), (5, b""), (6, b"e")];
        assert_eq!(got, want);
        assert_eq!(lines(b"x\n").count(), 2, "a final newline leaves an empty last line");
    }
}
