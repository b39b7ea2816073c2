//! LSF logs (what Neptus MRA opens): whole packets back to back, LoggingControl STARTED first,
//! optionally gzip'd (`Data.lsf.gz`). Works over any `Write` / `Read`; it opens no files itself.

use std::io::{self, Read, Write};

use flate2::read::MultiGzDecoder;
use flate2::write::GzEncoder;
use flate2::Compression;
use thiserror::Error;

use crate::error::{DecodeError, EncodeError};
use crate::header::{decode_header, HEADER_LEN, MAX_PACKET_LEN};
use crate::messages::{LoggingControl, LoggingOp};
use crate::packet::{decode_prefix, encode, Packet};

/// A failure reading or writing an LSF log, with the byte offset (in the uncompressed stream) of
/// the record it concerns.
#[derive(Debug, Error)]
pub enum LsfError {
    #[error("LSF I/O error at byte {offset}: {source}")]
    Io { offset: u64, source: io::Error },
    #[error("LSF record at byte {offset} cannot be written: {error}")]
    Encode { offset: u64, error: EncodeError },
    #[error("LSF record at byte {offset}: {error}")]
    Decode { offset: u64, error: DecodeError },
}

/// Writes packets to an LSF log. The log starts with LoggingControl STARTED.
#[derive(Debug)]
pub struct LsfWriter<W: Write> {
    inner: W,
    offset: u64,
}

impl<W: Write> LsfWriter<W> {
    /// Starts a log over `inner`, writing LoggingControl{STARTED, name} with `header` first.
    pub fn start(inner: W, header: crate::Header, name: &str) -> Result<Self, LsfError> {
        let mut w = LsfWriter { inner, offset: 0 };
        let started = LoggingControl {
            op: LoggingOp::STARTED,
            name: name.to_owned(),
        };
        w.write(&Packet::new(header, started))?;
        Ok(w)
    }

    /// Appends one packet.
    pub fn write(&mut self, packet: &Packet) -> Result<(), LsfError> {
        let bytes = encode(packet).map_err(|error| LsfError::Encode {
            offset: self.offset,
            error,
        })?;
        self.inner
            .write_all(&bytes)
            .map_err(|source| LsfError::Io {
                offset: self.offset,
                source,
            })?;
        self.offset += bytes.len() as u64;
        Ok(())
    }

    /// Bytes written so far (uncompressed).
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Flushes and returns the inner writer.
    pub fn into_inner(mut self) -> Result<W, LsfError> {
        self.inner.flush().map_err(|source| LsfError::Io {
            offset: self.offset,
            source,
        })?;
        Ok(self.inner)
    }
}

impl<W: Write> LsfWriter<GzEncoder<W>> {
    /// Starts a gzip'd log (`Data.lsf.gz`) over `inner`.
    pub fn start_gz(inner: W, header: crate::Header, name: &str) -> Result<Self, LsfError> {
        LsfWriter::start(GzEncoder::new(inner, Compression::default()), header, name)
    }

    /// Ends the gzip stream and returns the inner writer.
    pub fn finish_gz(self) -> Result<W, LsfError> {
        let offset = self.offset;
        self.inner
            .finish()
            .map_err(|source| LsfError::Io { offset, source })
    }
}

/// Reads packets from an LSF log in order. A record that is well framed but undecodable (unknown
/// id, bad CRC, bad field) is yielded as an error and skipped; a framing error (bad sync, a record
/// cut short, I/O) is yielded once and ends the log.
#[derive(Debug)]
pub struct LsfReader<R: Read> {
    inner: R,
    offset: u64,
    done: bool,
    buf: Vec<u8>,
}

impl<R: Read> LsfReader<R> {
    /// Reads an uncompressed log (`Data.lsf`).
    pub fn new(inner: R) -> Self {
        LsfReader {
            inner,
            offset: 0,
            done: false,
            buf: Vec::with_capacity(256),
        }
    }

    /// Byte offset of the next record (uncompressed).
    pub fn offset(&self) -> u64 {
        self.offset
    }

    fn fail(&mut self, error: LsfError) -> Option<Result<Packet, LsfError>> {
        self.done = true;
        Some(Err(error))
    }
}

impl<R: Read> LsfReader<MultiGzDecoder<R>> {
    /// Reads a gzip'd log (`Data.lsf.gz`).
    pub fn gz(inner: R) -> Self {
        LsfReader::new(MultiGzDecoder::new(inner))
    }
}

/// Reads until `buf` is full or the stream ends; returns the bytes read.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match r.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

impl<R: Read> Iterator for LsfReader<R> {
    type Item = Result<Packet, LsfError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let offset = self.offset;
        self.buf.resize(HEADER_LEN, 0);
        let got = match read_full(&mut self.inner, &mut self.buf) {
            Ok(n) => n,
            Err(source) => return self.fail(LsfError::Io { offset, source }),
        };
        if got == 0 {
            self.done = true;
            return None;
        }
        if got < HEADER_LEN {
            let error = DecodeError::Truncated {
                needed: HEADER_LEN,
                available: got,
            };
            return self.fail(LsfError::Decode { offset, error });
        }
        let total = match decode_header(&self.buf) {
            Ok(head) => head.packet_len(),
            Err(error) => return self.fail(LsfError::Decode { offset, error }),
        };
        if total > MAX_PACKET_LEN {
            return self.fail(LsfError::Decode {
                offset,
                error: DecodeError::Oversized { total },
            });
        }
        self.buf.resize(total, 0);
        let got = match read_full(&mut self.inner, &mut self.buf[HEADER_LEN..]) {
            Ok(n) => n,
            Err(source) => return self.fail(LsfError::Io { offset, source }),
        };
        if HEADER_LEN + got < total {
            let error = DecodeError::Truncated {
                needed: total,
                available: HEADER_LEN + got,
            };
            return self.fail(LsfError::Decode { offset, error });
        }
        self.offset += total as u64;
        Some(
            decode_prefix(&self.buf)
                .map(|(p, _)| p)
                .map_err(|error| LsfError::Decode { offset, error }),
        )
    }
}
