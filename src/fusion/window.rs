//! The fusion window (paper §IV-C): a speech and a gesture recognition heard at most 2 s apart
//! are of one moment and become one fused advice. The trainer screen hears them as they come,
//! on its clock; a script's pair or an experiment's step hears both at once.

use std::time::Duration;

use super::Fuser;
use crate::advice::{Advice, Modality, Recognition};

/// Speech and gesture recognitions this close in time are fused as one moment (exactly 2 s
/// apart still are).
pub const FUSION_WINDOW: Duration = Duration::from_secs(2);

/// Whether a recognition heard at `at` is still of the moment `now`: at most [`FUSION_WINDOW`]
/// before it (one heard after `now` is of it too).
pub fn of_one_moment(at: Duration, now: Duration) -> bool {
    now.saturating_sub(at) <= FUSION_WINDOW
}

/// A recognition, when it was heard, and what the journal keeps of it. The time counts from
/// any origin the caller keeps (the screen's start, a script's or an experiment's own clock).
#[derive(Clone, Debug, PartialEq)]
pub struct Heard<E> {
    pub recognition: Recognition,
    pub at: Duration,
    pub evidence: E,
}

impl<E> Heard<E> {
    pub fn new(recognition: Recognition, at: Duration, evidence: E) -> Heard<E> {
        Heard {
            recognition,
            at,
            evidence,
        }
    }
}

/// One moment's fused advice, the recognitions it was fused from, and when. `S` and `G` are
/// what the caller keeps of a speech and of a gesture recognition (its evidence).
#[derive(Clone, Debug, PartialEq)]
pub struct Moment<S, G = S> {
    pub advice: Advice,
    pub speech: Option<Heard<S>>,
    pub gesture: Option<Heard<G>>,
    pub at: Duration,
}

impl<S, G> Moment<S, G> {
    /// Which modalities the advice came from, as the screen writes it.
    pub fn from(&self) -> &'static str {
        match (&self.speech, &self.gesture) {
            (Some(_), Some(_)) => "speech + gesture",
            (Some(_), None) => "speech",
            _ => "gesture",
        }
    }
}

/// The last recognition of each modality and the last moment fused from them.
#[derive(Clone, Debug)]
pub struct Window<S, G = S> {
    speech: Option<Heard<S>>,
    gesture: Option<Heard<G>>,
    last: Option<Moment<S, G>>,
}

impl<S, G> Default for Window<S, G> {
    fn default() -> Self {
        Window {
            speech: None,
            gesture: None,
            last: None,
        }
    }
}

impl<S: Clone, G: Clone> Window<S, G> {
    pub fn new() -> Window<S, G> {
        Window::default()
    }

    /// A speech recognition arrives: the moment it makes with the gesture still in the window,
    /// or alone; `None` when neither gives advice (`still`).
    pub fn hear_speech(&mut self, fuser: &Fuser, heard: Heard<S>) -> Option<&Moment<S, G>> {
        let now = heard.at;
        self.speech = Some(heard);
        self.fuse(fuser, now)
    }

    /// A gesture recognition arrives; as [`Window::hear_speech`].
    pub fn hear_gesture(&mut self, fuser: &Fuser, heard: Heard<G>) -> Option<&Moment<S, G>> {
        let now = heard.at;
        self.gesture = Some(heard);
        self.fuse(fuser, now)
    }

    /// Both modalities' recognitions arrive together (a script's pair of files, an
    /// experiment's step): one moment of whichever are given, fused once.
    pub fn hear_both(
        &mut self,
        fuser: &Fuser,
        speech: Option<Heard<S>>,
        gesture: Option<Heard<G>>,
    ) -> Option<&Moment<S, G>> {
        let now = speech
            .as_ref()
            .map(|h| h.at)
            .into_iter()
            .chain(gesture.as_ref().map(|h| h.at))
            .max()?;
        self.speech = speech.or(self.speech.take());
        self.gesture = gesture.or(self.gesture.take());
        self.fuse(fuser, now)
    }

    /// Fuses each modality's last recognition that is of the moment `now` (paper §IV-C).
    fn fuse(&mut self, fuser: &Fuser, now: Duration) -> Option<&Moment<S, G>> {
        fn recent<E: Clone>(h: &Option<Heard<E>>, now: Duration) -> Option<Heard<E>> {
            h.as_ref().filter(|h| of_one_moment(h.at, now)).cloned()
        }
        let (speech, gesture) = (recent(&self.speech, now), recent(&self.gesture, now));
        let advice = fuser.fuse(
            speech.as_ref().map(|h| &h.recognition),
            gesture.as_ref().map(|h| &h.recognition),
        )?;
        debug_assert_eq!(advice.modality, Modality::Fused);
        Some(self.last.insert(Moment {
            advice,
            speech,
            gesture,
            at: now,
        }))
    }

    /// The last moment fused.
    pub fn last(&self) -> Option<&Moment<S, G>> {
        self.last.as_ref()
    }

    /// The last speech recognition heard, in the window or not.
    pub fn speech(&self) -> Option<&Heard<S>> {
        self.speech.as_ref()
    }

    /// The last gesture recognition heard, in the window or not.
    pub fn gesture(&self) -> Option<&Heard<G>> {
        self.gesture.as_ref()
    }

