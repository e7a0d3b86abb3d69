//! The plain subset of XML that simulators and clients send in practice: elements with quoted
//! attributes, text and CDATA; no declaration, comment, entity or carriage return; ASCII names;
//! attribute values without tabs or line breaks. A document in it is scanned here, in one pass and
//! more than twice as fast as through quick-xml, with exactly the events and offsets quick-xml
//! gives. Where a document leaves the subset (malformed ones included) the scan stops, and
//! [`super::read`] reads it again from scratch through quick-xml, which reports any error.

use super::{DecodeError, Element, Limits, Node};

/// Open elements the scanner tracks; deeper documents take the general walker.
const MAX_DEPTH: usize = 8;
/// Attributes of one tag the scanner checks for duplicates; more take the general walker.
const MAX_ATTRS: usize = 16;

/// Why a scan stopped.
enum Stop {
    /// The text leaves the plain subset.
    Unsupported,
    /// The visitor refused a node.
    Visit(DecodeError),
}

/// Walks `text` as [`super::walk`] does when it lies in the plain subset; `None` where it
/// leaves it, after `visit` may have seen the nodes before that point.
pub(super) fn walk<F>(text: &str, limits: Limits, visit: &mut F) -> Option<Result<(), DecodeError>>
where
    F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
{
    if !limits.single_root {
        return None;
    }
    match scan(text, limits, visit) {
        Ok(()) => Some(Ok(())),
        Err(Stop::Visit(e)) => Some(Err(e)),
        Err(Stop::Unsupported) => None,
    }
}

fn scan<F>(text: &str, limits: Limits, visit: &mut F) -> Result<(), Stop>
where
    F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
{
    let mut scanner = Scanner {
        text,
        limits,
        open: [""; MAX_DEPTH],
        depth: 0,
        elements: 0,
        root_done: false,
        at: 0,
    };
    while scanner.at < text.len() {
        scanner.node(visit)?;
    }
    if scanner.depth > 0 || !scanner.root_done {
        return Err(Stop::Unsupported);
    }
    Ok(())
}

/// Where a scan is: the elements open, how many were opened, the byte it reads next.
struct Scanner<'t> {
    text: &'t str,
    limits: Limits,
    open: [&'t str; MAX_DEPTH],
    depth: usize,
    elements: usize,
    root_done: bool,
    at: usize,
}

impl<'t> Scanner<'t> {
    /// Reads the node at `at` (text, CDATA, an end tag or a start tag) and moves past it.
    fn node<F>(&mut self, visit: &mut F) -> Result<(), Stop>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        let rest = self.text.get(self.at..).ok_or(Stop::Unsupported)?;
        if !rest.starts_with('<') {
            self.text_run(visit)
        } else if let Some(data) = rest.strip_prefix("<![CDATA[") {
            self.cdata(data, visit)
        } else if rest.starts_with("</") {
            self.end_tag(visit)
        } else {
            self.start_tag(visit)
        }
    }

    fn text_run<F>(&mut self, visit: &mut F) -> Result<(), Stop>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        let end = text_end(self.text.as_bytes(), self.at).ok_or(Stop::Unsupported)?;
        let run = self.text.get(self.at..end).ok_or(Stop::Unsupported)?;
        if self.depth == 0 {
            if !run.bytes().all(is_space) {
                return Err(Stop::Unsupported);
            }
        } else {
            visit(Node::Text(run), self.depth, self.at).map_err(Stop::Visit)?;
        }
        self.at = end;
        Ok(())
    }

    /// `data`: the text after `<![CDATA[`.
    fn cdata<F>(&mut self, data: &'t str, visit: &mut F) -> Result<(), Stop>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        let end = data.find("]]>").ok_or(Stop::Unsupported)?;
        let data = &data[..end];
        if self.depth == 0 || data.contains('\r') {
            return Err(Stop::Unsupported);
        }
        visit(Node::Text(data), self.depth, self.at).map_err(Stop::Visit)?;
        self.at += "<![CDATA[".len() + end + "]]>".len();
        Ok(())
    }

    fn end_tag<F>(&mut self, visit: &mut F) -> Result<(), Stop>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        let bytes = self.text.as_bytes();
        let name_end = name_end(bytes, self.at + 2).ok_or(Stop::Unsupported)?;
        let name = self
            .text
            .get(self.at + 2..name_end)
            .ok_or(Stop::Unsupported)?;
        let depth = self.depth;
        if depth == 0 || self.open[depth - 1] != name || bytes.get(name_end) != Some(&b'>') {
            return Err(Stop::Unsupported);
        }
        self.depth -= 1;
        visit(Node::Close, self.depth, self.at).map_err(Stop::Visit)?;
        self.root_done |= self.depth == 0;
        self.at = name_end + 1;
        Ok(())
    }

    fn start_tag<F>(&mut self, visit: &mut F) -> Result<(), Stop>
    where
        F: FnMut(Node<'_>, usize, usize) -> Result<(), DecodeError>,
    {
        self.elements += 1;
        let (depth, limits) = (self.depth, self.limits);
        // Beyond the limits the general walker reports the error.
        if self.root_done
            || depth >= MAX_DEPTH.min(limits.max_depth)
            || self.elements > limits.max_elements
        {
            return Err(Stop::Unsupported);
        }
        let name_end = name_end(self.text.as_bytes(), self.at + 1).ok_or(Stop::Unsupported)?;
        let name = self
            .text
            .get(self.at + 1..name_end)
            .ok_or(Stop::Unsupported)?;
        let mut pairs = [("", ""); MAX_ATTRS];
        let tag = attributes(self.text, name_end, &mut pairs).ok_or(Stop::Unsupported)?;
        let attrs = &pairs[..tag.attrs];
        visit(Node::Open(&Element::Plain { name, attrs }), depth, self.at).map_err(Stop::Visit)?;
        if tag.empty {
            visit(Node::Close, depth, self.at).map_err(Stop::Visit)?;
            self.root_done |= depth == 0;
        } else {
            self.open[depth] = name;
            self.depth += 1;
        }
        self.at = tag.end;
        Ok(())
    }
}

