//! The XTF file header (XTFFILEHEADER) and its per-channel records (CHANINFO): what the file holds
//! and how each channel's samples are stored. Reads only the header's own bytes; never panics.

use crate::error::XtfError;
use crate::le::{block, Block};

/// The XTF FileFormat id, the first byte of every XTF file.
pub const FILE_FORMAT: u8 = 0x7B;
/// The smallest file header: 256 bytes of fields and room for six channel records.
pub const FILE_HEADER_LEN: usize = 1024;
/// Size of one channel record (CHANINFO) in the file header.
pub const CHANNEL_INFO_LEN: usize = 128;
/// Where the channel records start in the file header.
pub const CHANNEL_INFO_OFFSET: usize = 256;
/// More channels than this in one file is taken as a corrupt header, not a sonar (real files have
/// 2-16; the header would be 128 bytes a channel).
pub const MAX_CHANNELS: usize = 1024;

/// What a channel records (CHANINFO.TypeOfChannel). Open: unknown values are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelType(pub u8);

impl ChannelType {
    /// Subbottom profiler.
    pub const SUBBOTTOM: ChannelType = ChannelType(0);
    /// Sidescan, port side. Its samples are stored far to near.
    pub const PORT: ChannelType = ChannelType(1);
    /// Sidescan, starboard side. Its samples are stored near to far.
    pub const STARBOARD: ChannelType = ChannelType(2);
    /// Bathymetry.
    pub const BATHYMETRY: ChannelType = ChannelType(3);
}

/// What the navigation fields' x/y mean (XTFFILEHEADER.NavUnits). Open: unknown values are kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NavUnits(pub u16);

impl NavUnits {
    /// x/y are projected metres (easting, northing).
    pub const METERS: NavUnits = NavUnits(0);
    /// x/y are degrees (longitude, latitude).
    pub const DEGREES: NavUnits = NavUnits(3);
}

/// One channel's fixed description (CHANINFO, 128 bytes), the same for the whole file.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// What the channel records; decides the sample order of a sidescan side.
    pub kind: ChannelType,
    /// SubChannelNumber.
    pub sub_channel: u8,
    /// CorrectionFlags: 1 raw, 2 corrected.
    pub correction_flags: u16,
    /// UniPolar: 1 unipolar, 0 bipolar (two's complement; reinterpret integer samples as signed).
    pub unipolar: u16,
    /// BytesPerSample of the channel's samples.
    pub bytes_per_sample: u16,
    /// Formerly SamplesPerChannel; used when a ping's NumSamples is 0 (old files).
    pub legacy_samples_per_channel: u32,
    /// ChannelName, e.g. "PORT".
    pub name: String,
    /// VoltScale: volts represented by the maximum sample value.
    pub volt_scale: f32,
    /// Centre transmit frequency, kHz.
    pub frequency_khz: f32,
    /// HorizBeamAngle, degrees.
    pub horizontal_beam_angle_deg: f32,
    /// TiltAngle, degrees.
    pub tilt_angle_deg: f32,
    /// BeamWidth (3 dB), degrees.
    pub beam_width_deg: f32,
    /// Mounting offsets x (starboard), y (forward), z (down), metres.
    pub offset_xyz_m: [f32; 3],
    /// Mounting offsets yaw, pitch, roll, degrees.
    pub offset_ypr_deg: [f32; 3],
    /// BeamsPerArray (forward-look sonars only).
    pub beams_per_array: u16,
    /// SampleFormat (X41): 0 legacy (by BytesPerSample), 1 IBM float, 2 int32, 3 int16,
    /// 5 IEEE float, 8 byte.
    pub sample_format: u8,
}

impl ChannelInfo {
    fn parse(b: &Block<'_, CHANNEL_INFO_LEN>) -> ChannelInfo {
        ChannelInfo {
            kind: ChannelType(b.u8(0)),
            sub_channel: b.u8(1),
            correction_flags: b.u16(2),
            unipolar: b.u16(4),
            bytes_per_sample: b.u16(6),
            legacy_samples_per_channel: b.u32(8),
            name: b.text(12, 16),
            volt_scale: b.f32(28),
            frequency_khz: b.f32(32),
            horizontal_beam_angle_deg: b.f32(36),
            tilt_angle_deg: b.f32(40),
            beam_width_deg: b.f32(44),
            offset_xyz_m: [b.f32(48), b.f32(52), b.f32(56)],
            offset_ypr_deg: [b.f32(60), b.f32(64), b.f32(68)],
            beams_per_array: b.u16(72),
            sample_format: b.u8(74),
        }
    }
}

