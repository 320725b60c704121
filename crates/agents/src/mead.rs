//! The MEAD agent (paper §3 and Algorithm 1): collect frames exploring with MCTS, fit the
//! success model, evaluate with Dijkstra to the task's goal, repeat.

use std::collections::BTreeSet;
use std::time::Instant;

use mead_abstraction::rng::{ComponentRng, RngState, below, component_rng};
use mead_abstraction::{
    AbstractEnv, AbstractState, Attribute, Behaviour, Goal, Identity, SuccessModel, TransitionStats,
};
use mead_abstraction::{ConfigError, DEFAULT_RHO_EPSILON};
use mead_planners::{DijkstraConfig, Plan, greedy_to_goal, plan_to_goal};
use rand_chacha::rand_core::Rng as _;
use serde::{Deserialize, Serialize};

use std::path::Path;

use crate::checkpoint::{EnvCall, Logged, read_json, write_json};
use crate::explorer::{Explorer, ExplorerKind};
use crate::learner::{FitSummary, Learner, accuracy};
use crate::memory::EpisodeMemory;
use crate::{AgentError, AgentKind, AgentsConfig, RoundAgent, learner_kind};

/// MEAD (paper §3): explore with count-based MCTS, fit `[agent] model`, plan with Dijkstra.
pub(crate) const MEAD: AgentKind = AgentKind {
    name: "mead",
    about: "MEAD: MCTS exploration, a fitted success model, Dijkstra to the goal",
    behaviour_seeds: explore_and_eval_seeds,
    learns_from_reward: false,
    check: |_| Ok(()),
    build: |config, abmdps, goal, seed| {
        let explorer = ExplorerKind::Mcts(config.mcts.clone());
        Ok(Box::new(build_mead(config, explorer, abmdps, goal, seed)?))
    },
};

/// The behaviour seeds of MEAD's exploration and evaluation Ab-MDPs.
pub(crate) fn explore_and_eval_seeds(_: &AgentsConfig, seed: u64) -> Vec<u64> {
    let mut seeds = component_rng(seed, "behaviour-seeds");
    vec![seeds.next_u64(), seeds.next_u64()]
}

/// MEAD as the agent builder makes it: on the registry's Ab-MDPs, with the learner the
/// config names.
pub type DynMeadAgent = MeadAgent<Box<dyn AbstractEnv>, Box<dyn Learner>>;

/// The MEAD agent of `config` exploring with `explorer` on `[explore, eval]`.
pub(crate) fn build_mead(
    config: &AgentsConfig,
    explorer: ExplorerKind,
    abmdps: Vec<Box<dyn AbstractEnv>>,
    goal: &Goal,
    seed: u64,
) -> Result<DynMeadAgent, AgentError> {
    let [explore, eval]: [Box<dyn AbstractEnv>; 2] = abmdps
        .try_into()
        .map_err(|_| AgentError::Config("MEAD runs on two Ab-MDPs".into()))?;
    let num_attributes = explore.attributes().len();
    let learner = (learner_kind(&config.agent.model)?.build)(config, num_attributes, seed)?;
    let a = &config.agent;
    let mead = MeadConfig {
        total_frames: a.total_frames,
        frames_per_round: a.frames_per_round,
        eval_episodes: a.eval_episodes,
        explorer,
        dijkstra: config.dijkstra.clone(),
        planner: PlannerKind::parse(&a.planner)?,
        episode_memory: a.episode_memory,
    };
    MeadAgent::new(explore, eval, learner, mead, goal.clone(), seed)
}

/// How a model-based agent plans to the goal in evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    /// Dijkstra on −log f (the paper's), `[dijkstra]`.
    Dijkstra,
    /// NCS's greedy one-step planner (`mead_planners::greedy_to_goal`), pruning edges below
    /// `dijkstra.min_prob`.
    Greedy,
}

/// Every planner: its name in `[agent] planner`, the planner, and one line on it.
pub const PLANNERS: &[(&str, PlannerKind, &str)] = &[
    (
        "dijkstra",
        PlannerKind::Dijkstra,
        "Dijkstra on -log f, the paper's",
    ),
    (
        "greedy",
        PlannerKind::Greedy,
        "NCS's greedy one-step planner",
    ),
];

