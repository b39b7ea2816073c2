//! The vehicle's mission log as an IMC LSF file (`Data.lsf.gz`) that Neptus MRA replays: pose as
//! EstimatedState, mission status as PlanControlState, events as LogBookEntry and sidescan pings as
//! SonarData. It has no clock of its own (every call passes `t_s`) and never decides anything.

pub mod sidescan;

#[cfg(test)]
mod imcpy_check;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use flate2::write::GzEncoder;
use imc::{
    Announce, EstimatedState, Header, LogBookEntry, LogBookType, LsfError, LsfWriter, Packet,
    PlanControlState, PlanOutcome, SystemType, ADDRESS_NULL, ENTITY_SYSTEM, ENTITY_UNKNOWN,
};
use protocol::geo::LocalFrame;
use protocol::{MissionStatus, Severity, Telemetry, VehicleEvent};

use hardware::pose::{wrap_angle, PoseEstimate};
use hardware::{Side, SonarPing};
use kelpie_imc::plan_control_state;

pub use sidescan::SidescanError;

/// File name Neptus MRA looks for in a log folder (imc.md).
pub const LOG_FILE_NAME: &str = "Data.lsf.gz";
/// Shortest interval between two logged EstimatedStates, s (10 Hz is plenty for replay).
pub const POSE_LOG_PERIOD_S: f64 = 0.1;
/// PlanControlState is logged on every change and at least this often, s (imc.md: every 1-3 s).
pub const PLAN_STATE_PERIOD_S: f64 = 1.0;
/// Port and starboard pings this close in time are one ping of the sonar, s.
pub const PING_PAIR_WINDOW_S: f64 = 0.05;
/// Slack on the periods above, so times that are multiples of a step (0.1 s added up) are not
/// skipped by rounding.
const TIME_SLACK_S: f64 = 1e-6;
/// Entity of the log's records (the vehicle system itself).
const LOG_ENTITY: u8 = ENTITY_SYSTEM;

/// A failure creating or writing the mission log.
#[derive(Debug, thiserror::Error)]
pub enum LogbookError {
    #[error("creating the mission log {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing the mission log: {0}")]
    Lsf(#[from] LsfError),
    #[error("sidescan ping: {0}")]
    Sidescan(#[from] SidescanError),
}

/// Who the log belongs to and where its local frame is.
#[derive(Debug, Clone)]
pub struct LogConfig {
    pub vehicle_id: String,
    /// IMC system address of the vehicle (usually [`kelpie_imc::address::preferred_address`] of its id).
    pub system_address: u16,
    /// The farm origin of the vehicle's local NED frame.
    pub frame: LocalFrame,
    /// Unix time of vehicle-clock `t_s = 0`, so records carry absolute timestamps.
    pub epoch_unix_s: f64,
}

impl LogConfig {
    /// A configuration with the vehicle's preferred IMC address.
    pub fn new(vehicle_id: &str, frame: LocalFrame, epoch_unix_s: f64) -> Self {
        Self {
            vehicle_id: vehicle_id.to_string(),
            system_address: kelpie_imc::address::preferred_address(vehicle_id),
            frame,
            epoch_unix_s,
        }
    }
}

/// How many records of each kind were written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LogCounts {
    pub estimated_states: usize,
    pub plan_states: usize,
    pub entries: usize,
    pub sonar_pings: usize,
}

/// Writes one vehicle's mission log.
pub struct MissionLog<W: Write> {
    writer: LsfWriter<GzEncoder<W>>,
    config: LogConfig,
    last_pose_t_s: Option<f64>,
    last_plan_state: Option<(f64, PlanControlState)>,
    pending_ping: Option<(f64, SonarPing)>,
    counts: LogCounts,
}

impl MissionLog<BufWriter<File>> {
    /// Create `dir` if needed and start `dir/Data.lsf.gz` (an existing log there is replaced).
    pub fn create(dir: &Path, config: LogConfig) -> Result<Self, LogbookError> {
        let path = dir.join(LOG_FILE_NAME);
        let create = |source| LogbookError::Create {
            path: path.clone(),
            source,
        };
        std::fs::create_dir_all(dir).map_err(create)?;
        let file = File::create(&path).map_err(create)?;
        MissionLog::start(BufWriter::new(file), config)
    }
}

impl<W: Write> MissionLog<W> {
    /// Start a gzip'd log over `inner`: LoggingControl STARTED, then an Announce naming the vehicle.
    pub fn start(inner: W, config: LogConfig) -> Result<Self, LogbookError> {
        let header = Self::header_for(&config, 0.0);
        let mut writer = LsfWriter::start_gz(inner, header, &config.vehicle_id)?;
        let announce = Announce {
            sys_name: config.vehicle_id.clone(),
            sys_type: SystemType::UUV,
            owner: ADDRESS_NULL,
            lat: config.frame.lat.to_radians(),
            lon: config.frame.lon.to_radians(),
            height: 0.0,
            services: String::new(),
        };
        writer.write(&Packet::new(header, announce))?;
        Ok(Self {
            writer,
            config,
            last_pose_t_s: None,
            last_plan_state: None,
            pending_ping: None,
            counts: LogCounts::default(),
        })
    }

