//! Batch experiments (SPEC §6): many agents per condition, each driven through the session
//! engine by a simulated trainer, in parallel and deterministic under one seed.

mod condition;
pub mod grid;
pub mod output;
pub mod pool;
pub mod profile;
pub mod report;
mod trainer;

pub use condition::{parse_conditions, Condition, ConditionError, DEFAULT_CONDITIONS, PRESETS};
pub use pool::Pools;
pub use trainer::{
    AdviceRate, NoisyTrainer, OracleTrainer, RecognitionPool, RecordedTrainer, Trainer, Way,
    DEFAULT_ADVICE_RATE,
};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::engine::{Engine, Event, Params, Record};
use crate::learn::InvalidParam;
use crate::world::Outcome;

/// What one agent did over its episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentRun {
    /// Reward collected in each episode.
    pub rewards: Vec<f64>,
    pub outcomes: Vec<Outcome>,
    /// Steps that followed advice.
    pub advised_steps: u64,
    pub steps: u64,
}

/// The agents of one condition (all of them, or a shard's slice).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConditionRun {
    pub name: String,
    pub theta_min: f64,
    /// The index of each agent of `agents` among all agents of the condition.
    pub ids: Vec<usize>,
    pub agents: Vec<AgentRun>,
}

/// A deterministic slice of the agents of every condition: agent `a` belongs to shard `k` of
/// `n` (0-based `k`) when `a mod n = k`, so every shard gets the same share of each condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl Shard {
    /// The agents of this shard among `agents`.
    pub fn agents(&self, agents: usize) -> impl Iterator<Item = usize> {
        (self.index..agents).step_by(self.count.max(1))
    }
}

/// The most agents per condition an experiment runs (the paper's runs have 100).
pub const MAX_AGENTS: usize = 100_000;
/// The most episodes per agent (the paper's runs have a few hundred).
pub const MAX_EPISODES: u32 = 1_000_000;
/// The most episodes of one condition, agents × episodes: its rewards are held in memory, eight
/// bytes each.
pub const MAX_AGENT_EPISODES: u64 = 200_000_000;
/// The most worker threads an experiment starts.
pub const MAX_THREADS: usize = 1024;

/// Checks the sizes an experiment is asked for, before anything is allocated: agents and
/// episodes at least 1 and within [`MAX_AGENTS`], [`MAX_EPISODES`] and
/// [`MAX_AGENT_EPISODES`]; a message naming the value and its limit when they are not.
pub fn check_sizes(agents: usize, episodes: u32) -> Result<(), String> {
    if agents == 0 || episodes == 0 {
        return Err("agents and episodes must be at least 1".into());
    }
    if agents > MAX_AGENTS {
        return Err(format!("{agents} agents: at most {MAX_AGENTS}"));
    }
    if episodes > MAX_EPISODES {
        return Err(format!("{episodes} episodes: at most {MAX_EPISODES}"));
    }
    let total = agents as u64 * u64::from(episodes);
    if total > MAX_AGENT_EPISODES {
        return Err(format!(
            "{agents} agents × {episodes} episodes = {total}: at most {MAX_AGENT_EPISODES} a condition"
        ));
    }
    Ok(())
}

/// An experiment's settings.
#[derive(Clone, Debug)]
pub struct Settings {
    pub agents: usize,
    pub episodes: u32,
    pub seed: u64,
    pub params: Params,
    pub shard: Shard,
}

impl Settings {
    /// `agents` × `episodes` under `seed`, the paper's parameters, every agent (no shard).
    pub fn new(agents: usize, episodes: u32, seed: u64) -> Settings {
        Settings {
            agents,
            episodes,
            seed,
            params: Params::default(),
            shard: Shard::default(),
        }
    }
}

