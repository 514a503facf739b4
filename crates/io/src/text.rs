//! A whitespace tokenizer for the ASCII formats: tracks line numbers, skips `#` comments, and
//! turns every malformed number, index or early end into a located [`Error`].

use std::path::Path;

use crate::error::{Error, Location, Result};

/// One whitespace-separated token and the line it is on.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Token<'a> {
    pub text: &'a str,
    pub line: usize,
}

/// Token stream over a text file's bytes.
#[derive(Debug)]
pub(crate) struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
    line: usize,
    last_line: usize,
    pub path: &'a Path,
}

impl<'a> Lexer<'a> {
    pub(crate) fn new(src: &'a [u8], path: &'a Path) -> Self {
        Lexer {
            src,
            pos: 0,
            line: 1,
            last_line: 1,
            path,
        }
    }

    fn skip_blank(&mut self) {
        while let Some(&c) = self.src.get(self.pos) {
            match c {
                b'\n' => {
                    self.line += 1;
                    self.pos += 1;
                }
                b'#' => {
                    while self.src.get(self.pos).is_some_and(|&c| c != b'\n') {
                        self.pos += 1;
                    }
                }
                c if c.is_ascii_whitespace() => self.pos += 1,
                _ => break,
            }
        }
    }

    /// The next token, or `None` at the end of the file.
    pub(crate) fn next(&mut self) -> Result<Option<Token<'a>>> {
        self.skip_blank();
        let start = self.pos;
        while self
            .src
            .get(self.pos)
            .is_some_and(|&c| !c.is_ascii_whitespace() && c != b'#')
        {
            self.pos += 1;
        }
        if start == self.pos {
            return Ok(None);
        }
        self.last_line = self.line;
        let bytes = self.src.get(start..self.pos).unwrap_or_default();
        match std::str::from_utf8(bytes) {
            Ok(text) => Ok(Some(Token {
                text,
                line: self.line,
            })),
            Err(_) => Err(Error::Syntax {
                path: self.path.to_path_buf(),
                at: Location::Line(self.line),
                expected: "text".into(),
                found: String::from_utf8_lossy(bytes).into_owned(),
            }),
        }
    }

    /// The next token without consuming it.
    pub(crate) fn peek(&mut self) -> Result<Option<Token<'a>>> {
        let (pos, line, last) = (self.pos, self.line, self.last_line);
        let t = self.next();
        self.pos = pos;
        self.line = line;
        self.last_line = last;
        t
    }

    /// The next token if it is on the same line as the last one read (an
    /// optional trailing header field), else `None` and nothing consumed.
    pub(crate) fn on_line(&mut self) -> Result<Option<Token<'a>>> {
        let last = self.last_line;
        match self.peek()? {
            Some(t) if t.line == last => self.next(),
            _ => Ok(None),
        }
    }

    /// How many tokens are left on the line of the last token read (none consumed).
    pub(crate) fn rest_of_line(&mut self) -> Result<usize> {
        let (pos, line, last) = (self.pos, self.line, self.last_line);
        let mut n = 0;
        while self.on_line()?.is_some() {
            n += 1;
        }
        self.pos = pos;
        self.line = line;
        self.last_line = last;
        Ok(n)
    }

    /// Byte offset just after the last token read (where a binary part of the file starts).
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }

    /// Size of the whole input in bytes.
    pub(crate) fn src_len(&self) -> usize {
        self.src.len()
    }

    /// Location of the last token read.
    pub(crate) fn at(&self) -> Location {
        Location::Line(self.last_line)
    }

    /// The next token; the end of the file is [`Error::Truncated`].
    pub(crate) fn expect(&mut self, expected: &str) -> Result<Token<'a>> {
        match self.next()? {
            Some(t) => Ok(t),
            None => Err(Error::Truncated {
                path: self.path.to_path_buf(),
                at: Location::Line(self.line),
                expected: expected.to_string(),
            }),
        }
    }

    pub(crate) fn syntax(&self, t: Token<'_>, expected: &str) -> Error {
        Error::Syntax {
            path: self.path.to_path_buf(),
            at: Location::Line(t.line),
            expected: expected.to_string(),
            found: t.text.to_string(),
        }
    }

    /// A finite floating-point number.
    pub(crate) fn f64(&mut self, expected: &str) -> Result<f64> {
        let t = self.expect(expected)?;
        parse_f64(t, self.path, expected)
    }

    /// A signed integer.
    pub(crate) fn int(&mut self, expected: &str) -> Result<i64> {
        let t = self.expect(expected)?;
        t.text.parse::<i64>().map_err(|_| self.syntax(t, expected))
    }

    /// An integer that fits in `i32` (a reference / region id).
    pub(crate) fn i32(&mut self, expected: &str) -> Result<i32> {
        let t = self.expect(expected)?;
        t.text.parse::<i32>().map_err(|_| self.syntax(t, expected))
    }

    /// A non-negative count.
    pub(crate) fn count(&mut self, expected: &str) -> Result<usize> {
        let t = self.expect(expected)?;
        t.text.parse::<usize>().map_err(|_| self.syntax(t, expected))
    }

    /// A vertex index in `base..base+n`, returned 0-based.
    pub(crate) fn index(&mut self, base: i64, n: usize) -> Result<u32> {
        let t = self.expect("a vertex index")?;
        let i = t
            .text
            .parse::<i64>()
            .map_err(|_| self.syntax(t, "a vertex index"))?;
        check_index(i, base, n, self.path, Location::Line(t.line))
    }
}

