//! Field codecs: how each IMC field type (integers, floats, rawdata, plaintext, inline message,
//! message-list) is read and written, plus a read-only view of field values for tools and tests.
//! Never allocates from an untrusted count before checking the bytes exist.

use crate::error::{DecodeError, EncodeError, FieldError};
use crate::messages::{Message, MessageType};
use crate::wire::{Reader, Writer};

/// Deepest nesting of inline messages accepted (a top-level message is depth 0). Real plans nest 3
/// deep (PlanDB > PlanSpecification > PlanManeuver > Goto); the limit bounds recursion on crafted input.
pub const MAX_NESTING_DEPTH: usize = 16;

/// The id that stands for "no message" in an inline message field.
pub const NULL_MESSAGE_ID: u16 = 65535;

/// One field's value, borrowed from a message, for generic display, logging and cross-checks.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldValue<'a> {
    U8(u8),
    U16(u16),
    U32(u32),
    I32(i32),
    F32(f32),
    F64(f64),
    /// plaintext
    Text(&'a str),
    /// rawdata
    Raw(&'a [u8]),
    /// inline message; `None` is the null message (id 65535)
    Message(Option<MessageView<'a>>),
    /// message-list
    List(Vec<MessageView<'a>>),
}

/// A message seen as its id, name and named field values (in declaration order).
#[derive(Debug, Clone, PartialEq)]
pub struct MessageView<'a> {
    pub id: u16,
    pub name: &'static str,
    pub fields: Vec<(&'static str, FieldValue<'a>)>,
}

/// The payload fields of one message type, in declaration order.
pub(crate) trait Fields: Sized {
    fn write_fields(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError>;
    fn read_fields(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError>;
    fn field_values(&self) -> Vec<(&'static str, FieldValue<'_>)>;
}

/// One field type's wire codec.
pub(crate) trait Field: Sized {
    fn put(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError>;
    fn get(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError>;
    fn value(&self) -> FieldValue<'_>;
}

macro_rules! number_field {
    ($ty:ty, $method:ident, $variant:ident) => {
        impl Field for $ty {
            fn put(&self, w: &mut Writer, _depth: usize) -> Result<(), EncodeError> {
                w.$method(*self);
                Ok(())
            }
            fn get(r: &mut Reader<'_>, _depth: usize) -> Result<Self, DecodeError> {
                r.$method()
            }
            fn value(&self) -> FieldValue<'_> {
                FieldValue::$variant(*self)
            }
        }
    };
}

number_field!(u8, u8, U8);
number_field!(u16, u16, U16);
number_field!(u32, u32, U32);
number_field!(i32, i32, I32);
number_field!(f32, f32, F32);
number_field!(f64, f64, F64);

/// plaintext: u16 length + text.
impl Field for String {
    fn put(&self, w: &mut Writer, _depth: usize) -> Result<(), EncodeError> {
        w.prefixed_bytes(self.as_bytes())
    }
    fn get(r: &mut Reader<'_>, _depth: usize) -> Result<Self, DecodeError> {
        let bytes = r.prefixed_bytes()?;
        match std::str::from_utf8(bytes) {
            Ok(text) => Ok(text.to_owned()),
            Err(_) => Err(DecodeError::field(FieldError::InvalidText)),
        }
    }
    fn value(&self) -> FieldValue<'_> {
        FieldValue::Text(self)
    }
}

/// rawdata: u16 length + bytes.
impl Field for Vec<u8> {
    fn put(&self, w: &mut Writer, _depth: usize) -> Result<(), EncodeError> {
        w.prefixed_bytes(self)
    }
    fn get(r: &mut Reader<'_>, _depth: usize) -> Result<Self, DecodeError> {
        Ok(r.prefixed_bytes()?.to_vec())
    }
    fn value(&self) -> FieldValue<'_> {
        FieldValue::Raw(self)
    }
}

/// The depth of a message nested inside a field of a message at `depth`, or an error past the limit.
pub(crate) fn nested_depth_for_decode(depth: usize) -> Result<usize, DecodeError> {
    let inner = depth + 1;
    if inner > MAX_NESTING_DEPTH {
        Err(DecodeError::field(FieldError::TooDeep {
            max: MAX_NESTING_DEPTH,
        }))
    } else {
        Ok(inner)
    }
}

pub(crate) fn nested_depth_for_encode(depth: usize) -> Result<usize, EncodeError> {
    let inner = depth + 1;
    if inner > MAX_NESTING_DEPTH {
        Err(EncodeError::TooDeep {
            path: String::new(),
            max: MAX_NESTING_DEPTH,
        })
    } else {
        Ok(inner)
    }
}

/// Reads any known message after its id has been read; unknown ids are a field error.
fn read_inner(id: u16, r: &mut Reader<'_>, depth: usize) -> Result<Message, DecodeError> {
    match Message::read_payload(id, r, depth) {
        Some(result) => result,
        None => Err(DecodeError::field(FieldError::UnknownInner { id })),
    }
}

/// A message-list count, checked against the bytes left (each element needs at least its u16 id).
fn read_count(r: &mut Reader<'_>) -> Result<usize, DecodeError> {
    let count = usize::from(r.u16()?);
    let remaining = r.remaining();
    if count.saturating_mul(2) > remaining {
        return Err(DecodeError::field(FieldError::LengthPrefix {
            length: count,
            remaining,
        }));
    }
    Ok(count)
}

fn write_count(w: &mut Writer, count: usize) -> Result<(), EncodeError> {
    let n = u16::try_from(count).map_err(|_| EncodeError::FieldTooLong {
        path: String::new(),
        length: count,
    })?;
    w.u16(n);
    Ok(())
}

/// Inline message of any known type: u16 id + payload, 65535 = none.
impl Field for Option<Box<Message>> {
    fn put(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError> {
        match self {
            None => w.u16(NULL_MESSAGE_ID),
            Some(m) => {
                let inner = nested_depth_for_encode(depth)?;
                w.u16(m.id());
                m.write_payload(w, inner)?;
            }
        }
        Ok(())
    }
    fn get(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError> {
        let id = r.u16()?;
        if id == NULL_MESSAGE_ID {
            return Ok(None);
        }
        let inner = nested_depth_for_decode(depth)?;
        Ok(Some(Box::new(read_inner(id, r, inner)?)))
    }
    fn value(&self) -> FieldValue<'_> {
        FieldValue::Message(self.as_deref().map(Message::view))
    }
}

/// Message-list of any known types: u16 count, then u16 id + payload each.
impl Field for Vec<Message> {
    fn put(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError> {
        write_count(w, self.len())?;
        if self.is_empty() {
            return Ok(());
        }
        let inner = nested_depth_for_encode(depth)?;
        for (i, m) in self.iter().enumerate() {
            w.u16(m.id());
            m.write_payload(w, inner).map_err(|e| e.at_index(i))?;
        }
        Ok(())
    }
    fn get(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError> {
        let count = read_count(r)?;
        let mut list = Vec::with_capacity(count);
        if count > 0 {
            let inner = nested_depth_for_decode(depth)?;
            for i in 0..count {
                let item = r
                    .u16()
                    .and_then(|id| read_inner(id, r, inner))
                    .map_err(|e| e.at_index(i))?;
                list.push(item);
            }
        }
        Ok(list)
    }
    fn value(&self) -> FieldValue<'_> {
        FieldValue::List(self.iter().map(Message::view).collect())
    }
}

/// Message-list of one concrete type (e.g. `beam_config` of BeamConfig): any other id is rejected.
impl<T: MessageType + Fields> Field for Vec<T> {
    fn put(&self, w: &mut Writer, depth: usize) -> Result<(), EncodeError> {
        write_count(w, self.len())?;
        if self.is_empty() {
            return Ok(());
        }
        let inner = nested_depth_for_encode(depth)?;
        for (i, m) in self.iter().enumerate() {
            w.u16(T::ID);
            m.write_fields(w, inner).map_err(|e| e.at_index(i))?;
        }
        Ok(())
    }
    fn get(r: &mut Reader<'_>, depth: usize) -> Result<Self, DecodeError> {
        let count = read_count(r)?;
        let mut list = Vec::with_capacity(count);
        if count > 0 {
            let inner = nested_depth_for_decode(depth)?;
            for i in 0..count {
                let item = read_typed::<T>(r, inner).map_err(|e| e.at_index(i))?;
                list.push(item);
            }
        }
        Ok(list)
    }
    fn value(&self) -> FieldValue<'_> {
        FieldValue::List(self.iter().map(view_of).collect())
    }
}

fn read_typed<T: MessageType + Fields>(r: &mut Reader<'_>, depth: usize) -> Result<T, DecodeError> {
    let id = r.u16()?;
    if id == T::ID {
        return T::read_fields(r, depth);
    }
    Err(DecodeError::field(match Message::name_of(id) {
        Some(found) => FieldError::WrongInner {
            expected: T::NAME,
            found,
        },
        None => FieldError::UnknownInner { id },
    }))
}

/// The view of one concrete message.
pub(crate) fn view_of<T: MessageType + Fields>(m: &T) -> MessageView<'_> {
    MessageView {
        id: T::ID,
        name: T::NAME,
        fields: m.field_values(),
    }
}

/// The IMC name of a field from its Rust identifier (`r#type` is IMC's `type`).
pub(crate) fn field_name(ident: &'static str) -> &'static str {
    ident.strip_prefix("r#").unwrap_or(ident)
}