    fn header_for(config: &LogConfig, t_s: f64) -> Header {
        Header {
            timestamp: config.epoch_unix_s + t_s,
            src: config.system_address,
            src_ent: LOG_ENTITY,
            dst: ADDRESS_NULL,
            dst_ent: ENTITY_UNKNOWN,
        }
    }

    fn write(&mut self, t_s: f64, message: impl Into<imc::Message>) -> Result<(), LogbookError> {
        let header = Self::header_for(&self.config, t_s);
        self.writer.write(&Packet::new(header, message))?;
        Ok(())
    }

    /// Records written so far.
    pub fn counts(&self) -> LogCounts {
        self.counts
    }

    /// Log the navigation estimate (at most every [`POSE_LOG_PERIOD_S`]).
    pub fn log_pose(&mut self, t_s: f64, pose: &PoseEstimate) -> Result<(), LogbookError> {
        if self
            .last_pose_t_s
            .is_some_and(|last| t_s - last < POSE_LOG_PERIOD_S - TIME_SLACK_S)
        {
            return Ok(());
        }
        let state = estimated_state(&self.config.frame, pose);
        self.write(t_s, state)?;
        self.last_pose_t_s = Some(t_s);
        self.counts.estimated_states += 1;
        Ok(())
    }

    /// Log a telemetry message as EstimatedState (for callers that hold telemetry, not the pose).
    pub fn log_telemetry(&mut self, t_s: f64, telemetry: &Telemetry) -> Result<(), LogbookError> {
        let (north_m, east_m) = self.config.frame.to_local(telemetry.lat, telemetry.lon);
        let heading_rad = wrap_angle(telemetry.heading_deg.to_radians());
        let pose = PoseEstimate {
            t_s,
            north_m,
            east_m,
            depth_m: telemetry.depth_m,
            heading_rad,
            pitch_rad: telemetry.pitch_deg.to_radians(),
            u_mps: telemetry.speed_mps,
            altitude_m: telemetry.altitude_m,
            ..PoseEstimate::default()
        };
        self.log_pose(t_s, &pose)
    }

    /// Log the mission status as PlanControlState, on change and every [`PLAN_STATE_PERIOD_S`].
    pub fn log_mission(&mut self, t_s: f64, status: &MissionStatus) -> Result<(), LogbookError> {
        let outcome = self
            .last_plan_state
            .as_ref()
            .map(|(_, s)| s.last_outcome)
            .unwrap_or(PlanOutcome::NONE);
        let state = plan_control_state(status, outcome);
        let due = match &self.last_plan_state {
            None => true,
            Some((last_t, last)) => {
                (last.state, &last.plan_id, &last.man_id, last.last_outcome)
                    != (
                        state.state,
                        &state.plan_id,
                        &state.man_id,
                        state.last_outcome,
                    )
                    || t_s - last_t >= PLAN_STATE_PERIOD_S - TIME_SLACK_S
            }
        };
        if due {
            self.write(t_s, state.clone())?;
            self.last_plan_state = Some((t_s, state));
            self.counts.plan_states += 1;
        }
        Ok(())
    }

    /// Log an event as a LogBookEntry.
    pub fn log_event(&mut self, t_s: f64, event: &VehicleEvent) -> Result<(), LogbookError> {
        let entry = LogBookEntry {
            r#type: match event.severity {
                Severity::Info => LogBookType::INFO,
                Severity::Warning => LogBookType::WARNING,
                Severity::Error => LogBookType::ERROR,
                Severity::Critical => LogBookType::CRITICAL,
            },
            htime: self.config.epoch_unix_s + t_s,
            context: event.category.clone(),
            text: event.text.clone(),
        };
        self.write(t_s, entry)?;
        self.counts.entries += 1;
        Ok(())
    }

