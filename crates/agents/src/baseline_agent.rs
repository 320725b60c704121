//! [`BaselineAgent`]: a learning baseline (PPO, Dreamer) on the Ab-MDP, run in MEAD's rounds:
//! train on the training copies for `frames_per_round` primitive steps (a round ends on the
//! learner's step that crosses its budget), then play `eval_episodes` fresh episodes on a
//! separate evaluation Ab-MDP, and report the same [`RoundReport`] as MEAD.
//!
//! A learner plugs in through [`BaselineLearner`]: how it starts, takes one training step,
//! acts in an evaluation episode, and saves, loads and transfers its weights.

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use mead_abstraction::embedding::IdentityEmbedder;
use mead_abstraction::rng::{ComponentRng, component_rng};
use mead_abstraction::{AbMdpError, AbstractEnv};
use mead_low_level::{LearningEnv, SyncVecEnv};
use rand_chacha::rand_core::Rng as _;

use crate::{
    AbMdpLearningEnv, AgentError, AgentsConfig, EvalEpisode, ExplorationCounts, RoundAgent,
    RoundMetrics, RoundReport, RoundSeconds, TraceStep, TrainingReward,
};

/// The training copies of a baseline, stepped together.
pub type TrainingCopies<A> = SyncVecEnv<AbMdpLearningEnv<A>>;

/// A learning baseline's rounds and training reward.
#[derive(Clone, Copy, Debug)]
pub struct Schedule {
    /// Training frames in all (the x-axis of the paper's plots).
    pub total_frames: u64,
    /// Training frames between two evaluations.
    pub frames_per_round: u64,
    /// Evaluation episodes per round.
    pub eval_episodes: usize,
    /// Evaluate with the most probable action (true) or by sampling the policy.
    pub eval_greedy: bool,
    /// The training reward: the environment's, or the count-based exploration reward alone.
    pub reward: TrainingReward,
    /// ε of the count-based reward.
    pub count_epsilon: f64,
}

impl Schedule {
    /// The schedule `config` gives (`[agent]`'s frames, episodes and reward, `[mcts]
    /// epsilon` for the count reward), evaluating greedily if `eval_greedy`.
    pub fn of(config: &AgentsConfig, eval_greedy: bool) -> Self {
        let agent = &config.agent;
        Self {
            total_frames: agent.total_frames,
            frames_per_round: agent.frames_per_round,
            eval_episodes: agent.eval_episodes,
            eval_greedy,
            reward: agent.reward,
            count_epsilon: config.mcts.epsilon,
        }
    }
}

/// A learner a [`BaselineAgent`] trains on the Ab-MDP and evaluates with.
pub trait BaselineLearner: Sized {
    /// Where training stands between rounds (PPO's rollout, Dreamer's replay).
    type Session;
    /// What an evaluation episode keeps from step to step (Dreamer's filter).
    type Episode;
    /// The folder of a run's checkpoint that holds the learner.
    const DIR: &'static str;
    /// The prefix of the evaluation's random streams.
    const STREAMS: &'static str;

    /// Starts training on `train` (resetting its copies).
    fn start<A: AbstractEnv>(
        &self,
        train: &mut TrainingCopies<A>,
    ) -> Result<Self::Session, AgentError>;

    /// One training step on `train` (a PPO update, a Dreamer policy step with the training
    /// its train ratio asks); returns the gradient steps taken.
    fn train_step<A: AbstractEnv>(
        &mut self,
        train: &mut TrainingCopies<A>,
        session: &mut Self::Session,
    ) -> Result<u64, AgentError>;

    /// A fresh evaluation episode's state.
    fn episode(&self) -> Self::Episode;

    /// The action on `step` = (observation, mask, whether it is the episode's first): the
    /// most probable with `greedy`, else a sample drawn from `rng`.
    fn act(
        &self,
        episode: &mut Self::Episode,
        step: (&[f32], &[bool], bool),
        greedy: bool,
        rng: &mut ComponentRng,
    ) -> Result<usize, AgentError>;

