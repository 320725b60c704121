//! Greedy planning, as neural constraint satisfaction (NCS, Chang et al. 2023) plans: one step
//! at a time, the behaviour whose result comes closest to the goal, with no search beyond it.

use mead_abstraction::{AbstractState, Goal, Outcome, SuccessModel};

use crate::{Candidates, Plan};

/// How much of `goal` `state` satisfies, in [0, 1]: for `All`, the share of its sub-goals
/// (each scored so), for `Any` the best of them, otherwise 1 when it holds and 0 when not.
pub fn goal_progress(goal: &Goal, state: &AbstractState) -> f64 {
    match goal {
        Goal::All(goals) if !goals.is_empty() => {
            goals.iter().map(|g| goal_progress(g, state)).sum::<f64>() / goals.len() as f64
        }
        Goal::Any(goals) => goals
            .iter()
            .map(|g| goal_progress(g, state))
            .fold(0.0, f64::max),
        _ => f64::from(u8::from(goal.is_reached(state))),
    }
}

/// A one-step plan from `start`: among the candidates with f(X, b) ≥ `min_prob`, the behaviour
/// whose result Δ(X, b) makes the most [progress](goal_progress) towards `goal`, the most
/// probable among equals (then the first in candidate order); `None` when no candidate makes
/// any progress (the agent then acts at random). An empty plan when `start` reaches the goal.
pub fn greedy_to_goal(
    model: &impl SuccessModel,
    candidates: &impl Candidates,
    start: &AbstractState,
    goal: &Goal,
    min_prob: f64,
) -> Option<Plan> {
    if goal.is_reached(start) {
        return Some(Plan::reached(start));
    }
    let now = goal_progress(goal, start);
    let behaviours = candidates.candidates(start);
    let mut probs = Vec::new();
    model.success_probs(start, &behaviours, &mut probs);
    let mut best: Option<(f64, f64, usize, AbstractState)> = None;
    for (i, (b, &p)) in behaviours.iter().zip(&probs).enumerate() {
        if !Outcome::is_edge(p, min_prob) {
            continue;
        }
        let Some(next) = start.apply(b) else {
            continue;
        };
        let progress = goal_progress(goal, &next);
        if progress <= now {
            continue;
        }
        if best
            .as_ref()
            .is_none_or(|&(bp, bprob, _, _)| progress > bp || (progress == bp && p > bprob))
        {
            best = Some((progress, p, i, next));
        }
    }
    best.map(|(_, p, i, next)| Plan {
        behaviours: vec![behaviours[i]],
        states: vec![start.clone(), next],
        success_prob: p.min(1.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mead_abstraction::{Attribute, Behaviour, Identity, Item};

    use crate::{DijkstraConfig, SingleItemBehaviours, plan_to_goal};

    const WORLD: Attribute = Attribute(0);
    const HELD: Attribute = Attribute(1);
    const USED: Attribute = Attribute(2);

    /// Pick-ups and uses of held items succeed; nothing else does.
    struct Wand;
    impl SuccessModel for Wand {
        fn success_probs(&self, _: &AbstractState, bs: &[Behaviour], out: &mut Vec<f64>) {
            out.clear();
            out.extend(bs.iter().map(|b| match (b.item.attribute, b.to) {
                (WORLD, HELD) => 0.9,
                (HELD, USED) => 0.8,
                _ => 0.0,
            }));
        }
    }

    #[test]
    fn greedy_takes_a_step_that_reaches_the_goal_and_nothing_short_of_one() {
        let wand = Identity(3);
        let candidates = SingleItemBehaviours { num_attributes: 3 };
        let goal = Goal::any_with(USED);
        // Two steps away: Dijkstra plans them, greedy sees no step that makes progress.
        let start = AbstractState::new([Item::new(wand, WORLD)]);
        let dijkstra = plan_to_goal(
            &Wand,
            &candidates,
            &start,
            &goal,
            &DijkstraConfig::default(),
        );
        assert_eq!(dijkstra.unwrap().behaviours.len(), 2);
        assert!(greedy_to_goal(&Wand, &candidates, &start, &goal, 0.1).is_none());
        // One step away: the use.
        let held = AbstractState::new([Item::new(wand, HELD)]);
        let plan = greedy_to_goal(&Wand, &candidates, &held, &goal, 0.1).unwrap();
        assert_eq!(
            plan.behaviours,
            [Behaviour::new(Item::new(wand, HELD), USED)]
        );
        assert_eq!(plan.success_prob, 0.8);
        // Below the threshold it is no edge.
        assert!(greedy_to_goal(&Wand, &candidates, &held, &goal, 0.85).is_none());
        let done = AbstractState::new([Item::new(wand, USED)]);
        assert!(
            greedy_to_goal(&Wand, &candidates, &done, &goal, 0.1)
                .unwrap()
                .behaviours
                .is_empty()
        );
    }

    #[test]
    fn progress_counts_the_sub_goals_met() {
        let (a, b) = (Item::new(Identity(1), HELD), Item::new(Identity(2), HELD));
        let goal = Goal::All(vec![Goal::item(a), Goal::item(b)]);
        let half = AbstractState::new([a, Item::new(Identity(2), WORLD)]);
        assert_eq!(goal_progress(&goal, &half), 0.5);
        assert_eq!(goal_progress(&goal, &AbstractState::new([a, b])), 1.0);
        let either = Goal::Any(vec![goal.clone(), Goal::item(a)]);
        assert_eq!(goal_progress(&either, &half), 1.0);
    }
}
