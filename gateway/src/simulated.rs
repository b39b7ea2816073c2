//! `--sim N`: simulated vehicles started beside the gateway, each with its own Zenoh session to
//! the router and its own fleet certificate, exactly as separate `vehicle-agent run` processes
//! would connect. Each is the full stack (`SimulatedVehicle`) of the chosen scenario, started
//! 10 m east of the one before.

use anyhow::{anyhow, Context};
use tokio::sync::watch;
use tokio::task::JoinHandle;
use vehicle_agent::link::{Credentials, TimeScale};

use crate::pki::{issue_sim_vehicle, GatewayPki};
use vehicle_agent::simulated::Scenario;

/// Distance between the start points of consecutive simulated vehicles, m (east), so that they
/// neither start on one spot nor collide while they wait at the surface.
pub const START_SPACING_E_M: f64 = 10.0;

/// What the `--sim` vehicles fly.
#[derive(Debug, Clone)]
pub struct SimOptions {
    /// Built-in scenario name or scenario TOML file (`--sim-scenario`).
    pub scenario: String,
    /// How much faster than the wall clock their clocks run (`--sim-time-scale`).
    pub time_scale: TimeScale,
}

/// Id of the `index`-th simulated vehicle (1-based).
pub fn vehicle_id(index: usize) -> String {
    format!("sim-{index}")
}

/// The scenario of the `index`-th vehicle (1-based): `base` with the start moved
/// `(index - 1) * START_SPACING_E_M` east, in one sea: the farm's waves and kelp are drawn from
/// the scenario's `farm.seed`, else 1, whatever the vehicle's seed (which draws its sensors' noise).
pub fn scenario_for(base: &Scenario, index: usize) -> Scenario {
    let mut scenario = base.clone();
    scenario.vehicle.start_e_m += index.saturating_sub(1) as f64 * START_SPACING_E_M;
    scenario.farm.seed = Some(base.farm.seed.unwrap_or(SHARED_FARM_SEED));
    scenario
}

/// The farm seed of the gateway's simulated vehicles when the scenario names none.
pub const SHARED_FARM_SEED: u64 = 1;

/// Certificates for `count` simulated vehicles `sim-1` .. `sim-N`, issued by the gateway's CA.
pub fn issue_credentials(pki: &GatewayPki, count: usize) -> anyhow::Result<Vec<Credentials>> {
    (1..=count)
        .map(|index| {
            let files = issue_sim_vehicle(pki, &vehicle_id(index))?;
            Ok(Credentials {
                ca_cert: files.ca_cert,
                cert: files.cert,
                key: files.key,
            })
        })
        .collect()
}

/// Start one simulated vehicle for each of `credentials` (`sim-1` .. `sim-N` in order) connected
/// to `endpoint`, vehicle `k` with hardware seed `k`. Fails before connecting anything when the
/// scenario is unknown.
pub async fn start(
    credentials: &[Credentials],
    endpoint: &str,
    options: &SimOptions,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<Vec<JoinHandle<()>>> {
    let base = Scenario::load(&options.scenario)
        .map_err(|e| anyhow!("--sim-scenario {}: {e}", options.scenario))?;
    let mut handles = Vec::with_capacity(credentials.len());
    for (k, creds) in credentials.iter().enumerate() {
        let index = k + 1;
        let id = vehicle_id(index);
        let session = vehicle_agent::link::open_client(endpoint, creds)
            .await
            .with_context(|| format!("vehicle {id}"))?;
        let scenario = scenario_for(&base, index);
        let onboard = Box::new(vehicle_agent::link::simulated_vehicle(
            &id,
            &scenario,
            index as u64,
        ));
        let stop = stop.clone();
        let time_scale = options.time_scale;
        handles.push(tokio::spawn(async move {
            if let Err(e) =
                vehicle_agent::link::serve(&session, &id, onboard, time_scale, stop).await
            {
                tracing::error!(vehicle = %id, "simulated vehicle stopped: {e:#}");
            }
            let _ = session.close().await;
        }));
    }
    Ok(handles)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle_agent::onboard::Onboard;

    #[test]
    fn simulated_vehicles_start_ten_metres_apart_along_east() {
        let base = Scenario::builtin("kristineberg").expect("built-in");
        let starts: Vec<(f64, f64)> = (1..=3)
            .map(|k| {
                let s = scenario_for(&base, k);
                (s.vehicle.start_n_m, s.vehicle.start_e_m)
            })
            .collect();
        assert_eq!(starts[0], (base.vehicle.start_n_m, base.vehicle.start_e_m));
        for pair in starts.windows(2) {
            assert_eq!(pair[1].0, pair[0].0);
            assert!((pair[1].1 - pair[0].1 - START_SPACING_E_M).abs() < 1e-9);
        }
        // The farm, prior and origin are the scenario's, in one sea: the same farm seed.
        let third = scenario_for(&base, 3);
        let mut laid = base.farm.clone();
        laid.seed = Some(SHARED_FARM_SEED);
        assert_eq!(third.farm, laid);
        assert_eq!(third.farm.seed, scenario_for(&base, 1).farm.seed);
        assert_eq!(third.origin, base.origin);
        assert_eq!(third.prior, base.prior);
    }

    #[test]
    fn simulated_vehicles_report_apart_once_their_navigation_has_a_fix() {
        let base = Scenario::builtin("kristineberg").expect("built-in");
        let east: Vec<f64> = (1..=2)
            .map(|k| {
                let mut v = vehicle_agent::link::simulated_vehicle(
                    &vehicle_id(k),
                    &scenario_for(&base, k),
                    k as u64,
                );
                v.advance_to(30.0);
                v.telemetry().east_m
            })
            .collect();
        let apart = east[1] - east[0];
        assert!(
            (apart - START_SPACING_E_M).abs() < 5.0,
            "believed {apart:.1} m apart"
        );
    }

    #[tokio::test]
    async fn an_unknown_sim_scenario_is_refused_naming_the_flag() {
        let (_tx, rx) = watch::channel(false);
        let options = SimOptions {
            scenario: "atlantis".into(),
            time_scale: TimeScale::REAL_TIME,
        };
        let creds = Credentials {
            ca_cert: "ca.pem".into(),
            cert: "vehicle.pem".into(),
            key: "vehicle.key".into(),
        };
        let err = start(&[creds], "tls/127.0.0.1:9", &options, rx)
            .await
            .expect_err("unknown scenario");
        assert!(err.to_string().contains("--sim-scenario atlantis"), "{err}");
    }
}
