//! The on-board brain's parameters in one place: sensor rates for the watchdogs, safety limits,
//! inspection geometry and the tick rates. Plain data with documented defaults; no logic.

use super::perceive::DetectorKind;
use crate::control::AutopilotConfig;
use crate::nav::NavConfig;
use hardware::{GnssReceiver, SensorKind};
use protocol::mission::{OperatingArea, VehicleLimits, SAM_MAX_DEPTH_M};

/// SAM's behaviour tree ticked at 3 Hz; Kelpie ticks at 10 Hz so a breach is acted on within 0.1 s.
pub const DEFAULT_BT_RATE_HZ: f64 = 10.0;

/// Expected data flow of one sensor: a reading at least every `timeout_s` once armed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorWatch {
    pub sensor: SensorKind,
    /// Nominal rate, Hz (for reports).
    pub rate_hz: f64,
    /// Longest gap tolerated, s.
    pub timeout_s: f64,
}

/// Liveness of one sensor: under way, its readings must leave `resolution` of each other within
/// `window_s` (see `liveness`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckWatch {
    pub sensor: SensorKind,
    /// How long a reading may repeat under way, s.
    pub window_s: f64,
    /// Largest change that still counts as the same reading (well below the sensor's noise).
    pub resolution: f64,
    /// Fewest readings in the window that prove anything.
    pub min_readings: usize,
}

/// Limits whose breach is an emergency.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyLimits {
    /// Deepest the vehicle may go, m (SAM's tree: 20 m).
    pub max_depth_m: f64,
    /// Lowest altitude above the seabed, m.
    pub min_altitude_m: f64,
    /// Battery fraction kept in reserve for the way home.
    pub battery_reserve: f64,
    /// Where the vehicle may be; `None` means anywhere.
    pub area: Option<OperatingArea>,
    /// Entanglement: commanding at least this rpm ...
    pub entangled_min_rpm: f64,
    /// ... for this long ...
    pub entangled_window_s: f64,
    /// ... while the estimate moves less than this is an entanglement, m.
    pub entangled_min_progress_m: f64,
}

impl Default for SafetyLimits {
    fn default() -> Self {
        Self {
            max_depth_m: SAM_MAX_DEPTH_M,
            min_altitude_m: 1.5,
            battery_reserve: 0.15,
            area: None,
            entangled_min_rpm: 300.0,
            entangled_window_s: 30.0,
            entangled_min_progress_m: 3.0,
        }
    }
}

/// How the inspection mission flies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InspectionTuning {
    /// Distance kept outside the prior farm's outline while circling it, m.
    pub survey_margin_m: f64,
    /// Depth while transiting and circling, m (above the ropes).
    pub survey_depth_m: f64,
    /// Straight run before the first line's start, m (room to settle on the track before the
    /// rope begins; later lines get theirs from the overrun and the turn). The run-in ends a
    /// turning circle from its start, possibly crossing the track: 25 m left the first 7 m of
    /// line 0 uncovered when the circuit ended across it.
    pub lead_in_m: f64,
    /// Run past each line's end before turning, m.
    pub overrun_m: f64,
    /// The fix before the circuit is at least this far from home, m: the compass's bias
    /// shows as the dead reckoning's error across that distance (RTK fixes resolve about
    /// 0.1 deg over 40 m).
    pub calibration_leg_m: f64,
    /// The fix before the circuit is this far before its first corner, on its first leg's
    /// line, m: the vehicle fixes while it runs along the leg at the surface (20 s at 1 m/s
    /// and the surfacing), outside the farm by the circuit's margin, and dives by the corner.
    pub farm_fix_run_m: f64,
    /// With centimetre fixes (RTK), surface under way for a fix beyond a line's end once this
    /// long has passed since the last fix, s; `None`: never (a standalone receiver's fix would
    /// move the frame the next line is placed in by metres).
    pub line_fix_every_s: Option<f64>,
    /// Tightest turn planned, m (the simulated SAM turns 5.4 m at full thrust vector at 1 m/s;
    /// a planned turn it cannot fly overshoots into a loop).
    pub min_turn_radius_m: f64,
    /// Rope detections farther than this from the expected rope are ignored, m.
    pub rope_gate_m: f64,
    /// Largest angle between a rope fit and the expected line that is still believed, rad.
    pub rope_max_angle_rad: f64,
    /// How far the circuit's heading may deviate from the prior, rad.
    pub map_heading_tolerance_rad: f64,
    /// Arrival radius for transit points, m.
    pub arrival_m: f64,
    /// Longest wait for a GPS fix before setting off anyway, s.
    pub gps_wait_s: f64,
    /// Position uncertainty that counts as a good fix, m.
    pub gps_good_std_m: f64,
    /// Worst position uncertainty the vehicle dives on once the wait is out, m: beyond it the
    /// vehicle has had no fix at all and waits at the surface.
    pub gps_dive_max_std_m: f64,
    /// Shortest time at the surface averaging fixes before diving, s.
    pub gps_min_wait_s: f64,
    /// Line-of-sight lookahead, m. SAM's 3 m makes the simulated SAM weave +-3 m about its
    /// track (heading lag of the thrust-vector loop); 6 m converges without overshoot.
    pub lookahead_m: f64,
}

