//! `dps serve` and `dps run --hardware` from the command line, without a name server: the
//! errors a user meets first, with their exit codes.

use std::process::Command;

fn dps(args: &[&str], conf_dir: &std::path::Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dps"))
        .args(args)
        .env("YARP_CONFIG_HOME", conf_dir)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    (out.status.code().unwrap_or(-1), text)
}

/// A `yarp.conf` naming a port where no name server listens.
fn dead_conf() -> tempdir::Dir {
    let free = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap();
    let dir = tempdir::Dir::new();
    std::fs::write(
        dir.0.join("yarp.conf"),
        format!("127.0.0.1 {} yarp\n", free.port()),
    )
    .unwrap();
    dir
}

mod tempdir {
    pub struct Dir(pub std::path::PathBuf);
    impl Dir {
        pub fn new() -> Dir {
            use std::sync::atomic::{AtomicU32, Ordering};
            static N: AtomicU32 = AtomicU32::new(0);
            let p = std::env::temp_dir().join(format!(
                "dps-hw-cli-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::SeqCst)
            ));
            std::fs::create_dir_all(&p).unwrap();
            Dir(p)
        }
    }
    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

const SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/experiment-2-icub.dps"
);

#[test]
fn serve_without_a_name_server_is_a_diagnostic() {
    let conf = dead_conf();
    let (code, out) = dps(&["serve", SCENARIO, "--yarp", "/sim"], &conf.0);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("dps::yarp::name_server_down"), "{out}");
    assert!(out.contains("yarpserver"), "{out}");
}

#[test]
fn serve_with_a_bad_prefix_is_a_usage_error() {
    let conf = dead_conf();
    let (code, out) = dps(&["serve", SCENARIO, "--yarp", "sim"], &conf.0);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("--yarp `sim`"), "{out}");
}

#[test]
fn serve_an_unknown_profile_says_which_there_are() {
    let conf = dead_conf();
    let (code, out) = dps(
        &["serve", SCENARIO, "--yarp", "/sim", "--hardware", "icub"],
        &conf.0,
    );
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("dps::hardware::unknown_profile"), "{out}");
    assert!(out.contains("icub-are"), "{out}");
}

#[test]
fn serve_a_scenario_without_hardware_is_a_diagnostic() {
    let conf = dead_conf();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/experiment-2-sim.dps"
    );
    let (code, out) = dps(&["serve", file, "--yarp", "/sim"], &conf.0);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("use std::sandbox"), "{out}");
}
