//! Scenario files: the true farm, the operator's (wrong) prior, the sea, the vehicle's start, the
//! sonar's settings and the faults to inject, read from TOML with a documented default for every key.
//!
//! Loading never panics: a bad file gives a [`ScenarioError`] naming the key and the problem.

use std::fmt;
use std::path::Path;

use hardware::GnssReceiver;

use serde::{Deserialize, Serialize};

use hardware::SensorKind;
use protocol::geo::LocalFrame;
use protocol::FarmPrior;

/// Built-in scenarios, embedded at compile time: (name, TOML text).
const BUILTINS: [(&str, &str); 3] = [
    (
        "kristineberg",
        include_str!("../scenarios/kristineberg.toml"),
    ),
    ("small-farm", include_str!("../scenarios/small-farm.toml")),
    ("commercial", include_str!("../scenarios/commercial.toml")),
];

/// Highest physically possible ping rate for a range: sound at ~1500 m/s must go out and back
/// (performance.md: at most c/(2R), about 750/R Hz).
pub const SOUND_SPEED_MPS: f64 = 1500.0;

/// Why a scenario could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}: {problem}")]
    Io { path: String, problem: String },
    /// The text is not valid TOML.
    #[error("scenario is not valid TOML (line {line}): {problem}")]
    Syntax { line: usize, problem: String },
    /// A key has the wrong type or an impossible value.
    #[error("{key}: {problem}")]
    Key { key: String, problem: String },
    /// Neither a built-in name nor a file.
    #[error("no built-in scenario or file named {0:?} (built-ins: kristineberg, small-farm, commercial)")]
    Unknown(String),
}

impl ScenarioError {
    fn key(key: impl Into<String>, problem: impl Into<String>) -> Self {
        ScenarioError::Key {
            key: key.into(),
            problem: problem.into(),
        }
    }
}

/// A whole simulated situation. Every key has a default; unknown keys are ignored (newer files may
/// carry more).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Scenario {
    pub name: String,
    /// The evaluation harness stops a run after this much simulated time.
    pub duration_limit_s: f64,
    pub origin: Origin,
    pub farm: FarmSpec,
    pub prior: PriorSpec,
    pub environment: EnvironmentSpec,
    pub vehicle: VehicleStart,
    pub sonar: SonarSpec,
    pub faults: Vec<FaultSpec>,
}

/// WGS-84 origin of the local frame, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Origin {
    pub lat: f64,
    pub lon: f64,
}

/// The true farm. N/E in metres from the origin; heading clockwise from north.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FarmSpec {
    pub lines: usize,
    pub line_length_m: f64,
    /// Distance between neighbouring lines, perpendicular to them.
    pub spacing_m: f64,
    /// Direction from each line's first buoy to its last.
    pub heading_deg: f64,
    pub center_n_m: f64,
    pub center_e_m: f64,
    pub rope_depth_m: f64,
    /// Buoys evenly spaced along each line, both ends included.
    pub buoys_per_line: usize,
    /// Peak sideways bow of each rope at its middle (sign alternates from line to line).
    pub bow_m: f64,
    /// Amplitude of the rope's along-line waviness (a few random wavelengths of 4-15 m).
    pub waviness_m: f64,
    /// How far the kelp hangs below the rope.
    pub kelp_length_m: f64,
    /// Mean kelp cover along the rope, 0 (bare) to 1 (dense).
    pub kelp_density: f64,
    /// Diameter of the surface buoys.
    pub buoy_diameter_m: f64,
    /// Buoys that have moved from where the farm was laid (a later visit: storms and boats drag
    /// them), each dragging its rope with it. With `prior.missing_buoys` for buoys lost since,
    /// this makes a second visit's farm.
    pub moved_buoys: Vec<MovedBuoy>,
    /// The seed of the ropes' waviness and the kelp patches; absent, the run's seed. Vehicles
    /// that share a sea (the gateway's `--sim N`) share this.
    pub seed: Option<u64>,
}