impl PlannerKind {
    /// The planner called `name`; the error (key `planner`) lists the known ones.
    pub fn parse(name: &str) -> Result<Self, ConfigError> {
        if let Some(&(_, kind, _)) = PLANNERS.iter().find(|(n, _, _)| *n == name) {
            return Ok(kind);
        }
        let known: Vec<String> = PLANNERS
            .iter()
            .map(|(n, _, about)| format!("{n:?} ({about})"))
            .collect();
        Err(ConfigError::new(
            "planner",
            format!("{name:?} is not a planner; known: {}", known.join(", ")),
        ))
    }
}

/// The folder of a run that holds MEAD's fitted model.
pub const MODEL_DIR: &str = "model";

/// Episodes lost in a row (see [`EnvError::Interrupted`](mead_abstraction::EnvError::Interrupted)) after which the agent stops: the
/// environment is failing every time, not now and then.
pub const MAX_CONSECUTIVE_INTERRUPTIONS: u32 = 5;

/// The agent's schedule and planners.
#[derive(Clone, Debug)]
pub struct MeadConfig {
    /// Exploration frames in all (the x-axis of the paper's plots).
    pub total_frames: u64,
    /// Exploration frames collected between two fits (paper: 2500).
    pub frames_per_round: u64,
    /// Evaluation episodes after each fit.
    pub eval_episodes: usize,
    /// How to explore.
    pub explorer: ExplorerKind,
    /// Dijkstra's settings for evaluation.
    pub dijkstra: DijkstraConfig,
    /// The evaluation planner (Dijkstra, the paper's, or NCS's greedy one).
    pub planner: PlannerKind,
    /// Weight, in tries, of the model's prediction against the outcomes an evaluation episode
    /// has seen of the same (X, b) ([`EpisodeMemory`]); 0 is the paper's plain replanning.
    pub episode_memory: f64,
}

/// One evaluation episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalEpisode {
    /// The environment seed.
    pub seed: u64,
    /// The environment paid its reward at the end.
    pub success: bool,
    /// The sum of the environment's rewards.
    pub ret: f64,
    /// Primitive steps.
    pub frames: u32,
    /// Abstract steps (behaviours executed).
    pub abstract_steps: u32,
    /// Abstract steps where Dijkstra found no plan (a random candidate was taken).
    pub unplanned_steps: u32,
}

impl EvalEpisode {
    /// An episode from `seed` that has not started: no reward, no steps.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            success: false,
            ret: 0.0,
            frames: 0,
            abstract_steps: 0,
            unplanned_steps: 0,
        }
    }
}

/// What one round (collect, fit, evaluate) produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundReport {
    /// The round's numbers.
    pub metrics: RoundMetrics,
    /// The evaluation episodes of this round.
    pub episodes: Vec<EvalEpisode>,
    /// Wall-clock seconds of the round's three parts (not deterministic, so apart from the
    /// metrics).
    pub seconds: RoundSeconds,
}

/// Wall-clock seconds of a round's parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoundSeconds {
    /// Collecting frames (exploring, or a model-free agent's training rollouts).
    pub explore: f64,
    /// Fitting the world model (or a model-free agent's gradient steps).
    pub fit: f64,
    /// The evaluation episodes.
    pub evaluate: f64,
}

/// The numbers of one round: all deterministic for a given config and seed (the experiments
/// write one line of these per round).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundMetrics {
    /// The round, from 1.
    pub round: u32,
    /// Exploration frames so far.
    pub frames: u64,
    /// Evaluation frames so far (counted apart from exploration).
    pub eval_frames: u64,
    /// Mean evaluation success (the environment's reward).
    pub eval_success: f64,
    /// Mean evaluation return.
    pub eval_return: f64,
    /// The fitted model's accuracy on the data.
    pub model_accuracy: f64,
    /// Optimizer steps of the fit.
    pub fit_steps: u64,
    /// Weight resets during the fit.
    pub fit_resets: u32,
    /// Distinct valid transitions discovered: (identity, attribute, new attribute) seen to succeed
    /// (each changed item of a two-item behaviour counts).
    pub unique_transitions: usize,
    /// Distinct (X, b) pairs in the data.
    pub pairs: usize,
    /// Abstract transitions in the data (T).
    pub transitions: u64,
    /// Exploration episodes started so far (lost ones not included).
    pub explore_episodes: u64,
    /// Episodes, exploration and evaluation, lost to the environment so far
    /// ([`EnvError::Interrupted`](mead_abstraction::EnvError::Interrupted), e.g. the real game's process crashed) and discarded.
    #[serde(default)]
    pub interrupted_episodes: u64,
}

