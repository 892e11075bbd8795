//! The one table of keys: it decides what a key does, and it writes the bottom bar and the
//! `?` help overlay, so the three never disagree.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use crate::advice::Label;

/// What a key asks for. The screen turns it into a request to the learner or a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyAction {
    Advise(Label),
    Step,
    RunPause,
    Faster,
    Slower,
    FastForward,
    ThetaDown,
    ThetaUp,
    EpsilonDown,
    EpsilonUp,
    Method,
    Talk,
    SayRecording,
    PlayGesture,
    Save,
    Load,
    TogglePolicy,
    Help,
    /// Closes the help overlay or stops the gesture playing, else quits.
    Back,
    Quit,
    /// Replay: the previous or next episode, the start or the end.
    SeekBack,
    SeekForward,
    SeekStart,
    SeekEnd,
}

/// One row of the table.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    pub keys: &'static [KeyCode],
    /// How the key is written in the bar and the help.
    pub shown: &'static str,
    pub action: KeyAction,
    /// Short text for the bottom bar; `None` keeps the key out of the bar (help only).
    pub bar: Option<&'static str>,
    pub help: &'static str,
}

const fn bind(
    keys: &'static [KeyCode],
    shown: &'static str,
    action: KeyAction,
    bar: Option<&'static str>,
    help: &'static str,
) -> Binding {
    Binding {
        keys,
        shown,
        action,
        bar,
        help,
    }
}

use KeyAction as A;
use KeyCode::Char as C;

/// The keys of the trainer screen (`apprentice train`).
#[rustfmt::skip]
pub const TRAIN: &[Binding] = &[
    bind(&[C('l')], "l", A::Advise(Label::GO_LEFT), None, "advise go left (keystroke, confidence 1)"),
    bind(&[C('r')], "r", A::Advise(Label::GO_RIGHT), None, "advise go right"),
    bind(&[C('h')], "h", A::Advise(Label::GO_HOME), None, "advise go home"),
    bind(&[C('g')], "g", A::Advise(Label::GET), None, "advise get"),
    bind(&[C('d')], "d", A::Advise(Label::DROP), None, "advise drop"),
    bind(&[C('c')], "c", A::Advise(Label::CLEAN), None, "advise clean"),
    bind(&[C('a')], "a", A::Advise(Label::ABORT), None, "advise abort"),
    bind(&[C(' ')], "space", A::Step, Some("step"), "one step"),
    bind(&[KeyCode::Enter, C('p')], "enter", A::RunPause, Some("run"), "run / pause"),
    bind(&[C('+'), C('='), KeyCode::Right], "+", A::Faster, None, "faster"),
    bind(&[C('-'), KeyCode::Left], "-", A::Slower, Some("speed"), "slower"),
    bind(&[C('F')], "F", A::FastForward, Some("+50 ep"), "run 50 episodes, drawn once"),
    bind(&[C('[')], "[", A::ThetaDown, None, "θmin − 0.05"),
    bind(&[C(']')], "]", A::ThetaUp, Some("θmin"), "θmin + 0.05"),
    bind(&[C('e')], "e", A::EpsilonDown, None, "ε − 0.05"),
    bind(&[C('E')], "E", A::EpsilonUp, None, "ε + 0.05"),
    bind(&[C('m')], "m", A::Method, Some("fusion"), "next fusion method"),
    bind(&[C('t')], "t", A::Talk, Some("talk"), "push-to-talk (t again stops)"),
    bind(&[C('w')], "w", A::SayRecording, Some("wav"), "say the next recording"),
    bind(&[C('f')], "f", A::PlayGesture, Some("gesture"), "play a gesture file (f stops)"),
    bind(&[C('v')], "v", A::TogglePolicy, Some("policy"), "policy view / learning curve"),
    bind(&[C('s')], "s", A::Save, None, "save the Q-table"),
    bind(&[C('o')], "o", A::Load, None, "load the Q-table (--qtable)"),
    bind(&[C('?')], "?", A::Help, Some("help"), "this help"),
    bind(&[KeyCode::Esc], "Esc", A::Back, None, "close help, gesture, or quit"),
    bind(&[C('q')], "q", A::Quit, Some("quit"), "quit, closing the journal"),
];

