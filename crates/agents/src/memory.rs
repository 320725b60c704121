//! Evaluation-time memory: the success model, corrected by what the current episode has
//! already seen happen.
//!
//! The paper replans after every abstract step from the model alone. With a single-item
//! model that can loop: walking towards the stairs while standing on the wand leaves the wand
//! (two items change), the replanned path walks back onto the wand, and so on — the model,
//! trained only on reachable states, can be confidently wrong about the imagined state "wand
//! and stairs both stood on". Folding the episode's own outcomes into f breaks such loops: a
//! behaviour that failed n times from X in this episode gets f′ = (f·w + s) / (w + n), with the
//! model's prediction worth w pseudo-trials (w = 0 turns the memory off: plain replanning).

use std::collections::HashMap;

use mead_abstraction::{AbstractState, Behaviour, Outcome, SuccessModel};

/// Outcomes of (X, b) in one episode: (successes, tries) per behaviour, per state.
#[derive(Clone, Debug, Default)]
pub struct EpisodeMemory {
    tries: HashMap<AbstractState, Vec<(Behaviour, u32, u32)>>,
}

impl EpisodeMemory {
    /// Forgets everything (a new episode).
    pub fn clear(&mut self) {
        self.tries.clear();
    }

    /// Records one outcome of `behaviour` from `state`.
    pub fn record(&mut self, state: &AbstractState, behaviour: &Behaviour, success: bool) {
        let list = self.tries.entry(state.clone()).or_default();
        match list.iter_mut().find(|(b, _, _)| b == behaviour) {
            Some(entry) => {
                entry.1 += u32::from(success);
                entry.2 += 1;
            }
            None => list.push((*behaviour, u32::from(success), 1)),
        }
    }

    /// The model `base` corrected with these outcomes, each prediction worth `weight` tries.
    pub fn corrected<'a>(&'a self, base: &'a dyn SuccessModel, weight: f64) -> Corrected<'a> {
        Corrected {
            base,
            memory: self,
            weight,
        }
    }
}

/// A success model corrected by an [`EpisodeMemory`].
pub struct Corrected<'a> {
    base: &'a dyn SuccessModel,
    memory: &'a EpisodeMemory,
    weight: f64,
}

impl Corrected<'_> {
    /// Folds this episode's outcomes from `state` into the base model's `probs`.
    fn correct(&self, state: &AbstractState, behaviours: &[Behaviour], probs: &mut [f64]) {
        if self.weight <= 0.0 {
            return;
        }
        if let Some(list) = self.memory.tries.get(state) {
            for (b, f) in behaviours.iter().zip(probs.iter_mut()) {
                if let Some(&(_, s, n)) = list.iter().find(|(x, _, _)| x == b) {
                    *f = (*f * self.weight + f64::from(s)) / (self.weight + f64::from(n));
                }
            }
        }
    }
}

impl SuccessModel for Corrected<'_> {
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        self.base.success_probs(state, behaviours, out);
        self.correct(state, behaviours, out);
    }

    /// The base model's outcomes, where an outcome is b's success Δ(X, b) its probability
    /// rescaled by the correction of f (for a discriminative model, exactly the corrected f).
    fn outcomes(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        min_prob: f64,
        out: &mut Vec<Option<Outcome>>,
    ) {
        if self.weight <= 0.0 || !self.memory.tries.contains_key(state) {
            return self.base.outcomes(state, behaviours, min_prob, out);
        }
        let mut base = Vec::new();
        self.base.success_probs(state, behaviours, &mut base);
        let mut corrected = base.clone();
        self.correct(state, behaviours, &mut corrected);
        self.base.outcomes(state, behaviours, 0.0, out);
        let each = behaviours
            .iter()
            .zip(out.iter_mut())
            .zip(base.iter().zip(&corrected));
        for ((b, outcome), (&f, &g)) in each {
            if let Some(o) = outcome {
                if f != g && state.apply(b).as_ref() == Some(&o.next) {
                    o.prob = if o.prob == f { g } else { o.prob * g / f };
                }
                if !Outcome::is_edge(o.prob, min_prob) {
                    *outcome = None;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Attribute, Identity, Item};

    struct Constant(f64);

    impl SuccessModel for Constant {
        fn success_probs(&self, _: &AbstractState, b: &[Behaviour], out: &mut Vec<f64>) {
            out.clear();
            out.resize(b.len(), self.0);
        }
    }

    #[test]
    fn failures_in_the_episode_pull_a_confident_prediction_down() {
        let item = Item::new(Identity(1), Attribute(0));
        let x = AbstractState::new([item]);
        let b = Behaviour::new(item, Attribute(1));
        let other = Behaviour::new(item, Attribute(2));
        let model = Constant(0.99);
        let mut memory = EpisodeMemory::default();
        for _ in 0..3 {
            memory.record(&x, &b, false);
        }
        let corrected = memory.corrected(&model, 2.0);
        assert!((corrected.success_prob(&x, &b) - 0.99 * 2.0 / 5.0).abs() < 1e-12);
        assert_eq!(
            corrected.success_prob(&x, &other),
            0.99,
            "untried behaviours keep f"
        );
        assert_eq!(
            memory
                .corrected(&model, 2.0)
                .success_prob(&AbstractState::default(), &b),
            0.99
        );
        memory.clear();
        assert_eq!(memory.corrected(&model, 2.0).success_prob(&x, &b), 0.99);
    }
}
