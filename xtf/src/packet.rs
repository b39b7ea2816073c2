//! XTF packets: framing by magic number and byte count, sonar pings decoded (XTFPINGHEADER, per
//! channel XTFPINGCHANHEADER and samples), every other packet type handed back raw. Never panics.

use crate::error::XtfError;
use crate::file_header::{ChannelType, FileHeader};
use crate::le::{block, Block};

/// The two bytes (little-endian 0xFACE) every packet starts with.
pub const MAGIC: u16 = 0xFACE;
/// Bytes every packet starts with: magic, type, sub-channel, channel count, reserved, byte count.
pub const PACKET_START_LEN: usize = 14;
/// Size of the ping header (XTFPINGHEADER).
pub const PING_HEADER_LEN: usize = 256;
/// Size of a channel header (XTFPINGCHANHEADER).
pub const CHANNEL_HEADER_LEN: usize = 64;
/// A packet declaring more bytes than this is taken as corrupt (real sonar pings are kilobytes;
/// multibeam water column a few megabytes).
pub const MAX_PACKET_LEN: usize = 64 << 20;

/// The packet type (HeaderType). Open: unknown values are kept; only [`PacketType::SONAR`] is
/// decoded, the rest is handed back as [`RawPacket`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PacketType(pub u8);

impl PacketType {
    /// Sidescan and subbottom pings (XTF_HEADER_SONAR).
    pub const SONAR: PacketType = PacketType(0);
    /// Text notes.
    pub const NOTES: PacketType = PacketType(1);
    /// Bathymetry.
    pub const BATHY: PacketType = PacketType(2);
    /// Attitude (pitch, roll, heave, yaw).
    pub const ATTITUDE: PacketType = PacketType(3);
    /// Raw serial data.
    pub const RAW_SERIAL: PacketType = PacketType(6);
}

/// The first 14 bytes of a packet: enough to know what it is and how long.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PacketStart {
    /// HeaderType.
    pub packet_type: PacketType,
    /// SubChannelNumber (for bathymetry: which head).
    pub sub_channel: u8,
    /// NumChansToFollow: channel headers after a ping header.
    pub channel_count: u16,
    /// NumBytesThisRecord: the whole packet, padding included; the next packet starts here.
    pub len: usize,
}

/// Reads a packet's first 14 bytes at `input[0..]`; `offset` is its position in the stream, for
/// errors. A shell reading a stream reads 14 bytes, calls this, then reads the rest of `len`.
pub fn packet_start(input: &[u8], offset: usize) -> Result<PacketStart, XtfError> {
    let b: Block<'_, PACKET_START_LEN> = block(input, 0, offset, "packet start")?;
    let magic = b.u16(0);
    if magic != MAGIC {
        return Err(XtfError::BadMagic {
            offset,
            found: magic,
        });
    }
    let len = b.u32(10);
    let len_usize = usize::try_from(len).unwrap_or(usize::MAX);
    if !(PACKET_START_LEN..=MAX_PACKET_LEN).contains(&len_usize) {
        return Err(XtfError::AbsurdValue {
            what: "packet",
            offset,
            field: "NumBytesThisRecord",
            value: u64::from(len),
            expected: "14 bytes to 64 MiB",
        });
    }
    Ok(PacketStart {
        packet_type: PacketType(b.u8(2)),
        sub_channel: b.u8(3),
        channel_count: b.u16(4),
        len: len_usize,
    })
}

/// One decoded packet.
#[derive(Debug, Clone, PartialEq)]
pub enum Packet<'a> {
    /// A sonar ping, decoded.
    Sonar(SonarPing),
    /// Any other packet type, as it is in the input (skipped by its byte count).
    Other(RawPacket<'a>),
}

/// A packet this reader does not decode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawPacket<'a> {
    /// Its first 14 bytes.
    pub start: PacketStart,
    /// Where it starts in the stream.
    pub offset: usize,
    /// The whole packet (NumBytesThisRecord bytes).
    pub bytes: &'a [u8],
}

