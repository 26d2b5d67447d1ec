//! Live tests against a real `yarpserver` and the real `yarp` tool (YARP 3.5).
//!
//! Build and start the server first (see docs/hardware.md):
//!
//! ```text
//! bash .ci/yarp/build.sh && bash .ci/yarp/start.sh
//! cargo test --features yarp-live --test yarp_live
//! bash .ci/yarp/stop.sh
//! ```
//!
//! Without the `yarp-live` feature a missing server skips these tests (they say so and pass);
//! with it, a missing server fails them.

/// Our ports and client against hostile peers (issue 10).
#[path = "live/faults.rs"]
mod faults;
/// The hardware bodies and `dps serve` over the same server.
#[path = "live/hardware.rs"]
mod hardware;
mod live;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use dps::yarp::{Bottle, NameServer, Port, RpcClient, Subscriber, Timeouts, Value, YarpError};
use live::{Live, unique};

/// Short enough that a hang fails fast, long enough for a loaded CI machine.
fn quick() -> Timeouts {
    Timeouts {
        connect: Duration::from_secs(3),
        reply: Duration::from_secs(3),
        reconnects: 1,
    }
}

#[test]
fn name_server_register_query_unregister() {
    let Some(live) = Live::get() else { return };
    let ns = live.ns();
    let name = unique("/dps/test/ns");
    let c = ns.register(&name, "127.0.0.1", 10950).unwrap();
    assert_eq!(
        (c.name.as_str(), c.host.as_str(), c.port),
        (name.as_str(), "127.0.0.1", 10950)
    );
    assert_eq!(ns.query(&name).unwrap(), c);
    assert!(ns.list().unwrap().iter().any(|x| x.name == name));
    ns.unregister(&name).unwrap();
    match ns.query(&name) {
        Err(YarpError::NoSuchPort { port }) => assert_eq!(port, name),
        other => panic!("expected no such port, got {other:?}"),
    }
}

#[test]
fn our_client_against_yarp_rpcserver_echo() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/echo");
    let _server = live.spawn_tool(&["rpcserver", "--echo", &name], &name);
    let mut c = RpcClient::connect(&live.ns(), &name, quick()).unwrap();
    let msg = Bottle::parse("take (-0.3 0.0 0.05) left").unwrap();
    assert_eq!(c.call(&msg).unwrap(), msg);
    let msg = Bottle::parse("[home] all \"two words\" 7").unwrap();
    let reply = c.call(&msg).unwrap();
    assert_eq!(reply, msg);
    assert_eq!(reply.get(0), Some(&Value::vocab("home")));
    c.close();
}

#[test]
fn yarp_rpc_tool_talks_to_our_server_over_the_binary_carrier() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/ours");
    let seen: Arc<Mutex<Vec<Bottle>>> = Arc::default();
    let s = seen.clone();
    let port = Port::open(
        &live.ns(),
        &name,
        "127.0.0.1",
        Some(Arc::new(move |b: &Bottle| {
            s.lock().unwrap().push(b.clone());
            let mut reply = vec![Value::vocab("ack")];
            reply.extend(b.0.iter().cloned());
            Some(Bottle(reply))
        })),
    )
    .unwrap();
    let out = live.run_tool(&["rpc", &name], "take (-0.3 0.0 0.05) left\n[home] 3\n");
    assert!(
        out.contains(
            "Response: [ack] take (-0.299999999999999988898 0.0 0.0500000000000000027756) left"
        ),
        "yarp rpc printed:\n{out}"
    );
    assert!(
        out.contains("Response: [ack] [home] 3"),
        "yarp rpc printed:\n{out}"
    );
    let seen = seen.lock().unwrap().clone();
    assert_eq!(
        seen,
        vec![
            Bottle::parse("take (-0.3 0.0 0.05) left").unwrap(),
            Bottle::parse("[home] 3").unwrap()
        ]
    );
    port.close().unwrap();
    assert!(matches!(
        live.ns().query(&name),
        Err(YarpError::NoSuchPort { .. })
    ));
}

#[test]
fn our_client_against_our_server_over_the_text_carrier() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/text");
    let port = Port::open(
        &live.ns(),
        &name,
        "127.0.0.1",
        Some(Arc::new(|b: &Bottle| Some(b.clone()))),
    )
    .unwrap();
    let mut c = RpcClient::connect(&live.ns(), &name, quick()).unwrap();
    for text in [
        "reach x 2.0 y 3.0",
        "(nested (lists \"and strings\")) [ack]",
        "",
    ] {
        let b = Bottle::parse(text).unwrap();
        assert_eq!(c.call(&b).unwrap(), b);
    }
    c.send(&Bottle::parse("no reply wanted").unwrap()).unwrap();
    port.close().unwrap();
}

