//! The bearer-token check on every request that changes anything, and the bounded audit of the
//! requests that fail it.
//!
//! An unauthenticated request is refused with 401 and audited, but in bounded form, so that
//! nobody can fill the disk or invent vehicles without the token: the row holds the method, the
//! path cut to [`MAX_AUDITED_PATH`] characters, the vehicle id only when it passes the grammar,
//! never the body; and at most [`UNAUTHORIZED_ROWS_PER_WINDOW`] rows are written per
//! [`UNAUTHORIZED_WINDOW`]. Attempts past that are counted, logged once per window, and the count
//! is carried into the next row written (`"not_itemised"` in its request).

use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::extract::{Request, State};
use axum::http::{header, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use protocol::keys::validate_vehicle_id;

use super::audit::{operator_of, unix_now_s};
use super::{ApiError, AppState};
use crate::store::NewAudit;

/// Most characters of an unauthenticated request's path kept in its audit row.
pub const MAX_AUDITED_PATH: usize = 128;
/// Audit rows of unauthenticated requests per window.
pub const UNAUTHORIZED_ROWS_PER_WINDOW: u32 = 10;
/// The window of [`UNAUTHORIZED_ROWS_PER_WINDOW`].
pub const UNAUTHORIZED_WINDOW: Duration = Duration::from_secs(60);

/// Counts unauthenticated attempts and decides which get an audit row.
#[derive(Debug, Default)]
pub struct UnauthorizedLog {
    state: Mutex<Window>,
}

#[derive(Debug, Default)]
struct Window {
    start: Option<Instant>,
    written: u32,
    /// Attempts not itemised since the last row written.
    not_itemised: u64,
    total: u64,
}

/// Whether an attempt gets its own row.
#[derive(Debug, PartialEq, Eq)]
pub enum Admit {
    /// Write a row; it carries this many earlier attempts that got none.
    Row { not_itemised: u64 },
    /// Only counted; `first` when it is the first one of its window left out.
    Counted { first: bool },
}

impl UnauthorizedLog {
    /// Count an attempt at `now`.
    pub fn admit(&self, now: Instant) -> Admit {
        let mut w = self.state.lock().unwrap_or_else(|p| p.into_inner());
        w.total += 1;
        let expired = w
            .start
            .is_none_or(|start| now.saturating_duration_since(start) >= UNAUTHORIZED_WINDOW);
        if expired {
            w.start = Some(now);
            w.written = 0;
        }
        if w.written < UNAUTHORIZED_ROWS_PER_WINDOW {
            w.written += 1;
            let not_itemised = std::mem::take(&mut w.not_itemised);
            Admit::Row { not_itemised }
        } else {
            w.not_itemised += 1;
            Admit::Counted {
                first: w.written == UNAUTHORIZED_ROWS_PER_WINDOW && w.not_itemised == 1,
            }
        }
    }

    /// Unauthenticated attempts since the gateway started.
    pub fn total(&self) -> u64 {
        self.state.lock().unwrap_or_else(|p| p.into_inner()).total
    }
}

/// Refuse (401) a request that changes something without the bearer token.
pub async fn require_token(
    State(state): State<AppState>,
    request: Request,
    next: Next,
) -> Response {
    let changes_something = !matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    );
    if changes_something {
        let header = request
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok());
        if !crate::auth::bearer_matches(header, &state.token) {
            audit_unauthorized(&state, &request);
            return ApiError::new(StatusCode::UNAUTHORIZED, "missing or wrong bearer token")
                .into_response();
        }
    }
    next.run(request).await
}

fn audit_unauthorized(state: &AppState, request: &Request) {
    let not_itemised = match state.unauthorized.admit(Instant::now()) {
        Admit::Row { not_itemised } => not_itemised,
        Admit::Counted { first } => {
            if first {
                tracing::warn!(
                    "more than {UNAUTHORIZED_ROWS_PER_WINDOW} unauthenticated requests within {} s: \
                     counting the rest, {} so far since start",
                    UNAUTHORIZED_WINDOW.as_secs(),
                    state.unauthorized.total()
                );
            }
            return;
        }
    };
    let path = request.uri().path();
    let vehicle = path
        .strip_prefix("/vehicles/")
        .and_then(|rest| rest.split('/').next())
        .filter(|id| validate_vehicle_id(id).is_ok())
        .unwrap_or("");
    let mut request_json = serde_json::json!({
        "method": request.method().as_str(),
        "path": cut(path, MAX_AUDITED_PATH),
    });
    let mut effect = "refused: missing or wrong bearer token".to_string();
    if not_itemised > 0 {
        request_json["not_itemised"] = not_itemised.into();
        effect.push_str(&format!(
            "; {not_itemised} earlier unauthenticated requests were refused without a row each"
        ));
    }
    let who = operator_of(request.headers());
    let entry = NewAudit {
        time_unix_s: unix_now_s(),
        gateway: &state.gateway_name,
        who: &who,
        vehicle_id: vehicle,
        action: "unauthorized",
        request: &request_json,
        outcome: "unauthorized",
        answer: None,
        effect: Some(&effect),
    };
    if let Err(e) = state.store.audit(&entry) {
        tracing::error!("could not write the audit trail: {e}");
    }
}

/// `text` cut to at most `max` characters.
fn cut(text: &str, max: usize) -> String {
    text.chars().take(max).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_limited_per_window_and_the_rest_counted_into_the_next_row() {
        let log = UnauthorizedLog::default();
        let t0 = Instant::now();
        for _ in 0..UNAUTHORIZED_ROWS_PER_WINDOW {
            assert_eq!(log.admit(t0), Admit::Row { not_itemised: 0 });
        }
        assert_eq!(log.admit(t0), Admit::Counted { first: true });
        for _ in 0..99 {
            assert_eq!(
                log.admit(t0 + Duration::from_secs(30)),
                Admit::Counted { first: false }
            );
        }
        assert_eq!(
            log.admit(t0 + UNAUTHORIZED_WINDOW),
            Admit::Row { not_itemised: 100 }
        );
        assert_eq!(
            log.admit(t0 + UNAUTHORIZED_WINDOW),
            Admit::Row { not_itemised: 0 }
        );
        assert_eq!(log.total(), u64::from(UNAUTHORIZED_ROWS_PER_WINDOW) + 102);
    }

    #[test]
    fn paths_are_cut_by_characters() {
        assert_eq!(cut("/vehicles/é", 11), "/vehicles/é");
        assert_eq!(cut(&"é".repeat(500), 128).chars().count(), 128);
    }
}
