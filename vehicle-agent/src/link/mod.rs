//! Zenoh publishing and command handling: the only async code on the vehicle.
//!
//! [`serve`] drives an [`Onboard`] in real time (or X times faster, `--time-scale`): it advances
//! it on a fixed interval and hands telemetry (10 Hz wall time), mission status and map (on
//! change and 1 Hz; see `schedule`), events and detection batches to the publishers of `publish`,
//! which never make it wait: the newest of each stream goes out when the link takes it, events
//! and detection batches are numbered and kept for replay (`numbered_log`); the waterfall and
//! profile go out best effort at the lowest priorities (`streams`, which also paces the
//! detection batches). It holds the liveliness token and answers the `cmd`,
//! `mission` and `preview` queryables through the same loop, so the core is never touched from
//! two places.

mod clock;
mod numbered_log;
mod preview;
mod publish;
mod schedule;
mod streams;
mod vehicle;
mod zenoh_config;

use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Context};
use protocol::keys::{vehicle_key, Topic};
use protocol::{
    decode, encode, Command, CommandAck, CommandKind, MissionPut, MissionReply, VehicleMode,
};
use tokio::sync::{mpsc, oneshot, watch};
use zenoh::Session;

pub use clock::{
    parse_run_time_scale, TimeScale, TimeScaleError, VehicleClock, MAX_TIME_SCALE, MIN_TIME_SCALE,
};
pub use schedule::{Schedule, PROGRESS_PERIOD_S, STATUS_PERIOD_S, TELEMETRY_PERIOD_S};
pub use vehicle::{onboard, simulated_vehicle, VehicleKind};
pub use zenoh_config::{client_config, Credentials};

use crate::onboard::Onboard;
use sim::Scenario;

/// Arguments of `vehicle-agent run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Vehicle id, used in every Zenoh key (letters, digits, '-' and '_').
    #[arg(long)]
    pub id: String,
    /// Zenoh endpoint of the shore router (TLS).
    #[arg(long, default_value = "tls/127.0.0.1:7447")]
    pub connect: String,
    /// The vehicle's credentials bundle: a directory with `ca.pem`, `vehicle.pem` and
    /// `vehicle.key`, as `gateway credentials vehicle ID` writes it (docs/security.md).
    #[arg(long, env = "KELPIE_CREDENTIALS")]
    pub credentials: PathBuf,
    /// Scenario (built-in name or TOML file): the simulated world and farm, and the local frame.
    #[arg(long, default_value = "kristineberg")]
    pub scenario: String,
    /// Seed of the simulated hardware.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Run the vehicle clock this many times faster than the wall clock, 0.1-100 (20 flies a
    /// 12-minute inspection in well under a minute). Telemetry stays at 10 Hz of wall time.
    #[arg(long, default_value = "1", value_parser = parse_run_time_scale, allow_negative_numbers = true)]
    pub time_scale: TimeScale,
    /// Fly the kinematic point vehicle instead of the full stack: no sensors, no GPS wait, it
    /// starts at once on a demonstration square and flies waypoint plans only (for rehearsing
    /// the shore side, or when the machine is too slow for the simulator).
    #[arg(long)]
    pub kinematic: bool,
}

impl RunArgs {
    /// Which vehicle these arguments ask for.
    pub fn kind(&self) -> VehicleKind {
        if self.kinematic {
            VehicleKind::Kinematic
        } else {
            VehicleKind::Simulated
        }
    }
}

/// Control-loop period of the real-time driver (wall time).
const STEP_PERIOD: Duration = Duration::from_millis(10);

/// Run one vehicle in real time until Ctrl-C.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    protocol::keys::validate_vehicle_id(&args.id).map_err(|e| anyhow!("--id: {e}"))?;
    let scenario =
        Scenario::load(&args.scenario).map_err(|e| anyhow!("--scenario {}: {e}", args.scenario))?;
    let credentials = Credentials::from_dir(&args.credentials)?;
    let config = client_config(&args.connect, &credentials)?;
    tracing_subscriber::fmt()
        .with_env_filter(env_filter())
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    runtime.block_on(async move {
        let session = zenoh::open(config)
            .await
            .map_err(|e| anyhow!("opening Zenoh: {e}"))?;
        let onboard = onboard(args.kind(), &args.id, &scenario, args.seed);
        let (stop_tx, stop_rx) = watch::channel(false);
        tokio::spawn(async move {
            interrupted().await;
            let _ = stop_tx.send(true);
        });
        tracing::info!(
            id = %args.id,
            connect = %args.connect,
            scenario = %scenario.name,
            kind = ?args.kind(),
            time_scale = args.time_scale.factor(),
            "vehicle running"
        );
        let result = serve(&session, &args.id, onboard, args.time_scale, stop_rx).await;
        let _ = session.close().await;
        result
    })
}

/// Resolves on Ctrl-C (SIGINT), saying so in the log. If the handler cannot be installed it
/// never resolves: a vehicle that cannot hear Ctrl-C keeps running (stop it with SIGTERM), rather
/// than stopping at once and silently.
async fn interrupted() {
    match tokio::signal::ctrl_c().await {
        Ok(()) => tracing::warn!("interrupted (Ctrl-C): stopping the vehicle"),
        Err(e) => {
            tracing::error!("cannot listen for Ctrl-C ({e}): stop the vehicle with SIGTERM");
            std::future::pending::<()>().await;
        }
    }
}