impl InspectionTuning {
    /// What the vehicle's profile tells a shore of how it reaches and rounds the farm.
    pub fn geometry(&self) -> protocol::InspectionGeometry {
        protocol::InspectionGeometry {
            survey_margin_m: self.survey_margin_m,
            calibration_leg_m: self.calibration_leg_m,
            farm_fix_run_m: self.farm_fix_run_m,
        }
    }
}

impl Default for InspectionTuning {
    fn default() -> Self {
        Self {
            survey_margin_m: protocol::InspectionGeometry::SAM.survey_margin_m,
            survey_depth_m: 1.0,
            lead_in_m: 40.0,
            overrun_m: 25.0,
            calibration_leg_m: protocol::InspectionGeometry::SAM.calibration_leg_m,
            farm_fix_run_m: protocol::InspectionGeometry::SAM.farm_fix_run_m,
            line_fix_every_s: None,
            min_turn_radius_m: 6.0,
            rope_gate_m: 6.0,
            rope_max_angle_rad: 20f64.to_radians(),
            map_heading_tolerance_rad: 15f64.to_radians(),
            arrival_m: 3.0,
            gps_wait_s: 120.0,
            gps_good_std_m: 2.0,
            // Five standalone fixes' worth (2 m each); a vehicle with none knows 100 m.
            gps_dive_max_std_m: 10.0,
            gps_min_wait_s: 20.0,
            lookahead_m: 6.0,
        }
    }
}

/// Everything the brain is configured with.
#[derive(Debug, Clone, PartialEq)]
pub struct AutonomyConfig {
    pub vehicle_id: String,
    pub nav: NavConfig,
    pub autopilot: AutopilotConfig,
    /// What plans are validated against.
    pub limits: VehicleLimits,
    pub safety: SafetyLimits,
    pub watches: Vec<SensorWatch>,
    /// Liveness of the navigation sensors (compass, DVL, depth).
    pub stuck: Vec<StuckWatch>,
    pub inspection: InspectionTuning,
    pub bt_rate_hz: f64,
    /// The sidescan detector the brain runs (the per-ping detector unless set).
    pub sidescan_detector: DetectorKind,
}

impl AutonomyConfig {
    /// A SAM-like vehicle: the simulator's sensor rates, SAM's limits.
    pub fn sam(vehicle_id: impl Into<String>) -> Self {
        Self {
            vehicle_id: vehicle_id.into(),
            nav: NavConfig::default(),
            autopilot: AutopilotConfig::default(),
            limits: VehicleLimits::sam(),
            safety: SafetyLimits::default(),
            watches: default_watches(),
            stuck: default_stuck_watches(),
            inspection: InspectionTuning::default(),
            bt_rate_hz: DEFAULT_BT_RATE_HZ,
            sidescan_detector: DetectorKind::default(),
        }
    }

