//! The vehicle's publishers, decoupled from its control loop: the loop hands each message over
//! without waiting and one task per stream puts it on Zenoh. Telemetry, status and map keep only
//! their newest message (an older one is worth nothing once a newer exists); events are numbered
//! into the `event_log`, published in order, and replayed to a shore that asks for those after a
//! number (`protocol::replay`), so a link that was down loses none. A failed put is logged and
//! the stream goes on: the Zenoh session reconnects by itself; nothing here stops the vehicle.

use std::sync::{Arc, Mutex, MutexGuard};

use anyhow::anyhow;
use protocol::keys::{vehicle_key, Topic};
use protocol::replay::{attachment, AFTER_PARAMETER};
use protocol::{encode, FarmMap, MissionStatus, Telemetry, VehicleEvent};
use tokio::sync::{watch, Notify};
use tokio::task::JoinHandle;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Session;

use super::event_log::EventLog;

/// The hand-over side of the publishers, owned by the control loop.
pub struct Streams {
    telemetry: watch::Sender<Option<Vec<u8>>>,
    status: watch::Sender<Option<Vec<u8>>>,
    map: watch::Sender<Option<Vec<u8>>>,
    log: Arc<Mutex<EventLog>>,
    new_event: Arc<Notify>,
    tasks: Vec<JoinHandle<()>>,
}

fn lock(log: &Mutex<EventLog>) -> MutexGuard<'_, EventLog> {
    // The log is plain data: a panic elsewhere cannot leave it half-written.
    log.lock().unwrap_or_else(|e| e.into_inner())
}

impl Streams {
    /// Declare vehicle `id`'s publishers and its event replay on `session` and start their
    /// tasks.
    pub async fn declare(session: &Session, id: &str) -> anyhow::Result<Self> {
        let key = |topic| vehicle_key(id, topic).map_err(|e| anyhow!("vehicle id: {e}"));
        let zerr = |what: &'static str| move |e: zenoh::Error| anyhow!("{what}: {e}");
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
        let events_key = key(Topic::Events)?;
        let events_pub = session
            .declare_publisher(events_key.clone())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::InteractiveHigh)
            .express(true)
            .await
            .map_err(zerr("events publisher"))?;
        let replay = session
            .declare_queryable(events_key)
            .await
            .map_err(zerr("event replay queryable"))?;
        let epoch = session.zid().to_string();

        let (telemetry, telemetry_rx) = watch::channel(None);
        let (status, status_rx) = watch::channel(None);
        let (map, map_rx) = watch::channel(None);
        let log = Arc::new(Mutex::new(EventLog::new()));
        let new_event = Arc::new(Notify::new());
        let mut tasks = vec![
            tokio::spawn(newest("telemetry", telemetry_pub, telemetry_rx)),
            tokio::spawn(newest("mission status", status_pub, status_rx)),
            tokio::spawn(newest("map", map_pub, map_rx)),
        ];
        {
            let (log, new_event, epoch) = (log.clone(), new_event.clone(), epoch.clone());
            tasks.push(tokio::spawn(async move {
                let mut published = 0;
                loop {
                    new_event.notified().await;
                    let pending = lock(&log).after(published);
                    for (seq, payload) in pending {
                        if let Err(e) = events_pub
                            .put(payload)
                            .attachment(attachment(&epoch, seq))
                            .await
                        {
                            // The shore gets it by replay once the link is back.
                            tracing::warn!("event {seq} not published: {e}");
                        }
                        published = seq;
                    }
                }
            }));
        }
        {
            let log = log.clone();
            tasks.push(tokio::spawn(async move {
                while let Ok(query) = replay.recv_async().await {
                    let after = query
                        .parameters()
                        .get(AFTER_PARAMETER)
                        .and_then(|a| a.parse::<u64>().ok())
                        .unwrap_or(0);
                    let events = lock(&log).after(after);
                    for (seq, payload) in events {
                        if let Err(e) = query
                            .reply(query.key_expr().clone(), payload)
                            .attachment(attachment(&epoch, seq))
                            .await
                        {
                            tracing::warn!("event replay failed at {seq}: {e}");
                            break;
                        }
                    }
                }
            }));
        }
        Ok(Self {
            telemetry,
            status,
            map,
            log,
            new_event,
            tasks,
        })
    }

    /// Number and publish `event` (logged here too: the vehicle's own record of what it said).
    pub fn event(&self, event: &VehicleEvent) {
        let seq = lock(&self.log).push(encode(event));
        tracing::info!(
            seq,
            t_unix_s = event.time_unix_s,
            category = %event.category,
            text = %event.text,
            "event"
        );
        self.new_event.notify_one();
    }

    /// Publish `telemetry` when the link takes it, unless newer comes first.
    pub fn telemetry(&self, telemetry: &Telemetry) {
        self.telemetry.send_replace(Some(encode(telemetry)));
    }

    /// Publish `status` when the link takes it, unless newer comes first.
    pub fn status(&self, status: &MissionStatus) {
        self.status.send_replace(Some(encode(status)));
    }

    /// Publish `map` when the link takes it, unless newer comes first.
    pub fn map(&self, map: &FarmMap) {
        self.map.send_replace(Some(encode(map)));
    }

    /// Stop the publishers.
    pub fn close(self) {
        for task in self.tasks {
            task.abort();
        }
    }
}

/// Put the newest message of one stream each time there is a new one.
async fn newest(
    what: &'static str,
    publisher: zenoh::pubsub::Publisher<'static>,
    mut rx: watch::Receiver<Option<Vec<u8>>>,
) {
    while rx.changed().await.is_ok() {
        let Some(bytes) = rx.borrow_and_update().clone() else {
            continue;
        };
        if let Err(e) = publisher.put(bytes).await {
            tracing::debug!("{what} not published: {e}");
        }
    }
}
