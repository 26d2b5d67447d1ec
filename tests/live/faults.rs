//! Faults against the real name server (issue 10, items 5 and 6): our ports survive clients
//! that hang up, flood, dawdle or send endless lines; our client never waits past its limits.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use dps::yarp::{Bottle, Port, Subscriber, Timeouts, YarpError};

use super::live::{Live, render, unique};

fn quick() -> Timeouts {
    Timeouts {
        connect: Duration::from_secs(3),
        reply: Duration::from_secs(3),
        reconnects: 0,
    }
}

/// The file descriptors this process has open (our ports serve in this process).
fn open_fds() -> usize {
    std::fs::read_dir("/proc/self/fd")
        .map(|d| d.count())
        .unwrap_or(0)
}

fn rpc_port(live: &Live, name: &str) -> Port {
    let handler: dps::yarp::Handler = Arc::new(|_m: &Bottle| Some(Bottle::parse("[ack]").unwrap()));
    Port::open(&live.ns(), name, "127.0.0.1", Some(handler)).unwrap()
}

/// `yarp rpc`-style text request on a fresh connection: the reply lines before `<ACK>`.
fn ask(port: &Port, request: &str) -> String {
    let mut s = TcpStream::connect(port.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(format!("CONNACK /probe\r\nd\r\n{request}\r\n").as_bytes())
        .unwrap();
    let mut r = BufReader::new(s);
    let mut out = String::new();
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).unwrap_or(0) == 0 || line.starts_with("<ACK>") {
            return out;
        }
        if !line.starts_with("Welcome") {
            out.push_str(&line);
        }
    }
}

#[test]
fn readers_that_hang_up_are_closed_at_once() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/hangup");
    let port = rpc_port(live, &name);
    let before = open_fds();
    for _ in 0..300 {
        let mut s = TcpStream::connect(port.addr()).unwrap();
        s.write_all(b"CONNECT /reader\r\nr\r\n").unwrap();
        drop(s);
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while port.reader_count() > 0 || open_fds() > before + 10 {
        assert!(
            Instant::now() < deadline,
            "{} readers and {} fds left (from {before})",
            port.reader_count(),
            open_fds()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // and it still answers
    assert!(ask(&port, "grasp").contains("[ack]"));
    port.close().unwrap();
}

#[test]
fn a_flood_of_silent_clients_is_capped_and_timed_out() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/flood");
    let port = rpc_port(live, &name);
    let cap = dps::yarp::server::MAX_CONNECTIONS;
    let silent: Vec<TcpStream> = (0..cap + 50)
        .map(|_| TcpStream::connect(port.addr()).unwrap())
        .collect();
    // the ones over the cap are closed at once: they read the end of the stream
    std::thread::sleep(Duration::from_millis(500));
    let mut closed = 0;
    for s in &silent {
        s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
        let mut b = [0u8; 1];
        if matches!((&*s).read(&mut b), Ok(0)) {
            closed += 1;
        }
    }
    assert!(
        closed >= 50,
        "only {closed} of the connections over the cap were closed"
    );
    // the others are closed when the handshake time is up, and the port serves again
    let start = Instant::now();
    for s in &silent {
        s.set_read_timeout(Some(dps::yarp::server::HANDSHAKE_TIMEOUT * 2))
            .unwrap();
        let mut b = [0u8; 1];
        assert!(matches!((&*s).read(&mut b), Ok(0) | Err(_)));
    }
    assert!(start.elapsed() < dps::yarp::server::HANDSHAKE_TIMEOUT * 2);
    assert!(ask(&port, "grasp").contains("[ack]"));
    port.close().unwrap();
}

#[test]
fn an_endless_line_is_cut_off_and_the_port_goes_on() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/endless");
    let port = rpc_port(live, &name);
    let mut s = TcpStream::connect(port.addr()).unwrap();
    s.set_write_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(b"CONNACK /probe\r\nd\r\n").unwrap();
    let chunk = vec![b'a'; 1 << 20];
    let mut sent = 0usize;
    while sent < 64 << 20 {
        if s.write_all(&chunk).is_err() {
            break;
        }
        sent += chunk.len();
    }
    assert!(sent < 64 << 20, "the port took 64 MiB without a newline");
    assert!(ask(&port, "grasp").contains("[ack]"));
    port.close().unwrap();
}

