//! Our own YARP ports: registered with the name server, answering Bottles over the text carrier
//! and the binary `tcp` carrier (the one `yarp rpc` and every YARP writer use by default), and
//! streaming what we write to readers (`r` connections, or ports we are asked to connect to).
//!
//! Binary framing (YARP's `AbstractCarrier` / `TcpCarrier`): the writer sends `YA e4 1e 00 00 RP`
//! (`64` instead of `e4`: no acknowledgements), its name's length (i32 LE, counting a final
//! NUL) and name; we answer `YA <u16 port> 00 00 RP`. Each message is `YA 0a 00 00 00 RP`, the
//! index `[nblocks, 1, ff x 8]`, the block lengths, one reply length (0), then the blocks:
//! the port command `len ~ d 00 01` and the Bottle. The reply is the bare Bottle, then the
//! acknowledgement `YA 00 00 00 00 RP`.

use std::collections::BTreeMap;
use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::bottle::{Bottle, OpenScanner, Value};
use super::error::{YarpError, check_port_name};
use super::name::NameServer;
use super::wire::{LineConn, ReadFail};

/// What a port does with a message: the reply, or `None` for a port that never replies.
pub type Handler = Arc<dyn Fn(&Bottle) -> Option<Bottle> + Send + Sync>;

/// How long a write to one reader may block before that reader is dropped.
const READER_WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// The largest binary message accepted; bigger ones are taken for garbage.
const MAX_MESSAGE: usize = 16 << 20;

/// The longest text Bottle accepted (over all its lines), and the most lines it may span.
const MAX_TEXT_MESSAGE: usize = 16 << 20;
const MAX_TEXT_LINES: usize = 1000;

/// The most connections one port serves at once; more are closed as soon as they are accepted.
pub const MAX_CONNECTIONS: usize = 128;

/// How long a new connection may take to say who it is (carrier header and name), and a
/// message to arrive whole once it has begun.
pub const HANDSHAKE_TIMEOUT: Duration = Duration::from_secs(10);

/// How long an established connection may stay silent between messages before it is closed
/// (dps's own client reconnects when it finds a connection closed).
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(15 * 60);

/// A port we own, registered with the name server until it is closed or dropped.
pub struct Port {
    shared: Arc<Shared>,
    addr: SocketAddr,
    accept: Mutex<Option<JoinHandle<()>>>,
}

struct Shared {
    name: String,
    handler: Option<Handler>,
    stop: AtomicBool,
    ns: NameServer,
    /// Streams that receive what [`Port::write`] writes: (connection id, who reads, stream).
    readers: Mutex<Vec<(u64, String, TcpStream)>>,
    /// Every connection still open, so that closing the port closes them too.
    conns: Mutex<BTreeMap<u64, TcpStream>>,
    next_conn: AtomicU64,
    /// Where this port listens (it never connects to itself).
    addr: SocketAddr,
    /// This, for the threads a connection starts.
    me: std::sync::Weak<Shared>,
}

