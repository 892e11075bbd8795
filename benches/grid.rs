//! Speed of the grid (docs/experiments.md): 6 × 6 cells of speech and gesture accuracy,
//! 100 agents × 500 episodes a condition, end to end as `apprentice experiment --grid` runs it
//! (channels made, fusion tables built, agents run, heat maps, summary and report written).
//! The target, three conditions a cell (speech, gesture, multimodal with the paper's
//! neuron), within 2 minutes; and the default grid with its three fusion methods.

use criterion::{criterion_group, criterion_main, Criterion};

use apprentice::experiment::grid::{self, GridSpec};
use apprentice::experiment::output::{self, Meta, Results};
use apprentice::experiment::{run, Pools, Settings};
use apprentice::fusion::Method;

fn end_to_end(spec: &GridSpec, dir: &std::path::Path) -> output::Written {
    let pools = Pools::bundled();
    let conditions = grid::conditions(spec, &pools, 0).expect("the bundled pools load");
    let settings = Settings::new(100, 500, 0);
    let runs = run(&conditions, &settings, &|| {}).expect("valid parameters");
    let results = Results {
        meta: Meta {
            grid: Some(spec.clone()),
            ..Meta::default()
        },
        runs,
        figures: output::figures(&pools.loaded()),
    };
    output::write_all(dir, &results).expect("outputs written")
}

fn grids(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    // Warm the pool caches once.
    Pools::bundled()
        .speech(None)
        .expect("the bundled speech pool");
    let mut g = c.benchmark_group("grid");
    g.sample_size(10);
    let paper = GridSpec {
        methods: vec![Method::Neuron],
        ..GridSpec::default()
    };
    g.bench_function(
        "6x6 cells, speech + gesture + multimodal (neuron), 100 x 500",
        |b| b.iter(|| end_to_end(&paper, dir.path())),
    );
    g.bench_function(
        "6x6 cells, default (model, neuron, reliability), 100 x 500",
        |b| b.iter(|| end_to_end(&GridSpec::default(), dir.path())),
    );
    g.finish();
}

criterion_group!(benches, grids);
criterion_main!(benches);
