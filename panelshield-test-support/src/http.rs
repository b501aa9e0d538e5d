//! A minimal HTTP/1.1 server on 127.0.0.1 for tests of HTTP clients: it
//! reads requests with a `Content-Length` body and writes replies. Every
//! server a test starts binds an ephemeral loopback port and stops by
//! itself (after its requests, or a deadline); no traffic leaves the
//! machine.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// Largest request read.
pub const MAX_REQUEST: usize = 4 * 1024 * 1024;

/// One request, as the server saw it.
#[derive(Debug, Default)]
pub struct Request {
    /// `GET`, `POST`, …
    pub method: String,
    /// The request target.
    pub path: String,
    /// Header names lower-cased, in order.
    pub headers: Vec<(String, String)>,
    /// The body (lossily decoded).
    pub body: String,
}

impl Request {
    /// The first header of that (lower-case) name.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// Read one request with a `Content-Length` body (capped at
/// [`MAX_REQUEST`]); `None` when the client closed or sent no request.
pub fn read_request(stream: &mut TcpStream) -> Option<Request> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 8192];
    let head_end = loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i;
        }
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 || buf.len() > MAX_REQUEST {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).into_owned();
    let mut lines = head.split("\r\n");
    let mut request_line = lines.next()?.split(' ');
    let method = request_line.next()?.to_string();
    let path = request_line.next()?.to_string();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    let length: usize = headers
        .iter()
        .find(|(k, _)| k == "content-length")
        .and_then(|(_, v)| v.parse().ok())
        .unwrap_or(0)
        .min(MAX_REQUEST);
    let mut body = buf[head_end + 4..].to_vec();
    while body.len() < length {
        let n = stream.read(&mut chunk).ok()?;
        if n == 0 {
            return None;
        }
        body.extend_from_slice(&chunk[..n]);
    }
    Some(Request {
        method,
        path,
        headers,
        body: String::from_utf8_lossy(&body).into_owned(),
    })
}

/// Write a complete reply (`Connection: close`); errors are ignored (the
/// client may be gone, which its own test observes).
pub fn write_reply(stream: &mut TcpStream, status: u16, content_type: &str, body: &str) {
    let head = format!(
        "HTTP/1.1 {status} {}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        reason(status),
        body.len()
    );
    let _ = stream.write_all(head.as_bytes());
    let _ = stream.write_all(body.as_bytes());
    let _ = stream.flush();
}

/// The reason phrase of a status the tests use.
pub fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        401 => "Unauthorized",
        404 => "Not Found",
        500 => "Internal Server Error",
        _ => "Status",
    }
}

/// A bound loopback listener: `127.0.0.1` on an ephemeral port, non-blocking
/// (accept with [`accept_until`]).
pub fn bind_loopback() -> (TcpListener, u16) {
    let l = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1:0");
    let port = l.local_addr().expect("local addr").port();
    l.set_nonblocking(true).expect("a non-blocking listener");
    (l, port)
}

/// The next connection before `deadline` (blocking, with `read_timeout`
/// on its reads), or `None` when none came or the listener failed.
pub fn accept_until(
    listener: &TcpListener,
    deadline: Instant,
    read_timeout: Duration,
) -> Option<TcpStream> {
    loop {
        match listener.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false).ok()?;
                s.set_read_timeout(Some(read_timeout)).ok()?;
                return Some(s);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if Instant::now() >= deadline {
                    return None;
                }
                thread::sleep(Duration::from_millis(5));
            }
            Err(_) => return None,
        }
    }
}

/// A loopback server that answers up to `max` requests, each with
/// `reply(&request)` as a `200 application/json` body, for at most
/// `lifetime`; it returns how many it answered. The URL is
/// `http://127.0.0.1:PORT`.
pub fn serve_json(
    max: usize,
    lifetime: Duration,
    reply: impl Fn(&Request) -> String + Send + 'static,
) -> (String, JoinHandle<usize>) {
    let (listener, port) = bind_loopback();
    let handle = thread::spawn(move || {
        let deadline = Instant::now() + lifetime;
        let mut served = 0;
        while served < max {
            let Some(mut s) = accept_until(&listener, deadline, Duration::from_secs(5)) else {
                break;
            };
            let Some(req) = read_request(&mut s) else {
                continue;
            };
            write_reply(&mut s, 200, "application/json", &reply(&req));
            served += 1;
        }
        served
    });
    (format!("http://127.0.0.1:{port}"), handle)
}