/// The keys of a journal replayed in the screen (`apprentice replay --tui`).
#[rustfmt::skip]
pub const REPLAY: &[Binding] = &[
    bind(&[C(' ')], "space", A::Step, Some("step"), "one event"),
    bind(&[KeyCode::Enter, C('p')], "enter", A::RunPause, Some("play"), "play / pause"),
    bind(&[C('+'), C('='), KeyCode::Right], "+", A::Faster, None, "faster"),
    bind(&[C('-'), KeyCode::Left], "-", A::Slower, Some("speed"), "slower"),
    bind(&[C('<'), C(','), KeyCode::PageUp], "<", A::SeekBack, None, "back to the episode's start"),
    bind(&[C('>'), C('.'), KeyCode::PageDown], ">", A::SeekForward, Some("episode"), "on to the next episode"),
    bind(&[KeyCode::Home], "Home", A::SeekStart, None, "back to the start"),
    bind(&[KeyCode::End], "End", A::SeekEnd, Some("end"), "on to the end and the verdict"),
    bind(&[C('v')], "v", A::TogglePolicy, Some("policy"), "policy view / learning curve"),
    bind(&[C('?')], "?", A::Help, Some("help"), "this help"),
    bind(&[KeyCode::Esc], "Esc", A::Back, None, "close help, or quit"),
    bind(&[C('q')], "q", A::Quit, Some("quit"), "quit"),
];

/// What the panels show, for the help overlay.
#[rustfmt::skip]
pub const PANELS: &[(&str, &str)] = &[
    ("Table", "the table; next action (advised: advice over θmin replaces it)"),
    ("Advice", "each channel's label, confidence; fused γI against θmin, 2 s window"),
    ("Speech", "level (dBFS) while recording; N-best, DOCKS match, chosen ▶"),
    ("Gesture", "stick figure of the joints (× lost), window label, confidence"),
    ("Curve", "reward per episode, mean of 10, decimated to fit"),
    ("Policy", "Q(s, a) now (greedy ▶), the greedy action of every state"),
    ("Log", "advice, steps, episode ends, changes, channel errors"),
];

/// The action of `key` in `table`, if any. Ctrl-C always quits.
pub fn action(table: &[Binding], key: &KeyEvent) -> Option<KeyAction> {
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(KeyAction::Quit);
    }
    table
        .iter()
        .find(|b| b.keys.contains(&key.code))
        .map(|b| b.action)
}

/// The bottom bar: the advice keys in one group, then each key that has a bar text.
pub fn bar(table: &[Binding]) -> Vec<String> {
    let advice: String = table
        .iter()
        .filter(|b| matches!(b.action, KeyAction::Advise(_)))
        .map(|b| b.shown)
        .collect::<Vec<_>>()
        .join(" ");
    let mut items = Vec::new();
    if !advice.is_empty() {
        items.push(format!("{advice} advise"));
    }
    let mut pending: Option<&str> = None;
    for b in table {
        match (b.bar, b.action) {
            // A key without bar text whose partner follows (+ then -, [ then ]) is shown with it.
            (None, A::Faster | A::ThetaDown | A::SeekBack) => pending = Some(b.shown),
            (Some(text), _) => {
                let keys = match pending.take() {
                    Some(p) => format!("{p}{}", b.shown),
                    None => b.shown.to_string(),
                };
                items.push(format!("{keys} {text}"));
            }
            _ => {}
        }
    }
    items
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    #[test]
    fn no_key_is_bound_twice_in_a_table() {
        for table in [TRAIN, REPLAY] {
            let mut seen = std::collections::HashSet::new();
            for b in table {
                for k in b.keys {
                    assert!(seen.insert(*k), "{k:?} bound twice");
                }
            }
        }
    }

    #[test]
    fn the_table_drives_keys_and_bar() {
        assert_eq!(action(TRAIN, &key(C('g'))), Some(A::Advise(Label::GET)));
        assert_eq!(action(TRAIN, &key(C('['))), Some(A::ThetaDown));
        assert_eq!(action(REPLAY, &key(C('g'))), None);
        let bar = bar(TRAIN).join("  ");
        assert!(bar.starts_with("l r h g d c a advise"), "{bar}");
        assert!(bar.contains("[] θmin") && bar.contains("+- speed"), "{bar}");
    }
}
