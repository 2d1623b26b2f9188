//! What the readers' messages share: names from the input quoted for a message.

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
}
