//! The YARP name server (`yarpserver`, port `/root`): where ports are, and registering ours.
//!
//! Each request is one short text-carrier conversation: `CONNECT dps`, `d`, the request, then
//! the reply lines up to `*** end of message`, then `q`.

use std::net::{Ipv4Addr, SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::error::{YarpError, check_port_name};
use super::wire::{LineConn, ReadFail};

/// The default name-server address when no `yarp.conf` says otherwise.
pub const DEFAULT_NAME_SERVER: SocketAddr =
    SocketAddr::new(std::net::IpAddr::V4(Ipv4Addr::LOCALHOST), 10000);

/// Where a port can be reached.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Contact {
    pub name: String,
    pub host: String,
    pub port: u16,
    pub carrier: String,
}

/// A client of one name server.
#[derive(Clone, Debug)]
pub struct NameServer {
    addr: SocketAddr,
    timeout: Duration,
}

/// The `yarp.conf` YARP itself reads: `$YARP_CONFIG_HOME/yarp.conf`, else
/// `$XDG_CONFIG_HOME/yarp/yarp.conf`, else `~/.config/yarp/yarp.conf`.
pub fn config_file() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if let Some(dir) = var("YARP_CONFIG_HOME") {
        return Some(dir.join("yarp.conf"));
    }
    if let Some(dir) = var("XDG_CONFIG_HOME") {
        return Some(dir.join("yarp").join("yarp.conf"));
    }
    var("HOME").map(|h| h.join(".config").join("yarp").join("yarp.conf"))
}

/// `yarp.conf` files longer than this are refused unread.
pub const MAX_CONFIG_BYTES: u64 = 64 * 1024;

/// Read a `yarp.conf` (`HOST PORT [yarp]`, or the `[name]` group form).
pub fn read_config(path: &Path) -> Result<SocketAddr, YarpError> {
    let err = |reason: String| YarpError::Config {
        path: path.display().to_string(),
        reason,
    };
    // a yarp.conf is one line; a device or FIFO named there must not hang dps
    let text = match crate::files::read_text_bounded(path, MAX_CONFIG_BYTES) {
        Ok(Ok(t)) => t,
        Ok(Err(at)) => return Err(err(format!("it is not text (invalid byte at offset {at})"))),
        Err(e) => return Err(err(e.to_string())),
    };
    let words: Vec<&str> = text
        .split([' ', '\t', '\n', '\r', '"'])
        .filter(|w| !w.is_empty())
        .collect();
    let (host, port) = if words.first().is_some_and(|w| w.starts_with('[')) {
        let find = |key: &str| {
            words
                .iter()
                .position(|w| *w == key)
                .and_then(|i| words.get(i + 1))
                .copied()
        };
        (find("host"), find("port"))
    } else {
        (words.first().copied(), words.get(1).copied())
    };
    let (Some(host), Some(port)) = (host, port) else {
        return Err(err("it does not name a host and a port".into()));
    };
    let port: u16 = port
        .parse()
        .map_err(|_| err(format!("`{port}` is not a port number")))?;
    (host, port)
        .to_socket_addrs()
        .ok()
        .and_then(|mut a| a.next())
        .ok_or_else(|| err(format!("cannot resolve the host `{host}`")))
}

impl NameServer {
    /// The name server at `addr`.
    pub fn at(addr: SocketAddr) -> NameServer {
        NameServer {
            addr,
            timeout: Duration::from_secs(5),
        }
    }

    /// The name server YARP's own tools would use: the address in `yarp.conf`, or
    /// 127.0.0.1:10000 when there is no such file.
    pub fn locate() -> Result<NameServer, YarpError> {
        match config_file() {
            Some(path) if path.exists() => Ok(NameServer::at(read_config(&path)?)),
            _ => Ok(NameServer::at(DEFAULT_NAME_SERVER)),
        }
    }