/// The file header (XTFFILEHEADER): the recording system and the description of every channel.
#[derive(Debug, Clone, PartialEq)]
pub struct FileHeader {
    /// SystemType (1 for most systems).
    pub system_type: u8,
    /// RecordingProgramName.
    pub recording_program: String,
    /// RecordingProgramVersion.
    pub recording_program_version: String,
    /// SonarName.
    pub sonar_name: String,
    /// SonarType (the sonar's id in the specification's table).
    pub sonar_type: u16,
    /// NoteString.
    pub note: String,
    /// ThisFileName, as recorded.
    pub file_name: String,
    /// NavUnits: what the pings' x/y coordinates mean.
    pub nav_units: NavUnits,
    /// NumberOfSonarChannels (offset 166).
    pub sonar_channels: u16,
    /// NumberOfBathymetryChannels.
    pub bathymetry_channels: u16,
    /// NumberOfSnippetChannels.
    pub snippet_channels: u8,
    /// NumberOfForwardLookArrays.
    pub forward_look_arrays: u8,
    /// NumberOfEchoStrengthChannels.
    pub echo_strength_channels: u16,
    /// NumberOfInterferometryChannels.
    pub interferometry_channels: u8,
    /// NavigationLatency, milliseconds.
    pub navigation_latency_ms: i32,
    /// The channel records, one per channel counted above, sonar channels first.
    pub channels: Vec<ChannelInfo>,
    /// Bytes the header occupies (1024, plus 1024 for each further eight channels beyond six):
    /// the first packet starts here.
    pub len: usize,
}

impl FileHeader {
    /// How many bytes the file header occupies, from the first [`FILE_HEADER_LEN`] bytes of a
    /// file: lets a shell reading a stream know how much to read before [`FileHeader::parse`].
    pub fn required_len(input: &[u8]) -> Result<usize, XtfError> {
        let b: Block<'_, FILE_HEADER_LEN> = block(input, 0, 0, "file header")?;
        if b.u8(0) != FILE_FORMAT {
            return Err(XtfError::NotXtf { found: b.u8(0) });
        }
        let count = channel_count(&b);
        if count > MAX_CHANNELS {
            return Err(XtfError::AbsurdValue {
                what: "file header",
                offset: 0,
                field: "channel counts (sonar + bathymetry + snippet + forward + echo + interferometry)",
                value: count as u64,
                expected: "at most 1024 channels",
            });
        }
        Ok(header_len(count))
    }

    /// Reads the file header from the start of a file (the rest of `input` is not looked at).
    pub fn parse(input: &[u8]) -> Result<FileHeader, XtfError> {
        let len = FileHeader::required_len(input)?;
        let b: Block<'_, FILE_HEADER_LEN> = block(input, 0, 0, "file header")?;
        if input.len() < len {
            return Err(XtfError::Truncated {
                what: "file header (with its channel records)",
                offset: 0,
                needed: len,
                available: input.len(),
            });
        }
        let count = channel_count(&b);
        let mut channels = Vec::with_capacity(count);
        for i in 0..count {
            let at = CHANNEL_INFO_OFFSET + i * CHANNEL_INFO_LEN;
            let record: Block<'_, CHANNEL_INFO_LEN> = block(input, at, 0, "channel info")?;
            channels.push(ChannelInfo::parse(&record));
        }
        Ok(FileHeader {
            system_type: b.u8(1),
            recording_program: b.text(2, 8),
            recording_program_version: b.text(10, 8),
            sonar_name: b.text(18, 16),
            sonar_type: b.u16(34),
            note: b.text(36, 64),
            file_name: b.text(100, 64),
            nav_units: NavUnits(b.u16(164)),
            sonar_channels: b.u16(166),
            bathymetry_channels: b.u16(168),
            snippet_channels: b.u8(170),
            forward_look_arrays: b.u8(171),
            echo_strength_channels: b.u16(172),
            interferometry_channels: b.u8(174),
            navigation_latency_ms: b.i32(204),
            channels,
            len,
        })
    }

    /// The channel record a ping's channel header refers to by its ChannelNumber.
    pub fn channel(&self, channel_number: u16) -> Option<&ChannelInfo> {
        self.channels.get(usize::from(channel_number))
    }
}

/// Every channel the header counts (each gets a channel record).
fn channel_count(b: &Block<'_, FILE_HEADER_LEN>) -> usize {
    usize::from(b.u16(166))
        + usize::from(b.u16(168))
        + usize::from(b.u8(170))
        + usize::from(b.u8(171))
        + usize::from(b.u16(172))
        + usize::from(b.u8(174))
}

/// The header grows by 1024 bytes until every channel record fits.
fn header_len(channels: usize) -> usize {
    let needed = CHANNEL_INFO_OFFSET + channels * CHANNEL_INFO_LEN;
    needed.div_ceil(FILE_HEADER_LEN).max(1) * FILE_HEADER_LEN
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_grows_a_kilobyte_for_each_eight_channels_beyond_six() {
        assert_eq!(header_len(0), 1024);
        assert_eq!(header_len(6), 1024);
        assert_eq!(header_len(7), 2048);
        assert_eq!(header_len(14), 2048);
        assert_eq!(header_len(15), 3072);
    }

    #[test]
    fn a_file_of_another_format_is_refused_by_its_first_byte() {
        let mut bytes = vec![0u8; 1024];
        bytes[0] = 0x50;
        assert_eq!(
            FileHeader::parse(&bytes),
            Err(XtfError::NotXtf { found: 0x50 })
        );
    }

    #[test]
    fn a_header_counting_more_channels_than_it_holds_is_truncated() {
        let mut bytes = vec![0u8; 1024];
        bytes[0] = FILE_FORMAT;
        bytes[166] = 7; // seven sonar channels need a 2048-byte header
        let err = FileHeader::parse(&bytes).unwrap_err();
        assert!(
            matches!(err, XtfError::Truncated { needed: 2048, .. }),
            "{err}"
        );
    }
}
