//! A learned object map before the agent starts (paper §4.4): loaded from the folder an
//! earlier run saved it in, or trained on labelled random-policy transitions of the task
//! (or of `map.data_task`) into the run folder, with its loss curve and its accuracy.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use mead_abstraction::rng::fnv1a64;
use mead_envs::{MapSource, TaskSpec};
use mead_low_level::map_learning::{MAP_FILE, MapAccuracy};
use mead_low_level::{LearnedObjectMap, collect_map_data};
use serde::{Deserialize, Serialize};

use crate::ExperimentError;
use crate::config::ExperimentConfig;
use crate::folder::RunFolder;

/// The folder of a run that holds its trained object map.
pub const OBJECT_MAP_DIR: &str = "object_map";
/// The map's training curve: one row per Adam step.
pub const MAP_CURVE_FILE: &str = "map_learning.csv";
/// The map's accuracy on its training samples and on held-out ones, JSON.
pub const MAP_ACCURACY_FILE: &str = "map_accuracy.json";

/// The contents of [`MAP_ACCURACY_FILE`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapReport {
    /// The task whose transitions trained the map.
    pub data_task: String,
    /// Samples trained on.
    pub train_samples: usize,
    /// Accuracy on them.
    pub train: MapAccuracy,
    /// Accuracy on the held-out samples.
    pub test: MapAccuracy,
    /// Seconds collecting and training.
    pub seconds: f64,
}

/// The learned map of a run, as the task builder takes it: the one `map.path` names, else
/// the run folder's own if an earlier run of it trained one (training is deterministic, so
/// it is the one this run would train), else one trained now and written into the folder.
pub fn learned_map(
    config: &ExperimentConfig,
    spec: &TaskSpec,
    seed: u64,
    folder: &RunFolder,
    progress: bool,
) -> Result<MapSource, ExperimentError> {
    let m = &config.map;
    let source = |map: LearnedObjectMap| MapSource::Learned(Arc::new(map));
    if let Some(path) = &m.path {
        return Ok(source(LearnedObjectMap::load(path)?.0));
    }
    let dir = folder.dir().join(OBJECT_MAP_DIR);
    if dir.join(MAP_FILE).exists() && folder.dir().join(MAP_ACCURACY_FILE).exists() {
        return Ok(source(LearnedObjectMap::load(&dir)?.0));
    }
    let data_spec = match &m.data_task {
        Some(id) => mead_envs::lookup(id)?,
        None => spec.clone(),
    };
    let started = Instant::now();
    let stream = |what: &str| fnv1a64(format!("map/{what}/{seed}").as_bytes());
    let k = config.agents.agent.k;
    let mut env = data_spec.map_learning(m.policy, k, stream("behaviours"))?;
    let (shape, actions, attributes) = (env.shape(), env.num_actions(), env.attributes().len());
    let train =
        collect_map_data(env.as_mut(), m.transitions, stream("train"))?.head(m.train_samples());
    let test = collect_map_data(env.as_mut(), m.test_transitions, stream("test"))?;
    let (map, curve) = LearnedObjectMap::train(
        m,
        &train,
        shape,
        actions,
        attributes,
        stream("fit"),
        |row| {
            if progress && (row.step % 50 == 0 || row.step == m.steps) {
                eprintln!(
                    "[{} seed {seed}] map learning: step {}/{} loss {:.4}, {:.0} s",
                    config.name,
                    row.step,
                    m.steps,
                    row.loss,
                    started.elapsed().as_secs_f64()
                );
            }
        },
    )?;
    let report = MapReport {
        data_task: data_spec.id.clone(),
        train_samples: train.samples.len(),
        train: map.accuracy(&train),
        test: map.accuracy(&test),
        seconds: started.elapsed().as_secs_f64(),
    };
    if progress {
        eprintln!(
            "[{} seed {seed}] map learned: held-out identity {:.3}, attribute {:.3}, exact state {:.3}",
            config.name, report.test.identity, report.test.attribute, report.test.exact
        );
    }
    map.save(&dir, &data_spec.id)?;
    let mut csv = String::from("step,loss\n");
    for row in &curve {
        let _ = writeln!(csv, "{},{:.6}", row.step, row.loss);
    }
    folder.write(MAP_CURVE_FILE, &csv)?;
    // The accuracy last: with it written, the map is complete and a resume loads it.
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises");
    folder.write(MAP_ACCURACY_FILE, &json)?;
    Ok(source(map))
}

