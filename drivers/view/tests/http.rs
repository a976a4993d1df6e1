//! The server over real HTTP on loopback: assets, the event stream, and the token on every
//! control and answer (refused ones change nothing).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::sync::Arc;
use std::time::Duration;

use teamtree_tree::FlatTree;
use teamtree_view::{Control, Feed, ViewError, ViewServer};

fn feed() -> Arc<Feed> {
    Feed::new(Arc::new(FlatTree::new(
        &teamtree_tree::parse("((PLACE cup)THEN(PLACE apple))").expect("tree"),
    )))
}

fn start(feed: &Arc<Feed>) -> ViewServer {
    ViewServer::start(feed.clone(), "127.0.0.1:0".parse().expect("addr"), false).expect("server")
}

/// One request; (status, headers, body).
fn request(
    s: &ViewServer,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: &str,
) -> (u16, String, String) {
    let mut c = TcpStream::connect(s.addr).expect("connect");
    c.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    let auth = token
        .map(|t| format!("Authorization: Bearer {t}\r\n"))
        .unwrap_or_default();
    write!(
        c,
        "{method} {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("send");
    let mut out = String::new();
    c.read_to_string(&mut out).expect("reply");
    let (head, body) = out.split_once("\r\n\r\n").unwrap_or((&out, ""));
    let status = head
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, head.to_string(), body.to_string())
}

#[test]
fn the_page_and_its_assets_are_served_from_the_binary() {
    let f = feed();
    let s = start(&f);
    let (code, head, body) = request(&s, "GET", "/", None, "");
    assert_eq!(code, 200);
    assert!(
        head.to_ascii_lowercase()
            .contains("content-type: text/html"),
        "{head}"
    );
    assert!(
        body.contains("/app.js") && !body.contains("http"),
        "offline: {body}"
    );
    let (code, head, _) = request(&s, "GET", "/app.js", None, "");
    assert_eq!(code, 200);
    assert!(head.contains("text/javascript"), "{head}");
    assert_eq!(request(&s, "GET", "/nothing", None, "").0, 404);
}

