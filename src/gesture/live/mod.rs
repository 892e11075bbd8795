//! A live skeleton stream: a body tracker on the trainer's machine sends one JSONL frame a line
//! (the files' format, [`parse_jsonl_frame`](super::import::parse_jsonl_frame)) into a FIFO or a
//! TCP port this program listens on, at whatever rate it tracks.
//!
//! - [`StreamAddr`]: where to listen; [`listen`]: the reader thread, which turns bytes into
//!   lines and says when a tracker connects and leaves;
//! - [`stream`]: [`LiveStream`], lines → frames → the streaming classifier and the one
//!   emission rule, with the counts, gaps and frame rate the panel shows;
//! - [`capture`]: the frames written next to the journal as they come, one file per
//!   continuous stretch, so that a live session replays like a file session.

pub mod capture;
pub mod stream;

use std::fmt;
use std::io::{ErrorKind, Read};
use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, RecvTimeoutError, Sender};

use crate::advice::Advice;
use crate::gesture::{GestureModel, WindowOutput};

pub use capture::Capture;
pub use stream::{Fed, Link, LiveStream, StreamStatus, STALL};

/// The longest line read; a longer one (no tracker sends one: 33 landmarks are about 3 KB)
/// is skipped as malformed, so a stream of garbage without newlines cannot fill the memory.
pub const MAX_LINE: usize = 64 * 1024;

/// Where the tracker's frames come from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StreamAddr {
    /// A named pipe, created if missing; each writer that opens it is a connection.
    Fifo(PathBuf),
    /// A TCP port this program listens on (`tcp://127.0.0.1:PORT`; port 0: any free one).
    Tcp(SocketAddr),
}

impl FromStr for StreamAddr {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.strip_prefix("tcp://") {
            Some(rest) => rest.parse().map(StreamAddr::Tcp).map_err(|_| {
                format!("{s:?}: expected tcp://HOST:PORT with a numeric address, e.g. tcp://127.0.0.1:7700")
            }),
            None if s.is_empty() => Err("expected a FIFO path or tcp://127.0.0.1:PORT".into()),
            None => Ok(StreamAddr::Fifo(PathBuf::from(s))),
        }
    }
}

impl fmt::Display for StreamAddr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StreamAddr::Fifo(p) => write!(f, "{}", p.display()),
            StreamAddr::Tcp(a) => write!(f, "tcp://{a}"),
        }
    }
}

/// What the reader thread hears, each with the moment it arrived.
#[derive(Clone, Debug, PartialEq)]
pub enum Arrival {
    /// A tracker connected (the FIFO was opened for writing, a TCP client was accepted).
    Connected,
    /// A line, or why it could not be read as text.
    Line(Result<String, String>),
    /// The tracker closed its end (or the connection broke).
    Closed,
}