/// A buoy moved from its laid position (index as in `prior.missing_buoys`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct MovedBuoy {
    pub buoy: usize,
    pub north_m: f64,
    pub east_m: f64,
}

/// How the operator's belief of the farm differs from the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PriorSpec {
    /// The prior's farm centre minus the true centre.
    pub offset_n_m: f64,
    pub offset_e_m: f64,
    /// The prior's heading minus the true heading.
    pub heading_error_deg: f64,
    /// Buoys the operator believes in but that are not in the water (index = line x buoys_per_line
    /// + position along the line).
    pub missing_buoys: Vec<usize>,
}

/// Seabed and water.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EnvironmentSpec {
    /// Water depth at the farm centre.
    pub seabed_depth_m: f64,
    /// Seabed slope; 0 is flat.
    pub seabed_slope_deg: f64,
    /// Direction in which the seabed gets deeper, clockwise from north.
    pub seabed_downhill_deg: f64,
    /// Constant part of the current.
    pub current_n_mps: f64,
    pub current_e_mps: f64,
    /// Amplitude of the slow variation of the current (each component).
    pub current_variation_mps: f64,
    /// Period of the slow variation.
    pub current_period_s: f64,
}

/// Where and how the vehicle starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VehicleStart {
    pub start_n_m: f64,
    pub start_e_m: f64,
    pub start_depth_m: f64,
    pub start_heading_deg: f64,
    /// Battery charge at the start, 0-1.
    pub battery_fraction: f64,
    /// The GNSS receiver it carries (`standalone` or `rtk`).
    pub gnss: GnssReceiver,
}

/// Sidescan settings (both sides alike).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SonarSpec {
    pub samples: usize,
    /// Slant range covered by the samples.
    pub range_m: f64,
    pub rate_hz: f64,
    /// The intensity model: `ideal` (clean, high-contrast returns) or `calibrated` (SAM's real
    /// pings over the algae farm, see `sim::sonar::calibrated`).
    pub model: SonarModel,
}

/// Which intensity model the sidescan synthesizes its pings with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SonarModel {
    /// Ropes four or more times the background, Rayleigh speckle, a seabed out to full range.
    #[default]
    Ideal,
    /// Calibrated to SAM's recording over the algae farm (testdata/sidescan/sam-algae-farm).
    Calibrated,
}

impl std::str::FromStr for SonarModel {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        match text {
            "ideal" => Ok(SonarModel::Ideal),
            "calibrated" => Ok(SonarModel::Calibrated),
            other => Err(format!(
                "unknown sonar model {other:?}; expected ideal or calibrated"
            )),
        }
    }
}

impl fmt::Display for SonarModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SonarModel::Ideal => "ideal",
            SonarModel::Calibrated => "calibrated",
        })
    }
}

/// One fault to inject.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FaultSpec {
    pub at_s: f64,
    pub kind: FaultKind,
    /// How long it lasts; 0 = for good.
    pub duration_s: f64,
    /// Target buoy for `buoy_missing` / `buoy_drifted` (index as in `prior.missing_buoys`).
    pub buoy: usize,
    /// Target line for `rope_broken`.
    pub line: usize,
    /// Where along the line the rope breaks, 0-1.
    pub at_fraction: f64,
    /// Fraction of thrust lost for `thruster_degraded`, 0-1.
    pub severity: f64,
    /// Displacement of a drifted buoy.
    pub drift_n_m: f64,
    pub drift_e_m: f64,
}

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum FaultKind {
    /// Water ingress: the leak sensor reads true.
    Leak,
    /// The sensor delivers nothing.
    Dropout(SensorKind),
    /// The sensor repeats its last reading.
    Stuck(SensorKind),
    /// The propellers give only `1 - severity` of their thrust.
    ThrusterDegraded,
    /// The link to the shore is down.
    CommsLoss,
    /// A buoy disappears (it sank or was cut loose).
    BuoyMissing,
    /// A buoy moves by (drift_n_m, drift_e_m), dragging the rope with it.
    BuoyDrifted,
    /// A rope parts at `at_fraction`; its loose ends sink.
    RopeBroken,
    /// The vehicle is caught (a rope round its propeller guard): held where it is
    /// horizontally, free to float up.
    Entangled,
}