/// Parses a finite `f64` token.
pub(crate) fn parse_f64(t: Token<'_>, path: &Path, expected: &str) -> Result<f64> {
    match t.text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(Error::NonFinite {
            path: path.to_path_buf(),
            at: Location::Line(t.line),
            found: t.text.into(),
        }),
        Err(_) => Err(Error::Syntax {
            path: path.to_path_buf(),
            at: Location::Line(t.line),
            expected: expected.to_string(),
            found: t.text.to_string(),
        }),
    }
}

/// Checks `i` lies in `base..base+n` and returns it 0-based.
pub(crate) fn check_index(i: i64, base: i64, n: usize, path: &Path, at: Location) -> Result<u32> {
    let max = base + n as i64 - 1;
    if i < base || i > max || i - base > u32::MAX as i64 {
        return Err(Error::IndexOutOfRange {
            path: path.to_path_buf(),
            at,
            index: i,
            min: base,
            max,
        });
    }
    Ok((i - base) as u32)
}

/// Splits text into `(line number, tokens)` for each non-blank line, `#` comments removed.
pub(crate) fn lines<'a>(
    src: &'a [u8],
    path: &'a Path,
) -> impl Iterator<Item = Result<(usize, Vec<Token<'a>>)>> + 'a {
    src.split(|&c| c == b'\n')
        .enumerate()
        .filter_map(move |(i, raw)| {
            let line = i + 1;
            let raw = match raw.iter().position(|&c| c == b'#') {
                Some(p) => raw.get(..p).unwrap_or_default(),
                None => raw,
            };
            let text = match std::str::from_utf8(raw) {
                Ok(t) => t,
                Err(_) => {
                    return Some(Err(Error::Syntax {
                        path: path.to_path_buf(),
                        at: Location::Line(line),
                        expected: "text".into(),
                        found: String::from_utf8_lossy(raw).into_owned(),
                    }))
                }
            };
            let toks: Vec<Token<'a>> = text
                .split_ascii_whitespace()
                .map(|text| Token { text, line })
                .collect();
            (!toks.is_empty()).then_some(Ok((line, toks)))
        })
}

/// A capacity bounded by the input size, so a hostile count cannot exhaust memory.
pub(crate) fn capacity(declared: usize, src_len: usize) -> usize {
    declared.min(src_len / 2 + 1)
}

/// Formats an `f64` with the shortest representation that reads back exactly.
pub(crate) struct F(pub f64);

impl std::fmt::Display for F {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // `{:?}` of the value, through the caller's formatter (every caller
        // writes it with a plain `{}`), not a second `write!` inside it.
        std::fmt::Debug::fmt(&self.0, f)
    }
}

