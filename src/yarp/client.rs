//! Talking to other programs' ports over the text carrier: RPC calls and streamed messages.
//!
//! An RPC connection opens with `CONNACK <name>` (so every message is acknowledged with
//! `<ACK>`), sends `d` + the Bottle and reads the reply lines up to `<ACK>`. A stream reader
//! opens with `CONNECT <name>` and sends `r` ("reverse"), after which the port's owner pushes
//! each message it writes as `D` + the Bottle.

use std::time::{Duration, Instant};

use super::bottle::{Bottle, OpenScanner};
use super::error::YarpError;
use super::name::{Contact, NameServer};
use super::wire::{LineConn, ReadFail};

/// Timeouts and retries for talking to a port.
#[derive(Clone, Debug)]
pub struct Timeouts {
    /// To open a TCP connection to a port.
    pub connect: Duration,
    /// From a request to its reply. The iCub's actionsRenderingEngine answers only once the
    /// movement is over, so hardware profiles set this in seconds.
    pub reply: Duration,
    /// How often to look the port up again and reconnect when its connection is found closed
    /// before a request is sent (a restarted module).
    pub reconnects: u32,
}

impl Default for Timeouts {
    fn default() -> Self {
        Timeouts {
            connect: Duration::from_secs(3),
            reply: Duration::from_secs(30),
            reconnects: 2,
        }
    }
}

/// The name other ports see our connections come from.
const OUR_NAME: &str = "/dps";

fn connect_to(contact: &Contact, t: &Timeouts) -> Result<LineConn, YarpError> {
    let conn = LineConn::connect(&contact.host, contact.port, t.connect).map_err(|e| {
        YarpError::PortUnreachable {
            port: contact.name.clone(),
            addr: format!("{}:{}", contact.host, contact.port),
            reason: e.to_string(),
        }
    })?;
    let _ = conn.set_write_timeout(t.reply.max(t.connect));
    Ok(conn)
}

fn read_fail(port: &str, request: &str, timeout: Duration, during: &str, f: ReadFail) -> YarpError {
    match f {
        ReadFail::Timeout => YarpError::Timeout {
            port: port.into(),
            request: request.into(),
            timeout,
        },
        ReadFail::Closed => YarpError::Disconnected {
            port: port.into(),
            during: during.into(),
        },
        ReadFail::TooLong => YarpError::Garbage {
            port: port.into(),
            reply: format!("(a line of more than {} bytes)", super::wire::MAX_LINE),
            reason: format!("{during}: a line that never ends"),
        },
        ReadFail::Io(e) => YarpError::Disconnected {
            port: port.into(),
            during: format!("{during} ({e})"),
        },
    }
}

/// `conn.read_line(deadline)`, in slices, ending early as [`ReadFail::Timeout`] with
/// `interrupted` true when the user interrupts dps.
fn read_line_interruptible(
    conn: &mut LineConn,
    deadline: Instant,
) -> Result<String, (ReadFail, bool)> {
    loop {
        if super::interrupted() {
            return Err((ReadFail::Timeout, true));
        }
        let slice = deadline.min(Instant::now() + super::INTERRUPT_POLL);
        match conn.read_line(slice) {
            Err(ReadFail::Timeout) if Instant::now() < deadline => continue,
            r => return r.map_err(|f| (f, false)),
        }
    }
}

/// The longest reply or streamed message accepted, over all its lines.
pub const MAX_MESSAGE_TEXT: usize = 16 << 20;
/// The most lines one reply or streamed message may have.
pub const MAX_MESSAGE_LINES: usize = 10_000;

fn expect_welcome(conn: &mut LineConn, port: &str, t: &Timeouts) -> Result<(), YarpError> {
    let deadline = Instant::now() + t.connect;
    let line = conn
        .read_line(deadline)
        .map_err(|f| read_fail(port, "CONNECT", t.connect, "while connecting", f))?;
    if line.starts_with("Welcome") {
        Ok(())
    } else {
        Err(YarpError::Garbage {
            port: port.into(),
            reply: line,
            reason: "a YARP port answers a connection with `Welcome`".into(),
        })
    }
}

/// An RPC connection to one port: send a Bottle, get a Bottle back.
pub struct RpcClient {
    ns: NameServer,
    port: String,
    timeouts: Timeouts,
    conn: Option<LineConn>,
}

