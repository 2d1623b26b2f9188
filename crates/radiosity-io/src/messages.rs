//! What the readers' messages share: names from the input quoted for a message (`show`
//! is the OBJ and glTF readers' style, `quote` the Mitsuba and PLY readers'), and located
//! parse errors and warnings.

use radiosity::scene::Warning;
use radiosity::{Error, ErrorKind, SourceLoc};

/// The 1-based line of byte `offset` of `bytes` (the last line past the end).
pub(crate) fn line_of(bytes: &[u8], offset: usize) -> u32 {
    let newlines = bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    u32::try_from(newlines).map_or(u32::MAX, |n| n.saturating_add(1))
}

/// A parse error at `location`.
pub(crate) fn parse_error(location: SourceLoc, message: impl Into<String>) -> Error {
    Error::at(ErrorKind::Parse, location, message)
}

/// A warning at `location`.
pub(crate) fn warning(location: SourceLoc, message: impl Into<String>) -> Warning {
    Warning {
        message: message.into(),
        location: Some(location),
    }
}

/// A token or name from the input, quoted for a message (`'name'`): control characters
/// escaped, names longer than 40 characters shortened with `…`.
pub(crate) fn show(text: &str) -> String {
    const MAX_CHARS: usize = 40;
    let mut out = String::from("'");
    for (i, ch) in text.chars().enumerate() {
        if i == MAX_CHARS {
            out.push('…');
            break;
        }
        out.extend(ch.escape_debug());
    }
    out.push('\'');
    out
}

/// A string from the input for a message: quoted and escaped as Rust writes a string
/// (`"name"`), at most 60 characters, longer ones cut with `…`.
pub(crate) fn quote(text: &str) -> String {
    let short: String = text.chars().take(60).collect();
    if short.len() < text.len() {
        format!("{short:?}…")
    } else {
        format!("{short:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names are quoted, control characters escaped and long names cut at 40 characters.
    #[test]
    fn shown_names_are_quoted_escaped_and_short() {
        assert_eq!(show("a b"), "'a b'");
        assert_eq!(show("a\nb\t"), "'a\\nb\\t'");
        let long = "é".repeat(50);
        assert_eq!(show(&long), format!("'{}…'", "é".repeat(40)));
    }

    /// Byte offsets map to 1-based lines; offsets past the end to the last line.
    #[test]
    fn offsets_map_to_their_lines() {
        let text = b"a\nbc\n\nd";
        let lines: Vec<u32> = (0..=text.len() + 2).map(|o| line_of(text, o)).collect();
        assert_eq!(lines, [1, 1, 2, 2, 2, 3, 4, 4, 4, 4]);
    }

    /// Strings are quoted as Rust writes them and cut at 60 characters.
    #[test]
    fn quoted_strings_are_escaped_and_short() {
        assert_eq!(quote("a \"b\"\n"), "\"a \\\"b\\\"\\n\"");
        assert_eq!(quote(&"x".repeat(61)), format!("\"{}\"…", "x".repeat(60)));
        assert_eq!(quote(&"x".repeat(60)), format!("\"{}\"", "x".repeat(60)));
    }
}