    /// Saves the learner into the folder `dir`.
    fn save(&self, dir: &Path) -> Result<(), AgentError>;

    /// Replaces the learner with the one saved in `dir`.
    fn load(&mut self, dir: &Path) -> Result<(), AgentError>;

    /// Takes what transfers from the learner saved in `dir` (a pre-training run's).
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError>;
}

/// A learning baseline on the Ab-MDP, trained on its copies and evaluated on a separate one.
pub struct BaselineAgent<L: BaselineLearner, A> {
    learner: L,
    train: TrainingCopies<A>,
    session: L::Session,
    eval: AbMdpLearningEnv<A>,
    schedule: Schedule,
    eval_seeds: ComponentRng,
    eval_actions: ComponentRng,
    eval_frames: u64,
    round: u32,
}

impl<L: BaselineLearner, A: AbstractEnv> BaselineAgent<L, A> {
    /// An agent training on `train` (one Ab-MDP per copy, at least one) and evaluating on
    /// `eval`, their states as `slots` item slots (`.1` names the setting), identities
    /// embedded with `embedder`; `make` builds the learner from the observation width and the
    /// number of actions. The copies' random streams derive from `seed`.
    pub fn build(
        (train, eval): (Vec<A>, A),
        embedder: Arc<dyn IdentityEmbedder>,
        slots: (usize, &'static str),
        schedule: Schedule,
        seed: u64,
        make: impl FnOnce(usize, usize) -> Result<L, AgentError>,
    ) -> Result<Self, AgentError> {
        if schedule.frames_per_round == 0 || schedule.total_frames == 0 {
            return Err(AgentError::Config(
                "total_frames and frames_per_round must be positive".into(),
            ));
        }
        if train.is_empty() {
            return Err(AgentError::Config(
                "a baseline needs at least one training environment".into(),
            ));
        }
        let (reward, epsilon) = (schedule.reward, schedule.count_epsilon);
        let envs = training_copies(train, &embedder, slots, reward, epsilon)?;
        let eval = AbMdpLearningEnv::new(eval, embedder, slots.0, slots.1)?;
        let mut train = SyncVecEnv::new(envs, seed);
        let learner = make(eval.obs_dim(), eval.num_actions())?;
        let session = learner.start(&mut train)?;
        Ok(Self {
            learner,
            train,
            session,
            eval,
            schedule,
            eval_seeds: component_rng(seed, &format!("{}/eval-episodes", L::STREAMS)),
            eval_actions: component_rng(seed, &format!("{}/eval-actions", L::STREAMS)),
            eval_frames: 0,
            round: 0,
        })
    }

    /// Training frames so far (all copies).
    pub fn frames(&self) -> u64 {
        self.train.envs().iter().map(AbMdpLearningEnv::frames).sum()
    }

    /// The learner.
    pub fn learner(&self) -> &L {
        &self.learner
    }

    /// The evaluation environment (its object map names identities and attributes).
    pub fn eval_env(&self) -> &AbMdpLearningEnv<A> {
        &self.eval
    }

    /// One evaluation episode from `seed`, every abstract step recorded into `trace` if
    /// given.
    fn eval_episode(
        &mut self,
        seed: u64,
        trace: Option<&mut Vec<TraceStep>>,
    ) -> Result<EvalEpisode, AgentError> {
        let (learner, rng) = (&self.learner, &mut self.eval_actions);
        let greedy = self.schedule.eval_greedy;
        let mut episode = learner.episode();
        play_episode(&mut self.eval, seed, trace, |obs, mask, first| {
            learner.act(&mut episode, (obs, mask, first), greedy, rng)
        })
    }

    /// The evaluation episodes of a round.
    fn evaluate(&mut self) -> Result<Vec<EvalEpisode>, AgentError> {
        let mut episodes = Vec::with_capacity(self.schedule.eval_episodes);
        for _ in 0..self.schedule.eval_episodes {
            let seed = self.eval_seeds.next_u64();
            let ep = self.eval_episode(seed, None)?;
            self.eval_frames += u64::from(ep.frames);
            episodes.push(ep);
        }
        Ok(episodes)
    }

    /// The report of round `round`: `fit_steps` gradient steps, training from `started` to
    /// `trained`, then `episodes`.
    fn report(
        &self,
        round: u32,
        fit_steps: u64,
        episodes: Vec<EvalEpisode>,
        span: (Instant, Instant),
    ) -> RoundReport {
        let envs = self.train.envs();
        learning_report(round, envs, self.eval_frames, fit_steps, episodes, span)
    }
}

impl<L: BaselineLearner, A: AbstractEnv> RoundAgent for BaselineAgent<L, A> {
    fn finished(&self) -> bool {
        self.frames() >= self.schedule.total_frames
    }

