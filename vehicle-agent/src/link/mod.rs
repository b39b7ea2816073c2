//! Zenoh publishing and command handling: the only async code on the vehicle.
//!
//! [`serve`] drives an [`Onboard`] in real time: it advances it on a fixed interval, publishes
//! telemetry (10 Hz, droppable), mission status and map (on change and 1 Hz, reliable) and events
//! (reliable, high priority), holds the liveliness token and answers the `cmd` and `mission`
//! queryables through the same loop, so the core is never touched from two places at once.

mod zenoh_config;

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Context};
use protocol::keys::{vehicle_key, Topic};
use protocol::{
    decode, encode, Command, CommandAck, CommandKind, MissionPut, MissionReply, VehicleMode,
};
use tokio::sync::{mpsc, oneshot, watch};
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Session;

pub use zenoh_config::client_config;

use crate::kinematic::KinematicVehicle;
use crate::onboard::Onboard;

/// Arguments of `vehicle-agent run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Vehicle id, used in every Zenoh key (letters, digits, '-' and '_').
    #[arg(long)]
    pub id: String,
    /// Zenoh endpoint of the shore router.
    #[arg(long, default_value = "tcp/127.0.0.1:7447")]
    pub connect: String,
    /// Scenario (built-in name or TOML file) giving the farm origin.
    #[arg(long, default_value = "kristineberg")]
    pub scenario: String,
    /// Seed of the simulated hardware.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Control-loop period of the real-time driver.
const STEP_PERIOD: Duration = Duration::from_millis(10);
/// Telemetry period (10 Hz).
const TELEMETRY_PERIOD: Duration = Duration::from_millis(100);
/// Period of mission status and map when nothing changes (1 Hz).
const STATUS_PERIOD: Duration = Duration::from_secs(1);

/// Run one vehicle in real time until Ctrl-C.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    protocol::keys::validate_vehicle_id(&args.id).map_err(|e| anyhow!("--id: {e}"))?;
    let frame = crate::origin_for_scenario(&args.scenario)?;
    tracing_subscriber::fmt()
        .with_env_filter(env_filter())
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let session = zenoh::open(client_config(&args.connect)?)
            .await
            .map_err(|e| anyhow!("opening Zenoh: {e}"))?;
        let onboard = Box::new(KinematicVehicle::new(&args.id, frame, args.seed));
        let (stop_tx, stop_rx) = watch::channel(false);
        tokio::spawn(async move {
            let _ = tokio::signal::ctrl_c().await;
            let _ = stop_tx.send(true);
        });
        tracing::info!(id = %args.id, connect = %args.connect, "vehicle running");
        let result = serve(&session, &args.id, onboard, stop_rx).await;
        let _ = session.close().await;
        result
    })
}

fn env_filter() -> tracing_subscriber::EnvFilter {
    tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "info,zenoh=warn".into())
}

enum Request {
    Command(Command, oneshot::Sender<CommandAck>),
    Plan(MissionPut, oneshot::Sender<MissionReply>),
}

