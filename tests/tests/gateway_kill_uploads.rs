//! The gateway killed with SIGKILL in the middle of mission uploads, over and over: after every
//! restart each stored revision is whole (its plan parses and hashes to its recorded hash), every
//! accepted upload in the audit trail has its revision recorded and every recorded revision its
//! accepted entry, and an upload answered before the kill is answered the same after it when
//! repeated with its Idempotency-Key, without reaching the vehicle again.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use kelpie_tests::{wait_for, waypoint_plan, GatewayPorts, TempDir};
use protocol::MissionPlan;
use serde_json::Value;

/// Uploads cut off by a kill needed before the test is done.
const INTERRUPTED_NEEDED: usize = 20;
/// Kills at most, so a machine where uploads never overlap a kill fails rather than loops.
const MAX_KILLS: usize = 80;

/// A PUT of a plan with an Idempotency-Key; `None` when the connection died before an answer.
fn upload(gw: &GatewayPorts, key: &str, plan: &str) -> Option<(u16, String)> {
    let request = format!(
        "PUT /api/vehicles/v1/mission HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\
         Authorization: Bearer {}\r\nIdempotency-Key: {key}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\n\r\n{plan}",
        gw.token,
        plan.len()
    );
    use std::io::{Read, Write};
    let mut stream = std::net::TcpStream::connect(("127.0.0.1", gw.http_port)).ok()?;
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .ok()?;
    stream.write_all(request.as_bytes()).ok()?;
    let mut raw = Vec::new();
    stream.read_to_end(&mut raw).ok()?;
    let text = String::from_utf8_lossy(&raw).to_string();
    let (head, body) = text.split_once("\r\n\r\n")?;
    let status = head.split_whitespace().nth(1)?.parse().ok()?;
    Some((status, body.to_string()))
}