impl Shared {
    fn me(&self) -> std::sync::Weak<Shared> {
        self.me.clone()
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Port {
    /// Open `name` on `host` (an address of this machine other programs can reach; any free
    /// socket port) and register it. With a handler it answers messages; without, it only
    /// streams what is written to it.
    pub fn open(
        ns: &NameServer,
        name: &str,
        host: &str,
        handler: Option<Handler>,
    ) -> Result<Port, YarpError> {
        check_port_name(name)?;
        let serve_err = |reason: String| YarpError::Serve {
            port: name.into(),
            reason,
        };
        let listener = TcpListener::bind((host, 0))
            .map_err(|e| serve_err(format!("cannot listen on {host}: {e}")))?;
        let addr = listener
            .local_addr()
            .map_err(|e| serve_err(e.to_string()))?;
        // a stale registration from a crashed run would hide ours
        ns.register(name, host, addr.port())?;
        let shared = Arc::new_cyclic(|me| Shared {
            name: name.into(),
            handler,
            stop: AtomicBool::new(false),
            ns: ns.clone(),
            readers: Mutex::new(Vec::new()),
            conns: Mutex::new(BTreeMap::new()),
            next_conn: AtomicU64::new(0),
            addr,
            me: me.clone(),
        });
        let s = shared.clone();
        let accept = std::thread::Builder::new()
            .name(format!("yarp {name}"))
            .spawn(move || accept_loop(listener, s))
            .map_err(|e| serve_err(e.to_string()))?;
        Ok(Port {
            shared,
            addr,
            accept: Mutex::new(Some(accept)),
        })
    }

    pub fn name(&self) -> &str {
        &self.shared.name
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// How many streams currently receive what this port writes.
    pub fn reader_count(&self) -> usize {
        lock(&self.shared.readers).len()
    }

    /// Send `msg` to every reader; readers whose connection failed are dropped.
    pub fn write(&self, msg: &Bottle) {
        let text = format!("D\r\n{msg}\r\n");
        let mut readers = lock(&self.shared.readers);
        readers.retain_mut(|(_, _, r)| {
            let ok = r.write_all(text.as_bytes()).and_then(|_| r.flush()).is_ok();
            if !ok {
                let _ = r.shutdown(Shutdown::Both);
            }
            ok
        });
    }

    /// Stop serving: unregister, close every connection, wait for the listener to end.
    pub fn close(self) -> Result<(), YarpError> {
        self.stop()
    }

    /// As [`Port::close`], for a port that is shared; later calls do nothing.
    pub fn stop(&self) -> Result<(), YarpError> {
        let Some(accept) = lock(&self.accept).take() else {
            return Ok(());
        };
        self.shared.stop.store(true, Ordering::SeqCst);
        let unregistered = self.shared.ns.unregister(&self.shared.name);
        // wake the accept loop
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_millis(500));
        for c in std::mem::take(&mut *lock(&self.shared.conns)).into_values() {
            let _ = c.shutdown(Shutdown::Both);
        }
        for (_, _, c) in lock(&self.shared.readers).drain(..) {
            let _ = c.shutdown(Shutdown::Both);
        }
        let _ = accept.join();
        unregistered
    }
}

impl Drop for Port {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    for stream in listener.incoming() {
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        let Ok(stream) = stream else { continue };
        let id = shared.next_conn.fetch_add(1, Ordering::SeqCst);
        {
            let mut conns = lock(&shared.conns);
            // a flood of connections must not take every thread and file descriptor
            if conns.len() >= MAX_CONNECTIONS {
                let _ = stream.shutdown(Shutdown::Both);
                continue;
            }
            if let Ok(c) = stream.try_clone() {
                conns.insert(id, c);
            }
        }
        let s = shared.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("yarp {} conn", shared.name))
            .spawn(move || {
                let _ = serve_connection(stream, &s, id);
                if let Some(c) = lock(&s.conns).remove(&id) {
                    let _ = c.shutdown(Shutdown::Both);
                }
                forget_reader(&s, id);
            });
        if spawned.is_err()
            && let Some(c) = lock(&shared.conns).remove(&id)
        {
            let _ = c.shutdown(Shutdown::Both);
        }
    }
}

/// A reader whose connection ended is no longer written to.
fn forget_reader(shared: &Shared, id: u64) {
    lock(&shared.readers).retain(|(rid, _, s)| {
        if *rid == id {
            let _ = s.shutdown(Shutdown::Both);
        }
        *rid != id
    });
}

fn serve_connection(mut stream: TcpStream, shared: &Shared, id: u64) -> io::Result<()> {
    stream.set_nodelay(true)?;
    // a client that connects and says nothing is not worth a thread forever
    stream.set_read_timeout(Some(HANDSHAKE_TIMEOUT))?;
    let mut header = [0u8; 8];
    stream.read_exact(&mut header)?;
    match &header {
        b"CONNECT " => serve_text(stream, shared, false, id),
        b"CONNACK " => serve_text(stream, shared, true, id),
        [b'Y', b'A', flags, 0x1e, 0, 0, b'R', b'P'] if flags & 0x7f == 0x64 => {
            serve_binary(stream, shared, flags & 0x80 != 0)
        }
        _ => {
            // not a carrier we speak
            let _ = stream.shutdown(Shutdown::Both);
            Ok(())
        }
    }
}

fn serve_text(stream: TcpStream, shared: &Shared, acks: bool, id: u64) -> io::Result<()> {
    // `read_line` sets the socket's timeout from its deadline
    let soon = || Instant::now() + HANDSHAKE_TIMEOUT;
    let mut conn = LineConn::from_stream(stream.try_clone()?)?;
    let mut out = stream;
    let closed = |f: ReadFail| match f {
        ReadFail::Io(e) => e,
        _ => io::Error::new(io::ErrorKind::UnexpectedEof, "closed"),
    };
    let from = conn.read_line(soon()).map_err(closed)?;
    out.write_all(format!("Welcome {from}\r\n").as_bytes())?;
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return Ok(());
        }
        let line = match conn.read_line(Instant::now() + IDLE_TIMEOUT) {
            Ok(l) => l,
            Err(_) => return Ok(()),
        };
        let mut reply = String::new();
        match line.chars().next() {
            Some(key @ ('d' | 'D')) => {
                let mut text = conn.read_line(soon()).map_err(closed)?;
                // a Bottle goes on over several lines while a list or string is open (to a
                // point: a message that never closes is answered as unreadable); whether it
                // is open is followed line by line, never by parsing it again from the start
                let mut open = OpenScanner::default();
                open.feed(text.as_bytes());
                let mut lines = 1;
                while lines < MAX_TEXT_LINES && text.len() < MAX_TEXT_MESSAGE && open.is_open() {
                    lines += 1;
                    let more = conn.read_line(soon()).map_err(closed)?;
                    open.feed(b"\n");
                    open.feed(more.as_bytes());
                    text.push('\n');
                    text.push_str(&more);
                }
                let wants_reply = key == 'd' && line != "do";
                match Bottle::parse(&text) {
                    Ok(msg) => {
                        if let Some(h) = &shared.handler {
                            let answer = h(&msg);
                            if wants_reply && let Some(a) = answer {
                                reply = format!(
                                    "{a}
"
                                );
                            }
                        }
                    }
                    Err(e) => {
                        if wants_reply {
                            reply = format!("[fail] \"cannot read the message: {}\"\r\n", e.reason);
                        }
                    }
                }
            }
            Some('a') => {
                let text = conn.read_line(soon()).map_err(closed)?;
                let answer = match Bottle::parse(&text) {
                    Ok(msg) => admin(shared, &msg),
                    Err(e) => fail(&format!("cannot read the message: {}", e.reason)),
                };
                reply = format!("{answer}\r\n");
            }
            Some('q') => {
                if acks {
                    out.write_all(b"<ACK>\r\n")?;
                }
                let _ = out.shutdown(Shutdown::Both);
                return Ok(());
            }
            Some('r') => {
                if acks {
                    out.write_all(b"<ACK>\r\n")?;
                }
                // a reader that stops reading is dropped rather than stalling every write
                let _ = out.set_write_timeout(Some(READER_WRITE_TIMEOUT));
                lock(&shared.readers).push((id, from.clone(), out));
                // and one that hangs up is dropped at once: wait for the end of its stream
                // (whatever it sends is ignored), then the caller forgets it
                let mut sink = [0u8; 1024];
                let mut s = conn.into_stream();
                let _ = s.set_read_timeout(None);
                while !shared.stop.load(Ordering::SeqCst) {
                    match s.read(&mut sink) {
                        Ok(n) if n > 0 => {}
                        _ => break,
                    }
                }
                return Ok(());
            }
            Some('/') => {
                reply = match connect_out(shared, &line) {
                    Ok(()) => format!("Added connection from {} to {line}\r\n", shared.name),
                    Err(e) => format!("Cannot connect to {line}: {e}\r\n"),
                };
            }
            Some('*') => {
                reply = format!(
                    "This is {} at tcp://{}\r\nThere are {} outgoing connections\r\n*** end of message\r\n",
                    shared.name,
                    out.local_addr().map(|a| a.to_string()).unwrap_or_default(),
                    lock(&shared.readers).len()
                );
            }
            Some('?' | 'h') => {
                reply = "This is a YARP port.  Here are the commands it responds to:\r\n\
                         *       Gives a description of this port\r\n\
                         d       Signals the beginning of input for the port's owner\r\n\
                         q       Disconnects\r\n\
                         r       Reverse connection type to be a reader\r\n\
                         /port   Requests to send output to /port\r\n\
                         ?       Gives this help\r\n"
                    .into();
            }
            _ => {
                reply = "Port command not understood.\r\nType d to send data to the port's owner.\r\nType ? for help.\r\n".into();
            }
        }
        if acks {
            reply.push_str("<ACK>\r\n");
        }
        out.write_all(reply.as_bytes())?;
        out.flush()?;
    }
}