/// One abstract step of a traced evaluation episode.
#[derive(Clone, Debug)]
pub struct TraceStep {
    /// The state the step started from.
    pub state: AbstractState,
    /// Dijkstra's plan from it (behaviours and success probability), if one was found.
    pub plan: Option<(Vec<Behaviour>, f64)>,
    /// The behaviour executed.
    pub behaviour: Behaviour,
    /// What happened.
    pub outcome: mead_abstraction::AbstractStep,
}

/// The MEAD agent over any Ab-MDP ([`AbstractEnv`]: an `AbMdp`, or the `Box<dyn AbstractEnv>`
/// a task registry builds), with any [`Learner`] and exploration strategy.
pub struct MeadAgent<A, L> {
    explore: Logged<A>,
    eval: Logged<A>,
    learner: L,
    explorer: Explorer,
    config: MeadConfig,
    goal: Goal,
    stats: TransitionStats,
    discovered: BTreeSet<(Identity, Attribute, Attribute)>,
    seed: u64,
    explore_seeds: ComponentRng,
    eval_seeds: ComponentRng,
    fallback: ComponentRng,
    memory: EpisodeMemory,
    explore_live: bool,
    /// What the live exploration episode added, to take back if it is lost.
    explore_log: ExploreLog,
    interrupted_episodes: u64,
    frames: u64,
    eval_frames: u64,
    explore_episodes: u64,
    round: u32,
}

impl<A: AbstractEnv, L: Learner> MeadAgent<A, L> {
    /// An agent exploring in `explore` and evaluating in `eval` (two Ab-MDPs of the same task),
    /// planning to `goal`. Every random stream derives from `seed`.
    pub fn new(
        explore: A,
        eval: A,
        learner: L,
        config: MeadConfig,
        goal: Goal,
        seed: u64,
    ) -> Result<Self, AgentError> {
        if config.frames_per_round == 0 || config.total_frames == 0 {
            return Err(AgentError::Config(
                "total_frames and frames_per_round must be positive".into(),
            ));
        }
        Ok(Self {
            explorer: Explorer::new(&config.explorer, seed),
            explore: Logged::new(explore),
            eval: Logged::new(eval),
            learner,
            config,
            goal,
            stats: TransitionStats::new(),
            discovered: BTreeSet::new(),
            seed,
            explore_seeds: component_rng(seed, "explore-episodes"),
            eval_seeds: component_rng(seed, "eval-episodes"),
            fallback: component_rng(seed, "eval-fallback"),
            memory: EpisodeMemory::default(),
            explore_live: false,
            explore_log: ExploreLog::default(),
            interrupted_episodes: 0,
            frames: 0,
            eval_frames: 0,
            explore_episodes: 0,
            round: 0,
        })
    }

    /// Exploration frames collected so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Whether the frame budget is spent.
    pub fn finished(&self) -> bool {
        self.frames >= self.config.total_frames
    }

    /// The transition statistics collected so far.
    pub fn stats(&self) -> &TransitionStats {
        &self.stats
    }

    /// The learner (and its current model).
    pub fn learner(&self) -> &L {
        &self.learner
    }

    /// The learner, mutably (e.g. to load a saved model into it).
    pub fn learner_mut(&mut self) -> &mut L {
        &mut self.learner
    }

    /// The exploration Ab-MDP (it names identities and attributes).
    pub fn explore_abmdp(&self) -> &A {
        &self.explore
    }

    /// The evaluation Ab-MDP.
    pub fn eval_abmdp(&self) -> &A {
        &self.eval
    }

    /// The abstract state the evaluation episodes start from, for a fresh seed (used to draw
    /// the learned world graph).
    pub fn sample_start(&mut self) -> Result<AbstractState, AgentError> {
        let mut lost_in_a_row = 0;
        loop {
            let seed = self.eval_seeds.next_u64();
            match self.eval.reset(seed) {
                Ok(state) => return Ok(state.clone()),
                Err(e) => {
                    let e = AgentError::from(e);
                    if !is_interrupted(&e) {
                        return Err(e);
                    }
                    self.interrupted_episodes += 1;
                    lost_in_a_row += 1;
                    check_lost(lost_in_a_row, &e)?;
                }
            }
        }
    }