    /// One round: training steps until `frames_per_round` more frames (or the total) are
    /// trained on, then `eval_episodes` evaluation episodes.
    ///
    /// The metrics MEAD has and a baseline has not are zero: `model_accuracy`, `fit_resets`
    /// and `pairs`; `fit_steps` counts the round's gradient steps, `unique_transitions` the
    /// (identity, attribute, new attribute) triples seen to succeed in training,
    /// `transitions` the training abstract steps and `explore_episodes` the training episodes
    /// started. A lost episode is not recovered: `interrupted_episodes` stays 0 and an
    /// interruption ends the run.
    fn run_round(&mut self) -> Result<RoundReport, AgentError> {
        self.round += 1;
        let s = &self.schedule;
        let target = (self.frames() + s.frames_per_round).min(s.total_frames);
        let mut fit_steps = 0;
        let started = Instant::now();
        while self.frames() < target {
            fit_steps += self
                .learner
                .train_step(&mut self.train, &mut self.session)?;
        }
        let trained = Instant::now();
        let episodes = self.evaluate()?;
        Ok(self.report(self.round, fit_steps, episodes, (started, trained)))
    }

    fn trace_episode(&mut self, seed: u64) -> Result<Vec<TraceStep>, AgentError> {
        let mut steps = Vec::new();
        self.eval_episode(seed, Some(&mut steps))?;
        Ok(steps)
    }

    fn eval_abmdp(&self) -> &dyn AbstractEnv {
        self.eval.abmdp()
    }

    /// Saves the learner into `dir/<its folder>/`.
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        self.learner.save(&dir.join(L::DIR))
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        self.learner.load(&dir.join(L::DIR))
    }

    /// Starts from what a pre-training run's checkpoint carries over (see each learner's
    /// `transfer`); only a freshly built agent takes one.
    fn transfer(&mut self, dir: &Path) -> Result<(), AgentError> {
        if self.round > 0 {
            return Err(AgentError::Checkpoint(
                "a pre-trained checkpoint loads into a freshly built agent only".into(),
            ));
        }
        self.learner.transfer(&dir.join(L::DIR))
    }

    fn evaluate_now(&mut self) -> Result<RoundReport, AgentError> {
        let started = Instant::now();
        let episodes = self.evaluate()?;
        Ok(self.report(0, 0, episodes, (started, started)))
    }
}

