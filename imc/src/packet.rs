//! Whole packets: encode (little-endian), decode (either order, exactly one packet), decode the first
//! of several packets back to back, and payload bytes alone. Pure functions of bytes in, bytes out.

use crate::crc16::crc16;
use crate::error::{DecodeError, EncodeError};
use crate::header::{
    decode_header, write_header, Header, WireHeader, FOOTER_LEN, HEADER_LEN, MAX_PACKET_LEN,
};
use crate::messages::Message;
use crate::wire::{ByteOrder, Reader, Writer};

/// A message with its header.
#[derive(Debug, Clone, PartialEq)]
pub struct Packet {
    pub header: Header,
    pub message: Message,
}

impl Packet {
    /// A packet of `message` with `header`.
    pub fn new(header: Header, message: impl Into<Message>) -> Self {
        Packet {
            header,
            message: message.into(),
        }
    }
}

/// Serializes a packet little-endian: header, payload, CRC-16/ARC.
pub fn encode(packet: &Packet) -> Result<Vec<u8>, EncodeError> {
    encode_with_order(packet, ByteOrder::Little)
}

/// Serializes a packet in the given byte order. Senders should use [`encode`] (little-endian, what
/// every IMC peer writes); big-endian exists so receivers can be tested against it.
pub fn encode_with_order(packet: &Packet, order: ByteOrder) -> Result<Vec<u8>, EncodeError> {
    let mut w = Writer::with_capacity(order, 128);
    write_header(&mut w, &packet.header, packet.message.id(), 0);
    packet.message.write_payload(&mut w, 0)?;
    let total = w.len() + FOOTER_LEN;
    if total > MAX_PACKET_LEN {
        return Err(EncodeError::Oversized { total });
    }
    let size = u16::try_from(w.len() - HEADER_LEN).map_err(|_| EncodeError::Oversized { total })?;
    w.patch_u16(4, size);
    let crc = crc16(w.as_slice());
    w.u16(crc);
    Ok(w.into_bytes())
}

/// The payload fields of a message alone, little-endian (no id, header, size or CRC): what IMC
/// hashes for plan MD5s.
pub fn payload_bytes(message: &Message) -> Result<Vec<u8>, EncodeError> {
    let mut w = Writer::new(ByteOrder::Little);
    message.write_payload(&mut w, 0)?;
    Ok(w.into_bytes())
}

/// Decodes a payload (fields only) of message `id` in the given byte order; it must use every byte.
pub fn decode_payload(id: u16, payload: &[u8], order: ByteOrder) -> Result<Message, DecodeError> {
    let size = u16::try_from(payload.len()).unwrap_or(u16::MAX);
    let mut r = Reader::new(payload, order);
    let message =
        Message::read_payload(id, &mut r, 0).ok_or(DecodeError::UnknownMessage { id, size })??;
    if r.remaining() != 0 {
        return Err(DecodeError::SizeMismatch {
            message: message.name(),
            declared: payload.len(),
            used: r.position(),
        });
    }
    Ok(message)
}

/// Decodes exactly one packet: `bytes` must hold one whole packet and nothing more.
pub fn decode(bytes: &[u8]) -> Result<Packet, DecodeError> {
    let (packet, used) = decode_prefix(bytes)?;
    if used != bytes.len() {
        return Err(DecodeError::TrailingBytes {
            packet_len: used,
            count: bytes.len() - used,
        });
    }
    Ok(packet)
}

/// The length of the packet that starts `bytes`, from its header alone (needs 20 bytes).
pub fn packet_len(bytes: &[u8]) -> Result<usize, DecodeError> {
    let head = decode_header(bytes)?;
    checked_len(&head)
}

fn checked_len(head: &WireHeader) -> Result<usize, DecodeError> {
    let total = head.packet_len();
    if total > MAX_PACKET_LEN {
        return Err(DecodeError::Oversized { total });
    }
    Ok(total)
}

/// Decodes the packet at the start of `bytes` and returns it with the number of bytes it used, so
/// a caller can walk packets back to back (LSF files, datagrams holding several packets).
pub fn decode_prefix(bytes: &[u8]) -> Result<(Packet, usize), DecodeError> {
    let head = decode_header(bytes)?;
    let total = checked_len(&head)?;
    if bytes.len() < total {
        return Err(DecodeError::Truncated {
            needed: total,
            available: bytes.len(),
        });
    }
    let body_end = total - FOOTER_LEN;
    let expected = crc16(&bytes[..body_end]);
    let footer = [bytes[body_end], bytes[body_end + 1]];
    let found = match head.byte_order {
        ByteOrder::Little => u16::from_le_bytes(footer),
        ByteOrder::Big => u16::from_be_bytes(footer),
    };
    if expected != found {
        return Err(DecodeError::BadCrc { expected, found });
    }
    let message = decode_payload(head.mgid, &bytes[HEADER_LEN..body_end], head.byte_order)?;
    Ok((
        Packet {
            header: head.header,
            message,
        },
        total,
    ))
}

/// Packets back to back in one buffer, in order. See [`split_packets`].
#[derive(Debug, Clone)]
pub struct Packets<'a> {
    bytes: &'a [u8],
    offset: usize,
    done: bool,
}

/// Iterates over packets back to back in `bytes`, yielding each with its byte offset. A packet that
/// is well framed but cannot be decoded (unknown id, bad CRC, bad field) is yielded as an error and
/// skipped; a framing error (bad sync, truncated, oversized) is yielded once and ends the walk.
pub fn split_packets(bytes: &[u8]) -> Packets<'_> {
    Packets {
        bytes,
        offset: 0,
        done: false,
    }
}

impl Packets<'_> {
    /// Byte offset of the next packet.
    pub fn offset(&self) -> usize {
        self.offset
    }
}

impl Iterator for Packets<'_> {
    type Item = (usize, Result<Packet, DecodeError>);

    fn next(&mut self) -> Option<Self::Item> {
        if self.done || self.offset >= self.bytes.len() {
            return None;
        }
        let at = self.offset;
        let rest = &self.bytes[at..];
        match packet_len(rest) {
            Ok(total) if total <= rest.len() => {
                self.offset += total;
                Some((at, decode_prefix(&rest[..total]).map(|(p, _)| p)))
            }
            Ok(total) => {
                self.done = true;
                Some((
                    at,
                    Err(DecodeError::Truncated {
                        needed: total,
                        available: rest.len(),
                    }),
                ))
            }
            Err(e) => {
                self.done = true;
                Some((at, Err(e)))
            }
        }
    }
}
