//! The screen's live skeleton stream (`train --gesture-stream ADDR`): a thread that listens,
//! classifies each frame through the one emission rule, writes it to the capture next to the
//! journal, and reports frames, windows and the stream's status to the gesture panel.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{RecvTimeoutError, Sender};

use super::msg::{ChannelUpdate, Update};
use crate::gesture::live::{self, Arrival, Capture, Fed, LiveStream, StreamAddr};
use crate::gesture::WindowOutput;

/// What the screen's stream listens on and where it keeps the frames.
#[derive(Clone, Debug)]
pub struct StreamOptions {
    pub addr: StreamAddr,
    /// Segments are captured at `<stem>-stream-<n>.csv` (the journal's name without `.jsonl`).
    pub capture_stem: PathBuf,
    pub gesture_model: Option<PathBuf>,
}

/// The panel's status is sent at least this often (the last frame's age, a stall).
const STATUS_EVERY: Duration = Duration::from_millis(100);

/// Listens and classifies until the screen is gone; a failure to start stays in the panel.
pub fn stream_thread(options: StreamOptions, updates: Sender<Update>) {
    let send = |u: ChannelUpdate| updates.send(Update::Channel(u)).is_ok();
    let model = match crate::advisor::load_gesture_model(options.gesture_model.as_deref()) {
        Ok(m) => Arc::new(m),
        Err(e) => {
            send(ChannelUpdate::GestureFailed(format!(
                "stream {}: {e}",
                options.addr
            )));
            return;
        }
    };
    let listener = match live::listen(&options.addr, false) {
        Ok(l) => l,
        Err(e) => {
            send(ChannelUpdate::GestureFailed(e.to_string()));
            return;
        }
    };
    let addr = listener.addr.to_string();
    let mut live = LiveStream::new(model, addr.clone());
    let mut capture = Capture::new(options.capture_stem, addr.clone());
    let mut last: Option<WindowOutput> = None;
    let mut reported: Option<Instant> = None;
    loop {
        let mut changed = false;
        match listener.arrivals.recv_timeout(STATUS_EVERY) {
            Ok((_, Arrival::Connected)) => {
                live.connected();
                changed = true;
            }
            Ok((_, Arrival::Closed)) => {
                // A gesture under way when the tracker leaves: the end-of-stream flush.
                if let (Some((time, advice)), Some(last)) = (live.closed(), last.take()) {
                    let output = WindowOutput::flushed(last, time, advice);
                    if !send(live_output(&capture, &addr, output)) {
                        return;
                    }
                }
                changed = true;
            }
            Ok((at, Arrival::Line(l))) => match live.line(at, &l) {
                Fed::Frame {
                    frame,
                    segment_started,
                    output,
                } => {
                    if segment_started {
                        last = None;
                        changed = true;
                        if let Err(e) = capture.begin() {
                            live.note(format!("the frames are not kept: {e}"));
                        }
                    }
                    if let Err(e) = capture.write(&frame) {
                        live.note(format!("the frames are not kept any more: {e}"));
                        changed = true;
                    }
                    if !send(ChannelUpdate::GestureFrame(frame)) {
                        return;
                    }
                    if let Some(o) = output {
                        last = Some(o);
                        if !send(live_output(&capture, &addr, o)) {
                            return;
                        }
                    }
                }
                Fed::Skipped => changed = true,
            },
            Err(RecvTimeoutError::Timeout) => changed |= live.idle(Instant::now()),
            Err(RecvTimeoutError::Disconnected) => return,
        }
        if changed || reported.is_none_or(|r| r.elapsed() >= STATUS_EVERY) {
            reported = Some(Instant::now());
            if !send(ChannelUpdate::GestureStream(live.status().clone())) {
                return;
            }
        }
    }
}

/// A window of the stream, with its capture's file and evidence (the address alone when
/// the frames could not be kept).
fn live_output(capture: &Capture, addr: &str, output: WindowOutput) -> ChannelUpdate {
    let (file, stream) = match capture.evidence() {
        Some((file, e)) => (file, Some(e)),
        None => (PathBuf::from(addr), None),
    };
    ChannelUpdate::GestureLive {
        file,
        output,
        stream,
    }
}
