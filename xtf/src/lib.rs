//! Triton eXtended Format (XTF) reader, sans-IO: the file header with its channel records, then
//! sonar pings (ping header, per channel a channel header and 1-, 2- or 4-byte samples); other
//! packet types are skipped by their byte count and handed back raw. Bytes in, typed records out:
//! no files, sockets or clocks, and no knowledge of Kelpie. It never panics on input; every
//! failure is an [`XtfError`] naming the byte offset and the field.
//!
//! Written from the public XTF specification's structure layouts (XTFFILEHEADER, CHANINFO,
//! XTFPINGHEADER, XTFPINGCHANHEADER; little-endian).
//!
//! ```
//! # fn main() -> Result<(), xtf::XtfError> {
//! # let bytes = xtf::doc_example_file();
//! let reader = xtf::XtfReader::new(&bytes)?;
//! assert_eq!(reader.header().sonar_channels, 2);
//! for ping in reader.pings() {
//!     let ping = ping?;
//!     let port = ping.channel(xtf::ChannelType::PORT).expect("a port channel");
//!     let near_to_far = port.near_to_far(); // port is stored far to near
//!     assert_eq!(near_to_far.len(), 4);
//! }
//! # Ok(())
//! # }
//! ```
//!
//! A shell reading a stream needs no whole file: [`FileHeader::required_len`] on the first 1024
//! bytes says how long the header is, [`packet_start`] on a packet's first 14 bytes how long the
//! packet is, and [`decode_packet`] decodes it.

#![warn(missing_docs)]

mod error;
mod file_header;
mod le;
mod packet;
mod reader;

pub use error::XtfError;
pub use file_header::{
    ChannelInfo, ChannelType, FileHeader, NavUnits, CHANNEL_INFO_LEN, CHANNEL_INFO_OFFSET,
    FILE_FORMAT, FILE_HEADER_LEN, MAX_CHANNELS,
};
pub use packet::{
    decode_packet, packet_start, ChannelHeader, Packet, PacketStart, PacketType, PingChannel,
    PingHeader, PingTime, RawPacket, Samples, SensorNav, ShipNav, SonarPing, CHANNEL_HEADER_LEN,
    MAGIC, MAX_PACKET_LEN, PACKET_START_LEN, PING_HEADER_LEN,
};
pub use reader::{Packets, XtfReader};

/// A tiny two-channel file (one ping of four 2-byte samples a side) for the crate's doc example.
#[doc(hidden)]
pub fn doc_example_file() -> Vec<u8> {
    let mut file = vec![0u8; FILE_HEADER_LEN];
    file[0] = FILE_FORMAT;
    file[166] = 2;
    for (i, kind) in [ChannelType::PORT, ChannelType::STARBOARD]
        .iter()
        .enumerate()
    {
        let at = CHANNEL_INFO_OFFSET + i * CHANNEL_INFO_LEN;
        file[at] = kind.0;
        file[at + 6] = 2;
    }
    let len = PING_HEADER_LEN + 2 * (CHANNEL_HEADER_LEN + 8);
    let mut ping = vec![0u8; len];
    ping[0..2].copy_from_slice(&MAGIC.to_le_bytes());
    ping[4] = 2;
    ping[10..14].copy_from_slice(&(len as u32).to_le_bytes());
    for ch in 0..2u16 {
        let at = PING_HEADER_LEN + usize::from(ch) * (CHANNEL_HEADER_LEN + 8);
        ping[at..at + 2].copy_from_slice(&ch.to_le_bytes());
        ping[at + 42] = 4;
    }
    file.extend_from_slice(&ping);
    file
}