/// The training copies of a baseline: `train` wrapped for `slots` item slots (`slots_key`
/// names the setting), every copy rewarded as `reward` asks (the count reward's counts shared
/// by all, with ε = `epsilon`).
fn training_copies<A: AbstractEnv>(
    train: Vec<A>,
    embedder: &Arc<dyn IdentityEmbedder>,
    (slots, slots_key): (usize, &'static str),
    reward: TrainingReward,
    epsilon: f64,
) -> Result<Vec<AbMdpLearningEnv<A>>, AgentError> {
    let counts = Arc::new(Mutex::new(ExplorationCounts::new(epsilon)));
    train
        .into_iter()
        .map(|abmdp| {
            let env = AbMdpLearningEnv::new(abmdp, embedder.clone(), slots, slots_key)?;
            Ok(match reward {
                TrainingReward::Extrinsic => env,
                TrainingReward::Count => env.with_count_reward(counts.clone()),
            })
        })
        .collect()
}

/// Plays one evaluation episode of `env` from `seed`, each action from `choose(obs, mask,
/// first)` (`first` on the episode's first observation), every abstract step recorded into
/// `trace` if given. Success is the environment paying its reward at the end, as MEAD's
/// evaluation counts it.
fn play_episode<A: AbstractEnv>(
    env: &mut AbMdpLearningEnv<A>,
    seed: u64,
    mut trace: Option<&mut Vec<TraceStep>>,
    mut choose: impl FnMut(&[f32], &[bool], bool) -> Result<usize, AgentError>,
) -> Result<EvalEpisode, AgentError> {
    let (mut obs, mut mask) = (vec![0.0; env.obs_dim()], vec![false; env.num_actions()]);
    env.reset(seed, &mut obs, &mut mask)
        .map_err(AbMdpError::from)?;
    let mut ep = EvalEpisode::new(seed);
    loop {
        let action = choose(&obs, &mask, ep.abstract_steps == 0)?;
        let state = env.abmdp().state().clone();
        let behaviour = env.behaviour(action);
        env.step(action, &mut obs, &mut mask)
            .map_err(AbMdpError::from)?;
        let out = env.last_step().expect("a step was taken");
        if let (Some(trace), Some(behaviour)) = (trace.as_deref_mut(), behaviour) {
            trace.push(TraceStep {
                state,
                plan: None,
                behaviour,
                outcome: out.clone(),
            });
        }
        ep.ret += out.reward;
        ep.frames += out.frames;
        ep.abstract_steps += 1;
        if out.done() {
            ep.success = out.reward > 0.5;
            return Ok(ep);
        }
    }
}

/// The report of a learning baseline's round `round`: trained on `train` (`fit_steps`
/// gradient steps, from `started` to `trained`), evaluated in `episodes` (`eval_frames` in
/// all so far). The metrics a model-free learner lacks are zero: `model_accuracy`,
/// `fit_resets`, `pairs`; `unique_transitions` counts the (identity, attribute, new
/// attribute) triples seen to succeed in training. Collection and gradient steps
/// interleave, so the whole training counts as fitting.
fn learning_report<A: AbstractEnv>(
    round: u32,
    train: &[AbMdpLearningEnv<A>],
    eval_frames: u64,
    fit_steps: u64,
    episodes: Vec<EvalEpisode>,
    (started, trained): (Instant, Instant),
) -> RoundReport {
    let n = episodes.len().max(1) as f64;
    let discovered: BTreeSet<_> = train.iter().flat_map(|e| e.discovered().iter()).collect();
    let metrics = RoundMetrics {
        round,
        frames: train.iter().map(AbMdpLearningEnv::frames).sum(),
        eval_frames,
        eval_success: episodes.iter().filter(|e| e.success).count() as f64 / n,
        eval_return: episodes.iter().map(|e| e.ret).sum::<f64>() / n,
        model_accuracy: 0.0,
        fit_steps,
        fit_resets: 0,
        unique_transitions: discovered.len(),
        pairs: 0,
        transitions: train.iter().map(AbMdpLearningEnv::transitions).sum(),
        explore_episodes: train.iter().map(AbMdpLearningEnv::episodes).sum(),
        interrupted_episodes: 0,
    };
    let seconds = RoundSeconds {
        explore: 0.0,
        fit: (trained - started).as_secs_f64(),
        evaluate: trained.elapsed().as_secs_f64(),
    };
    RoundReport {
        metrics,
        episodes,
        seconds,
    }
}
