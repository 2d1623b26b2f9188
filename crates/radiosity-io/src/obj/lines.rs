//! Logical lines of OBJ and MTL files (comments removed, `\` continuations joined, the
//! line numbers kept), and the locations both readers' messages give.

use crate::messages::parse_error;
use radiosity::{Result, SourceLoc};

pub(super) fn loc(file: &str, line: u32) -> SourceLoc {
    SourceLoc {
        file: file.to_owned(),
        line,
    }
}

/// The text after the first token `keyword` of `line`, trimmed (names may hold spaces).
pub(super) fn rest_of_line<'t>(line: &'t str, keyword: &str) -> &'t str {
    line.trim_start().strip_prefix(keyword).unwrap_or("").trim()
}

/// Splits a file into logical lines: comments removed, `\` continuations joined.
pub(super) struct LineReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// Physical lines consumed so far.
    line: u32,
    file: &'a str,
}

impl<'a> LineReader<'a> {
    pub(super) fn new(bytes: &'a [u8], file: &'a str) -> Self {
        let pos = if bytes.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        LineReader {
            bytes,
            pos,
            line: 0,
            file,
        }
    }

    /// Reads the next logical line into `out`; returns the number of its first physical
    /// line, or `None` at the end of the input.
    pub(super) fn next_line(&mut self, out: &mut String) -> Result<Option<u32>> {
        out.clear();
        let rest = self.bytes.get(self.pos..).unwrap_or_default();
        if rest.is_empty() {
            return Ok(None);
        }
        let first = self.line.saturating_add(1);
        loop {
            let rest = self.bytes.get(self.pos..).unwrap_or_default();
            if rest.is_empty() {
                // A continuation on the last line: the logical line ends with the file.
                return Ok(Some(first));
            }
            let (raw, advance) = match rest.iter().position(|&b| b == b'\n') {
                Some(i) => (rest.get(..i).unwrap_or_default(), i + 1),
                None => (rest, rest.len()),
            };
            self.pos += advance;
            self.line = self.line.saturating_add(1);
            let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
            let text = std::str::from_utf8(raw).map_err(|e| {
                let column = e.valid_up_to();
                let byte = raw.get(column).copied().unwrap_or(0);
                parse_error(
                    loc(self.file, self.line),
                    format!(
                        "line is not valid UTF-8 (byte 0x{byte:02x} at column {})",
                        column + 1
                    ),
                )
            })?;
            let text = match text.find('#') {
                Some(i) => text.get(..i).unwrap_or_default(),
                None => text,
            };
            match text.trim_end().strip_suffix('\\') {
                Some(head) => {
                    out.push_str(head);
                    out.push(' ');
                }
                None => {
                    out.push_str(text);
                    return Ok(Some(first));
                }
            }
        }
    }
}