    /// This configuration for a vehicle carrying `receiver`: the filter tuned to its fixes, and
    /// with RTK a fix beyond a line's end every ten minutes, which keeps a long inspection's map
    /// on its buoys.
    pub fn for_gnss(mut self, receiver: GnssReceiver) -> Self {
        self.nav = self.nav.for_gnss(receiver);
        self.inspection.line_fix_every_s = match receiver {
            GnssReceiver::Standalone => None,
            GnssReceiver::Rtk => Some(RTK_LINE_FIX_EVERY_S),
        };
        self
    }
}

/// How often an RTK vehicle fixes between lines, s: its dead reckoning drifts about 0.1 % of
/// the distance, 0.6 m in ten minutes at 1 m/s.
pub const RTK_LINE_FIX_EVERY_S: f64 = 600.0;

/// SAM's sensor rates (sam-system.md: IMU 20-50 Hz, DVL 5 Hz, pressure 5 Hz) with a timeout of
/// several periods, at least 1 s; GPS is absent under water, so it has no watchdog.
pub fn default_watches() -> Vec<SensorWatch> {
    let watch = |sensor, rate_hz: f64, periods: f64| SensorWatch {
        sensor,
        rate_hz,
        timeout_s: (periods / rate_hz).max(1.0),
    };
    vec![
        watch(SensorKind::Imu, 50.0, 10.0),
        watch(SensorKind::Compass, 10.0, 10.0),
        watch(SensorKind::Dvl, 5.0, 10.0),
        watch(SensorKind::Depth, 5.0, 5.0),
        watch(SensorKind::Leak, 1.0, 3.0),
        watch(SensorKind::Battery, 1.0, 5.0),
        watch(SensorKind::Sonar, 10.0, 10.0),
    ]
}

/// How long a navigation sensor may repeat itself under way before it counts as stuck, s: five
/// seconds hold 25-50 readings, and with a stuck compass the filter's heading is a degree or two
/// off by then, not kilometres.
pub const STUCK_WINDOW_S: f64 = 5.0;

/// Liveness of the compass, DVL and depth sensor. Each resolution is about a hundredth of the
/// sensor's noise (simulated as SAM's: compass 1 deg, DVL 1 cm/s, pressure 2 cm), so a live
/// sensor never stays within it for a window, and a stuck one (the same value again) always does.
pub fn default_stuck_watches() -> Vec<StuckWatch> {
    let watch = |sensor, resolution, rate_hz: f64| StuckWatch {
        sensor,
        window_s: STUCK_WINDOW_S,
        resolution,
        // Half the readings the window should hold: dropouts do not make a stuck sensor alive.
        min_readings: (STUCK_WINDOW_S * rate_hz / 2.0) as usize,
    };
    vec![
        // On the unit circle: 1e-4 is 0.006 deg.
        watch(SensorKind::Compass, 1e-4, 10.0),
        watch(SensorKind::Dvl, 1e-4, 5.0),
        watch(SensorKind::Depth, 2e-4, 5.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_rtk_vehicle_fixes_between_lines() {
        let rtk = AutonomyConfig::sam("a").for_gnss(GnssReceiver::Rtk);
        assert_eq!(rtk.inspection.line_fix_every_s, Some(RTK_LINE_FIX_EVERY_S));
        assert!(rtk.nav.gps_wander_std_m < 0.1);
        let standalone = AutonomyConfig::sam("a").for_gnss(GnssReceiver::Standalone);
        assert_eq!(standalone.inspection.line_fix_every_s, None);
        assert_eq!(standalone.nav, NavConfig::default());
    }
}
