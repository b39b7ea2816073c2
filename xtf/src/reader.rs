//! A whole XTF file held in memory: the file header, then the packets one after another, each
//! found by the previous one's byte count. Reads only the slice it is given; never panics.

use crate::error::XtfError;
use crate::file_header::FileHeader;
use crate::packet::{decode_packet, Packet, SonarPing};

/// An XTF file in a byte slice, its header read.
#[derive(Debug, Clone)]
pub struct XtfReader<'a> {
    header: FileHeader,
    input: &'a [u8],
}

impl<'a> XtfReader<'a> {
    /// Reads the file header of `input` (the packets are read as they are iterated).
    pub fn new(input: &'a [u8]) -> Result<Self, XtfError> {
        let header = FileHeader::parse(input)?;
        Ok(XtfReader { header, input })
    }

    /// The file header.
    pub fn header(&self) -> &FileHeader {
        &self.header
    }

    /// Every packet in order. After the first error the iterator ends: a packet chain cannot be
    /// trusted past a broken link, and the error says where it broke.
    pub fn packets(&self) -> Packets<'_, 'a> {
        Packets {
            header: &self.header,
            input: self.input,
            at: self.header.len,
            failed: false,
        }
    }

    /// Every sonar ping, skipping other packets; stops at the first error as [`Self::packets`].
    pub fn pings(&self) -> impl Iterator<Item = Result<SonarPing, XtfError>> + '_ {
        self.packets().filter_map(|p| match p {
            Ok(Packet::Sonar(ping)) => Some(Ok(ping)),
            Ok(Packet::Other(_)) => None,
            Err(e) => Some(Err(e)),
        })
    }

    /// All sonar pings, or the first error: for callers that want a file whole or not at all.
    pub fn all_pings(&self) -> Result<Vec<SonarPing>, XtfError> {
        self.pings().collect()
    }
}

/// Iterator over the packets of an [`XtfReader`].
#[derive(Debug, Clone)]
pub struct Packets<'h, 'a> {
    header: &'h FileHeader,
    input: &'a [u8],
    at: usize,
    failed: bool,
}

impl<'a> Iterator for Packets<'_, 'a> {
    type Item = Result<Packet<'a>, XtfError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        let rest = self.input.get(self.at..).filter(|r| !r.is_empty())?;
        match decode_packet(self.header, rest, self.at) {
            Ok(packet) => {
                let len = match &packet {
                    Packet::Sonar(ping) => ping.header.start.len,
                    Packet::Other(raw) => raw.start.len,
                };
                self.at = self.at.saturating_add(len);
                Some(Ok(packet))
            }
            Err(e) => {
                self.failed = true;
                Some(Err(e))
            }
        }
    }
}

impl std::iter::FusedIterator for Packets<'_, '_> {}
