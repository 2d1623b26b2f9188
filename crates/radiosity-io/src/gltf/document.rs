//! The document: a GLB container's chunks or plain JSON, and the checks made on the JSON
//! before it is loaded (required extensions, compression, the asset version).

use super::loader::{parse_error, show_bytes};
use super::{json, COMPRESSION_EXTENSIONS, SUPPORTED_EXTENSIONS};
use crate::messages::show;
use radiosity::{Error, ErrorKind, Result, SourceLoc};

/// The JSON text and optional BIN chunk of a file.
pub(super) struct Container<'a> {
    pub(super) json: &'a [u8],
    pub(super) bin: Option<&'a [u8]>,
    pub(super) is_glb: bool,
}

/// Splits a `.glb` into its chunks, or returns JSON as it is (less a UTF-8 byte-order mark).
pub(super) fn split_container<'a>(bytes: &'a [u8], file: &str) -> Result<Container<'a>> {
    if bytes.starts_with(b"glTF") {
        return split_glb(bytes, file);
    }
    let named_glb = file.to_ascii_lowercase().ends_with(".glb");
    if named_glb {
        let magic = bytes.get(..4).unwrap_or(bytes);
        return Err(parse_error(
            file,
            format!(
                "not a binary glTF file: it starts with {} where a .glb file starts with \
                 the magic \"glTF\"",
                show_bytes(magic)
            ),
        ));
    }
    let json = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    Ok(Container {
        json,
        bin: None,
        is_glb: false,
    })
}

pub(super) fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b: [u8; 4] = bytes.get(at..at.checked_add(4)?)?.try_into().ok()?;
    Some(u32::from_le_bytes(b))
}

pub(super) fn split_glb<'a>(bytes: &'a [u8], file: &str) -> Result<Container<'a>> {
    let truncated = |what: String| parse_error(file, format!("truncated .glb file: {what}"));
    let (Some(version), Some(length)) = (read_u32(bytes, 4), read_u32(bytes, 8)) else {
        return Err(truncated(format!(
            "the 12-byte header is incomplete ({} bytes)",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(parse_error(
            file,
            format!("binary glTF version {version} is not supported (only version 2)"),
        ));
    }
    let length = length as usize;
    let Some(bytes) = bytes.get(..length) else {
        return Err(truncated(format!(
            "the header declares {length} bytes but the file has only {}",
            bytes.len()
        )));
    };
    let mut pos = 12usize;
    let mut json: Option<&[u8]> = None;
    let mut bin: Option<&[u8]> = None;
    while pos < bytes.len() {
        let (Some(chunk_len), Some(kind)) = (read_u32(bytes, pos), bytes.get(pos + 4..pos + 8))
        else {
            return Err(truncated(format!(
                "chunk header at byte {pos} is incomplete"
            )));
        };
        let start = pos + 8;
        let Some(data) = start
            .checked_add(chunk_len as usize)
            .and_then(|end| bytes.get(start..end))
        else {
            return Err(truncated(format!(
                "chunk {} at byte {pos} declares {chunk_len} bytes but only {} follow",
                show_bytes(kind),
                bytes.len() - start
            )));
        };
        if json.is_none() {
            if kind != b"JSON" {
                return Err(parse_error(
                    file,
                    format!(
                        "the first chunk of a .glb file must be JSON, found {}",
                        show_bytes(kind)
                    ),
                ));
            }
            json = Some(data);
        } else if kind == b"BIN\0" && bin.is_none() {
            bin = Some(data);
        }
        // Other chunk types are skipped, as the specification requires.
        pos = start + data.len();
    }
    let Some(json) = json else {
        return Err(truncated("it has no JSON chunk".to_owned()));
    };
    // JSON chunks are padded with spaces; some writers pad with NULs instead.
    let end = json.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    Ok(Container {
        json: json.get(..end).unwrap_or(json),
        bin,
        is_glb: true,
    })
}

/// The extension lists, read before the full document so that compression gives our error.
#[derive(serde::Deserialize)]
pub(super) struct ExtensionLists {
    #[serde(default, rename = "extensionsUsed")]
    pub(super) used: Vec<String>,
    #[serde(default, rename = "extensionsRequired")]
    pub(super) required: Vec<String>,
}

/// Rejects compressed files; returns the required extensions that are not supported.
pub(super) fn check_extensions(json_text: &[u8], file: &str, is_glb: bool) -> Result<Vec<String>> {
    let lists: ExtensionLists =
        serde_json::from_slice(json_text).map_err(|e| json_error(&e, file, is_glb))?;
    for (name, what) in COMPRESSION_EXTENSIONS {
        let required = lists.required.iter().any(|e| e == name);
        if required || lists.used.iter().any(|e| e == name) {
            return Err(parse_error(
                file,
                format!(
                    "this file {} {name} ({what}), which is not supported: re-export the \
                     model uncompressed (turn off mesh compression in the exporter, or \
                     decompress it with a tool such as `gltf-transform copy`)",
                    if required { "requires" } else { "uses" }
                ),
            ));
        }
    }
    let mut unsupported: Vec<String> = Vec::new();
    for e in &lists.required {
        if !SUPPORTED_EXTENSIONS.contains(&e.as_str()) && !unsupported.contains(e) {
            unsupported.push(e.clone());
        }
    }
    Ok(unsupported)
}

pub(super) fn json_error(e: &serde_json::Error, file: &str, is_glb: bool) -> Error {
    if is_glb {
        parse_error(file, format!("invalid glTF JSON in the JSON chunk: {e}"))
    } else {
        Error::at(
            ErrorKind::Parse,
            SourceLoc {
                file: file.to_owned(),
                line: u32::try_from(e.line()).unwrap_or(u32::MAX),
            },
            format!("invalid glTF JSON: {e}"),
        )
    }
}

pub(super) fn check_version(root: &json::Root, file: &str) -> Result<()> {
    let major = |v: &str| v.split('.').next().map(str::trim).map(str::to_owned);
    let version = &root.asset.version;
    if major(version).as_deref() != Some("2") {
        return Err(parse_error(
            file,
            format!("glTF version {} is not supported (only 2.x)", show(version)),
        ));
    }
    if let Some(min) = &root.asset.min_version {
        if min.trim() != "2.0" {
            return Err(parse_error(
                file,
                format!(
                    "the file needs glTF {} (minVersion), only 2.0 is supported",
                    show(min)
                ),
            ));
        }
    }
    Ok(())
}
