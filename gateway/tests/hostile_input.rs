//! Hostile input against the in-process router: generated malformed JSON, wrong types, huge
//! bodies, unknown and hostile vehicle ids, missing and wrong tokens and path tricks. Each gets
//! its 4xx with a JSON error that says what is wrong, nothing reaches the vehicle, and nothing
//! lasting changes in the store (mission revisions, the vehicles it knows) or the fleet.

mod support;

use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use proptest::collection::{btree_map, vec};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use protocol::keys::validate_vehicle_id;
use protocol::{CommandKind, MissionPlan};
use serde_json::Value;
use support::{authed, plan_json, with_body, FakeVehicle, Gateway, TOKEN};

/// What a generated request must get.
#[derive(Clone)]
struct Case {
    method: &'static str,
    uri: String,
    token: Option<String>,
    content_type: Option<&'static str>,
    body: Vec<u8>,
    /// The statuses it may get (one, where the input decides it).
    expect: Vec<u16>,
}

impl std::fmt::Debug for Case {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let body = String::from_utf8_lossy(&self.body);
        let shown: String = body.chars().take(300).collect();
        write!(
            f,
            "{} {} token {:?} type {:?} body ({} bytes) {shown:?} expecting {:?}",
            self.method,
            self.uri,
            self.token,
            self.content_type,
            self.body.len(),
            self.expect
        )
    }
}

impl Case {
    fn request(&self) -> Request<Body> {
        let mut builder = Request::builder()
            .method(self.method)
            .uri(self.uri.as_str());
        if let Some(token) = &self.token {
            builder = builder.header("authorization", token.as_str());
        }
        if let Some(ct) = self.content_type {
            builder = builder.header("content-type", ct);
        }
        builder
            .body(Body::from(self.body.clone()))
            .expect("request")
    }
}

fn bearer() -> Option<String> {
    Some(format!("Bearer {TOKEN}"))
}

fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |f| f.is_finite())
            .prop_map(Value::from),
        prop_oneof![
            Just("start".to_string()),
            Just("NaN".to_string()),
            ".{0,12}"
        ]
        .prop_map(Value::from),
    ];
    let key = prop_oneof![
        Just("command".to_string()),
        Just("plan_id".to_string()),
        Just("waypoints".to_string()),
        Just("inspection".to_string()),
        Just("depth_m".to_string()),
        Just("lat".to_string()),
        ".{0,8}",
    ];
    leaf.prop_recursive(3, 40, 6, move |inner| {
        prop_oneof![
            vec(inner.clone(), 0..6).prop_map(Value::Array),
            btree_map(key.clone(), inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

/// Whether `value` is a command body the gateway would send (so not hostile).
fn sendable_command(value: &Value) -> bool {
    value
        .get("command")
        .and_then(Value::as_str)
        .and_then(CommandKind::from_name)
        .is_some()
}

/// Whether `value` has a plan's shape (left out: the gateway might send it).
fn sendable_plan(value: &Value) -> bool {
    serde_json::from_value::<MissionPlan>(value.clone()).is_ok()
}

/// Bodies that are not JSON: 400.
fn malformed_json() -> impl Strategy<Value = Case> {
    (vec(any::<u8>(), 0..400), any::<bool>())
        .prop_filter("not JSON", |(b, _)| {
            serde_json::from_slice::<Value>(b).is_err()
        })
        .prop_map(|(body, plan)| Case {
            method: if plan { "PUT" } else { "POST" },
            uri: if plan {
                "/api/vehicles/v1/mission"
            } else {
                "/api/vehicles/v1/commands"
            }
            .into(),
            token: bearer(),
            content_type: Some("application/json"),
            body,
            expect: vec![400],
        })
}

/// JSON of the wrong shape or types, unknown commands, impossible plans: 422.
fn wrong_shape() -> impl Strategy<Value = Case> {
    (json_value(), any::<bool>())
        .prop_filter("not something the gateway would send", |(v, plan)| {
            if *plan {
                !sendable_plan(v)
            } else {
                !sendable_command(v)
            }
        })
        .prop_map(|(value, plan)| Case {
            method: if plan { "PUT" } else { "POST" },
            uri: if plan {
                "/api/vehicles/v1/mission"
            } else {
                "/api/vehicles/v1/commands"
            }
            .into(),
            token: bearer(),
            content_type: Some("application/json"),
            body: value.to_string().into_bytes(),
            expect: vec![422],
        })
}

/// A valid plan with one field made wrong: a type, NaN as text, an impossible depth: 422.
fn spoiled_plan() -> impl Strategy<Value = Case> {
    let field = prop_oneof![
        Just("/plan_id"),
        Just("/waypoints"),
        Just("/waypoints/0/lat"),
        Just("/waypoints/0/lon"),
        Just("/waypoints/0/depth_m"),
        Just("/waypoints/0/speed_mps"),
        Just("/waypoints/0/sensors"),
    ];
    let bad = prop_oneof![
        Just(Value::from("NaN")),
        Just(Value::from(-1.0e308)),
        Just(Value::from(1.0e308)),
        Just(Value::Null),
        Just(Value::from(true)),
        Just(serde_json::json!({"nested": [1, 2]})),
    ];
    // Each spoils the plan: a wrong type, or a number no limit allows.
    (field, bad)
        .prop_filter_map("a plan it spoils", |(field, bad)| {
            if field == "/plan_id" && bad.is_string() {
                return None; // "NaN" is a fine plan id
            }
            let mut plan: Value = serde_json::from_str(&plan_json("p")).ok()?;
            *plan.pointer_mut(field)? = bad;
            Some(plan)
        })
        .prop_map(|plan| Case {
            method: "PUT",
            uri: "/api/vehicles/v1/mission".into(),
            token: bearer(),
            content_type: Some("application/json"),
            body: plan.to_string().into_bytes(),
            expect: vec![422],
        })
}

/// Bodies over the 256 KiB limit: 413, valid JSON or not.
fn huge_body() -> impl Strategy<Value = Case> {
    (256 * 1024 + 1..1024 * 1024usize, any::<bool>()).prop_map(|(size, json)| {
        let body = if json {
            let mut b = br#"{"command": "start", "pad": ""#.to_vec();
            b.resize(size, b'a');
            b.extend_from_slice(b"\"}");
            b
        } else {
            vec![b'{'; size]
        };
        Case {
            method: "POST",
            uri: "/api/vehicles/v1/commands".into(),
            token: bearer(),
            content_type: Some("application/json"),
            body,
            expect: vec![413],
        }
    })
}

/// Percent-encode every byte of `text` for a path segment.
fn encoded(text: &str) -> String {
    text.bytes().map(|b| format!("%{b:02X}")).collect()
}

/// Ids outside the grammar, with a token: 400 on every vehicle endpoint.
fn hostile_id() -> impl Strategy<Value = Case> {
    let id = prop_oneof![
        "[A-Za-z0-9_-]{65,200}",
        ".{0,10}[^A-Za-z0-9_-].{0,10}",
        Just("..".to_string()),
        Just("*".to_string()),
        Just("a/b".to_string()),
        Just("**".to_string()),
        Just("$".to_string()),
    ]
    .prop_filter("not a valid id", |id| {
        !id.is_empty() && validate_vehicle_id(id).is_err()
    });
    let endpoint = prop_oneof![
        Just(("POST", "/commands")),
        Just(("PUT", "/mission")),
        Just(("GET", "")),
        Just(("GET", "/farm")),
        Just(("GET", "/missions")),
        Just(("GET", "/track")),
    ];
    (id, endpoint).prop_map(|(id, (method, tail))| {
        let body = if tail == "/mission" {
            plan_json("p")
        } else {
            r#"{"command": "start"}"#.into()
        };
        Case {
            method,
            uri: format!("/api/vehicles/{}{tail}", encoded(&id)),
            token: bearer(),
            content_type: Some("application/json"),
            body: body.into_bytes(),
            expect: vec![400],
        }
    })
}

/// Well-formed ids of vehicles nobody has seen: 404.
fn unknown_id() -> impl Strategy<Value = Case> {
    let endpoint = prop_oneof![
        Just(("POST", "/commands")),
        Just(("PUT", "/mission")),
        Just(("GET", "")),
        Just(("GET", "/farm")),
        Just(("GET", "/missions")),
        Just(("GET", "/track")),
    ];
    ("[A-Za-z0-9_-]{1,64}", endpoint)
        .prop_filter("not the known vehicle", |(id, _)| id != "v1")
        .prop_map(|(id, (method, tail))| {
            let body = if tail == "/mission" {
                plan_json("p")
            } else {
                r#"{"command": "stop"}"#.into()
            };
            Case {
                method,
                uri: format!("/api/vehicles/{id}{tail}"),
                token: bearer(),
                content_type: Some("application/json"),
                body: body.into_bytes(),
                expect: vec![404],
            }
        })
}

/// Valid requests without the right token: 401.
fn bad_token() -> impl Strategy<Value = Case> {
    let token = prop_oneof![
        Just(None),
        Just(Some(format!("bearer {TOKEN}"))),
        Just(Some(TOKEN.to_string())),
        Just(Some(format!("Bearer {TOKEN}x"))),
        Just(Some("Bearer ".to_string())),
        "[ -~]{0,80}".prop_map(|t| Some(format!("Bearer {t}"))),
    ]
    .prop_filter("not the token", |t| {
        t.as_deref() != Some(&format!("Bearer {TOKEN}"))
    });
    (token, any::<bool>()).prop_map(|(token, plan)| Case {
        method: if plan { "PUT" } else { "POST" },
        uri: if plan {
            "/api/vehicles/v1/mission"
        } else {
            "/api/vehicles/v1/commands"
        }
        .into(),
        token,
        content_type: Some("application/json"),
        body: if plan {
            plan_json("p")
        } else {
            r#"{"command": "abort"}"#.into()
        }
        .into_bytes(),
        expect: vec![401],
    })
}

/// Path tricks and wrong methods, with a token: a 4xx that names the problem.
fn path_trick() -> impl Strategy<Value = Case> {
    let uri = prop_oneof![
        Just("/api/vehicles/v1/../events"),
        Just("/api/vehicles/v1/commands/"),
        Just("/api//vehicles/v1/commands"),
        Just("/api/vehicles/v1%2Fcommands"),
        Just("/api/vehicles/v1/commands/../mission"),
        Just("/api/vehicles/%2e%2e/commands"),
        Just("/api/vehicles/v1/commands?command=start"),
        Just("/api/events?limit=-1"),
        Just("/api/events?after=abc"),
        Just("/api/vehicles/v1/track?since=NaN%20or%201"),
        Just("/api/vehicles/v1/farm?format=../../etc/passwd"),
        Just("/api/openapi.json/../vehicles"),
    ];
    let method = prop_oneof![Just("POST"), Just("PUT"), Just("DELETE"), Just("GET")];
    (uri, method).prop_map(|(uri, method)| Case {
        method,
        uri: uri.into(),
        token: bearer(),
        content_type: Some("application/json"),
        body: b"{}".to_vec(),
        expect: vec![400, 404, 405, 422],
    })
}

/// Bodies not declared JSON: 415.
fn not_declared_json() -> impl Strategy<Value = Case> {
    prop_oneof![
        Just(None),
        Just(Some("text/plain")),
        Just(Some("application/x-www-form-urlencoded"))
    ]
    .prop_map(|content_type| Case {
        method: "POST",
        uri: "/api/vehicles/v1/commands".into(),
        token: bearer(),
        content_type,
        body: br#"{"command": "start"}"#.to_vec(),
        expect: vec![415],
    })
}

fn check_all(name: &str, cases: u32, strategy: impl Strategy<Value = Case>) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    let (gw, vehicle) = runtime.block_on(async {
        let gw = Gateway::in_memory().await;
        let vehicle = FakeVehicle::start(&gw.state.session, "v1", Arc::new(|| {})).await;
        gw.state.fleet.set_online("v1", true);
        // One accepted revision, so "unchanged" has something to keep.
        let body = plan_json("kept");
        let (status, _, _) = gw
            .send(with_body(
                authed("PUT", "/api/vehicles/v1/mission", &body),
                body,
            ))
            .await;
        assert_eq!(status, StatusCode::OK);
        (gw, vehicle)
    });
    let before = gw.lasting_state();
    let hits = vehicle.hits();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        // The invariants span cases (what reached the vehicle so far): report the first failure.
        max_shrink_iters: 0,
        ..Config::default()
    });
    let result = runner.run(&strategy, |case| {
        let (status, body, _) = runtime.block_on(gw.send(case.request()));
        let error = body["error"].as_str().unwrap_or("");
        if !case.expect.contains(&status.as_u16()) || error.is_empty() {
            return Err(TestCaseError::fail(format!(
                "{} {}: got {status} {body}, expected one of {:?}",
                case.method, case.uri, case.expect
            )));
        }
        prop_assert!(error.len() < 1000, "a short message: {error}");
        prop_assert_eq!(vehicle.hits(), hits, "nothing reached the vehicle");
        prop_assert_eq!(&gw.lasting_state(), &before, "nothing lasting changed");
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    for entry in gw.trail() {
        assert!(
            entry.vehicle_id.is_empty() || validate_vehicle_id(&entry.vehicle_id).is_ok(),
            "{name}: a refused id was stored: {:?}",
            entry.vehicle_id
        );
    }
}

#[test]
fn malformed_json_is_400() {
    check_all("malformed JSON", 200, malformed_json());
}

#[test]
fn wrong_shapes_and_types_are_422() {
    check_all("wrong shape", 300, wrong_shape());
    check_all("spoiled plan", 100, spoiled_plan());
}

#[test]
fn huge_bodies_are_413() {
    check_all("huge body", 24, huge_body());
}

#[test]
fn hostile_ids_are_400_and_unknown_ids_404() {
    check_all("hostile id", 200, hostile_id());
    check_all("unknown id", 100, unknown_id());
}

#[test]
fn missing_and_wrong_tokens_are_401() {
    check_all("bad token", 100, bad_token());
}

#[test]
fn path_tricks_and_undeclared_bodies_are_refused() {
    check_all("path trick", 100, path_trick());
    check_all("not declared JSON", 20, not_declared_json());
}
