//! Speed of fusing one pair of results (target: under 1 µs with the model or the neuron).

use std::hint::black_box;

use apprentice::advice::{Confidence, Label, Recognition};
use apprentice::fusion::model::Case;
use apprentice::fusion::neuron::FusionNeuron;
use apprentice::fusion::{Fuser, Method};
use criterion::{criterion_group, criterion_main, Criterion};

fn recognition(label: Label, c: f64) -> Recognition {
    let mut scores = [(1.0 - c) / 6.0; 8];
    scores[Label::Still.index()] = 0.0;
    scores[label.index()] = c;
    Recognition {
        label,
        confidence: Confidence::new(c).expect("a confidence"),
        scores,
    }
}

fn fusion(c: &mut Criterion) {
    let speech = recognition(Label::GO_LEFT, 0.83);
    let gesture = recognition(Label::DROP, 0.6);
    let mut group = c.benchmark_group("fuse_pair");
    for method in [Method::Model, Method::Neuron, Method::Iop] {
        let fuser = Fuser::new(method);
        group.bench_function(method.to_string(), |b| {
            b.iter(|| {
                fuser.fuse_pair(
                    black_box(speech.label),
                    black_box(speech.confidence),
                    black_box(gesture.label),
                    black_box(gesture.confidence),
                )
            })
        });
    }
    group.finish();
    // The neuron's complex output y = X*AX evaluated as eq. 6 (fusion uses the real form of Re y).
    let neuron = FusionNeuron::bundled();
    c.bench_function("neuron_eq6_output", |b| {
        b.iter(|| neuron.output(Case::Differ, black_box(0.83), black_box(0.6)))
    });
    let mut group = c.benchmark_group("fuse_recognitions");
    for method in [Method::Model, Method::Neuron, Method::Iop] {
        let fuser = Fuser::new(method);
        group.bench_function(method.to_string(), |b| {
            b.iter(|| fuser.fuse(black_box(Some(&speech)), black_box(Some(&gesture))))
        });
    }
    group.finish();
}

criterion_group!(benches, fusion);
criterion_main!(benches);
