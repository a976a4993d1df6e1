//! The HTTP side (axum on a tokio runtime of its own thread): the page and its assets, the
//! feed as server-sent events, and the two things a page may send back, controls and answers,
//! both only with the token printed on start. Viewing needs no token.
//!
//! Routes: `GET /` (the page), `GET /app.js`, `GET /style.css`, `GET /api/snapshot` (the
//! present as one JSON document), `GET /api/events` (server-sent events: a snapshot, then every
//! change), `POST /api/control` (`{"action": "pause" | "resume" | "stop"}`), `POST /api/answer`
//! (`{"question": ID, "text": "Yes"}`), `GET /api/seek?t=S` (a replay shown at S seconds), `GET /api/levels?agent=A` (A's activation
//! level and potential per node, when the team says them), `GET /api/picture?camera=C` (C's
//! latest frame with what perception found drawn on it, PNG). Controls and answers carry `Authorization: Bearer TOKEN`;
//! a wrong or missing token gets 401 and changes nothing.

use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::thread::JoinHandle;

use axum::extract::{Query, State};
use axum::http::{header, HeaderMap, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use futures_util::stream::{self, Stream, StreamExt};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::{broadcast, oneshot};

use crate::assets;
use crate::feed::{Control, Feed};
use crate::ViewError;

#[derive(Clone)]
struct App {
    feed: Arc<Feed>,
    token: Arc<str>,
}

/// A running server; dropping it stops it.
pub struct ViewServer {
    /// Where it listens (the port is the one the system gave when asked for 0).
    pub addr: SocketAddr,
    /// What controls and answers must carry.
    pub token: String,
    shutdown: Option<oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl ViewServer {
    /// The page's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// Serve `feed` on `addr`. Anything but a loopback address needs `allow_remote` (the page
    /// shows the lab, and the token travels in clear over plain HTTP).
    pub fn start(
        feed: Arc<Feed>,
        addr: SocketAddr,
        allow_remote: bool,
    ) -> Result<ViewServer, ViewError> {
        let token = new_token()?;
        let app = App {
            feed,
            token: Arc::from(token.as_str()),
        };
        ViewServer::serve(router(app), addr, allow_remote, token)
    }

    /// Serve any `routes` on `addr` as the view is served (its own thread and runtime,
    /// loopback unless `allow_remote`, stopped when dropped); `token` is what the routes ask
    /// for (e.g. a study's questionnaire pages under `/study/TOKEN/`).
    pub fn serve(
        routes: Router,
        addr: SocketAddr,
        allow_remote: bool,
        token: String,
    ) -> Result<ViewServer, ViewError> {
        if !addr.ip().is_loopback() && !allow_remote {
            return Err(ViewError::NotLoopback { addr });
        }
        let listener =
            std::net::TcpListener::bind(addr).map_err(|source| ViewError::Bind { addr, source })?;
        let addr = listener
            .local_addr()
            .map_err(|source| ViewError::Bind { addr, source })?;
        listener
            .set_nonblocking(true)
            .map_err(|source| ViewError::Bind { addr, source })?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_io()
            .enable_time()
            .thread_name("teamtree-view")
            .build()
            .map_err(|source| ViewError::Runtime { source })?;
        let (tx, rx) = oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("teamtree-view".into())
            .spawn(move || {
                runtime.block_on(async move {
                    let listener = match tokio::net::TcpListener::from_std(listener) {
                        Ok(l) => l,
                        Err(e) => {
                            tracing::error!("the live view cannot listen: {e}");
                            return;
                        }
                    };
                    // Stop at once when told: a page's event stream never ends by itself,
                    // so waiting for open connections would keep the caller from exiting.
                    tokio::select! {
                        served = axum::serve(listener, routes) => {
                            if let Err(e) = served {
                                tracing::error!("the live view stopped: {e}");
                            }
                        }
                        _ = rx => {}
                    }
                });
                // Open event streams end with the runtime.
                runtime.shutdown_background();
            })
            .map_err(|source| ViewError::Runtime { source })?;
        Ok(ViewServer {
            addr,
            token,
            shutdown: Some(tx),
            thread: Some(thread),
        })
    }
}

impl Drop for ViewServer {
    fn drop(&mut self) {
        if let Some(tx) = self.shutdown.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// 128 random bits, hex.
fn new_token() -> Result<String, ViewError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| ViewError::Token {
        reason: e.to_string(),
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

fn router(app: App) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", assets::INDEX) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", assets::APP) }),
        )
        .route(
            "/style.css",
            get(|| async { asset("text/css; charset=utf-8", assets::STYLE) }),
        )
        .route("/api/snapshot", get(snapshot))
        .route("/api/events", get(events))
        .route("/api/seek", get(seek))
        .route("/api/levels", get(levels))
        .route("/api/picture", get(picture))
        .route("/api/control", post(control))
        .route("/api/answer", post(answer))
        .with_state(app)
}

