//! A small, bounded event walker over quick-xml shared by the datagram decoders and the file
//! readers: it resolves entities, rejects malformed documents with a byte offset, caps nesting
//! depth and element counts, and reports every element as an open/close pair. Datagrams in the
//! plain subset real peers send take a faster scanner ([`simple`]) with the same events.

mod simple;

use std::borrow::Cow;

use quick_xml::XmlVersion;
use quick_xml::events::{BytesRef, BytesStart, Event};
use quick_xml::reader::Reader;

use super::error::DecodeError;

/// What the walker reports to its visitor.
pub(crate) enum Node<'e> {
    /// An opening tag (also emitted for `<x/>`, immediately followed by `Close`).
    Open(&'e Element<'e>),
    /// The end of the element opened last.
    Close,
    /// Character data, CDATA or a resolved entity inside the root element.
    Text(&'e str),
}

/// An opening tag: its name and attributes, read through [`name`] and [`for_each_attr`].
pub(crate) enum Element<'e> {
    /// From quick-xml.
    Quick(&'e BytesStart<'e>),
    /// From the plain-subset scanner: attributes as `(key, value)`, values as written (they
    /// need no normalisation).
    Plain {
        name: &'e str,
        attrs: &'e [(&'e str, &'e str)],
    },
}

/// Limits and policies of one walk.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    pub max_depth: usize,
    pub max_elements: usize,
    /// Datagrams: a second root element is an error. Files: it (and what follows) is ignored.
    pub single_root: bool,
}

pub(crate) const DATAGRAM_LIMITS: Limits = Limits {
    max_depth: 8,
    max_elements: 1024,
    single_root: true,
};

pub(crate) const FILE_LIMITS: Limits = Limits {
    max_depth: 32,
    max_elements: 1_000_000,
    single_root: false,
};

fn xml_error(offset: u64, message: impl std::fmt::Display) -> DecodeError {
    DecodeError::Xml {
        offset: usize::try_from(offset).unwrap_or(usize::MAX),
        message: message.to_string(),
    }
}

/// The walker a [`read`] goes through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Walker {
    /// The plain-subset scanner: fast, but it hands on, part way through, what it does not take.
    Plain,
    /// quick-xml: every document, every error with its offset.
    General,
}

impl Walker {
    /// Walks `text` as [`walk`] does; `None` when the plain scanner hands the text on, possibly
    /// after `visit` has seen part of it.
    pub(crate) fn walk<F>(
        self,
        text: &str,
        limits: Limits,
        mut visit: F,
    ) -> Option<Result<(), DecodeError>>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        match self {
            Walker::Plain => simple::walk(text, limits, &mut visit),
            Walker::General => Some(walk(text, limits, visit)),
        }
    }
}

/// Reads a datagram with `read` through the plain scanner, and again from scratch through
/// quick-xml where the scanner hands it on. Each call of `read` must start from a fresh state
/// and give `None` only where its walk did.
pub(crate) fn read<T>(
    mut read: impl FnMut(Walker) -> Option<Result<T, DecodeError>>,
) -> Result<T, DecodeError> {
    match read(Walker::Plain) {
        Some(result) => result,
        None => read(Walker::General)
            .unwrap_or_else(|| Err(xml_error(0, "the general walker handed a document on"))),
    }
}