/// Honour a `/port` command: stream what we write to that port, over the text carrier (which
/// every YARP input accepts, whatever carrier was asked for in `tcp://port`). Only a port that
/// streams (one without a handler) connects out, never to itself, to another of its own
/// connections' sockets or to the name server, and at most [`MAX_CONNECTIONS`] times.
fn connect_out(shared: &Shared, target: &str) -> Result<(), YarpError> {
    let target = match target.split_once(":/") {
        Some((_carrier, rest)) => rest,
        None => target,
    };
    let refused = |reason: &str| YarpError::Serve {
        port: shared.name.clone(),
        reason: format!("will not connect to `{target}`: {reason}"),
    };
    if shared.handler.is_some() {
        return Err(refused(
            "this port answers messages; it writes nothing to stream",
        ));
    }
    if target == shared.name {
        return Err(refused("that is this port"));
    }
    if lock(&shared.readers).len() >= MAX_CONNECTIONS {
        return Err(refused("this port has as many readers as it serves"));
    }
    let contact = shared.ns.query(target)?;
    let addr = format!("{}:{}", contact.host, contact.port);
    let unreachable = |e: io::Error| YarpError::PortUnreachable {
        port: target.into(),
        addr: addr.clone(),
        reason: e.to_string(),
    };
    let sock: SocketAddr = addr.parse().map_err(|_| {
        unreachable(io::Error::new(
            io::ErrorKind::InvalidInput,
            "not an address",
        ))
    })?;
    if sock == shared.ns.addr() {
        return Err(refused("that is the name server"));
    }
    if sock == shared.addr {
        return Err(refused("that is this port"));
    }
    let mut s = TcpStream::connect_timeout(&sock, Duration::from_secs(3)).map_err(unreachable)?;
    s.write_all(format!("CONNECT {}\r\n", shared.name).as_bytes())
        .map_err(unreachable)?;
    let _ = s.set_write_timeout(Some(READER_WRITE_TIMEOUT));
    let id = shared.next_conn.fetch_add(1, Ordering::SeqCst);
    let mut drain = s.try_clone().map_err(unreachable)?;
    lock(&shared.readers).push((id, target.to_string(), s));
    // the far side greets us with `Welcome`; read what it sends so that it never fills the
    // buffer, and forget it as soon as it hangs up
    let weak = shared.me();
    let _ = std::thread::Builder::new().spawn(move || {
        let mut sink = [0u8; 256];
        while matches!(drain.read(&mut sink), Ok(n) if n > 0) {}
        if let Some(s) = weak.upgrade() {
            forget_reader(&s, id);
        }
    });
    Ok(())
}

