//! Speed of the core: engine steps (world step + ε-greedy + SARSA update) and a paper-sized
//! batch experiment.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

use apprentice::engine::{Engine, Event, Params, Record};
use apprentice::experiment::output::{self, Meta, Results};
use apprentice::experiment::{parse_conditions, run, Pools, Settings, Shard};

/// The eight conditions of the speed target: autonomous, oracle and six noisy settings.
const EIGHT: &str = "autonomous,oracle,noisy:theta_min=0,noisy:theta_min=0.25,noisy:theta_min=0.5,noisy:theta_min=0.75,noisy:q=0.1,noisy:q=0.5";

fn steps(c: &mut Criterion) {
    const N: u64 = 100_000;
    let mut g = c.benchmark_group("engine");
    g.throughput(Throughput::Elements(N));
    g.bench_function("100k steps (world step + SARSA update)", |b| {
        b.iter_batched_ref(
            || Engine::new(1, Params::default()).expect("default parameters are valid"),
            |e| {
                // A consumer as the experiments have: it keeps each episode's reward.
                let mut total = 0.0;
                for _ in 0..N {
                    e.handle(Event::Step, &mut |r| {
                        if let Record::EpisodeEnd { reward, .. } = r {
                            total += reward;
                        }
                    });
                }
                std::hint::black_box(total)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

fn paper_sized(c: &mut Criterion) {
    let conditions = parse_conditions(EIGHT, &Pools::bundled()).expect("valid conditions");
    let settings = Settings::new(100, 500, 0);
    let mut g = c.benchmark_group("experiment");
    g.sample_size(10);
    g.bench_function("8 conditions x 100 agents x 500 episodes", |b| {
        b.iter(|| run(&conditions, &settings, &|| {}).expect("valid parameters"))
    });
    g.finish();
}

/// The `paper` preset end to end as `apprentice experiment --out DIR` runs it, pools cached:
/// conditions (pools read from their caches), 7 × 100 agents × 500 episodes, every output
/// (curves, summary, reward plots, Fig. 7a/7b, report); and one shard of 4 of the same (its
/// share of the work is a quarter of the whole).
fn paper_end_to_end(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let meta = |agents| Meta {
        agents,
        ..Meta::default()
    };
    let settings = |shard| Settings {
        shard,
        ..Settings::new(100, 500, 0)
    };
    // Warm the pool caches once.
    parse_conditions("paper", &Pools::bundled()).expect("valid conditions");
    let mut g = c.benchmark_group("experiment");
    g.sample_size(10);
    g.bench_function("paper preset end to end, pools cached", |b| {
        b.iter(|| {
            let pools = Pools::bundled();
            let conditions = parse_conditions("paper", &pools).expect("valid conditions");
            let runs = run(&conditions, &settings(Shard::default()), &|| {}).expect("valid");
            let results = Results {
                meta: meta(100),
                runs,
                figures: output::figures(&pools.loaded()),
            };
            output::write_all(dir.path(), &results).expect("outputs written")
        })
    });
    g.bench_function("paper preset, shard 1 of 4", |b| {
        b.iter(|| {
            let pools = Pools::bundled();
            let conditions = parse_conditions("paper", &pools).expect("valid conditions");
            let shard = Shard { index: 0, count: 4 };
            let runs = run(&conditions, &settings(shard), &|| {}).expect("valid");
            let results = Results {
                meta: meta(100),
                runs,
                figures: output::figures(&pools.loaded()),
            };
            output::write_partial(dir.path(), shard, results).expect("partial written")
        })
    });
    g.finish();
}

/// Parsing a script of 100,000 `[[do]]` entries: linear in its length (issue 24 measured
/// 80,000 entries at about a minute when every entry's line was counted from the file's start).
fn script_parse(c: &mut Criterion) {
    let text: String = std::iter::once("seed = 1\n".to_string())
        .chain((0..100_000).map(|i| format!("[[do]]\nstep = {}\n", 1 + i % 3)))
        .collect();
    let mut g = c.benchmark_group("script");
    g.sample_size(10);
    g.throughput(Throughput::Elements(100_000));
    g.bench_function("parse 100000 entries", |b| {
        b.iter(|| {
            apprentice::engine::script::Script::parse(std::path::Path::new("bench.toml"), &text)
                .expect("a valid script")
        })
    });
    g.finish();
}

criterion_group!(benches, steps, paper_sized, paper_end_to_end, script_parse);
criterion_main!(benches);
