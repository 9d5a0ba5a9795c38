//! The operating data of a recording: every channel-1 transition with the reference's
//! position, velocity, acceleration, the command and the side of the play at its time.

use ::model::SideTracker;
use recording::Recording;

use crate::coverage::{self, Coverage};
use crate::LabError;

/// Where the reference position comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceKind {
    /// Channel 2's time stamps, interpolated linearly between its transitions.
    Stamps,
    /// Channel 2's per-cycle counts, interpolated linearly between freezes.
    Counts,
    /// No second encoder: a smoother over channel 1's own stamps driven by the plant model
    /// with the recorded command (`lab/README.md`, "Without channel 2").
    Plant,
}

impl ReferenceKind {
    /// A short name for reports and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceKind::Stamps => "ch2 stamps",
            ReferenceKind::Counts => "ch2 counts",
            ReferenceKind::Plant => "plant smoother over ch1 stamps",
        }
    }
}

/// One column per quantity, one row per channel-1 transition with a known position inside
/// the reference's coverage.
#[derive(Clone, Debug, Default)]
pub struct Edges {
    /// Time, s since the first freeze (device clock).
    pub t: Vec<f64>,
    /// The edge crossed: `e` lies between counts `e - 1` and `e`.
    pub edge: Vec<i64>,
    /// Nominal position `e - 0.5`, counts.
    pub position: Vec<f64>,
    /// Reference position, channel-1 counts.
    pub reference: Vec<f64>,
    /// Reference velocity, counts/s.
    pub velocity: Vec<f64>,
    /// Reference acceleration, counts/s².
    pub acceleration: Vec<f64>,
    /// Command during the transition's cycle, V (0 without commands).
    pub command: Vec<f64>,
    /// Side of the play, ±1 (0 before the first drive).
    pub side: Vec<f64>,
    /// Side of play that follows the motion, ±1: the sign of the last reference velocity
    /// beyond 5 % of its largest, held in between (0 before the first motion).
    pub motion_side: Vec<f64>,
    /// `sin` and `cos` of the edge's angle over a revolution.
    pub sin: Vec<f64>,
    /// See [`Edges::sin`].
    pub cos: Vec<f64>,
    /// Whether the reference reverses within 5 ms.
    pub near_reversal: Vec<bool>,
    /// Index (into [`Cycles`]) of the transition's cycle: the last freeze at or before it.
    pub cycle: Vec<usize>,
    /// Stretch of the recording between losses: it changes after lost channel-1 transitions
    /// and after a stretch without reference, and nothing is fitted across a change (each
    /// stretch gets its own counter alignment).
    pub segment: Vec<usize>,
    /// Where the reference is interpolated across a long silence of channel 2 (the body it
    /// measures stood or turned inside it), the range of the reference's true value less the
    /// interpolated one, channel-1 counts: the residual there is known only within it
    /// (`lab/README.md`, "The reference where channel 2 is silent"). Empty or `None`: resolved.
    pub slack: Vec<Option<[f64; 2]>>,
}

impl Edges {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The reference's slack at transition `i` ([`Edges::slack`]); `None` where it is resolved.
    pub fn slack(&self, i: usize) -> Option<[f64; 2]> {
        self.slack.get(i).copied().flatten()
    }

    /// Whether the reference is unresolved at some transition ([`Edges::slack`]).
    pub fn has_unresolved(&self) -> bool {
        self.slack.iter().any(Option::is_some)
    }

    /// The transitions where `keep` is true (`keep` one per transition).
    pub fn select(&self, keep: &[bool]) -> Edges {
        fn pick<T: Clone>(v: &[T], keep: &[bool]) -> Vec<T> {
            v.iter().zip(keep).filter(|(_, k)| **k).map(|(x, _)| x.clone()).collect()
        }
        Edges {
            t: pick(&self.t, keep),
            edge: pick(&self.edge, keep),
            position: pick(&self.position, keep),
            reference: pick(&self.reference, keep),
            velocity: pick(&self.velocity, keep),
            acceleration: pick(&self.acceleration, keep),
            command: pick(&self.command, keep),
            side: pick(&self.side, keep),
            motion_side: pick(&self.motion_side, keep),
            sin: pick(&self.sin, keep),
            cos: pick(&self.cos, keep),
            near_reversal: pick(&self.near_reversal, keep),
            cycle: pick(&self.cycle, keep),
            segment: pick(&self.segment, keep),
            slack: pick(&self.slack, keep),
        }
    }