/// Sensor names as they appear in fault kinds (`dvl_dropout`, `depth_stuck`, ...).
const SENSOR_NAMES: [(&str, SensorKind); 9] = [
    ("imu", SensorKind::Imu),
    ("compass", SensorKind::Compass),
    ("dvl", SensorKind::Dvl),
    ("depth", SensorKind::Depth),
    ("altimeter", SensorKind::Altimeter),
    ("gps", SensorKind::Gps),
    ("leak", SensorKind::Leak),
    ("battery", SensorKind::Battery),
    ("sonar", SensorKind::Sonar),
];

fn sensor_name(kind: SensorKind) -> &'static str {
    SENSOR_NAMES
        .iter()
        .find(|(_, k)| *k == kind)
        .map(|(n, _)| *n)
        .unwrap_or("unknown")
}

impl TryFrom<String> for FaultKind {
    type Error = String;
    fn try_from(text: String) -> Result<Self, String> {
        let kind = match text.as_str() {
            "leak" => Some(FaultKind::Leak),
            "thruster_degraded" => Some(FaultKind::ThrusterDegraded),
            "comms_loss" => Some(FaultKind::CommsLoss),
            "buoy_missing" => Some(FaultKind::BuoyMissing),
            "buoy_drifted" => Some(FaultKind::BuoyDrifted),
            "rope_broken" => Some(FaultKind::RopeBroken),
            "entangled" => Some(FaultKind::Entangled),
            other => {
                let find = |suffix: &str| {
                    other
                        .strip_suffix(suffix)
                        .and_then(|name| SENSOR_NAMES.iter().find(|(n, _)| *n == name))
                        .map(|(_, k)| *k)
                };
                find("_dropout")
                    .map(FaultKind::Dropout)
                    .or_else(|| find("_stuck").map(FaultKind::Stuck))
            }
        };
        kind.ok_or_else(|| {
            format!(
                "unknown fault kind {text:?}; expected leak, thruster_degraded, comms_loss, buoy_missing, \
                 buoy_drifted, rope_broken, entangled or <sensor>_dropout / <sensor>_stuck with sensor one of \
                 imu, compass, dvl, depth, altimeter, gps, leak, battery, sonar"
            )
        })
    }
}

impl From<FaultKind> for String {
    fn from(kind: FaultKind) -> String {
        kind.to_string()
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FaultKind::Leak => write!(f, "leak"),
            FaultKind::Dropout(s) => write!(f, "{}_dropout", sensor_name(*s)),
            FaultKind::Stuck(s) => write!(f, "{}_stuck", sensor_name(*s)),
            FaultKind::ThrusterDegraded => write!(f, "thruster_degraded"),
            FaultKind::CommsLoss => write!(f, "comms_loss"),
            FaultKind::BuoyMissing => write!(f, "buoy_missing"),
            FaultKind::BuoyDrifted => write!(f, "buoy_drifted"),
            FaultKind::RopeBroken => write!(f, "rope_broken"),
            FaultKind::Entangled => write!(f, "entangled"),
        }
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "unnamed".into(),
            duration_limit_s: 3600.0,
            origin: Origin::default(),
            farm: FarmSpec::default(),
            prior: PriorSpec::default(),
            environment: EnvironmentSpec::default(),
            vehicle: VehicleStart::default(),
            sonar: SonarSpec::default(),
            faults: Vec::new(),
        }
    }
}

impl Default for Origin {
    /// The Kristineberg test site (sam-system.md).
    fn default() -> Self {
        Origin {
            lat: 58.249721,
            lon: 11.44624,
        }
    }
}

