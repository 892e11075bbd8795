//! Soak: the engine at full speed with a journal, as the screen runs it at its fastest speed
//! (one step event at a time), for a fixed number of steps. The journal must grow with what the
//! trainer did and with time (at most one check line a second), not with the steps, and memory
//! must stay flat. A test binary of its own: it measures the memory of its process.

use std::time::Instant;

use apprentice::advice::{Advice, Label};
use apprentice::engine::journal::replay;
use apprentice::engine::{Event, Params, Session};

/// Resident memory of this process in kB (Linux).
fn rss_kb() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("Linux /proc");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .expect("VmRSS in /proc/self/status")
}

/// Runs the engine as the screen's learner does at full speed (one step event at a time, a
/// piece of advice every `advice_every` steps) until `done`; returns the steps, episodes,
/// seconds, journal bytes and the memory grown after the first tenth.
fn soak(
    path: &std::path::Path,
    advice_every: u64,
    done: impl Fn(u64, f64) -> bool,
) -> (u64, u32, f64, f64, u64) {
    let mut session = Session::new(17, Params::default(), Some(path)).unwrap();
    let start = Instant::now();
    let mut rss_after_warmup = None;
    let mut steps = 0;
    while !done(steps, start.elapsed().as_secs_f64()) {
        if steps % advice_every == 0 {
            session
                .handle(Event::Advise {
                    advice: Advice::keystroke(Label::GET),
                    evidence: Some(apprentice::evidence::Evidence::Keystroke { key: "g".into() }),
                })
                .unwrap();
        }
        session.handle_with(Event::Step, &mut |_| {}).unwrap();
        steps += 1;
        if steps == 100_000 {
            rss_after_warmup = Some(rss_kb());
        }
    }
    let episodes = session.engine().episodes();
    session.finish().unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let grown_kb = rss_kb().saturating_sub(rss_after_warmup.unwrap_or(0));
    let bytes = std::fs::metadata(path).unwrap().len() as f64;
    println!(
        "{steps} steps, {episodes} episodes in {seconds:.1} s: journal {bytes} bytes \
         ({:.1} kB/s, {:.1} MB in 10 minutes at this rate), memory grew {grown_kb} kB",
        bytes / seconds / 1e3,
        bytes / seconds * 600.0 / 1e6
    );
    (steps, episodes, seconds, bytes, grown_kb)
}

#[test]
fn the_engine_at_full_speed_keeps_a_small_journal_and_flat_memory() {
    const STEPS: u64 = 6_000_000;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("soak.jsonl");
    let (steps, episodes, seconds, bytes, grown_kb) = soak(&path, 250_000, |n, _| n == STEPS);
    // What the trainer did (24 pieces of advice, about 200 bytes each) and at most one check
    // line (≤ 2,048 digests of 8 bytes) and one steps line a second, plus the end.
    let per_second = 2048.0 * 8.0 + 200.0;
    let bound = 24.0 * 400.0 + (seconds + 2.0) * per_second;
    assert!(bytes <= bound, "journal {bytes} bytes > {bound}");
    // The target: 20 MB for 10 minutes at full speed.
    assert!(bytes / seconds * 600.0 <= 20e6);
    assert!(grown_kb < 20_000, "memory grew by {grown_kb} kB");
    let report = replay(&path).unwrap();
    assert!(report.reproduced(), "{report:?}");
    assert_eq!((report.steps, report.episodes), (steps, episodes));
}

/// The same for a minute of wall-clock time, for the figures in the README (not run by
/// `make test`): `cargo test --test soak -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_minute_at_full_speed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("minute.jsonl");
    let (_, _, seconds, bytes, grown_kb) = soak(&path, 1_000_000, |_, t| t >= 60.0);
    assert!(bytes / seconds * 600.0 <= 20e6);
    assert!(grown_kb < 20_000, "memory grew by {grown_kb} kB");
}