fn env_filter() -> tracing_subscriber::EnvFilter {
    tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| "info,zenoh=warn".into())
}

enum Request {
    Command(Command, oneshot::Sender<CommandAck>),
    Plan(MissionPut, oneshot::Sender<MissionReply>),
    /// A copy of what the plan preview needs, taken between two control steps.
    Planner(oneshot::Sender<Option<autonomy::brain::preview::Planner>>),
}

/// Drive `onboard` on `session` as vehicle `id` until `stop` turns true, its clock running
/// `time_scale` times faster than the wall clock; stamps are wall-clock times ([`VehicleClock`]).
pub async fn serve(
    session: &Session,
    id: &str,
    mut onboard: Box<dyn Onboard>,
    time_scale: TimeScale,
    mut stop: watch::Receiver<bool>,
) -> anyhow::Result<()> {
    let key = |topic| vehicle_key(id, topic).map_err(|e| anyhow!("vehicle id: {e}"));
    let zerr = |what: &'static str| move |e: zenoh::Error| anyhow!("{what}: {e}");
    let _token = session
        .liveliness()
        .declare_token(key(Topic::Alive)?)
        .await
        .map_err(zerr("liveliness token"))?;
    let streams = publish::Streams::declare(session, id).await?;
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
    let preview_queryable = session
        .declare_queryable(key(Topic::Preview)?)
        .await
        .map_err(zerr("preview queryable"))?;
    let preview_task = tokio::spawn(preview::serve(
        preview_queryable,
        vehicle_id.clone(),
        req_tx.clone(),
    ));
    let mut background = streams::Streams::declare(session, id).await?;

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
    let clock = VehicleClock::new(unix_now_s(), time_scale);
    let mut step = tokio::time::interval(STEP_PERIOD);
    step.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut schedule = Schedule::new();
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
                    Request::Planner(reply) => { let _ = reply.send(onboard.planner()); }
                }
            }
        }
        let wall_s = started.elapsed().as_secs_f64();
        let t_s = clock.vehicle_t_s(wall_s);
        onboard.advance_to(t_s);
        let stamp = clock.unix_s(t_s);
        // Nothing below waits on the link: the publishers take it from here.
        for mut event in onboard.drain_events() {
            event.time_unix_s = clock.unix_s(event.time_unix_s);
            streams.event(&event);
        }
        if schedule.telemetry_due(wall_s) {
            let mut telemetry = onboard.telemetry();
            telemetry.time_unix_s = stamp;
            streams.telemetry(&telemetry);
        }
        let mut status = onboard.mission_status();
        if schedule.status_due(wall_s, &status) {
            status.time_unix_s = stamp;
            streams.status(&status);
        }
        if let Some(mut map) = onboard.farm_map() {
            if schedule.map_due(wall_s, &map) {
                map.time_unix_s = stamp;
                for buoy in &mut map.buoys {
                    buoy.last_seen_unix_s = buoy.last_seen_unix_s.map(|t| clock.unix_s(t));
                }
                streams.map(&map);
            }
        }
        background
            .publish(onboard.as_mut(), wall_s, &clock, &streams)
            .await;
    }
    streams.close();
    cmd_task.abort();
    mission_task.abort();
    preview_task.abort();
    Ok(())
}

fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Open a client session to `endpoint` with `credentials` (used by the gateway's built-in
/// simulated vehicles too).
pub async fn open_client(endpoint: &str, credentials: &Credentials) -> anyhow::Result<Session> {
    zenoh::open(client_config(endpoint, credentials)?)
        .await
        .map_err(|e| anyhow!("opening Zenoh session to {endpoint}: {e}"))
        .context("zenoh")
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        run: RunArgs,
    }

    fn parse(args: &[&str]) -> Result<RunArgs, clap::Error> {
        Cli::try_parse_from(std::iter::once("run").chain(args.iter().copied())).map(|c| c.run)
    }

    #[test]
    fn run_flies_the_full_stack_in_real_time_unless_told_otherwise() {
        let args = parse(&["--id", "sam-1", "--credentials", "c"]).expect("defaults");
        assert_eq!(args.kind(), VehicleKind::Simulated);
        assert_eq!(args.time_scale, TimeScale::REAL_TIME);
        assert_eq!(args.scenario, "kristineberg");
        let args = parse(&[
            "--id",
            "sam-1",
            "--credentials",
            "c",
            "--kinematic",
            "--time-scale",
            "20",
        ])
        .expect("flags");
        assert_eq!(args.kind(), VehicleKind::Kinematic);
        assert_eq!(args.time_scale.factor(), 20.0);
    }

    #[test]
    fn run_refuses_a_time_scale_outside_its_range_naming_the_flag() {
        for bad in ["0", "1000", "NaN", "inf", "-1", "quick"] {
            let err = parse(&["--id", "sam-1", "--credentials", "c", "--time-scale", bad])
                .expect_err(bad);
            let text = err.to_string();
            assert!(text.contains("--time-scale"), "{bad}: {text}");
            assert_eq!(err.kind(), clap::error::ErrorKind::ValueValidation, "{bad}");
        }
    }
}