#[test]
fn subscriber_reads_what_yarp_write_streams() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/write");
    let mut writer = live.spawn_tool_stdin(&["write", &name], &name);
    let mut sub = Subscriber::connect(&live.ns(), &name, &quick()).unwrap();
    // let the reverse connection settle before writing
    std::thread::sleep(Duration::from_millis(300));
    let stdin = writer.stdin.as_mut().unwrap();
    stdin
        .write_all(b"observation name cube Self_flag 0 x 2 y 3\nsecond (1 2.5)\n")
        .unwrap();
    stdin.flush().unwrap();
    let a = sub.read(Duration::from_secs(5)).unwrap();
    assert_eq!(
        a,
        Bottle::parse("observation name cube Self_flag 0 x 2 y 3").unwrap()
    );
    let b = sub.read(Duration::from_secs(5)).unwrap();
    assert_eq!(b, Bottle::parse("second (1 2.5)").unwrap());
    let t = Instant::now();
    assert!(matches!(
        sub.read(Duration::from_millis(200)),
        Err(YarpError::Timeout { .. })
    ));
    assert!(t.elapsed() < Duration::from_secs(2));
}

#[test]
fn yarp_read_receives_what_our_port_writes() {
    let Some(live) = Live::get() else { return };
    let out_name = unique("/dps/test/out");
    let in_name = unique("/dps/test/in");
    let port = Port::open(&live.ns(), &out_name, "127.0.0.1", None).unwrap();
    let mut reader = live.spawn_tool_stdout(&["read", &in_name], &in_name);
    // the companion's `yarp connect` sends our port the `/in` command over the tcp carrier
    let connected = live.run_tool(&["connect", &out_name, &in_name], "");
    let deadline = Instant::now() + Duration::from_secs(5);
    while port.reader_count() == 0 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(port.reader_count(), 1, "yarp connect printed: {connected}");
    port.write(&Bottle::parse("SUCCESS (x 2.5)").unwrap());
    // `yarp read` prints what it receives among its own log lines
    let lines = BufReader::new(reader.stdout.take().unwrap());
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in lines.lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let mut got = Vec::new();
    while let Ok(line) = rx.recv_timeout(Duration::from_secs(5)) {
        let done = line == "SUCCESS (x 2.5)";
        got.push(line);
        if done {
            break;
        }
    }
    assert_eq!(
        got.last().map(String::as_str),
        Some("SUCCESS (x 2.5)"),
        "yarp read printed {got:?}"
    );
    port.close().unwrap();
}

#[test]
fn name_server_down_is_a_clear_error() {
    // nothing listens on this port: bind it, note it, free it
    let free = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let ns = NameServer::at(free).with_timeout(Duration::from_millis(500));
    let t = Instant::now();
    let err = ns.query("/anything").unwrap_err();
    assert!(matches!(err, YarpError::NameServerDown { .. }), "{err:?}");
    assert!(t.elapsed() < Duration::from_secs(3));
    let text = live::render(&err);
    assert!(text.contains("dps::yarp::name_server_down"), "{text}");
    assert!(text.contains("yarpserver"), "{text}");
}

#[test]
fn a_port_nobody_registered_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let err = RpcClient::connect(&live.ns(), "/dps/test/nobody/here", quick())
        .err()
        .unwrap();
    assert!(matches!(err, YarpError::NoSuchPort { .. }), "{err:?}");
    assert!(live::render(&err).contains("dps::yarp::no_such_port"));
}

#[test]
fn a_registered_port_with_nothing_behind_it_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/stale");
    let free = TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    live.ns().register(&name, "127.0.0.1", free.port()).unwrap();
    let err = RpcClient::connect(&live.ns(), &name, quick())
        .err()
        .unwrap();
    live.ns().unregister(&name).unwrap();
    assert!(matches!(err, YarpError::PortUnreachable { .. }), "{err:?}");
}

/// A misbehaving port: greets, then does `after_request` with the socket once a request came.
fn fake_port(
    live: &Live,
    name: &str,
    after_request: fn(&mut TcpStream),
) -> std::thread::JoinHandle<()> {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    live.ns()
        .register(name, "127.0.0.1", listener.local_addr().unwrap().port())
        .unwrap();
    std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut r = BufReader::new(s.try_clone().unwrap());
        let mut line = String::new();
        r.read_line(&mut line).unwrap(); // CONNACK /dps
        s.write_all(b"Welcome /dps\r\n").unwrap();
        line.clear();
        r.read_line(&mut line).unwrap(); // d
        line.clear();
        r.read_line(&mut line).unwrap(); // the bottle
        after_request(&mut s);
    })
}

