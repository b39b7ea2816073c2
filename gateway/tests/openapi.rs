//! The generated OpenAPI document: valid OpenAPI 3.1, served as generated, and in step with the
//! router (the two come from one route table; here every documented operation is answered by
//! its handler, not by the API's fallback, and undocumented paths are not served).

mod support;

use std::collections::BTreeSet;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use serde_json::Value;
use support::{Gateway, TOKEN};

const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

fn document() -> Value {
    serde_json::from_str(gateway::http::openapi::document_json()).expect("the document is JSON")
}

/// Every `$ref` anywhere in `value`.
fn refs<'a>(value: &'a Value, out: &mut Vec<&'a str>) {
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                if key == "$ref" {
                    if let Some(r) = v.as_str() {
                        out.push(r);
                    }
                }
                refs(v, out);
            }
        }
        Value::Array(items) => items.iter().for_each(|v| refs(v, out)),
        _ => {}
    }
}

fn operations(doc: &Value) -> Vec<(String, String, Value)> {
    let mut ops = Vec::new();
    for (path, item) in doc["paths"].as_object().expect("paths") {
        for method in METHODS {
            if let Some(op) = item.get(method) {
                ops.push((path.clone(), method.to_string(), op.clone()));
            }
        }
    }
    ops
}

#[test]
fn the_document_is_valid_openapi_3() {
    let text = gateway::http::openapi::document_json();
    let spec = oas3::from_json(text).expect("parses as an OpenAPI 3.1 document");
    let version = spec
        .validate_version()
        .expect("a supported OpenAPI version");
    assert_eq!(version.major, 3);
    let doc = document();
    assert!(!doc["info"]["title"].as_str().unwrap_or("").is_empty());
    assert!(!doc["info"]["version"].as_str().unwrap_or("").is_empty());
    // Every reference resolves.
    let mut all = Vec::new();
    refs(&doc, &mut all);
    assert!(!all.is_empty());
    for r in all {
        let pointer = r
            .strip_prefix('#')
            .unwrap_or_else(|| panic!("external ref {r}"));
        assert!(doc.pointer(pointer).is_some(), "unresolved {r}");
    }
    let mut ids = BTreeSet::new();
    for (path, method, op) in operations(&doc) {
        assert!(path.starts_with("/api/"), "{path}");
        let id = op["operationId"]
            .as_str()
            .unwrap_or_else(|| panic!("{method} {path}: no operationId"));
        assert!(ids.insert(id.to_string()), "operationId {id} twice");
        assert!(
            op["responses"].as_object().is_some_and(|r| !r.is_empty()),
            "{method} {path}: no responses"
        );
        // Every path template parameter is declared, in the path, required.
        for name in path.split('{').skip(1).filter_map(|s| s.split('}').next()) {
            let declared = op["parameters"]
                .as_array()
                .into_iter()
                .flatten()
                .any(|p| p["name"] == name && p["in"] == "path" && p["required"] == true);
            assert!(
                declared,
                "{method} {path}: path parameter {name} not declared"
            );
        }
        // Whatever changes something names the bearer scheme, which is defined.
        if method != "get" {
            assert_eq!(
                op["security"][0]["bearer"],
                Value::Array(vec![]),
                "{method} {path}"
            );
        }
    }
    assert_eq!(
        doc["components"]["securitySchemes"]["bearer"]["scheme"],
        "bearer"
    );
    // The plan body is the protocol's own type, both of its shapes.
    let plan = &doc["components"]["schemas"]["MissionPlan"];
    assert!(plan.is_object(), "{plan}");
    let plan_text = plan.to_string();
    assert!(
        doc["components"]["schemas"]["PlanBody"]
            .to_string()
            .contains("waypoints")
            || plan_text.contains("waypoints"),
        "{plan_text}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_documented_operation_is_served_and_nothing_else_is() {
    let gw = Gateway::in_memory().await;
    gw.state.fleet.set_online("v1", false);
    let doc = document();
    let mut served = BTreeSet::new();
    for (path, method, _) in operations(&doc) {
        let uri = path
            .replace("{id}", "v1")
            .replace("{z}", "1")
            .replace("{x}", "0")
            .replace("{y}", "0");
        let request = Request::builder()
            .method(method.to_uppercase().as_str())
            .uri(uri.as_str())
            .header("authorization", format!("Bearer {TOKEN}"))
            .header("content-type", "application/json")
            .body(Body::from("{}"))
            .expect("request");
        let (status, body, _) = gw.send(request).await;
        assert_ne!(
            status,
            StatusCode::METHOD_NOT_ALLOWED,
            "{method} {uri}: {body}"
        );
        assert_ne!(
            body["error"], "no such API endpoint",
            "{method} {uri} is documented, not served"
        );
        served.insert(format!("{method} {path}"));
    }
    assert_eq!(served.len(), 28, "{served:?}");
    for (method, uri) in [
        ("GET", "/api/vehicle"),
        ("GET", "/api/vehicles/v1/secrets"),
        ("DELETE", "/api/events"),
    ] {
        let request = Request::builder()
            .method(method)
            .uri(uri)
            .header("authorization", format!("Bearer {TOKEN}"))
            .body(Body::empty())
            .expect("request");
        let (status, _, _) = gw.send(request).await;
        assert!(
            status == StatusCode::NOT_FOUND || status == StatusCode::METHOD_NOT_ALLOWED,
            "{method} {uri} is not documented, yet served: {status}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_served_document_is_the_generated_one() {
    let gw = Gateway::in_memory().await;
    let request = Request::builder()
        .uri("/api/openapi.json")
        .body(Body::empty())
        .expect("request");
    let (status, body, headers) = gw.send(request).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(headers["content-type"], "application/json");
    assert_eq!(body, document());
}
