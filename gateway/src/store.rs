//! The gateway's durable state in SQLite: every accepted mission revision, the operator audit
//! trail, downsampled vehicle tracks, the farm map of each visit, each visit's inspection report
//! and each vehicle's Neptus PlanDB.
//!
//! WAL journal so a kill -9 loses at most the transaction in flight; schema migrations keyed on
//! `PRAGMA user_version`, applied in order at open.

use std::path::Path;
use std::sync::{Mutex, MutexGuard};

use protocol::keys::validate_vehicle_id;
use rusqlite::{params, Connection, OptionalExtension};
use serde::Serialize;
use serde_json::Value;

/// File name of the database in the data directory.
pub const DB_FILE: &str = "kelpie.sqlite";

/// Schema migrations, applied in order; the index + 1 is the `user_version` after each.
const MIGRATIONS: &[&str] = &[
    // 1: audit trail, missions, tracks, farm maps.
    "CREATE TABLE audit (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        time_unix_s REAL NOT NULL,
        gateway TEXT NOT NULL,
        who TEXT NOT NULL,
        vehicle_id TEXT NOT NULL,
        action TEXT NOT NULL,
        request TEXT NOT NULL,
        outcome TEXT NOT NULL,
        answer TEXT,
        effect TEXT
     );
     CREATE INDEX audit_vehicle ON audit(vehicle_id, id);
     CREATE TABLE missions (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        vehicle_id TEXT NOT NULL,
        plan_id TEXT NOT NULL,
        revision INTEGER NOT NULL,
        hash TEXT NOT NULL,
        plan TEXT NOT NULL,
        accepted_unix_s REAL NOT NULL,
        issued_by TEXT NOT NULL
     );
     CREATE INDEX missions_vehicle ON missions(vehicle_id, id);
     CREATE TABLE tracks (
        vehicle_id TEXT NOT NULL,
        time_unix_s REAL NOT NULL,
        lat REAL NOT NULL,
        lon REAL NOT NULL,
        depth_m REAL NOT NULL
     );
     CREATE INDEX tracks_vehicle ON tracks(vehicle_id, time_unix_s);
     CREATE TABLE farm_maps (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        vehicle_id TEXT NOT NULL,
        plan_id TEXT,
        revision INTEGER,
        time_unix_s REAL NOT NULL,
        map TEXT NOT NULL
     );
     CREATE UNIQUE INDEX farm_maps_visit ON farm_maps(vehicle_id, plan_id, revision);",
    // 2: the Neptus PlanDB of each vehicle (the plans a console uploaded, as it sent them) and
    // the database's last change, which DEL and CLEAR move too.
    "CREATE TABLE neptus_plans (
        vehicle_id TEXT NOT NULL,
        plan_id TEXT NOT NULL,
        spec BLOB NOT NULL,
        md5 BLOB NOT NULL,
        change_time REAL NOT NULL,
        change_sid INTEGER NOT NULL,
        change_sname TEXT NOT NULL,
        PRIMARY KEY (vehicle_id, plan_id)
     );
     CREATE TABLE neptus_plan_db (
        vehicle_id TEXT PRIMARY KEY,
        change_time REAL NOT NULL,
        change_sid INTEGER NOT NULL,
        change_sname TEXT NOT NULL
     );",
    // 3: the client-chosen idempotency keys of commands and plans: which request a key was first
    // used for (its fingerprint), its audit entry, and the answer given (NULL while in flight).
    "CREATE TABLE idempotency (
        key TEXT PRIMARY KEY,
        fingerprint TEXT NOT NULL,
        audit_id INTEGER NOT NULL,
        status INTEGER,
        response TEXT,
        created_unix_s REAL NOT NULL
     );",
    // 4: fleet inspections as they last stood (their runs as JSON), for the operator's history.
    "CREATE TABLE fleet_inspections (
        id TEXT PRIMARY KEY,
        created_unix_s REAL NOT NULL,
        updated_unix_s REAL NOT NULL,
        state TEXT NOT NULL,
        run TEXT NOT NULL
     );",
    // 5: the report of each visit, kept when its fleet inspection ends.
    "CREATE TABLE inspection_reports (
        id TEXT PRIMARY KEY,
        made_unix_s REAL NOT NULL,
        report TEXT NOT NULL
     );",
];

/// Why the store failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database: {0}")]
    Sqlite(#[from] rusqlite::Error),
    #[error("the database's schema version {found} is newer than this gateway's {known}")]
    NewerSchema { found: i64, known: usize },
}

/// One entry of the audit trail.
#[derive(Debug, Clone, Serialize, PartialEq, utoipa::ToSchema)]
pub struct AuditEntry {
    pub id: i64,
    pub time_unix_s: f64,
    /// The gateway the request came through.
    pub gateway: String,
    pub who: String,
    pub vehicle_id: String,
    /// `command:pause`, `mission:put`, ...
    pub action: String,
    /// The request as sent (JSON).
    #[schema(value_type = Object)]
    pub request: serde_json::Value,
    /// `accepted`, `rejected`, `invalid`, `unauthorized`, `timeout`, `offline`,
    /// `unknown_vehicle`, `link_error`, `bad_answer`, `repeat`, or `sent` (sent to the vehicle,
    /// its answer not recorded: the gateway stopped or its store failed before it came).
    pub outcome: String,
    /// The vehicle's answer (JSON), when it answered.
    #[schema(value_type = Option<Object>)]
    pub answer: Option<serde_json::Value>,
    /// What changed as a result, in words.
    pub effect: Option<String>,
}