    /// The ideal model's residual: measured position minus reference, counts.
    pub fn residual(&self, i: usize) -> f64 {
        self.position[i] - self.reference[i]
    }

    /// The operating condition at transition `i`, as the model's residual takes it.
    pub fn conditions(&self, i: usize) -> ::model::Conditions {
        ::model::Conditions {
            velocity: self.velocity[i],
            command: self.command[i],
            acceleration: self.acceleration[i],
            side: self.side[i],
            motion_side: self.motion_side[i],
            position: self.reference[i],
            t: self.t[i],
        }
    }
}

/// Per-cycle reference and timing.
#[derive(Clone, Debug, Default)]
pub struct Cycles {
    /// Freeze tick.
    pub tick: Vec<u64>,
    /// Cycle number.
    pub cycle: Vec<u64>,
    /// Channel-1 count at the freeze.
    pub ch1: Vec<i64>,
    /// Reference position at the freeze, channel-1 counts.
    pub reference: Vec<f64>,
    /// Reference velocity, counts per true second (the servo rate's second).
    pub velocity: Vec<f64>,
    /// Reference acceleration, counts/s².
    pub acceleration: Vec<f64>,
    /// Command, V (0 without).
    pub command: Vec<f64>,
}

/// A recording prepared for the analysis.
#[derive(Clone, Debug)]
pub struct Data {
    /// The recording's meta.
    pub meta: recording::Meta,
    /// Channel-1 counts per revolution.
    pub counts_per_rev: u32,
    /// Where the reference comes from.
    pub reference: ReferenceKind,
    /// Whether the recording has commands.
    pub has_command: bool,
    /// The transitions.
    pub edges: Edges,
    /// The cycles.
    pub cycles: Cycles,
    /// The reference's own quantization, channel-1 counts (one reference count; 0 for the
    /// plant reference).
    pub reference_step: f64,
    /// The lag from a change of sign of the drive to the change of [`Edges::side`], s:
    /// the time to cross the play, found as the lag that best explains the residual.
    pub side_lag_s: f64,
    /// The side of the play per cycle before the lag, ±1 (see [`Edges::side`]).
    pub drive_side: Vec<f64>,
    /// What of the recording could be analysed (gaps, cycles, seconds).
    pub coverage: Coverage,
    /// Tick intervals where the reference is unknown (a long loss of channel 2): nothing
    /// inside them is scored.
    pub reference_breaks: Vec<(u64, u64)>,
}

/// Time over which the reference velocity is differenced, s.
const VELOCITY_SPAN_S: f64 = 0.002;
/// Time over which the reference acceleration is differenced, s.
const ACCELERATION_SPAN_S: f64 = 0.004;
/// Half-width of the window counted as "near a reversal", s.
const REVERSAL_WINDOW_S: f64 = 0.005;

impl Data {
    /// Prepares `rec`; an error if it has no reference channel or too few transitions.
    pub fn new(rec: &Recording) -> Result<Data, LabError> {
        let meta = rec.meta.clone();
        let Some(ch2) = meta.ch2 else {
            return Err(LabError::NoReference);
        };
        if rec.cycles.len() < 3 {
            return Err(LabError::TooShort("fewer than 3 cycles".into()));
        }
        let mut ratio = f64::from(meta.ch1.counts_per_rev) / f64::from(ch2.counts_per_rev);
        let mut ch2_edges: Vec<(u64, f64)> = rec
            .edge_positions(2)
            .iter()
            .filter_map(|p| p.position.map(|x| (p.t, x * ratio)))
            .collect();
        let kind = if ch2_edges.len() >= 2 {
            ReferenceKind::Stamps
        } else if rec.cycles.iter().all(|c| c.ch2.is_some()) {
            ReferenceKind::Counts
        } else {
            return Err(LabError::NoReference);
        };
        let mut cycles = cycles(rec, kind, &ch2_edges, ratio);
        if counts_against(&cycles) {
            // The reference is mounted the other way round: it counts down when channel 1
            // counts up.
            ratio = -ratio;
            ch2_edges.iter_mut().for_each(|p| p.1 = -p.1);
            cycles = self::cycles(rec, kind, &ch2_edges, ratio);
        }
        Self::finish(rec, kind, &ch2_edges, cycles, ratio)
    }