#[test]
fn port_vanishing_mid_conversation_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/vanish");
    let fake = fake_port(live, &name, |s| {
        let _ = s.shutdown(std::net::Shutdown::Both);
    });
    let mut c = RpcClient::connect(&live.ns(), &name, quick()).unwrap();
    let t = Instant::now();
    let err = c.call(&Bottle::parse("grasp").unwrap()).unwrap_err();
    fake.join().unwrap();
    live.ns().unregister(&name).unwrap();
    assert!(matches!(err, YarpError::Disconnected { .. }), "{err:?}");
    assert!(t.elapsed() < Duration::from_secs(3));
    assert!(live::render(&err).contains("dps::yarp::disconnected"));
    // the port is gone for good now: the next call says so instead of hanging
    let err = c.call(&Bottle::parse("grasp").unwrap()).unwrap_err();
    assert!(matches!(err, YarpError::NoSuchPort { .. }), "{err:?}");
}

#[test]
fn garbage_reply_is_a_clear_error() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/garbage");
    let fake = fake_port(live, &name, |s| {
        s.write_all(b"((( \"unclosed\r\n<ACK>\r\n").unwrap();
        let mut sink = Vec::new();
        let _ = s.read_to_end(&mut sink);
    });
    let mut c = RpcClient::connect(&live.ns(), &name, quick()).unwrap();
    let err = c.call(&Bottle::parse("home").unwrap()).unwrap_err();
    assert!(matches!(err, YarpError::Garbage { .. }), "{err:?}");
    assert!(live::render(&err).contains("dps::yarp::garbage"));
    c.close();
    fake.join().unwrap();
    live.ns().unregister(&name).unwrap();
}

#[test]
fn reply_that_never_comes_times_out() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/silent");
    let fake = fake_port(live, &name, |s| {
        // hold the connection open, say nothing
        let mut sink = Vec::new();
        let _ = s.read_to_end(&mut sink);
    });
    let timeouts = Timeouts {
        reply: Duration::from_millis(800),
        ..quick()
    };
    let mut c = RpcClient::connect(&live.ns(), &name, timeouts).unwrap();
    let t = Instant::now();
    let err = c.call(&Bottle::parse("take (0 0 0)").unwrap()).unwrap_err();
    let took = t.elapsed();
    assert!(matches!(err, YarpError::Timeout { .. }), "{err:?}");
    assert!(
        took >= Duration::from_millis(700) && took < Duration::from_secs(3),
        "{took:?}"
    );
    let text = live::render(&err);
    assert!(text.contains("within 800 ms"), "{text}");
    drop(c);
    fake.join().unwrap();
    live.ns().unregister(&name).unwrap();
}

#[test]
fn our_client_reconnects_to_a_restarted_port() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/restart");
    let echo = || -> dps::yarp::Handler { Arc::new(|b: &Bottle| Some(b.clone())) };
    let port = Port::open(&live.ns(), &name, "127.0.0.1", Some(echo())).unwrap();
    let mut c = RpcClient::connect(&live.ns(), &name, quick()).unwrap();
    let msg = Bottle::parse("home").unwrap();
    assert_eq!(c.call(&msg).unwrap(), msg);
    port.close().unwrap();
    // the module comes back (on another socket port): the client finds it again
    let port = Port::open(&live.ns(), &name, "127.0.0.1", Some(echo())).unwrap();
    assert_eq!(c.call(&msg).unwrap(), msg);
    port.close().unwrap();
}

#[test]
fn yarp_write_sends_to_our_port_over_the_binary_carrier() {
    let Some(live) = Live::get() else { return };
    let name = unique("/dps/test/sink");
    let seen: Arc<Mutex<Vec<Bottle>>> = Arc::default();
    let s = seen.clone();
    let port = Port::open(
        &live.ns(),
        &name,
        "127.0.0.1",
        Some(Arc::new(move |b: &Bottle| {
            s.lock().unwrap().push(b.clone());
            None
        })),
    )
    .unwrap();
    let writer = unique("/dps/test/writer");
    live.run_tool(
        &["write", &writer, &name],
        "reach x 2.0 y 3.0\n\"a string\" [ok] (1 2)\n",
    );
    let deadline = Instant::now() + Duration::from_secs(5);
    while seen.lock().unwrap().len() < 2 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        *seen.lock().unwrap(),
        vec![
            Bottle::parse("reach x 2.0 y 3.0").unwrap(),
            Bottle::parse("\"a string\" [ok] (1 2)").unwrap()
        ]
    );
    port.close().unwrap();
}