fn read_i32(s: &mut TcpStream) -> io::Result<i32> {
    let mut b = [0u8; 4];
    s.read_exact(&mut b)?;
    Ok(i32::from_le_bytes(b))
}

fn garbage(what: &str) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, what.to_string())
}

fn serve_binary(mut stream: TcpStream, shared: &Shared, acks: bool) -> io::Result<()> {
    let len = read_i32(&mut stream)?;
    if !(0..=1000).contains(&len) {
        return Err(garbage("sender name length"));
    }
    let mut from = vec![0u8; len as usize];
    stream.read_exact(&mut from)?;
    let port = stream
        .local_addr()
        .map(|a| a.port())
        .unwrap_or(0)
        .to_le_bytes();
    stream.write_all(&[b'Y', b'A', port[0], port[1], 0, 0, b'R', b'P'])?;
    loop {
        if shared.stop.load(Ordering::SeqCst) {
            return Ok(());
        }
        // silence between messages may last; once a message has begun it must come whole
        stream.set_read_timeout(Some(IDLE_TIMEOUT))?;
        let mut head = [0u8; 8];
        match stream.read_exact(&mut head) {
            Ok(()) => {}
            Err(_) => return Ok(()),
        }
        stream.set_read_timeout(Some(HANDSHAKE_TIMEOUT))?;
        if &head[..2] != b"YA"
            || &head[6..] != b"RP"
            || i32::from_le_bytes([head[2], head[3], head[4], head[5]]) != 10
        {
            return Err(garbage("message header"));
        }
        let mut index = [0u8; 10];
        stream.read_exact(&mut index)?;
        let (blocks, replies) = (index[0] as usize, index[1] as usize);
        let mut total = 0usize;
        for _ in 0..blocks + replies {
            let n = read_i32(&mut stream)?;
            if n < 0 {
                return Err(garbage("block length"));
            }
            total += n as usize;
        }
        if total > MAX_MESSAGE {
            return Err(garbage("message too long"));
        }
        let mut body = vec![0u8; total];
        stream.read_exact(&mut body)?;
        let (key, payload) = port_command(&body)?;
        match key {
            b'd' | b'D' => {
                let answer = match Bottle::from_bytes(payload) {
                    Ok((msg, _)) => shared.handler.as_ref().and_then(|h| h(&msg)),
                    Err(e) => Some(fail(&format!("cannot read the message: {}", e.reason))),
                };
                if key == b'd' {
                    // the writer waits for a reply: an empty Bottle when we have nothing to say
                    stream.write_all(&answer.unwrap_or_default().to_bytes())?;
                }
            }
            b'a' => {
                let answer = match Bottle::from_bytes(payload) {
                    Ok((msg, _)) => admin(shared, &msg),
                    Err(e) => fail(&format!("cannot read the message: {}", e.reason)),
                };
                stream.write_all(&answer.to_bytes())?;
            }
            b'q' => {
                if acks {
                    stream.write_all(b"YA\0\0\0\0RP")?;
                }
                return Ok(());
            }
            b'/' => {
                let target = String::from_utf8_lossy(payload)
                    .trim_end_matches('\0')
                    .to_string();
                let _ = connect_out(shared, &target);
            }
            _ => {}
        }
        if acks {
            stream.write_all(b"YA\0\0\0\0RP")?;
        }
        stream.flush()?;
    }
}