    /// How long one request may take (connect + reply).
    pub fn with_timeout(mut self, timeout: Duration) -> NameServer {
        self.timeout = timeout;
        self
    }

    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Send one request and return the reply lines before `*** end of message`.
    pub fn request(&self, request: &str) -> Result<Vec<String>, YarpError> {
        let down = |reason: String| YarpError::NameServerDown {
            addr: self.addr,
            reason,
        };
        let deadline = Instant::now() + self.timeout;
        let mut conn =
            LineConn::connect(&self.addr.ip().to_string(), self.addr.port(), self.timeout)
                .map_err(|e| down(e.to_string()))?;
        let _ = conn.set_write_timeout(self.timeout);
        conn.send(&format!("CONNECT dps\nd\n{request}\n"))
            .map_err(|e| down(e.to_string()))?;
        let fail = |f: ReadFail| match f {
            ReadFail::Timeout => down(format!(
                "no reply to `{request}` within {} ms",
                self.timeout.as_millis()
            )),
            ReadFail::Closed => down("it closed the connection".into()),
            ReadFail::TooLong => down(format!(
                "its reply to `{request}` has a line longer than {} bytes",
                super::wire::MAX_LINE
            )),
            ReadFail::Io(e) => down(e.to_string()),
        };
        let welcome = conn.read_line(deadline).map_err(fail)?;
        if !welcome.starts_with("Welcome") {
            return Err(YarpError::NameServerReply {
                addr: self.addr,
                request: "CONNECT dps".into(),
                reply: welcome,
            });
        }
        let mut lines = Vec::new();
        loop {
            let line = conn.read_line(deadline).map_err(fail)?;
            if line.starts_with("*** end of message") {
                break;
            }
            lines.push(line);
            if lines.len() > 100_000 {
                return Err(YarpError::NameServerReply {
                    addr: self.addr,
                    request: request.into(),
                    reply: "an endless reply".into(),
                });
            }
        }
        let _ = conn.send("q\n");
        conn.shutdown();
        Ok(lines)
    }

    /// Where `port` is, or [`YarpError::NoSuchPort`].
    pub fn query(&self, port: &str) -> Result<Contact, YarpError> {
        check_port_name(port)?;
        let lines = self.request(&format!("query {port}"))?;
        match lines.iter().find_map(|l| parse_registration(l)) {
            Some(c) => Ok(c),
            None => Err(YarpError::NoSuchPort { port: port.into() }),
        }
    }

    /// Register `port` at `host:socket` with the `tcp` carrier (the default YARP writers use).
    pub fn register(&self, port: &str, host: &str, socket: u16) -> Result<Contact, YarpError> {
        check_port_name(port)?;
        let request = format!("register {port} tcp {host} {socket}");
        let lines = self.request(&request)?;
        lines
            .iter()
            .find_map(|l| parse_registration(l))
            .ok_or_else(|| YarpError::NameServerReply {
                addr: self.addr,
                request,
                reply: lines.join(" / "),
            })
    }

    /// Remove `port`'s registration (no error when it had none).
    pub fn unregister(&self, port: &str) -> Result<(), YarpError> {
        check_port_name(port)?;
        self.request(&format!("unregister {port}")).map(|_| ())
    }

    /// Every registered port.
    pub fn list(&self) -> Result<Vec<Contact>, YarpError> {
        Ok(self
            .request("list")?
            .iter()
            .filter_map(|l| parse_registration(l))
            .collect())
    }
}

/// `registration name /x ip 127.0.0.1 port 10002 type tcp`
pub fn parse_registration(line: &str) -> Option<Contact> {
    let w: Vec<&str> = line.split_whitespace().collect();
    let field = |key: &str| {
        w.iter()
            .position(|x| *x == key)
            .and_then(|i| w.get(i + 1))
            .copied()
    };
    if w.first() != Some(&"registration") {
        return None;
    }
    Some(Contact {
        name: field("name")?.to_string(),
        host: field("ip")?.to_string(),
        port: field("port")?.parse().ok()?,
        carrier: field("type").unwrap_or("tcp").to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registration_lines() {
        assert_eq!(
            parse_registration("registration name /test/rpc ip 127.0.0.1 port 10002 type tcp"),
            Some(Contact {
                name: "/test/rpc".into(),
                host: "127.0.0.1".into(),
                port: 10002,
                carrier: "tcp".into()
            })
        );
        assert_eq!(
            parse_registration("port (error -2 \"port not known\")"),
            None
        );
    }

    #[test]
    fn config_forms() {
        let dir = std::env::temp_dir().join(format!("dps-yarp-conf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("yarp.conf");
        std::fs::write(&f, "127.0.0.1 10123 yarp\n").unwrap();
        assert_eq!(read_config(&f).unwrap(), "127.0.0.1:10123".parse().unwrap());
        std::fs::write(&f, "[name]\nhost 127.0.0.1\nport 10124\n").unwrap();
        assert_eq!(read_config(&f).unwrap(), "127.0.0.1:10124".parse().unwrap());
        std::fs::write(&f, "garbage\n").unwrap();
        assert!(matches!(read_config(&f), Err(YarpError::Config { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
