//! Byte cursors for IMC's primitive field types, in either byte order.
//! They read and write numbers and length-prefixed bytes only; they know no message layouts.

use crate::error::{DecodeError, EncodeError, FieldError};

/// Byte order of a packet on the wire, told apart by the sync word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ByteOrder {
    /// Sync reads `54 FE`: what every practical sender (x86, ARM) writes, and what this codec writes.
    #[default]
    Little,
    /// Sync reads `FE 54`.
    Big,
}

/// Reads primitive fields from a payload slice.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    order: ByteOrder,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(bytes: &'a [u8], order: ByteOrder) -> Self {
        Reader {
            bytes,
            pos: 0,
            order,
        }
    }

    /// Bytes consumed so far.
    pub(crate) fn position(&self) -> usize {
        self.pos
    }

    /// Bytes left to read.
    pub(crate) fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// The next `n` bytes, or a truncation error.
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let available = self.remaining();
        if n > available {
            return Err(DecodeError::field(FieldError::Truncated {
                needed: n,
                available,
            }));
        }
        let slice = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(slice)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        Ok(out)
    }

    pub(crate) fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.array::<1>()?[0])
    }

    pub(crate) fn u16(&mut self) -> Result<u16, DecodeError> {
        let b = self.array()?;
        Ok(match self.order {
            ByteOrder::Little => u16::from_le_bytes(b),
            ByteOrder::Big => u16::from_be_bytes(b),
        })
    }

    pub(crate) fn u32(&mut self) -> Result<u32, DecodeError> {
        let b = self.array()?;
        Ok(match self.order {
            ByteOrder::Little => u32::from_le_bytes(b),
            ByteOrder::Big => u32::from_be_bytes(b),
        })
    }

    pub(crate) fn i32(&mut self) -> Result<i32, DecodeError> {
        Ok(self.u32()? as i32)
    }

    pub(crate) fn f32(&mut self) -> Result<f32, DecodeError> {
        Ok(f32::from_bits(self.u32()?))
    }

    pub(crate) fn f64(&mut self) -> Result<f64, DecodeError> {
        let b = self.array()?;
        Ok(f64::from_bits(match self.order {
            ByteOrder::Little => u64::from_le_bytes(b),
            ByteOrder::Big => u64::from_be_bytes(b),
        }))
    }

    /// A u16 length prefix followed by that many bytes (rawdata and plaintext).
    pub(crate) fn prefixed_bytes(&mut self) -> Result<&'a [u8], DecodeError> {
        let length = usize::from(self.u16()?);
        let remaining = self.remaining();
        if length > remaining {
            return Err(DecodeError::field(FieldError::LengthPrefix {
                length,
                remaining,
            }));
        }
        self.take(length)
    }
}

/// Writes primitive fields into a growing buffer.
pub(crate) struct Writer {
    bytes: Vec<u8>,
    order: ByteOrder,
}

impl Writer {
    pub(crate) fn new(order: ByteOrder) -> Self {
        Writer {
            bytes: Vec::new(),
            order,
        }
    }

    pub(crate) fn with_capacity(order: ByteOrder, capacity: usize) -> Self {
        Writer {
            bytes: Vec::with_capacity(capacity),
            order,
        }
    }

    pub(crate) fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    pub(crate) fn len(&self) -> usize {
        self.bytes.len()
    }

    /// Overwrites two bytes already written (the header's size field once the payload is known).
    pub(crate) fn patch_u16(&mut self, at: usize, value: u16) {
        let b = match self.order {
            ByteOrder::Little => value.to_le_bytes(),
            ByteOrder::Big => value.to_be_bytes(),
        };
        if let Some(slot) = self.bytes.get_mut(at..at + 2) {
            slot.copy_from_slice(&b);
        }
    }

    pub(crate) fn as_slice(&self) -> &[u8] {
        &self.bytes
    }

    pub(crate) fn u8(&mut self, v: u8) {
        self.bytes.push(v);
    }

    pub(crate) fn u16(&mut self, v: u16) {
        match self.order {
            ByteOrder::Little => self.bytes.extend_from_slice(&v.to_le_bytes()),
            ByteOrder::Big => self.bytes.extend_from_slice(&v.to_be_bytes()),
        }
    }

    pub(crate) fn u32(&mut self, v: u32) {
        match self.order {
            ByteOrder::Little => self.bytes.extend_from_slice(&v.to_le_bytes()),
            ByteOrder::Big => self.bytes.extend_from_slice(&v.to_be_bytes()),
        }
    }

    pub(crate) fn i32(&mut self, v: i32) {
        self.u32(v as u32);
    }

    pub(crate) fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    pub(crate) fn f64(&mut self, v: f64) {
        match self.order {
            ByteOrder::Little => self.bytes.extend_from_slice(&v.to_bits().to_le_bytes()),
            ByteOrder::Big => self.bytes.extend_from_slice(&v.to_bits().to_be_bytes()),
        }
    }

    /// A u16 length prefix and the bytes; too long for the prefix is an error naming no path yet.
    pub(crate) fn prefixed_bytes(&mut self, v: &[u8]) -> Result<(), EncodeError> {
        let length = u16::try_from(v.len()).map_err(|_| EncodeError::FieldTooLong {
            path: String::new(),
            length: v.len(),
        })?;
        self.u16(length);
        self.bytes.extend_from_slice(v);
        Ok(())
    }
}
