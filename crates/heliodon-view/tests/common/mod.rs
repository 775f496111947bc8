//! The live-server harness the integration tests share: a small scene in a temporary folder
//! (with a file beside it that the server must not hand out), the server on a loopback port,
//! raw HTTP requests and WebSocket helpers.
// Each test binary uses its own part of the harness.
#![allow(dead_code)]

use std::net::SocketAddr;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use heliodon_view::{Server, ServerOptions};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::http::HeaderValue;
use tokio_tungstenite::tungstenite::Message;

pub const SCENE: &str = r#"
[camera]
position = [0, 1, 3]
look_at = [0, 0.3, 0]
[film]
width = 16
height = 12
spp = 4
output = "out.exr"
[tonemap]
operator = "pbr-neutral"
exposure = 0.5
params = { desaturation = 0.2 }
[[shape]]
type = "plane"
size = [10, 10]
[[shape]]
type = "sphere"
radius = 0.3
translate = [0, 0.3, 0]
[sky]
model = "preetham"
turbidity = 3
[sun]
latitude_deg = 55.7858
longitude_deg = 12.5233
time = "2026-03-20T12:00:00+01:00"
"#;

/// Samples per pixel after which the test server's views stop refining.
pub const MAX_SPP: u32 = 64;

pub struct Running {
    pub addr: SocketAddr,
    pub token: String,
    pub workers: std::sync::Arc<std::sync::atomic::AtomicUsize>,
    pub dir: tempfile::TempDir,
    _stop: tokio::sync::oneshot::Sender<()>,
}

/// The server on [`SCENE`], refining views up to [`MAX_SPP`].
pub async fn start() -> Running {
    start_scene(SCENE, MAX_SPP).await
}

/// The server on the scene `text`, written to `scene/scene.toml` in a temporary folder,
/// refining views up to `max_spp`.
pub async fn start_scene(text: &str, max_spp: u32) -> Running {
    let dir = tempfile::tempdir().unwrap();
    let scene_dir = dir.path().join("scene");
    std::fs::create_dir(&scene_dir).unwrap();
    std::fs::write(scene_dir.join("scene.toml"), text).unwrap();
    std::fs::write(dir.path().join("secret.hdr"), b"not yours").unwrap();
    let mut options = ServerOptions::new(scene_dir.join("scene.toml"));
    options.max_spp = max_spp;
    let server = Server::bind(&options).unwrap();
    let (addr, token, workers) = (
        server.local_addr(),
        server.token().to_string(),
        server.workers(),
    );
    assert!(addr.ip().is_loopback(), "loopback unless bound elsewhere");
    assert_eq!(
        server.url(),
        format!("http://127.0.0.1:{}/?token={token}", addr.port())
    );
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    tokio::spawn(server.serve(async {
        let _ = stopped.await;
    }));
    Running {
        addr,
        token,
        workers,
        dir,
        _stop: stop,
    }
}

/// One HTTP/1.1 request; the status code and the whole response.
pub async fn http(addr: SocketAddr, path: &str, headers: &[(&str, &str)]) -> (u16, String) {
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    let mut request = format!("GET {path} HTTP/1.1\r\nConnection: close\r\n");
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        request.push_str(&format!("Host: {addr}\r\n"));
    }
    for (k, v) in headers {
        request.push_str(&format!("{k}: {v}\r\n"));
    }
    request.push_str("\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut response = Vec::new();
    stream.read_to_end(&mut response).await.unwrap();
    let text = String::from_utf8_lossy(&response).into_owned();
    let status = text
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, text)
}

pub type Socket =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

pub async fn connect(run: &Running, origin: Option<&str>, token: &str) -> Result<Socket, String> {
    let url = format!("ws://{}/ws?token={token}", run.addr);
    let mut request = url.into_client_request().unwrap();
    if let Some(o) = origin {
        request
            .headers_mut()
            .insert("Origin", HeaderValue::from_str(o).unwrap());
    }
    tokio_tungstenite::connect_async(request)
        .await
        .map(|(s, _)| s)
        .map_err(|e| e.to_string())
}

pub fn origin(run: &Running) -> String {
    format!("http://127.0.0.1:{}", run.addr.port())
}

/// The next text message as JSON (frames skipped), or `None` once the socket closes.
pub async fn next_text(ws: &mut Socket) -> Option<serde_json::Value> {
    loop {
        match tokio::time::timeout(Duration::from_secs(60), ws.next()).await {
            Ok(Some(Ok(Message::Text(t)))) => return Some(serde_json::from_str(&t).unwrap()),
            Ok(Some(Ok(Message::Binary(_) | Message::Ping(_) | Message::Pong(_)))) => {}
            Ok(Some(Ok(Message::Close(_)))) | Ok(Some(Err(_))) | Ok(None) => return None,
            Ok(Some(Ok(Message::Frame(_)))) => {}
            Err(_) => panic!("no message within 60 s"),
        }
    }
}

/// The next binary frame, with its header words.
pub async fn next_frame(ws: &mut Socket) -> (Vec<u32>, Vec<u8>) {
    loop {
        match tokio::time::timeout(Duration::from_secs(60), ws.next()).await {
            Ok(Some(Ok(Message::Binary(b)))) => {
                assert_eq!(&b[..4], b"HLDN");
                let words = (1..8)
                    .map(|i| u32::from_le_bytes(b[4 * i..4 * i + 4].try_into().unwrap()))
                    .collect();
                return (words, b.to_vec());
            }
            Ok(Some(Ok(_))) => {}
            other => panic!("no frame: {other:?}"),
        }
    }
}

pub async fn send_text(ws: &mut Socket, text: String) {
    ws.send(Message::Text(text.into())).await.unwrap();
}

pub fn view(generation: u32, params: &serde_json::Value) -> String {
    serde_json::json!({"type": "view", "generation": generation, "params": params}).to_string()
}