/// Date and time of a ping, as recorded (the sonar's clock; no time zone is stored).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PingTime {
    /// Year, e.g. 2013.
    pub year: u16,
    /// Month 1-12.
    pub month: u8,
    /// Day 1-31.
    pub day: u8,
    /// Hour 0-23.
    pub hour: u8,
    /// Minute 0-59.
    pub minute: u8,
    /// Second 0-59.
    pub second: u8,
    /// Hundredths of a second 0-99.
    pub hundredths: u8,
    /// Day of the year.
    pub julian_day: u16,
}

impl PingTime {
    /// Seconds since that day's midnight, to compare pings within a file.
    pub fn seconds_of_day(&self) -> f64 {
        f64::from(self.hour) * 3600.0
            + f64::from(self.minute) * 60.0
            + f64::from(self.second)
            + f64::from(self.hundredths) / 100.0
    }
}

/// The ship's navigation in a ping header. x/y are longitude/latitude or easting/northing as
/// [`FileHeader::nav_units`] says; zero when not recorded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShipNav {
    /// ShipSpeed, knots.
    pub speed_kn: f32,
    /// ShipGyro, degrees.
    pub gyro_deg: f32,
    /// ShipYcoordinate (latitude or northing).
    pub y: f64,
    /// ShipXcoordinate (longitude or easting).
    pub x: f64,
    /// ShipAltitude, decimetres.
    pub altitude_dm: u16,
    /// ShipDepth, decimetres.
    pub depth_dm: u16,
}

/// The sensor's (towfish's, AUV's) navigation and attitude in a ping header; zero when not
/// recorded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorNav {
    /// SensorSpeed, knots.
    pub speed_kn: f32,
    /// KP (kilometres along a route).
    pub kp: f32,
    /// SensorYcoordinate (latitude or northing).
    pub y: f64,
    /// SensorXcoordinate (longitude or easting).
    pub x: f64,
    /// SensorDepth, metres.
    pub depth_m: f32,
    /// SensorPrimaryAltitude, metres above the seabed.
    pub altitude_m: f32,
    /// SensorAuxAltitude, metres.
    pub aux_altitude_m: f32,
    /// SensorPitch, degrees, nose up positive.
    pub pitch_deg: f32,
    /// SensorRoll, degrees, starboard down positive.
    pub roll_deg: f32,
    /// SensorHeading, degrees.
    pub heading_deg: f32,
    /// Heave, metres.
    pub heave_m: f32,
    /// Yaw, degrees.
    pub yaw_deg: f32,
    /// Layback, metres.
    pub layback_m: f32,
    /// CableOut, metres.
    pub cable_out_m: u16,
}

/// The ping header (XTFPINGHEADER, 256 bytes): time, environment and navigation of one ping.
#[derive(Debug, Clone, PartialEq)]
pub struct PingHeader {
    /// The packet's first 14 bytes.
    pub start: PacketStart,
    /// When the ping was recorded.
    pub time: PingTime,
    /// EventNumber.
    pub event_number: u32,
    /// PingNumber: increases by one a ping in most files.
    pub ping_number: u32,
    /// SoundVelocity, m/s (one-way or two-way, as the recording system wrote it).
    pub sound_velocity: f32,
    /// OceanTide, metres.
    pub ocean_tide_m: f32,
    /// WaterTemperature, degrees Celsius.
    pub water_temperature_c: f32,
    /// Pressure, psi.
    pub pressure: f32,
    /// The ship's navigation.
    pub ship: ShipNav,
    /// The sensor's navigation and attitude.
    pub sensor: SensorNav,
    /// AttitudeTimeTag, milliseconds.
    pub attitude_time_tag_ms: u32,
    /// NavFixMilliseconds.
    pub nav_fix_ms: u32,
}