    /// Plays one evaluation episode from `seed` and returns every abstract step with the plan
    /// behind it (for inspecting what the agent does; the counters are not touched).
    pub fn trace_eval_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError> {
        let mut state = self.eval.reset(seed)?.clone();
        self.memory.clear();
        let mut steps = Vec::new();
        loop {
            let plan = self.plan(&state);
            let mut unplanned = 0;
            let b = self.follow(&state, plan.as_ref(), &mut unplanned)?;
            let out = self.eval.step(&b)?;
            self.memory.record(&state, &b, out.success);
            let done = out.done();
            steps.push(TraceStep {
                state: state.clone(),
                plan: plan.map(|p| (p.behaviours, p.success_prob)),
                behaviour: b,
                outcome: out.clone(),
            });
            state = out.next;
            if done {
                return Ok(steps);
            }
        }
    }

    /// Evaluates the current model without collecting or fitting (round 0 of a fine-tuning
    /// run: the zero-shot point); no counter but the evaluation's moves. Its accuracy is the
    /// model's on the data it holds (ε = 10⁻³).
    pub fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        let started = Instant::now();
        let episodes = self.evaluate()?;
        let fit = FitSummary {
            steps: 0,
            resets: 0,
            accuracy: accuracy(self.learner.model(), &self.stats, DEFAULT_RHO_EPSILON),
        };
        let seconds = RoundSeconds {
            evaluate: started.elapsed().as_secs_f64(),
            ..RoundSeconds::default()
        };
        Ok(self.report(fit, episodes, seconds))
    }

    /// The agent's state, for a checkpoint.
    fn state(&self) -> MeadState {
        MeadState {
            format: STATE_FORMAT.into(),
            version: STATE_VERSION,
            seed: self.seed,
            round: self.round,
            frames: self.frames,
            eval_frames: self.eval_frames,
            explore_episodes: self.explore_episodes,
            interrupted_episodes: self.interrupted_episodes,
            stats: self.stats.clone(),
            discovered: self.discovered.iter().copied().collect(),
            explore_seeds: RngState::of(&self.explore_seeds),
            eval_seeds: RngState::of(&self.eval_seeds),
            fallback: RngState::of(&self.fallback),
            explorer: RngState::of(self.explorer.rng()),
            explore_live: self.explore_live,
            explore_log: self.explore_log.clone(),
            explore_calls: self.explore.calls().to_vec(),
            explore_state: self.explore.state().clone(),
            eval_calls: self.eval.calls().to_vec(),
            eval_state: self.eval.state().clone(),
        }
    }

    /// One round: collect `frames_per_round` frames, refit, evaluate.
    pub fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        self.round += 1;
        let budget = self
            .config
            .frames_per_round
            .min(self.config.total_frames - self.frames.min(self.config.total_frames));
        let started = Instant::now();
        self.collect(budget)?;
        let explored = Instant::now();
        let fit = self.fit()?;
        let fitted = Instant::now();
        let episodes = self.evaluate()?;
        let seconds = RoundSeconds {
            explore: (explored - started).as_secs_f64(),
            fit: (fitted - explored).as_secs_f64(),
            evaluate: fitted.elapsed().as_secs_f64(),
        };
        Ok(self.report(fit, episodes, seconds))
    }

    /// The report of the round now ending.
    fn report(
        &self,
        fit: FitSummary,
        episodes: Vec<EvalEpisode>,
        seconds: RoundSeconds,
    ) -> RoundReport {
        let n = episodes.len().max(1) as f64;
        let metrics = RoundMetrics {
            round: self.round,
            frames: self.frames,
            eval_frames: self.eval_frames,
            eval_success: episodes.iter().filter(|e| e.success).count() as f64 / n,
            eval_return: episodes.iter().map(|e| e.ret).sum::<f64>() / n,
            model_accuracy: fit.accuracy,
            fit_steps: fit.steps,
            fit_resets: fit.resets,
            unique_transitions: self.discovered.len(),
            pairs: self.stats.len(),
            transitions: self.stats.transitions(),
            explore_episodes: self.explore_episodes,
            interrupted_episodes: self.interrupted_episodes,
        };
        RoundReport {
            metrics,
            episodes,
            seconds,
        }
    }

    /// Explores until `budget` more frames are collected (finishing the abstract step that
    /// crosses it).
    ///
    /// An episode the environment loses ([`EnvError::Interrupted`]) is discarded: its
    /// transitions, discoveries and frames are taken back, it is counted in
    /// `interrupted_episodes`, and a new episode starts.
    fn collect(&mut self, budget: u64) -> Result<(), AgentError> {
        let target = self.frames + budget;
        let mut lost_in_a_row = 0;
        while self.frames < target {
            match self.explore_step() {
                Ok(()) => {
                    if !self.explore_live {
                        lost_in_a_row = 0;
                    }
                }
                Err(e) if is_interrupted(&e) => {
                    self.discard_explore_episode();
                    lost_in_a_row += 1;
                    check_lost(lost_in_a_row, &e)?;
                }
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// One abstract step of exploration, starting an episode first if none is live.
    fn explore_step(&mut self) -> Result<(), AgentError> {
        if !self.explore_live {
            let seed = self.explore_seeds.next_u64();
            self.explore_log = ExploreLog::default();
            self.explore_live = true;
            self.explore_episodes += 1;
            self.explore.reset(seed)?;
        }
        let state = self.explore.state().clone();
        let explore = &self.explore;
        self.learner.prepare(&state, &|id| explore.describe(id));
        let candidates = |x: &AbstractState| explore.candidates_of(x);
        let Some(b) = self.explorer.choose(
            self.learner.model(),
            &candidates,
            &self.stats,
            &state,
            explore.expert(),
        ) else {
            return Err(AgentError::NoCandidates(state.to_string()));
        };
        let out = self.explore.step(&b)?;
        self.stats.record_next(&state, &b, &out.next, out.success);
        if out.success {
            // Each item change of the behaviour (keeps of a two-item one are no change).
            for c in b.changes().filter(|c| !c.is_keep()) {
                let triple = (c.item.identity, c.item.attribute, c.to);
                if self.discovered.insert(triple) {
                    self.explore_log.discovered.push(triple);
                }
            }
        }
        self.explore_log
            .transitions
            .push((state, b, out.next.clone(), out.success, out.frames));
        self.frames += u64::from(out.frames);
        if out.done() {
            self.explore_live = false;
        }
        Ok(())
    }

    /// Takes back everything the live exploration episode added.
    fn discard_explore_episode(&mut self) {
        let log = std::mem::take(&mut self.explore_log);
        for (state, b, next, success, frames) in &log.transitions {
            self.stats.forget_next(state, b, next, *success);
            self.frames -= u64::from(*frames);
        }
        for triple in &log.discovered {
            self.discovered.remove(triple);
        }
        self.explore_live = false;
        self.explore_episodes -= 1;
        self.interrupted_episodes += 1;
    }

    fn fit(&mut self) -> Result<FitSummary, AgentError> {
        let explore = &self.explore;
        let seed = self.seed ^ (u64::from(self.round) << 32);
        self.learner
            .fit(&self.stats, &|id| explore.describe(id), seed)
    }

    /// Evaluation: fresh episodes, Dijkstra to the goal after every abstract step. An episode
    /// the environment loses is discarded, counted, and replaced by one from a new seed.
    fn evaluate(&mut self) -> Result<Vec<EvalEpisode>, AgentError> {
        let mut episodes = Vec::with_capacity(self.config.eval_episodes);
        let mut lost_in_a_row = 0;
        while episodes.len() < self.config.eval_episodes {
            let seed = self.eval_seeds.next_u64();
            match self.eval_episode(seed) {
                Ok(ep) => {
                    lost_in_a_row = 0;
                    self.eval_frames += u64::from(ep.frames);
                    episodes.push(ep);
                }
                Err(e) if is_interrupted(&e) => {
                    self.interrupted_episodes += 1;
                    lost_in_a_row += 1;
                    check_lost(lost_in_a_row, &e)?;
                }
                Err(e) => return Err(e),
            }
        }
        Ok(episodes)
    }

    /// One evaluation episode from `seed`.
    fn eval_episode(&mut self, seed: u64) -> Result<EvalEpisode, AgentError> {
        let mut state = self.eval.reset(seed)?.clone();
        self.memory.clear();
        let mut ep = EvalEpisode::new(seed);
        loop {
            let b = self.plan_step(&state, &mut ep.unplanned_steps)?;
            let out = self.eval.step(&b)?;
            self.memory.record(&state, &b, out.success);
            ep.ret += out.reward;
            ep.frames += out.frames;
            ep.abstract_steps += 1;
            state = out.next;
            if out.terminated || out.truncated {
                ep.success = out.reward > 0.5;
                return Ok(ep);
            }
        }
    }

    /// The first behaviour of Dijkstra's best plan to the goal, or a random candidate.
    fn plan_step(
        &mut self,
        state: &AbstractState,
        unplanned: &mut u32,
    ) -> Result<Behaviour, AgentError> {
        let plan = self.plan(state);
        self.follow(state, plan.as_ref(), unplanned)
    }

    /// Dijkstra's best plan from `state` to the goal under the episode-corrected model.
    fn plan(&mut self, state: &AbstractState) -> Option<Plan> {
        let eval = &self.eval;
        self.learner.prepare(state, &|id| eval.describe(id));
        let candidates = |x: &AbstractState| eval.candidates_of(x);
        let model = self
            .memory
            .corrected(self.learner.model(), self.config.episode_memory);
        match self.config.planner {
            PlannerKind::Dijkstra => plan_to_goal(
                &model,
                &candidates,
                state,
                &self.goal,
                &self.config.dijkstra,
            ),
            PlannerKind::Greedy => greedy_to_goal(
                &model,
                &candidates,
                state,
                &self.goal,
                self.config.dijkstra.min_prob,
            ),
        }
    }

    /// The first behaviour of `plan`, or (no plan, counted in `unplanned`) a random candidate.
    fn follow(
        &mut self,
        state: &AbstractState,
        plan: Option<&Plan>,
        unplanned: &mut u32,
    ) -> Result<Behaviour, AgentError> {
        if let Some(&b) = plan.and_then(|p| p.behaviours.first()) {
            return Ok(b);
        }
        *unplanned += 1;
        let all = self.eval.candidates_of(state);
        if all.is_empty() {
            return Err(AgentError::NoCandidates(state.to_string()));
        }
        Ok(all[below(&mut self.fallback, all.len() as u32) as usize])
    }
}

impl<A: AbstractEnv, L: Learner> RoundAgent for MeadAgent<A, L> {
    fn finished(&self) -> bool {
        MeadAgent::finished(self)
    }

    fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        MeadAgent::run_round(self)
    }

    fn trace_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError> {
        self.trace_eval_episode(seed)
    }

    fn eval_abmdp(&self) -> &dyn AbstractEnv {
        &*self.eval
    }

    fn world_model(&self) -> Option<&dyn SuccessModel> {
        Some(self.learner.model())
    }

    fn transition_stats(&self) -> Option<&TransitionStats> {
        Some(&self.stats)
    }

    /// Saves the agent into `dir`: [`STATE_FILE`] (data, counters, random streams and the
    /// environments' call logs) and the fitted model in `dir/model/` (nothing for the count
    /// model).
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        std::fs::create_dir_all(dir)
            .map_err(|e| AgentError::Checkpoint(format!("cannot create {}: {e}", dir.display())))?;
        write_json(&dir.join(STATE_FILE), &self.state())?;
        self.learner.save(&dir.join(MODEL_DIR))
    }

    /// Continues from what [`save`](RoundAgent::save) wrote into `dir`, for an agent built
    /// with the same config, task and seed: the environments are replayed to where they were,
    /// and the next round comes out as the uninterrupted run's.
    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        if self.round > 0 || !self.explore.calls().is_empty() || !self.eval.calls().is_empty() {
            return Err(AgentError::Checkpoint(
                "a checkpoint loads into a freshly built agent only".into(),
            ));
        }
        let state = MeadState::read(dir)?;
        if state.seed != self.seed {
            return Err(AgentError::Checkpoint(format!(
                "{} is of seed {}, this agent's seed is {}",
                dir.display(),
                state.seed,
                self.seed
            )));
        }
        if state.interrupted_episodes > 0 {
            return Err(AgentError::Checkpoint(format!(
                "{} lost {} episodes to the environment, which a replay cannot repeat",
                dir.display(),
                state.interrupted_episodes
            )));
        }
        self.learner.load(&dir.join(MODEL_DIR), &state.stats)?;
        let rng = |r: &RngState| {
            r.restore()
                .map_err(|e| AgentError::Checkpoint(format!("{}: {e}", dir.display())))
        };
        self.explore_seeds = rng(&state.explore_seeds)?;
        self.eval_seeds = rng(&state.eval_seeds)?;
        self.fallback = rng(&state.fallback)?;
        self.explorer.set_rng(rng(&state.explorer)?);
        self.explore
            .replay(&state.explore_calls, &state.explore_state, "exploration")?;
        self.eval
            .replay(&state.eval_calls, &state.eval_state, "evaluation")?;
        self.stats = state.stats;
        self.discovered = state.discovered.into_iter().collect();
        self.explore_live = state.explore_live;
        self.explore_log = state.explore_log;
        self.frames = state.frames;
        self.eval_frames = state.eval_frames;
        self.explore_episodes = state.explore_episodes;
        self.round = state.round;
        Ok(())
    }

    fn resumable(&self) -> bool {
        self.learner.resumable() && self.interrupted_episodes == 0
    }

    /// Starts from the data and the model a checkpoint of another task (or the same) holds:
    /// the transitions and discoveries are kept, the model is loaded (it must have this
    /// agent's shape); counters, random streams and environments stay fresh.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        if self.round > 0 || self.frames > 0 {
            return Err(AgentError::Checkpoint(
                "a pre-trained checkpoint loads into a freshly built agent only".into(),
            ));
        }
        let state = MeadState::read(dir)?;
        self.learner.load(&dir.join(MODEL_DIR), &state.stats)?;
        self.stats = state.stats;
        self.discovered = state.discovered.into_iter().collect();
        Ok(())
    }

    fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        MeadAgent::evaluate_now(self)
    }
}

