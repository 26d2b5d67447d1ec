//! A TCP connection read line by line against a deadline, shared by every text-carrier client.

use std::io::{self, BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// What reading a line can end in besides a line.
#[derive(Debug)]
pub enum ReadFail {
    /// The deadline passed first.
    Timeout,
    /// The other side closed the connection.
    Closed,
    /// A line longer than [`MAX_LINE`] (it is not kept).
    TooLong,
    /// Any other socket error.
    Io(io::Error),
}

/// The longest line accepted; a peer that sends more without a newline is taken for garbage
/// (nothing YARP sends as text comes near it).
pub const MAX_LINE: usize = 16 << 20;

/// A connected socket with a line buffer that survives timeouts (a partial line is kept).
pub struct LineConn {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
    partial: Vec<u8>,
    /// How much of `partial` is known to hold no newline (so it is never scanned twice).
    scanned: usize,
}

impl LineConn {
    /// Connect within `timeout` to the first address `host:port` resolves to.
    pub fn connect(host: &str, port: u16, timeout: Duration) -> io::Result<LineConn> {
        let addr: SocketAddr = (host, port).to_socket_addrs()?.next().ok_or_else(|| {
            io::Error::new(io::ErrorKind::NotFound, "the host name has no address")
        })?;
        let stream = TcpStream::connect_timeout(&addr, timeout)?;
        LineConn::from_stream(stream)
    }

    pub fn from_stream(stream: TcpStream) -> io::Result<LineConn> {
        stream.set_nodelay(true)?;
        let writer = stream.try_clone()?;
        Ok(LineConn {
            reader: BufReader::new(stream),
            writer,
            partial: Vec::new(),
            scanned: 0,
        })
    }

    pub fn send(&mut self, text: &str) -> io::Result<()> {
        self.writer.write_all(text.as_bytes())?;
        self.writer.flush()
    }

    pub fn set_write_timeout(&self, t: Duration) -> io::Result<()> {
        self.writer
            .set_write_timeout(Some(t.max(Duration::from_millis(1))))
    }

    /// The next line without its `\r\n`, or why none came before `deadline`.
    pub fn read_line(&mut self, deadline: Instant) -> Result<String, ReadFail> {
        loop {
            if let Some(at) = self.partial[self.scanned..]
                .iter()
                .position(|&b| b == b'\n')
            {
                let end = self.scanned + at;
                self.scanned = 0;
                let mut line: Vec<u8> = self.partial.drain(..=end).collect();
                line.pop();
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                return Ok(String::from_utf8_lossy(&line).into_owned());
            }
            self.scanned = self.partial.len();
            if self.partial.len() > MAX_LINE {
                self.partial.clear();
                self.scanned = 0;
                return Err(ReadFail::TooLong);
            }
            let now = Instant::now();
            if now >= deadline {
                return Err(ReadFail::Timeout);
            }
            let left = (deadline - now).max(Duration::from_millis(1));
            self.reader
                .get_ref()
                .set_read_timeout(Some(left))
                .map_err(ReadFail::Io)?;
            let buf = match self.reader.fill_buf() {
                Ok(b) => b,
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(ReadFail::Timeout);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) if is_reset(&e) => return Err(ReadFail::Closed),
                Err(e) => return Err(ReadFail::Io(e)),
            };
            if buf.is_empty() {
                return Err(ReadFail::Closed);
            }
            let n = buf.len();
            self.partial.extend_from_slice(buf);
            self.reader.consume(n);
        }
    }

    /// True when the other side has already closed (checked without blocking or consuming).
    pub fn peer_closed(&mut self) -> bool {
        if !self.reader.buffer().is_empty() || !self.partial.is_empty() {
            return false;
        }
        let sock = self.reader.get_ref();
        if sock.set_nonblocking(true).is_err() {
            return true;
        }
        let mut b = [0u8; 1];
        let closed = match sock.peek(&mut b) {
            Ok(0) => true,
            Ok(_) => false,
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => false,
            Err(_) => true,
        };
        let _ = sock.set_nonblocking(false);
        closed
    }

    /// The socket, for a caller that reads it raw from now on (buffered bytes are dropped).
    pub fn into_stream(self) -> TcpStream {
        self.reader.into_inner()
    }

    /// Close both directions now.
    pub fn shutdown(&self) {
        let _ = self.writer.shutdown(std::net::Shutdown::Both);
    }
}

/// Errors that mean the peer went away rather than the socket failing.
pub fn is_reset(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::BrokenPipe
            | io::ErrorKind::UnexpectedEof
    )
}