impl PingHeader {
    fn parse(start: PacketStart, b: &Block<'_, PING_HEADER_LEN>) -> PingHeader {
        PingHeader {
            start,
            time: PingTime {
                year: b.u16(14),
                month: b.u8(16),
                day: b.u8(17),
                hour: b.u8(18),
                minute: b.u8(19),
                second: b.u8(20),
                hundredths: b.u8(21),
                julian_day: b.u16(22),
            },
            event_number: b.u32(24),
            ping_number: b.u32(28),
            sound_velocity: b.f32(32),
            ocean_tide_m: b.f32(36),
            water_temperature_c: b.f32(64),
            pressure: b.f32(68),
            ship: ShipNav {
                speed_kn: b.f32(120),
                gyro_deg: b.f32(124),
                y: b.f64(128),
                x: b.f64(136),
                altitude_dm: b.u16(144),
                depth_dm: b.u16(146),
            },
            sensor: SensorNav {
                speed_kn: b.f32(152),
                kp: b.f32(156),
                y: b.f64(160),
                x: b.f64(168),
                cable_out_m: b.u16(182),
                layback_m: b.f32(184),
                depth_m: b.f32(192),
                altitude_m: b.f32(196),
                aux_altitude_m: b.f32(200),
                pitch_deg: b.f32(204),
                roll_deg: b.f32(208),
                heading_deg: b.f32(212),
                heave_m: b.f32(216),
                yaw_deg: b.f32(220),
            },
            attitude_time_tag_ms: b.u32(224),
            nav_fix_ms: b.u32(232),
        }
    }
}

/// A channel header (XTFPINGCHANHEADER, 64 bytes): range and gain of one channel of one ping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelHeader {
    /// ChannelNumber: index of the channel's record in the file header (0 port, 1 starboard in
    /// most two-channel sidescans).
    pub channel_number: u16,
    /// DownsampleMethod: 2 = averaged, 4 = decimated.
    pub downsample_method: u16,
    /// SlantRange, metres: the range the last sample stands for.
    pub slant_range_m: f32,
    /// GroundRange, metres.
    pub ground_range_m: f32,
    /// TimeDelay, seconds: time from transmit to the first sample.
    pub time_delay_s: f32,
    /// TimeDuration, seconds: time from the first sample to the last.
    pub time_duration_s: f32,
    /// SecondsPerPing.
    pub seconds_per_ping: f32,
    /// ProcessingFlags.
    pub processing_flags: u16,
    /// Frequency, kHz.
    pub frequency_khz: u16,
    /// InitialGainCode.
    pub initial_gain_code: u16,
    /// GainCode.
    pub gain_code: u16,
    /// BandWidth.
    pub bandwidth: u16,
    /// NumSamples as recorded (0 in old files: the channel record's count is used).
    pub num_samples: u32,
    /// MillivoltScale.
    pub millivolt_scale: u16,
    /// Weight: the sample value's scale (2^-Weight) where used.
    pub weight: i16,
}

impl ChannelHeader {
    fn parse(b: &Block<'_, CHANNEL_HEADER_LEN>) -> ChannelHeader {
        ChannelHeader {
            channel_number: b.u16(0),
            downsample_method: b.u16(2),
            slant_range_m: b.f32(4),
            ground_range_m: b.f32(8),
            time_delay_s: b.f32(12),
            time_duration_s: b.f32(16),
            seconds_per_ping: b.f32(20),
            processing_flags: b.u16(24),
            frequency_khz: b.u16(26),
            initial_gain_code: b.u16(28),
            gain_code: b.u16(30),
            bandwidth: b.u16(32),
            num_samples: b.u32(42),
            millivolt_scale: b.u16(46),
            weight: b.i16(58),
        }
    }
}

/// One channel's samples in the width the file stores them.
#[derive(Debug, Clone, PartialEq)]
pub enum Samples {
    /// 1-byte samples.
    U8(Vec<u8>),
    /// 2-byte samples (most sidescans).
    U16(Vec<u16>),
    /// 4-byte integer samples.
    U32(Vec<u32>),
    /// 4-byte IEEE float samples.
    F32(Vec<f32>),
}