#[test]
fn a_port_does_not_connect_to_itself_or_answer_for_a_handler_port() {
    let Some(live) = Live::get() else { return };
    let out = unique("/dps/test/selfout");
    let streaming = Port::open(&live.ns(), &out, "127.0.0.1", None).unwrap();
    let mut s = TcpStream::connect(streaming.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(format!("CONNACK /probe\r\n{out}\r\n").as_bytes())
        .unwrap();
    let mut r = BufReader::new(s);
    let mut welcome = String::new();
    r.read_line(&mut welcome).unwrap();
    let mut reply = String::new();
    r.read_line(&mut reply).unwrap();
    assert!(reply.starts_with("Cannot connect"), "{reply}");
    assert_eq!(streaming.reader_count(), 0);
    // a port that answers messages writes nothing: it connects nowhere
    let name = unique("/dps/test/selfrpc");
    let rpc = rpc_port(live, &name);
    let mut s = TcpStream::connect(rpc.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s.write_all(format!("CONNACK /probe\r\n{out}\r\n").as_bytes())
        .unwrap();
    let mut r = BufReader::new(s);
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    line.clear();
    r.read_line(&mut line).unwrap();
    assert!(line.starts_with("Cannot connect"), "{line}");
    assert_eq!(rpc.reader_count(), 0);
    streaming.close().unwrap();
    rpc.close().unwrap();
}

/// A port that greets a reader, then sends `what` as fast as it can until the reader leaves.
fn streaming_fake(live: &Live, name: &str, what: &'static [u8]) -> std::thread::JoinHandle<()> {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    live.ns()
        .register(name, "127.0.0.1", listener.local_addr().unwrap().port())
        .unwrap();
    std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap(); // CONNECT /dps
        s.write_all(b"Welcome /dps\r\n").unwrap();
        let burst = what.repeat(1000);
        while s.write_all(&burst).is_ok() {}
    })
}

#[test]
fn draining_a_port_that_never_pauses_ends_in_time() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/torrent");
    let fake = streaming_fake(live, &name, b"D\r\nIn_Progress\r\n");
    let mut sub = Subscriber::connect(&live.ns(), &name, &quick()).unwrap();
    let start = Instant::now();
    let n = sub.drain(Duration::from_millis(300)).unwrap();
    let took = start.elapsed();
    assert!(n > 0);
    assert!(took < Duration::from_secs(3), "{took:?}");
    drop(sub);
    fake.join().unwrap();
    live.ns().unregister(&name).unwrap();
}

#[test]
fn garbage_on_a_sensor_port_is_reported_as_garbage() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/sensorjunk");
    let fake = streaming_fake(live, &name, b"hello there\r\n");
    let mut sub = Subscriber::connect(&live.ns(), &name, &quick()).unwrap();
    let err = sub.read(Duration::from_millis(500)).unwrap_err();
    assert!(matches!(err, YarpError::Garbage { .. }), "{err:?}");
    let text = render(&err);
    assert!(text.contains("hello there"), "{text}");
    drop(sub);
    fake.join().unwrap();
    live.ns().unregister(&name).unwrap();
}

#[test]
fn ctrl_c_during_a_wait_for_the_robot_says_so_and_saves_the_memory() {
    let Some(live) = Live::get() else { return };
    let prefix = unique("/dps/test/waiting");
    // an actionsRenderingEngine that takes commands and never answers
    let cmd = format!("{prefix}/cmd:io");
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    live.ns()
        .register(&cmd, "127.0.0.1", listener.local_addr().unwrap().port())
        .unwrap();
    let are = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap();
        s.write_all(b"Welcome /dps\r\n").unwrap();
        let mut sink = Vec::new();
        let _ = r.read_to_end(&mut sink);
    });
    let sensors = Port::open(
        &live.ns(),
        &format!("{prefix}/Sensors:o"),
        "127.0.0.1",
        None,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("dps-live-wait-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let memory = dir.join("m.json");
    let _ = std::fs::remove_file(&memory);
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/experiment-2-icub.dps"
    );
    let child = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args([
            "run",
            file,
            "--hardware",
            "icub-are",
            "--yarp",
            &prefix,
            "--quiet",
            "--memory-out",
            memory.to_str().unwrap(),
        ])
        .env("YARP_CONFIG_HOME", live.conf_dir())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(2));
    let t = Instant::now();
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(!err.contains("no reply"), "{err}");
    assert!(memory.exists(), "{err}");
    sensors.close().unwrap();
    are.join().unwrap();
    live.ns().unregister(&cmd).unwrap();
}
