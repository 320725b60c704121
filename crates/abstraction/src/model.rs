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
}

impl<M: SuccessModel + ?Sized> SuccessModel for &M {
    fn success_probs(&self, state: &AbstractState, behaviours: &[Behaviour], out: &mut Vec<f64>) {
        (**self).success_probs(state, behaviours, out);
    }
}