impl Samples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            Samples::U8(v) => v.len(),
            Samples::U16(v) => v.len(),
            Samples::U32(v) => v.len(),
            Samples::F32(v) => v.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample `i` as f64 (exact for every integer width), in stored order.
    pub fn get(&self, i: usize) -> Option<f64> {
        match self {
            Samples::U8(v) => v.get(i).map(|&s| f64::from(s)),
            Samples::U16(v) => v.get(i).map(|&s| f64::from(s)),
            Samples::U32(v) => v.get(i).map(|&s| f64::from(s)),
            Samples::F32(v) => v.get(i).map(|&s| f64::from(s)),
        }
    }

    /// All samples as f64, in stored order.
    pub fn to_f64(&self) -> Vec<f64> {
        (0..self.len()).filter_map(|i| self.get(i)).collect()
    }
}

/// One channel of a ping: its header, its kind (from the file header) and its samples.
#[derive(Debug, Clone, PartialEq)]
pub struct PingChannel {
    /// The channel header.
    pub header: ChannelHeader,
    /// The channel's kind from its record in the file header.
    pub kind: ChannelType,
    /// The samples, in stored order (port: far to near).
    pub samples: Samples,
}

impl PingChannel {
    /// The samples with index 0 nearest the vehicle, as detectors want them: port reversed,
    /// every other kind as stored.
    pub fn near_to_far(&self) -> Vec<f64> {
        let mut out = self.samples.to_f64();
        if self.kind == ChannelType::PORT {
            out.reverse();
        }
        out
    }

    /// Metres of slant range per sample (SlantRange / samples), `None` if either is zero or not
    /// finite.
    pub fn metres_per_sample(&self) -> Option<f64> {
        let range = f64::from(self.header.slant_range_m);
        let n = self.samples.len();
        (range.is_finite() && range > 0.0 && n > 0).then(|| range / n as f64)
    }
}

/// A sonar ping: its header and its channels in the order stored.
#[derive(Debug, Clone, PartialEq)]
pub struct SonarPing {
    /// Where the packet starts in the stream.
    pub offset: usize,
    /// The ping header.
    pub header: PingHeader,
    /// The channels.
    pub channels: Vec<PingChannel>,
}

impl SonarPing {
    /// The first channel of `kind` (e.g. [`ChannelType::PORT`]).
    pub fn channel(&self, kind: ChannelType) -> Option<&PingChannel> {
        self.channels.iter().find(|c| c.kind == kind)
    }
}

/// Decodes exactly one packet from the start of `input` (extra bytes after it are ignored);
/// `offset` is its position in the stream, for errors and [`SonarPing::offset`].
pub fn decode_packet<'a>(
    file: &FileHeader,
    input: &'a [u8],
    offset: usize,
) -> Result<Packet<'a>, XtfError> {
    let start = packet_start(input, offset)?;
    let bytes = input.get(..start.len).ok_or(XtfError::Truncated {
        what: "packet",
        offset,
        needed: start.len,
        available: input.len(),
    })?;
    if start.packet_type != PacketType::SONAR {
        return Ok(Packet::Other(RawPacket {
            start,
            offset,
            bytes,
        }));
    }
    decode_sonar(file, start, bytes, offset).map(Packet::Sonar)
}