/// Where the character data starting at `from` ends (the next `<`, or the end); `None` if it
/// holds an entity or a carriage return.
fn text_end(bytes: &[u8], from: usize) -> Option<usize> {
    let rest = bytes.get(from..)?;
    match rest.iter().position(|&b| is(b, TEXT_STOP)) {
        None => Some(bytes.len()),
        Some(i) if rest[i] == b'<' => Some(from + i),
        Some(_) => None,
    }
}

/// Byte classes, one bit each, looked up in [`CLASSES`].
const SPACE: u8 = 1;
const NAME_START: u8 = 2;
const NAME: u8 = 4;
/// Ends or spoils character data: `<`, `&`, carriage return.
const TEXT_STOP: u8 = 8;
/// Spoils an attribute value: `<`, `&`, tab, line feed, carriage return.
const VALUE_STOP: u8 = 16;

const CLASSES: [u8; 256] = classes();

const fn classes() -> [u8; 256] {
    let mut table = [0u8; 256];
    let mut b = 0;
    while b < 256 {
        let c = b as u8;
        let mut class = 0;
        if matches!(c, b' ' | b'\t' | b'\n' | b'\r') {
            class |= SPACE;
        }
        if c.is_ascii_alphabetic() || c == b'_' || c == b':' {
            class |= NAME_START | NAME;
        }
        if c.is_ascii_digit() || c == b'.' || c == b'-' {
            class |= NAME;
        }
        if matches!(c, b'<' | b'&' | b'\r') {
            class |= TEXT_STOP;
        }
        if matches!(c, b'<' | b'&' | b'\t' | b'\n' | b'\r') {
            class |= VALUE_STOP;
        }
        table[b] = class;
        b += 1;
    }
    table
}

fn is(b: u8, class: u8) -> bool {
    CLASSES[usize::from(b)] & class != 0
}

fn is_space(b: u8) -> bool {
    is(b, SPACE)
}

fn is_name_start(b: u8) -> bool {
    is(b, NAME_START)
}

fn is_name_byte(b: u8) -> bool {
    is(b, NAME)
}

/// The end of the ASCII name starting at `from`, where a space, `/` or `>` follows it.
fn name_end(bytes: &[u8], from: usize) -> Option<usize> {
    if !is_name_start(*bytes.get(from)?) {
        return None;
    }
    let mut at = from + 1;
    while bytes.get(at).is_some_and(|&b| is_name_byte(b)) {
        at += 1;
    }
    matches!(bytes.get(at), Some(b) if is_space(*b) || *b == b'/' || *b == b'>').then_some(at)
}

/// A start tag read past its name.
struct StartTag {
    /// How many attributes went into the pairs.
    attrs: usize,
    /// `<x/>`.
    empty: bool,
    /// Just past the closing `>`.
    end: usize,
}