#[test]
fn controls_and_answers_need_the_token() {
    let f = feed();
    let s = start(&f);
    let pause = r#"{"action":"pause"}"#;
    assert_eq!(request(&s, "POST", "/api/control", None, pause).0, 401);
    let wrong = "0".repeat(s.token.len());
    assert_eq!(
        request(&s, "POST", "/api/control", Some(&wrong), pause).0,
        401
    );
    let short = &s.token[..8];
    assert_eq!(
        request(&s, "POST", "/api/control", Some(short), pause).0,
        401
    );
    assert!(
        f.take_controls().is_empty(),
        "refused controls change nothing"
    );
    let (code, _, body) = request(
        &s,
        "POST",
        "/api/control",
        Some(&s.token),
        r#"{"action":"dance"}"#,
    );
    assert_eq!(code, 400);
    assert!(body.contains("dance"), "{body}");
    assert_eq!(
        request(&s, "POST", "/api/control", Some(&s.token), pause).0,
        202
    );
    assert_eq!(f.take_controls(), [Control::Pause]);

    // No open question: nothing to answer.
    let yes = |id: u64| format!(r#"{{"question":{id},"text":"Yes"}}"#);
    assert_eq!(
        request(&s, "POST", "/api/answer", Some(&s.token), &yes(1)).0,
        409
    );
    let id = f.ask("left", "human1", "Should I grab the cup?");
    assert_eq!(request(&s, "POST", "/api/answer", None, &yes(id)).0, 401);
    assert_eq!(
        request(&s, "POST", "/api/answer", Some(&s.token), &yes(id + 1)).0,
        409
    );
    assert!(f.take_controls().is_empty());
    assert_eq!(
        request(&s, "POST", "/api/answer", Some(&s.token), &yes(id)).0,
        202
    );
    assert_eq!(
        f.take_controls(),
        [Control::Answer {
            question: id,
            person: "human1".into(),
            text: "Yes".into()
        }]
    );
    assert_eq!(
        request(&s, "POST", "/api/answer", Some(&s.token), "{not json").0 / 100,
        4
    );
}

#[test]
fn a_view_that_only_watches_refuses_controls() {
    let f = feed();
    f.watch_only();
    let s = start(&f);
    let (code, _, body) = request(
        &s,
        "POST",
        "/api/control",
        Some(&s.token),
        r#"{"action":"stop"}"#,
    );
    assert_eq!(code, 403);
    assert!(body.contains("only watches"), "{body}");
    assert!(f.take_controls().is_empty());
    let (_, _, snap) = request(&s, "GET", "/api/snapshot", None, "");
    assert!(snap.contains(r#""controls":false"#), "{snap}");
}

#[test]
fn the_event_stream_starts_with_a_snapshot_then_each_change() {
    let f = feed();
    let s = start(&f);
    let mut c = TcpStream::connect(s.addr).expect("connect");
    c.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    write!(
        c,
        "GET /api/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n"
    )
    .expect("send");
    let mut r = BufReader::new(c);
    let mut data = Vec::new();
    let mut line = String::new();
    while data.len() < 2 {
        line.clear();
        if r.read_line(&mut line).expect("stream") == 0 {
            break;
        }
        if let Some(d) = line.trim_end().strip_prefix("data: ") {
            let v: serde_json::Value = serde_json::from_str(d).expect("json event");
            data.push(v);
            if data.len() == 1 {
                f.line(1.0, "left", "takes the cup");
            }
        }
    }
    assert_eq!(data[0]["type"], "snapshot");
    assert_eq!(data[0]["tree"]["nodes"].as_array().map(Vec::len), Some(3));
    assert_eq!(data[1]["type"], "line");
    assert_eq!(data[1]["line"]["text"], "takes the cup");
}

/// A page's event stream never ends by itself: stopping the server must not wait for it.
#[test]
fn the_server_stops_while_a_page_is_connected() {
    let f = feed();
    let s = start(&f);
    let mut c = TcpStream::connect(s.addr).expect("connect");
    c.set_read_timeout(Some(Duration::from_secs(5)))
        .expect("timeout");
    write!(c, "GET /api/events HTTP/1.1\r\nHost: x\r\n\r\n").expect("send");
    let mut r = BufReader::new(c);
    let mut line = String::new();
    while !line.starts_with("data: ") {
        line.clear();
        assert!(
            r.read_line(&mut line).expect("stream") > 0,
            "the stream ended"
        );
    }
    let (done, stopped) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        drop(s);
        let _ = done.send(());
    });
    stopped
        .recv_timeout(Duration::from_secs(30))
        .expect("the server stopped with a page connected");
}

#[test]
fn only_loopback_unless_asked() {
    let f = feed();
    match ViewServer::start(f.clone(), "0.0.0.0:0".parse().expect("addr"), false) {
        Err(ViewError::NotLoopback { .. }) => {}
        other => panic!("{:?}", other.map(|s| s.addr)),
    }
    let s = start(&f);
    match ViewServer::start(f, s.addr, false) {
        Err(ViewError::Bind { .. }) => {}
        other => panic!("the port is taken: {:?}", other.map(|s| s.addr)),
    }
}

/// A camera's picture: its latest bytes as image/png (never cached), its number in the
/// snapshot, a 404 naming an unknown camera, a 400 without one.
#[test]
fn a_cameras_latest_picture_is_served_as_png() {
    let f = feed();
    let s = start(&f);
    let get = |path: &str| -> (String, Vec<u8>) {
        let mut c = TcpStream::connect(s.addr).expect("connect");
        c.set_read_timeout(Some(Duration::from_secs(5)))
            .expect("timeout");
        write!(
            c,
            "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
        )
        .expect("send");
        let mut out = Vec::new();
        c.read_to_end(&mut out).expect("reply");
        let at = out
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("a head");
        (
            String::from_utf8_lossy(&out[..at]).to_string(),
            out[at + 4..].to_vec(),
        )
    };
    let (head, body) = get("/api/picture?camera=kinect");
    assert!(head.contains(" 404 "), "{head}");
    assert!(String::from_utf8_lossy(&body).contains("kinect"));
    assert!(get("/api/picture").0.contains(" 400 "));
    let first = b"\x89PNG\r\n\x1a\nfirst".to_vec();
    let second = b"\x89PNG\r\n\x1a\nsecond".to_vec();
    f.picture(1.0, "kinect", first);
    f.picture(1.5, "kinect", second.clone());
    let (head, body) = get("/api/picture?camera=kinect&seq=2");
    let lower = head.to_ascii_lowercase();
    assert!(
        lower.contains("content-type: image/png") && lower.contains("no-store"),
        "{head}"
    );
    assert_eq!(body, second, "the latest picture");
    assert_eq!(f.snapshot()["pictures"]["kinect"], 2);
}