/// Why the stream cannot be listened on.
#[derive(Debug, thiserror::Error)]
pub enum ListenError {
    #[error("{addr}: cannot listen: {source}")]
    Bind {
        addr: String,
        source: std::io::Error,
    },
    #[error("{}: exists and is not a FIFO: expected a named pipe (mkfifo) or a path that does not exist", .0.display())]
    NotFifo(PathBuf),
    #[error("{}: cannot create the FIFO: {source}", path.display())]
    Mkfifo {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// A stream being listened on: its address (a TCP port 0 resolved) and what arrives.
pub struct Listener {
    pub addr: StreamAddr,
    pub arrivals: Receiver<(Instant, Arrival)>,
}

/// Listens on `addr` (a failure to bind is returned at once) and reads on a thread of its own;
/// with `once`, the thread ends after the first tracker leaves, else it waits for the next.
/// The thread also ends when the receiver is dropped, at the next thing it hears.
pub fn listen(addr: &StreamAddr, once: bool) -> Result<Listener, ListenError> {
    let (tx, rx) = crossbeam_channel::unbounded();
    let addr = match addr {
        StreamAddr::Tcp(a) => {
            let listener = TcpListener::bind(a).map_err(|source| ListenError::Bind {
                addr: addr.to_string(),
                source,
            })?;
            let local = listener.local_addr().map_err(|source| ListenError::Bind {
                addr: addr.to_string(),
                source,
            })?;
            spawn_reader(move || {
                for conn in listener.incoming() {
                    let Ok(conn) = conn else { continue };
                    let _ = conn.set_nodelay(true);
                    if !connection(conn, &tx) || once {
                        return;
                    }
                }
            });
            StreamAddr::Tcp(local)
        }
        StreamAddr::Fifo(path) => {
            make_fifo(path)?;
            let path = path.clone();
            let p = path.clone();
            spawn_reader(move || loop {
                // Opening blocks until a tracker opens the pipe for writing.
                match std::fs::File::open(&p) {
                    Ok(f) => {
                        if !connection(f, &tx) || once {
                            return;
                        }
                    }
                    Err(e) => {
                        let _ = tx.send((Instant::now(), Arrival::Line(Err(e.to_string()))));
                        return;
                    }
                }
            });
            StreamAddr::Fifo(path)
        }
    };
    Ok(Listener { addr, arrivals: rx })
}

fn spawn_reader(body: impl FnOnce() + Send + 'static) {
    std::thread::Builder::new()
        .name("gesture-stream".into())
        .spawn(body)
        .expect("the stream's reader thread starts");
}

/// Creates the FIFO if missing; refuses a path that is something else.
fn make_fifo(path: &std::path::Path) -> Result<(), ListenError> {
    use std::os::unix::fs::FileTypeExt;
    match std::fs::metadata(path) {
        Ok(m) if m.file_type().is_fifo() => Ok(()),
        Ok(_) => Err(ListenError::NotFifo(path.to_path_buf())),
        Err(e) if e.kind() == ErrorKind::NotFound => {
            use std::os::unix::ffi::OsStrExt;
            let c = std::ffi::CString::new(path.as_os_str().as_bytes()).map_err(|_| {
                ListenError::Mkfifo {
                    path: path.to_path_buf(),
                    source: std::io::Error::new(ErrorKind::InvalidInput, "a NUL byte in the path"),
                }
            })?;
            // SAFETY: `c` is a valid NUL-terminated path; mkfifo reads it only.
            if unsafe { libc::mkfifo(c.as_ptr(), 0o600) } != 0 {
                return Err(ListenError::Mkfifo {
                    path: path.to_path_buf(),
                    source: std::io::Error::last_os_error(),
                });
            }
            Ok(())
        }
        Err(source) => Err(ListenError::Mkfifo {
            path: path.to_path_buf(),
            source,
        }),
    }
}

/// Reads one tracker's lines until it leaves; false when the receiver is gone.
fn connection(reader: impl Read, tx: &Sender<(Instant, Arrival)>) -> bool {
    let send = |a: Arrival| tx.send((Instant::now(), a)).is_ok();
    if !send(Arrival::Connected) {
        return false;
    }
    let mut splitter = LineSplitter::default();
    let ok = read_lines(reader, &mut splitter, &mut |line| send(Arrival::Line(line)));
    ok && send(Arrival::Closed)
}

/// Splits bytes into lines of at most [`MAX_LINE`] bytes; blank lines are dropped.
#[derive(Default)]
pub struct LineSplitter {
    buf: Vec<u8>,
    overlong: bool,
}

impl LineSplitter {
    /// Takes a chunk of bytes; calls `line` for each line it completes (false: stop).
    pub fn push(
        &mut self,
        chunk: &[u8],
        line: &mut dyn FnMut(Result<String, String>) -> bool,
    ) -> bool {
        for part in chunk.split_inclusive(|&b| b == b'\n') {
            let (body, ended) = match part.strip_suffix(b"\n") {
                Some(b) => (b, true),
                None => (part, false),
            };
            if self.buf.len() + body.len() > MAX_LINE {
                self.overlong = true;
            } else {
                self.buf.extend_from_slice(body);
            }
            if ended && !self.emit(line) {
                return false;
            }
        }
        true
    }

    /// The stream ended: its last line, if it had no newline.
    pub fn finish(&mut self, line: &mut dyn FnMut(Result<String, String>) -> bool) -> bool {
        self.emit(line)
    }

    fn emit(&mut self, line: &mut dyn FnMut(Result<String, String>) -> bool) -> bool {
        let overlong = std::mem::take(&mut self.overlong);
        let bytes = std::mem::take(&mut self.buf);
        let text = match String::from_utf8(bytes) {
            _ if overlong => Err(format!("a line longer than {MAX_LINE} bytes")),
            Ok(s) => Ok(s.trim().to_string()),
            Err(_) => Err("a line that is not UTF-8 text".to_string()),
        };
        match text {
            Ok(s) if s.is_empty() => true,
            other => line(other),
        }
    }
}

fn read_lines(
    mut reader: impl Read,
    splitter: &mut LineSplitter,
    line: &mut dyn FnMut(Result<String, String>) -> bool,
) -> bool {
    let mut chunk = [0u8; 16 * 1024];
    loop {
        match reader.read(&mut chunk) {
            Ok(0) => return splitter.finish(line),
            Ok(n) => {
                if !splitter.push(&chunk[..n], line) {
                    return false;
                }
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            // A broken connection is a tracker that left.
            Err(_) => return splitter.finish(line),
        }
    }
}

/// What the headless classifier of a stream reports, as it happens.
#[derive(Clone, Debug, PartialEq)]
pub enum Heard {
    Connected,
    /// A window output (with its advice, if the rule gave one).
    Output(WindowOutput),
    /// A line was skipped: the status's `problem` says why.
    Skipped,
    /// The stream stalled for longer than [`STALL`].
    Gap,
    /// The tracker left; a gesture under way gave its advice (time, advice).
    Closed(Option<(f64, Advice)>),
}

/// How often the classifier looks whether the stream stalled while nothing arrives.
pub const IDLE_POLL: Duration = Duration::from_millis(100);

/// Classifies what arrives on `listener` until its reader ends (after the first tracker
/// leaves, for a listener opened `once`), telling `sink` each thing heard.
pub fn classify_stream(
    listener: &Listener,
    model: Arc<GestureModel>,
    sink: &mut dyn FnMut(Heard, &StreamStatus),
) {
    let mut live = LiveStream::new(model, listener.addr.to_string());
    loop {
        let heard = match listener.arrivals.recv_timeout(IDLE_POLL) {
            Ok((_, Arrival::Connected)) => {
                live.connected();
                Some(Heard::Connected)
            }
            Ok((_, Arrival::Closed)) => Some(Heard::Closed(live.closed())),
            Ok((at, Arrival::Line(l))) => match live.line(at, &l) {
                Fed::Frame { output, .. } => output.map(Heard::Output),
                Fed::Skipped => Some(Heard::Skipped),
            },
            Err(RecvTimeoutError::Timeout) => live.idle(Instant::now()).then_some(Heard::Gap),
            Err(RecvTimeoutError::Disconnected) => return,
        };
        if let Some(h) = heard {
            sink(h, live.status());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(chunks: &[&[u8]]) -> Vec<Result<String, String>> {
        let mut s = LineSplitter::default();
        let mut out = Vec::new();
        for c in chunks {
            s.push(c, &mut |l| {
                out.push(l);
                true
            });
        }
        s.finish(&mut |l| {
            out.push(l);
            true
        });
        out
    }

    #[test]
    fn lines_are_split_across_chunks_and_overlong_or_binary_ones_are_refused() {
        let out = lines(&[
            b"{\"t\":0}\n{\"t\"",
            b":1}\r\n\n  \n",
            b"\xff\xfe\n",
            b"last",
        ]);
        assert_eq!(
            out,
            vec![
                Ok("{\"t\":0}".into()),
                Ok("{\"t\":1}".into()),
                Err("a line that is not UTF-8 text".into()),
                Ok("last".into()),
            ]
        );
        let long = vec![b'x'; MAX_LINE + 10];
        let out = lines(&[&long, b"\nok\n"]);
        assert!(out[0].as_ref().unwrap_err().contains("longer than"));
        assert_eq!(out[1], Ok("ok".into()));
    }

    #[test]
    fn addresses_are_a_fifo_path_or_tcp() {
        assert_eq!(
            "tcp://127.0.0.1:7700".parse::<StreamAddr>(),
            Ok(StreamAddr::Tcp("127.0.0.1:7700".parse().unwrap()))
        );
        assert_eq!(
            "/tmp/pose".parse::<StreamAddr>(),
            Ok(StreamAddr::Fifo("/tmp/pose".into()))
        );
        assert!("tcp://localhost"
            .parse::<StreamAddr>()
            .unwrap_err()
            .contains("tcp://HOST:PORT"));
    }

    #[test]
    fn a_tcp_tracker_connects_sends_leaves_and_comes_back() {
        use std::io::Write;
        let l = listen(&"tcp://127.0.0.1:0".parse().unwrap(), false).unwrap();
        let StreamAddr::Tcp(a) = l.addr else {
            panic!("tcp")
        };
        assert_ne!(a.port(), 0);
        for round in 0..2 {
            let mut c = std::net::TcpStream::connect(a).unwrap();
            writeln!(c, "line {round}").unwrap();
            drop(c);
            let got: Vec<Arrival> = (0..3)
                .map(|_| {
                    l.arrivals
                        .recv_timeout(std::time::Duration::from_secs(10))
                        .unwrap()
                        .1
                })
                .collect();
            assert_eq!(
                got,
                vec![
                    Arrival::Connected,
                    Arrival::Line(Ok(format!("line {round}"))),
                    Arrival::Closed
                ]
            );
        }
    }

    #[test]
    fn a_path_that_is_not_a_fifo_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("plain");
        std::fs::write(&f, "x").unwrap();
        let e = listen(&StreamAddr::Fifo(f), true).err().unwrap();
        assert!(e.to_string().contains("is not a FIFO"), "{e}");
    }
}