    /// Log one side's ping. Port and starboard pings within [`PING_PAIR_WINDOW_S`] are joined into
    /// one SonarData; a side without its partner is written with the other side zeroed.
    pub fn log_sonar(&mut self, t_s: f64, ping: &SonarPing) -> Result<(), LogbookError> {
        match self.pending_ping.take() {
            Some((pending_t, pending))
                if pending.side != ping.side && (t_s - pending_t).abs() <= PING_PAIR_WINDOW_S =>
            {
                let (port, starboard) = match ping.side {
                    Side::Port => (ping, &pending),
                    Side::Starboard => (&pending, ping),
                };
                self.write_sonar(pending_t, Some(port), Some(starboard))
            }
            Some((pending_t, pending)) => {
                self.write_single(pending_t, &pending)?;
                self.pending_ping = Some((t_s, ping.clone()));
                Ok(())
            }
            None => {
                self.pending_ping = Some((t_s, ping.clone()));
                Ok(())
            }
        }
    }

    fn write_single(&mut self, t_s: f64, ping: &SonarPing) -> Result<(), LogbookError> {
        match ping.side {
            Side::Port => self.write_sonar(t_s, Some(ping), None),
            Side::Starboard => self.write_sonar(t_s, None, Some(ping)),
        }
    }

    fn write_sonar(
        &mut self,
        t_s: f64,
        port: Option<&SonarPing>,
        starboard: Option<&SonarPing>,
    ) -> Result<(), LogbookError> {
        let data = sidescan::sonar_data(port, starboard)?;
        self.write(t_s, data)?;
        self.counts.sonar_pings += 1;
        Ok(())
    }

    /// Write what is still buffered, end the gzip stream and return the inner writer.
    pub fn finish(mut self) -> Result<W, LogbookError> {
        if let Some((t_s, ping)) = self.pending_ping.take() {
            self.write_single(t_s, &ping)?;
        }
        let mut inner = self.writer.finish_gz()?;
        inner
            .flush()
            .map_err(|source| LogbookError::Lsf(LsfError::Io { offset: 0, source }))?;
        Ok(inner)
    }
}