impl RpcClient {
    /// Look `port` up and connect to it.
    pub fn connect(
        ns: &NameServer,
        port: &str,
        timeouts: Timeouts,
    ) -> Result<RpcClient, YarpError> {
        let mut c = RpcClient {
            ns: ns.clone(),
            port: port.into(),
            timeouts,
            conn: None,
        };
        c.reopen()?;
        Ok(c)
    }

    pub fn port(&self) -> &str {
        &self.port
    }

    pub fn timeouts(&self) -> &Timeouts {
        &self.timeouts
    }

    fn reopen(&mut self) -> Result<(), YarpError> {
        if let Some(old) = self.conn.take() {
            old.shutdown();
        }
        let contact = self.ns.query(&self.port)?;
        let mut conn = connect_to(&contact, &self.timeouts)?;
        conn.send(&format!("CONNACK {OUR_NAME}\n"))
            .map_err(|e| YarpError::Disconnected {
                port: self.port.clone(),
                during: format!("while connecting ({e})"),
            })?;
        expect_welcome(&mut conn, &self.port, &self.timeouts)?;
        self.conn = Some(conn);
        Ok(())
    }

    /// A connection that is still open, reconnecting if the port went away since the last call.
    fn live(&mut self) -> Result<&mut LineConn, YarpError> {
        let mut tries = 0;
        loop {
            let closed = self.conn.as_mut().is_none_or(|c| c.peer_closed());
            if !closed {
                break;
            }
            match self.reopen() {
                Ok(()) => break,
                Err(e) if tries >= self.timeouts.reconnects => return Err(e),
                Err(_) => {
                    tries += 1;
                    std::thread::sleep(Duration::from_millis(200));
                }
            }
        }
        self.conn.as_mut().ok_or_else(|| YarpError::Disconnected {
            port: self.port.clone(),
            during: "before the request".into(),
        })
    }

    /// Send `msg` and wait (up to the reply timeout) for the reply.
    pub fn call(&mut self, msg: &Bottle) -> Result<Bottle, YarpError> {
        let timeout = self.timeouts.reply;
        self.call_within(msg, timeout)
    }

    /// Send `msg` and wait up to `timeout` for the reply.
    pub fn call_within(&mut self, msg: &Bottle, timeout: Duration) -> Result<Bottle, YarpError> {
        let text = msg.to_string();
        let lines = self.exchange('d', &text, timeout)?;
        let reply = lines.join("\n");
        Bottle::parse(&reply).map_err(|e| YarpError::Garbage {
            port: self.port.clone(),
            reply: reply.clone(),
            reason: e.to_string(),
        })
    }

    /// Send `msg` asking for no reply; returns once the port has acknowledged it.
    pub fn send(&mut self, msg: &Bottle) -> Result<(), YarpError> {
        let timeout = self.timeouts.reply;
        self.exchange('D', &msg.to_string(), timeout).map(|_| ())
    }

    fn exchange(
        &mut self,
        key: char,
        text: &str,
        timeout: Duration,
    ) -> Result<Vec<String>, YarpError> {
        let port = self.port.clone();
        let conn = self.live()?;
        conn.send(&format!("{key}\n{text}\n"))
            .map_err(|e| YarpError::Disconnected {
                port: port.clone(),
                during: format!("while sending `{text}` ({e})"),
            })?;
        let deadline = Instant::now() + timeout;
        let mut lines = Vec::new();
        let mut bytes = 0usize;
        loop {
            match read_line_interruptible(conn, deadline) {
                Ok(line) if line == "<ACK>" => break,
                Ok(line) => {
                    bytes += line.len();
                    lines.push(line);
                    if lines.len() > MAX_MESSAGE_LINES || bytes > MAX_MESSAGE_TEXT {
                        if let Some(c) = self.conn.take() {
                            c.shutdown();
                        }
                        return Err(YarpError::Garbage {
                            port,
                            reply: lines
                                .iter()
                                .take(3)
                                .map(|l| l.chars().take(200).collect::<String>())
                                .collect::<Vec<_>>()
                                .join(" / "),
                            reason: "the reply never ends".into(),
                        });
                    }
                }
                Err((f, interrupted)) => {
                    // the connection is in an unknown state now: start afresh next time
                    if let Some(c) = self.conn.take() {
                        c.shutdown();
                    }
                    if interrupted {
                        return Err(YarpError::Interrupted {
                            port,
                            what: format!("the reply to `{text}`"),
                        });
                    }
                    return Err(read_fail(
                        &port,
                        text,
                        timeout,
                        &format!("before replying to `{text}`"),
                        f,
                    ));
                }
            }
        }
        Ok(lines)
    }

