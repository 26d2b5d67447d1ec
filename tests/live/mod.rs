//! Finding the live yarpserver and running the real `yarp` tool, for the live test groups.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use dps::yarp::NameServer;

/// The yarpserver (and the folders the `yarp` tool must use) for this test run.
pub struct Live {
    ns: NameServer,
    conf_dir: PathBuf,
    yarp_dir: PathBuf,
}

fn yarp_dir() -> PathBuf {
    std::env::var_os("DPS_YARP_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("target")
                .join("yarp")
        })
}

fn find() -> Result<Live, String> {
    let conf_dir = match std::env::var_os("YARP_CONFIG_HOME") {
        Some(d) if PathBuf::from(&d).join("yarp.conf").exists() => PathBuf::from(d),
        _ => yarp_dir().join("conf"),
    };
    let conf = conf_dir.join("yarp.conf");
    if !conf.exists() {
        return Err(format!(
            "no {} (start the server with `bash .ci/yarp/start.sh`)",
            conf.display()
        ));
    }
    let addr = dps::yarp::name::read_config(&conf).map_err(|e| e.to_string())?;
    let ns = NameServer::at(addr).with_timeout(Duration::from_secs(3));
    ns.request("list")
        .map_err(|e| format!("{e} (start it with `bash .ci/yarp/start.sh`)"))?;
    Ok(Live {
        ns,
        conf_dir,
        yarp_dir: yarp_dir(),
    })
}

impl Live {
    /// The live server, or `None` (after saying why) when there is none and the `yarp-live`
    /// feature is off. With the feature on, a missing server fails the test.
    pub fn get() -> Option<&'static Live> {
        static LIVE: OnceLock<Result<Live, String>> = OnceLock::new();
        match LIVE.get_or_init(find) {
            Ok(l) => Some(l),
            Err(why) if cfg!(feature = "yarp-live") => {
                panic!("the yarp-live tests need a running yarpserver: {why}")
            }
            Err(why) => {
                // straight to stderr: the test harness would swallow `eprintln!` of a passing test
                let test = std::thread::current()
                    .name()
                    .unwrap_or("a yarp-live test")
                    .to_string();
                let _ = writeln!(
                    std::io::stderr(),
                    "skipped {test}: no live yarpserver ({why}); --features yarp-live makes this a failure"
                );
                None
            }
        }
    }

    pub fn ns(&self) -> NameServer {
        self.ns.clone()
    }

    pub fn conf_dir(&self) -> &PathBuf {
        &self.conf_dir
    }

    fn yarp_bin(&self) -> PathBuf {
        self.yarp_dir.join("build").join("bin").join("yarp")
    }

    /// A `yarp` command with YARP's files kept under target/yarp/ and ports on loopback.
    pub fn tool(&self, args: &[&str]) -> Command {
        let bin = self.yarp_bin();
        assert!(
            bin.exists(),
            "{} is missing: run `bash .ci/yarp/build.sh`",
            bin.display()
        );
        let mut c = Command::new(bin);
        c.args(args)
            .env("YARP_CONFIG_HOME", &self.conf_dir)
            .env("HOME", self.yarp_dir.join("home"))
            .env("YARP_DATA_HOME", self.yarp_dir.join("data"))
            .env("YARP_CACHE_HOME", self.yarp_dir.join("cache"))
            .env("YARP_IP", "127.0.0.1");
        c
    }

    fn wait_registered(&self, port: &str, child: &mut Child) {
        let deadline = Instant::now() + Duration::from_secs(10);
        // YARP registers a port a moment before it listens: wait for both
        // (a clean YARP conversation: a bare TCP probe can disturb a port's first read)
        let listening = |c: dps::yarp::Contact| {
            let Ok(mut s) = std::net::TcpStream::connect((c.host.as_str(), c.port)) else {
                return false;
            };
            let _ = s.set_read_timeout(Some(Duration::from_secs(2)));
            let mut welcome = [0u8; 7];
            s.write_all(b"CONNECT /dps/probe\n").is_ok()
                && s.read_exact(&mut welcome).is_ok()
                && &welcome == b"Welcome"
                && s.write_all(b"q\n").is_ok()
        };
        while !self.ns.query(port).is_ok_and(listening) {
            if let Ok(Some(status)) = child.try_wait() {
                panic!("`yarp` exited ({status}) before registering {port}");
            }
            assert!(
                Instant::now() < deadline,
                "`yarp` did not register {port} within 10 s"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Start `yarp ARGS` and wait until it has registered `port`; killed when dropped.
    pub fn spawn_tool(&self, args: &[&str], port: &str) -> Tool {
        let mut child = self
            .tool(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start yarp");
        self.wait_registered(port, &mut child);
        Tool(child)
    }

    /// As [`Live::spawn_tool`], with its standard input piped.
    pub fn spawn_tool_stdin(&self, args: &[&str], port: &str) -> Tool {
        let mut child = self
            .tool(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start yarp");
        self.wait_registered(port, &mut child);
        Tool(child)
    }

    /// As [`Live::spawn_tool`], with its standard output piped.
    pub fn spawn_tool_stdout(&self, args: &[&str], port: &str) -> Tool {
        let mut child = self
            .tool(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start yarp");
        self.wait_registered(port, &mut child);
        Tool(child)
    }

    /// Run `yarp ARGS` with `input` on its standard input; its output (both streams), after at
    /// most 15 s.
    pub fn run_tool(&self, args: &[&str], input: &str) -> String {
        let mut child = self
            .tool(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start yarp");
        if let Some(mut stdin) = child.stdin.take() {
            let _ = stdin.write_all(input.as_bytes());
        }
        let deadline = Instant::now() + Duration::from_secs(15);
        loop {
            if child.try_wait().ok().flatten().is_some() {
                break;
            }
            if Instant::now() > deadline {
                let _ = child.kill();
                let _ = child.wait();
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let mut out = String::new();
        if let Some(mut o) = child.stdout.take() {
            let _ = o.read_to_string(&mut out);
        }
        if let Some(mut e) = child.stderr.take() {
            let _ = e.read_to_string(&mut out);
        }
        out
    }
}

/// A running `yarp` process, killed when dropped.
pub struct Tool(pub Child);

impl std::ops::Deref for Tool {
    type Target = Child;
    fn deref(&self) -> &Child {
        &self.0
    }
}
impl std::ops::DerefMut for Tool {
    fn deref_mut(&mut self) -> &mut Child {
        &mut self.0
    }
}
impl Drop for Tool {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A port name no other test (or run) uses.
pub fn unique(stem: &str) -> String {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    format!(
        "{stem}/{}/{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    )
}

/// A diagnostic as the user would see it (no colour).
pub fn render(d: &dyn miette::Diagnostic) -> String {
    let mut out = String::new();
    let _ = miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(200)
        .render_report(&mut out, d);
    out
}
