//! The one error type of the reader: every way an input can be wrong, with the byte offset and the
//! field at fault. Never carries the input itself, never panics while being built or printed.

use thiserror::Error;

/// What is wrong with an XTF input, and where. `offset` is always the byte offset in the input
/// slice given to the reader (for [`crate::decode_packet`]: the offset its caller passed in).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum XtfError {
    /// The first byte of a file is not 0x7B (123), the XTF file format id.
    #[error("not an XTF file: first byte is {found:#04x}, expected 0x7b (FileFormat 123)")]
    NotXtf {
        /// The byte found.
        found: u8,
    },

    /// The input ends inside a structure.
    #[error("truncated {what} at byte {offset}: needs {needed} bytes, {available} left")]
    Truncated {
        /// The structure being read (e.g. "ping header").
        what: &'static str,
        /// Where the structure starts.
        offset: usize,
        /// Bytes the structure needs.
        needed: usize,
        /// Bytes there are from `offset` to the end of the input.
        available: usize,
    },

    /// A packet does not start with the magic number 0xFACE (the reader lost the packet chain).
    #[error("packet at byte {offset}: magic number {found:#06x}, expected 0xface")]
    BadMagic {
        /// Where the packet was expected.
        offset: usize,
        /// The little-endian u16 found there.
        found: u16,
    },

    /// A size or count field holds a value no real file has; reading on would go astray.
    #[error("{what} at byte {offset}: {field} = {value} is absurd ({expected})")]
    AbsurdValue {
        /// The structure holding the field.
        what: &'static str,
        /// Where the structure starts.
        offset: usize,
        /// The field's name in the XTF specification.
        field: &'static str,
        /// The value found.
        value: u64,
        /// What a sane value is.
        expected: &'static str,
    },

    /// A sonar ping's channel header names a channel the file header does not describe.
    #[error(
        "sonar ping at byte {offset}: channel header {index} has ChannelNumber {channel}, \
         but the file header describes {known} channel(s)"
    )]
    UnknownChannel {
        /// Where the ping starts.
        offset: usize,
        /// The position of the channel header in the ping (0-based).
        index: usize,
        /// The ChannelNumber found.
        channel: u16,
        /// How many channels the file header describes.
        known: usize,
    },

    /// A channel's samples run past the end of its packet (NumBytesThisRecord).
    #[error(
        "sonar ping at byte {offset}: channel {channel} needs {needed} bytes of header and samples \
         from byte {at}, but the packet has {available} left"
    )]
    SamplesOverrun {
        /// Where the ping starts.
        offset: usize,
        /// The ChannelNumber of the channel.
        channel: u16,
        /// Where the channel header starts.
        at: usize,
        /// Channel header plus NumSamples x bytes per sample.
        needed: u64,
        /// Bytes left in the packet from `at`.
        available: usize,
    },

    /// A channel's samples are in a width or format this reader does not decode.
    #[error(
        "channel {channel}: BytesPerSample {bytes_per_sample} with SampleFormat {sample_format} \
         is not supported (1, 2 or 4-byte integers, 4-byte IEEE floats)"
    )]
    UnsupportedSamples {
        /// The channel's index in the file header.
        channel: usize,
        /// BytesPerSample of its channel info.
        bytes_per_sample: u16,
        /// SampleFormat of its channel info (0 = legacy: by BytesPerSample).
        sample_format: u8,
    },
}