    /// Prepares `rec` with the plant reference in place of channel 2 (whether or not the
    /// recording has one): a fixed-interval smoother over channel 1's stamps driven by
    /// `plant` with the recorded command.
    pub fn with_plant(rec: &Recording, plant: &crate::analog::Plant) -> Result<Data, LabError> {
        let points = crate::plant_reference::plant_points(rec, plant)?;
        let cycles = cycles(rec, ReferenceKind::Stamps, &points, 1.0);
        let mut data = Self::finish(rec, ReferenceKind::Stamps, &points, cycles, 1.0)?;
        data.reference = ReferenceKind::Plant;
        // A smoother has no quantization of its own, and no silences: it is not channel 2.
        data.reference_step = 0.0;
        data.edges.slack.clear();
        Ok(data)
    }

    /// The transitions and the side of the play, once the per-cycle reference is known.
    fn finish(
        rec: &Recording,
        kind: ReferenceKind,
        ch2_edges: &[(u64, f64)],
        cycles: Cycles,
        ratio: f64,
    ) -> Result<Data, LabError> {
        let meta = rec.meta.clone();
        let has_command = crate::data::has_command(rec);
        let breaks = coverage::reference_breaks(rec);
        let mut edges = edges(rec, kind, ch2_edges, &cycles, &breaks);
        align_segments(&mut edges);
        let drive_side = sides(&cycles, has_command);
        let motion_side = sides(&cycles, false);
        let lag = best_lag(&edges, &drive_side, rec.meta.servo_hz);
        for i in 0..edges.len() {
            edges.side[i] = drive_side[edges.cycle[i].saturating_sub(lag)];
            edges.motion_side.push(motion_side[edges.cycle[i]]);
        }
        if edges.len() < 10 {
            return Err(LabError::TooShort(format!(
                "only {} channel-1 transitions inside the reference's coverage",
                edges.len()
            )));
        }
        Ok(Data {
            counts_per_rev: meta.ch1.counts_per_rev,
            meta,
            reference: kind,
            has_command,
            edges,
            cycles,
            reference_step: ratio,
            side_lag_s: lag as f64 / rec.meta.servo_hz,
            drive_side,
            coverage: coverage::coverage(rec, &breaks),
            reference_breaks: breaks,
        })
    }

    /// Whether the reference is known at tick `t` (outside every reference break).
    pub fn reference_known(&self, t: u64) -> bool {
        !coverage::in_break(&self.reference_breaks, t)
    }

    /// True seconds per device tick, from the freeze times and the nominal servo rate.
    pub fn seconds_per_tick(&self) -> f64 {
        crate::freeze::seconds_per_tick(&self.cycles, self.meta.servo_hz, self.meta.clock_hz)
    }
}

/// Linear interpolation through `(tick, x)` points in time order, with a moving cursor.
struct Interpolator<'a> {
    points: &'a [(u64, f64)],
    i: usize,
}

impl<'a> Interpolator<'a> {
    fn new(points: &'a [(u64, f64)]) -> Self {
        Interpolator { points, i: 0 }
    }

    /// The position at `t`, `None` outside the points' span. Calls must come in time order.
    fn at(&mut self, t: u64) -> Option<f64> {
        let p = self.points;
        if p.len() < 2 || t < p[0].0 || t > p[p.len() - 1].0 {
            return None;
        }
        while self.i + 2 < p.len() && p[self.i + 1].0 < t {
            self.i += 1;
        }
        let (a, b) = (p[self.i], p[self.i + 1]);
        if b.0 == a.0 {
            return Some(b.1);
        }
        let f = (t - a.0) as f64 / (b.0 - a.0) as f64;
        Some(a.1 + f * (b.1 - a.1))
    }
}