fn asset(kind: &'static str, body: &'static str) -> Response {
    (
        [
            (header::CONTENT_TYPE, kind),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

async fn snapshot(State(app): State<App>) -> Json<serde_json::Value> {
    Json(app.feed.snapshot())
}

/// A snapshot, then every change; a page that falls behind gets a fresh snapshot.
async fn events(State(app): State<App>) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    let (first, rx) = app.feed.snapshot_and_subscribe();
    let feed = app.feed.clone();
    let head = stream::once(async move { Ok(Event::default().data(first.to_string())) });
    let tail = stream::unfold((rx, feed), |(mut rx, feed)| async move {
        let data = match rx.recv().await {
            Ok(e) => e.to_string(),
            Err(broadcast::error::RecvError::Lagged(_)) => feed.snapshot().to_string(),
            Err(broadcast::error::RecvError::Closed) => return None,
        };
        Some((Ok(Event::default().data(data)), (rx, feed)))
    });
    Sse::new(head.chain(tail)).keep_alive(KeepAlive::default())
}

#[derive(Deserialize)]
struct SeekQuery {
    t: f64,
}

/// A replay shown at another time (viewing: no token).
async fn seek(
    State(app): State<App>,
    query: Result<Query<SeekQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let Ok(Query(q)) = query else {
        return refuse(StatusCode::BAD_REQUEST, "expected ?t=SECONDS");
    };
    if app.feed.seek(q.t) {
        (StatusCode::OK, Json(json!({ "t": q.t }))).into_response()
    } else {
        refuse(StatusCode::CONFLICT, "a live team cannot be moved in time")
    }
}

#[derive(Deserialize)]
struct LevelsQuery {
    agent: String,
}

/// One agent's activation level and potential per node (`[[level, potential], ...]`).
async fn levels(
    State(app): State<App>,
    query: Result<Query<LevelsQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let Ok(Query(q)) = query else {
        return refuse(StatusCode::BAD_REQUEST, "expected ?agent=NAME");
    };
    match app.feed.levels(&q.agent) {
        Some(l) => (StatusCode::OK, Json(json!(l))).into_response(),
        None => refuse(
            StatusCode::NOT_FOUND,
            &format!("no activation known for '{}'", q.agent),
        ),
    }
}

#[derive(Deserialize)]
struct PictureQuery {
    camera: String,
}

/// A camera's latest picture (PNG) with what perception found drawn on it.
async fn picture(
    State(app): State<App>,
    query: Result<Query<PictureQuery>, axum::extract::rejection::QueryRejection>,
) -> Response {
    let Ok(Query(q)) = query else {
        return refuse(StatusCode::BAD_REQUEST, "expected ?camera=NAME");
    };
    match app.feed.image(&q.camera) {
        Some(png) => (
            [
                (header::CONTENT_TYPE, "image/png"),
                (header::CACHE_CONTROL, "no-store"),
            ],
            png.to_vec(),
        )
            .into_response(),
        None => refuse(
            StatusCode::NOT_FOUND,
            &format!("no picture from camera '{}'", q.camera),
        ),
    }
}

fn authorised(app: &App, headers: &HeaderMap) -> bool {
    let given = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .unwrap_or("");
    // Constant-time: the comparison does not tell how much of a guess was right.
    let (a, b) = (given.as_bytes(), app.token.as_bytes());
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The one check before a control or an answer (`what`): the token, then whether anyone here
/// acts on it. `None`: go on.
fn admit(app: &App, headers: &HeaderMap, what: &str) -> Option<Response> {
    if !authorised(app, headers) {
        return Some(refuse(
            StatusCode::UNAUTHORIZED,
            &format!("{what} needs the token printed on start"),
        ));
    }
    if !app.feed.controlled() {
        return Some(refuse(
            StatusCode::FORBIDDEN,
            &format!("this view only watches: {what} goes where the team runs"),
        ));
    }
    None
}

fn refuse(status: StatusCode, why: &str) -> Response {
    (status, Json(json!({ "error": why }))).into_response()
}

#[derive(Deserialize)]
struct ControlBody {
    action: String,
}

async fn control(
    State(app): State<App>,
    headers: HeaderMap,
    body: Option<Json<ControlBody>>,
) -> Response {
    if let Some(refused) = admit(&app, &headers, "a control") {
        return refused;
    }
    let Some(Json(body)) = body else {
        return refuse(
            StatusCode::BAD_REQUEST,
            "expected {\"action\": \"pause\" | \"resume\" | \"stop\"}",
        );
    };
    let c = match body.action.as_str() {
        "pause" => Control::Pause,
        "resume" => Control::Resume,
        "stop" => Control::Stop,
        other => {
            return refuse(
                StatusCode::BAD_REQUEST,
                &format!("unknown action '{other}' (pause, resume or stop)"),
            )
        }
    };
    app.feed.push_control(c);
    (
        StatusCode::ACCEPTED,
        Json(json!({ "accepted": body.action })),
    )
        .into_response()
}

#[derive(Deserialize)]
struct AnswerBody {
    question: u64,
    text: String,
}

async fn answer(
    State(app): State<App>,
    headers: HeaderMap,
    body: Option<Json<AnswerBody>>,
) -> Response {
    if let Some(refused) = admit(&app, &headers, "an answer") {
        return refused;
    }
    let Some(Json(body)) = body else {
        return refuse(
            StatusCode::BAD_REQUEST,
            "expected {\"question\": ID, \"text\": \"...\"}",
        );
    };
    let text = body.text.trim();
    if text.is_empty() || text.len() > 200 {
        return refuse(StatusCode::BAD_REQUEST, "an answer is 1 to 200 characters");
    }
    match app.feed.question() {
        Some(q) if q.id == body.question => {
            app.feed.push_control(Control::Answer {
                question: q.id,
                person: q.person.clone(),
                text: text.to_string(),
            });
            (
                StatusCode::ACCEPTED,
                Json(json!({ "question": q.id, "text": text })),
            )
                .into_response()
        }
        _ => refuse(
            StatusCode::CONFLICT,
            &format!("question {} is not open", body.question),
        ),
    }
}
