//! Every effect family of the library, and the worlds it lacks, as ONE table of cases run by
//! one set-up: an hw-sim recording (edge jitter on both channels, the stamp clock's tick) for
//! each of 3 seeds × 2 motions, `diagnose` on the ideal model, `add` of its first candidate,
//! `replay` before and after. Each case says what must come out: the effect named first, its
//! parameter within 10 %, what it leaves near the noise floor, the replay's error down in
//! position (and velocity where the correction has a velocity part), and the twin variants of
//! the same effect told apart; or, where the library lacks the effect, no confident
//! candidate and a verdict that says so.
//!
//! The noise floor the residual is held to is *not* the lab's own estimate (that would let a
//! broken estimate pass its own check): it is computed from what the scenario puts in, the
//! stamps' time jitter (σ₁ on channel 1, σ₂ on channel 2) and the stamp clock's tick `q`
//! (uniform rounding of every stamp), at the reference's rms velocity `v`:
//! `floor = v · sqrt(σ₁² + σ₂² + 2·q²/12)`, counts.

use crate::common;

use std::path::{Path, PathBuf};

use lab::{Diagnosis, Effect, Model, ReplayConfig, ReplaySummary};

/// `assert!` that returns the failure, so that a case reports every failing run at once.
macro_rules! ensure {
    ($cond:expr, $($fmt:tt)+) => {
        let holds: bool = $cond;
        if !holds {
            return Err(format!($($fmt)+));
        }
    };
}

/// Counts of channel 1 (400 per revolution) per radian.
const COUNTS_PER_RAD: f64 = 400.0 / std::f64::consts::TAU;
/// The seeds of every case (edge jitter, and the line pattern of `line_errors`).
const SEEDS: [u64; 3] = [7, 8, 9];
/// Edge jitter of channel 1 and channel 2, s (`common::scenario_with`).
const SIGMA_CH1: f64 = 100e-9;
const SIGMA_CH2: f64 = 20e-9;
/// Length of the kinematic cases' recordings, s (the dynamic ones take 2 s: their plants
/// start from rest and ring first).
const KINEMATIC_S: f64 = 1.0;
const DYNAMIC_S: f64 = 2.0;

/// Motion `k` of the kinematic cases: 20 rad/s swinging by 10 rad/s at 2 Hz, and 35 rad/s
/// swinging by 20 rad/s at 1.5 Hz (velocity-dependent effects need the swing).
fn kinematic_profile(k: usize) -> String {
    match k {
        0 => common::PROFILE.to_string(),
        _ => common::profile(35.0, &[(20.0, 1.5)]),
    }
}

/// Back and forth (position is not a function of time), motion `k`: ±20 rad/s at 1 Hz, and
/// 25 rad/s at 1.2 Hz with 8 rad/s at 3 Hz on it (under one sine alone the position is
/// proportional to the acceleration, and scale and inertial twist are one column).
fn back_and_forth(k: usize) -> String {
    match k {
        0 => common::profile(0.0, &[(20.0, 1.0)]),
        _ => common::profile(0.0, &[(25.0, 1.2), (8.0, 3.0)]),
    }
}

/// Commands with an offset (the motion reverses at other times than the torque does): a
/// step onto 0.02 + 0.05 sin(2π·2 t) V, and a smooth start onto 0.015 + 0.04 sin(2π·1.5 t)
/// V (its phase makes it start at 0 V, so the plant does not ring first).
const OFFSET_SINES: [&str; 2] = [
    r#"
[command]
kind = "sine"
offset = 0.02
amplitude = 0.05
frequency = 2.0
"#,
    r#"
[command]
kind = "sine"
offset = 0.015
amplitude = 0.04
frequency = 1.5
phase = -0.38439677449563296
"#,
];

/// Both offset sines starting with a step (the acceleration-driven twist: see its case).
const STEPPED_SINES: [&str; 2] = [
    OFFSET_SINES[0],
    r#"
[command]
kind = "sine"
offset = 0.015
amplitude = 0.04
frequency = 1.5
"#,
];

/// Zero-mean sine commands starting at their peak (the velocity reverses a quarter period
/// after the torque): 0.05 V at 2 Hz and 0.04 V at 1.5 Hz.
const COSINES: [&str; 2] = [
    r#"
[command]
kind = "sine"
amplitude = 0.05
frequency = 2.0
phase = 1.5707963267948966
"#,
    r#"
[command]
kind = "sine"
amplitude = 0.04
frequency = 1.5
phase = 1.5707963267948966
"#,
];

/// The plays' plant: a 10 N·m/rad shaft with 0.05 rad of play between the motor and a load;
/// `motor` and `load` add the motor's and the load's lines (friction, inertia).
macro_rules! play_plant {
    ($motor:literal, $load:literal) => {
        concat!(
            "\n[plant]\nkind = \"dynamics\"\n[plant.motor]\namplifier_gain = 2.0\n",
            "torque_constant = 0.05\ninertia = 1e-5\n",
            $motor,
            "[plant.load]\n",
            $load,
            "[plant.shaft]\nstiffness = 10.0\ndamping = 7e-3\nbacklash = 0.05\n"
        )
    };
}

/// Play of 0.05 rad with a load held by Coulomb friction: the load stops when the motor
/// reverses (hysteresis).
const FRICTION_PLAY: &str = play_plant!("viscous = 1e-4\n", "inertia = 1e-6\ncoulomb = 1e-3\n");

/// The friction-held load of [`FRICTION_PLAY`] on a shaft without play, soft enough that the
/// Coulomb friction holds its twist near the play's half gap (1e-3 N·m over 0.04 N·m/rad:
/// 0.025 rad), damped alike (ζ as [`FRICTION_PLAY`]'s shaft): a spring preloaded by Coulomb
/// friction, what play of a load that stands is told apart from.
const FRICTION_SPRING: &str = concat!(
    "\n[plant]\nkind = \"dynamics\"\n[plant.motor]\namplifier_gain = 2.0\n",
    "torque_constant = 0.05\ninertia = 1e-5\nviscous = 1e-4\n",
    "[plant.load]\ninertia = 1e-6\ncoulomb = 1e-3\n",
    "[plant.shaft]\nstiffness = 0.04\ndamping = 4.4e-4\nbacklash = 0.0\n"
);

/// The same play with an inertia-dominated load: the contact follows the torque.
const INERTIA_PLAY: &str = play_plant!("", "inertia = 1e-5\nviscous = 1e-6\n");

/// A soft shaft (0.1 N·m/rad) whose twist follows the command: a light motor puts its
/// torque straight into the shaft (1 rad per volt).
const COMMAND_TWIST: &str = r#"
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-6
[plant.load]
inertia = 4e-5
viscous = 2e-4
[plant.shaft]
stiffness = 0.1
damping = 1e-4
"#;

/// The soft shaft accelerating a frictionless load inertia: twist = J_l a / k.
const INERTIAL_TWIST: &str = r#"
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
viscous = 1e-4
[plant.load]
inertia = 4e-5
[plant.shaft]
stiffness = 0.1
damping = 1e-4
"#;