/// A new audit entry, before it has an id.
#[derive(Debug, Clone)]
pub struct NewAudit<'a> {
    pub time_unix_s: f64,
    pub gateway: &'a str,
    pub who: &'a str,
    pub vehicle_id: &'a str,
    pub action: &'a str,
    pub request: &'a serde_json::Value,
    pub outcome: &'a str,
    pub answer: Option<&'a serde_json::Value>,
    pub effect: Option<&'a str>,
}

/// An accepted mission revision.
#[derive(Debug, Clone, Serialize, PartialEq, utoipa::ToSchema)]
pub struct MissionRecord {
    pub vehicle_id: String,
    pub plan_id: String,
    pub revision: i64,
    pub hash: String,
    /// The plan as the vehicle accepted it.
    #[schema(value_type = protocol::MissionPlan)]
    pub plan: serde_json::Value,
    pub accepted_unix_s: f64,
    pub issued_by: String,
}

/// The farm map a vehicle made on one visit (one plan revision).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FarmMapVisit {
    pub plan_id: Option<String>,
    pub revision: Option<i64>,
    pub time_unix_s: f64,
    pub map: serde_json::Value,
}

/// A client-chosen idempotency key and the fingerprint of the request it came with.
#[derive(Debug, Clone, Copy)]
pub struct KeyUse<'a> {
    pub key: &'a str,
    /// Digest of what the request asks (action, vehicle, body): a key reused for another
    /// request is refused rather than answered with the first one's answer.
    pub fingerprint: &'a str,
}

/// The answer given to the first request of an idempotency key.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredAnswer {
    pub status: u16,
    pub body: Value,
    /// The first request's audit entry.
    pub audit_id: i64,
}

/// What the store knows of an idempotency key.
#[derive(Debug, Clone, PartialEq)]
pub enum KeyState {
    /// Never used.
    Unused,
    /// First used for this request, which was answered so.
    Answered(StoredAnswer),
    /// First used for this request, which was sent and has no recorded answer (it is in flight,
    /// or the gateway stopped before it was answered).
    InFlight { audit_id: i64 },
    /// First used for a different request.
    OtherRequest { audit_id: i64 },
}

/// How a command's audit entry ends, with what goes into the same transaction.
#[derive(Debug, Clone)]
pub struct Finish<'a> {
    pub audit_id: i64,
    pub outcome: &'a str,
    pub answer: Option<&'a Value>,
    pub effect: Option<&'a str>,
    /// The mission revision the vehicle accepted, if any.
    pub mission: Option<&'a MissionRecord>,
    /// The HTTP answer to keep for the request's idempotency key, if it had one.
    pub keep_answer: Option<(&'a str, u16, &'a Value)>,
}

/// Who changed a vehicle's Neptus PlanDB, and when (IMC's change_time, change_sid, change_sname).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanDbChange {
    pub time_unix_s: f64,
    /// IMC address of the console.
    pub sid: u16,
    pub sname: String,
}

/// One plan of a vehicle's Neptus PlanDB as stored: the PlanSpecification's payload bytes as IMC
/// encodes them (little-endian fields, what Neptus hashes), their MD5, and who set it.
#[derive(Debug, Clone, PartialEq)]
pub struct NeptusPlanRecord {
    pub plan_id: String,
    pub spec: Vec<u8>,
    pub md5: Vec<u8>,
    pub change: PlanDbChange,
}

/// A vehicle's stored Neptus PlanDB: its plans in plan_id order and its last change, if any.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NeptusPlanDb {
    pub plans: Vec<NeptusPlanRecord>,
    pub change: Option<PlanDbChange>,
}

/// The database, behind a mutex (SQLite serialises writers anyway; every call is short).
pub struct Store {
    conn: Mutex<Connection>,
    /// The id of each audit entry written or completed, for the live stream.
    audit_changes: tokio::sync::broadcast::Sender<i64>,
}

/// Audit ids buffered for a listener that has not read them (it catches up from the store).
const AUDIT_CHANGES_CAPACITY: usize = 256;

impl Store {
    /// Open (creating and migrating) the database at `path`.
    pub fn open(path: &Path) -> Result<Self, StoreError> {
        let conn = Connection::open(path)?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        migrate(&conn)?;
        Ok(Self::with(conn))
    }

    /// An in-memory store, for tests.
    pub fn in_memory() -> Result<Self, StoreError> {
        let conn = Connection::open_in_memory()?;
        migrate(&conn)?;
        Ok(Self::with(conn))
    }

    fn with(conn: Connection) -> Self {
        Self {
            conn: Mutex::new(conn),
            audit_changes: tokio::sync::broadcast::channel(AUDIT_CHANGES_CAPACITY).0,
        }
    }

    /// Hear the id of every audit entry written or completed from now on (an id may come twice:
    /// when a command is sent and when its answer is recorded).
    pub fn subscribe_audit(&self) -> tokio::sync::broadcast::Receiver<i64> {
        self.audit_changes.subscribe()
    }

    fn audit_changed(&self, id: i64) {
        let _ = self.audit_changes.send(id);
    }

    /// One audit entry by id.
    pub fn audit_entry(&self, id: i64) -> Result<Option<AuditEntry>, StoreError> {
        Ok(self
            .audit_trail(None, id.saturating_sub(1), 1)?
            .into_iter()
            .find(|e| e.id == id))
    }

