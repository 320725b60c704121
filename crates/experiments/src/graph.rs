//! The learned world graph of a run: drawn from the first states of a few fresh evaluation
//! episodes, written as Graphviz DOT, and as SVG when Graphviz's `dot` is on the PATH.

use std::io::Write as _;
use std::process::{Command, Stdio};

use mead_abstraction::AbstractState;
use mead_abstraction::rng::component_rng;
use mead_agents::RoundAgent;
use mead_planners::extract_world_graph_from;
use rand_chacha::rand_core::Rng as _;

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::folder::{GRAPH_FILE, GRAPH_SVG_FILE, RunFolder};

/// Writes the world graph of an agent with a world model (nothing for a model-free one).
///
/// The graph starts from the first two abstract states of `output.graph_episodes` fresh
/// evaluation episodes (seeds from the run seed's `"world-graph"` stream): in MiniHack the
/// very first state lacks the staircase the hero stands on, which the first step of every
/// episode reveals, so only the second shows the room as the rest of the episode does. An
/// episode the environment loses is skipped.
pub(crate) fn write_world_graph(
    config: &ExperimentConfig,
    seed: u64,
    folder: &RunFolder,
    agent: &mut dyn RoundAgent,
) -> Result<(), ExperimentError> {
    if agent.world_model().is_none() {
        return Ok(());
    }
    let mut seeds = component_rng(seed, "world-graph");
    let mut starts: Vec<AbstractState> = Vec::new();
    for _ in 0..config.output.graph_episodes {
        match agent.trace_episode(seeds.next_u64()) {
            Ok(steps) => starts.extend(steps.into_iter().take(2).map(|s| s.state)),
            Err(e) if e.is_interrupted() => continue,
            Err(e) => return Err(e.into()),
        }
    }
    let (Some(model), false) = (agent.world_model(), starts.is_empty()) else {
        return Ok(());
    };
    let abmdp = agent.eval_abmdp();
    let candidates = |x: &AbstractState| abmdp.candidates_of(x);
    let graph = extract_world_graph_from(
        &model,
        &candidates,
        &starts,
        config.output.graph_threshold,
        config.output.graph_max_nodes,
    );
    let dot = graph.to_dot(|id| abmdp.describe(id), abmdp.attributes());
    folder.write(GRAPH_FILE, &dot)?;
    if let Some(svg) = graphviz_svg(&dot) {
        folder.write(GRAPH_SVG_FILE, &svg)?;
    }
    Ok(())
}

/// `dot`'s SVG rendering of a graph, when Graphviz is installed and succeeds.
fn graphviz_svg(dot: &str) -> Option<String> {
    let mut child = Command::new("dot")
        .arg("-Tsvg")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    child.stdin.take()?.write_all(dot.as_bytes()).ok()?;
    let out = child.wait_with_output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8(out.stdout).ok())
        .flatten()
}