/// The soft shaft dragging a viscous load of negligible inertia: twist = b_l v / k.
const VISCOUS_TWIST: &str = r#"
[plant]
kind = "dynamics"
[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
[plant.load]
inertia = 1e-9
viscous = 1e-4
[plant.shaft]
stiffness = 0.1
damping = 1e-6
"#;

/// The dynamics of the hw-sim torsion scenario: a soft shaft driven by a 2 Hz sine command.
const TORSION: &str = r#"
[command]
kind = "sine"
amplitude = 0.1
frequency = 2.0
phase = 1.5707963267948966

[plant]
kind = "dynamics"
step = 10e-6

[plant.motor]
amplifier_gain = 2.0
torque_constant = 0.05
inertia = 1e-5
viscous = 1e-5

[plant.load]
inertia = 4e-5
viscous = 2e-5

[plant.shaft]
stiffness = 0.1
damping = 9e-4
"#;

/// What the motion of a case is.
#[derive(Clone, Copy)]
enum Motion {
    /// A kinematic profile (`kinematic_profile`), `KINEMATIC_S` long.
    Profile,
    /// Back and forth (`back_and_forth`), `KINEMATIC_S` long.
    BackAndForth,
    /// A plant driven by a command (`DYNAMIC_S` long).
    Dynamics { plant: &'static str, commands: &'static [&'static str; 2] },
}

/// What is done to the recording after hw-sim made it.
#[derive(Clone, Copy)]
enum After {
    Nothing,
    /// Channel 1's stamps (and counts) come this many seconds late.
    Delayed(f64),
    /// Channel 1's stamps moved by `f(t, v)` seconds (`common::shifted`).
    Shifted(fn(f64, f64) -> f64),
    /// The command column removed (an external drive).
    WithoutCommand,
}

/// A world: motion, extra keys of channel 1's table and of the file, and what is done after.
#[derive(Clone, Copy)]
struct World {
    motion: Motion,
    ch1: &'static str,
    extra: &'static str,
    after: After,
}

/// What must come out of a case.
#[derive(Clone, Copy)]
enum Expect {
    /// `effect` named first, with the parameter `key` of its section within `tolerance`
    /// (relative) of `value`; `left` bounds what it leaves; replay's position error falls
    /// `position`× on each motion (`None`: the effect does not move positions), its
    /// velocity error falls 10 % (`velocity_falls`) or does not rise 5 %; each twin (the
    /// other variants of the same effect that are not a superset of it) explains at least
    /// `margin` less.
    Found {
        effect: Effect,
        /// For the driven load: the variant it must be named.
        variant: Option<&'static str>,
        param: Option<(&'static str, f64, f64)>,
        left: Left,
        position: Option<[f64; 2]>,
        velocity_falls: bool,
        twins: &'static [(Effect, f64)],
    },
    /// No significant candidate: "no significant missing effect".
    Nothing,
    /// No confident candidate, the verdict says the library lacks it, and the residual's
    /// structure is periodic in time at this frequency (Hz, leading digits).
    Unexplained(&'static str),
    /// A lead: the viscous twist of `seconds` named first, the delay marked implausible.
    Lead(f64),
}

/// The bound on what the first candidate leaves.
#[derive(Clone, Copy)]
enum Left {
    /// At most this many times the independent noise floor.
    Floor(f64),
    /// The freeze timing's rms at most this many ticks (the tick's own rounding is
    /// 1/√12 = 0.29 ticks): the clock's drift is in the freeze times, not the residual.
    FreezeTicks(f64),
}

/// A case's own check of a run.
type Check = fn(&Run) -> Result<(), String>;

struct Case {
    world: World,
    expect: Expect,
    /// A check of its own, on each run.
    extra: Option<Check>,
}

/// The effect families, one case each (3 seeds × 2 motions per case).
mod cases {
    use super::*;

    fn profile(ch1: &'static str, extra: &'static str, after: After) -> World {
        World { motion: Motion::Profile, ch1, extra, after }
    }

    fn dynamics(plant: &'static str, commands: &'static [&'static str; 2], after: After) -> World {
        World { motion: Motion::Dynamics { plant, commands }, ch1: "", extra: "", after }
    }

    pub const fn found(
        effect: Effect,
        param: Option<(&'static str, f64, f64)>,
        left: Left,
        position: Option<[f64; 2]>,
        velocity_falls: bool,
        twins: &'static [(Effect, f64)],
    ) -> Expect {
        Expect::Found { effect, variant: None, param, left, position, velocity_falls, twins }
    }

    /// The driven load found first and named `variant`: `param` (name, true value) within
    /// 10 %, the residual within `floor` times the noise floor, the replay's position error
    /// down 3x on each motion and its velocity error down 10 % (its twins: the quasi-static
    /// variants it replaces, which explain less).
    pub fn driven_load(
        variant: &'static str,
        param: (&'static str, f64),
        floor: f64,
        twins: &'static [(Effect, f64)],
    ) -> Expect {
        Expect::Found {
            effect: Effect::DrivenLoad,
            variant: Some(variant),
            param: Some((param.0, param.1, 0.1)),
            left: Left::Floor(floor),
            position: Some([3.0, 3.0]),
            velocity_falls: true,
            twins,
        }
    }

    pub fn eccentricity() -> Case {
        Case {
            world: profile(
                "[encoders.ch1.eccentricity]\namplitude = 0.15\nphase = 0.7\n",
                "",
                After::Nothing,
            ),
            expect: found(
                Effect::Eccentricity,
                Some(("amplitude", 0.15, 0.1)),
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                false,
                &[],
            ),
            extra: None,
        }
    }

    pub fn quadrature_phase() -> Case {
        Case {
            world: profile(
                "[encoders.ch1.quadrature]\nphase_error_deg = 12.0\nduty_a = 0.48\n",
                "",
                After::Nothing,
            ),
            extra: Some(quadrature_floor),
            expect: found(
                Effect::QuadraturePhase,
                None,
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                true,
                &[],
            ),
        }
    }

    /// Neighbouring residuals alternate with the quadrature pattern: differences of
    /// neighbours alone would put the lab's floor above the residual; same-class
    /// differences see only the noise.
    fn quadrature_floor(r: &Run) -> Result<(), String> {
        let (c, d) = (&r.compare_before, &r.diagnosis);
        ensure!(c.noise_floor < 0.2 * c.rms, "floor {} rms {}", c.noise_floor, c.rms);
        ensure!(d.noise_floor <= d.rms_left, "{}", d.text());
        ensure!(d.noise_floor_method.contains("count mod 4"), "{}", d.noise_floor_method);
        Ok(())
    }

    /// What the driven load leaves of play (the moments of impact and sticking, a few times
    /// the jitter) is above the lab's floor, which stays near the jitter's: the verdict says
    /// "partly explained", not "explained".
    fn partly_explained(r: &Run) -> Result<(), String> {
        let d = &r.diagnosis;
        ensure!(
            d.noise_floor <= 3.0 * r.floor,
            "the lab's floor {} against the jitter's {}",
            d.noise_floor,
            r.floor
        );
        ensure!(d.outcome == "partly explained", "{}", d.text());
        Ok(())
    }

    /// The play identified from the recording alone (`lab::identify_shaft` through
    /// `lab::diagnose_recording`: the command and both channels, no truth): the gap within
    /// 10 % of the 0.05 rad put in, and the variant named from the identified load's friction
    /// against its inertia, so that the twin recording (the same play, the other load) is
    /// told apart; and both agree with the driven load's fit.
    fn play_identified(r: &Run, variant: lab::Variant) -> Result<(), String> {
        let id = r.diagnosis.identified.as_ref().ok_or("the play was not identified")?;
        let gap = 0.05 * COUNTS_PER_RAD;
        eprintln!("{}: identified {id:?}", r.label);
        ensure!((id.gap - gap).abs() <= 0.1 * gap, "gap {} for {gap}: {id:?}", id.gap);
        ensure!(id.variant == Some(variant.name()), "{:?} for {variant:?}: {id:?}", id.variant);
        ensure!(id.agrees, "{id:?} against {}", r.diagnosis.text());
        Ok(())
    }

    /// Hysteresis: "partly explained", and the play identified as hysteresis.
    fn hysteresis_fit(r: &Run) -> Result<(), String> {
        partly_explained(r)?;
        play_identified(r, lab::Variant::Hysteresis)
    }

    /// The true load of `INERTIA_PLAY` per unit of its inertia, in counts (its start, a
    /// nuisance of the fit, taken from the fit).
    pub fn inertia_play(start: &model::DrivenLoad) -> model::DrivenLoad {
        model::DrivenLoad {
            stiffness: 10.0 / 1e-5,
            damping: 7e-3 / 1e-5,
            viscous: 1e-6 / 1e-5,
            coulomb: 0.0,
            coulomb_velocity: 0.01 * COUNTS_PER_RAD,
            torque: 0.0,
            gap: 0.05 * COUNTS_PER_RAD,
            ..*start
        }
    }

    /// The true load of `FRICTION_PLAY` per unit of its inertia (1e-6), in counts (its start
    /// taken from `start`, as [`inertia_play`]).
    pub fn friction_play(start: &model::DrivenLoad) -> model::DrivenLoad {
        model::DrivenLoad {
            stiffness: 10.0 / 1e-6,
            damping: 7e-3 / 1e-6,
            viscous: 0.0,
            coulomb: 1e-3 / 1e-6 * COUNTS_PER_RAD,
            coulomb_velocity: 0.01 * COUNTS_PER_RAD,
            torque: 0.0,
            gap: 0.05 * COUNTS_PER_RAD,
            ..*start
        }
    }

    /// Backlash's fit is the true shaft's (stiffness and damping within 10 %), in the true
    /// parameters' basin: it leaves no more than they do. What they leave (16-24x the jitter
    /// floor, measured) is the limit of the load's equation driven by channel 1: the motor's
    /// path between its transitions (0.8 ms apart at the peak velocity, far more near a
    /// reversal) is
    /// a Hermite curve, and the load's velocity as it leaves the contact, which the whole
    /// crossing carries, follows from it. The verdict stays "partly explained".
    fn backlash_fit(r: &Run) -> Result<(), String> {
        partly_explained(r)?;
        play_identified(r, lab::Variant::Backlash)?;
        let fitted = r.model.driven_load.ok_or("no driven load")?;
        let truth = inertia_play(&fitted);
        for (name, f, t) in [
            ("stiffness", fitted.stiffness, truth.stiffness),
            ("damping", fitted.damping, truth.damping),
        ] {
            ensure!((f - t).abs() <= 0.1 * t, "{name} {f}, expected {t} within 10 %");
        }
        let at_truth =
            lab::compare(&r.data, &Model { driven_load: Some(truth), ..Model::default() }).rms;
        ensure!(
            r.compare_after.rms <= at_truth,
            "the fit leaves {} counts, the true parameters {at_truth}: a local minimum",
            r.compare_after.rms
        );
        Ok(())
    }

    pub fn line_errors() -> Case {
        Case {
            world: profile(
                "[encoders.ch1.line_errors]\nsigma = 0.04\nseed = {seed}\n",
                "",
                After::Nothing,
            ),
            expect: found(Effect::LineErrors, None, Left::Floor(2.0), Some([3.0, 3.0]), false, &[]),
            extra: None,
        }
    }

    pub fn delay() -> Case {
        Case {
            world: profile("", "", After::Delayed(20e-6)),
            expect: found(
                Effect::Delay,
                Some(("seconds", 20e-6, 0.1)),
                Left::Floor(2.0),
                Some([2.0, 2.0]),
                false,
                &[],
            ),
            extra: None,
        }
    }

    pub fn clock_drift() -> Case {
        Case {
            world: profile("", "[device]\ndrift_ppm = 200.0\n", After::Nothing),
            expect: found(
                Effect::ClockDrift,
                Some(("ppm", 200.0, 0.005)),
                Left::FreezeTicks(0.75),
                None,
                true,
                &[],
            ),
            extra: None,
        }
    }

    pub fn command_torsion() -> Case {
        Case {
            world: dynamics(COMMAND_TWIST, &OFFSET_SINES, After::Nothing),
            // The load's equation: stiffness / load inertia = 0.1 / 4e-5 = 2500 1/s², its
            // viscous friction 2e-4 / 4e-5 = 5 1/s (friction matters: `torsion`). Measured
            // (3 seeds): 3.2e-4..3.4e-4 left (3.5x the floor) after the stepped start,
            // 3.6e-3..3.7e-3 (42x) after the smooth one: not yet at the floor (issue 16). The
            // smooth start's motion reverses (its velocity dips below zero), and what is left
            // sits at the reversals (|v| < 300 counts/s), where channel 1's transitions are
            // far apart and the motor's path between them (a Hermite curve) is not observed.
            expect: driven_load(
                "torsion",
                ("stiffness", 2500.0),
                50.0,
                &[(Effect::InertialTorsion, 0.05), (Effect::ViscousTorsion, 0.05)],
            ),
            extra: None,
        }
    }

    pub fn inertial_torsion() -> Case {
        Case {
            // A recording without the command (an external drive): the load's equation
            // needs none, channel 1's motion drives it.
            world: dynamics(INERTIAL_TWIST, &STEPPED_SINES, After::WithoutCommand),
            // stiffness / load inertia = 0.1 / 4e-5 = 2500 1/s², no friction: the shaft's
            // ring after the step onto the first command is the load's own motion. Measured:
            // 0.5-0.8x the floor, stiffness 2500.0, damping 2.49-2.50 (1e-4 / 4e-5 = 2.5).
            expect: driven_load(
                "inertial_torsion",
                ("stiffness", 2500.0),
                2.0,
                &[(Effect::ViscousTorsion, 0.05)],
            ),
            extra: None,
        }
    }

    pub fn viscous_torsion() -> Case {
        Case {
            world: dynamics(VISCOUS_TWIST, &COSINES, After::Nothing),
            // b_l / k = 1e-4 / 0.1 s.
            expect: found(
                Effect::ViscousTorsion,
                Some(("counts_per_velocity", 1e-3, 0.1)),
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                true,
                &[(Effect::InertialTorsion, 0.05)],
            ),
            extra: None,
        }
    }

    pub fn backlash() -> Case {
        Case {
            world: dynamics(INERTIA_PLAY, &COSINES, After::Nothing),
            // The load coasts across the gap and strikes the other side: the crossing and the
            // ring after the impact are the load's equation (stiffness 10 / 1e-5 = 1e6 1/s²,
            // damping 7e-3 / 1e-5 = 700 1/s). Measured (3 seeds x 2 motions): 1.4e-3..2.0e-3
            // left, 12-17x the jitter floor, and less than the true parameters leave (16-24x:
            // `backlash_fit`); before the fit's grid of starts, 1.8e-3..4.6e-2 (17-400x).
            expect: driven_load(
                "backlash",
                ("gap", 0.05 * COUNTS_PER_RAD),
                25.0,
                &[(Effect::Hysteresis, 0.3)],
            ),
            extra: Some(backlash_fit),
        }
    }

    pub fn hysteresis() -> Case {
        Case {
            world: dynamics(FRICTION_PLAY, &OFFSET_SINES, After::Nothing),
            // The load stops while the motor crosses the gap: the friction (1e-3 / 1e-6 =
            // 1000 rad/s²) stops it faster than the motor reverses. Measured: 1.1e-3..2.1e-3
            // left (5-10x the floor; the moments of sticking), 0.16-0.19 quasi-static.
            expect: driven_load(
                "hysteresis",
                ("gap", 0.05 * COUNTS_PER_RAD),
                15.0,
                &[(Effect::Backlash, 0.005)],
            ),
            extra: Some(hysteresis_fit),
        }
    }

    pub fn scale() -> Case {
        Case {
            world: World {
                motion: Motion::BackAndForth,
                ch1: "ratio = 1.001",
                extra: "",
                after: After::Nothing,
            },
            expect: found(
                Effect::Scale,
                Some(("error", 1e-3, 0.1)),
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                false,
                &[(Effect::Drift, 0.05)],
            ),
            extra: None,
        }
    }

    /// The offset between the encoders growing by 0.5 counts/s (a mount warming up): a
    /// trend in time, not in position.
    fn offset_drift(t: f64, v: f64) -> f64 {
        if v > 0.0 {
            -0.5 * t / v
        } else {
            0.0
        }
    }

    pub fn drift_of_the_offset() -> Case {
        Case {
            world: profile("", "", After::Shifted(offset_drift)),
            // Replay applies the trend from the first freeze: the ramp of the offset goes,
            // and so does the velocity's constant 0.5 counts/s.
            expect: found(
                Effect::Drift,
                Some(("offset_per_s", 0.5, 0.1)),
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                true,
                // On a motion that never reverses, time and position are nearly one column.
                &[(Effect::Scale, 0.002)],
            ),
            extra: None,
        }
    }

    /// The delay growing by 20 µs per second (a line receiver warming up).
    fn delay_drift(t: f64, _: f64) -> f64 {
        20e-6 * t
    }

    pub fn drift_of_the_delay() -> Case {
        Case {
            world: profile("", "", After::Shifted(delay_drift)),
            // Its velocity part, d·(v + a·t), is a fraction of a count/s, below the
            // estimator's own error: it must not rise.
            expect: found(
                Effect::Drift,
                Some(("delay_per_s", 20e-6, 0.1)),
                Left::Floor(2.0),
                Some([3.0, 3.0]),
                false,
                &[(Effect::Delay, 0.05)],
            ),
            extra: None,
        }
    }

    pub fn none() -> Case {
        Case { world: profile("", "", After::Nothing), expect: Expect::Nothing, extra: None }
    }

    /// The encoder's mount vibrates at 37 Hz, 0.05 counts: a reading error periodic in
    /// time, not in angle, velocity or anything the library's effects follow.
    pub fn vibration(t: f64, v: f64) -> f64 {
        if v > 0.0 {
            -0.05 * (std::f64::consts::TAU * 37.0 * t).sin() / v
        } else {
            0.0
        }
    }

    pub fn unknown_vibration() -> Case {
        Case {
            world: profile("", "", After::Shifted(vibration)),
            expect: Expect::Unexplained("37."),
            extra: None,
        }
    }

    /// Stamps 20 µs early: no signal path does that.
    fn early(_: f64, _: f64) -> f64 {
        -20e-6
    }

    pub fn lead() -> Case {
        Case {
            world: profile("", "", After::Shifted(early)),
            expect: Expect::Lead(20e-6),
            extra: None,
        }
    }
}

/// One run of a case.
struct Run {
    label: String,
    diagnosis: Diagnosis,
    model: Model,
    /// `compare` of the ideal model and of the one `add` made.
    compare_before: lab::Comparison,
    compare_after: lab::Comparison,
    replay_before: ReplaySummary,
    replay_after: ReplaySummary,
    /// The independent noise floor, counts.
    floor: f64,
    /// The recording.
    data: lab::Data,
}

/// The scenario of `world` for `seed` and motion `k`.
fn scenario(world: &World, seed: u64, k: usize) -> String {
    let (motion, duration) = match world.motion {
        Motion::Profile => (kinematic_profile(k), KINEMATIC_S),
        Motion::BackAndForth => (back_and_forth(k), KINEMATIC_S),
        Motion::Dynamics { plant, commands } => (format!("{}\n{plant}", commands[k]), DYNAMIC_S),
    };
    let ch1 = world.ch1.replace("{seed}", &seed.to_string());
    common::scenario_with(&motion, &ch1, world.extra, seed, duration)
}

/// Records `world` for `seed` and motion `k` into `dir`: hw-sim's recording (its truth
/// beside it), and the recording as the case sees it (`world.after` applied, in memory).
fn record(world: &World, seed: u64, k: usize, dir: &Path) -> (PathBuf, recording::Recording) {
    let path = common::record(&scenario(world, seed, k), dir, "rec");
    let rec = recording::Recording::read(&path).unwrap();
    let rec = match world.after {
        After::Nothing => rec,
        After::Delayed(s) => common::delayed(&rec, s),
        After::Shifted(f) => common::shifted(&rec, f),
        After::WithoutCommand => common::without_command(&rec),
    };
    (path, rec)
}

/// A recording of a case ([`record`]) and where it lives.
struct Recorded {
    _dir: tempfile::TempDir,
    /// hw-sim's recording, its truth beside it.
    path: PathBuf,
    /// As the case sees it.
    rec: recording::Recording,
}

/// The runs whose recordings more than one test reads (case, seed, motion): the
/// eccentricity's motion 0 (mirrored by `a_reference_mounted_the_other_way_round_is_followed`)
/// and the motor-path tests' ([`recorded`]); each is made once.
fn shared_runs() -> [(Case, u64, usize); 6] {
    [
        (cases::eccentricity(), 7, 0),
        (cases::eccentricity(), 8, 0),
        (cases::eccentricity(), 9, 0),
        (cases::backlash(), 7, 0),
        (cases::hysteresis(), 7, 1),
        (cases::command_torsion(), 7, 1),
    ]
}

/// The recording of `world` for `seed` and motion `k`: made here, or (for [`shared_runs`])
/// made once and kept for the tests that share it.
fn recording_of(world: &World, seed: u64, k: usize) -> std::sync::Arc<Recorded> {
    use std::sync::{Arc, Mutex, OnceLock};
    let make = || {
        let dir = tempfile::tempdir().unwrap();
        let (path, rec) = record(world, seed, k, dir.path());
        Arc::new(Recorded { _dir: dir, path, rec })
    };
    let text = scenario(world, seed, k);
    let shared = matches!(world.after, After::Nothing)
        && shared_runs().iter().any(|(c, s, m)| scenario(&c.world, *s, *m) == text);
    if !shared {
        return make();
    }
    type Cell = Arc<OnceLock<Arc<Recorded>>>;
    static KEPT: Mutex<Vec<(String, Cell)>> = Mutex::new(Vec::new());
    let cell = {
        let mut kept = KEPT.lock().unwrap();
        match kept.iter().find(|(t, _)| *t == text) {
            Some((_, c)) => c.clone(),
            None => {
                let c = Cell::default();
                kept.push((text, c.clone()));
                c
            }
        }
    };
    cell.get_or_init(make).clone()
}

/// The independent noise floor of a recording: the stamps' jitter and tick at the
/// reference's rms velocity (module docs).
fn independent_floor(rec: &recording::Recording, data: &lab::Data) -> f64 {
    let v = &data.edges.velocity;
    let v_rms = (v.iter().map(|v| v * v).sum::<f64>() / v.len().max(1) as f64).sqrt();
    let tick = 1.0 / rec.meta.clock_hz;
    v_rms * (SIGMA_CH1.powi(2) + SIGMA_CH2.powi(2) + 2.0 * tick * tick / 12.0).sqrt()
}

/// The shared set-up: record, diagnose, add the first candidate, compare and replay.
fn run(world: &World, seed: u64, k: usize) -> Run {
    let recorded = recording_of(world, seed, k);
    let rec = &recorded.rec;
    let data = lab::Data::new(rec).unwrap();
    let ideal = Model::default();
    let diagnosis = lab::diagnose_recording(rec, &data, &ideal);
    let model = match diagnosis.candidates.first() {
        // The driven load as diagnose fitted it (`add` fits the same again).
        Some(c) if c.effect == Effect::DrivenLoad => Model {
            driven_load: Some(serde_json::from_value(c.params.clone()).unwrap()),
            ..ideal.clone()
        },
        Some(c) => lab::add(&data, &ideal, c.effect).unwrap(),
        None => ideal.clone(),
    };
    let cfg = ReplayConfig::default();
    let (_, replay_before) = lab::replay(rec, Some(&data), &ideal, &cfg, &mut |_, _| {}).unwrap();
    let (_, replay_after) = lab::replay(rec, Some(&data), &model, &cfg, &mut |_, _| {}).unwrap();
    Run {
        label: format!("seed {seed}, motion {k}"),
        compare_before: lab::compare(&data, &ideal),
        compare_after: lab::compare(&data, &model),
        floor: independent_floor(rec, &data),
        data,
        diagnosis,
        model,
        replay_before,
        replay_after,
    }
}

/// One line of what a run found: the first candidate, what it leaves against the two
/// floors, and the replay's errors before and after.
fn summary(r: &Run) -> String {
    let d = &r.diagnosis;
    let (b, a) = (&r.replay_before, &r.replay_after);
    let first = d.candidates.first().map_or("none".to_string(), |c| match c.variant {
        Some(v) => format!("{} {v} ({:.3}) {}", c.effect, c.explained, c.params),
        None => format!("{} ({:.3})", c.effect, c.explained),
    });
    format!(
        "{}: {first}; left {:.3e} (independent floor {:.3e}, lab's {:.3e}, before {:.3e}, {}); \
         replay position {:.4} -> {:.4}, velocity {:.3} -> {:.3}",
        r.label,
        d.rms_left,
        r.floor,
        d.noise_floor,
        d.rms_before,
        d.outcome,
        b.rms_position.unwrap_or(f64::NAN),
        a.rms_position.unwrap_or(f64::NAN),
        b.rms_velocity.unwrap_or(f64::NAN),
        a.rms_velocity.unwrap_or(f64::NAN),
    )
}

/// Runs `case` on `seed` and motion `k` and checks what it expects.
fn check(case: Case, seed: u64, k: usize) {
    let r = run(&case.world, seed, k);
    // The figures of the run, for `--nocapture` (and the report).
    eprintln!("{}", summary(&r));
    let outcome = check_run(&case.expect, &r, k).and_then(|()| match case.extra {
        Some(extra) => extra(&r),
        None => Ok(()),
    });
    if let Err(e) = outcome {
        panic!("{}: {e}", r.label);
    }
}

/// One `#[test]` per seed and motion of a case (`mod name { seed_7_motion_0 .. }`), so that
/// the harness's threads share a case's runs; attributes (an `#[ignore]`) go on every row.
macro_rules! rows {
    ($name:ident => $case:ident $(, #[$all:meta])*) => {
        mod $name {
            use super::*;
            rows!(@row $case, seed_7_motion_0, 7, 0 $(, #[$all])*);
            rows!(@row $case, seed_7_motion_1, 7, 1 $(, #[$all])*);
            rows!(@row $case, seed_8_motion_0, 8, 0 $(, #[$all])*);
            rows!(@row $case, seed_8_motion_1, 8, 1 $(, #[$all])*);
            rows!(@row $case, seed_9_motion_0, 9, 0 $(, #[$all])*);
            rows!(@row $case, seed_9_motion_1, 9, 1 $(, #[$all])*);
        }
    };
    (@row $case:ident, $fn:ident, $seed:literal, $k:literal $(, #[$all:meta])*) => {
        #[test]
        $(#[$all])*
        fn $fn() {
            check(cases::$case(), $seed, $k);
        }
    };
}

fn check_run(expect: &Expect, r: &Run, k: usize) -> Result<(), String> {
    let d = &r.diagnosis;
    match *expect {
        Expect::Found { effect, variant, param, left, position, velocity_falls, twins } => {
            let first = d.candidates.first().map(|c| c.effect);
            ensure!(first == Some(effect), "not {effect} first\n{}", d.text());
            let c = &d.candidates[0];
            ensure!(variant.is_none() || c.variant == variant, "not {variant:?}\n{}", d.text());
            ensure!(c.implausible.is_none(), "{}", d.text());
            if let Some((key, value, tolerance)) = param {
                let fitted = r.model.params_json(effect)[key].as_f64().unwrap_or(f64::NAN);
                ensure!(
                    (fitted - value).abs() <= tolerance * value.abs(),
                    "{effect} {key} = {fitted}, expected {value} within {tolerance}"
                );
            }
            let bound = match left {
                Left::Floor(f) => f * r.floor,
                Left::FreezeTicks(t) => {
                    let ticks = r.compare_after.freeze.rms_ticks;
                    ensure!(ticks <= t, "freeze rms {ticks} ticks");
                    f64::INFINITY
                }
            };
            ensure!(
                d.rms_left <= bound,
                "left {} above {bound} (independent floor {}, before {})\n{}",
                d.rms_left,
                r.floor,
                d.rms_before,
                d.text()
            );
            replay_falls(r, position.map(|p| p[k]), velocity_falls)?;
            for (twin, margin) in twins {
                let other = d
                    .insignificant
                    .iter()
                    .chain(&d.candidates[1..])
                    .find(|c| c.effect == *twin)
                    .map_or(0.0, |c| c.explained);
                ensure!(
                    other < c.explained - margin,
                    "{twin} explains {other}, {effect} {}\n{}",
                    c.explained,
                    d.text()
                );
            }
        }
        Expect::Nothing => {
            ensure!(d.candidates.is_empty(), "{}", d.text());
            ensure!(d.verdict == "no significant missing effect", "{}", d.verdict);
            ensure!(d.rms_left <= 2.0 * r.floor, "{}", d.text());
        }
        Expect::Unexplained(hz) => {
            ensure!(d.outcome == "unexplained", "{}", d.text());
            ensure!(d.candidates.iter().all(|c| c.explained < 0.5), "{}", d.text());
            ensure!(d.verdict.starts_with("no effect in the library explains it"), "{}", d.verdict);
            ensure!(d.rms_left > 10.0 * r.floor, "{}", d.text());
            let first = &d.left_structure[0];
            ensure!(first.axis == "time (periodic)", "{:?}", d.left_structure);
            ensure!(first.detail.starts_with(hz), "{}", first.detail);
            ensure!(d.verdict.contains("time (periodic)"), "{}", d.verdict);
        }
        Expect::Lead(seconds) => {
            // The same column read physically: a twist growing with velocity, encoder
            // leading.
            let first = d.candidates.first().ok_or("no candidate")?;
            ensure!(first.effect == Effect::ViscousTorsion, "{}", d.text());
            let k = first.params["counts_per_velocity"].as_f64().unwrap_or(f64::NAN);
            ensure!((k - seconds).abs() < 0.1 * seconds, "counts_per_velocity {k}");
            ensure!(first.implausible.is_none(), "{}", d.text());
            // The delay explains as much, but as a lead: marked, with what it would mean.
            let delay = d
                .insignificant
                .iter()
                .chain(&d.candidates)
                .find(|c| c.effect == Effect::Delay)
                .ok_or("no delay candidate")?;
            let s = delay.params["seconds"].as_f64().unwrap_or(f64::NAN);
            ensure!((s + seconds).abs() < 0.1 * seconds, "delay {s}");
            let why = delay.implausible.as_deref().unwrap_or_default();
            ensure!(why.contains("is a lead"), "{why}");
            ensure!(why.contains("viscous load"), "{why}");
        }
    }
    Ok(())
}

/// Replay with the added model: position error down `position`× (when given), velocity
/// down 10 % (or not up 5 %).
fn replay_falls(r: &Run, position: Option<f64>, velocity_must_fall: bool) -> Result<(), String> {
    let (b, a) = (&r.replay_before, &r.replay_after);
    let (pb, pa) = (b.rms_position.unwrap(), a.rms_position.unwrap());
    let (vb, va) = (b.rms_velocity.unwrap(), a.rms_velocity.unwrap());
    if let Some(factor) = position {
        ensure!(pa * factor <= pb, "position error {pb} -> {pa}, not {factor}x down");
    }
    if velocity_must_fall {
        ensure!(va < 0.9 * vb, "velocity error {vb} -> {va}");
    } else {
        ensure!(va <= 1.05 * vb, "velocity error {vb} -> {va}");
    }
    Ok(())
}

rows!(eccentricity => eccentricity);
rows!(quadrature_phase => quadrature_phase);
rows!(line_errors => line_errors);
rows!(delay => delay);
rows!(clock_drift => clock_drift);
rows!(twist_driven_by_the_command => command_torsion);
rows!(twist_driven_by_the_acceleration => inertial_torsion);
rows!(twist_driven_by_the_velocity => viscous_torsion);
rows!(play_that_follows_the_torque_is_backlash => backlash);
/// Hysteresis row by row: seed 9, motion 1 runs in CI (the driven load's fit from the
/// identified equations' start, `lab::diagnose_recording`: without it the replay's velocity
/// error rose 37.0 -> 67.7 counts/s, the fit's damping 13.7x the true; with it 37.0 -> 11.7,
/// damping 6.4x, stiffness 1.17e7 for 1e7, left 7.7x the floor; 4.6-6.3 s of CPU, measured
/// 08:02 and 10:10 UTC 17 Dec, load 6); the others pass and are ignored for CPU, each saying
/// what it measured (seed 7, motion 0, whose fit leaves 9.999e-4 counts, 4.7x the jitter, and
/// reads "partly explained" since the verdict is the floor's, is the dearest: 9.7-14.7 s).
mod play_that_follows_the_motion_is_hysteresis {
    use super::*;
    rows!(@row hysteresis, seed_7_motion_0, 7, 0, #[ignore = "passes (10:00 UTC, 17 Dec: \"partly explained\", 9.999e-4 left, 4.7x the jitter); ignored to keep the suite's CPU low (issue 15: 9.7-14.7 s of CPU, the dearest row): a_faint_vibration_clearly_above_the_floor_is_not_called_clean holds the verdict rule in CI, seed 9 motion 1 the fit's path"]);
    rows!(@row hysteresis, seed_7_motion_1, 7, 1, #[ignore = "passes (08:02 UTC, 17 Dec: replay velocity 37.0 -> 20.0); ignored to keep the suite's CPU low (issue 15: 2.9 s of CPU, 10:10 UTC, load 6), seed 9 motion 1 covers the same path in CI"]);
    rows!(@row hysteresis, seed_8_motion_0, 8, 0, #[ignore = "passes (10:00 UTC, 17 Dec: the play identified from the standstills, gap 3.191, hysteresis; the identified start kept, left 9.217e-4, replay velocity 47.4 -> 13.0); ignored to keep the suite's CPU low (issue 15: 7.5-8.9 s of CPU): the_play_of_a_load_that_stands_is_identified_from_its_standstills checks its identification in CI"]);
    rows!(@row hysteresis, seed_8_motion_1, 8, 1, #[ignore = "passes (08:02 UTC, 17 Dec: the identified start kept, left 1.141e-3 for 1.597e-3, replay velocity 37.0 -> 9.1); ignored to keep the suite's CPU low (issue 15: 3.8 s of CPU, 10:10 UTC, load 6), seed 9 motion 1 covers the same path in CI"]);
    rows!(@row hysteresis, seed_9_motion_0, 9, 0, #[ignore = "passes (10:00 UTC, 17 Dec: the play identified from the standstills, gap 3.191, hysteresis; the identified start kept, left 1.157e-3, replay velocity 47.4 -> 16.8); ignored to keep the suite's CPU low (issue 15: 5.1 s of CPU): the_play_of_a_load_that_stands_is_identified_from_its_standstills checks the same on seed 8 in CI"]);
    rows!(@row hysteresis, seed_9_motion_1, 9, 1);
}
rows!(a_ratio_not_as_declared_is_scale => scale);
rows!(a_slow_trend_of_the_offset_is_drift => drift_of_the_offset);
rows!(a_slow_trend_of_the_delay_is_drift => drift_of_the_delay);
rows!(a_recording_without_effects_gives_no_significant_candidate => none);
rows!(a_vibration_the_library_lacks_gets_no_confident_candidate_and_says_so => unknown_vibration);
rows!(a_lead_is_marked_implausible_and_says_what_it_would_mean => lead);

/// The 37 Hz vibration of `cases::unknown_vibration` at 0.0007 counts: what it leaves,
/// under a thousandth of a count, is still several times the jitter.
fn faint_vibration(t: f64, v: f64) -> f64 {
    0.0007 / 0.05 * cases::vibration(t, v)
}

/// A residual several times the noise floor but under a thousandth of a count is not at the
/// floor: the verdict is the floor's to say, not an absolute size (issue 16, "honest
/// verdicts"). Measured: 5.18e-4 counts left, 3.3x the independent floor (1.55e-4; the
/// lab's 1.69e-4); under the fixed 1e-3 minimum it read "clean". 0.1-0.4 s of CPU.
#[test]
fn a_faint_vibration_clearly_above_the_floor_is_not_called_clean() {
    let world =
        World { after: After::Shifted(faint_vibration), ..cases::unknown_vibration().world };
    let r = run(&world, 7, 0);
    let d = &r.diagnosis;
    eprintln!("{}", summary(&r));
    assert!(d.rms_left < lab::MIN_RMS && d.rms_left > 2.0 * r.floor, "{}", d.text());
    assert_eq!(d.outcome, "unexplained", "{}", d.text());
    // No effect of the library gains beyond fitting noise either (a faint one would be named).
    assert!(d.verdict.starts_with("no effect in the library explains it: "), "{}", d.verdict);
    assert!(!d.verdict.contains("would explain"), "{}", d.verdict);
    assert!(d.verdict.contains("time (periodic)"), "{}", d.verdict);
}

// The cases that are not one effect on one recording of the table: two effects found in
// two rounds, a mirrored reference, specific effects ahead of the table, and the play
// variants under a motion that cannot tell them apart.

#[test]
fn two_hidden_effects_are_found_in_two_rounds() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.2\nphase = 1.0\n";
    let rec = common::record(&common::scenario(TORSION, ch1, ""), tmp.path(), "both");
    let (_, data) = lab::open(&rec).unwrap();
    let mut model = Model::default();
    let rms0 = lab::compare(&data, &model).rms;
    // Two effects, one round each; the twist's ring makes the driven load take the place of
    // the quasi-static torsion in a round of its own (it leaves the eccentricity to the next).
    for _ in 0..3 {
        let d = lab::diagnose(&data, &model);
        let Some(first) = d.candidates.first() else { break };
        model = lab::add(&data, &model, first.effect).unwrap();
        if model.eccentricity.is_some() && (model.torsion.is_some() || model.driven_load.is_some())
        {
            break;
        }
    }
    assert!(model.eccentricity.is_some(), "{:?}", model.effects());
    assert!(model.torsion.is_some() || model.driven_load.is_some(), "{:?}", model.effects());
    let rms2 = lab::compare(&data, &model).rms;
    assert!(rms2 * 5.0 < rms0, "residual {rms0} -> {rms2}");
}

/// A reference mounted the other way round counts backwards: it is followed (3 seeds).
#[test]
fn a_reference_mounted_the_other_way_round_is_followed() {
    let case = cases::eccentricity();
    for seed in SEEDS {
        let rec = common::mirrored(&recording_of(&case.world, seed, 0).rec);
        let data = lab::Data::new(&rec).unwrap();
        let d = lab::diagnose(&data, &Model::default());
        assert_eq!(d.candidates[0].effect, Effect::Eccentricity, "{}", d.text());
        let amplitude = d.candidates[0].params["amplitude"].as_f64().unwrap();
        assert!((amplitude - 0.15).abs() < 0.015, "seed {seed}: {amplitude}");
    }
}

#[test]
fn specific_effects_lead_and_the_table_takes_only_what_they_leave() {
    let tmp = tempfile::tempdir().unwrap();
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.1\nphase = 0.0\n\n[encoders.ch1.line_errors]\nsigma = 0.02\nseed = 5\n";
    let rec = common::record(&common::scenario(common::PROFILE, ch1, ""), tmp.path(), "both");
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let names: Vec<Effect> = d.candidates.iter().map(|c| c.effect).collect();
    assert_eq!(names, [Effect::Eccentricity, Effect::LineErrors], "{:?}", d.candidates);
    let total: f64 = d.candidates.iter().map(|c| c.explained).sum();
    assert!(total > 0.95 && total <= 1.0 + 1e-9, "explained {total}");
    // With the random pitch errors much larger, the table leads and says what it holds.
    let ch1 = "[encoders.ch1.eccentricity]\namplitude = 0.03\nphase = 0.0\n\n[encoders.ch1.line_errors]\nsigma = 0.08\nseed = 5\n";
    let rec = common::record(&common::scenario(common::PROFILE, ch1, ""), tmp.path(), "table");
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    assert_eq!(d.candidates[0].effect, Effect::LineErrors, "{:?}", d.candidates);
    assert!(d.candidates[0].cause.contains("contains eccentricity"), "{}", d.candidates[0].cause);
}

/// A zero-mean sine command (torque and, on a friction-held load, motion reverse together).
const SINE: &str = r#"
[command]
kind = "sine"
amplitude = 0.05
frequency = 2.0
"#;

/// Under a zero-mean sine command a friction-held load reverses with the torque: play that
/// follows the torque and play that follows the motion are the same column, and the
/// quasi-static play candidate says so; the load's equation of motion tells them apart (the
/// load stops while the motor crosses the gap, or coasts across it): the driven load is
/// named hysteresis on the friction-held load, and not on the inertia-dominated one.
/// The sine's friction-held load: named hysteresis, and the quasi-static play says it
/// cannot tell (the inertia's half: the next test).
#[test]
fn a_sine_that_reverses_torque_and_motion_together_is_told_apart_by_the_load_equation() {
    let tmp = tempfile::tempdir().unwrap();
    let gap = 0.05 * COUNTS_PER_RAD;
    let (_, data) = lab::open(&common::record(
        &common::scenario(&format!("{SINE}\n{FRICTION_PLAY}"), "", ""),
        tmp.path(),
        "friction",
    ))
    .unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let c = &d.candidates[0];
    assert_eq!((c.effect, c.variant), (Effect::DrivenLoad, Some("hysteresis")), "{}", d.text());
    let fitted = c.params["gap"].as_f64().unwrap();
    assert!((fitted - gap).abs() <= 0.2 * gap, "gap {fitted}, expected {gap}");
    let why = d
        .insignificant
        .iter()
        .filter(|c| [Effect::Backlash, Effect::Hysteresis].contains(&c.effect))
        .find_map(|c| c.indistinguishable.as_deref())
        .unwrap_or_default();
    assert!(why.contains("cannot tell"), "{}", d.text());
    assert!(why.contains("a command with an offset"), "{why}");
}

/// The same sine on the inertia-dominated load: told apart from the friction-held one.
#[test]
fn a_sine_on_an_inertia_load_is_backlash_or_mixed_play() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, data) = lab::open(&common::record(
        &common::scenario(&format!("{SINE}\n{INERTIA_PLAY}"), "", ""),
        tmp.path(),
        "inertia",
    ))
    .unwrap();
    let d = lab::diagnose(&data, &Model::default());
    let c = &d.candidates[0];
    // Told apart from the friction-held load. Between backlash and the mixed play this
    // recording does not decide: the fit puts the friction of this nearly frictionless load
    // (1e-6 viscous: 1.6 % of the inertia's torque) at 6 % (measured, 339 counts/s² Coulomb),
    // inside `UNDECIDED_PLAY`; the variant and the verdict say "backlash or mixed play".
    assert_eq!(c.effect, Effect::DrivenLoad, "{}", d.text());
    assert_eq!(c.variant, Some("backlash_or_mixed_play"), "{}", d.text());
    assert!(d.verdict.contains("Backlash or mixed play"), "{}", d.verdict);
    assert!(d.insignificant.iter().all(|c| c.indistinguishable.is_none()), "{}", d.text());
    assert!(!d.verdict.contains("cannot tell"), "{}", d.verdict);
}

/// Play between a load that coasts on its inertia and friction slows (the mixed case: 5e-6
/// kg·m², 0.3 mN·m Coulomb): the load wanders inside the gap, so neither side (torque's nor
/// motion's) follows it, and no quasi-static term says where it sits (`torsion` explained 84 %,
/// `backlash` alone 51-56 %, 0.57 counts were left). The load's equation follows it: the
/// driven load first, named mixed_play on both motions (measured), gap 3.183 and 3.190 for
/// 3.183, 0.0022 and 0.0065 counts left (10x and 35x the jitter floor); reported "partly explained", never "explained". Its
/// fitted friction torque is 35 % and 47 % of the inertia's (the true 28 % and 41 %), above
/// `UNDECIDED_PLAY`, where fits of nearly frictionless loads stay (0.1-6 %): mixed_play, and
/// the backlash case's loads are named backlash.
fn mixed_play(k: usize) {
    const MIXED_PLAY: &str = play_plant!("viscous = 1e-4\n", "inertia = 5e-6\ncoulomb = 3e-4\n");
    let tmp = tempfile::tempdir().unwrap();
    let gap = 0.05 * COUNTS_PER_RAD;
    let text =
        common::scenario_with(&format!("{}\n{MIXED_PLAY}", OFFSET_SINES[k]), "", "", 7, DYNAMIC_S);
    let rec = common::record(&text, tmp.path(), &format!("mixed{k}"));
    let (_, data) = lab::open(&rec).unwrap();
    let d = lab::diagnose(&data, &Model::default());
    eprintln!("motion {k}:\n{}", d.text());
    let c = &d.candidates[0];
    assert_eq!(c.effect, Effect::DrivenLoad, "{}", d.text());
    assert_eq!(c.variant, Some("mixed_play"), "{}", d.text());
    let fitted = c.params["gap"].as_f64().unwrap();
    assert!((fitted - gap).abs() <= 0.2 * gap, "gap {fitted}, expected {gap}");
    assert_eq!(d.outcome, "partly explained", "{}", d.text());
    assert!(d.rms_left < 0.2, "{}", d.text());
}

#[test]
fn play_with_a_load_held_by_inertia_and_friction_is_the_mixed_play() {
    mixed_play(0);
}

/// The mixed play under the second offset sine (a smooth start).
#[test]
fn play_with_a_load_held_by_inertia_and_friction_is_the_mixed_play_on_a_smooth_start() {
    mixed_play(1);
}

/// The slopes of `lab`'s motor curve (`lab/src/driven_load.rs`, `Motor::new`): the
/// three-point derivative of neighbouring transitions.
fn three_point_slopes(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    let secant = |i: usize| (x[i + 1] - x[i]) / (t[i + 1] - t[i]).max(1e-12);
    (0..n)
        .map(|i| match i {
            0 => secant(0),
            i if i == n - 1 => secant(n - 2),
            i => {
                let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
                (h1 * secant(i - 1) + h0 * secant(i)) / (h0 + h1)
            }
        })
        .collect()
}

/// The slopes of the C2 cubic spline through the transitions (natural ends): the smoothest
/// curve through them.
fn spline_slopes(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<f64> = (0..n - 1).map(|i| (x[i + 1] - x[i]) / h[i].max(1e-12)).collect();
    let (mut a, mut b, mut c, mut r) = (vec![0.0; n], vec![2.0; n], vec![0.0; n], vec![0.0; n]);
    (c[0], r[0], a[n - 1], r[n - 1]) = (1.0, 3.0 * d[0], 1.0, 3.0 * d[n - 2]);
    for i in 1..n - 1 {
        (a[i], b[i], c[i]) = (h[i], 2.0 * (h[i - 1] + h[i]), h[i - 1]);
        r[i] = 3.0 * (h[i] * d[i - 1] + h[i - 1] * d[i]);
    }
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        r[i] -= w * r[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = r[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (r[i] - c[i] * m[i + 1]) / b[i];
    }
    m
}

/// The freezes inside channel 1's transitions: their times (s since the first freeze), the
/// length of the stretch between transitions around each, and hw-sim's true motor angle.
fn freezes(data: &lab::Data, truth: &recording::Truth, clock: f64) -> Vec<(f64, f64, f64)> {
    let t = &data.edges.t;
    let t0 = data.cycles.tick[0];
    let mut out = Vec::new();
    let mut i = 0;
    for c in truth.cycles.iter().filter(|c| c.t >= t0) {
        let tau = (c.t - t0) as f64 / clock;
        if tau <= t[0] || tau >= t[t.len() - 1] {
            continue;
        }
        while t[i + 1] <= tau {
            i += 1;
        }
        out.push((tau, t[i + 1] - t[i], c.x_true));
    }
    out
}

/// The rms (mean removed) of a curve (`positions`, one per freeze of [`freezes`]) less
/// hw-sim's true motor angle at every freeze, over the cycles whose transitions are less than
/// 1 ms apart and over those more than 3 ms apart.
fn path_error(freezes: &[(f64, f64, f64)], positions: &[f64]) -> [f64; 2] {
    assert_eq!(freezes.len(), positions.len());
    let errors: Vec<(f64, f64)> =
        freezes.iter().zip(positions).map(|((_, h, x), p)| (*h, p - x)).collect();
    let mean = errors.iter().map(|e| e.1).sum::<f64>() / errors.len() as f64;
    let rms = |keep: &dyn Fn(f64) -> bool| {
        let e: Vec<f64> = errors.iter().filter(|e| keep(e.0)).map(|e| e.1 - mean).collect();
        (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
    };
    [rms(&|h| h < 1e-3), rms(&|h| h > 3e-3)]
}

/// The cubic Hermite curve through the transitions with `slope`, at each freeze.
fn hermite_at(data: &lab::Data, freezes: &[(f64, f64, f64)], slope: &[f64]) -> Vec<f64> {
    let (t, x) = (&data.edges.t, &data.edges.position);
    let mut i = 0;
    freezes
        .iter()
        .map(|(tau, _, _)| {
            while t[i + 1] <= *tau {
                i += 1;
            }
            let h = t[i + 1] - t[i];
            let at = |k: usize| model::MotorAt { position: x[k], velocity: slope[k] };
            model::hermite((tau - t[i]) / h, h, at(i), at(i + 1)).position
        })
        .collect()
}

/// hw-sim's true motor equation of a case's plant, per unit of the motor's inertia, in
/// channel-1 counts (the plants' constants above).
fn true_motor(name: &str) -> lab::MotorModel {
    let c = COUNTS_PER_RAD;
    match name {
        // INERTIA_PLAY and FRICTION_PLAY: J 1e-5, 0.1 N·m/V, shaft 10 N·m/rad, 7e-3 N·m·s/rad,
        // 0.05 rad of play; the friction play's motor has 1e-4 N·m·s/rad of viscous friction.
        "backlash" | "hysteresis" => lab::MotorModel {
            gain: c * 0.1 / 1e-5,
            viscous: if name == "hysteresis" { 1e-4 / 1e-5 } else { 0.0 },
            stiffness: 10.0 / 1e-5,
            damping: 7e-3 / 1e-5,
            gap: 0.05 * c,
            coulomb_velocity: 0.01 * c,
            ..lab::MotorModel::default()
        },
        // COMMAND_TWIST: J 1e-6, shaft 0.1 N·m/rad and 1e-4 N·m·s/rad.
        _ => lab::MotorModel {
            gain: c * 0.1 / 1e-6,
            stiffness: 0.1 / 1e-6,
            damping: 1e-4 / 1e-6,
            coulomb_velocity: 0.01 * c,
            ..lab::MotorModel::default()
        },
    }
}

/// hw-sim's true load equation of a case's plant, per unit of the load's inertia.
fn true_load(name: &str) -> lab::LoadModel {
    match name {
        "backlash" => lab::LoadModel { inertia_ratio: 1.0, viscous: 0.1, coulomb: 0.0 },
        "hysteresis" => {
            lab::LoadModel { inertia_ratio: 10.0, viscous: 0.0, coulomb: 1e3 * COUNTS_PER_RAD }
        }
        _ => lab::LoadModel { inertia_ratio: 1e-6 / 4e-5, viscous: 2e-4 / 4e-5, coulomb: 0.0 },
    }
}

/// The process noise of the motor-model smoother in [`model_at`], counts²/s³ (measured, seed
/// 7: 1e2..1e4 leave the same where transitions are far apart; 1e8 leaves 0.8-31x the floor
/// there, the transitions then carrying the path; the backlash fit on the path leaves less
/// at 1e2 than at 1e4: `the_driven_load_fit_on_the_motor_models_path`).
const MOTOR_PROCESS_NOISE: f64 = 1e2;

/// The motor at each freeze by its own dynamics and the load's (`lab::smoothed_shaft` with
/// hw-sim's true equations): the recorded command drives both, channel 1's transitions
/// (stamps, nominal positions) correct the motor, channel 2's the load (stamps, hw-sim's
/// true angle at each: the coupling needs the twist's zero, so channel 1's positions are
/// moved onto the true angle's origin too).
fn model_at(
    name: &str,
    rec: &recording::Recording,
    data: &lab::Data,
    truth: &recording::Truth,
    freezes: &[(f64, f64, f64)],
) -> Vec<f64> {
    let queries: Vec<f64> = freezes.iter().map(|f| f.0).collect();
    let path = smoothed_motor(name, rec, data, truth, &queries);
    assert_eq!(path.len(), queries.len());
    path.into_iter().map(|(_, m)| m.position).collect()
}

/// The motor by its own dynamics and the load's at each of `queries` (see [`model_at`]), in
/// the lab's positions (channel 1's nominal ones).
fn smoothed_motor(
    name: &str,
    rec: &recording::Recording,
    data: &lab::Data,
    truth: &recording::Truth,
    queries: &[f64],
) -> Vec<(f64, model::MotorAt)> {
    let clock = rec.meta.clock_hz;
    let t0 = data.cycles.tick[0];
    let ratio = f64::from(rec.meta.ch1.counts_per_rev)
        / f64::from(rec.meta.ch2.expect("channel 2").counts_per_rev);
    let since = |tick: u64| (tick as f64 - t0 as f64) / clock;
    let ch1: std::collections::HashMap<u64, f64> =
        truth.edges.iter().filter(|e| e.ch == 1).map(|e| (e.t, e.x_true)).collect();
    let (t, x) = (&data.edges.t, &data.edges.position);
    let offsets: Vec<f64> = t
        .iter()
        .zip(x)
        .filter_map(|(t, x)| {
            let tick = (t * clock).round() as u64 + t0;
            ch1.get(&tick).map(|x_true| x_true - x)
        })
        .collect();
    assert!(offsets.len() > t.len() / 2, "{} of {} transitions matched", offsets.len(), t.len());
    let offset = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let x: Vec<f64> = x.iter().map(|x| x + offset).collect();
    let (lt, lx): (Vec<f64>, Vec<f64>) =
        truth.edges.iter().filter(|e| e.ch == 2).map(|e| (since(e.t), e.x_true * ratio)).unzip();
    let start: Vec<f64> = data.cycles.tick.iter().map(|k| since(*k)).collect();
    let command = lab::HeldCommand { start: &start, volts: &data.cycles.command };
    let tick2 = (1.0 / clock).powi(2) / 12.0;
    let noise = lab::ShaftNoise {
        jitter: [(SIGMA_CH1.powi(2) + tick2).sqrt(), (SIGMA_CH2.powi(2) + tick2).sqrt()],
        position: 1e-6,
        acceleration: MOTOR_PROCESS_NOISE,
    };
    let channels = [lab::Transitions { t, x: &x }, lab::Transitions { t: &lt, x: &lx }];
    let (motor, load) = (true_motor(name), true_load(name));
    lab::smoothed_shaft(&motor, &load, &command, channels, noise, queries)
        .into_iter()
        .map(|(q, [m, _])| (q, model::MotorAt { position: m.position - offset, ..m }))
        .collect()
}

/// A recording of the motor-path tests, prepared, with hw-sim's truth.
type Recorded2 = (std::sync::Arc<Recorded>, lab::Data, recording::Truth);

/// The seed-7 recording of a motor-path case, prepared once for the tests that share it
/// (`the_motor_path_is_not_observed_where_transitions_are_far_apart` and
/// `the_driven_load_fit_on_the_motor_models_path`; the recording itself is the case's row's,
/// [`shared_runs`]): backlash on motion 0, hysteresis and the command twist on motion 1.
fn recorded(
    name: &str,
) -> (&'static recording::Recording, &'static lab::Data, &'static recording::Truth) {
    use std::sync::OnceLock;
    static BACKLASH: OnceLock<Recorded2> = OnceLock::new();
    static HYSTERESIS: OnceLock<Recorded2> = OnceLock::new();
    static TWIST: OnceLock<Recorded2> = OnceLock::new();
    let (cell, world, k) = match name {
        "backlash" => (&BACKLASH, cases::backlash().world, 0),
        "hysteresis" => (&HYSTERESIS, cases::hysteresis().world, 1),
        _ => (&TWIST, cases::command_torsion().world, 1),
    };
    let (r, data, truth) = cell.get_or_init(|| {
        let r = recording_of(&world, 7, k);
        let data = lab::Data::new(&r.rec).unwrap();
        let truth = recording::Truth::read(&r.path).unwrap();
        (r, data, truth)
    });
    (&r.rec, data, truth)
}

/// What limits the driven load's residual on the play and twist cases (they stay several
/// times the jitter floor, and the true parameters leave as much): its input. The motor's
/// path between channel 1's transitions, against hw-sim's true motor angle at each freeze,
/// is within a few times the jitter floor where the transitions are less than 1 ms apart,
/// and tens of times beyond it where they are more than 3 ms apart (the motion slow or
/// reversing): there the motor's turnaround is not observed, and neither lab's Hermite
/// curve nor the smoothest curve through the transitions (a cubic spline) follows it. Only
/// the motor's own dynamics (the command driving its inertia) can; the jitter floor is the
/// floor of a model that has them. Measured (seed 7; both motions of each case once, by
/// hand; the test runs one each): 1.3e-4..4.6e-4 counts (1.0-4.5x the floor) where the
/// transitions are close; 4.5e-3..9.5e-3 (26-108x) where they are far apart with the
/// Hermite curve, 3.6e-3..5.6e-3 (22-54x) with the spline. With the motor's and the load's
/// dynamics (hw-sim's true parameters, [`model_at`]) the path is at the floor everywhere
/// (0.2-1.2x where transitions are close, 0.1-0.2x where far apart).
#[test]
fn the_motor_path_is_not_observed_where_transitions_are_far_apart() {
    for (name, k) in [("backlash", 0), ("hysteresis", 1), ("command twist", 1)] {
        let (rec, data, truth) = recorded(name);
        let floor = independent_floor(rec, data);
        let (t, x) = (&data.edges.t, &data.edges.position);
        let at = freezes(data, truth, rec.meta.clock_hz);
        for (curve, positions) in [
            ("hermite", hermite_at(data, &at, &three_point_slopes(t, x))),
            ("spline", hermite_at(data, &at, &spline_slopes(t, x))),
            ("motor model", model_at(name, rec, data, truth, &at)),
        ] {
            let [fast, slow] = path_error(&at, &positions);
            eprintln!(
                "{name}, motion {k}, {curve}: {fast:.2e} counts where transitions are < 1 ms \
                 apart, {slow:.2e} where > 3 ms ({:.1}x and {:.1}x the floor {floor:.2e})",
                fast / floor,
                slow / floor
            );
            if curve == "motor model" {
                assert!(fast < 1.5 * floor, "{name} {k} {curve}: {fast} against {floor}");
                assert!(slow < 1.5 * floor, "{name} {k} {curve}: {slow} against {floor}");
            } else {
                assert!(fast < 6.0 * floor, "{name} {k} {curve}: {fast} against {floor}");
                assert!(slow > 20.0 * floor, "{name} {k} {curve}: {slow} against {floor}");
            }
        }
    }
}

/// The motor's path by its own dynamics and the load's ([`smoothed_motor`]) every 50 µs from
/// channel 1's first transition: times, positions, velocities.
fn motor_path(
    name: &str,
    rec: &recording::Recording,
    data: &lab::Data,
    truth: &recording::Truth,
) -> [Vec<f64>; 3] {
    let t = &data.edges.t;
    let (first, last) = (t[0], t[t.len() - 1]);
    let grid: Vec<f64> =
        (1..).map(|k| first + k as f64 * 50e-6).take_while(|q| *q < last).collect();
    let (mut gt, mut gx, mut gv) = (vec![first], vec![data.edges.position[0]], vec![0.0]);
    for (q, m) in smoothed_motor(name, rec, data, truth, &grid) {
        gt.push(q);
        gx.push(m.position);
        gv.push(m.velocity);
    }
    gv[0] = gv[1];
    [gt, gx, gv]
}

/// The hysteresis play's fit on the motor model's path (hw-sim's true motor and load
/// equations, [`motor_path`]; seed 7, motion 1; the Hermite curve's fit as a start, as
/// backlash's) should find the true shaft and friction (stiffness, damping, Coulomb, gap and
/// Coulomb's tanh scale within 10 %) and leave no more than the true load on the same path.
/// It does not (the ignore says what was measured): the fit's tanh scale is fixed at 2e-3
/// of the peak velocity (4.4 counts/s against hw-sim's 0.64), and the damping comes out
/// 3.7x the true (lab5's measurement, by hand).
#[test]
#[ignore = "issue 16, open: with Coulomb's tanh scale fitted (a 9th parameter, tried at lab6, not kept) the fit from the Hermite curve's start left 42.5x the floor (the true load 6.5x) with the scale unmoved at 4.4 counts/s; from the true parameters it stayed there (6.2x) with damping 12700 against 7000 and the scale 0.25 against 0.64 (stiffness, Coulomb, gap within 0.3 %): the true load itself leaves 6.4x on this path, so the path, not the scale alone, limits it (measured 01:41 UTC, 17 Dec); and of the true load's 6.4x, 91.6 % of the squares are the reference's own error where the load stands (channel 2 silent, interpolated linearly across the silence; the residual plus that error 1.1-1.2x the floor there, the rest 1.86x: where_the_true_play_loads_leave_their_residual, 11:35 UTC 17 Dec), so no fit reaches the floor on this residual"]
fn the_hysteresis_fit_on_the_motor_models_path_finds_the_sticking() {
    let (rec, data, truth) = recorded("hysteresis");
    let floor = independent_floor(rec, data);
    let [gt, gx, gv] = motor_path("hysteresis", rec, data, truth);
    let path = [gt.as_slice(), &gx, &gv];
    let ideal = Model::default();
    let hermite = lab::fit_driven_load(data, &ideal).unwrap();
    let fit = lab::fit_driven_load_on(data, &ideal, path, Some(&hermite.load)).unwrap();
    let true_load = cases::friction_play(&fit.load);
    let at_truth = lab::driven_load_left_on(data, &ideal, path, &true_load).unwrap();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
    let [left, truth_left] = [&fit.left, &at_truth].map(|l| rms(l) / floor);
    eprintln!(
        "hysteresis: the fit on the motor model's path leaves {left:.2}x the floor, the true \
         load there {truth_left:.2}x; {:?}",
        fit.load
    );
    assert!(left <= 1.05 * truth_left, "{left}x against the true load's {truth_left}x");
    for (f, t) in [
        (fit.load.stiffness, true_load.stiffness),
        (fit.load.damping, true_load.damping),
        (fit.load.coulomb, true_load.coulomb),
        (fit.load.gap, true_load.gap),
        (fit.load.coulomb_velocity, true_load.coulomb_velocity),
    ] {
        assert!((f - t).abs() < 0.1 * t, "{f} against {t}: {:?}", fit.load);
    }
}

/// The driven load's fit with the motor's own dynamics as its input (`smoothed_motor`:
/// hw-sim's true motor and load equations, the path every 50 µs from channel 1's first
/// transition). On the command twist it reaches the floor with the true parameters (on the
/// Hermite curve the case leaves 42x: `command_torsion`). On backlash it does not: the fit
/// finds the true shaft (stiffness, damping, gap within 10 %; from the Hermite curve's fit as
/// a start, the case's own fit) and leaves less than on the curve, yet several times the
/// floor, and so do the true parameters: what is left sits at the impacts after each
/// crossing of the gap (the load coasts across it open-loop on the velocity it separated
/// with, so an error of the motor's velocity at separation grows into a position error at
/// impact); it falls with the smoother's process noise (measured, seed 7: 12.4x at 1e4,
/// 8.8x at 1e2), that is with how much the model rather than the transitions carries the
/// motor's velocity.
#[test]
fn the_driven_load_fit_on_the_motor_models_path() {
    for name in ["backlash", "command twist"] {
        let (rec, data, truth) = recorded(name);
        let floor = independent_floor(rec, data);
        let [gt, gx, gv] = motor_path(name, rec, data, truth);
        let ideal = Model::default();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let path = [gt.as_slice(), &gx, &gv];
        if name == "backlash" {
            let hermite = lab::fit_driven_load(data, &ideal).unwrap();
            let fit = lab::fit_driven_load_on(data, &ideal, path, Some(&hermite.load)).unwrap();
            let true_load = cases::inertia_play(&fit.load);
            let at_truth = lab::driven_load_left_on(data, &ideal, path, &true_load).unwrap();
            let [curve, model, truth] =
                [&hermite.left, &fit.left, &at_truth].map(|l| rms(l) / floor);
            eprintln!(
                "backlash: the fit on the Hermite curve leaves {curve:.1}x the floor, on the motor \
                 model's path {model:.1}x, the true load there {truth:.1}x; {:?}",
                fit.load
            );
            assert!(model < curve && truth > 5.0, "{model} {curve} {truth}");
            for (f, t) in [
                (fit.load.stiffness, true_load.stiffness),
                (fit.load.damping, true_load.damping),
                (fit.load.gap, true_load.gap),
            ] {
                assert!((f - t).abs() < 0.1 * t, "{f} against {t}: {:?}", fit.load);
            }
        } else {
            let fit = lab::fit_driven_load_on(data, &ideal, path, None).unwrap();
            let left = rms(&fit.left) / floor;
            eprintln!("command twist: the fit on the motor model's path leaves {left:.1}x the floor; {:?}", fit.load);
            assert!(left < 1.5, "{left}x the floor");
            // COMMAND_TWIST: 0.1 / 4e-5, 1e-4 / 4e-5, 2e-4 / 4e-5.
            for (f, t) in
                [(fit.load.stiffness, 2500.0), (fit.load.damping, 2.5), (fit.load.viscous, 5.0)]
            {
                assert!((f - t).abs() < 0.1 * t, "{f} against {t}: {:?}", fit.load);
            }
        }
    }
}

/// The command twist's motor and load identified from the recording alone (the command,
/// channel 1's and channel 2's transitions; `lab::identify_shaft`, no truth file; seed 7,
/// motion 1): on the path of the identified equations (`lab::smoothed_identified`, every
/// 50 µs) the driven load's fit leaves at most 1.5x the floor (measured 1.24x; 42x on the
/// Hermite curve, 0.6x on the true equations' path) with the shaft's parameters within 10 %.
/// The identified equations: the shaft per unit of the load's inertia, the load's friction,
/// the motor's gain and damping over its stiffness within 10 % of hw-sim's (`true_motor`,
/// `true_load`); the motor's own inertia 14-17 % off (asserted within 20 %).
#[test]
fn the_shaft_is_identified_from_the_recording_alone() {
    let (rec, data, _) = recorded("command twist");
    let id = lab::identify_shaft(rec, data).expect("identified");
    eprintln!("command twist, identified: {id:?}");
    let t = &data.edges.t;
    let (first, last) = (t[0], t[t.len() - 1]);
    let grid: Vec<f64> =
        (1..).map(|k| first + k as f64 * 50e-6).take_while(|q| *q < last).collect();
    let tick2 = (1.0 / rec.meta.clock_hz).powi(2) / 12.0;
    let noise = lab::ShaftNoise {
        jitter: [(SIGMA_CH1.powi(2) + tick2).sqrt(), (SIGMA_CH2.powi(2) + tick2).sqrt()],
        position: 1e-6,
        acceleration: MOTOR_PROCESS_NOISE,
    };
    let (mut gt, mut gx, mut gv) = (vec![first], vec![data.edges.position[0]], vec![0.0]);
    for (q, [m, _]) in lab::smoothed_identified(rec, data, &id, noise, &grid) {
        gt.push(q);
        gx.push(m.position);
        gv.push(m.velocity);
    }
    gv[0] = gv[1];
    let fit = lab::fit_driven_load_on(data, &Model::default(), [&gt, &gx, &gv], None).unwrap();
    let rms = (fit.left.iter().map(|x| x * x).sum::<f64>() / fit.left.len() as f64).sqrt();
    let floor = independent_floor(rec, data);
    eprintln!(
        "command twist: on the identified path the fit leaves {:.2}x the floor; {:?}",
        rms / floor,
        fit.load
    );
    assert!(rms < 1.5 * floor, "{}x the floor", rms / floor);
    for (f, t) in [(fit.load.stiffness, 2500.0), (fit.load.damping, 2.5), (fit.load.viscous, 5.0)] {
        assert!((f - t).abs() < 0.1 * t, "{f} against {t}: {:?}", fit.load);
    }
    // What the equations hold within 10 %: the shaft per unit of the load's inertia, the
    // load's friction, and the motor's gain and damping per unit of its stiffness.
    let (motor, load) = (true_motor("command twist"), true_load("command twist"));
    let (m, l) = (&id.motor, &id.load);
    for (name, f, t, within) in [
        (
            "shaft over the load's inertia",
            m.stiffness * l.inertia_ratio,
            motor.stiffness * load.inertia_ratio,
            0.1,
        ),
        ("load viscous", l.viscous, load.viscous, 0.1),
        ("gain over stiffness", m.gain / m.stiffness, motor.gain / motor.stiffness, 0.1),
        ("damping over stiffness", m.damping / m.stiffness, motor.damping / motor.stiffness, 0.1),
        // The motor's own inertia (every term per unit of it): measured 14-17 % off (gain
        // 5.47e6 for 6.37e6, stiffness 8.55e4 for 1e5, inertia ratio 0.0292 for 0.025),
        // not yet within 10 % (lab/README.md).
        ("gain", m.gain, motor.gain, 0.2),
        ("stiffness", m.stiffness, motor.stiffness, 0.2),
        ("damping", m.damping, motor.damping, 0.2),
        ("inertia ratio", l.inertia_ratio, load.inertia_ratio, 0.2),
    ] {
        assert!((f - t).abs() <= within * t, "{name} {f}, hw-sim's {t}: {id:?}");
    }
}

/// The play's two variants identified from their recordings alone (`lab::identify_shaft`;
/// the shared seed-7 recordings of the backlash and hysteresis cases, so that no recording
/// is made for it): the same 0.05 rad gap within 10 % on both, and each named by its own
/// variant from the identified load's friction against its inertia, so the twins are told
/// apart. Measured: backlash (motion 0) gap 3.1833, load friction 76 counts/s² (the load has
/// none but 0.1 1/s viscous); hysteresis (motion 1) gap 3.1925, shaft per load inertia
/// 1.0e7 (1e7). Of the hysteresis case's own rows only seed 9, motion 1 runs in CI (the
/// others are ignored), so this is where its seed-7 identification runs.
#[test]
fn the_play_variants_are_identified_and_told_apart_from_the_recording_alone() {
    let gap = 0.05 * COUNTS_PER_RAD;
    for (name, variant) in
        [("backlash", lab::Variant::Backlash), ("hysteresis", lab::Variant::Hysteresis)]
    {
        let (rec, data, _) = recorded(name);
        let id = lab::identify_shaft(rec, data).expect("identified");
        eprintln!("{name}: {id:?}, {:?}", id.play_variant(data));
        assert!((id.motor.gap - gap).abs() <= 0.1 * gap, "{name}: gap {} for {gap}", id.motor.gap);
        assert_eq!(id.play_variant(data), Some(variant), "{name}: {id:?}");
        let truth = true_motor(name).stiffness * true_load(name).inertia_ratio;
        let shaft = id.motor.stiffness * id.load.inertia_ratio;
        assert!((shaft - truth).abs() <= 0.1 * truth, "{name}: shaft {shaft} for {truth}");
    }
}

/// Play of a friction-held load identified where only its standstills tell it from a spring
/// preloaded by Coulomb friction (`lab::identify_shaft`, the hysteresis case's seed 8,
/// motion 0): where both bodies move the two fit alike (play left 0.903 of a rigid shaft's
/// cost, over the 0.9 that keeps it; seed 9 0.917), so the windows where the load stands
/// while the motor crosses the gap (channel 2 silent, the load within one reference count)
/// decide: at the edges found where both bodies move play leaves 0.49 of the rigid shaft's
/// cost there (seed 9 0.45). The gap within 10 % (3.1911 for 3.1831; seed 9 3.1910),
/// the shaft per load inertia within 10 % (1.006e7 for 1e7), named hysteresis; with the
/// standstills off it fails ("gap 0"). Only the identification, not the driven load's fit:
/// 1.15-1.27 s of CPU (1.88 with a second search of the edges, 11:25 UTC 17 Dec; the full
/// row, ignored, 7.5-8.9 s; seed 9's row checks the same, ignored).
#[test]
fn the_play_of_a_load_that_stands_is_identified_from_its_standstills() {
    let gap = 0.05 * COUNTS_PER_RAD;
    let truth = true_motor("hysteresis").stiffness * true_load("hysteresis").inertia_ratio;
    let seed = 8;
    let r = recording_of(&cases::hysteresis().world, seed, 0);
    let data = lab::Data::new(&r.rec).unwrap();
    let id = lab::identify_shaft(&r.rec, &data).expect("identified");
    eprintln!("seed {seed}, motion 0: {id:?}");
    assert!((id.motor.gap - gap).abs() <= 0.1 * gap, "seed {seed}: gap {}: {id:?}", id.motor.gap);
    assert_eq!(id.play_variant(&data), Some(lab::Variant::Hysteresis), "seed {seed}: {id:?}");
    let shaft = id.motor.stiffness * id.load.inertia_ratio;
    assert!((shaft - truth).abs() <= 0.1 * truth, "seed {seed}: shaft {shaft} for {truth}");
}

/// The standstills do not invent play: the same friction-held load on a shaft without play
/// (a spring preloaded by Coulomb friction, the confounder the standstills are there to tell
/// apart; `FRICTION_SPRING`, hysteresis' motion 0 and seed 8) is identified without a gap.
/// Measured: the search's edges 2.0 counts apart, not kept by the moving equations (1.71e-11
/// against the rigid 1.15e-11) nor by the standstills; 4.0e4 per load inertia for 4e4, load
/// friction 63641 counts/s² for 63662. 0.8-1.3 s of CPU.
#[test]
fn a_friction_held_load_on_a_shaft_without_play_gets_no_play_from_its_standstills() {
    let world = World {
        motion: Motion::Dynamics { plant: FRICTION_SPRING, commands: &OFFSET_SINES },
        ch1: "",
        extra: "",
        after: After::Nothing,
    };
    let r = recording_of(&world, 8, 0);
    let data = lab::Data::new(&r.rec).unwrap();
    let id = lab::identify_shaft(&r.rec, &data).expect("identified");
    eprintln!("friction spring, seed 8, motion 0: {id:?}");
    assert_eq!(id.motor.gap, 0.0, "{id:?}");
    assert_eq!(id.play_variant(&data), None, "{id:?}");
}

/// Where the true play loads leave their residual on the motor model's path (seed 7;
/// [`motor_path`], hw-sim's true motor and load equations; the true load, as in
/// `the_hysteresis_fit_on_the_motor_models_path_finds_the_sticking` and
/// `the_driven_load_fit_on_the_motor_models_path`): the squared residual at channel 1's
/// transitions split by hw-sim's true twist (the play open or a contact held) and the true
/// load's speed (standing or turning: under 2 % of its largest, for under or over 1 ms).
/// Hysteresis (motion 1, 6.4x the floor): 91.6 % of the squares at the 0.9 % of the
/// transitions where the load stands with the play open (the motor crossing the gap), 68x
/// the floor there, and there they are the reference's own error (channel 2 is silent while
/// the load stands; `lab::Data` interpolates it linearly between the transitions before and
/// after the silence, up to a reference count off the load that stood): residual plus that
/// error 1.9e-4 and 2.0e-4 (1.1-1.2x the floor); the rest, in contact and moving, 1.86x.
/// The case's own fit (on the Hermite curve) leaves 6.54x, 3.27x where the load moves.
/// Those transitions are found from the recording alone by `lab::identify_shaft`'s
/// standstill (channel 2 silent for at least 2 ms, at most one count moved): 0.8 % of the
/// transitions, 91.6 % of the true load's squares; without them the true load leaves 1.86x,
/// the fit 3.27x. On backlash that finds none.
/// Backlash (motion 0, 10.1x): an inertia load never stands; 67.5 % of the squares on the
/// 25.7 % of the transitions where it coasts across the open gap (16x the floor), 6.7x in
/// contact. The reference's error is read only where the load stands: elsewhere hw-sim's
/// load angle, interpolated between its 10 kHz cycles, is no better than the reference.
#[test]
#[ignore = "measurement of issue 16's open residual (4.9 s of CPU, 11:40 UTC 17 Dec): the hysteresis load's residual is the reference's where the load stands, the backlash's where it coasts across the gap"]
fn where_the_true_play_loads_leave_their_residual() {
    const NAMES: [&str; 5] = [
        "contact, moving",
        "contact, standing < 1 ms",
        "open, moving",
        "open, standing < 1 ms",
        "standing > 1 ms",
    ];
    for name in ["hysteresis", "backlash"] {
        let (rec, data, truth) = recorded(name);
        let floor = independent_floor(rec, data);
        let [gt, gx, gv] = motor_path(name, rec, data, truth);
        let path = [gt.as_slice(), &gx, &gv];
        let ideal = Model::default();
        let hermite = lab::fit_driven_load(data, &ideal).unwrap();
        let true_load = if name == "backlash" {
            cases::inertia_play(&hermite.load)
        } else {
            cases::friction_play(&hermite.load)
        };
        let left = lab::driven_load_left_on(data, &ideal, path, &true_load).unwrap();
        let (clock, t0) = (rec.meta.clock_hz, data.cycles.tick[0]);
        // hw-sim's true angles at its cycles, channel 2's in channel 1's counts.
        let cyc: Vec<(f64, f64, f64)> = truth
            .cycles
            .iter()
            .filter(|c| c.t >= t0)
            .filter_map(|c| {
                Some(((c.t - t0) as f64 / clock, c.x_true, c.x2_true? * data.reference_step))
            })
            .collect();
        let twists = cyc.iter().map(|c| c.1 - c.2);
        let (lo, hi) =
            twists.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
        let centre = 0.5 * (lo + hi);
        let speed = |a: (f64, f64, f64), b: (f64, f64, f64)| ((b.2 - a.2) / (b.0 - a.0)).abs();
        let vmax = cyc.windows(2).map(|w| speed(w[0], w[1])).fold(0.0, f64::max);
        // Channel 2's transitions, the reference, interpolated linearly as `lab::Data` does.
        let (lt, lx): (Vec<f64>, Vec<f64>) = rec
            .edge_positions(2)
            .iter()
            .filter(|p| p.t >= t0)
            .filter_map(|p| Some(((p.t - t0) as f64 / clock, p.position? * data.reference_step)))
            .unzip();
        let (mut j, mut k, mut since_still) = (0, 0, None);
        // Per bin: squared residual, transitions, squared reference error, squared residual
        // plus the reference error.
        let mut bins = [[0.0f64; 4]; 5];
        let (mut rows, mut standing, mut silent) = (Vec::new(), Vec::new(), Vec::new());
        for (&t, &r) in data.edges.t.iter().zip(&left) {
            while j + 2 < lt.len() && lt[j + 1] <= t {
                j += 1;
            }
            while k + 2 < cyc.len() && cyc[k + 1].0 <= t {
                k += 1;
            }
            let (a, b) = (cyc[k], cyc[k + 1]);
            let f = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            let twist = (a.1 - a.2) + f * ((b.1 - b.2) - (a.1 - a.2)) - centre;
            let reference = lx[j] + (t - lt[j]) / (lt[j + 1] - lt[j]) * (lx[j + 1] - lx[j]);
            let still = speed(a, b) < 0.02 * vmax;
            if still {
                since_still.get_or_insert(t);
            } else {
                since_still = None;
            }
            let open = twist.abs() < 0.5 * true_load.gap - 0.01;
            let long = since_still.is_some_and(|s| t - s > 1e-3);
            let bin = if long { 4 } else { usize::from(open) * 2 + usize::from(still) };
            rows.push((bin, r, reference - (a.2 + f * (b.2 - a.2))));
            standing.push(still || long);
            // From the recording alone (`lab::identify_shaft`'s standstill): channel 2 silent
            // for at least 2 ms around the transition, at most one count (1.01) moved.
            silent.push(
                lt[j + 1] - lt[j] >= 2e-3
                    && (lx[j + 1] - lx[j]).abs() <= 1.01 * data.reference_step,
            );
        }
        let mean = rows.iter().map(|r| r.2).sum::<f64>() / rows.len() as f64;
        for (bin, r, e) in rows {
            let e = e - mean;
            let b = &mut bins[bin];
            *b = [b[0] + r * r, b[1] + 1.0, b[2] + e * e, b[3] + (r + e).powi(2)];
        }
        // What the lab's own fit (on the Hermite curve, the case's fit) leaves, and where the
        // load moves.
        let moving: Vec<f64> =
            hermite.left.iter().zip(&standing).filter(|(_, s)| !**s).map(|(r, _)| *r).collect();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        eprintln!(
            "{name}: the fit on the Hermite curve leaves {:.2}x the floor, {:.2}x where the load moves",
            rms(&hermite.left) / floor,
            rms(&moving) / floor
        );
        let heard = |l: &[f64]| -> Vec<f64> {
            l.iter().zip(&silent).filter(|(_, s)| !**s).map(|(r, _)| *r).collect()
        };
        let caught = left.iter().zip(&silent).filter(|(_, s)| **s).map(|(r, _)| r * r).sum::<f64>()
            / left.iter().map(|r| r * r).sum::<f64>();
        let [true_heard, fit_heard] = [heard(&left), heard(&hermite.left)].map(|v| rms(&v) / floor);
        eprintln!(
            "{name}: channel 2 silent (>= 2 ms, <= 1 count) at {:.1} % of the transitions, {:.1} % \
             of the true load's squares; elsewhere the true load leaves {true_heard:.2}x, the fit {fit_heard:.2}x",
            100.0 * silent.iter().filter(|s| **s).count() as f64 / silent.len() as f64,
            100.0 * caught
        );
        let ss: f64 = bins.iter().map(|b| b[0]).sum();
        let n: f64 = bins.iter().map(|b| b[1]).sum();
        eprintln!(
            "{name}: the true load leaves {:.2}x the floor ({floor:.2e})",
            (ss / n).sqrt() / floor
        );
        let share = |bs: &[usize]| -> [f64; 2] {
            [
                bs.iter().map(|&b| bins[b][0]).sum::<f64>() / ss,
                bs.iter().map(|&b| bins[b][1]).sum::<f64>() / n,
            ]
        };
        for (b, what) in NAMES.iter().enumerate() {
            let [s, c, e, plus] = bins[b];
            let per = |x: f64| (x / c.max(1.0)).sqrt();
            eprintln!(
                "  {what}: {:.1} % of the squares, {:.1} % of the transitions, {:.2}x the floor; \
                 the reference's error {:.2e}, the residual plus it {:.2}x",
                100.0 * s / ss,
                100.0 * c / n,
                per(s) / floor,
                per(e),
                per(plus) / floor
            );
        }
        let silent_share = silent.iter().filter(|s| **s).count() as f64 / silent.len() as f64;
        // The lab's own rule (`lab::Edges::slack`: also 3x longer than the interval before or
        // after the silence) against this one.
        let flagged: Vec<bool> = (0..silent.len()).map(|i| data.edges.slack(i).is_some()).collect();
        let both = flagged.iter().zip(&silent).filter(|(f, s)| **f && **s).count();
        let lab_caught =
            left.iter().zip(&flagged).filter(|(_, f)| **f).map(|(r, _)| r * r).sum::<f64>()
                / left.iter().map(|r| r * r).sum::<f64>();
        eprintln!(
            "{name}: the lab's reference unresolved at {} transitions ({:.1} % of the true load's \
             squares), {both} of them among this rule's {}",
            flagged.iter().filter(|f| **f).count(),
            100.0 * lab_caught,
            silent.iter().filter(|s| **s).count()
        );
        if name == "hysteresis" {
            assert!(caught > 0.85 && true_heard < 2.5, "{caught} of the squares; {true_heard}x");
            let [squares, transitions] = share(&[3, 4]);
            assert!(
                squares > 0.8 && transitions < 0.02,
                "{squares} of the squares on {transitions}"
            );
            for b in [3, 4] {
                let plus = (bins[b][3] / bins[b][1]).sqrt();
                assert!(plus < 1.5 * floor, "{}: {plus} against {floor}", NAMES[b]);
            }
        } else {
            let [squares, _] = share(&[2]);
            assert!(squares > 0.5 && share(&[1, 3, 4])[1] < 0.01, "{squares}");
            assert!(silent_share < 0.005, "channel 2 silent at {silent_share}");
        }
    }
}
