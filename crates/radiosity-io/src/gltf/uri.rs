//! URIs: `data:` URIs (base64 or percent-encoded) and relative paths, percent-decoded
//! and resolved by the one path rule ([`crate::paths`]).

use super::loader::show_bytes;
use super::GltfOptions;
use crate::messages::show;

/// Decodes a `data:[<type>][;base64],<data>` URI.
pub(super) fn decode_data_uri(uri: &str) -> std::result::Result<Vec<u8>, String> {
    let rest = uri.get(5..).unwrap_or_default();
    let Some((header, data)) = rest.split_once(',') else {
        return Err("no ',' separates the header from the data".to_owned());
    };
    if header
        .rsplit(';')
        .next()
        .is_some_and(|p| p.eq_ignore_ascii_case("base64"))
    {
        decode_base64(data)
    } else {
        Ok(percent_decode(data))
    }
}

/// Standard or URL-safe base64, padding optional, ASCII whitespace ignored.
pub(super) fn decode_base64(text: &str) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0u32;
    let mut padding = 0usize;
    for (i, ch) in text.bytes().enumerate() {
        let v = match ch {
            b'A'..=b'Z' => ch - b'A',
            b'a'..=b'z' => ch - b'a' + 26,
            b'0'..=b'9' => ch - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding += 1;
                continue;
            }
            b' ' | b'\t' | b'\r' | b'\n' => continue,
            _ => {
                return Err(format!(
                    "byte {} at position {i} is not base64",
                    show_bytes(&[ch])
                ))
            }
        };
        if padding > 0 {
            return Err("base64 data continues after '=' padding".to_owned());
        }
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64 data has a dangling character".to_owned());
    }
    Ok(out)
}

/// `%XX` sequences decoded; malformed ones kept as they are.
pub(super) fn percent_decode(text: &str) -> Vec<u8> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        let hex = |j: usize| bytes.get(j).and_then(|&c| (c as char).to_digit(16));
        if b == b'%' {
            if let (Some(h), Some(l)) = (hex(i + 1), hex(i + 2)) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b);
        i += 1;
    }
    out
}

/// A URI reference as a path relative to the root, percent-decoded and resolved from the
/// file's folder by [`crate::paths::resolve`].
pub(super) fn relative_path(
    uri: &str,
    options: &GltfOptions,
) -> std::result::Result<String, String> {
    let end = uri.find(['?', '#']).unwrap_or(uri.len());
    let reference = uri.get(..end).unwrap_or(uri);
    if let Some(colon) = reference.find(':') {
        let scheme = reference.get(..colon).unwrap_or_default();
        let is_scheme = scheme.len() > 1
            && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'));
        if is_scheme {
            return Err(format!(
                "{}: only relative file paths and data: URIs are supported",
                show(scheme)
            ));
        }
    }
    let path = String::from_utf8(percent_decode(reference))
        .map_err(|_| "the decoded path is not UTF-8".to_owned())?;
    crate::paths::resolve(&options.dir, &path, options.allow_outside_paths)
}