/// Write one line of integers separated by single spaces: the bytes of
/// `writeln!(w, "{} {} ...")`, with one `write_all` instead of the
/// formatting machinery's calls per field (the element lines of the
/// writers: a million tetrahedra are five million integers). At most
/// [`MAX_INTS`] values.
pub(crate) fn write_int_line(w: &mut dyn std::io::Write, values: &[i64]) -> std::io::Result<()> {
    // Each value: a sign, 19 digits and a separator.
    let mut buf = [0u8; MAX_INTS * 21];
    let mut n = 0;
    for (k, &v) in values.iter().enumerate() {
        if k > 0 {
            buf[n] = b' ';
            n += 1;
        }
        if v < 0 {
            buf[n] = b'-';
            n += 1;
        }
        let mut digits = [0u8; 20];
        let mut d = digits.len();
        let mut x = v.unsigned_abs();
        loop {
            d -= 1;
            digits[d] = b'0' + (x % 10) as u8;
            x /= 10;
            if x == 0 {
                break;
            }
        }
        buf[n..n + digits.len() - d].copy_from_slice(&digits[d..]);
        n += digits.len() - d;
    }
    buf[n] = b'\n';
    w.write_all(&buf[..=n])
}

/// Most values of one [`write_int_line`].
pub(crate) const MAX_INTS: usize = 8;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn int_lines_are_what_writeln_writes() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut values: Vec<i64> = vec![0, 1, -1, 9, 10, -10, 99, 100, i64::MAX, i64::MIN, i64::MIN + 1];
        values.extend((0..2000).map(|k| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Every magnitude, both signs.
            (x >> (k % 64)) as i64 * if k % 3 == 0 { -1 } else { 1 }
        }));
        for line in values.chunks(MAX_INTS).chain(values.chunks(3)).chain([&[][..]]) {
            let mut ours = Vec::new();
            write_int_line(&mut ours, line).unwrap();
            let text: Vec<String> = line.iter().map(|v| v.to_string()).collect();
            assert_eq!(String::from_utf8(ours).unwrap(), format!("{}\n", text.join(" ")));
        }
    }

    #[test]
    fn tokens_skip_comments_and_count_lines() {
        let p = Path::new("t");
        let mut lx = Lexer::new(b"# head\n a b # c d\n\n  e", p);
        let got: Vec<(String, usize)> = std::iter::from_fn(|| lx.next().unwrap())
            .map(|t| (t.text.to_string(), t.line))
            .collect();
        assert_eq!(got, [("a".into(), 2), ("b".into(), 2), ("e".into(), 4)]);
    }

    #[test]
    fn float_format_round_trips() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-300,
            -2.5e17,
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            123456789.0,
        ] {
            let s = F(v).to_string();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        let p = Path::new("t");
        for s in ["nan", "inf", "-Infinity", "1e400"] {
            let mut lx = Lexer::new(s.as_bytes(), p);
            assert!(matches!(lx.f64("x"), Err(Error::NonFinite { .. })), "{s}");
        }
    }

    #[test]
    fn index_bounds() {
        let p = Path::new("t");
        let mut lx = Lexer::new(b"0 1 3 4", p);
        assert!(matches!(
            lx.index(1, 3),
            Err(Error::IndexOutOfRange { index: 0, .. })
        ));
        assert_eq!(lx.index(1, 3).unwrap(), 0);
        assert_eq!(lx.index(1, 3).unwrap(), 2);
        assert!(matches!(
            lx.index(1, 3),
            Err(Error::IndexOutOfRange { index: 4, max: 3, .. })
        ));
    }
}
