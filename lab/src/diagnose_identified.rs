//! `diagnose` with the recording itself: where the driven load is proposed with play, the
//! motor's and the load's equations are identified from the recording alone
//! ([`crate::identify_shaft`]: the command and both channels' transitions, no fit of a
//! simulated path) and set beside the driven load's fit. The two are independent readings
//! of the same play: the gap from the dead zone's edges in the twist against the gap that
//! makes the simulated load follow, the variant from the identified load's friction
//! against its inertia against the fitted one's. Where they disagree the verdict says so.

use serde::Serialize;

use crate::diagnose::{diagnose, Diagnosis};
use crate::{Data, Effect, Model};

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

/// [`diagnose`], and where its first candidate is the driven load with play, the play
/// identified from `rec` ([`Diagnosis::identified`]); a disagreement is added to the
/// verdict.
pub fn diagnose_recording(rec: &recording::Recording, data: &Data, model: &Model) -> Diagnosis {
    let mut d = diagnose(data, model);
    let Some(first) = d.candidates.first() else { return d };
    // Only where the fit names play: a fitted gap the fit does not need is torsion, and
    // the identification has nothing to compare with there.
    let proposes_play = first.variant.is_some_and(|v| crate::Variant::PLAY_NAMES.contains(&v));
    if first.effect != Effect::DrivenLoad || !proposes_play {
        return d;
    }
    let fitted_gap = first.params.get("gap").and_then(serde_json::Value::as_f64).unwrap_or(0.0);
    let Some(id) = crate::identify_shaft(rec, data) else { return d };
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
