//! The view's HTTP server (axum): the page, its script, the frame and robot queries, the
//! controls, and the WebSocket push channel. It runs on a tokio runtime of its own in a
//! background thread, so any source (a blocking embedded run, a ROS node, a player) can feed it.

use super::shared::{ControlRequest, FRAMES_PER_S, Shared};
use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Json, Response};
use axum::routing::{get, post};
use serde_json::{Value, json};
use std::sync::Arc;
use std::time::Duration;

const INDEX: &str = include_str!("web/index.html");
const APP: &str = include_str!("web/app.js");

/// The JSON frame: the scene's, with the source's mode and controls.
fn frame(s: &Shared) -> Value {
    let mut f = s.scene.lock().unwrap_or_else(|e| e.into_inner()).frame();
    f["mode"] = json!(s.mode);
    f["title"] = json!(s.title);
    f["note"] = json!(s.note);
    f["control"] = json!(*s.control());
    f
}

async fn api_frame(State(s): State<Arc<Shared>>) -> Json<Value> {
    Json(frame(&s))
}

async fn api_robot(State(s): State<Arc<Shared>>, Path(id): Path<String>) -> Response {
    let scene = s.scene.lock().unwrap_or_else(|e| e.into_inner());
    let i = match id.as_str() {
        "best" => scene.best(),
        n => n.parse::<usize>().ok(),
    };
    match i.and_then(|i| scene.robot(i)) {
        Some(r) => Json(r).into_response(),
        None => (
            StatusCode::NOT_FOUND,
            format!(
                "robot {id:?}: no such robot (allowed: 0..{} or best)",
                scene.robots()
            ),
        )
            .into_response(),
    }
}

async fn api_control(State(s): State<Arc<Shared>>, Json(r): Json<ControlRequest>) -> Response {
    match s.request(&r) {
        Ok(()) => Json(json!(*s.control())).into_response(),
        Err(e) => (StatusCode::BAD_REQUEST, e).into_response(),
    }
}

async fn ws(State(s): State<Arc<Shared>>, up: WebSocketUpgrade) -> Response {
    up.on_upgrade(move |socket| push(socket, s))
}

/// Sends a frame whenever the scene changed, at most [`FRAMES_PER_S`] a second.
async fn push(mut socket: WebSocket, s: Arc<Shared>) {
    let mut rx = s.version.subscribe();
    let gap = Duration::from_secs_f64(1.0 / FRAMES_PER_S);
    loop {
        let text = frame(&s).to_string();
        if socket.send(Message::Text(text.into())).await.is_err() {
            return;
        }
        tokio::time::sleep(gap).await;
        if rx.changed().await.is_err() {
            return;
        }
    }
}

/// The router over `shared`.
pub fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route(
            "/",
            get(|| async { ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], INDEX) }),
        )
        .route(
            "/app.js",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
                    APP,
                )
            }),
        )
        .route("/api/frame", get(api_frame))
        .route("/api/robot/{id}", get(api_robot))
        .route("/api/control", post(api_control))
        .route("/ws", get(ws))
        .with_state(shared)
}

/// A listening socket on `address:port` (port 0: a free one), refused with the address named.
pub fn bind(address: &str, port: u16) -> anyhow::Result<std::net::TcpListener> {
    let l = std::net::TcpListener::bind((address, port)).map_err(|e| {
        anyhow::anyhow!("--address {address} --port {port}: cannot listen there: {e}")
    })?;
    l.set_nonblocking(true)?;
    Ok(l)
}

/// The page's address on `l`.
pub fn url(l: &std::net::TcpListener) -> String {
    match l.local_addr() {
        Ok(a) => format!("http://{a}/"),
        Err(_) => "http://127.0.0.1/".into(),
    }
}

/// Serves `shared` on `listener` from a background thread (its own tokio runtime) for as
/// long as the process lives.
pub fn spawn(listener: std::net::TcpListener, shared: Arc<Shared>) -> anyhow::Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    std::thread::Builder::new()
        .name("view-server".into())
        .spawn(move || {
            rt.block_on(async move {
                let l = match tokio::net::TcpListener::from_std(listener) {
                    Ok(l) => l,
                    Err(e) => {
                        log::error!("the view's socket: {e}");
                        return;
                    }
                };
                if let Err(e) = axum::serve(l, router(shared)).await {
                    log::error!("the view's server: {e}");
                }
            })
        })?;
    Ok(())
}
