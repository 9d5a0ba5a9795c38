//! `diagnose`'s escalation to the driven load: when the quasi-static candidates leave the
//! residual clearly above the noise floor, the load's equation of motion
//! ([`crate::DrivenLoad`]) is fitted to what the other proposed effects leave; when it takes
//! most of that, it is proposed first, named by its variant, and the quasi-static play and
//! twist it takes the place of are listed as not proposed.

use crate::diagnose::{left_residual, Candidate};
use crate::driven_load_fit::{self, LoadFit};
use crate::model::DrivenLoad;
use crate::{Data, Effect, Model, ReferenceKind, LOAD_TERMS};

/// The driven load is proposed when it leaves at most this fraction of the rms the
/// quasi-static candidates leave (it removes at least a third of the variance they leave).
const GAIN: f64 = 0.8;

/// What the escalation needs of the diagnosis so far.
pub(crate) struct Escalation<'a> {
    pub data: &'a Data,
    pub model: &'a Model,
    /// The effects proposed so far (without the clock).
    pub proposed: &'a [Effect],
    pub rms_before: f64,
    /// What the proposed effects leave, counts rms (where the reference is resolved,
    /// [`crate::reference_silence::rms`]); so is `rms_before`.
    pub rms_left: f64,
    /// A second start for a fit that finds play, from the fitted load (the load identified
    /// from the recording's equations, [`crate::diagnose_recording`]): the fit refined from
    /// it is kept when it leaves less.
    pub seed: Option<Seed<'a>>,
}

/// A start for the driven load's fit from the load it fitted (`None`: no start).
pub(crate) type Seed<'a> = &'a dyn Fn(&DrivenLoad) -> Option<DrivenLoad>;

/// A fitted gap above this (counts) is play, as for the fit's variant.
const PLAY_GAP: f64 = 0.05;

impl Escalation<'_> {
    /// Fits the driven load; when it explains enough, puts it first in `candidates` (the
    /// play and twist candidates moved to `insignificant`) and returns what is left.
    pub(crate) fn escalate(
        &self,
        candidates: &mut Vec<Candidate>,
        insignificant: &mut Vec<Candidate>,
    ) -> Option<Vec<f64>> {
        // The driven load is the twist between the encoder and a second body's encoder;
        // against the plant reference (a smoother over channel 1's own stamps) there is no
        // second body, and its many free rates only fit the plant's errors.
        if self.model.driven_load.is_some() || self.data.reference == ReferenceKind::Plant {
            return None;
        }
        let mut base = self.model.clone();
        for e in LOAD_TERMS {
            base = base.without(e);
        }
        let others: Vec<Effect> =
            self.proposed.iter().copied().filter(|e| !LOAD_TERMS.contains(e)).collect();
        let y = left_residual(self.data, &base, &others)?;
        // What the statistics judge: the reference's unresolved counts set aside.
        let heard_rms = |l: &[f64]| crate::reference_silence::rms(&self.data.edges, l);
        let mut f = driven_load_fit::fit(self.data, &y)?;
        let start = self.seed.filter(|_| f.load.gap > PLAY_GAP).and_then(|seed| seed(&f.load));
        if let Some(g) = start.and_then(|s| driven_load_fit::refine_from(self.data, &y, &s)) {
            if heard_rms(&g.left) < heard_rms(&f.left) {
                f = g;
            }
        }
        let rms = heard_rms(&f.left);
        if rms.is_nan() || rms > GAIN * self.rms_left {
            return None;
        }
        let (moved, kept): (Vec<Candidate>, Vec<Candidate>) =
            candidates.drain(..).partition(|c| LOAD_TERMS.contains(&c.effect));
        insignificant.extend(moved);
        *candidates = kept;
        candidates.insert(0, self.candidate(&f, rms));
        Some(f.left)
    }

    fn candidate(&self, f: &LoadFit, rms: f64) -> Candidate {
        let explained = 1.0 - (rms / self.rms_before.max(f64::MIN_POSITIVE)).powi(2);
        let params = serde_json::to_value(f.load).unwrap_or(serde_json::Value::Null);
        Candidate {
            effect: Effect::DrivenLoad,
            explained: explained.clamp(0.0, 1.0),
            rms_after: rms,
            params,
            cause: f.variant.sentence().to_string(),
            ambiguous_with: None,
            implausible: None,
            indistinguishable: None,
            variant: Some(f.variant.name()),
        }
    }
}
