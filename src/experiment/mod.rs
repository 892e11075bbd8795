//! Batch experiments (SPEC §6): many agents per condition, each driven through the session
//! engine by a simulated trainer, in parallel and deterministic under one seed.

mod condition;
pub mod recorded;
pub mod report;
mod trainer;

pub use condition::{parse_conditions, Condition, ConditionError, DEFAULT_CONDITIONS, PRESETS};
pub use trainer::{
    FuseFn, NoisyTrainer, OracleTrainer, RecognitionPool, RecordedTrainer, Trainer,
    DEFAULT_ADVICE_RATE,
};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::engine::{Engine, Event, Params, Record};
use crate::learn::InvalidParam;
use crate::world::Outcome;

/// What one agent did over its episodes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AgentRun {
    /// Reward collected in each episode.
    pub rewards: Vec<f64>,
    pub outcomes: Vec<Outcome>,
    /// Steps that followed advice.
    pub advised_steps: u64,
    pub steps: u64,
}

/// All agents of one condition.
#[derive(Clone, Debug, Serialize)]
pub struct ConditionRun {
    pub name: String,
    pub theta_min: f64,
    pub agents: Vec<AgentRun>,
}

/// An experiment's settings.
#[derive(Clone, Debug)]
pub struct Settings {
    pub agents: usize,
    pub episodes: u32,
    pub seed: u64,
    pub params: Params,
}

/// 64-bit mix (SplitMix64's finaliser) to derive independent seeds.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a, so that a condition's streams depend on its name, not on its place in the list.
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// The engine and trainer seeds of one agent.
pub fn agent_seeds(seed: u64, condition: &str, agent: usize) -> (u64, u64) {
    let base = mix(seed ^ mix(name_hash(condition)) ^ mix(agent as u64).rotate_left(17));
    (mix(base ^ 1), mix(base ^ 2))
}

/// Runs one agent for `episodes` episodes under `condition`.
pub fn run_agent(
    condition: &Condition,
    settings: &Settings,
    agent: usize,
) -> Result<AgentRun, InvalidParam> {
    let (engine_seed, trainer_seed) = agent_seeds(settings.seed, &condition.seed_name(), agent);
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
    while engine.episodes() < settings.episodes {
        if let Some(advice) = condition.trainer.advise(engine.state(), &mut rng) {
            engine.handle(
                Event::Advise {
                    advice,
                    input: None,
                },
                &mut sink,
            );
        }
        engine.handle(Event::Step, &mut sink);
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
    let jobs: Vec<(usize, usize)> = (0..conditions.len())
        .flat_map(|c| (0..settings.agents).map(move |a| (c, a)))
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
            agents: runs.by_ref().take(settings.agents).collect(),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(agents: usize, episodes: u32) -> Settings {
        Settings {
            agents,
            episodes,
            seed: 7,
            params: Params::default(),
        }
    }

    #[test]
    fn runs_are_deterministic_whatever_the_thread_count() {
        let conditions = parse_conditions("autonomous,oracle,noisy:q=0.5").unwrap();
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
        let new = run(
            &parse_conditions("noisy:theta_min=0.5").unwrap(),
            &s,
            &|| {},
        )
        .unwrap();
        let old = run(&parse_conditions("noisy:theta=0.5").unwrap(), &s, &|| {}).unwrap();
        assert_eq!(new[0].agents, old[0].agents);
        assert_eq!(new[0].theta_min, 0.5);
        let other = run(&parse_conditions("noisy:theta_min=0").unwrap(), &s, &|| {}).unwrap();
        assert_ne!(new[0].agents, other[0].agents);
    }

    #[test]
    fn a_condition_does_not_depend_on_its_place_in_the_list() {
        let s = settings(3, 20);
        let a = run(&parse_conditions("oracle,autonomous").unwrap(), &s, &|| {}).unwrap();
        let b = run(&parse_conditions("autonomous,oracle").unwrap(), &s, &|| {}).unwrap();
        assert_eq!(a[0].agents, b[1].agents);
    }

    #[test]
    fn oracle_advice_learns_faster_than_autonomous() {
        let s = settings(20, 150);
        let runs = run(&parse_conditions("autonomous,oracle").unwrap(), &s, &|| {}).unwrap();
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
        let runs = run(
            &parse_conditions("noisy:q=0.5:conf=0.6-1:wrong=0-0.4:theta_min=0,noisy:q=0.5:conf=0.6-1:wrong=0-0.4:theta_min=0.5")
                .unwrap(),
            &s,
            &|| {},
        )
        .unwrap();
        let advised = |r: &ConditionRun| r.agents.iter().map(|a| a.advised_steps).sum::<u64>();
        assert!(advised(&runs[1]) < advised(&runs[0]));
    }

    #[test]
    fn recorded_conditions_deliver_advice_through_the_recordings() {
        let s = settings(4, 30);
        let runs = run(&parse_conditions("fig9").unwrap(), &s, &|| {}).unwrap();
        assert_eq!(runs.len(), 4);
        for r in &runs[1..] {
            assert!(r.agents.iter().all(|a| a.advised_steps > 0), "{}", r.name);
        }
        // Speech recognition is imperfect: some delivered advice differs from the oracle's.
        let pool = recorded::bundled_speech().unwrap();
        assert!(recorded::accuracy(&pool) < 1.0 && recorded::accuracy(&pool) > 0.5);
    }
}
