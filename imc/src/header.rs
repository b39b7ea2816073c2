//! The 20-byte IMC header: sync, id, size, timestamp and addressing, in either byte order.
//! Reads and writes headers only; it never looks at the payload or the CRC.

use crate::error::DecodeError;
use crate::wire::{ByteOrder, Reader, Writer};

/// Sync word as read in the sender's own byte order.
pub const SYNC: u16 = 0xFE54;
/// Sync word as seen when the sender used the other byte order.
pub const SYNC_SWAPPED: u16 = 0x54FE;
/// Header length, bytes.
pub const HEADER_LEN: usize = 20;
/// Footer (CRC-16) length, bytes.
pub const FOOTER_LEN: usize = 2;
/// Largest serialized packet (header + payload + CRC), bytes.
pub const MAX_PACKET_LEN: usize = 65535;
/// Largest payload that fits in [`MAX_PACKET_LEN`].
pub const MAX_PAYLOAD_LEN: usize = MAX_PACKET_LEN - HEADER_LEN - FOOTER_LEN;

/// System address "announce" (Announce's header dst).
pub const ADDRESS_ANNOUNCE: u16 = 0x0000;
/// System address "broadcast".
pub const ADDRESS_BROADCAST: u16 = 0xFFF0;
/// System address "none / unknown".
pub const ADDRESS_NULL: u16 = 0xFFFF;
/// Entity "unknown / all".
pub const ENTITY_UNKNOWN: u8 = 0xFF;
/// Entity 0, the system itself.
pub const ENTITY_SYSTEM: u8 = 0x00;

/// The header fields a sender chooses: when and who from, to whom. The message id and payload size
/// follow from the message and are filled in by `encode`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// s since 1970-01-01 UTC (for EstimatedState: the time of the fix).
    pub timestamp: f64,
    /// Source system address.
    pub src: u16,
    /// Source entity.
    pub src_ent: u8,
    /// Destination system address.
    pub dst: u16,
    /// Destination entity.
    pub dst_ent: u8,
}

impl Default for Header {
    /// Timestamp 0, from and to nobody in particular (null addresses, unknown entities).
    fn default() -> Self {
        Header {
            timestamp: 0.0,
            src: ADDRESS_NULL,
            src_ent: ENTITY_UNKNOWN,
            dst: ADDRESS_NULL,
            dst_ent: ENTITY_UNKNOWN,
        }
    }
}

/// Everything a header says on the wire, read without touching the payload: enough to skip a
/// message of an unknown id or to frame packets back to back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireHeader {
    /// Byte order of the whole packet.
    pub byte_order: ByteOrder,
    /// Message id.
    pub mgid: u16,
    /// Payload length, bytes.
    pub size: u16,
    /// Timestamp and addressing.
    pub header: Header,
}

impl WireHeader {
    /// Length of the whole packet this header starts: header + payload + CRC.
    pub fn packet_len(&self) -> usize {
        HEADER_LEN + usize::from(self.size) + FOOTER_LEN
    }
}

/// Reads the 20-byte header at the start of `bytes` (the rest of the buffer is not looked at).
pub fn decode_header(bytes: &[u8]) -> Result<WireHeader, DecodeError> {
    if bytes.len() < HEADER_LEN {
        return Err(DecodeError::Truncated {
            needed: HEADER_LEN,
            available: bytes.len(),
        });
    }
    let byte_order = match u16::from_le_bytes([bytes[0], bytes[1]]) {
        SYNC => ByteOrder::Little,
        SYNC_SWAPPED => ByteOrder::Big,
        _ => {
            return Err(DecodeError::BadSync {
                found: u16::from_be_bytes([bytes[0], bytes[1]]),
            })
        }
    };
    let mut r = Reader::new(&bytes[2..HEADER_LEN], byte_order);
    // The slice is exactly 18 bytes, so these reads cannot run short; errors still propagate.
    let mgid = r.u16()?;
    let size = r.u16()?;
    let timestamp = r.f64()?;
    let src = r.u16()?;
    let src_ent = r.u8()?;
    let dst = r.u16()?;
    let dst_ent = r.u8()?;
    Ok(WireHeader {
        byte_order,
        mgid,
        size,
        header: Header {
            timestamp,
            src,
            src_ent,
            dst,
            dst_ent,
        },
    })
}

/// Writes a header with the given id and payload size.
pub(crate) fn write_header(w: &mut Writer, header: &Header, mgid: u16, size: u16) {
    w.u16(SYNC);
    w.u16(mgid);
    w.u16(size);
    w.f64(header.timestamp);
    w.u16(header.src);
    w.u8(header.src_ent);
    w.u16(header.dst);
    w.u8(header.dst_ent);
}
