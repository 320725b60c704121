//! A profiling harness for the attention model's optimizer step: the paper's model
//! (`AttentionConfig::default()`) on synthetic data of Freeze-Wand's shape (32 identities × 6
//! attributes = 192 vocabulary rows, states of up to 10 items), then `--steps` optimizer steps
//! timed alone. Small enough to run under `valgrind --tool=callgrind`.
//!
//! `cargo run --release -p mead-world-model --example step_profile -- [--pairs N]
//! [--steps N] [--identities N] [--slots N] [--trainable]`

use std::sync::Arc;
use std::time::Instant;

use mead_abstraction::rng::{below, component_rng};
use mead_abstraction::{
    AbstractState, Attribute, Behaviour, HashedTextEmbedder, Identity, Item, TransitionStats,
};
use mead_world_model::{
    AttentionConfig, AttentionModel, BackendKind, IdentityEmbeddingKind, gemm_seconds,
};

/// The allocator of the `mead` command line (xtask), whose costs the step pays there.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Freeze-Wand's attribute count.
const ATTRIBUTES: u32 = 6;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut pairs, mut steps, mut identities, mut slots, mut trainable) =
        (2048usize, 50usize, 32u32, 10u32, false);
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || -> Result<usize, Box<dyn std::error::Error>> {
            Ok(args.next().ok_or("a number is missing")?.parse()?)
        };
        match flag.as_str() {
            "--pairs" => pairs = value()?,
            "--steps" => steps = value()?,
            "--identities" => identities = value()? as u32,
            "--slots" => slots = value()? as u32,
            "--trainable" => trainable = true,
            other => return Err(format!("unknown option {other:?}").into()),
        }
    }
    let mut rng = component_rng(1, "step-profile");
    let mut stats = TransitionStats::new();
    let pick = |rng: &mut _| {
        Item::new(
            Identity(below(rng, identities)),
            Attribute(below(rng, ATTRIBUTES) as u8),
        )
    };
    // Every identity once, so the vocabulary has all its rows.
    let all = AbstractState::new((0..identities).map(|i| Item::new(Identity(i), Attribute(0))));
    let first = Behaviour::new(all.items()[0], Attribute(1));
    stats.record(
        &AbstractState::new(all.items().iter().copied().take(10)),
        &first,
        true,
    );
    for i in 0..identities {
        let x = AbstractState::new([Item::new(Identity(i), Attribute(0))]);
        stats.record(&x, &Behaviour::new(x.items()[0], Attribute(2)), i % 2 == 0);
    }
    while stats.len() < pairs {
        let len = 1 + below(&mut rng, slots);
        let x = AbstractState::new((0..len).map(|_| pick(&mut rng)));
        let b = Behaviour::new(x.items()[0], Attribute(below(&mut rng, ATTRIBUTES) as u8));
        let success = below(&mut rng, 2) == 0;
        stats.record(&x, &b, success);
    }
    let config = AttentionConfig {
        identity_embedding: if trainable {
            IdentityEmbeddingKind::TrainableRandom
        } else {
            IdentityEmbeddingKind::FrozenText
        },
        ..AttentionConfig::default()
    };
    let embedder = Arc::new(HashedTextEmbedder::new(config.identity_dim));
    let mut model = AttentionModel::new(config, ATTRIBUTES as usize, embedder)?;
    let describe = |id: Identity| format!("object {}", id.0);
    // Warm-up: the allocator and the optimizer state.
    model.train_steps(&stats, &describe, 3, 0)?;
    let t = Instant::now();
    let report = model.train_steps(&stats, &describe, steps, 0)?;
    let seconds = t.elapsed().as_secs_f64();
    let step = seconds / steps as f64;
    let shape = model.step_shape(&stats);
    let flops = shape.flops();
    let gemms = shape.gemms();
    let ceiling = gemm_seconds(&gemms, 50, BackendKind::Flex);
    println!(
        "{} steps, {} pairs, vocabulary {} rows: {:.3} ms/step (loss {:.4}); {:.1} MFLOP/step \
         ({:.1} in matrix products) = {:.1} GFLOP/s; the same products alone {:.3} ms = {:.1} \
         GFLOP/s, {:.0}% of it",
        report.steps,
        report.pairs,
        report.vocabulary,
        step * 1e3,
        report.loss,
        flops.total() / 1e6,
        flops.gemm / 1e6,
        flops.total() / step / 1e9,
        ceiling * 1e3,
        flops.gemm / ceiling / 1e9,
        100.0 * ceiling / step
    );
    Ok(())
}
