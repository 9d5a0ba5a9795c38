//! The demo's client processes, started by re-running this binary with a hidden
//! subcommand: a PID position controller and a logger that writes a recording.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use daemon::{Command, EstimateSample, COMMAND_ENABLE, FLAG_DEVICE_ERROR, FLAG_STOPPING};
use estimator::{RawPair, RegisterDecoder, Transition, REGISTER_DEPTH};
use recording::{
    Channel1Meta, Channel2Meta, Cycle, CycleColumns, EdgeRow, Meta, RecordingWriter, SourceKind,
};
use stampd_ipc::{ClientPorts, ClientRole, IpcConfig};

/// Where the daemon's services are.
#[derive(Debug, Clone, clap::Args)]
pub struct ClientArgs {
    /// iceoryx2 service prefix.
    #[arg(long)]
    pub prefix: String,
    /// iceoryx2 root path.
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// Give up when no daemon appears within this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub connect_timeout: f64,
}

impl ClientArgs {
    fn ipc(&self) -> IpcConfig {
        let mut c = IpcConfig::with_prefix(&self.prefix);
        c.root = self.root.clone();
        c
    }
}

/// Opens the daemon's services, retrying until it is there.
pub fn connect(args: &ClientArgs, role: ClientRole) -> anyhow::Result<ClientPorts> {
    let start = Instant::now();
    loop {
        match ClientPorts::open(&args.ipc(), role) {
            Ok(p) => return Ok(p),
            Err(e) if start.elapsed().as_secs_f64() > args.connect_timeout => {
                return Err(e).context(format!("no daemon under {:?}", args.prefix));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// The demo's set point, counts of channel 1: one revolution each way, and a faster ripple.
pub fn set_point(t: f64) -> f64 {
    use std::f64::consts::TAU;
    400.0 * (TAU * 0.5 * t).sin() + 40.0 * (TAU * 3.0 * t).sin()
}

/// A PID position controller on the estimate, with velocity feed-forward.
#[derive(Debug, Clone, Copy)]
pub struct Pid {
    kp: f64,
    ki: f64,
    kd: f64,
    integral: f64,
}

impl Pid {
    /// Gains for the demo's motor (about 20 Hz bandwidth).
    pub fn demo() -> Self {
        Pid {
            kp: 0.024,
            ki: 0.1,
            kd: 3.9e-4,
            integral: 0.0,
        }
    }

    /// The command for estimate `e` at time `t` (s since the first estimate).
    pub fn volts(&mut self, e: &EstimateSample, t: f64, dt: f64) -> f64 {
        let r = set_point(t);
        let v_ref = (set_point(t + 1e-4) - set_point(t - 1e-4)) / 2e-4;
        let error = r - e.position;
        self.integral = (self.integral + error * dt).clamp(-50.0, 50.0);
        self.kp * error + self.ki * self.integral + self.kd * (v_ref - e.velocity)
    }
}

/// `stampd demo-controller`: answers every estimate with a PID command until the daemon goes.
pub fn controller(args: &ClientArgs) -> anyhow::Result<()> {
    let rt = daemon::config::RealtimeSection {
        priority: 70,
        ..Default::default()
    };
    // Best effort: the controller wants low latency too, but runs without it.
    let _ = daemon::realtime::setup_current_thread(&rt);
    let role = ClientRole {
        raw: false,
        controller: true,
    };
    let mut ports = connect(args, role)?;
    let mut pid = Pid::demo();
    let mut first_ns = None;
    let mut sequence = 0;
    let mut idle = Instant::now();
    loop {
        ports.wait_estimate_event(Duration::from_millis(50))?;
        let Some(e) = ports.latest_estimate()? else {
            if !ports.daemon_present() || idle.elapsed() > Duration::from_secs(2) {
                return Ok(());
            }
            continue;
        };
        idle = Instant::now();
        let t0 = *first_ns.get_or_insert(e.freeze_ns);
        let t = (e.freeze_ns - t0) as f64 * 1e-9;
        let volts = if e.flags & FLAG_DEVICE_ERROR != 0 {
            0.0
        } else {
            pid.volts(&e, t, 1e-3)
        };
        let command = Command {
            sequence,
            cycle_answered: e.cycle,
            volts,
            flags: COMMAND_ENABLE,
            _reserved: 0,
        };
        sequence += 1;
        ports.send_command(&command)?;
    }
}

/// Arguments of `stampd demo-logger`.
#[derive(Debug, Clone, clap::Args)]
pub struct LoggerArgs {
    #[command(flatten)]
    pub client: ClientArgs,
    /// The recording directory to create.
    #[arg(long)]
    pub out: PathBuf,
    /// Servo rate, Hz (for meta.toml).
    #[arg(long, default_value_t = 1000.0)]
    pub rate_hz: f64,
}

fn demo_meta(rate_hz: f64) -> Meta {
    let ch1 = Channel1Meta {
        counts_per_rev: 400,
        skip: 0,
    };
    let mut meta = Meta::new(20e6, rate_hz, ch1, SourceKind::Stampd);
    meta.ch2 = Some(Channel2Meta {
        counts_per_rev: 20_000,
        all_edges: true,
    });
    meta
}

fn cycle_row(e: &EstimateSample) -> Cycle {
    Cycle {
        cycle: e.cycle,
        t: e.freeze_ticks,
        ch1: e.count,
        ch2: Some(e.reference_count),
        u: Some(e.command_volts),
        x_est: Some(e.position),
        v_est: Some(e.velocity),
        a_est: Some(e.acceleration),
        flags: Some(e.flags),
        lost: None,
    }
}

/// `stampd demo-logger`: writes every estimate (cycles) and every stored transition of
/// channel 1 (edges, decoded from the raw snapshots) until the daemon goes.
pub fn logger(args: &LoggerArgs) -> anyhow::Result<()> {
    let role = ClientRole {
        raw: true,
        controller: false,
    };
    let mut ports = connect(&args.client, role)?;
    let mut w = RecordingWriter::create(&args.out, &demo_meta(args.rate_hz), CycleColumns::ALL)?;
    let mut decoder = RegisterDecoder::new();
    let mut last_edge_t = None;
    let mut last_cycle = None;
    let mut idle = Instant::now();
    loop {
        let mut got = false;
        while let Some(raw) = ports.receive_raw()? {
            got = true;
            if raw.flags & FLAG_DEVICE_ERROR != 0 {
                continue;
            }
            let pairs: [RawPair; REGISTER_DEPTH] = raw.channels[0].pairs.map(|p| RawPair {
                count: p.count,
                stamp: p.stamp,
            });
            let mut new = [Transition::default(); REGISTER_DEPTH];
            let Ok(d) = decoder.decode(&pairs, &mut new) else {
                continue;
            };
            for tr in &new[..d.new] {
                if last_edge_t.is_some_and(|t| tr.t < t) {
                    continue;
                }
                // A refused edge (lost stamps make a count jump) is left out, not fatal.
                if w.write_edge(EdgeRow {
                    t: tr.t,
                    ch: 1,
                    count: tr.count,
                    gap: false,
                })
                .is_ok()
                {
                    last_edge_t = Some(tr.t);
                }
            }
        }
        while let Some(e) = ports.receive_estimate()? {
            got = true;
            // No measurement in these: the stop announcement and device errors.
            if last_cycle.is_some_and(|c| e.cycle <= c)
                || e.flags & (FLAG_STOPPING | FLAG_DEVICE_ERROR) != 0
            {
                continue;
            }
            last_cycle = Some(e.cycle);
            w.write_cycle(cycle_row(&e))?;
        }
        if got {
            idle = Instant::now();
        } else if !ports.daemon_present() || idle.elapsed() > Duration::from_secs(2) {
            break;
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    w.finish()?;
    Ok(())
}

/// Checks that `path` can be created as a recording.
pub fn check_out(path: &Path) -> anyhow::Result<()> {
    if path.exists() {
        bail!(
            "{} already exists; the demo writes a new recording",
            path.display()
        );
    }
    Ok(())
}