/// Reads the attributes of the start tag whose name ends at `from` into `pairs` (values as
/// written), up to its `>` or `/>`; `None` where it leaves the plain subset: a value with `<`,
/// `&`, a tab or a line break, attributes not set apart by white space, a repeated key.
fn attributes<'a>(
    text: &'a str,
    from: usize,
    pairs: &mut [(&'a str, &'a str); MAX_ATTRS],
) -> Option<StartTag> {
    let bytes = text.as_bytes();
    let mut at = from;
    let mut attrs = 0;
    loop {
        let spaced = skip_space(bytes, &mut at);
        match *bytes.get(at)? {
            b'>' => {
                return Some(StartTag {
                    attrs,
                    empty: false,
                    end: at + 1,
                });
            }
            b'/' if bytes.get(at + 1) == Some(&b'>') => {
                return Some(StartTag {
                    attrs,
                    empty: true,
                    end: at + 2,
                });
            }
            b if spaced && is_name_start(b) && attrs < MAX_ATTRS => {
                let (key, value) = attribute(text, &mut at)?;
                if pairs[..attrs].iter().any(|(k, _)| *k == key) {
                    return None;
                }
                pairs[attrs] = (key, value);
                attrs += 1;
            }
            _ => return None,
        }
    }
}

/// Moves `at` past white space; whether there was any.
fn skip_space(bytes: &[u8], at: &mut usize) -> bool {
    let start = *at;
    while bytes.get(*at).is_some_and(|&b| is_space(b)) {
        *at += 1;
    }
    *at > start
}