/// Walk `text` through quick-xml, calling `visit(node, depth, byte_offset)` for each node.
/// `depth` is 0 for the root element. Stops at the end of the root in files (when
/// `single_root` is false).
pub(crate) fn walk<F>(text: &str, limits: Limits, mut visit: F) -> Result<(), DecodeError>
where
    F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
{
    let mut reader = Reader::from_str(text);
    let mut depth: usize = 0;
    let mut elements: usize = 0;
    let mut root_seen = false;
    loop {
        let start_offset = reader.buffer_position();
        let offset = usize::try_from(start_offset).unwrap_or(usize::MAX);
        let event = reader
            .read_event()
            .map_err(|e| xml_error(reader.error_position(), e))?;
        match event {
            Event::Start(ref start) | Event::Empty(ref start) => {
                if depth == 0 {
                    if root_seen {
                        if limits.single_root {
                            return Err(xml_error(start_offset, "second root element"));
                        }
                        return Ok(());
                    }
                    root_seen = true;
                }
                elements += 1;
                check_open(limits, elements, depth, start_offset)?;
                visit(Node::Open(&Element::Quick(start)), depth, offset)?;
                if matches!(event, Event::Empty(_)) {
                    visit(Node::Close, depth, offset)?;
                } else {
                    depth += 1;
                }
            }
            Event::End(_) => {
                // quick-xml checks that the name matches the open element.
                depth = depth.saturating_sub(1);
                visit(Node::Close, depth, offset)?;
            }
            Event::Text(t) => {
                if depth == 0 {
                    if !t.trim_matches(is_xml_space).is_empty() {
                        return Err(if root_seen {
                            DecodeError::TrailingContent { offset }
                        } else {
                            xml_error(start_offset, "text before the root element")
                        });
                    }
                } else {
                    visit(Node::Text(&t.xml10_content()), depth, offset)?;
                }
            }
            Event::CData(c) => {
                if depth == 0 {
                    return Err(xml_error(start_offset, "CDATA outside the root element"));
                }
                visit(Node::Text(&c.xml10_content()), depth, offset)?;
            }
            Event::GeneralRef(r) => {
                if depth == 0 {
                    return Err(xml_error(start_offset, "entity outside the root element"));
                }
                visit(
                    Node::Text(&resolve_entity(&r, start_offset)?),
                    depth,
                    offset,
                )?;
            }
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) | Event::DocType(_) => {}
            Event::Eof => {
                if depth > 0 {
                    return Err(xml_error(start_offset, "unexpected end of document"));
                }
                if !root_seen {
                    return Err(xml_error(start_offset, "no root element"));
                }
                return Ok(());
            }
        }
    }
}

/// The limits an element opened at `depth`, the `elements`-th of the document, must keep.
fn check_open(
    limits: Limits,
    elements: usize,
    depth: usize,
    start_offset: u64,
) -> Result<(), DecodeError> {
    if elements > limits.max_elements {
        return Err(xml_error(start_offset, "too many elements"));
    }
    if depth >= limits.max_depth {
        return Err(xml_error(start_offset, "elements nested too deeply"));
    }
    Ok(())
}

/// The text of a character reference or a predefined entity; any other entity is an error.
fn resolve_entity<'r>(r: &'r BytesRef<'_>, start_offset: u64) -> Result<Cow<'r, str>, DecodeError> {
    match r.resolve_char_ref() {
        Ok(Some(c)) => Ok(Cow::Owned(c.to_string())),
        Ok(None) => match quick_xml::escape::resolve_predefined_entity(r) {
            Some(s) => Ok(Cow::Borrowed(s)),
            None => Err(xml_error(
                start_offset,
                format_args!("unknown entity &{};", &**r),
            )),
        },
        Err(e) => Err(xml_error(start_offset, e)),
    }
}

pub(crate) fn is_xml_space(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\r' | '\n')
}

/// Call `f(name, value)` for every attribute of `start`, in document order, with entities
/// resolved.
pub(crate) fn for_each_attr<F>(
    start: &Element<'_>,
    offset: usize,
    mut f: F,
) -> Result<(), DecodeError>
where
    F: FnMut(&str, &str) -> Result<(), DecodeError>,
{
    let start = match start {
        Element::Quick(start) => start,
        Element::Plain { attrs, .. } => {
            for &(key, value) in *attrs {
                f(key, value)?;
            }
            return Ok(());
        }
    };
    for attr in start.attributes() {
        let attr = attr.map_err(|e| xml_error(offset as u64, e))?;
        // Short values without entities or line breaks need no normalisation; checking that
        // here is much cheaper than quick-xml's general path.
        let raw: &str = &attr.value;
        if !raw
            .bytes()
            .any(|b| matches!(b, b'&' | b'\t' | b'\n' | b'\r'))
        {
            f(attr.key.0, raw)?;
            continue;
        }
        let value = attr
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| xml_error(offset as u64, e))?;
        f(attr.key.0, &value)?;
    }
    Ok(())
}

