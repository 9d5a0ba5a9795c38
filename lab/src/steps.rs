//! `steps`: the error falling as effects are added one by one, ideal → +A → +A+B.

use recording::Recording;
use serde::Serialize;

use crate::compare::compare;
use crate::data::Data;
use crate::replay::{replay, ReplayConfig};
use crate::{add, Effect, LabError, Model};

/// One step: the model after adding the step's effect, refitted jointly.
#[derive(Clone, Debug, Serialize)]
pub struct Step {
    /// The effects in the model at this step.
    pub model: Vec<String>,
    /// Residual RMS, counts.
    pub rms: f64,
    /// Largest |residual|, counts.
    pub max: f64,
    /// Freeze-time RMS about the model's clock, ticks.
    pub freeze_rms_ticks: f64,
    /// Replay RMS position error, counts.
    pub rms_position: Option<f64>,
    /// Replay RMS velocity error, counts/s.
    pub rms_velocity: Option<f64>,
}

/// The steps from `start` (usually the ideal model) adding `effects` in order.
pub fn steps(
    rec: &Recording,
    data: &Data,
    start: &Model,
    effects: &[Effect],
    cfg: &ReplayConfig,
) -> Result<Vec<Step>, LabError> {
    let mut model = start.clone();
    let mut out = vec![step(rec, data, &model, cfg)?];
    for e in effects {
        model = add(data, &model, *e)?;
        out.push(step(rec, data, &model, cfg)?);
    }
    Ok(out)
}

fn step(rec: &Recording, data: &Data, model: &Model, cfg: &ReplayConfig) -> Result<Step, LabError> {
    let c = compare(data, model);
    let (_, r) = replay(rec, Some(data), model, cfg, &mut |_, _| {})?;
    Ok(Step {
        model: c.model.clone(),
        rms: c.rms,
        max: c.max,
        freeze_rms_ticks: c.freeze.rms_ticks,
        rms_position: r.rms_position,
        rms_velocity: r.rms_velocity,
    })
}

/// The steps as a Markdown table.
pub fn table(steps: &[Step]) -> String {
    let mut s = String::from("| step | model | rms [counts] | max [counts] | freeze rms [ticks] | replay rms position [counts] | replay rms velocity [counts/s] |\n|---|---|---|---|---|---|---|\n");
    for (k, st) in steps.iter().enumerate() {
        let name = if st.model.is_empty() { "ideal".to_string() } else { st.model.join(" + ") };
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.5}")).unwrap_or_else(|| "-".into());
        s += &format!(
            "| {k} | {name} | {:.5} | {:.5} | {:.2} | {} | {} |\n",
            st.rms,
            st.max,
            st.freeze_rms_ticks,
            opt(st.rms_position),
            opt(st.rms_velocity)
        );
    }
    s
}