/// EstimatedState as Neptus wants it: absolute lat/lon, x = y = z = 0, the real depth (imc.md).
pub fn estimated_state(frame: &LocalFrame, pose: &PoseEstimate) -> EstimatedState {
    let (lat, lon) = frame.to_geo(pose.north_m, pose.east_m);
    let (sin_h, cos_h) = pose.heading_rad.sin_cos();
    // Ground velocity from the body velocity, ignoring roll and pitch (small for an AUV).
    let vx = pose.u_mps * cos_h - pose.v_mps * sin_h;
    let vy = pose.u_mps * sin_h + pose.v_mps * cos_h;
    EstimatedState {
        lat: lat.to_radians(),
        lon: lon.to_radians(),
        height: 0.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
        phi: pose.roll_rad as f32,
        theta: pose.pitch_rad as f32,
        psi: wrap_angle(pose.heading_rad) as f32,
        u: pose.u_mps as f32,
        v: pose.v_mps as f32,
        w: pose.w_mps as f32,
        vx: vx as f32,
        vy: vy as f32,
        vz: pose.w_mps as f32,
        p: 0.0,
        q: 0.0,
        r: pose.yaw_rate_radps as f32,
        depth: pose.depth_m as f32,
        // IMC: a negative altitude means "unknown".
        alt: pose.altitude_m.map_or(-1.0, |a| a as f32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imc::{LsfReader, Message, PlanState};
    use protocol::{MissionState, PlanPoint};

    fn frame() -> LocalFrame {
        LocalFrame::new(58.25, 11.45)
    }

    fn status(state: MissionState, progress: f64) -> MissionStatus {
        MissionStatus {
            vehicle_id: "sim-1".into(),
            time_unix_s: 0.0,
            plan_id: Some("survey".into()),
            revision: 1,
            hash: None,
            state,
            progress,
            current: Some(PlanPoint::Waypoint {
                leg: 1,
                along_m: 3.0,
            }),
            paused_at: None,
        }
    }

    fn read_back(bytes: &[u8]) -> Vec<Packet> {
        LsfReader::gz(bytes)
            .collect::<Result<Vec<_>, _>>()
            .expect("the log reads back")
    }

    #[test]
    fn estimated_state_is_absolute_with_zero_offsets_and_real_depth() {
        let pose = PoseEstimate {
            north_m: 100.0,
            east_m: -50.0,
            depth_m: 2.5,
            heading_rad: std::f64::consts::FRAC_PI_2,
            u_mps: 1.2,
            altitude_m: None,
            ..PoseEstimate::default()
        };
        let s = estimated_state(&frame(), &pose);
        let (lat, lon) = frame().to_geo(100.0, -50.0);
        assert!((s.lat - lat.to_radians()).abs() < 1e-12);
        assert!((s.lon - lon.to_radians()).abs() < 1e-12);
        assert_eq!((s.x, s.y, s.z), (0.0, 0.0, 0.0));
        assert_eq!(s.depth, 2.5);
        assert_eq!(s.alt, -1.0, "unknown altitude is negative");
        assert!(
            s.vx.abs() < 1e-6 && (s.vy - 1.2).abs() < 1e-6,
            "heading east moves east"
        );
    }

    #[test]
    fn plan_state_is_logged_on_change_and_every_second_only() {
        let mut log =
            MissionLog::start(Vec::new(), LogConfig::new("sim-1", frame(), 1.7e9)).unwrap();
        for i in 0..50 {
            let t = f64::from(i) * 0.1;
            let state = if i < 20 {
                MissionState::Running
            } else {
                MissionState::Completed
            };
            log.log_mission(t, &status(state, 0.5)).unwrap();
        }
        // Running at 0, 1, 2 s (period), Completed at 2.0 s (change), then 3.0, 4.0 s.
        assert_eq!(log.counts().plan_states, 5);
        let bytes = log.finish().unwrap();
        let states: Vec<PlanControlState> = read_back(&bytes)
            .into_iter()
            .filter_map(|p| match p.message {
                Message::PlanControlState(s) => Some(s),
                _ => None,
            })
            .collect();
        assert_eq!(states[0].state, PlanState::EXECUTING);
        assert_eq!(states[0].man_id, "wp-1");
        assert_eq!(states[0].plan_progress, 50.0);
        let last = states.last().unwrap();
        assert_eq!(
            (last.state, last.last_outcome),
            (PlanState::READY, PlanOutcome::SUCCESS)
        );
    }

    #[test]
    fn log_starts_with_logging_control_and_pairs_pings_by_time() {
        let mut log =
            MissionLog::start(Vec::new(), LogConfig::new("sim-1", frame(), 1.7e9)).unwrap();
        let port = SonarPing {
            side: Side::Port,
            range_m: 30.0,
            samples: vec![0.5; 10],
        };
        let starboard = SonarPing {
            side: Side::Starboard,
            range_m: 30.0,
            samples: vec![0.5; 10],
        };
        log.log_sonar(0.0, &port).unwrap();
        log.log_sonar(0.0, &starboard).unwrap();
        log.log_sonar(0.2, &port).unwrap(); // partner never comes
        log.log_sonar(0.4, &starboard).unwrap();
        log.log_pose(0.0, &PoseEstimate::default()).unwrap();
        log.log_pose(0.05, &PoseEstimate::default()).unwrap(); // too soon: skipped
        log.log_event(
            0.5,
            &VehicleEvent {
                vehicle_id: "sim-1".into(),
                time_unix_s: 0.0,
                severity: Severity::Critical,
                category: "emergency".into(),
                text: "leak".into(),
            },
        )
        .unwrap();
        let bytes = log.finish().unwrap();
        let packets = read_back(&bytes);
        assert!(matches!(packets[0].message, Message::LoggingControl(_)));
        assert!(matches!(packets[1].message, Message::Announce(_)));
        let pings: Vec<&imc::SonarData> = packets
            .iter()
            .filter_map(|p| match &p.message {
                Message::SonarData(d) => Some(d),
                _ => None,
            })
            .collect();
        assert_eq!(pings.len(), 3, "one joined ping and two lone sides");
        assert!(pings.iter().all(|d| d.data.len() == 20));
        assert_eq!(
            pings[1].data[10..],
            [0; 10],
            "the lone port ping has a zero starboard"
        );
        let states = packets
            .iter()
            .filter(|p| matches!(p.message, Message::EstimatedState(_)))
            .count();
        assert_eq!(states, 1);
        assert!(packets
            .iter()
            .all(|p| p.header.src == kelpie_imc::address::preferred_address("sim-1")));
        let entry = packets
            .iter()
            .find_map(|p| match &p.message {
                Message::LogBookEntry(e) => Some(e),
                _ => None,
            })
            .unwrap();
        assert_eq!(
            (entry.r#type, entry.text.as_str()),
            (LogBookType::CRITICAL, "leak")
        );
    }
}
