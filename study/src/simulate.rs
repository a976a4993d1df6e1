//! A simulated participant (`teamtree study simulate`): answers drawn from the protocol's
//! `simulate` model with the workspace's seeded PRNG, so a study can be tried from protocol to
//! tables before anyone is asked. Each participant has one latent attitude; each subscale's
//! factor is correlated with it by `correlation`; a rating is `mean + shift + sd * factor +
//! noise`, rounded and clamped to its scale, and turned round for a reverse-scored item (a
//! person who trusts the robot disagrees with "I am wary of the Robot").

use std::collections::BTreeMap;

use teamtree_hal::Rng;

use crate::protocol::{ItemKind, Study};
use crate::session::{Planned, PlannedStep, Session};

/// One simulated person's answers.
pub struct SimulatedParticipant {
    rng: Rng,
    factors: BTreeMap<String, f64>,
}

impl SimulatedParticipant {
    pub fn new(study: &Study, seed: u64, code: &str) -> SimulatedParticipant {
        let mut rng = Rng::new(seed).fork(code);
        let latent = rng.normal();
        let c = study.simulate.correlation.clamp(-1.0, 1.0);
        let factors = study
            .subscales()
            .into_iter()
            .map(|(s, _)| (s, c * latent + (1.0 - c * c).sqrt() * rng.normal()))
            .collect();
        SimulatedParticipant { rng, factors }
    }

    /// The form a page step would be sent with.
    pub fn answer(&mut self, session: &Session<'_>, step: &Planned) -> BTreeMap<String, String> {
        let study = session.study;
        let mut form = BTreeMap::new();
        match &step.step {
            PlannedStep::Consent(_) => {
                form.insert("consent".into(), "yes".into());
            }
            PlannedStep::Questionnaire(q) => {
                let Some(q) = study.questionnaire(q) else {
                    return form;
                };
                for it in &q.items {
                    let v = self.item(study, it, step.condition.as_deref());
                    form.insert(it.id.clone(), v);
                }
            }
            PlannedStep::Choice { id, .. } => {
                if let Some(c) = study.choices().into_iter().find(|c| &c.id == id) {
                    let options = study.options(c);
                    form.insert(id.clone(), self.pick(study, id, &options));
                }
            }
            _ => {}
        }
        form
    }

    fn item(
        &mut self,
        study: &Study,
        it: &crate::protocol::Item,
        condition: Option<&str>,
    ) -> String {
        match &it.kind {
            ItemKind::Rating {
                scale,
                subscale,
                reverse,
            } => {
                let s = &study.scales[scale];
                let sim = &study.simulate;
                let mid = (s.min + s.max) as f64 / 2.0;
                let mean = sim.means.get(subscale).copied().unwrap_or(mid);
                let shift = condition
                    .and_then(|c| sim.shift.get(c))
                    .and_then(|m| m.get(subscale))
                    .copied()
                    .unwrap_or(0.0);
                let f = self.factors.get(subscale).copied().unwrap_or(0.0);
                let v = mean + shift + sim.sd * f + sim.noise * self.rng.normal();
                let v = v.round().clamp(s.min as f64, s.max as f64) as i64;
                let v = if *reverse { s.max + s.min - v } else { v };
                v.to_string()
            }
            ItemKind::Choice { options } => self.pick(study, &it.id, options),
            ItemKind::Number { min, max } => self.rng.range_f64(*min, *max).round().to_string(),
            ItemKind::Text => "(simulated)".into(),
        }
    }

    /// An option, weighted by the protocol's `choices` for this question (else uniform).
    fn pick(&mut self, study: &Study, id: &str, options: &[String]) -> String {
        let given = study.simulate.choices.get(id);
        let weights: Vec<f64> = options
            .iter()
            .map(|o| match given {
                Some(m) => m.get(o).copied().unwrap_or(0.0),
                None => 1.0,
            })
            .collect();
        let weights = if weights.iter().sum::<f64>() > 0.0 {
            weights
        } else {
            vec![1.0; options.len()]
        };
        options[self.rng.weighted(&weights)].clone()
    }
}
