//! Sidescan pings as Neptus MRA reads them: port and starboard joined into one IMC SonarData
//! SIDESCAN array from -range (port, far) to +range (starboard, far). Pure conversion; no IO.

use imc::{BeamConfig, SonarData, SonarType};

use hardware::{Side, SonarPing};

/// SAM's DeepVision sidescan works at 340 kHz; MRA keys sidescan channels by `frequency`.
pub const SIDESCAN_FREQUENCY_HZ: u32 = 340_000;
/// Samples are stored 8 bits each, like SAM's DeepVision (sam-system.md: 1000 8-bit samples a side).
pub const SIDESCAN_BITS_PER_POINT: u8 = 8;
/// Intensity written as 255; the simulated sonar's intensities are normalised to about 0-1, and
/// brighter returns saturate.
pub const SIDESCAN_FULL_SCALE: f32 = 1.0;
/// Horizontal beam width of a sidescan, rad (about 1 degree, typical of a 340 kHz sidescan).
pub const SIDESCAN_BEAM_WIDTH_RAD: f32 = 0.017;
/// Vertical beam of the simulated sonar, rad (sam-system.md: 60 degrees).
pub const SIDESCAN_BEAM_HEIGHT_RAD: f32 = 1.047;

/// Why two pings cannot be joined.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SidescanError {
    #[error("the {side:?} ping was given as the {slot} side")]
    WrongSide { side: Side, slot: &'static str },
    #[error("sidescan range {range_m} m is not a finite value in 0-65535 m")]
    BadRange { range_m: f64 },
    #[error("port has {port} samples but starboard has {starboard}; a SonarData array needs both sides alike")]
    UnequalSamples { port: usize, starboard: usize },
    #[error("a ping of {samples} samples a side does not fit in one IMC message")]
    TooLong { samples: usize },
}

/// Largest number of samples a side such that the message stays well inside IMC's 65535 bytes.
const MAX_SAMPLES_PER_SIDE: usize = 30_000;

fn quantize(sample: f32) -> u8 {
    if !sample.is_finite() || sample <= 0.0 {
        return 0;
    }
    let scaled = (sample / SIDESCAN_FULL_SCALE * 255.0).round();
    // Clamped to 0-255 first, so the cast is exact.
    scaled.min(255.0) as u8
}

/// One SonarData SIDESCAN from a pair of pings: port samples reversed (far port first), then
/// starboard (near first), so index 0 is -range and the last index is +range. A missing side is
/// written as zeros of the other side's length and range.
pub fn sonar_data(
    port: Option<&SonarPing>,
    starboard: Option<&SonarPing>,
) -> Result<SonarData, SidescanError> {
    if let Some(p) = port.filter(|p| p.side != Side::Port) {
        return Err(SidescanError::WrongSide {
            side: p.side,
            slot: "port",
        });
    }
    if let Some(s) = starboard.filter(|s| s.side != Side::Starboard) {
        return Err(SidescanError::WrongSide {
            side: s.side,
            slot: "starboard",
        });
    }
    let port_len = port.map(|p| p.samples.len());
    let starboard_len = starboard.map(|s| s.samples.len());
    let samples = match (port_len, starboard_len) {
        (Some(p), Some(s)) if p != s => {
            return Err(SidescanError::UnequalSamples {
                port: p,
                starboard: s,
            })
        }
        (Some(n), _) | (None, Some(n)) => n,
        (None, None) => 0,
    };
    if samples > MAX_SAMPLES_PER_SIDE {
        return Err(SidescanError::TooLong { samples });
    }
    let ranges = [port.map(|p| p.range_m), starboard.map(|s| s.range_m)];
    let mut range_m = 0.0_f64;
    for r in ranges.into_iter().flatten() {
        if !r.is_finite() || !(0.0..=f64::from(u16::MAX)).contains(&r) {
            return Err(SidescanError::BadRange { range_m: r });
        }
        range_m = range_m.max(r);
    }
    let mut data = Vec::with_capacity(2 * samples);
    match port {
        Some(p) => data.extend(p.samples.iter().rev().map(|&x| quantize(x))),
        None => data.resize(samples, 0),
    }
    match starboard {
        Some(s) => data.extend(s.samples.iter().map(|&x| quantize(x))),
        None => data.resize(2 * samples, 0),
    }
    Ok(SonarData {
        r#type: SonarType::SIDESCAN,
        frequency: SIDESCAN_FREQUENCY_HZ,
        min_range: 0,
        // Checked to be within 0-65535 above.
        max_range: range_m.ceil() as u16,
        bits_per_point: SIDESCAN_BITS_PER_POINT,
        scale_factor: SIDESCAN_FULL_SCALE / 255.0,
        beam_config: vec![BeamConfig {
            beam_width: SIDESCAN_BEAM_WIDTH_RAD,
            beam_height: SIDESCAN_BEAM_HEIGHT_RAD,
        }],
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ping(side: Side, samples: Vec<f32>) -> SonarPing {
        SonarPing {
            side,
            range_m: 40.0,
            samples,
        }
    }

    #[test]
    fn port_is_reversed_so_the_array_runs_from_minus_to_plus_range() {
        let port = ping(Side::Port, vec![0.0, 0.5, 1.0]);
        let starboard = ping(Side::Starboard, vec![0.2, 0.4, 2.0]);
        let d = sonar_data(Some(&port), Some(&starboard)).unwrap();
        assert_eq!(d.data, vec![255, 128, 0, 51, 102, 255]);
        assert_eq!(d.max_range, 40);
        assert_eq!(d.r#type, SonarType::SIDESCAN);
        assert!((f32::from(d.data[1]) * d.scale_factor - 0.5).abs() < 0.01);
    }

    #[test]
    fn a_missing_side_is_zeros_and_mismatched_sides_are_errors() {
        let starboard = ping(Side::Starboard, vec![1.0; 4]);
        let d = sonar_data(None, Some(&starboard)).unwrap();
        assert_eq!(d.data, vec![0, 0, 0, 0, 255, 255, 255, 255]);
        let port = ping(Side::Port, vec![1.0; 3]);
        assert_eq!(
            sonar_data(Some(&port), Some(&starboard)),
            Err(SidescanError::UnequalSamples {
                port: 3,
                starboard: 4
            })
        );
        assert!(matches!(
            sonar_data(Some(&starboard), None),
            Err(SidescanError::WrongSide { .. })
        ));
        let mut bad = ping(Side::Port, vec![0.1]);
        bad.range_m = f64::NAN;
        assert!(matches!(
            sonar_data(Some(&bad), None),
            Err(SidescanError::BadRange { .. })
        ));
    }
}