    fn lock(&self) -> MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Cap the database at `pages` pages (SQLite's `max_page_count`; SQLite keeps it at least
    /// the current size): a write that needs more fails as on a full disk. Returns the cap in
    /// force.
    pub fn limit_pages(&self, pages: u64) -> Result<u64, StoreError> {
        let conn = self.lock();
        Ok(
            conn.query_row(&format!("PRAGMA max_page_count = {pages}"), [], |r| {
                r.get(0)
            })?,
        )
    }

    /// The database's size in pages.
    pub fn page_count(&self) -> Result<u64, StoreError> {
        Ok(self
            .lock()
            .query_row("PRAGMA page_count", [], |r| r.get(0))?)
    }

    /// Append to the audit trail; returns the entry's id.
    pub fn audit(&self, entry: &NewAudit<'_>) -> Result<i64, StoreError> {
        let id = insert_audit(&self.lock(), entry)?;
        self.audit_changed(id);
        Ok(id)
    }

    /// What is known of idempotency key `key` for the request of `fingerprint`.
    pub fn key_state(&self, key: KeyUse<'_>) -> Result<KeyState, StoreError> {
        key_state(&self.lock(), key)
    }

    /// Before a command or plan goes to a vehicle: write its audit entry (outcome `sent`) and,
    /// with a key, claim the key for it, in one transaction. When the key is already used, nothing
    /// is written and its state is returned instead of the new entry's id.
    pub fn begin_command(
        &self,
        entry: &NewAudit<'_>,
        key: Option<KeyUse<'_>>,
    ) -> Result<Result<i64, KeyState>, StoreError> {
        let conn = self.lock();
        let tx = conn.unchecked_transaction()?;
        if let Some(key) = key {
            let state = key_state(&tx, key)?;
            if state != KeyState::Unused {
                return Ok(Err(state));
            }
        }
        let audit_id = insert_audit(&tx, entry)?;
        if let Some(key) = key {
            tx.execute(
                "INSERT INTO idempotency (key, fingerprint, audit_id, created_unix_s) VALUES (?1, ?2, ?3, ?4)",
                params![key.key, key.fingerprint, audit_id, entry.time_unix_s],
            )?;
        }
        tx.commit()?;
        drop(conn);
        self.audit_changed(audit_id);
        Ok(Ok(audit_id))
    }

    /// After the vehicle answered (or did not): complete the command's audit entry, record the
    /// mission revision it accepted and keep the answer for its key, all or nothing.
    pub fn finish_command(&self, finish: &Finish<'_>) -> Result<(), StoreError> {
        let conn = self.lock();
        let tx = conn.unchecked_transaction()?;
        tx.execute(
            "UPDATE audit SET outcome = ?2, answer = ?3, effect = ?4 WHERE id = ?1",
            params![
                finish.audit_id,
                finish.outcome,
                finish.answer.map(Value::to_string),
                finish.effect
            ],
        )?;
        if let Some(m) = finish.mission {
            insert_mission(&tx, m)?;
        }
        if let Some((key, status, body)) = finish.keep_answer {
            tx.execute(
                "UPDATE idempotency SET status = ?2, response = ?3 WHERE key = ?1",
                params![key, status, body.to_string()],
            )?;
        }
        tx.commit()?;
        drop(conn);
        self.audit_changed(finish.audit_id);
        Ok(())
    }

    /// The audit trail, oldest first, optionally of one vehicle, after id `after`, at most `limit`.
    pub fn audit_trail(
        &self,
        vehicle: Option<&str>,
        after: i64,
        limit: usize,
    ) -> Result<Vec<AuditEntry>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT id, time_unix_s, gateway, who, vehicle_id, action, request, outcome, answer, effect
             FROM audit WHERE id > ?1 AND (?2 IS NULL OR vehicle_id = ?2) ORDER BY id LIMIT ?3",
        )?;
        let rows = stmt.query_map(params![after, vehicle, limit as i64], |row| {
            let request: String = row.get(6)?;
            let answer: Option<String> = row.get(8)?;
            Ok(AuditEntry {
                id: row.get(0)?,
                time_unix_s: row.get(1)?,
                gateway: row.get(2)?,
                who: row.get(3)?,
                vehicle_id: row.get(4)?,
                action: row.get(5)?,
                request: serde_json::from_str(&request)
                    .unwrap_or(serde_json::Value::String(request)),
                outcome: row.get(7)?,
                answer: answer
                    .map(|a| serde_json::from_str(&a).unwrap_or(serde_json::Value::String(a))),
                effect: row.get(9)?,
            })
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Record an accepted mission revision; the vehicle's revision it already has last (the same
    /// plan sent again, e.g. with each Neptus START, and answered "nothing changed") is kept once.
    pub fn record_mission(&self, m: &MissionRecord) -> Result<(), StoreError> {
        insert_mission(&self.lock(), m)
    }

    /// Every accepted mission revision of `vehicle` (all vehicles when `None`), oldest first.
    pub fn missions(&self, vehicle: Option<&str>) -> Result<Vec<MissionRecord>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT vehicle_id, plan_id, revision, hash, plan, accepted_unix_s, issued_by FROM missions
             WHERE (?1 IS NULL OR vehicle_id = ?1) ORDER BY id",
        )?;
        let rows = stmt.query_map(params![vehicle], |row| {
            let plan: String = row.get(4)?;
            Ok(MissionRecord {
                vehicle_id: row.get(0)?,
                plan_id: row.get(1)?,
                revision: row.get(2)?,
                hash: row.get(3)?,
                plan: serde_json::from_str(&plan).unwrap_or(serde_json::Value::String(plan)),
                accepted_unix_s: row.get(5)?,
                issued_by: row.get(6)?,
            })
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Append a track point (the caller downsamples).
    pub fn record_track_point(
        &self,
        vehicle: &str,
        t: f64,
        lat: f64,
        lon: f64,
        depth_m: f64,
    ) -> Result<(), StoreError> {
        self.lock().execute(
            "INSERT INTO tracks (vehicle_id, time_unix_s, lat, lon, depth_m) VALUES (?1, ?2, ?3, ?4, ?5)",
            params![vehicle, t, lat, lon, depth_m],
        )?;
        Ok(())
    }

    /// The stored track of `vehicle` since `since_unix_s`, oldest first, as (t, lat, lon, depth).
    pub fn track(&self, vehicle: &str, since_unix_s: f64) -> Result<Vec<[f64; 4]>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT time_unix_s, lat, lon, depth_m FROM tracks WHERE vehicle_id = ?1 AND time_unix_s >= ?2
             ORDER BY time_unix_s",
        )?;
        let rows = stmt.query_map(params![vehicle, since_unix_s], |r| {
            Ok([r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?])
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Keep the latest farm map of a visit (one visit = one plan revision on one vehicle).
    pub fn record_farm_map(
        &self,
        vehicle: &str,
        plan_id: Option<&str>,
        revision: Option<i64>,
        t: f64,
        map: &serde_json::Value,
    ) -> Result<(), StoreError> {
        self.lock().execute(
            "INSERT INTO farm_maps (vehicle_id, plan_id, revision, time_unix_s, map) VALUES (?1, ?2, ?3, ?4, ?5)
             ON CONFLICT(vehicle_id, plan_id, revision) DO UPDATE SET time_unix_s = excluded.time_unix_s, map = excluded.map",
            params![vehicle, plan_id, revision, t, map.to_string()],
        )?;
        Ok(())
    }

    /// The farm maps of every visit of `vehicle`, oldest first.
    pub fn farm_maps(&self, vehicle: &str) -> Result<Vec<FarmMapVisit>, StoreError> {
        let conn = self.lock();
        let mut stmt =
            conn.prepare("SELECT plan_id, revision, time_unix_s, map FROM farm_maps WHERE vehicle_id = ?1 ORDER BY id")?;
        let rows = stmt.query_map(params![vehicle], |r| {
            let map: String = r.get(3)?;
            Ok(FarmMapVisit {
                plan_id: r.get(0)?,
                revision: r.get(1)?,
                time_unix_s: r.get(2)?,
                map: serde_json::from_str(&map).unwrap_or(serde_json::Value::Null),
            })
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Keep fleet inspection `id` as it stands now (`state` and the whole `run`).
    pub fn save_fleet_inspection(
        &self,
        id: &str,
        state: &str,
        run: &serde_json::Value,
        now_unix_s: f64,
    ) -> Result<(), StoreError> {
        self.lock().execute(
            "INSERT INTO fleet_inspections (id, created_unix_s, updated_unix_s, state, run) VALUES (?1, ?2, ?2, ?3, ?4)
             ON CONFLICT(id) DO UPDATE SET updated_unix_s = excluded.updated_unix_s, state = excluded.state, run = excluded.run",
            params![id, now_unix_s, state, run.to_string()],
        )?;
        Ok(())
    }

    /// Every fleet inspection kept, oldest first: its id and its run as last saved.
    pub fn fleet_inspections(&self) -> Result<Vec<(String, serde_json::Value)>, StoreError> {
        let conn = self.lock();
        let mut stmt =
            conn.prepare("SELECT id, run FROM fleet_inspections ORDER BY created_unix_s, id")?;
        let rows = stmt.query_map([], |r| {
            let run: String = r.get(1)?;
            Ok((
                r.get(0)?,
                serde_json::from_str(&run).unwrap_or(serde_json::Value::Null),
            ))
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Keep the report of visit `id` (replacing one kept before for it).
    pub fn save_inspection_report(
        &self,
        id: &str,
        made_unix_s: f64,
        report: &serde_json::Value,
    ) -> Result<(), StoreError> {
        self.lock().execute(
            "INSERT INTO inspection_reports (id, made_unix_s, report) VALUES (?1, ?2, ?3)
             ON CONFLICT(id) DO UPDATE SET made_unix_s = excluded.made_unix_s, report = excluded.report",
            params![id, made_unix_s, report.to_string()],
        )?;
        Ok(())
    }

    /// The kept report of visit `id`, if there is one.
    pub fn inspection_report(&self, id: &str) -> Result<Option<serde_json::Value>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare("SELECT report FROM inspection_reports WHERE id = ?1")?;
        let mut rows = stmt.query_map(params![id], |r| {
            let report: String = r.get(0)?;
            Ok(serde_json::from_str(&report).unwrap_or(serde_json::Value::Null))
        })?;
        rows.next().transpose().map_err(StoreError::from)
    }

    /// Every kept visit report, oldest first: its id and the report.
    pub fn inspection_reports(&self) -> Result<Vec<(String, serde_json::Value)>, StoreError> {
        let conn = self.lock();
        let mut stmt =
            conn.prepare("SELECT id, report FROM inspection_reports ORDER BY made_unix_s, id")?;
        let rows = stmt.query_map([], |r| {
            let report: String = r.get(1)?;
            Ok((
                r.get(0)?,
                serde_json::from_str(&report).unwrap_or(serde_json::Value::Null),
            ))
        })?;
        rows.collect::<Result<_, _>>().map_err(StoreError::from)
    }

    /// Store (or replace) one plan of `vehicle`'s Neptus PlanDB; the database's change is the plan's.
    pub fn put_neptus_plan(
        &self,
        vehicle: &str,
        plan: &NeptusPlanRecord,
    ) -> Result<(), StoreError> {
        let conn = self.lock();
        let tx = conn.unchecked_transaction()?;
        let c = &plan.change;
        tx.execute(
            "INSERT INTO neptus_plans (vehicle_id, plan_id, spec, md5, change_time, change_sid, change_sname)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)
             ON CONFLICT(vehicle_id, plan_id) DO UPDATE SET spec = excluded.spec, md5 = excluded.md5,
             change_time = excluded.change_time, change_sid = excluded.change_sid, change_sname = excluded.change_sname",
            params![vehicle, plan.plan_id, plan.spec, plan.md5, c.time_unix_s, c.sid, c.sname],
        )?;
        set_plan_db_change(&tx, vehicle, c)?;
        tx.commit()?;
        Ok(())
    }

    /// Remove one plan of `vehicle`'s Neptus PlanDB; whether it was there (the change is
    /// recorded only then).
    pub fn delete_neptus_plan(
        &self,
        vehicle: &str,
        plan_id: &str,
        change: &PlanDbChange,
    ) -> Result<bool, StoreError> {
        let conn = self.lock();
        let tx = conn.unchecked_transaction()?;
        let removed = tx.execute(
            "DELETE FROM neptus_plans WHERE vehicle_id = ?1 AND plan_id = ?2",
            params![vehicle, plan_id],
        )? > 0;
        if removed {
            set_plan_db_change(&tx, vehicle, change)?;
        }
        tx.commit()?;
        Ok(removed)
    }

    /// Remove every plan of `vehicle`'s Neptus PlanDB.
    pub fn clear_neptus_plans(
        &self,
        vehicle: &str,
        change: &PlanDbChange,
    ) -> Result<(), StoreError> {
        let conn = self.lock();
        let tx = conn.unchecked_transaction()?;
        tx.execute(
            "DELETE FROM neptus_plans WHERE vehicle_id = ?1",
            params![vehicle],
        )?;
        set_plan_db_change(&tx, vehicle, change)?;
        tx.commit()?;
        Ok(())
    }

    /// `vehicle`'s Neptus PlanDB as stored.
    pub fn neptus_plans(&self, vehicle: &str) -> Result<NeptusPlanDb, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT plan_id, spec, md5, change_time, change_sid, change_sname FROM neptus_plans
             WHERE vehicle_id = ?1 ORDER BY plan_id",
        )?;
        let plans = stmt
            .query_map(params![vehicle], |r| {
                Ok(NeptusPlanRecord {
                    plan_id: r.get(0)?,
                    spec: r.get(1)?,
                    md5: r.get(2)?,
                    change: PlanDbChange {
                        time_unix_s: r.get(3)?,
                        sid: r.get(4)?,
                        sname: r.get(5)?,
                    },
                })
            })?
            .collect::<Result<Vec<_>, _>>()?;
        let change = conn
            .query_row(
                "SELECT change_time, change_sid, change_sname FROM neptus_plan_db WHERE vehicle_id = ?1",
                params![vehicle],
                |r| {
                    Ok(PlanDbChange {
                        time_unix_s: r.get(0)?,
                        sid: r.get(1)?,
                        sname: r.get(2)?,
                    })
                },
            )
            .optional()?;
        Ok(NeptusPlanDb { plans, change })
    }

    /// Ids of every vehicle that has shown itself: it sent a track or a map, accepted a plan or
    /// answered a request. A request the gateway refused, or one the vehicle never answered,
    /// makes no vehicle known, whatever id it named; ids outside the grammar are left out.
    pub fn known_vehicles(&self) -> Result<Vec<String>, StoreError> {
        let conn = self.lock();
        let mut stmt = conn.prepare(
            "SELECT vehicle_id FROM missions UNION SELECT vehicle_id FROM tracks
             UNION SELECT vehicle_id FROM farm_maps
             UNION SELECT vehicle_id FROM audit WHERE answer IS NOT NULL
             ORDER BY 1",
        )?;
        let rows = stmt.query_map([], |r| r.get::<_, String>(0))?;
        let ids = rows.collect::<Result<Vec<_>, _>>()?;
        Ok(ids
            .into_iter()
            .filter(|id| validate_vehicle_id(id).is_ok())
            .collect())
    }
}

fn insert_audit(conn: &Connection, entry: &NewAudit<'_>) -> Result<i64, StoreError> {
    conn.execute(
        "INSERT INTO audit (time_unix_s, gateway, who, vehicle_id, action, request, outcome, answer, effect)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
        params![
            entry.time_unix_s,
            entry.gateway,
            entry.who,
            entry.vehicle_id,
            entry.action,
            entry.request.to_string(),
            entry.outcome,
            entry.answer.map(|a| a.to_string()),
            entry.effect,
        ],
    )?;
    Ok(conn.last_insert_rowid())
}

fn insert_mission(conn: &Connection, m: &MissionRecord) -> Result<(), StoreError> {
    // Not when the vehicle's newest record is this very revision (same plan, number and hash).
    conn.execute(
        "INSERT INTO missions (vehicle_id, plan_id, revision, hash, plan, accepted_unix_s, issued_by)
         SELECT ?1, ?2, ?3, ?4, ?5, ?6, ?7
         WHERE NOT EXISTS (
             SELECT 1 FROM missions
             WHERE id = (SELECT MAX(id) FROM missions WHERE vehicle_id = ?1)
               AND plan_id = ?2 AND revision = ?3 AND hash = ?4)",
        params![m.vehicle_id, m.plan_id, m.revision, m.hash, m.plan.to_string(), m.accepted_unix_s, m.issued_by],
    )?;
    Ok(())
}

fn key_state(conn: &Connection, key: KeyUse<'_>) -> Result<KeyState, StoreError> {
    let row = conn
        .query_row(
            "SELECT fingerprint, audit_id, status, response FROM idempotency WHERE key = ?1",
            params![key.key],
            |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, Option<u16>>(2)?,
                    r.get::<_, Option<String>>(3)?,
                ))
            },
        )
        .optional()?;
    Ok(match row {
        None => KeyState::Unused,
        Some((fingerprint, audit_id, _, _)) if fingerprint != key.fingerprint => {
            KeyState::OtherRequest { audit_id }
        }
        Some((_, audit_id, Some(status), Some(response))) => KeyState::Answered(StoredAnswer {
            status,
            body: serde_json::from_str(&response).unwrap_or(Value::String(response)),
            audit_id,
        }),
        Some((_, audit_id, _, _)) => KeyState::InFlight { audit_id },
    })
}

fn set_plan_db_change(
    conn: &Connection,
    vehicle: &str,
    change: &PlanDbChange,
) -> Result<(), StoreError> {
    conn.execute(
        "INSERT INTO neptus_plan_db (vehicle_id, change_time, change_sid, change_sname) VALUES (?1, ?2, ?3, ?4)
         ON CONFLICT(vehicle_id) DO UPDATE SET change_time = excluded.change_time,
         change_sid = excluded.change_sid, change_sname = excluded.change_sname",
        params![vehicle, change.time_unix_s, change.sid, change.sname],
    )?;
    Ok(())
}

fn migrate(conn: &Connection) -> Result<(), StoreError> {
    let version: i64 = conn.query_row("PRAGMA user_version", [], |r| r.get(0))?;
    if version as usize > MIGRATIONS.len() {
        return Err(StoreError::NewerSchema {
            found: version,
            known: MIGRATIONS.len(),
        });
    }
    for (index, sql) in MIGRATIONS.iter().enumerate().skip(version as usize) {
        let tx = conn.unchecked_transaction()?;
        tx.execute_batch(sql)?;
        tx.pragma_update(None, "user_version", (index + 1) as i64)?;
        tx.commit()?;
    }
    let _: Option<i64> = conn.query_row("SELECT 1", [], |r| r.get(0)).optional()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn entry<'a>(vehicle: &'a str, request: &'a serde_json::Value) -> NewAudit<'a> {
        NewAudit {
            time_unix_s: 1.0,
            gateway: "shore",
            who: "operator",
            vehicle_id: vehicle,
            action: "command:pause",
            request,
            outcome: "accepted",
            answer: None,
            effect: Some("paused"),
        }
    }

    #[test]
    fn audit_trail_is_kept_in_order_and_filtered_by_vehicle() {
        let store = Store::in_memory().expect("store");
        let req = json!({"command": "pause"});
        store.audit(&entry("a", &req)).expect("audit");
        store.audit(&entry("b", &req)).expect("audit");
        store.audit(&entry("a", &req)).expect("audit");
        let all = store.audit_trail(None, 0, 100).expect("trail");
        assert_eq!(
            all.iter()
                .map(|e| e.vehicle_id.as_str())
                .collect::<Vec<_>>(),
            ["a", "b", "a"]
        );
        assert_eq!(all[0].request, req);
        assert_eq!(
            store.audit_trail(Some("a"), 0, 100).expect("trail").len(),
            2
        );
        assert_eq!(
            store
                .audit_trail(None, all[1].id, 100)
                .expect("trail")
                .len(),
            1
        );
    }

    #[test]
    fn the_same_revision_sent_again_is_recorded_once() {
        let store = Store::in_memory().expect("store");
        let record = |plan_id: &str, revision: i64, hash: &str, t: f64| MissionRecord {
            vehicle_id: "v1".into(),
            plan_id: plan_id.into(),
            revision,
            hash: hash.into(),
            plan: json!({"plan_id": plan_id}),
            accepted_unix_s: t,
            issued_by: "operator@shore".into(),
        };
        store
            .record_mission(&record("a", 1, "h1", 1.0))
            .expect("record");
        // Sent again and answered "nothing changed": the same revision.
        store
            .record_mission(&record("a", 1, "h1", 2.0))
            .expect("record");
        store
            .record_mission(&record("b", 2, "h2", 3.0))
            .expect("record");
        // Back to the first plan: a new revision, recorded.
        store
            .record_mission(&record("a", 3, "h1", 4.0))
            .expect("record");
        let kept: Vec<(String, i64, f64)> = store
            .missions(Some("v1"))
            .expect("missions")
            .into_iter()
            .map(|m| (m.plan_id, m.revision, m.accepted_unix_s))
            .collect();
        assert_eq!(
            kept,
            [
                ("a".to_string(), 1, 1.0),
                ("b".to_string(), 2, 3.0),
                ("a".to_string(), 3, 4.0)
            ]
        );
    }

    #[test]
    fn database_survives_reopening_and_is_not_migrated_twice() {
        let dir = std::env::temp_dir().join(format!("kelpie-store-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join(DB_FILE);
        {
            let store = Store::open(&path).expect("open");
            store
                .record_mission(&MissionRecord {
                    vehicle_id: "a".into(),
                    plan_id: "p".into(),
                    revision: 1,
                    hash: "h".into(),
                    plan: json!({"plan_id": "p"}),
                    accepted_unix_s: 2.0,
                    issued_by: "op".into(),
                })
                .expect("mission");
            store
                .record_track_point("a", 1.0, 58.0, 11.0, 2.0)
                .expect("track");
            store
                .record_farm_map("a", Some("p"), Some(1), 3.0, &json!({"buoys": []}))
                .expect("map");
            store
                .record_farm_map("a", Some("p"), Some(1), 4.0, &json!({"buoys": [1]}))
                .expect("map");
        }
        let store = Store::open(&path).expect("reopen");
        assert_eq!(store.missions(Some("a")).expect("missions").len(), 1);
        assert_eq!(
            store.track("a", 0.0).expect("track"),
            vec![[1.0, 58.0, 11.0, 2.0]]
        );
        let maps = store.farm_maps("a").expect("maps");
        assert_eq!(maps.len(), 1, "one map per visit");
        assert_eq!(maps[0].map, json!({"buoys": [1]}));
        assert_eq!(
            store.known_vehicles().expect("known"),
            vec!["a".to_string()]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn mission(revision: i64) -> MissionRecord {
        MissionRecord {
            vehicle_id: "a".into(),
            plan_id: "p".into(),
            revision,
            hash: "h".into(),
            plan: json!({"plan_id": "p"}),
            accepted_unix_s: 2.0,
            issued_by: "op".into(),
        }
    }

    #[test]
    fn a_command_is_begun_then_finished_with_its_revision_and_its_key_answer() {
        let store = Store::in_memory().expect("store");
        let req = json!({"plan_id": "p"});
        let key = KeyUse {
            key: "k",
            fingerprint: "f1",
        };
        assert_eq!(store.key_state(key).expect("state"), KeyState::Unused);
        let id = store
            .begin_command(
                &NewAudit {
                    outcome: "sent",
                    ..entry("a", &req)
                },
                Some(key),
            )
            .expect("store")
            .expect("key unused");
        assert_eq!(
            store.key_state(key).expect("state"),
            KeyState::InFlight { audit_id: id }
        );
        let other = KeyUse {
            fingerprint: "f2",
            ..key
        };
        assert_eq!(
            store
                .begin_command(&entry("a", &req), Some(other))
                .expect("store"),
            Err(KeyState::OtherRequest { audit_id: id }),
            "a key is claimed once"
        );
        let answer = json!({"accepted": true, "revision": 4});
        store
            .finish_command(&Finish {
                audit_id: id,
                outcome: "accepted",
                answer: Some(&answer),
                effect: Some("plan p is revision 4"),
                mission: Some(&mission(4)),
                keep_answer: Some(("k", 200, &answer)),
            })
            .expect("finish");
        let trail = store.audit_trail(None, 0, 10).expect("trail");
        assert_eq!(trail.len(), 1, "the entry is completed, not appended");
        assert_eq!(
            (trail[0].outcome.as_str(), trail[0].answer.as_ref()),
            ("accepted", Some(&answer))
        );
        assert_eq!(store.missions(None).expect("missions"), vec![mission(4)]);
        assert_eq!(
            store.key_state(key).expect("state"),
            KeyState::Answered(StoredAnswer {
                status: 200,
                body: answer,
                audit_id: id
            })
        );
    }

    #[test]
    fn a_full_database_leaves_the_entry_as_begun_and_takes_no_revision() {
        let store = Store::in_memory().expect("store");
        let req = json!({"plan_id": "p"});
        let id = store
            .begin_command(
                &NewAudit {
                    outcome: "sent",
                    ..entry("a", &req)
                },
                None,
            )
            .expect("store")
            .expect("no key");
        let pages = store.page_count().expect("pages");
        assert_eq!(store.limit_pages(pages).expect("cap"), pages);
        let big = json!({"plan": "x".repeat(20_000)});
        let full = MissionRecord {
            plan: big,
            ..mission(5)
        };
        let err = store
            .finish_command(&Finish {
                audit_id: id,
                outcome: "accepted",
                answer: None,
                effect: None,
                mission: Some(&full),
                keep_answer: None,
            })
            .expect_err("no room");
        assert!(err.to_string().contains("full"), "{err}");
        assert!(store.missions(None).expect("missions").is_empty());
        let trail = store.audit_trail(None, 0, 10).expect("trail");
        assert_eq!(trail[0].outcome, "sent", "the entry stays as it was begun");
    }

    #[test]
    fn only_vehicles_that_showed_themselves_are_known() {
        let store = Store::in_memory().expect("store");
        let req = json!({});
        for (vehicle, answer) in [
            ("refused", None),
            ("x/../y", None),
            ("bad id", Some(json!({}))),
        ] {
            store
                .audit(&NewAudit {
                    answer: answer.as_ref(),
                    ..entry(vehicle, &req)
                })
                .expect("audit");
        }
        let answered = json!({"accepted": true});
        store
            .audit(&NewAudit {
                answer: Some(&answered),
                ..entry("answered", &req)
            })
            .expect("audit");
        store
            .record_farm_map("mapper", None, None, 1.0, &json!({}))
            .expect("map");
        assert_eq!(
            store.known_vehicles().expect("known"),
            vec!["answered".to_string(), "mapper".to_string()]
        );
    }

    fn change(t: f64) -> PlanDbChange {
        PlanDbChange {
            time_unix_s: t,
            sid: 0x4001,
            sname: "ccu-1".into(),
        }
    }

    fn neptus_plan(id: &str, byte: u8, t: f64) -> NeptusPlanRecord {
        NeptusPlanRecord {
            plan_id: id.into(),
            spec: vec![byte; 40],
            md5: vec![byte; 16],
            change: change(t),
        }
    }

    #[test]
    fn neptus_plans_are_kept_per_vehicle_replaced_deleted_and_cleared() {
        let store = Store::in_memory().expect("store");
        assert_eq!(
            store.neptus_plans("a").expect("db"),
            NeptusPlanDb::default()
        );
        store
            .put_neptus_plan("a", &neptus_plan("p2", 2, 1.0))
            .expect("put");
        store
            .put_neptus_plan("a", &neptus_plan("p1", 1, 2.0))
            .expect("put");
        store
            .put_neptus_plan("b", &neptus_plan("p1", 9, 3.0))
            .expect("put");
        store
            .put_neptus_plan("a", &neptus_plan("p2", 3, 4.0))
            .expect("replace");
        let a = store.neptus_plans("a").expect("db");
        assert_eq!(
            a.plans
                .iter()
                .map(|p| p.plan_id.as_str())
                .collect::<Vec<_>>(),
            ["p1", "p2"]
        );
        assert_eq!(a.plans[1], neptus_plan("p2", 3, 4.0));
        assert_eq!(a.change, Some(change(4.0)));
        assert!(!store
            .delete_neptus_plan("a", "nope", &change(5.0))
            .expect("del"));
        assert_eq!(
            store.neptus_plans("a").expect("db").change,
            Some(change(4.0))
        );
        assert!(store
            .delete_neptus_plan("a", "p1", &change(6.0))
            .expect("del"));
        let a = store.neptus_plans("a").expect("db");
        assert_eq!((a.plans.len(), a.change), (1, Some(change(6.0))));
        store.clear_neptus_plans("a", &change(7.0)).expect("clear");
        let a = store.neptus_plans("a").expect("db");
        assert!(a.plans.is_empty());
        assert_eq!(a.change, Some(change(7.0)));
        assert_eq!(
            store.neptus_plans("b").expect("db").plans.len(),
            1,
            "b untouched"
        );
    }

    #[test]
    fn a_version_1_database_gains_the_plan_db_and_keeps_its_data() {
        let dir = std::env::temp_dir().join(format!("kelpie-store-v1-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join(DB_FILE);
        {
            let conn = Connection::open(&path).expect("db");
            conn.execute_batch(MIGRATIONS[0]).expect("v1 schema");
            conn.pragma_update(None, "user_version", 1).expect("pragma");
            conn.execute(
                "INSERT INTO tracks (vehicle_id, time_unix_s, lat, lon, depth_m) VALUES ('a', 1, 58, 11, 2)",
                [],
            )
            .expect("old row");
        }
        let store = Store::open(&path).expect("migrates");
        let version: i64 = store
            .lock()
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .expect("version");
        assert_eq!(version, MIGRATIONS.len() as i64);
        assert_eq!(store.track("a", 0.0).expect("track").len(), 1);
        store
            .put_neptus_plan("a", &neptus_plan("p", 1, 1.0))
            .expect("put");
        drop(store);
        let store = Store::open(&path).expect("reopen");
        assert_eq!(
            store.neptus_plans("a").expect("db").plans,
            vec![neptus_plan("p", 1, 1.0)]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn visit_reports_are_kept_oldest_first_and_a_second_save_replaces_the_first() {
        let store = Store::in_memory().expect("store");
        store
            .save_inspection_report("visit-2", 20.0, &serde_json::json!({"n": 2}))
            .expect("save");
        store
            .save_inspection_report("visit-1", 10.0, &serde_json::json!({"n": 1}))
            .expect("save");
        store
            .save_inspection_report("visit-1", 11.0, &serde_json::json!({"n": 3}))
            .expect("save again");
        let kept = store.inspection_reports().expect("list");
        assert_eq!(
            kept,
            vec![
                ("visit-1".to_string(), serde_json::json!({"n": 3})),
                ("visit-2".to_string(), serde_json::json!({"n": 2})),
            ]
        );
        assert_eq!(
            store.inspection_report("visit-1").expect("one"),
            Some(serde_json::json!({"n": 3}))
        );
        assert_eq!(store.inspection_report("visit-9").expect("none"), None);
    }

    #[test]
    fn a_newer_schema_is_refused_rather_than_corrupted() {
        let conn = Connection::open_in_memory().expect("db");
        conn.pragma_update(None, "user_version", 99)
            .expect("pragma");
        assert!(matches!(
            migrate(&conn),
            Err(StoreError::NewerSchema { found: 99, .. })
        ));
    }
}