    /// Close the connection politely.
    pub fn close(mut self) {
        if let Some(mut c) = self.conn.take() {
            let _ = c.send("q\n");
            c.shutdown();
        }
    }
}

/// A reader of the messages an output port streams (`/sandbox/Sensors:o`, say).
pub struct Subscriber {
    port: String,
    conn: LineConn,
    in_message: bool,
    /// The first line seen outside a message, if any: garbage, reported as such on a timeout.
    stray: Option<String>,
    body: String,
    body_lines: usize,
    /// Whether the message read so far leaves a list or string open (followed line by line).
    open: OpenScanner,
}

impl Subscriber {
    /// Look `port` up and ask it to send us everything it writes from now on.
    pub fn connect(
        ns: &NameServer,
        port: &str,
        timeouts: &Timeouts,
    ) -> Result<Subscriber, YarpError> {
        let contact = ns.query(port)?;
        let mut conn = connect_to(&contact, timeouts)?;
        conn.send(&format!("CONNECT {OUR_NAME}\nr\n"))
            .map_err(|e| YarpError::Disconnected {
                port: port.into(),
                during: format!("while connecting ({e})"),
            })?;
        expect_welcome(&mut conn, port, timeouts)?;
        Ok(Subscriber {
            port: port.into(),
            conn,
            in_message: false,
            stray: None,
            body: String::new(),
            body_lines: 0,
            open: OpenScanner::default(),
        })
    }

    pub fn port(&self) -> &str {
        &self.port
    }

    /// The next message, waiting up to `timeout`.
    pub fn read(&mut self, timeout: Duration) -> Result<Bottle, YarpError> {
        let deadline = Instant::now() + timeout;
        let port = self.port.clone();
        loop {
            // the state lives in `self`, so a timeout in the middle of a message loses nothing
            let line = match read_line_interruptible(&mut self.conn, deadline) {
                Ok(l) => l,
                Err((_, true)) => {
                    return Err(YarpError::Interrupted {
                        port,
                        what: "a message".into(),
                    });
                }
                // what came instead of messages is garbage, not silence
                Err((ReadFail::Timeout, false)) if self.stray.is_some() => {
                    return Err(YarpError::Garbage {
                        port,
                        reply: self.stray.take().unwrap_or_default(),
                        reason: "it is not a YARP message (a `d` line, then a Bottle)".into(),
                    });
                }
                Err((f, false)) => {
                    return Err(read_fail(
                        &port,
                        "(a streamed message)",
                        timeout,
                        "while streaming",
                        f,
                    ));
                }
            };
            if !self.in_message {
                // a message is a `d`/`D` line (maybe with an envelope after it), then the Bottle
                self.in_message = line.starts_with('d') || line.starts_with('D');
                if !self.in_message && self.stray.is_none() && !line.trim().is_empty() {
                    self.stray = Some(line.chars().take(200).collect());
                }
                continue;
            }
            self.stray = None;
            if self.body_lines > 0 {
                self.body.push('\n');
                self.open.feed(b"\n");
            }
            self.body.push_str(&line);
            self.open.feed(line.as_bytes());
            self.body_lines += 1;
            // a Bottle may go on over several lines while a list or string is open
            if self.open.is_open() && self.body_lines < 1000 && self.body.len() < MAX_MESSAGE_TEXT {
                continue;
            }
            let text = std::mem::take(&mut self.body);
            self.in_message = false;
            self.body_lines = 0;
            self.open = OpenScanner::default();
            return Bottle::parse(&text).map_err(|e| YarpError::Garbage {
                port: self.port.clone(),
                reply: text.chars().take(200).collect(),
                reason: e.to_string(),
            });
        }
    }

    /// Throw away every message already waiting, so that the next read is a fresh one; a port
    /// that never pauses is drained for at most `within`.
    pub fn drain(&mut self, within: Duration) -> Result<usize, YarpError> {
        Ok(self.newest(within)?.1)
    }

    /// The newest message already waiting (and how many were waiting), reading for at most
    /// `within`: a port that streams without a pause cannot keep the caller here.
    pub fn newest(&mut self, within: Duration) -> Result<(Option<Bottle>, usize), YarpError> {
        let deadline = Instant::now() + within;
        let mut newest = None;
        let mut n = 0;
        while Instant::now() < deadline {
            match self.read(Duration::from_millis(1)) {
                Ok(m) => {
                    newest = Some(m);
                    n += 1;
                }
                Err(YarpError::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        Ok((newest, n))
    }
}
