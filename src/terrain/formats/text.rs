//! Whitespace tokenising with line numbers for the text formats.

use super::{FormatError, TerrainFormat};

/// The bytes without a leading UTF-8 byte-order mark.
pub(super) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// Splits bytes into whitespace-separated tokens, tracking 1-based line numbers.
pub(super) struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Tokens<'a> {
    /// Tokens of a text file (a leading byte-order mark is skipped).
    pub(super) fn new(bytes: &'a [u8]) -> Tokens<'a> {
        Tokens { bytes: strip_bom(bytes), pos: 0, line: 1 }
    }

    /// The line the next token would start on (after skipping whitespace).
    pub(super) fn line(&self) -> usize {
        self.line
    }

    /// Bytes not yet consumed.
    pub(super) fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    /// Skips whitespace, counting line breaks.
    fn skip_ws(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The next token and its line, without consuming it.
    pub(super) fn peek(&mut self) -> Option<(usize, &'a [u8])> {
        self.skip_ws();
        let rest = self.bytes.get(self.pos..)?;
        let len = rest.iter().position(|b| b.is_ascii_whitespace()).unwrap_or(rest.len());
        (len > 0).then(|| (self.line, &rest[..len]))
    }

    /// The next token and its line.
    pub(super) fn next_token(&mut self) -> Option<(usize, &'a [u8])> {
        let (line, tok) = self.peek()?;
        self.pos += tok.len();
        Some((line, tok))
    }
}

/// Shows a token in an error message (lossy UTF-8, shortened).
pub(super) fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 40 { format!("{}...", s.chars().take(40).collect::<String>()) } else { s.into_owned() }
}

/// Parses a token as a number (`NaN` and infinities are accepted here; the grid
/// decides what they mean).
pub(super) fn parse_f64(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse::<f64>().ok()
}

/// Parses a token as a count: a non-negative integer, also written `73.0`.
pub(super) fn parse_count(tok: &[u8]) -> Option<u64> {
    let s = std::str::from_utf8(tok).ok()?;
    if let Ok(n) = s.parse::<u64>() {
        return Some(n);
    }
    let v = s.parse::<f64>().ok()?;
    (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 1.8e19).then_some(v as u64)
}

/// Reads `count` heights (already checked against the cell limit), mapping each with
/// `blank` to `NaN` where it is a no-data value.
///
/// # Errors
/// [`FormatError::Syntax`] for a token that is not a number (with its line),
/// [`FormatError::ValueCount`] when the file ends early or holds extra tokens.
pub(super) fn read_values(
    tokens: &mut Tokens<'_>,
    count: usize,
    format: TerrainFormat,
    blank: impl Fn(f64) -> bool,
) -> Result<Vec<f64>, FormatError> {
    // Every height takes at least two bytes (a digit and a separator), so a short body
    // cannot make a large declared size allocate much.
    let mut values = Vec::with_capacity(count.min(tokens.remaining() / 2 + 1));
    while values.len() < count {
        let Some((line, tok)) = tokens.next_token() else {
            return Err(FormatError::ValueCount { format, expected: count as u64, found: values.len() as u64 });
        };
        let v = parse_f64(tok).ok_or_else(|| FormatError::Syntax {
            format,
            line,
            message: format!("`{}` is not a number (height {} of {count})", show(tok), values.len() + 1),
        })?;
        values.push(if blank(v) { f64::NAN } else { v });
    }
    if let Some((line, tok)) = tokens.next_token() {
        return Err(FormatError::Syntax {
            format,
            line,
            message: format!("unexpected `{}` after the {count} heights the header declares", show(tok)),
        });
    }
    Ok(values)
}
