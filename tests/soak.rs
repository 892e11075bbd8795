//! Soak: the engine at full speed with a journal, as the screen runs it at its fastest speed
//! (one step event at a time), for a fixed number of steps. The journal must grow with what the
//! trainer did and with time (at most one check line a second), not with the steps, and memory
//! must stay flat.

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

#[test]
fn the_engine_at_full_speed_keeps_a_small_journal_and_flat_memory() {
    const STEPS: u64 = 6_000_000;
    const ADVICE_EVERY: u64 = 250_000;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("soak.jsonl");
    let mut session = Session::new(17, Params::default(), Some(&path)).unwrap();
    let start = Instant::now();
    let mut rss_after_warmup = 0;
    for i in 0..STEPS {
        if i % ADVICE_EVERY == 0 {
            session
                .handle(Event::Advise {
                    advice: Advice::keystroke(Label::Get),
                    input: Some(serde_json::json!({"key": "g"})),
                })
                .unwrap();
        }
        session.handle_with(Event::Step, &mut |_| {}).unwrap();
        if i == STEPS / 10 {
            rss_after_warmup = rss_kb();
        }
    }
    let episodes = session.engine().episodes();
    session.finish().unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let grown_kb = rss_kb().saturating_sub(rss_after_warmup);
    let bytes = std::fs::metadata(&path).unwrap().len() as f64;
    // What the trainer did (40 pieces of advice, about 200 bytes each) and at most one check
    // line (≤ 2,048 digests of 8 bytes) and one steps line a second, plus the end.
    let per_second = 2048.0 * 8.0 + 200.0;
    let bound = 40.0 * 400.0 + (seconds + 2.0) * per_second;
    println!(
        "{STEPS} steps, {episodes} episodes in {seconds:.1} s: journal {bytes} bytes \
         ({:.1} kB/s, {:.1} MB in 10 minutes at this rate), memory grew {grown_kb} kB",
        bytes / seconds / 1e3,
        bytes / seconds * 600.0 / 1e6
    );
    assert!(bytes <= bound, "journal {bytes} bytes > {bound}");
    // The target: 20 MB for 10 minutes at full speed.
    assert!(bytes / seconds * 600.0 <= 20e6);
    assert!(grown_kb < 20_000, "memory grew by {grown_kb} kB");
    let report = replay(&path).unwrap();
    assert!(report.reproduced(), "{report:?}");
    assert_eq!((report.steps, report.episodes), (STEPS, episodes));
}