/// The element's name as written.
pub(crate) fn name<'b>(start: &'b Element<'_>) -> &'b str {
    match start {
        Element::Quick(start) => start.name().0,
        Element::Plain { name, .. } => name,
    }
}

/// Strict number parsing of simulator output and files: white space trimmed, a decimal comma
/// accepted; anything else that is not a finite number is `None`.
pub(crate) fn parse_f64(value: &str) -> Option<f64> {
    let trimmed = value.trim_matches(is_xml_space);
    let parsed = if trimmed.contains(',') {
        trimmed.replace(',', ".").parse::<f64>().ok()
    } else {
        trimmed.parse::<f64>().ok()
    };
    parsed.filter(|v| v.is_finite())
}

/// Strict integer parsing (white space trimmed, optional sign).
pub(crate) fn parse_i64(value: &str) -> Option<i64> {
    value.trim_matches(is_xml_space).parse::<i64>().ok()
}

/// Parsing as the reference's Qt reader does for client input: unparsable means 0.
pub(crate) fn lenient_f64(value: &str) -> f64 {
    parse_f64(value).unwrap_or(0.0)
}

/// Qt `toInt` semantics for ids: unparsable, negative or out of range means 0.
pub(crate) fn lenient_u32(value: &str) -> u32 {
    parse_i64(value)
        .and_then(|v| u32::try_from(v).ok())
        .unwrap_or(0)
}

/// Byte length of the text the reference reads: everything before the first NUL, then without
/// trailing white space. Returns the UTF-8 text.
pub(crate) fn datagram_text(bytes: &[u8]) -> Result<&str, DecodeError> {
    let end = first_nul(bytes).unwrap_or(bytes.len());
    let cut = bytes.get(..end).unwrap_or(bytes);
    let text = std::str::from_utf8(cut).map_err(|e| DecodeError::NotUtf8 {
        offset: e.valid_up_to(),
    })?;
    let text = text.trim_end_matches(is_xml_space);
    if text.trim_start_matches(is_xml_space).is_empty() {
        return Err(DecodeError::Empty);
    }
    Ok(text)
}

/// Index of the first NUL byte, eight bytes at a time.
pub(crate) fn first_nul(bytes: &[u8]) -> Option<usize> {
    const LOW: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let mut chunks = bytes.chunks_exact(8);
    let mut base = 0;
    for chunk in &mut chunks {
        let mut word = [0u8; 8];
        word.copy_from_slice(chunk);
        let x = u64::from_le_bytes(word);
        if x.wrapping_sub(LOW) & !x & HIGH != 0 {
            return chunk.iter().position(|&b| b == 0).map(|i| base + i);
        }
        base += 8;
    }
    chunks
        .remainder()
        .iter()
        .position(|&b| b == 0)
        .map(|i| base + i)
}

#[cfg(test)]
mod tests {
    use super::first_nul;

    #[test]
    fn first_nul_finds_the_first_zero_anywhere() {
        assert_eq!(first_nul(b""), None);
        assert_eq!(first_nul(b"abc"), None);
        assert_eq!(first_nul(b"abcdefghijklmnop"), None);
        for at in 0..20 {
            let mut bytes = vec![b'x'; 20];
            bytes[at] = 0;
            if at + 3 < 20 {
                bytes[at + 3] = 0;
            }
            assert_eq!(first_nul(&bytes), Some(at));
        }
        // Bytes >= 0x80 next to a zero do not confuse the word test.
        assert_eq!(
            first_nul(&[0x80, 0xff, 0x01, 0x81, 0, 0x80, 0x80, 0x80, 0]),
            Some(4)
        );
        assert_eq!(first_nul(&[0x80; 9]), None);
    }
}