    /// While the last moment was fused from one modality alone: how long the window stays
    /// open at `now` for the other (the screen's countdown), and which one it waits for. It
    /// has closed at exactly [`FUSION_WINDOW`].
    pub fn waiting(&self, now: Duration) -> Option<(Duration, Modality)> {
        let m = self.last.as_ref()?;
        let missing = match (&m.speech, &m.gesture) {
            (Some(_), None) => Modality::Gesture,
            (None, Some(_)) => Modality::Speech,
            _ => return None,
        };
        FUSION_WINDOW
            .checked_sub(now.saturating_sub(m.at))
            .filter(|d| !d.is_zero())
            .map(|d| (d, missing))
    }

    /// Forgets the last moment (a replay gone back to its start); the recognitions stay.
    pub fn forget_moment(&mut self) {
        self.last = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advice::{Confidence, Label};
    use crate::fusion::Method;

    fn rec(label: Label, c: f64) -> Recognition {
        let mut scores = [0.0; 8];
        scores[label.index()] = c;
        Recognition {
            label,
            confidence: Confidence::new(c).unwrap(),
            scores,
        }
    }

    fn ms(ms: u64) -> Duration {
        Duration::from_millis(ms)
    }

    /// γI of eq. 4 for agreeing cues: ln(1 + γA + γV) / ln 3.
    fn agreeing(phi: f64) -> f64 {
        (1.0 + phi).ln() / 3f64.ln()
    }

    /// A speech "clean" (0.8) at 1 s, then a gesture "clean" (0.6) `gap` later: the advice of
    /// the gesture's moment.
    fn gesture_after(gap: Duration) -> (Moment<&'static str>, Window<&'static str>) {
        let fuser = Fuser::new(Method::Model);
        let mut w = Window::new();
        let t = Duration::from_secs(1);
        let alone = w
            .hear_speech(&fuser, Heard::new(rec(Label::CLEAN, 0.8), t, "utterance"))
            .cloned()
            .unwrap();
        assert_eq!(alone.from(), "speech");
        assert!((alone.advice.confidence.value() - agreeing(0.8)).abs() < 1e-9);
        let m = w
            .hear_gesture(&fuser, Heard::new(rec(Label::CLEAN, 0.6), t + gap, "wave"))
            .cloned()
            .unwrap();
        (m, w)
    }

    #[test]
    fn a_gesture_1_9_s_after_the_utterance_is_fused_with_it() {
        let (m, w) = gesture_after(ms(1900));
        assert_eq!(m.from(), "speech + gesture");
        assert_eq!(m.advice.modality, Modality::Fused);
        assert!((m.advice.confidence.value() - agreeing(1.4)).abs() < 1e-9);
        assert_eq!(m.speech.as_ref().unwrap().evidence, "utterance");
        assert_eq!(m.gesture.as_ref().unwrap().evidence, "wave");
        assert_eq!(m.at, ms(2900));
        assert_eq!(w.last(), Some(&m));
        assert_eq!(w.waiting(ms(3000)), None, "both are in");
    }

    #[test]
    fn a_gesture_2_1_s_after_the_utterance_is_fused_alone() {
        let (m, w) = gesture_after(ms(2100));
        assert_eq!(m.from(), "gesture");
        assert!(m.speech.is_none());
        assert!((m.advice.confidence.value() - agreeing(0.6)).abs() < 1e-9);
        // The utterance is still the last one heard, only no longer of this moment.
        assert_eq!(w.speech().unwrap().evidence, "utterance");
    }

    #[test]
    fn exactly_2_s_apart_is_one_moment_and_the_countdown_has_just_closed() {
        assert!(of_one_moment(ms(1000), ms(3000)));
        assert!(!of_one_moment(ms(1000), ms(3001)));
        assert!(of_one_moment(ms(3000), ms(1000)), "heard later");
        let (m, _) = gesture_after(ms(2000));
        assert_eq!(m.from(), "speech + gesture");
        // The speech alone at 1 s: the window waits for the gesture until 3 s, not at 3 s.
        let fuser = Fuser::new(Method::Model);
        let mut w = Window::<()>::new();
        w.hear_speech(&fuser, Heard::new(rec(Label::CLEAN, 0.8), ms(1000), ()));
        assert_eq!(w.waiting(ms(1500)), Some((ms(1500), Modality::Gesture)));
        assert_eq!(w.waiting(ms(2999)), Some((ms(1), Modality::Gesture)));
        assert_eq!(w.waiting(ms(3000)), None);
        w.forget_moment();
        assert_eq!(w.waiting(ms(1500)), None);
    }

    #[test]
    fn both_heard_at_once_fuse_as_the_fuser_does_a_pair_and_still_gives_nothing() {
        let fuser = Fuser::new(Method::Iop);
        let (a, v) = (rec(Label::DROP, 0.6), rec(Label::GET, 0.9));
        let at = Duration::ZERO;
        let mut w = Window::new();
        let m = w
            .hear_both(
                &fuser,
                Some(Heard::new(a, at, ())),
                Some(Heard::new(v, at, ())),
            )
            .unwrap();
        assert_eq!(Some(m.advice), fuser.fuse(Some(&a), Some(&v)));
        assert_eq!(m.from(), "speech + gesture");
        assert!(Window::<()>::new()
            .hear_both(
                &fuser,
                None,
                Some(Heard::new(rec(Label::Still, 0.9), at, ()))
            )
            .is_none());
        assert!(Window::<()>::new().hear_both(&fuser, None, None).is_none());
    }
}