/// The port command at the start of a binary message: its key and what follows it.
fn port_command(body: &[u8]) -> io::Result<(u8, &[u8])> {
    if body.len() < 8 || body[4] != b'~' {
        return Err(garbage("port command"));
    }
    let key = body[5];
    if key != 0 {
        return Ok((key, &body[8..]));
    }
    // a command given as text: `q`, `/port`, `d <envelope>` ...; the Bottle (if any) follows
    let rest = &body[8..];
    let end = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
    let text = &rest[..end];
    let after = if end < rest.len() {
        &rest[end + 1..]
    } else {
        &[][..]
    };
    match text.first() {
        Some(b'/') => Ok((b'/', text)),
        Some(&k) => Ok((k, after)),
        None => Ok((0, after)),
    }
}

fn fail(why: &str) -> Bottle {
    Bottle::new(vec![Value::vocab("fail"), Value::str(why)])
}

/// Answer an administrative message (`a`), the way YARP's `PortCore::adminBlock` does for the
/// commands the `yarp` companion sends: `[list] [out|in] [port]`, `[add] port`, `[del] port`,
/// `[ver]`, `[help]`.
fn admin(shared: &Shared, msg: &Bottle) -> Bottle {
    let word = |i: usize| msg.get(i).and_then(Value::as_word).unwrap_or_default();
    match word(0).as_str() {
        "list" => {
            let readers = lock(&shared.readers);
            let target = word(2);
            if word(1) != "out" {
                return Bottle::default();
            }
            if target.is_empty() {
                return Bottle::new(
                    readers
                        .iter()
                        .map(|(_, n, _)| Value::str(n.clone()))
                        .collect(),
                );
            }
            match readers.iter().find(|(_, n, _)| *n == target) {
                Some((_, n, _)) => Bottle::new(vec![
                    Value::List(vec![Value::str("from"), Value::str(shared.name.clone())]),
                    Value::List(vec![Value::str("to"), Value::str(n.clone())]),
                    Value::List(vec![Value::str("carrier"), Value::str("text")]),
                ]),
                None => Bottle::default(),
            }
        }
        "add" => {
            let target = word(1);
            match connect_out(shared, &target) {
                Ok(()) => Bottle::new(vec![
                    Value::Int(0),
                    Value::str(format!(
                        "Added connection from {} to {target}\r\n",
                        shared.name
                    )),
                ]),
                Err(e) => Bottle::new(vec![Value::Int(-1), Value::str(format!("{e}\r\n"))]),
            }
        }
        "del" => {
            let target = word(1);
            let mut readers = lock(&shared.readers);
            let before = readers.len();
            readers.retain(|(_, n, s)| {
                let keep = *n != target;
                if !keep {
                    let _ = s.shutdown(Shutdown::Both);
                }
                keep
            });
            if readers.len() < before {
                Bottle::new(vec![
                    Value::Int(0),
                    Value::str(format!(
                        "Removed connection from {} to {target}\r\n",
                        shared.name
                    )),
                ])
            } else {
                Bottle::new(vec![
                    Value::Int(-1),
                    Value::str(format!(
                        "Could not find an outgoing connection to {target}\r\n"
                    )),
                ])
            }
        }
        "ver" => Bottle::new(vec![
            Value::vocab("ver"),
            Value::Int(1),
            Value::Int(2),
            Value::Int(3),
        ]),
        "help" => Bottle::new(vec![
            Value::vocab("many"),
            Value::str("[list] [out]            # list output connections"),
            Value::str("[add] $portname         # add an output connection"),
            Value::str("[del] $portname         # remove an output connection"),
        ]),
        other => fail(&format!(
            "`{other}` is not an administrative command this port knows"
        )),
    }
}