/// Files named on the command line: files as given, and for each folder its files whose name
/// `wanted` accepts, in name order (a folder with none is bad input, `empty` says why).
pub(crate) fn expand_folders(
    paths: &[std::path::PathBuf],
    wanted: impl Fn(&str) -> bool,
    empty: &str,
) -> Result<Vec<std::path::PathBuf>, crate::error::InputError> {
    let mut out = Vec::new();
    for p in paths {
        if !p.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut found: Vec<_> = std::fs::read_dir(p)
            .map_err(|e| crate::error::InputError::io(p, &e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| f.file_name().is_some_and(|n| wanted(&n.to_string_lossy())))
            .collect();
        if found.is_empty() {
            return Err(crate::error::InputError::new(p, empty));
        }
        found.sort();
        out.extend(found);
    }
    Ok(out)
}

/// 64-bit mix (SplitMix64's finaliser) to derive independent seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The engine and trainer seeds of one agent. They depend on the agent's number, not on the
/// condition: agent `a` of every condition starts from the same random streams (common random
/// numbers), so conditions are compared agent by agent (paired differences).
pub fn agent_seeds(seed: u64, agent: usize) -> (u64, u64) {
    let base = mix(seed ^ mix(agent as u64).rotate_left(17));
    (mix(base ^ 1), mix(base ^ 2))
}

/// Runs one agent for `episodes` episodes under `condition`.
pub fn run_agent(
    condition: &Condition,
    settings: &Settings,
    agent: usize,
) -> Result<AgentRun, InvalidParam> {
    let (engine_seed, trainer_seed) = agent_seeds(settings.seed, agent);
    let mut params = settings.params;
    if let Some(theta_min) = condition.theta_min {
        params.learn.theta_min = theta_min;
    }
    let mut engine = Engine::new(engine_seed, params)?;
    let mut rng = ChaCha8Rng::seed_from_u64(trainer_seed);
    let n = settings.episodes as usize;
    let mut run = AgentRun {
        rewards: Vec::with_capacity(n),
        outcomes: Vec::with_capacity(n),
        advised_steps: 0,
        steps: 0,
    };
    let mut sink = |r: Record| match r {
        Record::Step { advised, .. } => {
            run.steps += 1;
            run.advised_steps += advised as u64;
        }
        Record::EpisodeEnd {
            reward, outcome, ..
        } => {
            run.rewards.push(reward);
            run.outcomes.push(outcome);
        }
        _ => {}
    };
    // Advice on its way: the step it arrives at, and the advice. A late advice applies to the
    // state the robot is in when it arrives; advice still on its way when an episode ends is
    // lost.
    let latency = u64::from(condition.trainer.latency());
    let mut pending = std::collections::VecDeque::new();
    let mut step = 0u64;
    while engine.episodes() < settings.episodes {
        let episode = engine.episodes();
        if let Some(advice) = condition.trainer.advise(engine.state(), episode, &mut rng) {
            pending.push_back((step + latency, advice));
        }
        if let Some(&(due, advice)) = pending.front() {
            if due <= step {
                pending.pop_front();
                engine.handle(
                    Event::Advise {
                        advice,
                        evidence: None,
                    },
                    &mut sink,
                );
            }
        }
        engine.handle(Event::Step, &mut sink);
        step += 1;
        if engine.episodes() != episode {
            pending.clear();
        }
    }
    Ok(run)
}

/// Runs every agent of every condition, in parallel; `progress` is called once per agent done.
/// The result does not depend on the number of threads.
pub fn run(
    conditions: &[Condition],
    settings: &Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<ConditionRun>, InvalidParam> {
    let ids: Vec<usize> = settings.shard.agents(settings.agents).collect();
    let jobs: Vec<(usize, usize)> = (0..conditions.len())
        .flat_map(|c| ids.iter().map(move |&a| (c, a)))
        .collect();
    let runs: Vec<AgentRun> = jobs
        .par_iter()
        .map(|&(c, a)| {
            let r = run_agent(&conditions[c], settings, a);
            progress();
            r
        })
        .collect::<Result<_, _>>()?;
    let mut runs = runs.into_iter();
    Ok(conditions
        .iter()
        .map(|c| ConditionRun {
            name: c.name.clone(),
            theta_min: c.theta_min.unwrap_or(settings.params.learn.theta_min),
            ids: ids.clone(),
            agents: runs.by_ref().take(ids.len()).collect(),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs the conditions of a spec on the bundled pools.
    fn run_spec(spec: &str, s: &Settings) -> Vec<ConditionRun> {
        run(
            &parse_conditions(spec, &Pools::bundled()).unwrap(),
            s,
            &|| {},
        )
        .unwrap()
    }

    fn settings(agents: usize, episodes: u32) -> Settings {
        Settings::new(agents, episodes, 7)
    }

    #[test]
    fn runs_are_deterministic_whatever_the_thread_count() {
        let conditions =
            parse_conditions("autonomous,oracle,noisy:q=0.5", &Pools::bundled()).unwrap();
        let s = settings(6, 40);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| run(&conditions, &s, &|| {}).unwrap());
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| run(&conditions, &s, &|| {}).unwrap());
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.agents, b.agents);
        }
        assert_ne!(one[0].agents[0], one[0].agents[1], "agents differ");
    }

    #[test]
    fn the_old_theta_spelling_runs_the_same_agents() {
        let s = settings(2, 20);
        let new = run_spec("noisy:theta_min=0.5", &s);
        let old = run_spec("noisy:theta=0.5", &s);
        assert_eq!(new[0].agents, old[0].agents);
        assert_eq!(new[0].theta_min, 0.5);
        let other = run_spec("noisy:theta_min=0", &s);
        assert_ne!(new[0].agents, other[0].agents);
    }

    #[test]
    fn a_condition_does_not_depend_on_its_place_in_the_list() {
        let s = settings(3, 20);
        let a = run_spec("oracle,autonomous", &s);
        let b = run_spec("autonomous,oracle", &s);
        assert_eq!(a[0].agents, b[1].agents);
    }

    #[test]
    fn oracle_advice_learns_faster_than_autonomous() {
        let s = settings(20, 150);
        let runs = run_spec("autonomous,oracle", &s);
        let late = |r: &ConditionRun| {
            r.agents
                .iter()
                .map(|a| a.rewards[100..].iter().sum::<f64>() / 50.0)
                .sum::<f64>()
                / r.agents.len() as f64
        };
        let (auto, oracle) = (late(&runs[0]), late(&runs[1]));
        assert!(oracle > auto + 0.2, "oracle {oracle} vs autonomous {auto}");
        assert!(runs[1].agents.iter().all(|a| a.advised_steps > 0));
        assert!(runs[0].agents.iter().all(|a| a.advised_steps == 0));
        assert!(runs
            .iter()
            .all(|r| r.agents.iter().all(|a| a.rewards.len() == 150)));
    }

    #[test]
    fn theta_min_filters_low_confidence_advice() {
        // Wrong labels come with confidence below 0.5: θmin = 0.5 keeps only right advice.
        let s = settings(10, 30);
        let runs = run_spec("noisy:q=0.5:conf=0.6-1:wrong=0-0.4:theta_min=0,noisy:q=0.5:conf=0.6-1:wrong=0-0.4:theta_min=0.5", &s);
        let advised = |r: &ConditionRun| r.agents.iter().map(|a| a.advised_steps).sum::<u64>();
        assert!(advised(&runs[1]) < advised(&runs[0]));
    }

    #[test]
    fn recorded_conditions_deliver_advice_through_the_recordings() {
        let s = settings(4, 30);
        let pools = Pools::bundled();
        let runs = run(&parse_conditions("fig9", &pools).unwrap(), &s, &|| {}).unwrap();
        assert_eq!(runs.len(), 4);
        assert_eq!(runs[3].name, "multimodal:method=neuron:theta_min=0.25");
        for r in &runs[1..] {
            assert!(r.agents.iter().all(|a| a.advised_steps > 0), "{}", r.name);
        }
        assert_eq!(pools.loaded().len(), 2);
    }

    #[test]
    fn shards_cover_every_agent_once_and_run_it_as_the_whole_does() {
        let conditions = parse_conditions("oracle,noisy:q=0.4", &Pools::bundled()).unwrap();
        let whole = run(&conditions, &settings(7, 20), &|| {}).unwrap();
        let mut seen = vec![0; 7];
        for index in 0..3 {
            let mut s = settings(7, 20);
            s.shard = Shard { index, count: 3 };
            for (c, part) in run(&conditions, &s, &|| {}).unwrap().iter().enumerate() {
                for (id, agent) in part.ids.iter().zip(&part.agents) {
                    seen[*id] += (c == 0) as usize;
                    assert_eq!(agent, &whole[c].agents[*id]);
                }
            }
        }
        assert_eq!(seen, vec![1; 7]);
    }

    #[test]
    fn late_advice_reaches_the_robot_later_and_helps_less() {
        let pools = Pools::bundled();
        let speech = || pools.speech(None).unwrap().recognitions();
        let trainer = |latency| {
            let mut t = RecordedTrainer::single(
                Way::Speech,
                0.3,
                Some(speech()),
                None,
                crate::fusion::Fuser::new(crate::fusion::Method::Model),
            );
            t.latency = latency;
            t
        };
        let conditions: Vec<Condition> = [0, 3]
            .into_iter()
            .map(|l| Condition {
                name: format!("late{l}"),
                theta_min: None,
                trainer: std::sync::Arc::new(trainer(l)),
            })
            .collect();
        let runs = run(&conditions, &settings(20, 150), &|| {}).unwrap();
        let late = |r: &ConditionRun| {
            r.agents
                .iter()
                .map(|a| a.rewards[100..].iter().sum::<f64>())
                .sum::<f64>()
        };
        assert_ne!(runs[0].agents, runs[1].agents);
        assert!(late(&runs[0]) > late(&runs[1]), "on-time advice helps more");
    }
}
