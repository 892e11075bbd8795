//! Frame time of the trainer screen: drawing the whole screen at 200×60 after 100,000
//! episodes (target ≤ 16 ms, one frame at 60 Hz), with the curve and with the policy view.

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

use apprentice::engine::{Engine, Event, Params};
use apprentice::fusion::{Fuser, Method};
use apprentice::gesture::Frame;
use apprentice::tui::app::{App, ChannelHints};
use apprentice::tui::draw::draw;
use apprentice::tui::msg::{ChannelUpdate, Snapshot, Update};

/// A screen as it is after 100,000 episodes of learning, a gesture on show.
fn app_after_100k_episodes() -> App {
    let mut engine = Engine::new(1, Params::default()).expect("default parameters are valid");
    let mut app = App::new(
        Some("sessions/bench.jsonl".into()),
        Fuser::new(Method::Model),
        ChannelHints {
            speech: "replay".into(),
            gesture: "f play a file".into(),
        },
    );
    for _ in 0..100 {
        let records = engine.apply(Event::RunEpisodes { count: 1000 });
        app.update(Update::Records(records));
    }
    assert_eq!(app.curve.episodes(), 100_000);
    app.update(Update::Snapshot(Box::new(Snapshot::of(&engine))));
    let frame = Frame::new(3.2, [0.03, 1.5, 2.0], [0.21, 0.72, 2.0], [-0.16, 1.7, 2.0]);
    app.update(Update::Channel(ChannelUpdate::GestureFrame(frame)));
    app
}

fn frame_time(c: &mut Criterion) {
    let mut app = app_after_100k_episodes();
    let mut terminal = Terminal::new(TestBackend::new(200, 60)).expect("a test terminal");
    let mut g = c.benchmark_group("screen 200x60 after 100k episodes");
    g.bench_function("curve view", |b| {
        b.iter(|| terminal.draw(|f| draw(f, &app)).map(|_| ()))
    });
    app.show_policy = true;
    g.bench_function("policy view", |b| {
        b.iter(|| terminal.draw(|f| draw(f, &app)).map(|_| ()))
    });
    g.finish();
}

criterion_group!(benches, frame_time);
criterion_main!(benches);