/// Drive `onboard` in real time on `session` as vehicle `id` until `stop` turns true.
pub async fn serve(
    session: &Session,
    id: &str,
    mut onboard: Box<dyn Onboard>,
    mut stop: watch::Receiver<bool>,
) -> anyhow::Result<()> {
    let key = |topic| vehicle_key(id, topic).map_err(|e| anyhow!("vehicle id: {e}"));
    let zerr = |what: &'static str| move |e: zenoh::Error| anyhow!("{what}: {e}");
    let _token = session
        .liveliness()
        .declare_token(key(Topic::Alive)?)
        .await
        .map_err(zerr("liveliness token"))?;
    let telemetry_pub = session
        .declare_publisher(key(Topic::Telemetry)?)
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::DataHigh)
        .await
        .map_err(zerr("telemetry publisher"))?;
    let status_pub = session
        .declare_publisher(key(Topic::MissionStatus)?)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::InteractiveLow)
        .await
        .map_err(zerr("status publisher"))?;
    let map_pub = session
        .declare_publisher(key(Topic::Map)?)
        .congestion_control(CongestionControl::Drop)
        .priority(Priority::Data)
        .await
        .map_err(zerr("map publisher"))?;
    let events_pub = session
        .declare_publisher(key(Topic::Events)?)
        .congestion_control(CongestionControl::Block)
        .priority(Priority::InteractiveHigh)
        .express(true)
        .await
        .map_err(zerr("events publisher"))?;

    let (req_tx, mut req_rx) = mpsc::channel::<Request>(32);
    let cmd_queryable = session
        .declare_queryable(key(Topic::Cmd)?)
        .await
        .map_err(zerr("cmd queryable"))?;
    let mission_queryable = session
        .declare_queryable(key(Topic::Mission)?)
        .await
        .map_err(zerr("mission queryable"))?;
    let vehicle_id = id.to_string();

    let cmd_tx = req_tx.clone();
    let cmd_id = vehicle_id.clone();
    let cmd_task = tokio::spawn(async move {
        while let Ok(query) = cmd_queryable.recv_async().await {
            let bytes = query
                .payload()
                .map(|p| p.to_bytes().to_vec())
                .unwrap_or_default();
            let reply = match decode::<Command>(&bytes) {
                Ok(command) => {
                    let (tx, rx) = oneshot::channel();
                    if cmd_tx
                        .send(Request::Command(command.clone(), tx))
                        .await
                        .is_err()
                    {
                        break;
                    }
                    match rx.await {
                        Ok(ack) => encode(&ack),
                        Err(_) => break,
                    }
                }
                Err(e) => encode(&CommandAck {
                    vehicle_id: cmd_id.clone(),
                    request_id: String::new(),
                    command: CommandKind::Stop,
                    accepted: false,
                    reason: Some(format!("bad command: {e}")),
                    mode: VehicleMode::Idle,
                }),
            };
            if let Err(e) = query.reply(query.key_expr().clone(), reply).await {
                tracing::warn!("cmd reply failed: {e}");
            }
        }
    });
    let plan_tx = req_tx;
    let plan_id_owner = vehicle_id.clone();
    let mission_task = tokio::spawn(async move {
        while let Ok(query) = mission_queryable.recv_async().await {
            let bytes = query
                .payload()
                .map(|p| p.to_bytes().to_vec())
                .unwrap_or_default();
            let reply = match decode::<MissionPut>(&bytes) {
                Ok(put) => {
                    let (tx, rx) = oneshot::channel();
                    if plan_tx.send(Request::Plan(put, tx)).await.is_err() {
                        break;
                    }
                    match rx.await {
                        Ok(reply) => encode(&reply),
                        Err(_) => break,
                    }
                }
                Err(e) => encode(&MissionReply {
                    vehicle_id: plan_id_owner.clone(),
                    request_id: String::new(),
                    plan_id: String::new(),
                    accepted: false,
                    revision: 0,
                    hash: None,
                    reason: Some(format!("bad plan message: {e}")),
                }),
            };
            if let Err(e) = query.reply(query.key_expr().clone(), reply).await {
                tracing::warn!("mission reply failed: {e}");
            }
        }
    });

    let started = tokio::time::Instant::now();
    let unix_at_start = unix_now_s();
    let mut step = tokio::time::interval(STEP_PERIOD);
    step.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut next_telemetry = started;
    let mut next_status = started;
    let mut last_status = None;
    loop {
        tokio::select! {
            _ = step.tick() => {}
            changed = stop.changed() => {
                if changed.is_err() || *stop.borrow() {
                    break;
                }
                continue;
            }
            Some(request) = req_rx.recv() => {
                match request {
                    Request::Command(command, reply) => { let _ = reply.send(onboard.command(&command)); }
                    Request::Plan(put, reply) => { let _ = reply.send(onboard.put_plan(&put)); }
                }
            }
        }
        let now = tokio::time::Instant::now();
        let t_s = (now - started).as_secs_f64();
        onboard.advance_to(t_s);
        for mut event in onboard.drain_events() {
            event.time_unix_s += unix_at_start;
            events_pub
                .put(encode(&event))
                .await
                .map_err(zerr("publishing an event"))?;
        }
        if now >= next_telemetry {
            next_telemetry += TELEMETRY_PERIOD;
            let mut telemetry = onboard.telemetry();
            telemetry.time_unix_s = unix_at_start + t_s;
            if let Err(e) = telemetry_pub.put(encode(&telemetry)).await {
                tracing::debug!("telemetry dropped: {e}");
            }
        }
        let mut status = onboard.mission_status();
        status.time_unix_s = 0.0;
        let changed = last_status.as_ref() != Some(&status);
        if changed || now >= next_status {
            next_status = now + STATUS_PERIOD;
            last_status = Some(status.clone());
            status.time_unix_s = unix_at_start + t_s;
            status_pub
                .put(encode(&status))
                .await
                .map_err(zerr("publishing mission status"))?;
            if let Some(mut map) = onboard.farm_map() {
                map.time_unix_s = unix_at_start + t_s;
                if let Err(e) = map_pub.put(encode(&map)).await {
                    tracing::debug!("map dropped: {e}");
                }
            }
        }
    }
    cmd_task.abort();
    mission_task.abort();
    Ok(())
}

fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Open a client session to `endpoint` (used by the gateway's built-in simulated vehicles too).
pub async fn open_client(endpoint: &str) -> anyhow::Result<Session> {
    zenoh::open(client_config(endpoint)?)
        .await
        .map_err(|e| anyhow!("opening Zenoh session to {endpoint}: {e}"))
        .context("zenoh")
}