/// The agent's state file in a checkpoint folder.
pub const STATE_FILE: &str = "agent.json";
/// The format tag of [`STATE_FILE`].
const STATE_FORMAT: &str = "mead-agent/mead";
/// Its version.
const STATE_VERSION: u32 = 1;

/// The contents of [`STATE_FILE`].
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MeadState {
    format: String,
    version: u32,
    seed: u64,
    round: u32,
    frames: u64,
    eval_frames: u64,
    explore_episodes: u64,
    interrupted_episodes: u64,
    stats: TransitionStats,
    discovered: Vec<(Identity, Attribute, Attribute)>,
    explore_seeds: RngState,
    eval_seeds: RngState,
    fallback: RngState,
    explorer: RngState,
    explore_live: bool,
    explore_log: ExploreLog,
    explore_calls: Vec<EnvCall>,
    explore_state: AbstractState,
    eval_calls: Vec<EnvCall>,
    eval_state: AbstractState,
}

impl MeadState {
    /// The state file of the checkpoint folder `dir`, its format tag and version checked.
    fn read(dir: &Path) -> Result<Self, AgentError> {
        let path = dir.join(STATE_FILE);
        let state: Self = read_json(&path)?;
        if state.format != STATE_FORMAT || state.version != STATE_VERSION {
            return Err(AgentError::Checkpoint(format!(
                "{} holds {:?} version {}; this build reads {STATE_FORMAT:?} version {STATE_VERSION}",
                path.display(),
                state.format,
                state.version
            )));
        }
        Ok(state)
    }
}

/// What the live exploration episode added to the agent's data.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExploreLog {
    /// (X, b, X′, success, frames) of every abstract step.
    transitions: Vec<(AbstractState, Behaviour, AbstractState, bool, u32)>,
    /// Valid transitions this episode discovered first.
    discovered: Vec<(Identity, Attribute, Attribute)>,
}

/// Whether the environment lost the episode (and is usable after a reset).
fn is_interrupted(e: &AgentError) -> bool {
    e.is_interrupted()
}

/// Gives up once [`MAX_CONSECUTIVE_INTERRUPTIONS`] episodes in a row were lost.
fn check_lost(lost_in_a_row: u32, last: &AgentError) -> Result<(), AgentError> {
    if lost_in_a_row >= MAX_CONSECUTIVE_INTERRUPTIONS {
        return Err(AgentError::Interrupted {
            episodes: lost_in_a_row,
            last: last.to_string(),
        });
    }
    Ok(())
}
