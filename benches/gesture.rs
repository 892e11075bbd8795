//! Speed targets of the gesture channel (docs/gesture.md): training both GWR layers for 100
//! epochs on the augmented training set (the 32 recordings and their varied mirrored copies, as
//! `TrainOptions::default()` trains; ≤ 2 s), streaming classification (≥ 10,000 frames/s), and
//! loading the committed model.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use apprentice::gesture::eval::skeleton_files;
use apprentice::gesture::import::read_skeleton;
use apprentice::gesture::{GestureModel, Recording, TrainOptions};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn read_dir(dir: &str) -> Vec<(PathBuf, Recording)> {
    skeleton_files(&root().join(dir))
        .expect("committed recordings")
        .into_iter()
        .map(|f| {
            let r = read_skeleton(&f).expect("readable recording");
            (f, r)
        })
        .collect()
}

fn train(c: &mut Criterion) {
    let train = read_dir("recordings/gestures/train");
    let mut g = c.benchmark_group("gesture_train");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.bench_function("both_layers_100_epochs", |b| {
        b.iter(|| GestureModel::train(&train, TrainOptions::default()).expect("trains"))
    });
    // The same without the sideways extent (`--no-extent`, the model before it) and with the
    // paper's descriptors only (`--no-depth --no-extent`): what the last two descriptors cost,
    // measured under the same load.
    let mut before = TrainOptions::default();
    before.features.extent = false;
    g.bench_function("without_extent_100_epochs", |b| {
        b.iter(|| GestureModel::train(&train, before).expect("trains"))
    });
    let mut paper = before;
    paper.features.depth = false;
    g.bench_function("paper_descriptors_100_epochs", |b| {
        b.iter(|| GestureModel::train(&train, paper).expect("trains"))
    });
    g.finish();
}

fn stream(c: &mut Criterion) {
    let model = Arc::new(GestureModel::load(&root().join("models/gesture.json")).expect("model"));
    let test = read_dir("recordings/gestures/test");
    let frames: usize = test.iter().map(|(_, r)| r.frames.len()).sum();
    let mut g = c.benchmark_group("gesture_stream");
    g.throughput(Throughput::Elements(frames as u64));
    g.bench_with_input(
        BenchmarkId::new("test_set_frames", frames),
        &test,
        |b, test| {
            b.iter(|| {
                let mut windows = 0;
                for (_, rec) in test {
                    let mut s = model.stream();
                    for f in &rec.frames {
                        windows += usize::from(s.push(f).is_some());
                    }
                }
                windows
            })
        },
    );
    g.finish();
}

fn load(c: &mut Criterion) {
    let path = root().join("models/gesture.json");
    c.bench_function("gesture_load_model", |b| {
        b.iter(|| GestureModel::load(&path).expect("loads"))
    });
}

criterion_group!(benches, train, stream, load);
criterion_main!(benches);
