//! Typed decoding errors: every malformed input names what was wrong; nothing panics.

/// Why a datagram or an XML document could not be decoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    #[error("empty datagram")]
    Empty,
    #[error("datagram of {len} bytes exceeds the limit of {limit}")]
    TooLarge { len: usize, limit: usize },
    #[error("text is not UTF-8 (byte {offset})")]
    NotUtf8 { offset: usize },
    #[error("malformed XML at byte {offset}: {message}")]
    Xml { offset: usize, message: String },
    #[error("unexpected root element <{0}>")]
    UnexpectedRoot(String),
    #[error("unknown element <{element}> inside <{parent}>")]
    UnknownElement { parent: String, element: String },
    #[error("<{element}> lacks the {attribute} attribute")]
    MissingAttribute {
        element: &'static str,
        attribute: &'static str,
    },
    #[error("<{element}> {attribute}={value:?} is not a valid value")]
    BadValue {
        element: String,
        attribute: String,
        value: String,
    },
    #[error("content after the root element at byte {offset}")]
    TrailingContent { offset: usize },
}

impl DecodeError {
    /// Byte offset of the problem in the decoded text, when known.
    pub fn offset(&self) -> Option<usize> {
        match self {
            DecodeError::NotUtf8 { offset }
            | DecodeError::Xml { offset, .. }
            | DecodeError::TrailingContent { offset } => Some(*offset),
            _ => None,
        }
    }
}
