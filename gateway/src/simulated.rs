//! `--sim N`: simulated vehicles started beside the gateway, each with its own Zenoh session to
//! the router, exactly as separate `vehicle-agent run` processes would connect.

use anyhow::Context;
use tokio::sync::watch;
use tokio::task::JoinHandle;
use vehicle_agent::kinematic::KinematicVehicle;

/// Start `count` simulated vehicles named `sim-1` .. `sim-N` connected to `endpoint`.
pub async fn start(
    count: usize,
    endpoint: &str,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<Vec<JoinHandle<()>>> {
    let frame = vehicle_agent::origin_for_scenario("kristineberg")?;
    let mut handles = Vec::with_capacity(count);
    for index in 1..=count {
        let id = format!("sim-{index}");
        let session = vehicle_agent::link::open_client(endpoint)
            .await
            .with_context(|| format!("vehicle {id}"))?;
        let onboard = Box::new(KinematicVehicle::new(&id, frame, index as u64));
        let stop = stop.clone();
        handles.push(tokio::spawn(async move {
            if let Err(e) = vehicle_agent::link::serve(&session, &id, onboard, stop).await {
                tracing::error!(vehicle = %id, "simulated vehicle stopped: {e:#}");
            }
            let _ = session.close().await;
        }));
    }
    Ok(handles)
}
