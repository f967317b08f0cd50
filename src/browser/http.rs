//! The smallest HTTP/1.1 server the page needs, on 127.0.0.1 only: `GET /`, `GET /job`,
//! `GET /blob/NAME`, `POST /post/NAME` and `POST /done`, one request per connection
//! (the playground's static files, [`Server::start_site`], take the `GET`s instead)
//! (`Connection: close`). Every connection gets a thread and a read timeout, so a connection
//! Chromium opens ahead of time and never uses cannot hold up the others.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use super::{Served, PAGE};

/// Largest request body accepted (a read-back image is width x height x 4 bytes).
const MAX_BODY: usize = 4096 * 4096 * 4;

/// Static files by path (`/index.html`): content type and bytes.
pub(super) type Files = HashMap<String, (&'static str, Vec<u8>)>;

pub(super) struct Server {
    port: u16,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    posts: Arc<Mutex<HashMap<String, Vec<u8>>>>,
    done: Receiver<serde_json::Value>,
}

impl Server {
    pub(super) fn start(served: Served) -> std::io::Result<Server> {
        Server::listen(0, served, Files::new())
    }

    /// Serves `files` on `port` (0: the system picks one); `GET /` is `/index.html`.
    pub(super) fn start_site(port: u16, files: Files) -> std::io::Result<Server> {
        Server::listen(port, Served::default(), files)
    }

    fn listen(port: u16, served: Served, files: Files) -> std::io::Result<Server> {
        // Port 0: the system picks a free port, which this process owns until it drops the
        // listener.
        let listener = TcpListener::bind(("127.0.0.1", port))?;
        listener.set_nonblocking(true)?;
        let port = listener.local_addr()?.port();
        let stop = Arc::new(AtomicBool::new(false));
        let posts = Arc::new(Mutex::new(HashMap::new()));
        let (tx, done) = mpsc::channel();
        let served = Arc::new((served, files));
        let thread = {
            let (stop, posts) = (stop.clone(), posts.clone());
            std::thread::spawn(move || accept_loop(listener, &stop, served, posts, tx))
        };
        Ok(Server {
            port,
            stop,
            thread: Some(thread),
            posts,
            done,
        })
    }

    pub(super) fn port(&self) -> u16 {
        self.port
    }

    /// The page's result, once it has posted it.
    pub(super) fn done(&self) -> Option<serde_json::Value> {
        self.done.try_recv().ok()
    }

    /// How many blobs the page has posted so far whose names `matches`.
    pub(super) fn posted(&self, matches: impl Fn(&str) -> bool) -> usize {
        let posts = self.posts.lock().unwrap_or_else(|p| p.into_inner());
        posts.keys().filter(|k| matches(k)).count()
    }

    /// Closes the listener and returns every blob the page posted.
    pub(super) fn stop(mut self) -> HashMap<String, Vec<u8>> {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        std::mem::take(&mut *self.posts.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

fn accept_loop(
    listener: TcpListener,
    stop: &AtomicBool,
    served: Arc<(Served, Files)>,
    posts: Arc<Mutex<HashMap<String, Vec<u8>>>>,
    done: Sender<serde_json::Value>,
) {
    while !stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                let (served, posts, done) = (served.clone(), posts.clone(), done.clone());
                std::thread::spawn(move || {
                    let _ = serve(stream, &served.0, &served.1, &posts, &done);
                });
            }
            // Non-blocking, so that `stop` is seen within a few milliseconds.
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

fn serve(
    stream: TcpStream,
    served: &Served,
    files: &Files,
    posts: &Mutex<HashMap<String, Vec<u8>>>,
    done: &Sender<serde_json::Value>,
) -> std::io::Result<()> {
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(Duration::from_secs(30)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut line = String::new();
    reader.read_line(&mut line)?;
    let mut parts = line.split_whitespace();
    let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let mut length = 0usize;
    loop {
        let mut h = String::new();
        if reader.read_line(&mut h)? == 0 || h.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            if k.trim().eq_ignore_ascii_case("content-length") {
                length = v.trim().parse().unwrap_or(0);
            }
        }
    }
    if length > MAX_BODY {
        return respond(stream, "413 Payload Too Large", "text/plain", b"too large");
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body)?;
    // The playground's query string (`/?selftest=1`) is the page's, not a route.
    let route = path.split('?').next().unwrap_or("");
    let route = if route == "/" { "/index.html" } else { route };
    if let (true, Some((kind, bytes))) = (method == "GET", files.get(route)) {
        return respond(stream, "200 OK", kind, bytes);
    }
    match (method, path) {
        ("GET", "/") if files.is_empty() => respond(
            stream,
            "200 OK",
            "text/html; charset=utf-8",
            PAGE.as_bytes(),
        ),
        ("GET", "/job") => respond(stream, "200 OK", "application/json", served.job.as_bytes()),
        ("GET", p) if p.starts_with("/blob/") => match served.blobs.get(&p["/blob/".len()..]) {
            Some(b) => respond(stream, "200 OK", "application/octet-stream", b),
            None => respond(stream, "404 Not Found", "text/plain", b"no such blob"),
        },
        ("POST", p) if p.starts_with("/post/") => {
            posts
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .insert(p["/post/".len()..].to_string(), body);
            respond(stream, "204 No Content", "text/plain", b"")
        }
        ("POST", "/done") => {
            let value = serde_json::from_slice(&body).unwrap_or_else(
                |e| serde_json::json!({ "error": format!("the page's result is not JSON: {e}") }),
            );
            respond(stream, "204 No Content", "text/plain", b"")?;
            let _ = done.send(value);
            Ok(())
        }
        _ => respond(stream, "404 Not Found", "text/plain", b"not found"),
    }
}

fn respond(mut stream: TcpStream, status: &str, kind: &str, body: &[u8]) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    stream.write_all(body)?;
    stream.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One request on a fresh connection, as the page makes them; the response's body.
    fn request(port: u16, head: &str, body: &[u8]) -> (String, Vec<u8>) {
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(s, "{head}\r\nContent-Length: {}\r\n\r\n", body.len()).unwrap();
        s.write_all(body).unwrap();
        let mut out = Vec::new();
        s.read_to_end(&mut out).unwrap();
        let split = out.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
        let status = String::from_utf8_lossy(&out[..split])
            .lines()
            .next()
            .unwrap()
            .to_string();
        (status, out[split + 4..].to_vec())
    }

    #[test]
    fn serves_the_page_job_and_blobs_collects_posts_and_frees_its_port() {
        let served = Served {
            job: r#"{"backend":"webgl2"}"#.into(),
            blobs: [("s0c0l0".to_string(), vec![1, 2, 3])]
                .into_iter()
                .collect(),
        };
        let server = Server::start(served).unwrap();
        let port = server.port();
        let (status, page) = request(port, "GET / HTTP/1.1", b"");
        assert!(status.contains("200"), "{status}");
        assert_eq!(page, PAGE.as_bytes());
        assert_eq!(
            request(port, "GET /job HTTP/1.1", b"").1,
            br#"{"backend":"webgl2"}"#
        );
        assert_eq!(request(port, "GET /blob/s0c0l0 HTTP/1.1", b"").1, [1, 2, 3]);
        assert!(request(port, "GET /blob/nope HTTP/1.1", b"")
            .0
            .contains("404"));
        // A connection that never sends a request holds up nothing.
        let _idle = TcpStream::connect(("127.0.0.1", port)).unwrap();
        assert!(request(port, "POST /post/s0f0 HTTP/1.1", &[9; 10])
            .0
            .contains("204"));
        assert_eq!(server.done(), None);
        request(port, "POST /done HTTP/1.1", br#"{"renderer":"x"}"#);
        assert_eq!(server.done().unwrap()["renderer"], "x");
        let posts = server.stop();
        assert_eq!(posts["s0f0"], vec![9; 10]);
        assert!(
            TcpStream::connect(("127.0.0.1", port)).is_err(),
            "the port is closed once the run ends"
        );
    }

    #[test]
    fn a_site_serves_its_files_with_their_types_and_ignores_the_query_string() {
        let files: Files = [
            (
                "/index.html".to_string(),
                ("text/html", b"<p>page".to_vec()),
            ),
            (
                "/m.wasm".to_string(),
                ("application/wasm", b"\0asm".to_vec()),
            ),
        ]
        .into_iter()
        .collect();
        let server = Server::start_site(0, files).unwrap();
        let port = server.port();
        assert_eq!(
            request(port, "GET /?selftest=1 HTTP/1.1", b"").1,
            b"<p>page"
        );
        let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
        write!(s, "GET /m.wasm HTTP/1.1\r\n\r\n").unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).unwrap();
        // WebAssembly.compileStreaming insists on this type.
        assert!(out.contains("Content-Type: application/wasm\r\n"), "{out}");
        assert!(request(port, "GET /job/../x HTTP/1.1", b"")
            .0
            .contains("404"));
        request(port, "POST /done HTTP/1.1", br#"{"ok":true}"#);
        assert_eq!(server.done().unwrap()["ok"], true);
        server.stop();
        assert!(TcpStream::connect(("127.0.0.1", port)).is_err());
    }
}