fn cycles(rec: &Recording, kind: ReferenceKind, ch2: &[(u64, f64)], ratio: f64) -> Cycles {
    let n = rec.cycles.len();
    let mut out = Cycles {
        tick: Vec::with_capacity(n),
        cycle: Vec::with_capacity(n),
        ch1: Vec::with_capacity(n),
        reference: Vec::with_capacity(n),
        ..Cycles::default()
    };
    let mut interp = Interpolator::new(ch2);
    let mut last = ch2.first().map(|p| p.1).unwrap_or(0.0);
    for c in &rec.cycles {
        let x = match kind {
            ReferenceKind::Stamps | ReferenceKind::Plant => match interp.at(c.t) {
                Some(x) => x,
                // Before the first or after the last reference edge: hold what is known.
                None if ch2.last().is_some_and(|l| c.t > l.0) => ch2[ch2.len() - 1].1,
                None => last,
            },
            ReferenceKind::Counts => c.ch2.unwrap_or(0) as f64 * ratio,
        };
        last = x;
        out.tick.push(c.t);
        out.cycle.push(c.cycle);
        out.ch1.push(c.ch1);
        out.reference.push(x);
        out.command.push(c.u.unwrap_or(0.0));
    }
    let spt = crate::freeze::seconds_per_tick(&out, rec.meta.servo_hz, rec.meta.clock_hz);
    let span = |s: f64| ((s * rec.meta.servo_hz).round() as usize).max(1);
    out.velocity = derivative(&out.tick, &out.reference, span(VELOCITY_SPAN_S / 2.0), spt);
    out.acceleration = derivative(&out.tick, &out.velocity, span(ACCELERATION_SPAN_S / 2.0), spt);
    out
}

/// Whether the reference moves against channel 1 (summed products of their per-cycle steps
/// are negative).
fn counts_against(c: &Cycles) -> bool {
    let s: f64 = (1..c.ch1.len())
        .map(|k| (c.ch1[k] - c.ch1[k - 1]) as f64 * (c.reference[k] - c.reference[k - 1]))
        .sum();
    s < 0.0
}

/// Central difference of `x` over `±w` samples, per second (`spt` seconds per tick).
fn derivative(tick: &[u64], x: &[f64], w: usize, spt: f64) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(w), (k + w).min(n - 1));
            let dt = tick[b].saturating_sub(tick[a]) as f64 * spt;
            if dt > 0.0 {
                (x[b] - x[a]) / dt
            } else {
                0.0
            }
        })
        .collect()
}

fn edges(
    rec: &Recording,
    kind: ReferenceKind,
    ch2: &[(u64, f64)],
    cycles: &Cycles,
    breaks: &[(u64, u64)],
) -> Edges {
    let cpr = rec.meta.ch1.counts_per_rev;
    let t0 = cycles.tick[0];
    let clock = rec.meta.clock_hz;
    let per_cycle: Vec<(u64, f64)> =
        cycles.tick.iter().copied().zip(cycles.reference.iter().copied()).collect();
    let mut reference = Interpolator::new(match kind {
        ReferenceKind::Stamps | ReferenceKind::Plant => ch2,
        ReferenceKind::Counts => &per_cycle,
    });
    let reversals = reversal_mask(cycles, rec.meta.servo_hz);
    let step = ratio_of(rec);
    let mut silences = crate::reference_silence::Silences::new(ch2, clock, step);
    let mut out = Edges::default();
    let mut k = 0usize;
    let (mut segment, mut in_break) = (0usize, false);
    let gaps = rec.edges_of(1).map(|e| e.gap);
    for (p, gap) in rec.edge_positions(1).into_iter().zip(gaps) {
        // Nothing is fitted across lost transitions or a stretch without reference.
        let unknown = coverage::in_break(breaks, p.t);
        if gap || (unknown && !in_break) {
            segment += 1;
        }
        in_break = unknown;
        if unknown {
            continue;
        }
        let Some(pos) = p.position else { continue };
        let Some(x) = reference.at(p.t) else { continue };
        if p.t < t0 {
            continue;
        }
        // The cycle whose freeze is the last at or before the transition.
        while k + 1 < cycles.tick.len() && cycles.tick[k + 1] <= p.t {
            k += 1;
        }
        let j = (k + 1).min(cycles.tick.len() - 1);
        let f = if cycles.tick[j] > cycles.tick[k] {
            ((p.t.saturating_sub(cycles.tick[k])) as f64 / (cycles.tick[j] - cycles.tick[k]) as f64)
                .min(1.0)
        } else {
            0.0
        };
        let lerp = |v: &[f64]| v[k] + f * (v[j] - v[k]);
        let edge = (pos + 0.5).round() as i64;
        let theta = crate::model::angle(edge, cpr);
        out.t.push((p.t - t0) as f64 / clock);
        out.edge.push(edge);
        out.position.push(pos);
        out.reference.push(x);
        out.velocity.push(lerp(&cycles.velocity));
        out.acceleration.push(lerp(&cycles.acceleration));
        out.command.push(cycles.command[k]);
        out.side.push(0.0);
        out.cycle.push(k);
        out.segment.push(segment);
        out.sin.push(theta.sin());
        out.cos.push(theta.cos());
        out.near_reversal.push(reversals[k]);
        out.slack.push(match kind {
            ReferenceKind::Stamps => silences.slack(p.t),
            ReferenceKind::Counts | ReferenceKind::Plant => None,
        });
    }
    out
}

