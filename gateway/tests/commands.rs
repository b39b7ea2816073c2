//! Commanding through the HTTP API, in-process: a repeated Idempotency-Key runs once (across a
//! restart), a store that cannot write refuses the command before it reaches the vehicle, a
//! plan and its audit entry are recorded whole or not at all, and refused requests never make a
//! vehicle known.

mod support;

use std::sync::Arc;

use axum::http::StatusCode;
use gateway::store::Store;
use support::{authed, fill_to_the_brim, plan_json, with_body, FakeVehicle, Gateway, TempDir};

fn no_hook() -> Arc<dyn Fn() + Send + Sync> {
    Arc::new(|| {})
}

async fn online_gateway(store: Arc<Store>) -> (Gateway, FakeVehicle) {
    let gw = Gateway::on(store, support::lone_session().await).await;
    let vehicle = FakeVehicle::start(&gw.state.session, "v1", no_hook()).await;
    gw.state.fleet.set_online("v1", true);
    (gw, vehicle)
}

fn command(name: &str, key: Option<&str>) -> axum::http::Request<axum::body::Body> {
    let body = format!(r#"{{"command": "{name}"}}"#);
    let mut builder = authed("POST", "/api/vehicles/v1/commands", &body);
    if let Some(key) = key {
        builder = builder.header("idempotency-key", key);
    }
    with_body(builder, body)
}

fn put_plan(plan_id: &str, key: Option<&str>) -> axum::http::Request<axum::body::Body> {
    let body = plan_json(plan_id);
    let mut builder = authed("PUT", "/api/vehicles/v1/mission", &body);
    if let Some(key) = key {
        builder = builder.header("idempotency-key", key);
    }
    with_body(builder, body)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_repeated_key_is_answered_from_the_store_and_reaches_the_vehicle_once() {
    let dir = TempDir::new("idempotency");
    let path = dir.0.join("kelpie.sqlite");
    let first_answer = {
        let (gw, vehicle) = online_gateway(Arc::new(Store::open(&path).expect("store"))).await;
        let (status, first, headers) = gw.send(command("pause", Some("op-1"))).await;
        assert_eq!(status, StatusCode::OK, "{first}");
        assert!(headers.get("idempotent-replayed").is_none());
        assert_eq!(vehicle.hits(), 1);
        let (status, again, headers) = gw.send(command("pause", Some("op-1"))).await;
        assert_eq!((status, &again), (StatusCode::OK, &first));
        assert_eq!(
            headers.get("idempotent-replayed").map(|v| v.as_bytes()),
            Some(&b"true"[..])
        );
        assert_eq!(vehicle.hits(), 1, "the repeat was not sent again");

        // The same key for another request is refused, naming the key.
        let (status, body, _) = gw.send(command("stop", Some("op-1"))).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
        assert!(
            body["error"].as_str().unwrap_or("").contains("op-1"),
            "{body}"
        );
        assert_eq!(vehicle.hits(), 1);

        // A plan with a key: one revision recorded however often it is sent.
        for _ in 0..3 {
            let (status, reply, _) = gw.send(put_plan("p1", Some("plan-1"))).await;
            assert_eq!(status, StatusCode::OK, "{reply}");
            assert_eq!(reply["revision"], 1, "{reply}");
        }
        assert_eq!(vehicle.hits(), 2);
        assert_eq!(
            gw.state.store.missions(Some("v1")).expect("missions").len(),
            1
        );
        // Without a key every request goes out.
        gw.send(command("resume", None)).await;
        gw.send(command("resume", None)).await;
        assert_eq!(vehicle.hits(), 4);
        let outcomes: Vec<String> = gw.trail().into_iter().map(|e| e.outcome).collect();
        assert_eq!(
            outcomes,
            [
                "accepted", "repeat", "invalid", "accepted", "repeat", "repeat", "accepted",
                "accepted"
            ]
        );
        first
    };
    // After a restart the key still holds its first answer.
    let (gw, vehicle) = online_gateway(Arc::new(Store::open(&path).expect("reopen"))).await;
    let (status, again, headers) = gw.send(command("pause", Some("op-1"))).await;
    assert_eq!((status, again), (StatusCode::OK, first_answer));
    assert!(headers.get("idempotent-replayed").is_some());
    assert_eq!(
        vehicle.hits(),
        0,
        "not sent to the vehicle after the restart either"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_repeat_while_the_first_is_unanswered_is_refused_and_a_timeout_is_kept() {
    let gw = Gateway::in_memory().await;
    // A vehicle that hears but never answers.
    let queryable = gw
        .state
        .session
        .declare_queryable("kelpie/v/v1/cmd")
        .await
        .expect("queryable");
    gw.state.fleet.set_online("v1", true);
    let app = gw.app.clone();
    let first = tokio::spawn(async move {
        use tower::ServiceExt;
        app.oneshot(command("start", Some("k")))
            .await
            .expect("infallible")
            .status()
    });
    let held = queryable
        .recv_async()
        .await
        .expect("the first request reaches the vehicle");
    let (status, body, _) = gw.send(command("start", Some("k"))).await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(
        body["error"]
            .as_str()
            .unwrap_or("")
            .contains("no recorded answer"),
        "{body}"
    );
    drop(held);
    assert_eq!(first.await.expect("first"), StatusCode::GATEWAY_TIMEOUT);
    // The timeout is the key's answer: a repeat gets it and is not sent again.
    let (status, body, headers) = gw.send(command("start", Some("k"))).await;
    assert_eq!(status, StatusCode::GATEWAY_TIMEOUT, "{body}");
    assert!(headers.get("idempotent-replayed").is_some());
    // Had it been sent, the gateway would have waited for the answer with the query queued.
    assert!(
        matches!(queryable.try_recv(), Ok(None)),
        "the repeat did not reach the vehicle"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_store_refuses_commands_and_plans_before_they_reach_the_vehicle() {
    let dir = TempDir::new("full-store");
    let store = Arc::new(Store::open(&dir.0.join("kelpie.sqlite")).expect("store"));
    let (gw, vehicle) = online_gateway(store.clone()).await;
    let trail_before = gw.trail().len();
    fill_to_the_brim(&store);
    let filled = gw.trail().len();
    assert!(filled > trail_before, "the filler went in");
    for request in [command("abort", Some("a-1")), put_plan("p1", None)] {
        let (status, body, _) = gw.send(request).await;
        assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
        let error = body["error"].as_str().unwrap_or("");
        assert!(
            error.contains("audit trail") && error.contains("full"),
            "{error}"
        );
        assert!(error.contains("nothing was sent"), "{error}");
    }
    assert_eq!(vehicle.hits(), 0, "nothing ran unrecorded");
    assert_eq!(gw.trail().len(), filled);
    assert!(store.missions(None).expect("missions").is_empty());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_store_that_fails_while_the_vehicle_answers_keeps_the_entry_sent_and_no_half_record() {
    let dir = TempDir::new("fails-mid-plan");
    let path = dir.0.join("kelpie.sqlite");
    let store = Arc::new(Store::open(&path).expect("store"));
    let gw = Gateway::on(store.clone(), support::lone_session().await).await;
    let breaker = store.clone();
    let _vehicle = FakeVehicle::start(
        &gw.state.session,
        "v1",
        Arc::new(move || fill_to_the_brim(&breaker)),
    )
    .await;
    gw.state.fleet.set_online("v1", true);
    let (status, body, _) = gw.send(put_plan("p1", Some("plan-k"))).await;
    assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE, "{body}");
    assert_eq!(
        body["answer"]["accepted"], true,
        "the vehicle's answer is told: {body}"
    );
    assert!(
        body["error"]
            .as_str()
            .unwrap_or("")
            .contains("stays \"sent\""),
        "{body}"
    );
    drop(gw);
    drop(store);
    let store = Store::open(&path).expect("reopen");
    assert!(
        store.missions(None).expect("missions").is_empty(),
        "no record without its entry"
    );
    let entry = store
        .audit_trail(Some("v1"), 0, 10)
        .expect("trail")
        .into_iter()
        .find(|e| e.action == "mission:put")
        .expect("the entry written before sending");
    assert_eq!(entry.outcome, "sent");
    assert_eq!(entry.answer, None);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hostile_ids_are_refused_naming_them_and_never_stored() {
    let dir = TempDir::new("hostile-ids");
    let path = dir.0.join("kelpie.sqlite");
    {
        let gw = Gateway::on(
            Arc::new(Store::open(&path).expect("store")),
            support::lone_session().await,
        )
        .await;
        let long = "x".repeat(5000);
        for id in [
            "a%2Fb",
            "%2A%2A",
            "..",
            "a%20b",
            "%00",
            long.as_str(),
            "caf%C3%A9",
        ] {
            let uri = format!("/api/vehicles/{id}/commands");
            let body = r#"{"command": "start"}"#;
            let (status, reply, _) = gw.send(with_body(authed("POST", &uri, body), body)).await;
            assert_eq!(status, StatusCode::BAD_REQUEST, "{id}: {reply}");
            let error = reply["error"].as_str().unwrap_or("");
            assert!(
                error.contains("vehicle id") && error.len() < 300,
                "{id}: {error}"
            );
            // Without the token: 401, audited without the id.
            let unauth = axum::http::Request::builder()
                .method("PUT")
                .uri(format!("/api/vehicles/{id}/mission"))
                .body(axum::body::Body::from(long.clone()))
                .expect("request");
            assert_eq!(gw.send(unauth).await.0, StatusCode::UNAUTHORIZED);
        }
        for entry in gw.trail() {
            assert_eq!(entry.vehicle_id, "", "{entry:?}");
            assert!(entry.request.to_string().len() < 300, "{entry:?}");
        }
        // Refused requests naming well-formed ids make no vehicle known either.
        for uri in [
            "/api/vehicles/ghost/commands",
            "/api/vehicles/ghost/mission",
        ] {
            let body = r#"{"command": "start"}"#;
            gw.send(with_body(authed("POST", uri, body), body)).await;
            let unauth = axum::http::Request::builder()
                .method("POST")
                .uri(uri)
                .body(axum::body::Body::empty())
                .expect("request");
            gw.send(unauth).await;
        }
        assert!(gw.trail().iter().any(|e| e.vehicle_id == "ghost"));
        assert_eq!(
            gw.state.store.known_vehicles().expect("known"),
            Vec::<String>::new()
        );
    }
    // After a restart no vehicle comes back from the refused requests.
    let store = Store::open(&path).expect("reopen");
    assert_eq!(store.known_vehicles().expect("known"), Vec::<String>::new());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unauthenticated_requests_are_audited_bounded() {
    let gw = Gateway::in_memory().await;
    let path = format!("/api/vehicles/v1/{}", "p".repeat(3000));
    let huge = "y".repeat(200_000);
    for _ in 0..50 {
        let request = axum::http::Request::builder()
            .method("POST")
            .uri(path.as_str())
            .header("authorization", "Bearer wrong")
            .header("x-kelpie-operator", "z".repeat(5000))
            .body(axum::body::Body::from(huge.clone()))
            .expect("request");
        let (status, body, _) = gw.send(request).await;
        assert_eq!(status, StatusCode::UNAUTHORIZED);
        assert_eq!(body["error"], "missing or wrong bearer token");
    }
    let trail = gw.trail();
    assert_eq!(trail.len(), 10, "at most 10 rows a minute");
    for entry in &trail {
        assert_eq!(
            (entry.action.as_str(), entry.vehicle_id.as_str()),
            ("unauthorized", "v1")
        );
        assert_eq!(entry.who, "operator");
        assert_eq!(
            entry.request["path"].as_str().map(|p| p.chars().count()),
            Some(128)
        );
    }
    assert_eq!(
        gw.state.unauthorized.total(),
        50,
        "every attempt is counted"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_body_that_is_not_an_object_is_refused_though_serde_would_take_it() {
    let (gw, vehicle) = online_gateway(Arc::new(Store::in_memory().expect("store"))).await;
    for body in [r#"["start"]"#, r#""start""#, "null"] {
        let request = with_body(authed("POST", "/api/vehicles/v1/commands", body), body);
        let (status, reply, _) = gw.send(request).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}: {reply}");
        assert!(
            reply["error"]
                .as_str()
                .unwrap_or("")
                .contains("JSON object"),
            "{reply}"
        );
    }
    assert_eq!(vehicle.hits(), 0);
}