/// A sonar packet whose `bytes` are exactly NumBytesThisRecord long.
fn decode_sonar(
    file: &FileHeader,
    start: PacketStart,
    bytes: &[u8],
    offset: usize,
) -> Result<SonarPing, XtfError> {
    let head: Block<'_, PING_HEADER_LEN> =
        block(bytes, 0, offset, "ping header").map_err(|_| XtfError::AbsurdValue {
            what: "sonar ping",
            offset,
            field: "NumBytesThisRecord",
            value: bytes.len() as u64,
            expected: "at least the 256-byte ping header",
        })?;
    let header = PingHeader::parse(start, &head);
    let count = usize::from(start.channel_count);
    // Each channel needs at least its 64-byte header inside the record: a count that cannot fit is
    // refused before anything is allocated for it.
    let room = bytes.len().saturating_sub(PING_HEADER_LEN) / CHANNEL_HEADER_LEN;
    if count > room {
        return Err(XtfError::AbsurdValue {
            what: "sonar ping",
            offset,
            field: "NumChansToFollow",
            value: count as u64,
            expected: "no more channel headers than fit in NumBytesThisRecord",
        });
    }
    let mut channels = Vec::with_capacity(count);
    let mut at = PING_HEADER_LEN;
    for index in 0..count {
        let ch: Block<'_, CHANNEL_HEADER_LEN> = block(bytes, at, offset, "channel header")?;
        let ch = ChannelHeader::parse(&ch);
        let info = file
            .channel(ch.channel_number)
            .ok_or(XtfError::UnknownChannel {
                offset,
                index,
                channel: ch.channel_number,
                known: file.channels.len(),
            })?;
        let channel_index = usize::from(ch.channel_number);
        let width = SampleWidth::of(channel_index, info.bytes_per_sample, info.sample_format)?;
        let n = if ch.num_samples > 0 {
            ch.num_samples
        } else {
            info.legacy_samples_per_channel
        };
        let available = bytes.len().saturating_sub(at);
        let needed = u64::from(n) * width.bytes() as u64 + CHANNEL_HEADER_LEN as u64;
        let overrun = XtfError::SamplesOverrun {
            offset,
            channel: ch.channel_number,
            at: offset.saturating_add(at),
            needed,
            available,
        };
        let data_end = usize::try_from(needed)
            .ok()
            .and_then(|n| at.checked_add(n))
            .ok_or(overrun.clone())?;
        let data = bytes
            .get(at + CHANNEL_HEADER_LEN..data_end)
            .ok_or(overrun)?;
        channels.push(PingChannel {
            header: ch,
            kind: info.kind,
            samples: width.decode(data),
        });
        at = data_end;
    }
    Ok(SonarPing {
        offset,
        header,
        channels,
    })
}

/// How a channel's samples are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SampleWidth {
    U8,
    U16,
    U32,
    F32,
}

impl SampleWidth {
    /// From the channel record: SampleFormat when set (X41), else BytesPerSample. A SampleFormat
    /// whose width disagrees with BytesPerSample is refused rather than guessed.
    fn of(channel: usize, bytes_per_sample: u16, sample_format: u8) -> Result<Self, XtfError> {
        let by_width = match bytes_per_sample {
            1 => Some(SampleWidth::U8),
            2 => Some(SampleWidth::U16),
            4 => Some(SampleWidth::U32),
            _ => None,
        };
        let chosen = match sample_format {
            0 => by_width,
            2 => Some(SampleWidth::U32),
            3 => Some(SampleWidth::U16),
            5 => Some(SampleWidth::F32),
            8 => Some(SampleWidth::U8),
            _ => None,
        };
        match chosen {
            Some(w) if w.bytes() == usize::from(bytes_per_sample) => Ok(w),
            _ => Err(XtfError::UnsupportedSamples {
                channel,
                bytes_per_sample,
                sample_format,
            }),
        }
    }

    fn bytes(self) -> usize {
        match self {
            SampleWidth::U8 => 1,
            SampleWidth::U16 => 2,
            SampleWidth::U32 | SampleWidth::F32 => 4,
        }
    }

    /// `data` is a whole number of samples long (checked by the caller).
    fn decode(self, data: &[u8]) -> Samples {
        match self {
            SampleWidth::U8 => Samples::U8(data.to_vec()),
            SampleWidth::U16 => Samples::U16(
                data.chunks_exact(2)
                    .map(|c| u16::from_le_bytes([c[0], c[1]]))
                    .collect(),
            ),
            SampleWidth::U32 => Samples::U32(
                data.chunks_exact(4)
                    .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect(),
            ),
            SampleWidth::F32 => Samples::F32(
                data.chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                    .collect(),
            ),
        }
    }
}