/// One channel-2 count in channel-1 counts (its magnitude).
fn ratio_of(rec: &Recording) -> f64 {
    rec.meta
        .ch2
        .map_or(0.0, |c| f64::from(rec.meta.ch1.counts_per_rev) / f64::from(c.counts_per_rev))
}

/// Gives every stretch between losses the first one's counter alignment: after lost
/// transitions (a reconnect restarts the counters) the offset between channel 1 and the
/// reference is new, so each stretch's mean residual is moved onto the first's. Every fit
/// then sees one alignment instead of a step at the gap.
fn align_segments(e: &mut Edges) {
    let n = e.segment.last().map_or(0, |s| s + 1);
    if n < 2 {
        return;
    }
    let mut sum = vec![(0.0, 0usize); n];
    for i in 0..e.len() {
        let s = &mut sum[e.segment[i]];
        s.0 += e.residual(i);
        s.1 += 1;
    }
    let mean: Vec<f64> = sum.iter().map(|(t, k)| t / (*k).max(1) as f64).collect();
    for i in 0..e.len() {
        e.reference[i] += mean[e.segment[i]] - mean[0];
    }
}

/// The side of the play per cycle: from the command when there is one, else the velocity.
fn sides(cycles: &Cycles, has_command: bool) -> Vec<f64> {
    let drive = if has_command { &cycles.command } else { &cycles.velocity };
    let peak = drive.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut tracker = SideTracker::new(0.05 * peak);
    drive.iter().map(|d| tracker.update(*d)).collect()
}

/// Longest lag tried from the drive's change of sign to the change of side, s.
const MAX_SIDE_LAG_S: f64 = 0.2;

/// The lag, in cycles, of the side that best explains the ideal residual (largest
/// explained variance of a one-column fit with a constant).
fn best_lag(d: &Edges, side: &[f64], servo_hz: f64) -> usize {
    let n = d.len();
    if n == 0 || side.iter().all(|s| *s == side[0]) {
        return 0;
    }
    let r_mean = (0..n).map(|i| d.residual(i)).sum::<f64>() / n as f64;
    let max = (MAX_SIDE_LAG_S * servo_hz).round() as usize;
    let explained = |lag: usize| {
        let s = |i: usize| side[d.cycle[i].saturating_sub(lag)];
        let s_mean = (0..n).map(s).sum::<f64>() / n as f64;
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for i in 0..n {
            let x = s(i) - s_mean;
            sxy += x * (d.residual(i) - r_mean);
            sxx += x * x;
        }
        if sxx > 0.0 {
            sxy * sxy / sxx
        } else {
            0.0
        }
    };
    // 1 ms steps at most 200 tries, whatever the servo rate.
    let step = ((servo_hz / 1000.0).round() as usize).max(1);
    (0..=max)
        .step_by(step)
        .map(|l| (l, explained(l)))
        .fold((0, f64::MIN), |b, c| if c.1 > b.1 { c } else { b })
        .0
}

/// Whether the reference velocity changes sign within the reversal window of each cycle.
fn reversal_mask(cycles: &Cycles, servo_hz: f64) -> Vec<bool> {
    let v = &cycles.velocity;
    let n = v.len();
    let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let w = ((REVERSAL_WINDOW_S * servo_hz).round() as usize).max(1);
    let mut flips = vec![false; n];
    let mut last_sign = 0.0;
    for k in 0..n {
        // Signs only count beyond a small dead band, so standstill noise is no reversal.
        if v[k].abs() > 0.02 * peak {
            let s = v[k].signum();
            if last_sign != 0.0 && s != last_sign {
                flips[k] = true;
            }
            last_sign = s;
        }
    }
    let mut mask = vec![false; n];
    for k in (0..n).filter(|k| flips[*k]) {
        for m in mask.iter_mut().take((k + w).min(n - 1) + 1).skip(k.saturating_sub(w)) {
            *m = true;
        }
    }
    mask
}

/// Whether the recording has commands that say anything: a `u` column with a non-zero value
/// (an all-zero column is no drive to tell the side of the play from).
pub(crate) fn has_command(rec: &Recording) -> bool {
    rec.cycles.iter().any(|c| c.u.is_some_and(|u| u != 0.0))
}
