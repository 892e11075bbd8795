//! A live skeleton stream's cost per frame (docs/gesture.md, target ≤ 2 ms a frame at 60 fps):
//! the committed 60 fps recording's lines through what the screen's stream thread does with
//! each — parsing, the streaming classifier and the emission rule, the capture's line and
//! digest — and what the screen does with its reports (the gesture panel's state, the fusion
//! window for an advice); once more drawing the whole screen after every frame (the screen
//! draws at most once per batch of reports, so this is the worst case).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use apprentice::fusion::{Fuser, Method};
use apprentice::gesture::live::{Capture, Fed, LiveStream};
use apprentice::gesture::GestureModel;
use apprentice::tui::app::{App, ChannelHints};
use apprentice::tui::draw::draw;
use apprentice::tui::msg::{ChannelUpdate, Update};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Every line through the stream, the capture and the panel; `each` after every frame.
fn run(
    model: &Arc<GestureModel>,
    lines: &[String],
    times: &[f64],
    dir: &std::path::Path,
    each: &mut dyn FnMut(&App),
) -> usize {
    let mut live = LiveStream::new(Arc::clone(model), "bench".into());
    let mut capture = Capture::new(dir.join("bench"), "bench".into());
    let mut app = App::new(
        None,
        Fuser::new(Method::Model),
        ChannelHints {
            speech: "replay".into(),
            gesture: "stream bench".into(),
        },
    );
    let start = Instant::now();
    let mut advice = 0;
    live.connected();
    for (line, t) in lines.iter().zip(times) {
        let at = start + Duration::from_secs_f64(*t);
        let Fed::Frame {
            frame,
            segment_started,
            output,
        } = live.line(at, &Ok(line.clone()))
        else {
            continue;
        };
        if segment_started {
            capture.begin().expect("a capture file");
        }
        capture.write(&frame).expect("the capture is written");
        app.update_at(Update::Channel(ChannelUpdate::GestureFrame(frame)), at);
        if let Some(output) = output {
            let (file, stream) = capture.evidence().expect("a segment");
            advice += usize::from(output.advice.is_some());
            let u = ChannelUpdate::GestureLive {
                file,
                output,
                stream: Some(stream),
            };
            app.update_at(Update::Channel(u), at);
            let status = live.status().clone();
            app.update_at(Update::Channel(ChannelUpdate::GestureStream(status)), at);
        }
        each(&app);
    }
    advice
}

fn per_frame(c: &mut Criterion) {
    let model = Arc::new(
        GestureModel::load(&root().join("models/gesture.json")).expect("the committed model"),
    );
    let text =
        std::fs::read_to_string(root().join("recordings/gestures/stream/session-1-60fps.jsonl"))
            .expect("the committed stream recording");
    let lines: Vec<String> = text.lines().map(str::to_string).collect();
    let times: Vec<f64> = lines
        .iter()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("JSON");
            v["t"].as_f64().expect("a time")
        })
        .collect();
    let dir = tempfile::tempdir().expect("a temporary folder");
    assert_eq!(run(&model, &lines, &times, dir.path(), &mut |_| {}), 3);
    let mut g = c.benchmark_group("gesture_live");
    g.throughput(Throughput::Elements(lines.len() as u64));
    g.sample_size(20);
    g.bench_function("frame_to_panel_and_emission", |b| {
        b.iter(|| run(&model, &lines, &times, dir.path(), &mut |_| {}))
    });
    let mut terminal = Terminal::new(TestBackend::new(110, 36)).expect("a test terminal");
    g.bench_function("frame_to_panel_and_emission_drawn_every_frame", |b| {
        b.iter(|| {
            run(&model, &lines, &times, dir.path(), &mut |app| {
                terminal.draw(|f| draw(f, app)).expect("drawn");
            })
        })
    });
    g.finish();
}

criterion_group!(benches, per_frame);
criterion_main!(benches);