impl Default for FarmSpec {
    fn default() -> Self {
        FarmSpec {
            lines: 2,
            line_length_m: 28.0,
            spacing_m: 10.0,
            heading_deg: 6.0,
            center_n_m: 120.0,
            center_e_m: 253.0,
            rope_depth_m: 2.0,
            buoys_per_line: 3,
            bow_m: 0.5,
            waviness_m: 0.15,
            // Kelp hangs from about the rope down to ~6 m (smarc_stonefish_sims small farm).
            kelp_length_m: 4.0,
            kelp_density: 0.7,
            buoy_diameter_m: 0.76,
            moved_buoys: Vec::new(),
            seed: None,
        }
    }
}

impl Default for PriorSpec {
    fn default() -> Self {
        PriorSpec {
            offset_n_m: 0.0,
            offset_e_m: 0.0,
            heading_error_deg: 0.0,
            missing_buoys: Vec::new(),
        }
    }
}

impl Default for EnvironmentSpec {
    fn default() -> Self {
        EnvironmentSpec {
            seabed_depth_m: 15.0,
            seabed_slope_deg: 0.0,
            seabed_downhill_deg: 0.0,
            current_n_mps: 0.0,
            current_e_mps: 0.0,
            current_variation_mps: 0.0,
            current_period_s: 600.0,
        }
    }
}

impl Default for VehicleStart {
    fn default() -> Self {
        VehicleStart {
            start_n_m: 100.0,
            start_e_m: 250.0,
            start_depth_m: 0.0,
            start_heading_deg: 0.0,
            battery_fraction: 1.0,
            gnss: GnssReceiver::Standalone,
        }
    }
}

impl Default for SonarSpec {
    /// SAM's DeepVision-like default: 1000 samples over 40 m at 10 Hz.
    fn default() -> Self {
        SonarSpec {
            samples: 1000,
            range_m: 40.0,
            rate_hz: 10.0,
            model: SonarModel::Ideal,
        }
    }
}

impl Default for FaultSpec {
    fn default() -> Self {
        FaultSpec {
            at_s: 0.0,
            kind: FaultKind::Leak,
            duration_s: 0.0,
            buoy: 0,
            line: 0,
            at_fraction: 0.5,
            severity: 0.5,
            drift_n_m: 0.0,
            drift_e_m: 0.0,
        }
    }
}

impl FaultSpec {
    /// Whether the fault is in force at time `t_s`.
    pub fn active_at(&self, t_s: f64) -> bool {
        t_s >= self.at_s && (self.duration_s <= 0.0 || t_s < self.at_s + self.duration_s)
    }
}

