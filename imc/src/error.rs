//! Typed decode and encode errors: each names the input and what is wrong with it.
//! Errors are values for a person or a caller to act on; nothing here panics or logs.

use thiserror::Error;

/// Why bytes could not be read as an IMC packet (or an LSF record).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    /// The buffer ends before the header, payload or footer it announces.
    #[error("truncated packet: need {needed} bytes, have {available}")]
    Truncated { needed: usize, available: usize },
    /// The first two bytes are neither 0xFE54 nor its byte-swapped form.
    #[error("bad sync word 0x{found:04X}: expected 0xFE54 (or 0x54FE for the other byte order)")]
    BadSync { found: u16 },
    /// The footer disagrees with the CRC-16/ARC of header + payload.
    #[error("bad CRC: header and payload hash to 0x{expected:04X}, footer says 0x{found:04X}")]
    BadCrc { expected: u16, found: u16 },
    /// The header names a message id this codec does not know.
    #[error("unknown message id {id} ({size} payload bytes)")]
    UnknownMessage { id: u16, size: u16 },
    /// The packet would exceed IMC's 65535-byte limit.
    #[error("packet of {total} bytes exceeds the IMC limit of 65535")]
    Oversized { total: usize },
    /// `decode` was given more bytes than the packet the header describes.
    #[error("{count} trailing bytes after a {packet_len}-byte packet")]
    TrailingBytes { packet_len: usize, count: usize },
    /// The header's size field disagrees with what the payload's fields use.
    #[error("{message}: header says {declared} payload bytes, its fields use {used}")]
    SizeMismatch {
        message: &'static str,
        declared: usize,
        used: usize,
    },
    /// A field inside the payload could not be read; `path` says which
    /// (e.g. `PlanDB.arg > PlanSpecification.maneuvers[2] > PlanManeuver.data`).
    #[error("{path}: {kind}")]
    Field { path: String, kind: FieldError },
}

/// What is wrong with one payload field.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FieldError {
    /// The payload ends inside the field.
    #[error("payload ends inside the field: need {needed} bytes, {available} left")]
    Truncated { needed: usize, available: usize },
    /// A rawdata/plaintext length or a message-list count promises more than the payload holds.
    #[error("length prefix {length} promises more than the {remaining} bytes left")]
    LengthPrefix { length: usize, remaining: usize },
    /// An inline or listed message has an id this codec does not know, so its length is unknown.
    #[error("inner message id {id} is not a message this codec knows")]
    UnknownInner { id: u16 },
    /// An inline or listed message is known but not of the type the field requires.
    #[error("inner message {found} where the field requires {expected}")]
    WrongInner {
        expected: &'static str,
        found: &'static str,
    },
    /// A plaintext field is not valid UTF-8 (IMC says ASCII; this codec accepts UTF-8, which keeps
    /// every accepted packet byte-for-byte re-encodable, and rejects the rest).
    #[error("text is not valid UTF-8")]
    InvalidText,
    /// Inline messages nest deeper than the codec accepts (guards the stack against crafted input).
    #[error("messages nested deeper than {max} levels")]
    TooDeep { max: usize },
}

impl DecodeError {
    /// A field error with no path yet; callers up the stack add theirs with [`Self::in_field`].
    pub(crate) fn field(kind: FieldError) -> Self {
        DecodeError::Field {
            path: String::new(),
            kind,
        }
    }

    /// Prefixes `message.field` to the path of a field error (other errors pass through).
    pub(crate) fn in_field(self, message: &str, field: &str) -> Self {
        match self {
            DecodeError::Field { path, kind } => DecodeError::Field {
                path: join_path(message, field, &path),
                kind,
            },
            other => other,
        }
    }

    /// Prefixes a list index `[i]` to the path of a field error.
    pub(crate) fn at_index(self, index: usize) -> Self {
        match self {
            DecodeError::Field { path, kind } => DecodeError::Field {
                path: join_index(index, &path),
                kind,
            },
            other => other,
        }
    }
}

/// Why a packet or payload could not be serialized.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum EncodeError {
    /// A rawdata or plaintext field, or a message list, is longer than a u16 prefix can count.
    #[error("{path}: length {length} exceeds the 65535 a u16 prefix can hold")]
    FieldTooLong { path: String, length: usize },
    /// The serialized packet (header + payload + CRC) would exceed 65535 bytes.
    #[error("packet of {total} bytes exceeds the IMC limit of 65535")]
    Oversized { total: usize },
    /// Inline messages nest deeper than a decoder would accept.
    #[error("{path}: messages nested deeper than {max} levels")]
    TooDeep { path: String, max: usize },
}

impl EncodeError {
    /// Prefixes `message.field` to the path of a field error.
    pub(crate) fn in_field(self, message: &str, field: &str) -> Self {
        match self {
            EncodeError::FieldTooLong { path, length } => EncodeError::FieldTooLong {
                path: join_path(message, field, &path),
                length,
            },
            EncodeError::TooDeep { path, max } => EncodeError::TooDeep {
                path: join_path(message, field, &path),
                max,
            },
            other => other,
        }
    }

    /// Prefixes a list index `[i]` to the path of a field error.
    pub(crate) fn at_index(self, index: usize) -> Self {
        match self {
            EncodeError::FieldTooLong { path, length } => EncodeError::FieldTooLong {
                path: join_index(index, &path),
                length,
            },
            EncodeError::TooDeep { path, max } => EncodeError::TooDeep {
                path: join_index(index, &path),
                max,
            },
            other => other,
        }
    }
}

fn join_path(message: &str, field: &str, inner: &str) -> String {
    if inner.is_empty() {
        format!("{message}.{field}")
    } else if inner.starts_with('[') {
        format!("{message}.{field}{inner}")
    } else {
        format!("{message}.{field} > {inner}")
    }
}

fn join_index(index: usize, inner: &str) -> String {
    if inner.is_empty() {
        format!("[{index}]")
    } else {
        format!("[{index}] > {inner}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_paths_read_from_outer_to_inner() {
        let e = DecodeError::field(FieldError::UnknownInner { id: 999 })
            .in_field("PlanManeuver", "data")
            .at_index(2)
            .in_field("PlanSpecification", "maneuvers")
            .in_field("PlanDB", "arg");
        assert_eq!(
            e.to_string(),
            "PlanDB.arg > PlanSpecification.maneuvers[2] > PlanManeuver.data: \
             inner message id 999 is not a message this codec knows"
        );
    }
}
