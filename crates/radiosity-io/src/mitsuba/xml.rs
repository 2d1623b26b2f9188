//! The XML, read with quick-xml into a small owned tree of elements that keep their line
//! and the file they come from.

use super::loader::loc;
use super::MAX_XML_DEPTH;
use crate::messages::parse_error;
use quick_xml::encoding::Decoder;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use radiosity::Result;

/// One XML element.
#[derive(Clone, Debug)]
pub(super) struct Elem {
    pub(super) tag: String,
    pub(super) attrs: Vec<(String, String)>,
    pub(super) children: Vec<Elem>,
    /// 1-based line of its `<`.
    pub(super) line: u32,
    /// Index into [`Loader::files`].
    pub(super) src: usize,
}

/// Offsets of the newlines of a file, to turn byte offsets into lines.
pub(super) struct Lines(Vec<usize>);

impl Lines {
    pub(super) fn new(bytes: &[u8]) -> Lines {
        Lines(
            bytes
                .iter()
                .enumerate()
                .filter(|(_, &b)| b == b'\n')
                .map(|(i, _)| i)
                .collect(),
        )
    }
    pub(super) fn line(&self, pos: usize) -> u32 {
        u32::try_from(self.0.partition_point(|&nl| nl < pos) + 1).unwrap_or(u32::MAX)
    }
}

pub(super) fn parse_xml(bytes: &[u8], display: &str, src: usize) -> Result<Elem> {
    let bytes = bytes
        .strip_prefix(b"\xEF\xBB\xBF".as_slice())
        .unwrap_or(bytes);
    let lines = Lines::new(bytes);
    let at = |pos: usize| loc(display, lines.line(pos));
    let text = std::str::from_utf8(bytes)
        .map_err(|e| parse_error(at(e.valid_up_to()), "the file is not valid UTF-8"))?;
    let mut reader = Reader::from_str(text);
    let decoder = reader.decoder();
    let mut stack: Vec<Elem> = Vec::new();
    let mut root: Option<Elem> = None;
    loop {
        let start = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
        let event = match reader.read_event() {
            Ok(event) => event,
            Err(err) => {
                let pos = usize::try_from(reader.error_position()).unwrap_or(usize::MAX);
                return Err(parse_error(at(pos), format!("malformed XML: {err}")));
            }
        };
        match event {
            Event::Start(e) => {
                if stack.len() >= MAX_XML_DEPTH {
                    return Err(parse_error(
                        at(start),
                        format!("elements are nested more than {MAX_XML_DEPTH} deep"),
                    ));
                }
                stack.push(element(&e, decoder, lines.line(start), src, display)?);
            }
            Event::Empty(e) => {
                let elem = element(&e, decoder, lines.line(start), src, display)?;
                attach(&mut stack, &mut root, elem, display)?;
            }
            Event::End(_) => match stack.pop() {
                Some(done) => attach(&mut stack, &mut root, done, display)?,
                None => {
                    return Err(parse_error(
                        at(start),
                        "malformed XML: a closing tag without an opening tag",
                    ))
                }
            },
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(open) = stack.last() {
        return Err(parse_error(
            loc(display, open.line),
            format!("malformed XML: element <{}> is not closed", open.tag),
        ));
    }
    root.ok_or_else(|| parse_error(loc(display, 1), "no root element: expected <scene>"))
}

pub(super) fn element(
    e: &BytesStart<'_>,
    decoder: Decoder,
    line: u32,
    src: usize,
    display: &str,
) -> Result<Elem> {
    let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs = Vec::new();
    for attr in e.attributes() {
        let attr = attr.map_err(|err| {
            parse_error(
                loc(display, line),
                format!("malformed XML: bad attribute in <{tag}>: {err}"),
            )
        })?;
        let key = String::from_utf8_lossy(attr.key.as_ref()).into_owned();
        let value = attr
            .decode_and_unescape_value(decoder)
            .map_err(|err| {
                parse_error(
                    loc(display, line),
                    format!("malformed XML: bad value of attribute '{key}' in <{tag}>: {err}"),
                )
            })?
            .into_owned();
        attrs.push((key, value));
    }
    Ok(Elem {
        tag,
        attrs,
        children: Vec::new(),
        line,
        src,
    })
}

pub(super) fn attach(
    stack: &mut [Elem],
    root: &mut Option<Elem>,
    elem: Elem,
    display: &str,
) -> Result<()> {
    if let Some(parent) = stack.last_mut() {
        parent.children.push(elem);
    } else if root.is_some() {
        return Err(parse_error(
            loc(display, elem.line),
            format!(
                "malformed XML: a second root element <{}> (the file must hold one <scene>)",
                elem.tag
            ),
        ));
    } else {
        *root = Some(elem);
    }
    Ok(())
}