#[cfg(test)]
mod tests {
    use mead_abstraction::{DataPolicy, MapPredictor};
    use mead_envs::{TaskOptions, lookup};
    use mead_low_level::MapConfig;
    use mead_low_level::map_learning::{MAP_WEIGHTS_FILE, MapData};

    use super::*;

    fn data(task: &str, samples: usize, seed: u64) -> MapData {
        let mut env = lookup(task)
            .unwrap()
            .map_learning(DataPolicy::RandomBehaviours, 8, 3)
            .unwrap();
        collect_map_data(env.as_mut(), samples, seed).unwrap()
    }

    fn small(steps: usize) -> MapConfig {
        MapConfig {
            steps,
            batch_size: 512,
            learning_rate: 1e-3,
            ..MapConfig::default()
        }
    }

    fn train(config: &MapConfig, data: &MapData) -> LearnedObjectMap {
        let env = lookup("minihack/freeze-horn")
            .unwrap()
            .map_learning(DataPolicy::RandomBehaviours, 8, 3)
            .unwrap();
        let (shape, actions, attributes) = (env.shape(), env.num_actions(), env.attributes().len());
        LearnedObjectMap::train(config, data, shape, actions, attributes, 7, |_| {})
            .unwrap()
            .0
    }

    #[test]
    fn a_learned_map_reads_freeze_horn_states_of_episodes_it_never_saw() {
        let train_data = data("minihack/freeze-horn", 6000, 1);
        let test_data = data("minihack/freeze-horn", 1000, 2);
        // Smaller batches at a higher rate than the runs' defaults: a third of the samples
        // seen of the 600 steps of 512 this test trained with before, at a higher held-out
        // accuracy (on training seeds 7 to 11: exact 0.962-0.979, the horn stood on read in
        // 7 to 24 of the 38 samples).
        let config = MapConfig {
            steps: 400,
            batch_size: 256,
            learning_rate: 2e-3,
            ..MapConfig::default()
        };
        let map = train(&config, &train_data);
        let acc = map.accuracy(&test_data);
        // The majority state alone (the horn on the floor, the starting inventory) is about
        // 0.7 of the samples, and the five starting items are 95% of the carried ones: the
        // horn must be read in the inventory once picked up, and under the hero when stood
        // on (it is then on no glyph; 38 of the held-out samples; a map without the glyph
        // presence flags reads none of them).
        let [held, held_right] = acc.per_attribute[2];
        let [stood, stood_right] = acc.per_attribute[1];
        assert!(
            acc.exact > 0.95
                && held_right as f64 > 0.99 * held as f64
                && stood_right as f64 > 0.1 * stood as f64,
            "held-out accuracy {acc:?}"
        );
    }