impl Scenario {
    /// A built-in scenario by name (`kristineberg`, `small-farm`, `commercial`).
    pub fn builtin(name: &str) -> Option<Scenario> {
        BUILTINS
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(_, text)| Scenario::from_toml_str(text).ok())
    }

    /// Names of the built-in scenarios.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTINS.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in by name, else a TOML file at that path.
    pub fn load(name_or_path: &str) -> Result<Scenario, ScenarioError> {
        if let Some(s) = Scenario::builtin(name_or_path) {
            return Ok(s);
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(ScenarioError::Unknown(name_or_path.to_string()));
        }
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: name_or_path.to_string(),
            problem: e.to_string(),
        })?;
        Scenario::from_toml_str(&text)
    }

    /// Parse and validate TOML text.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        let line_of = |span: Option<std::ops::Range<usize>>| {
            span.map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
                .unwrap_or(0)
        };
        let de = toml::de::Deserializer::parse(text).map_err(|e| ScenarioError::Syntax {
            line: line_of(e.span()),
            problem: e.message().to_string(),
        })?;
        let scenario: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let inner = e.into_inner();
            if key.is_empty() || key == "." {
                ScenarioError::Syntax {
                    line: line_of(inner.span()),
                    problem: inner.message().to_string(),
                }
            } else {
                ScenarioError::key(key, inner.message().to_string())
            }
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Check every value is physically possible; the error names the first bad key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::key(key, "must be a finite number"))
            }
        };
        let positive = |key: &str, v: f64| {
            finite(key, v)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::key(key, "must be > 0"))
            }
        };
        let non_negative = |key: &str, v: f64| {
            finite(key, v)?;
            if v >= 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::key(key, "must be >= 0"))
            }
        };
        let fraction = |key: &str, v: f64| {
            finite(key, v)?;
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(ScenarioError::key(key, "must be within 0-1"))
            }
        };
        positive("duration_limit_s", self.duration_limit_s)?;
        finite("origin.lat", self.origin.lat)?;
        finite("origin.lon", self.origin.lon)?;
        if self.origin.lat.abs() > 89.0 {
            return Err(ScenarioError::key(
                "origin.lat",
                "must be within -89..89 degrees",
            ));
        }
        if self.origin.lon.abs() > 180.0 {
            return Err(ScenarioError::key(
                "origin.lon",
                "must be within -180..180 degrees",
            ));
        }
        let f = &self.farm;
        if f.lines == 0 {
            return Err(ScenarioError::key("farm.lines", "must be >= 1"));
        }
        if f.lines > 1000 {
            return Err(ScenarioError::key("farm.lines", "must be <= 1000"));
        }
        positive("farm.line_length_m", f.line_length_m)?;
        if f.line_length_m > 10_000.0 {
            return Err(ScenarioError::key("farm.line_length_m", "must be <= 10000"));
        }
        positive("farm.spacing_m", f.spacing_m)?;
        finite("farm.heading_deg", f.heading_deg)?;
        finite("farm.center_n_m", f.center_n_m)?;
        finite("farm.center_e_m", f.center_e_m)?;
        non_negative("farm.rope_depth_m", f.rope_depth_m)?;
        if f.buoys_per_line < 2 {
            return Err(ScenarioError::key(
                "farm.buoys_per_line",
                "must be >= 2 (one at each end)",
            ));
        }
        if f.buoys_per_line > 10_000 {
            return Err(ScenarioError::key(
                "farm.buoys_per_line",
                "must be <= 10000",
            ));
        }
        non_negative("farm.bow_m", f.bow_m)?;
        non_negative("farm.waviness_m", f.waviness_m)?;
        non_negative("farm.kelp_length_m", f.kelp_length_m)?;
        fraction("farm.kelp_density", f.kelp_density)?;
        positive("farm.buoy_diameter_m", f.buoy_diameter_m)?;
        let p = &self.prior;
        finite("prior.offset_n_m", p.offset_n_m)?;
        finite("prior.offset_e_m", p.offset_e_m)?;
        finite("prior.heading_error_deg", p.heading_error_deg)?;
        let buoy_count = f.lines * f.buoys_per_line;
        if let Some(b) = p.missing_buoys.iter().find(|&&b| b >= buoy_count) {
            return Err(ScenarioError::key(
                "prior.missing_buoys",
                format!("buoy {b} does not exist (farm has {buoy_count})"),
            ));
        }
        for (k, m) in f.moved_buoys.iter().enumerate() {
            if m.buoy >= buoy_count {
                return Err(ScenarioError::key(
                    format!("farm.moved_buoys[{k}].buoy"),
                    format!("buoy {} does not exist (farm has {buoy_count})", m.buoy),
                ));
            }
            finite(&format!("farm.moved_buoys[{k}].north_m"), m.north_m)?;
            finite(&format!("farm.moved_buoys[{k}].east_m"), m.east_m)?;
        }
        let e = &self.environment;
        positive("environment.seabed_depth_m", e.seabed_depth_m)?;
        if e.seabed_depth_m <= f.rope_depth_m {
            return Err(ScenarioError::key(
                "environment.seabed_depth_m",
                "must be deeper than farm.rope_depth_m",
            ));
        }
        non_negative("environment.seabed_slope_deg", e.seabed_slope_deg)?;
        if e.seabed_slope_deg >= 45.0 {
            return Err(ScenarioError::key(
                "environment.seabed_slope_deg",
                "must be < 45",
            ));
        }
        finite("environment.seabed_downhill_deg", e.seabed_downhill_deg)?;
        finite("environment.current_n_mps", e.current_n_mps)?;
        finite("environment.current_e_mps", e.current_e_mps)?;
        if e.current_n_mps.hypot(e.current_e_mps) > 3.0 {
            return Err(ScenarioError::key(
                "environment.current_n_mps",
                "current faster than 3 m/s",
            ));
        }
        non_negative("environment.current_variation_mps", e.current_variation_mps)?;
        positive("environment.current_period_s", e.current_period_s)?;
        let v = &self.vehicle;
        finite("vehicle.start_n_m", v.start_n_m)?;
        finite("vehicle.start_e_m", v.start_e_m)?;
        non_negative("vehicle.start_depth_m", v.start_depth_m)?;
        if v.start_depth_m >= e.seabed_depth_m {
            return Err(ScenarioError::key(
                "vehicle.start_depth_m",
                "must be shallower than environment.seabed_depth_m",
            ));
        }
        finite("vehicle.start_heading_deg", v.start_heading_deg)?;
        fraction("vehicle.battery_fraction", v.battery_fraction)?;
        let s = &self.sonar;
        if !(10..=100_000).contains(&s.samples) {
            return Err(ScenarioError::key(
                "sonar.samples",
                "must be within 10-100000",
            ));
        }
        positive("sonar.range_m", s.range_m)?;
        if s.range_m > 300.0 {
            return Err(ScenarioError::key("sonar.range_m", "must be <= 300"));
        }
        positive("sonar.rate_hz", s.rate_hz)?;
        let max_rate_hz = SOUND_SPEED_MPS / (2.0 * s.range_m);
        if s.rate_hz > max_rate_hz {
            return Err(ScenarioError::key(
                "sonar.rate_hz",
                format!(
                    "must be <= {max_rate_hz:.1} Hz at {} m range (sound must return)",
                    s.range_m
                ),
            ));
        }
        for (i, fault) in self.faults.iter().enumerate() {
            let k = |name: &str| format!("faults[{i}].{name}");
            non_negative(&k("at_s"), fault.at_s)?;
            non_negative(&k("duration_s"), fault.duration_s)?;
            fraction(&k("at_fraction"), fault.at_fraction)?;
            fraction(&k("severity"), fault.severity)?;
            finite(&k("drift_n_m"), fault.drift_n_m)?;
            finite(&k("drift_e_m"), fault.drift_e_m)?;
            if matches!(fault.kind, FaultKind::BuoyMissing | FaultKind::BuoyDrifted)
                && fault.buoy >= buoy_count
            {
                return Err(ScenarioError::key(
                    k("buoy"),
                    format!("buoy {} does not exist (farm has {buoy_count})", fault.buoy),
                ));
            }
            if fault.kind == FaultKind::RopeBroken && fault.line >= f.lines {
                return Err(ScenarioError::key(
                    k("line"),
                    format!("line {} does not exist (farm has {})", fault.line, f.lines),
                ));
            }
        }
        Ok(())
    }

    /// The local frame of the scenario's origin.
    pub fn frame(&self) -> LocalFrame {
        LocalFrame::new(self.origin.lat, self.origin.lon)
    }

    /// The operator's belief of the farm: the truth shifted by the prior's offset and turned by its
    /// heading error. (Missing buoys are believed in: the prior still says `buoys_per_line`.)
    pub fn operator_prior(&self) -> FarmPrior {
        let (lat, lon) = self.frame().to_geo(
            self.farm.center_n_m + self.prior.offset_n_m,
            self.farm.center_e_m + self.prior.offset_e_m,
        );
        FarmPrior {
            center_lat: lat,
            center_lon: lon,
            heading_deg: (self.farm.heading_deg + self.prior.heading_error_deg).rem_euclid(360.0),
            lines: self.farm.lines,
            line_length_m: self.farm.line_length_m,
            spacing_m: self.farm.spacing_m,
            buoys_per_line: self.farm.buoys_per_line,
            rope_depth_m: self.farm.rope_depth_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_validates() {
        for name in Scenario::builtin_names() {
            let text = BUILTINS
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, t)| *t)
                .unwrap();
            let s = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(s.name, name);
        }
        assert!(Scenario::builtin("atlantis").is_none());
    }

    #[test]
    fn builtins_match_their_descriptions() {
        let k = Scenario::builtin("kristineberg").unwrap();
        assert_eq!(k.farm.lines, 2);
        assert!((k.farm.rope_depth_m - 2.0).abs() < 0.5);
        let s = Scenario::builtin("small-farm").unwrap();
        assert_eq!(
            (s.farm.lines, s.farm.line_length_m, s.farm.spacing_m),
            (2, 10.0, 10.0)
        );
        let c = Scenario::builtin("commercial").unwrap();
        assert_eq!(
            (c.farm.lines, c.farm.line_length_m, c.farm.spacing_m),
            (8, 200.0, 8.0)
        );
    }

    #[test]
    fn the_issue_example_file_loads() {
        let text = r#"
name = "example"
duration_limit_s = 3600
[origin]
lat = 58.249721
lon = 11.44624
[farm]
lines = 2
line_length_m = 28.0
spacing_m = 10.0
heading_deg = 6.0
center_n_m = 120.0
center_e_m = 253.0
rope_depth_m = 2.0
buoys_per_line = 3
bow_m = 0.5
[prior]
offset_n_m = 0.0
offset_e_m = 0.0
heading_error_deg = 0.0
[environment]
seabed_depth_m = 15.0
current_n_mps = 0.0
current_e_mps = 0.0
[vehicle]
start_n_m = 100.0
start_e_m = 250.0
[[faults]]
at_s = 120.0
kind = "leak"
duration_s = 0.0
[[faults]]
at_s = 10.0
kind = "dvl_dropout"
duration_s = 5.0
some_future_key = "ignored"
"#;
        let s = Scenario::from_toml_str(text).unwrap();
        assert_eq!(s.faults.len(), 2);
        assert_eq!(s.faults[1].kind, FaultKind::Dropout(SensorKind::Dvl));
        assert!(s.faults[1].active_at(12.0) && !s.faults[1].active_at(15.0));
        assert!(s.faults[0].active_at(1e9));
    }

    #[test]
    fn empty_file_gives_documented_defaults() {
        let s = Scenario::from_toml_str("").unwrap();
        assert_eq!(
            s.sonar,
            SonarSpec {
                samples: 1000,
                range_m: 40.0,
                rate_hz: 10.0,
                model: SonarModel::Ideal,
            }
        );
        assert_eq!(s.farm.lines, 2);
    }

    #[test]
    fn bad_value_names_the_key() {
        let err = Scenario::from_toml_str("[farm]\nspacing_m = -1.0\n").unwrap_err();
        assert_eq!(err.to_string(), "farm.spacing_m: must be > 0");
    }

    #[test]
    fn a_second_visit_moves_a_buoy_and_a_wrong_one_names_its_entry() {
        let s = Scenario::from_toml_str(
            "[farm]\nmoved_buoys = [{ buoy = 1, north_m = 3.0 }]\n[prior]\nmissing_buoys = [2]\n",
        )
        .unwrap();
        assert_eq!(
            s.farm.moved_buoys,
            vec![MovedBuoy {
                buoy: 1,
                north_m: 3.0,
                east_m: 0.0
            }]
        );
        let err = Scenario::from_toml_str(
            "[farm]\nmoved_buoys = [{ buoy = 1, north_m = 3.0 }, { buoy = 60 }]\n",
        )
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "farm.moved_buoys[1].buoy: buoy 60 does not exist (farm has 6)"
        );
    }

    #[test]
    fn wrong_type_names_the_key() {
        let err = Scenario::from_toml_str("[farm]\nspacing_m = \"ten\"\n").unwrap_err();
        match &err {
            ScenarioError::Key { key, .. } => assert_eq!(key, "farm.spacing_m"),
            other => panic!("{other:?}"),
        }
        let err = Scenario::from_toml_str("[[faults]]\nkind = \"lek\"\n").unwrap_err();
        assert!(
            err.to_string()
                .starts_with("faults[0].kind: unknown fault kind"),
            "{err}"
        );
    }

    #[test]
    fn the_vehicle_may_carry_an_rtk_receiver_and_a_wrong_class_names_the_key() {
        let s = Scenario::from_toml_str("[vehicle]\ngnss = \"rtk\"\n").unwrap();
        assert_eq!(s.vehicle.gnss, GnssReceiver::Rtk);
        assert_eq!(
            Scenario::default().vehicle.gnss,
            GnssReceiver::Standalone,
            "standalone unless told"
        );
        let err = Scenario::from_toml_str("[vehicle]\ngnss = \"dgps\"\n").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("gnss") && text.contains("dgps"), "{text}");
    }

    #[test]
    fn syntax_error_gives_the_line() {
        let err = Scenario::from_toml_str("name = \"x\"\n[farm\n").unwrap_err();
        assert!(
            matches!(err, ScenarioError::Syntax { line: 2, .. }),
            "{err:?}"
        );
    }

    #[test]
    fn the_sonar_model_is_ideal_unless_told_and_a_wrong_one_names_the_key() {
        let s = Scenario::from_toml_str("[sonar]\nmodel = \"calibrated\"\n").unwrap();
        assert_eq!(s.sonar.model, SonarModel::Calibrated);
        assert_eq!(Scenario::default().sonar.model, SonarModel::Ideal);
        let err = Scenario::from_toml_str("[sonar]\nmodel = \"real\"\n").unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("sonar.model:") && text.contains("real"),
            "{text}"
        );
        assert_eq!(
            "calibrated".parse::<SonarModel>(),
            Ok(SonarModel::Calibrated)
        );
        assert!("x"
            .parse::<SonarModel>()
            .unwrap_err()
            .contains("ideal or calibrated"));
    }

    #[test]
    fn sonar_rate_cannot_beat_the_speed_of_sound() {
        let err =
            Scenario::from_toml_str("[sonar]\nrange_m = 100.0\nrate_hz = 10.0\n").unwrap_err();
        assert!(err.to_string().starts_with("sonar.rate_hz:"), "{err}");
    }

    #[test]
    fn operator_prior_carries_the_offset_and_heading_error() {
        let mut s = Scenario::builtin("kristineberg").unwrap();
        s.prior.offset_n_m = 5.0;
        s.prior.heading_error_deg = -10.0;
        let prior = s.operator_prior();
        let (n, e) = s.frame().to_local(prior.center_lat, prior.center_lon);
        assert!((n - s.farm.center_n_m - 5.0).abs() < 1e-6 && (e - s.farm.center_e_m).abs() < 1e-6);
        assert!((prior.heading_deg - (s.farm.heading_deg - 10.0).rem_euclid(360.0)).abs() < 1e-9);
        assert_eq!(prior.buoys_per_line, s.farm.buoys_per_line);
    }

    #[test]
    fn fault_kinds_round_trip_through_text() {
        for text in [
            "leak",
            "gps_dropout",
            "depth_stuck",
            "rope_broken",
            "comms_loss",
            "sonar_stuck",
            "entangled",
        ] {
            let kind = FaultKind::try_from(text.to_string()).unwrap();
            assert_eq!(kind.to_string(), text);
        }
    }
}