/// The store as the restarted gateway serves it holds every revision whole and in step with
/// the audit trail.
fn check_store(gw: &GatewayPorts) -> usize {
    let missions = kelpie_tests::http(gw.http_port, "GET", "/api/vehicles/v1/missions", None, None)
        .expect("missions")
        .json();
    let missions = missions.as_array().expect("array").clone();
    let mut revisions = BTreeMap::new();
    for m in &missions {
        let plan: MissionPlan = serde_json::from_value(m["plan"].clone())
            .unwrap_or_else(|e| panic!("a stored plan is not whole ({e}): {m}"));
        assert_eq!(
            Some(plan.content_hash().as_str()),
            m["hash"].as_str(),
            "{m}"
        );
        assert_eq!(Some(plan.plan_id.as_str()), m["plan_id"].as_str(), "{m}");
        let revision = m["revision"].as_u64().expect("revision");
        assert!(
            revisions.insert(revision, plan.plan_id).is_none(),
            "revision {revision} twice"
        );
    }
    let trail = whole_trail(gw);
    let accepted: BTreeMap<u64, String> = trail
        .iter()
        .filter(|e| e["action"] == "mission:put" && e["outcome"] == "accepted")
        .map(|e| {
            (
                e["answer"]["revision"]
                    .as_u64()
                    .expect("revision in the answer"),
                e["answer"]["plan_id"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    assert_eq!(
        accepted, revisions,
        "accepted entries and stored revisions match one to one"
    );
    for e in trail.iter().filter(|e| e["action"] == "mission:put") {
        let outcome = e["outcome"].as_str().unwrap_or("");
        let fine = [
            "accepted",
            "sent",
            "repeat",
            "timeout",
            "link_error",
            "offline",
        ];
        assert!(fine.contains(&outcome), "{e}");
    }
    missions.len()
}

/// The whole audit trail, page by page.
fn whole_trail(gw: &GatewayPorts) -> Vec<Value> {
    let mut trail: Vec<Value> = Vec::new();
    loop {
        let after = trail.last().and_then(|e| e["id"].as_i64()).unwrap_or(0);
        let page = kelpie_tests::http(
            gw.http_port,
            "GET",
            &format!("/api/events?after={after}&limit=5000"),
            None,
            None,
        )
        .expect("events")
        .json();
        let page = page.as_array().cloned().unwrap_or_default();
        if page.is_empty() {
            return trail;
        }
        trail.extend(page);
    }
}

/// An upload the gateway answered before it was killed: idempotency key, plan, status, body.
type Answered = (String, String, u16, String);

#[test]
fn killed_mid_upload_the_store_keeps_each_revision_whole_or_not_at_all() {
    let data = TempDir::new("kill-uploads");
    let gw = GatewayPorts::new(&data.0, "shore-k").with_vehicles(&["v1"]);
    let mut gateway = gw.start(&["--no-neptus"]);
    let _vehicle = gw.start_vehicle_with("v1", 1, &["--kinematic"]);
    assert!(gw.wait_online("v1", Duration::from_secs(20)), "v1 online");

    let answered: Arc<Mutex<Vec<Answered>>> = Arc::default();
    let mut interrupted = 0;
    let mut kills = 0;
    let mut serial = 0usize;
    while interrupted < INTERRUPTED_NEEDED {
        assert!(
            kills < MAX_KILLS,
            "only {interrupted} uploads cut off in {kills} kills"
        );
        let stop = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicUsize::new(0));
        let cut = Arc::new(AtomicUsize::new(0));
        let uploaders: Vec<_> = (0..2)
            .map(|lane| {
                let (gw, stop, done, cut, answered) = (
                    gw.clone(),
                    stop.clone(),
                    done.clone(),
                    cut.clone(),
                    answered.clone(),
                );
                let first = serial + lane * 1000;
                std::thread::spawn(move || {
                    let mut i = first;
                    while !stop.load(Ordering::SeqCst) {
                        i += 1;
                        let key = format!("k{kills}-{i}");
                        let plan =
                            waypoint_plan(&format!("p{kills}-{i}"), 2.0, &[(20.0, (i % 7) as f64)]);
                        match upload(&gw, &key, &plan) {
                            Some((status, body)) => {
                                answered
                                    .lock()
                                    .expect("lock")
                                    .push((key, plan, status, body));
                                done.fetch_add(1, Ordering::SeqCst);
                            }
                            None => {
                                cut.fetch_add(1, Ordering::SeqCst);
                                return;
                            }
                        }
                    }
                })
            })
            .collect();
        // Kill after a varying number of answered uploads, while both lanes keep uploading.
        let wanted = 2 + kills % 5;
        assert!(
            wait_for(Duration::from_secs(60), || (done.load(Ordering::SeqCst)
                >= wanted)
                .then_some(()))
            .is_some(),
            "uploads are answered"
        );
        gateway.kill();
        kills += 1;
        stop.store(true, Ordering::SeqCst);
        for u in uploaders {
            u.join().expect("uploader");
        }
        interrupted += cut.load(Ordering::SeqCst);
        serial += 10_000;

        gateway = gw.start(&["--no-neptus"]);
        check_store(&gw);
        assert!(
            gw.wait_online("v1", Duration::from_secs(30)),
            "v1 back online after kill {kills}"
        );
    }

    // Every upload answered before a kill is answered the same when repeated now.
    let answered = answered.lock().expect("lock").clone();
    let stored = check_store(&gw);
    let accepted = answered.iter().filter(|a| a.2 == 200).count();
    assert!(
        accepted >= INTERRUPTED_NEEDED,
        "{accepted} accepted uploads"
    );
    assert!(
        stored >= accepted,
        "{stored} stored revisions, {accepted} answered as accepted"
    );
    // (A request refused before it was sent, e.g. 409 offline, keeps no answer for its key.)
    for (key, plan, status, body) in answered.iter().filter(|a| a.2 == 200).step_by(3) {
        let (again_status, again_body) = upload(&gw, key, plan).expect("answered");
        assert_eq!(again_status, *status, "{key}");
        let first: Value = serde_json::from_str(body).expect("json");
        let again: Value = serde_json::from_str(&again_body).expect("json");
        assert_eq!(
            again, first,
            "{key}: the first answer, kept across the kill"
        );
    }
    assert_eq!(check_store(&gw), stored, "the repeats stored nothing new");
    println!("{kills} kills, {interrupted} uploads cut off, {stored} revisions stored whole");
}