    #[test]
    fn the_same_seed_trains_the_same_map_and_a_saved_map_loads_to_the_same_predictions() {
        let train_data = data("minihack/freeze-horn", 1500, 1);
        let test_data = data("minihack/freeze-horn", 300, 2);
        let map = train(&small(4), &train_data);
        let again = train(&small(4), &train_data);
        assert_eq!(map.accuracy(&test_data), again.accuracy(&test_data));
        let dir = std::env::temp_dir().join(format!("mead-map-{}", std::process::id()));
        map.save(&dir, "minihack/freeze-horn").unwrap();
        let (loaded, task) = LearnedObjectMap::load(&dir).unwrap();
        assert_eq!(task, "minihack/freeze-horn");
        assert_eq!(loaded.accuracy(&test_data), map.accuracy(&test_data));
        let s = &test_data.samples[5];
        assert_eq!(
            loaded.predict(&test_data.obs[s.before], s.action, &test_data.obs[s.after]),
            map.predict(&test_data.obs[s.before], s.action, &test_data.obs[s.after])
        );

        // On a task of another room size, the builder refuses it, naming both shapes.
        let options = TaskOptions::new(0, 8).with_map(MapSource::Learned(Arc::new(loaded)));
        let err = lookup("minihack/levitate-boots")
            .unwrap()
            .build(&options)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("rows: 10") && err.contains("rows: 7"), "{err}");
        // Crafting has no map input.
        let err = lookup("crafting/2-steps")
            .unwrap()
            .build(&options)
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains("no learned object map"), "{err}");
        // On its own task it builds, and the Ab-MDP reads its states.
        let mut abmdp = lookup("minihack/freeze-horn")
            .unwrap()
            .build(&options)
            .unwrap();
        assert!(!abmdp.reset(3).unwrap().is_empty());

        // Corrupt files are refused, naming the file.
        let weights = dir.join(MAP_WEIGHTS_FILE);
        std::fs::write(&weights, b"not burnpack").unwrap();
        let err = LearnedObjectMap::load(&dir).unwrap_err().to_string();
        assert!(err.contains(MAP_WEIGHTS_FILE), "{err}");
        let description = dir.join(MAP_FILE);
        let text = std::fs::read_to_string(&description).unwrap();
        std::fs::write(
            &description,
            text.replace("\"version\": 1", "\"version\": 9"),
        )
        .unwrap();
        let err = LearnedObjectMap::load(&dir).unwrap_err().to_string();
        assert!(err.contains(MAP_FILE) && err.contains("version 9"), "{err}");
        std::fs::write(&description, "{").unwrap();
        assert!(LearnedObjectMap::load(&dir).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_learned_map_never_reads_the_hand_crafted_one() {
        // The map's states come from the network alone: a map that always predicts the
        // empty state gives empty states whatever the observations.
        struct Nothing(mead_abstraction::MapInputShape);
        impl MapPredictor for Nothing {
            fn shape(&self) -> mead_abstraction::MapInputShape {
                self.0
            }
            fn num_actions(&self) -> usize {
                11
            }
            fn predict(
                &self,
                _: &mead_abstraction::EncodedObs,
                _: Option<usize>,
                _: &mead_abstraction::EncodedObs,
            ) -> mead_abstraction::AbstractState {
                mead_abstraction::AbstractState::default()
            }
        }
        let spec = lookup("minihack/freeze-horn").unwrap();
        let shape = spec
            .map_learning(DataPolicy::RandomBehaviours, 8, 3)
            .unwrap()
            .shape();
        let options = TaskOptions::new(0, 8).with_map(MapSource::Learned(Arc::new(Nothing(shape))));
        let mut abmdp = spec.build(&options).unwrap();
        assert!(abmdp.reset(3).unwrap().is_empty());
    }

    #[test]
    fn a_run_trains_its_map_into_its_folder_and_another_run_loads_it_by_path() {
        use crate::{Existing, RunOptions, run_seed};
        let out = std::env::temp_dir().join(format!("mead-map-run-{}", std::process::id()));
        let base = "name = \"lm\"\ntask = \"minihack/freeze-horn\"\nseeds = [0]\n";
        let sets = |extra: &[&str]| -> Vec<String> {
            [
                "map.kind=\"learned\"",
                "map.transitions=1500",
                "map.test_transitions=300",
                "map.steps=3",
                "map.batch_size=256",
                "agent.total_frames=500",
                "agent.frames_per_round=500",
                "agent.eval_episodes=2",
                "model.max_steps=20",
                "model.min_steps=20",
            ]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
        };
        let opts = RunOptions {
            progress: false,
            existing: Existing::Refuse,
            ..RunOptions::new(&out)
        };
        let first = ExperimentConfig::from_str_with(base, "lm.toml", &sets(&[])).unwrap();
        run_seed(&first, 0, &opts).unwrap();
        let dir = out.join("lm/0");
        let report: MapReport =
            serde_json::from_str(&std::fs::read_to_string(dir.join(MAP_ACCURACY_FILE)).unwrap())
                .unwrap();
        assert_eq!((report.train_samples, report.test.samples), (1500, 300));
        assert_eq!(report.data_task, "minihack/freeze-horn");
        let path = format!("map.path=\"{}\"", dir.join(OBJECT_MAP_DIR).display());
        let second = ExperimentConfig::from_str_with(
            &base.replace("\"lm\"", "\"lm2\""),
            "lm2.toml",
            &sets(&[&path]),
        )
        .unwrap();
        run_seed(&second, 0, &opts).unwrap();
        assert!(
            !out.join("lm2/0").join(MAP_ACCURACY_FILE).exists(),
            "loaded, not trained"
        );
        // A path without a saved map is refused before anything runs.
        let missing = format!("map.path=\"{}\"", out.join("nothing").display());
        let err = ExperimentConfig::from_str_with(base, "lm3.toml", &sets(&[&missing]))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("map.path") && err.contains("no saved object map"),
            "{err}"
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
}
