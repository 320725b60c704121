//! The success-model interface the planners query.

use crate::{AbstractState, Behaviour};

/// A model f(X, b) ≈ q(X, b) of the probability that behaviour b succeeds from X (paper Eq. 1).
///
/// Planners score all candidate behaviours of one state in one call, so an implementation
/// can batch (and cache) the work per state.
pub trait SuccessModel {
    /// `out[i]` = f(state, behaviours[i]), each in [0, 1]. `out` is cleared first.
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>);

    /// f(state, behaviour) for one behaviour.
    fn success_prob(&self, state: &AbstractState, behaviour: &Behaviour) -> f64 {
        let mut out = Vec::with_capacity(1);
        self.success_probs(state, std::slice::from_ref(behaviour), &mut out);
        out[0]
    }

    /// The outcome a goal planner expands for each behaviour, into `out` (cleared first):
    /// `None` where it adds no edge (probability below `min_prob`, or zero or NaN; X′ = X; b's
    /// items not in X).
    ///
    /// By default the discriminative reading (paper §3.3): X′ = Δ(X, b) with probability
    /// f(X, b). A generative model gives its most probable next state with Pr(X′ | X, b)
    /// instead (paper App. "Generative and Discriminative Modelling": the modal next state).
    fn outcomes(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        min_prob: f64,
        out: &mut Vec<Option<Outcome>>,
    ) {
        let mut probs = Vec::with_capacity(behaviours.len());
        self.success_probs(state, behaviours, &mut probs);
        out.clear();
        out.extend(behaviours.iter().zip(probs).map(|(b, prob)| {
            Outcome::is_edge(prob, min_prob)
                .then(|| state.apply(b))
                .flatten()
                .filter(|next| next != state)
                .map(|next| Outcome { next, prob })
        }));
    }
}

/// One predicted outcome of a behaviour: the next state and the model's probability of it.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// X′.
    pub next: AbstractState,
    /// The model's probability of reaching X′.
    pub prob: f64,
}

impl Outcome {
    /// Whether an outcome of probability `prob` is an edge under the cut-off `min_prob`: the
    /// comparisons are false for NaN, so NaN is pruned, and so is 0 (it would weigh +∞).
    pub fn is_edge(prob: f64, min_prob: f64) -> bool {
        prob >= min_prob && prob > 0.0
    }
}

impl<M: SuccessModel + ?Sized> SuccessModel for &M {
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        (**self).success_probs(state, behaviours, out);
    }

    fn outcomes(
        &self,
        state: &AbstractState,
        behaviours: &[Behaviour],
        min_prob: f64,
        out: &mut Vec<Option<Outcome>>,
    ) {
        (**self).outcomes(state, behaviours, min_prob, out);
    }
}
