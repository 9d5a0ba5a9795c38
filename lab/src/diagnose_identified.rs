//! `diagnose` with the recording itself: where the driven load is proposed with play, the
//! motor's and the load's equations are identified from the recording alone
//! ([`crate::identify_shaft`]: the command and both channels' transitions, no fit of a
//! simulated path) and set beside the driven load's fit. The two are independent readings
//! of the same play: the gap from the dead zone's edges in the twist against the gap that
//! makes the simulated load follow, the variant from the identified load's friction
//! against its inertia against the fitted one's. Where they disagree the verdict says so.

use serde::Serialize;

use std::cell::OnceCell;

use crate::diagnose::{diagnose_seeded, Diagnosis};
use crate::model::DrivenLoad;
use crate::{Data, Effect, Model, ShaftIdentification};

/// The play as the identified equations give it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdentifiedPlay {
    /// The gap, counts (0: the equations found no play).
    pub gap: f64,
    /// The shaft's stiffness per unit of the load's inertia, 1/s².
    pub stiffness: f64,
    /// The load's Coulomb friction per unit of its inertia, counts/s².
    pub load_coulomb: f64,
    /// The load's viscous friction per unit of its inertia, 1/s.
    pub load_viscous: f64,
    /// The motor's inertia over the load's.
    pub inertia_ratio: f64,
    /// The variant the identified load makes it (`None` without play).
    pub variant: Option<&'static str>,
    /// Whether that variant and the gap (within 10 %) agree with the driven load's fit.
    pub agrees: bool,
}

/// A gap within this fraction of the fitted one agrees.
const GAP_AGREES: f64 = 0.1;

/// [`crate::diagnose`], and where its first candidate is the driven load with play, the play
/// identified from `rec` ([`Diagnosis::identified`]); a disagreement is added to the
/// verdict. Where the driven load's fit finds play with a shaft other than the identified
/// one, it is refined once more from the identified equations' start (`start`) and that
/// fit is kept when it leaves less.
pub fn diagnose_recording(rec: &recording::Recording, data: &Data, model: &Model) -> Diagnosis {
    // Identified once, when the fit finds play (the fit's second start) or names it.
    let identified = OnceCell::new();
    let identify = || identified.get_or_init(|| crate::identify_shaft(rec, data)).as_ref();
    let seed = |fitted: &DrivenLoad| start(identify().filter(|id| id.motor.gap > 0.0)?, fitted);
    let mut d = diagnose_seeded(data, model, Some(&seed));
    let Some(first) = d.candidates.first() else { return d };
    // Only where the fit names play: a fitted gap the fit does not need is torsion, and
    // the identification has nothing to compare with there.
    let proposes_play = first.variant.is_some_and(|v| crate::Variant::PLAY_NAMES.contains(&v));
    if first.effect != Effect::DrivenLoad || !proposes_play {
        return d;
    }
    let fitted_gap = first.params.get("gap").and_then(serde_json::Value::as_f64).unwrap_or(0.0);
    let Some(id) = identify() else { return d };
    let variant = id.play_variant(data).map(crate::Variant::name);
    let gap = id.motor.gap;
    let agrees = variant.is_some()
        && variant == first.variant
        && (gap - fitted_gap).abs() <= GAP_AGREES * fitted_gap;
    if !agrees {
        d.verdict += &format!(
            " The motor's and the load's equations identified from the recording alone read \
             the play differently: a gap of {gap:.4} counts ({}) against the driven load's \
             fit of {fitted_gap:.4} ({}); the variant is not settled.",
            variant.unwrap_or("no play"),
            first.variant.unwrap_or("no variant"),
        );
    }
    d.identified = Some(IdentifiedPlay {
        gap,
        stiffness: id.motor.stiffness * id.load.inertia_ratio,
        load_coulomb: id.load.coulomb,
        load_viscous: id.load.viscous,
        inertia_ratio: id.load.inertia_ratio,
        variant,
        agrees,
    });
    d
}

/// The driven load's fit's second start: the identified shaft (stiffness, damping, per unit
/// of the load's inertia: the motor's terms times the inertia ratio), gap and viscous
/// friction, the load at rest without external torque; the Coulomb friction and the start's
/// twist from the fit (`fitted`: the identified Coulomb friction reads low where the load
/// sticks, 16734 counts/s² for 63662 on the hidden-effects hysteresis, seed 9, motion 1).
/// `None` where the fitted shaft's stiffness is the identified one's within
/// [`STIFFNESS_AGREES`]: the start is then in the fit's own basin (on the hidden-effects
/// backlash rows, refined from it, it never left less) and would only cost a fit.
fn start(id: &ShaftIdentification, fitted: &DrivenLoad) -> Option<DrivenLoad> {
    let ratio = id.load.inertia_ratio;
    let stiffness = id.motor.stiffness * ratio;
    if (fitted.stiffness - stiffness).abs() <= STIFFNESS_AGREES * stiffness {
        return None;
    }
    Some(DrivenLoad {
        stiffness,
        damping: id.motor.damping * ratio,
        viscous: id.load.viscous.max(0.0),
        gap: id.motor.gap,
        torque: 0.0,
        start_rate: 0.0,
        ..*fitted
    })
}

/// A fitted stiffness within this fraction of the identified one agrees.
const STIFFNESS_AGREES: f64 = 0.1;
