//! The layout ARCHITECTURE.md promises, checked on the workspace's resolved dependency graph
//! (`cargo metadata`): the autonomy cannot reach the simulator, the simulator cannot reach the
//! autonomy, and the shore reaches the vehicle's insides only through the composition its
//! `--sim` vehicles use. A dependency added against these rules fails here, naming the path.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::process::Command;

use serde_json::Value;

/// The workspace's normal (non-dev, non-build) dependency graph: package name -> direct deps.
fn normal_dependency_graph() -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../Cargo.toml");
    // The resolve for this machine's platform only: other platforms' dependencies (Android's,
    // Windows') need not be on the machine, and the rules are the same on every platform.
    let host = host_triple();
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--filter-platform",
            &host,
            "--manifest-path",
            manifest,
        ])
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: Value = serde_json::from_slice(&out.stdout).expect("cargo metadata is JSON");
    let names: BTreeMap<&str, &str> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| {
            (
                p["id"].as_str().expect("id"),
                p["name"].as_str().expect("name"),
            )
        })
        .collect();
    let mut graph = BTreeMap::new();
    for node in meta["resolve"]["nodes"].as_array().expect("resolve.nodes") {
        let name = names[node["id"].as_str().expect("node id")].to_string();
        let deps: BTreeSet<String> = node["deps"]
            .as_array()
            .expect("deps")
            .iter()
            .filter(|d| {
                d["dep_kinds"]
                    .as_array()
                    .is_some_and(|kinds| kinds.iter().any(|k| k["kind"].is_null()))
            })
            .map(|d| names[d["pkg"].as_str().expect("dep pkg")].to_string())
            .collect();
        graph.insert(name, deps);
    }
    graph
}

/// The host's target triple, as `rustc -vV` names it.
fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .arg("-vV")
        .output()
        .expect("rustc -vV runs");
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .expect("rustc -vV names the host")
        .trim()
        .to_string()
}

/// A path of normal dependencies from `from` to `to` that does not pass through `avoiding`.
fn path_between(
    graph: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    to: &str,
    avoiding: &[&str],
) -> Option<Vec<String>> {
    let mut came_from: BTreeMap<String, String> = BTreeMap::new();
    let mut queue = VecDeque::from([from.to_string()]);
    let mut seen = BTreeSet::from([from.to_string()]);
    while let Some(at) = queue.pop_front() {
        if at == to {
            let mut path = vec![at.clone()];
            let mut cur = at;
            while let Some(prev) = came_from.get(&cur) {
                path.push(prev.clone());
                cur = prev.clone();
            }
            path.reverse();
            return Some(path);
        }
        for next in graph.get(&at).into_iter().flatten() {
            if avoiding.contains(&next.as_str()) || !seen.insert(next.clone()) {
                continue;
            }
            came_from.insert(next.clone(), at.clone());
            queue.push_back(next.clone());
        }
    }
    None
}

fn assert_no_path(
    graph: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    to: &str,
    avoiding: &[&str],
) {
    if let Some(path) = path_between(graph, from, to, avoiding) {
        panic!(
            "{from} must not reach {to}, but does: {}",
            path.join(" -> ")
        );
    }
}

#[test]
fn the_autonomy_cannot_reach_the_simulator_or_the_shell() {
    let graph = normal_dependency_graph();
    for forbidden in ["sim", "vehicle-agent", "gateway", "zenoh", "tokio"] {
        assert_no_path(&graph, "autonomy", forbidden, &[]);
    }
    assert!(
        graph["autonomy"].contains("hardware"),
        "the autonomy sees the vehicle through `hardware`"
    );
}

#[test]
fn the_simulator_cannot_reach_the_autonomy() {
    let graph = normal_dependency_graph();
    for forbidden in ["autonomy", "vehicle-agent", "gateway", "zenoh", "tokio"] {
        assert_no_path(&graph, "sim", forbidden, &[]);
    }
    assert!(
        graph["sim"].contains("hardware"),
        "the simulator implements `hardware`"
    );
}

#[test]
fn the_hardware_interface_and_the_contract_know_neither_side() {
    let graph = normal_dependency_graph();
    for crate_name in ["hardware", "protocol", "imc", "kelpie-imc", "xtf"] {
        for forbidden in [
            "autonomy",
            "sim",
            "vehicle-agent",
            "gateway",
            "zenoh",
            "tokio",
        ] {
            assert_no_path(&graph, crate_name, forbidden, &[]);
        }
    }
}

#[test]
fn the_shore_reaches_the_vehicle_only_through_the_composition_for_sim() {
    let graph = normal_dependency_graph();
    for insides in ["autonomy", "sim", "hardware"] {
        assert_no_path(&graph, "gateway", insides, &["vehicle-agent"]);
    }
    assert!(
        graph["gateway"].contains("vehicle-agent"),
        "`gateway --sim` hosts vehicles through the composition crate"
    );
}

#[test]
fn a_forbidden_path_is_found_and_named() {
    let graph: BTreeMap<String, BTreeSet<String>> = [
        ("gateway", vec!["vehicle-agent", "protocol"]),
        ("vehicle-agent", vec!["autonomy"]),
        ("protocol", vec!["autonomy"]),
        ("autonomy", vec![]),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(
        path_between(&graph, "gateway", "autonomy", &["vehicle-agent"]),
        Some(vec!["gateway".into(), "protocol".into(), "autonomy".into()])
    );
    assert_eq!(path_between(&graph, "autonomy", "gateway", &[]), None);
}
