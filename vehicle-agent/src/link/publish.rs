//! The vehicle's publishers, decoupled from its control loop: the loop hands each message over
//! without waiting and one task per stream puts it on Zenoh. Telemetry, status and map keep only
//! their newest message (an older one is worth nothing once a newer exists); events and detection
//! batches are numbered into a `numbered_log` each, published in order, and replayed to a shore
//! that asks for those after a number (`protocol::replay`), so a link that was down loses none. A failed put is logged and
//! the stream goes on: the Zenoh session reconnects by itself; nothing here stops the vehicle.

use std::sync::{Arc, Mutex, MutexGuard};

use anyhow::anyhow;
use protocol::keys::{vehicle_key, Topic};
use protocol::replay::{attachment, AFTER_PARAMETER};
use protocol::{encode, Detections, FarmMap, MissionStatus, Telemetry, VehicleEvent};
use tokio::sync::{watch, Notify};
use tokio::task::JoinHandle;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Session;

use super::numbered_log::{NumberedLog, DETECTION_LOG_CAPACITY, EVENT_LOG_CAPACITY};

/// The hand-over side of the publishers, owned by the control loop.
pub struct Streams {
    telemetry: watch::Sender<Option<Vec<u8>>>,
    status: watch::Sender<Option<Vec<u8>>>,
    map: watch::Sender<Option<Vec<u8>>>,
    events: Numbered,
    detections: Numbered,
    tasks: Vec<JoinHandle<()>>,
}

/// The hand-over side of one numbered stream: its log and the bell that wakes its publisher.
struct Numbered {
    log: Arc<Mutex<NumberedLog>>,
    new: Arc<Notify>,
}

impl Numbered {
    /// Number `payload`, keep it for replay and wake the publisher; its number.
    fn push(&self, payload: Vec<u8>) -> u64 {
        let seq = lock(&self.log).push(payload);
        self.new.notify_one();
        seq
    }
}

fn lock(log: &Mutex<NumberedLog>) -> MutexGuard<'_, NumberedLog> {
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
        let events_pub = session
            .declare_publisher(key(Topic::Events)?)
            .congestion_control(CongestionControl::Block)
            .priority(Priority::InteractiveHigh)
            .express(true)
            .await
            .map_err(zerr("events publisher"))?;
        let detections_pub = session
            .declare_publisher(key(Topic::Detections)?)
            .congestion_control(CongestionControl::Block)
            .priority(Priority::DataLow)
            .await
            .map_err(zerr("detections publisher"))?;
        let epoch = session.zid().to_string();

        let (telemetry, telemetry_rx) = watch::channel(None);
        let (status, status_rx) = watch::channel(None);
        let (map, map_rx) = watch::channel(None);
        let mut tasks = vec![
            tokio::spawn(newest("telemetry", telemetry_pub, telemetry_rx)),
            tokio::spawn(newest("mission status", status_pub, status_rx)),
            tokio::spawn(newest("map", map_pub, map_rx)),
        ];
        let events = numbered(
            session,
            "event",
            events_pub,
            EVENT_LOG_CAPACITY,
            &epoch,
            &mut tasks,
        )
        .await?;
        let detections = numbered(
            session,
            "detection batch",
            detections_pub,
            DETECTION_LOG_CAPACITY,
            &epoch,
            &mut tasks,
        )
        .await?;
        Ok(Self {
            telemetry,
            status,
            map,
            events,
            detections,
            tasks,
        })
    }

    /// Number and publish `event` (logged here too: the vehicle's own record of what it said).
    pub fn event(&self, event: &VehicleEvent) {
        let seq = self.events.push(encode(event));
        tracing::info!(
            seq,
            t_unix_s = event.time_unix_s,
            category = %event.category,
            text = %event.text,
            "event"
        );
    }

    /// Number and publish a batch of raw detections (logged at debug with its count and time
    /// span, the vehicle's record of what it sent; twice a second is too often for info).
    pub fn detections(&self, batch: &Detections) {
        let seq = self.detections.push(encode(batch));
        let time =
            |d: Option<&protocol::RawDetection>| d.map_or(batch.time_unix_s, |d| d.time_unix_s);
        tracing::debug!(
            seq,
            count = batch.detections.len(),
            first_t_unix_s = time(batch.detections.first()),
            last_t_unix_s = time(batch.detections.last()),
            "detections"
        );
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

/// Start one numbered stream: a task that publishes each new message in order with its number
/// (`protocol::replay::attachment`), and a queryable on the same key that replays those after
/// the number a shore asks for. `what` names a message in the log.
async fn numbered(
    session: &Session,
    what: &'static str,
    publisher: zenoh::pubsub::Publisher<'static>,
    capacity: usize,
    epoch: &str,
    tasks: &mut Vec<JoinHandle<()>>,
) -> anyhow::Result<Numbered> {
    let replay = session
        .declare_queryable(publisher.key_expr().clone())
        .await
        .map_err(|e| anyhow!("{what} replay queryable: {e}"))?;
    let stream = Numbered {
        log: Arc::new(Mutex::new(NumberedLog::new(capacity))),
        new: Arc::new(Notify::new()),
    };
    {
        let (log, new, epoch) = (stream.log.clone(), stream.new.clone(), epoch.to_string());
        tasks.push(tokio::spawn(async move {
            let mut published = 0;
            loop {
                new.notified().await;
                let pending = lock(&log).after(published);
                for (seq, payload) in pending {
                    if let Err(e) = publisher
                        .put(payload)
                        .attachment(attachment(&epoch, seq))
                        .await
                    {
                        // The shore gets it by replay once the link is back.
                        tracing::warn!("{what} {seq} not published: {e}");
                    }
                    published = seq;
                }
            }
        }));
    }
    {
        let (log, epoch) = (stream.log.clone(), epoch.to_string());
        tasks.push(tokio::spawn(async move {
            while let Ok(query) = replay.recv_async().await {
                let after = query
                    .parameters()
                    .get(AFTER_PARAMETER)
                    .and_then(|a| a.parse::<u64>().ok())
                    .unwrap_or(0);
                let kept = lock(&log).after(after);
                for (seq, payload) in kept {
                    if let Err(e) = query
                        .reply(query.key_expr().clone(), payload)
                        .attachment(attachment(&epoch, seq))
                        .await
                    {
                        tracing::warn!("{what} replay failed at {seq}: {e}");
                        break;
                    }
                }
            }
        }));
    }
    Ok(stream)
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