/// One `key = "value"` at `at`, moving `at` past it.
fn attribute<'a>(text: &'a str, at: &mut usize) -> Option<(&'a str, &'a str)> {
    let bytes = text.as_bytes();
    let key_start = *at;
    while bytes.get(*at).is_some_and(|&b| is_name_byte(b)) {
        *at += 1;
    }
    let key = text.get(key_start..*at)?;
    skip_space(bytes, at);
    if bytes.get(*at) != Some(&b'=') {
        return None;
    }
    *at += 1;
    skip_space(bytes, at);
    let quote = *bytes.get(*at)?;
    if quote != b'"' && quote != b'\'' {
        return None;
    }
    let value_start = *at + 1;
    let rest = bytes.get(value_start..)?;
    let len = rest
        .iter()
        .position(|&b| b == quote || is(b, VALUE_STOP))
        .filter(|&i| rest[i] == quote)?;
    let end = value_start + len;
    *at = end + 1;
    Some((key, text.get(value_start..end)?))
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::super::{DATAGRAM_LIMITS, datagram_text, for_each_attr, name};
    use super::*;

    /// One event as the visitor saw it: kind, name or text, attributes, depth, offset.
    type Event = (char, String, Vec<(String, String)>, usize, usize);

    fn record(
        node: Node<'_>,
        depth: usize,
        offset: usize,
        into: &mut Vec<Event>,
    ) -> Result<(), DecodeError> {
        let event = match node {
            Node::Open(start) => {
                let mut attrs = Vec::new();
                for_each_attr(start, offset, |k, v| {
                    attrs.push((k.to_string(), v.to_string()));
                    Ok(())
                })?;
                ('o', name(start).to_string(), attrs, depth, offset)
            }
            Node::Close => ('c', String::new(), Vec::new(), depth, offset),
            Node::Text(t) => ('t', t.to_string(), Vec::new(), depth, offset),
        };
        into.push(event);
        Ok(())
    }

    /// The plain scanner's events, and whether it took the whole text.
    fn plain(text: &str) -> (Vec<Event>, bool) {
        let mut events = Vec::new();
        let walked = walk(text, DATAGRAM_LIMITS, &mut |n, d, o| {
            record(n, d, o, &mut events)
        });
        if let Some(result) = &walked {
            assert_eq!(result, &Ok(()), "{text:?}");
        }
        (events, walked.is_some())
    }

    /// quick-xml's events, up to its error if there is one.
    fn general(text: &str) -> (Vec<Event>, Result<(), DecodeError>) {
        let mut events = Vec::new();
        let result = super::super::walk(text, DATAGRAM_LIMITS, |n, d, o| {
            record(n, d, o, &mut events)
        });
        (events, result)
    }

    /// Whatever the plain scanner takes, quick-xml takes with the same events; where it hands a
    /// text on, what it visited first is what quick-xml visits first. Whether it took the text.
    fn agrees(text: &str) -> bool {
        let (plain_events, took) = plain(text);
        let (general_events, result) = general(text);
        if took {
            assert_eq!(result, Ok(()), "{text:?}");
            assert_eq!(plain_events, general_events, "{text:?}");
        } else {
            assert!(general_events.starts_with(&plain_events), "{text:?}");
        }
        took
    }

    #[test]
    fn captured_measures_and_actions_take_the_plain_scanner_with_the_general_events() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/wire");
        let mut files = 0;
        for entry in std::fs::read_dir(dir).expect("tests/fixtures/wire") {
            let path = entry.expect("a directory entry").path();
            if path.extension().is_none_or(|e| e != "bin") {
                continue;
            }
            let bytes = std::fs::read(&path).expect("a fixture");
            let Ok(text) = datagram_text(&bytes) else {
                continue;
            };
            let hot = path.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                !n.contains("-bad-") && (n.contains("-measures") || n.contains("-actions"))
            });
            let scanned = agrees(text);
            assert!(scanned || !hot, "{} left the plain subset", path.display());
            files += usize::from(hot);
        }
        assert!(files >= 20, "{files} Measures and Actions");
    }

    #[test]
    fn plain_forms_are_scanned_and_the_rest_handed_on() {
        let plain_forms = [
            "<a/>",
            " \n<a x='1' y = \"2\"/>\n",
            "<a x=\"1>2\"><b/>text with > and é<c></c></a>",
            "<Measures Time=\"3\"><Message From=\"2\">hi there</Message></Measures>",
            "<a>x<![CDATA[<b>&]]]]><![CDATA[>]]>y</a>",
        ];
        for text in plain_forms {
            assert!(agrees(text), "{text:?}");
        }
        let handed_on = [
            "<?xml version=\"1.0\"?><a/>",
            "<a><!-- c --></a>",
            "<![CDATA[x]]><a/>",
            "<a><![CDATA[x\r]]></a>",
            "<a>&amp;</a>",
            "<a x=\"&lt;\"/>",
            "<a>\r\n</a>",
            "<a x=\"1\tb\"/>",
            "<a x=\"1\" x=\"2\"/>",
            "<a x=\"1\"y=\"2\"/>",
            "<a x/>",
            "<a></b>",
            "<a></a >",
            "<a/><b/>",
            "<a/>tail",
            "lead<a/>",
            "<a>",
            "<é/>",
            "<1a/>",
            "<a><a><a><a><a><a><a><a><a/></a></a></a></a></a></a></a></a>",
        ];
        for text in handed_on {
            assert!(!agrees(text), "{text:?} was scanned");
        }
    }

    /// A random element, rendered: names, attribute spellings and texts that the plain subset
    /// takes and some it does not.
    fn element() -> impl Strategy<Value = String> {
        let name = prop::sample::select(vec!["a", "Bb", "c.d", "e-1", "_f", "g:h"]);
        let attr = prop::sample::select(vec![
            " x=\"1\"",
            " y='2'",
            " z = \"a>b\"",
            "\n\tw=\"\"",
            " v=\"é\"",
            " x=\"3\"",
        ]);
        let leaf = (name.clone(), prop::collection::vec(attr.clone(), 0..4))
            .prop_map(|(n, attrs)| format!("<{n}{}/>", attrs.concat()));
        leaf.prop_recursive(4, 24, 4, move |inner| {
            let text = prop::sample::select(vec![
                "",
                "\n\t",
                "text",
                "a > b",
                "é",
                "<![CDATA[c<&]]>",
                "&amp;",
                "x\r\ny",
            ]);
            (
                name.clone(),
                prop::collection::vec(attr.clone(), 0..3),
                prop::collection::vec((text, inner), 0..4),
                prop::sample::select(vec!["", " "]),
            )
                .prop_map(|(n, attrs, children, close_space)| {
                    let body: String = children
                        .into_iter()
                        .map(|(t, c)| format!("{t}{c}"))
                        .collect();
                    format!("<{n}{}>{body}</{n}{close_space}>", attrs.concat())
                })
        })
    }

    /// A document, sometimes damaged: a piece spliced in at some byte, or a byte cut out.
    fn document() -> impl Strategy<Value = String> {
        let piece = prop::sample::select(vec![
            "<", ">", "/", "\"", "'", "=", " ", "&", "<!--c-->", "<b/>", "</a>", "\r", "x",
        ]);
        (
            element(),
            prop::option::of((any::<prop::sample::Index>(), piece)),
            any::<bool>(),
        )
            .prop_map(|(doc, splice, cut)| {
                let mut doc = doc;
                if let Some((at, piece)) = splice {
                    let at = at.index(doc.len() + 1);
                    if doc.is_char_boundary(at) {
                        doc.insert_str(at, piece);
                    }
                }
                let middle = doc.len() / 2;
                if cut && middle < doc.len() && doc.is_char_boundary(middle) {
                    doc.remove(middle);
                }
                doc
            })
    }

    proptest! {
        #[test]
        fn the_plain_scanner_never_disagrees_with_quick_xml(doc in document()) {
            agrees(&doc);
        }
    }
}
