//! One controller at a time: a second one is refused with a clear error, and a controller
//! that crashed (no clean-up of its own) is removed by the dead-node sweep so the next one
//! can attach, without restarting the daemon.

use crate::common;

use std::process::{Command as Process, Stdio};
use std::time::Duration;

use common::{isolated, within};
use ipc::{remove_dead_nodes, ClientPorts, ClientRole, DaemonPorts, IpcConfig, IpcSetupError};
use shm_schema::{Command, COMMAND_ENABLE};

const LIMIT: Duration = Duration::from_secs(60);
const CHILD_PREFIX: &str = "STAMPD_IPC_TEST_PREFIX";
const CHILD_ROOT: &str = "STAMPD_IPC_TEST_ROOT";

fn controller() -> ClientRole {
    ClientRole { raw: false, controller: true }
}

fn command(cycle: u64) -> Command {
    Command {
        sequence: cycle,
        cycle_answered: cycle,
        volts: 1.0,
        flags: COMMAND_ENABLE,
        _reserved: 0,
    }
}

#[test]
fn a_second_controller_is_refused_until_the_first_leaves() {
    within(LIMIT, || {
        let (config, _root) = isolated("second");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut first = ClientPorts::open(&config, controller()).unwrap();
        let err = ClientPorts::open(&config, controller()).unwrap_err();
        assert!(matches!(err, IpcSetupError::ControllerBusy { .. }), "{err}");
        let text = err.to_string();
        assert!(text.contains("another controller"), "{text}");
        assert!(text.contains(&format!("{}/command", config.prefix)), "{text}");
        // A plain client (no command role) is still welcome.
        let _monitor = ClientPorts::open(&config, ClientRole::default()).unwrap();

        first.send_command(&command(1)).unwrap();
        assert_eq!(daemon.take_latest_command(), Some(command(1)));
        drop(first);
        let mut second = ClientPorts::open(&config, controller()).unwrap();
        second.send_command(&command(2)).unwrap();
        assert_eq!(daemon.take_latest_command(), Some(command(2)));
    });
}

/// Run by [`a_crashed_controller_is_swept_and_replaced`] in a child process: attaches as
/// the controller, sends one command, and kills itself with SIGKILL: no clean-up at all.
#[test]
#[ignore = "child process of a_crashed_controller_is_swept_and_replaced"]
fn child_controller_that_crashes() {
    let (Ok(prefix), Ok(root)) = (std::env::var(CHILD_PREFIX), std::env::var(CHILD_ROOT)) else {
        return;
    };
    let mut config = IpcConfig::with_prefix(&prefix);
    config.root = Some(root.into());
    let mut ports = ClientPorts::open(&config, controller()).unwrap();
    ports.send_command(&command(7)).unwrap();
    // SAFETY: kill(2) on our own pid; nothing runs after it.
    unsafe {
        libc::kill(libc::getpid(), libc::SIGKILL);
    }
    unreachable!("SIGKILL returned");
}

#[test]
fn a_crashed_controller_is_swept_and_replaced() {
    within(LIMIT, || {
        let (config, root) = isolated("crash");
        let mut daemon = DaemonPorts::new(&config).unwrap();
        let mut child = Process::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                "controller::child_controller_that_crashes",
                "--test-threads=1",
            ])
            .env(CHILD_PREFIX, &config.prefix)
            .env(CHILD_ROOT, root.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let status = testkit::poll(Duration::from_secs(30), "exit of the child controller", || {
            child.try_wait().unwrap()
        });
        assert!(!status.success(), "the child must have been killed");
        assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(libc::SIGKILL));
        // Its command arrived before it died; its publisher slot is still taken.
        assert_eq!(daemon.take_latest_command(), Some(command(7)));
        assert!(daemon.controller_attached());

        let sweep = remove_dead_nodes(&config).unwrap();
        assert!(sweep.dead >= 1 && sweep.removed >= 1, "{sweep:?}");
        assert!(!daemon.controller_attached(), "the dead controller is gone");
        let mut next = ClientPorts::open(&config, controller()).unwrap();
        next.send_command(&command(8)).unwrap();
        assert_eq!(daemon.take_latest_command(), Some(command(8)));
        // The daemon was unaffected: it still publishes.
        let mut client = ClientPorts::open(&config, ClientRole::default()).unwrap();
        daemon.publish_estimate(&common::estimate(1)).unwrap();
        common::relayed(&daemon, 1);
        assert_eq!(client.receive_estimate().unwrap(), Some(common::estimate(1)));
    });
}

/// The daemon never sees a controller's estimate subscriber without its command publisher:
/// an estimate the controller receives live was published while the daemon could see it
/// attached, so the safety rule (no publisher: 0 V, NO_CONTROLLER) waits for its answer.
/// The daemon's thread polls the two counts (subscribers first, then the publisher) while
/// each of 50 controllers opens; it catches the other order's window (subscriber first)
/// every time. The handshake keeps the drops out of the polling (a controller that closes
/// drops its subscriber first) and checks every controller once opened, whatever the
/// timing.
#[test]
fn a_controller_is_attached_before_it_can_receive_an_estimate() {
    use std::sync::mpsc;
    const OPENINGS: usize = 50;
    within(LIMIT, || {
        let (config, _root) = isolated("attach-order");
        let daemon = DaemonPorts::new(&config).unwrap();
        let (to_daemon, from_client) = mpsc::channel::<&str>();
        let (to_client, from_daemon) = mpsc::channel::<()>();
        let client_config = config.clone();
        let client = std::thread::spawn(move || {
            for _ in 0..OPENINGS {
                from_daemon.recv().unwrap();
                let ports = ClientPorts::open(&client_config, controller()).unwrap();
                to_daemon.send("opened").unwrap();
                from_daemon.recv().unwrap();
                drop(ports);
                to_daemon.send("closed").unwrap();
            }
        });
        let mut unattached_subscriber = 0;
        for _ in 0..OPENINGS {
            to_client.send(()).unwrap();
            while from_client.try_recv().is_err() {
                if daemon.estimate_subscribers() > 0 && !daemon.controller_attached() {
                    unattached_subscriber += 1;
                }
            }
            assert!(daemon.estimate_subscribers() > 0 && daemon.controller_attached());
            to_client.send(()).unwrap();
            assert_eq!(from_client.recv().unwrap(), "closed");
        }
        client.join().unwrap();
        assert_eq!(unattached_subscriber, 0, "polls that saw a subscriber but no publisher");
    });
}
