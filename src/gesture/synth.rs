//! A kinematic gesture synthesiser: skeleton recordings of the 8 gesture classes performed by
//! a person standing about 2 m from the sensor, facing it (so their right hand is at −x).
//! There is no depth camera here: these recordings are synthetic, made so the classifier is
//! trained and tested on motion, never on labels. Every repetition varies body size and
//! position, speed, amplitude and handedness from its seed, and adds tracking noise, dropped
//! frames and the odd lost hand.

use std::path::{Path, PathBuf};

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::performer::Performer;
use super::skeleton::{to_native_csv, Frame, Point};
use super::GestureError;
use crate::advice::Label;

/// Sensor frame rate.
pub const FPS: f64 = 30.0;
/// Repetitions per class in the training and the test set (as in the paper).
pub const REPETITIONS: usize = 4;
/// Default seed of `apprentice gesture synth`.
pub const DEFAULT_SEED: u64 = 2016;

fn add(a: Point, b: Point) -> Point {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Minimum-jerk profile: smooth start and stop, as human reaching movements.
fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A standard normal draw (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One person: where they stand and how big they are.
#[derive(Clone, Copy, Debug)]
struct Body {
    head: Point,
    /// Hanging hands, person's left (+x) and right (−x).
    rest: [Point; 2],
    chest: f64,
    shoulder: f64,
    waist: f64,
    bx: f64,
    bz: f64,
    sway_amp: f64,
    sway_freq: f64,
    sway_phase: f64,
}

impl Body {
    /// A body drawn around the trainer's size, distance and position.
    fn random(rng: &mut ChaCha8Rng, trainer: &Performer) -> Body {
        let s = rng.random_range(0.92..1.08) * trainer.size;
        let bx = rng.random_range(-0.15..0.15) + trainer.offset;
        let bz = rng.random_range(1.85..2.15) + (trainer.distance - Performer::DISTANCE);
        let hy = 1.62 * s;
        Body {
            head: [bx, hy, bz],
            rest: [
                [bx + 0.20 * s, hy - 0.85 * s, bz - 0.03],
                [bx - 0.20 * s, hy - 0.85 * s, bz - 0.03],
            ],
            chest: hy - 0.40 * s,
            shoulder: hy - 0.22 * s,
            waist: hy - 0.62 * s,
            bx,
            bz,
            sway_amp: rng.random_range(0.005..0.015),
            sway_freq: rng.random_range(0.2..0.4),
            sway_phase: rng.random_range(0.0..std::f64::consts::TAU),
        }
    }

    fn sway(&self, t: f64) -> Point {
        let a = std::f64::consts::TAU * self.sway_freq * t + self.sway_phase;
        [
            self.sway_amp * a.sin(),
            0.0,
            0.5 * self.sway_amp * (0.7 * a).cos(),
        ]
    }
}

/// A piece of a hand's movement.
#[derive(Clone, Copy, Debug)]
enum Seg {
    Move {
        to: Point,
        dur: f64,
    },
    Hold {
        dur: f64,
    },
    /// Horizontal circles (x–z plane) starting and ending at centre + (radius, 0, 0).
    Circle {
        centre: Point,
        radius: f64,
        turns: f64,
        dur: f64,
    },
}

impl Seg {
    fn dur(&self) -> f64 {
        match *self {
            Seg::Move { dur, .. } | Seg::Hold { dur } | Seg::Circle { dur, .. } => dur,
        }
    }
}

/// A hand's movement from its rest position.
#[derive(Clone, Debug)]
struct Track {
    start: Point,
    segs: Vec<Seg>,
}

impl Track {
    fn new(start: Point) -> Self {
        Track {
            start,
            segs: Vec::new(),
        }
    }

    fn go(&mut self, to: Point, dur: f64) -> &mut Self {
        self.segs.push(Seg::Move { to, dur });
        self
    }

    fn hold(&mut self, dur: f64) -> &mut Self {
        self.segs.push(Seg::Hold { dur });
        self
    }

    fn duration(&self) -> f64 {
        self.segs.iter().map(Seg::dur).sum()
    }

    fn at(&self, mut t: f64) -> Point {
        let mut p = self.start;
        for seg in &self.segs {
            let d = seg.dur();
            let end = match *seg {
                Seg::Move { to, .. } => to,
                Seg::Hold { .. } => p,
                Seg::Circle { centre, radius, .. } => add(centre, [radius, 0.0, 0.0]),
            };
            if t < d {
                let u = t / d;
                return match *seg {
                    Seg::Move { to, .. } => {
                        let s = min_jerk(u);
                        std::array::from_fn(|k| p[k] + s * (to[k] - p[k]))
                    }
                    Seg::Hold { .. } => p,
                    Seg::Circle {
                        centre,
                        radius,
                        turns,
                        ..
                    } => {
                        let th = std::f64::consts::TAU * turns * min_jerk(u);
                        add(centre, [radius * th.cos(), 0.0, radius * th.sin()])
                    }
                };
            }
            t -= d;
            p = end;
        }
        p
    }
}

/// One performance of a gesture: both hands' tracks, from rest back to rest.
#[derive(Clone, Debug)]
struct Performance {
    label: Label,
    hands: [Track; 2],
    /// When the stroke (the meaningful part) starts and ends. The preparation before it and
    /// the retraction after it (Kendon's gesture phases) look alike for every class, so the
    /// ground truth labels them still: they carry no advice.
    stroke: (f64, f64),
}

impl Performance {
    fn duration(&self) -> f64 {
        self.hands[0].duration().max(self.hands[1].duration())
    }

    fn label_at(&self, t: f64) -> Label {
        if t >= self.stroke.0 && t < self.stroke.1 {
            self.label
        } else {
            Label::Still
        }
    }
}

/// Which hand performs a one-hand gesture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hand {
    Left,
    Right,
}

/// The kinematics of each class (SPEC §4, issue: the 8 gestures). `hand` fixes the hand of a
/// one-hand gesture; `None` draws it (right with the trainer's `right_handed` probability).
fn perform(
    label: Label,
    body: &Body,
    hand: Option<Hand>,
    trainer: &Performer,
    rng: &mut ChaCha8Rng,
) -> Performance {
    let k = rng.random_range(0.8..1.25) * trainer.speed;
    let a = rng.random_range(0.85..1.15) * trainer.amplitude;
    let d = |base: f64| base / k;
    // The active hand for one-hand gestures: right (index 1, at −x) or left.
    let drawn = if rng.random_bool(trainer.right_handed) {
        Hand::Right
    } else {
        Hand::Left
    };
    let hand = match hand.unwrap_or(drawn) {
        Hand::Left => 0,
        Hand::Right => 1,
    };
    let side = if hand == 0 { 1.0 } else { -1.0 };
    let (bx, bz) = (body.bx, body.bz);
    let mut tracks = [Track::new(body.rest[0]), Track::new(body.rest[1])];
    let jitter = |rng: &mut ChaCha8Rng| rng.random_range(-0.03..0.03);
    match label {
        Label::GO_LEFT | Label::GO_RIGHT => {
            let dir = if label == Label::GO_LEFT { -1.0 } else { 1.0 };
            let c = [
                bx + side * 0.08 + jitter(rng),
                body.chest + jitter(rng),
                bz - 0.30,
            ];
            let far = add(c, [dir * 0.40 * a, 0.0, 0.0]);
            tracks[hand]
                .go(c, d(0.45))
                .go(far, d(0.55))
                .hold(d(0.1))
                .go(c, d(0.55))
                .go(body.rest[hand], d(0.45));
        }
        Label::GO_HOME => {
            let y = body.chest + jitter(rng);
            let sides = [[bx + 0.45 * a, y, bz - 0.20], [bx - 0.45 * a, y, bz - 0.20]];
            let near = [
                [bx + 0.16, y + 0.02, bz - 0.12],
                [bx - 0.16, y + 0.02, bz - 0.12],
            ];
            let strokes = if rng.random_bool(0.5) { 2 } else { 3 };
            for h in 0..2 {
                tracks[h].go(sides[h], d(0.5));
                for i in 0..strokes {
                    tracks[h].go(near[h], d(0.45));
                    if i + 1 < strokes {
                        tracks[h].go(sides[h], d(0.4));
                    }
                }
                tracks[h].go(body.rest[h], d(0.5));
            }
        }
        Label::GET => {
            let c = [
                bx + side * 0.15 + jitter(rng),
                body.chest + jitter(rng),
                bz - 0.25,
            ];
            let reach = add(c, [0.0, -0.25 * a, -0.30 * a]);
            tracks[hand]
                .go(c, d(0.45))
                .go(reach, d(0.6))
                .hold(d(0.15))
                .go(c, d(0.6))
                .go(body.rest[hand], d(0.45));
        }
        Label::DROP => {
            let x = bx + side * 0.22 + jitter(rng);
            let top = [x, body.shoulder + jitter(rng), bz - 0.30];
            let bottom = [x, body.waist + 0.1 * (1.0 - a), bz - 0.30];
            tracks[hand]
                .go(top, d(0.55))
                .hold(d(0.15))
                .go(bottom, d(0.7))
                .hold(d(0.15))
                .go(body.rest[hand], d(0.45));
        }
        Label::CLEAN => {
            let radius = 0.13 * a;
            let centre = [bx + side * 0.12 + jitter(rng), body.waist + 0.08, bz - 0.35];
            let turns = if rng.random_bool(0.5) { 2.0 } else { -2.0 };
            tracks[hand].go(add(centre, [radius, 0.0, 0.0]), d(0.5));
            tracks[hand].segs.push(Seg::Circle {
                centre,
                radius,
                turns,
                dur: d(2.0),
            });
            tracks[hand].go(body.rest[hand], d(0.45));
        }
        Label::ABORT => {
            let y = body.chest + jitter(rng);
            let sides = [[bx + 0.35 * a, y, bz - 0.25], [bx - 0.35 * a, y, bz - 0.25]];
            let crossed = [[bx - 0.07, y - 0.02, bz - 0.28], [bx + 0.07, y, bz - 0.32]];
            for h in 0..2 {
                tracks[h]
                    .go(sides[h], d(0.45))
                    .go(crossed[h], d(0.5))
                    .hold(d(0.45))
                    .go(sides[h], d(0.45))
                    .go(body.rest[h], d(0.45));
            }
        }
        Label::Still => {
            let dur = rng.random_range(1.5..2.5);
            tracks[0].hold(dur);
            tracks[1].hold(dur);
        }
    }
    // The stroke: the active hand's track without its first (preparation) and last
    // (retraction) movement.
    let active = if tracks[hand].segs.len() > 1 {
        hand
    } else {
        1 - hand
    };
    let segs = &tracks[active].segs;
    let total = tracks[0].duration().max(tracks[1].duration());
    let stroke = if label == Label::Still || segs.len() < 3 {
        (0.0, total)
    } else {
        (
            segs[0].dur(),
            tracks[active].duration() - segs[segs.len() - 1].dur(),
        )
    };
    // The idle hand waits at rest as long as the other moves.
    for t in &mut tracks {
        let gap = total - t.duration();
        if gap > 1e-9 {
            t.hold(gap);
        }
    }
    Performance {
        label,
        hands: tracks,
        stroke,
    }
}

/// A timeline of performances separated by still, turned into noisy frames.
fn render(
    body: &Body,
    parts: &[(f64, Performance)],
    end: f64,
    trainer: &Performer,
    rng: &mut ChaCha8Rng,
) -> Vec<Frame> {
    let n = (end * trainer.fps).ceil() as usize;
    let mut frames = Vec::with_capacity(n);
    let mut lost = [0usize; 2];
    for i in 0..n {
        let t = i as f64 / trainer.fps;
        let mut hands = body.rest;
        let mut label = Label::Still;
        for (t0, p) in parts {
            if t >= *t0 && t < t0 + p.duration() {
                hands = [p.hands[0].at(t - t0), p.hands[1].at(t - t0)];
                label = p.label_at(t - t0);
            }
        }
        let sway = body.sway(t);
        let noisy = |p: Point, rng: &mut ChaCha8Rng| -> Point {
            let q = add(p, sway);
            [
                q[0] + trainer.noise * gauss(rng),
                q[1] + trainer.noise * gauss(rng),
                q[2] + trainer.noise * gauss(rng),
            ]
        };
        let head = noisy(body.head, rng);
        let l = noisy(hands[0], rng);
        let r = noisy(hands[1], rng);
        let dropped = i > 0 && i + 1 < n && rng.random_bool(trainer.dropouts);
        let mut joints = [Some(head), Some(l), Some(r)];
        for h in 0..2 {
            if lost[h] == 0 && i > 0 && rng.random_bool(trainer.losses) {
                lost[h] = rng.random_range(1..=4);
            }
            if lost[h] > 0 && i + 1 < n {
                joints[1 + h] = None;
                lost[h] -= 1;
            }
        }
        if !dropped {
            frames.push(Frame {
                t,
                joints,
                label: Some(label),
            });
        }
    }
    frames
}

/// The seed of repetition `rep` (1-based) of a class under a base seed.
pub fn repetition_seed(seed: u64, label: Label, rep: usize) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((label.index() as u64 + 1) << 32) ^ rep as u64
}

/// One repetition of a gesture, with still before and after, labelled per frame; `hand` fixes
/// the hand of a one-hand gesture (`None`: drawn from the seed).
pub fn repetition(label: Label, seed: u64, hand: Option<Hand>) -> Vec<Frame> {
    performer_repetition(&Performer::default(), label, seed, hand)
}

/// One repetition performed by `trainer`.
pub fn performer_repetition(
    trainer: &Performer,
    label: Label,
    seed: u64,
    hand: Option<Hand>,
) -> Vec<Frame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let body = Body::random(&mut rng, trainer);
    let pre = rng.random_range(0.4..0.8);
    let post = rng.random_range(0.4..0.8);
    let p = perform(label, &body, hand, trainer, &mut rng);
    let end = pre + p.duration() + post;
    render(&body, &[(pre, p)], end, trainer, &mut rng)
}

/// A continuous recording: `labels` in turn, each followed by 1–1.5 s of still.
pub fn continuous(labels: &[Label], seed: u64) -> Vec<Frame> {
    performer_continuous(&Performer::default(), labels, seed)
}

/// A continuous recording performed by `trainer`, starting [`Performer::lead_in`] before the
/// first gesture.
pub fn performer_continuous(trainer: &Performer, labels: &[Label], seed: u64) -> Vec<Frame> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let body = Body::random(&mut rng, trainer);
    let mut t = trainer.lead_in;
    let mut parts = Vec::new();
    for &l in labels {
        let p = perform(l, &body, None, trainer, &mut rng);
        let d = p.duration();
        parts.push((t, p));
        t += d + rng.random_range(1.0..1.5);
    }
    render(&body, &parts, t, trainer, &mut rng)
}

/// The gestures of the committed continuous recording, in order.
pub const SESSION: [Label; 8] = [
    Label::GET,
    Label::GO_RIGHT,
    Label::CLEAN,
    Label::GO_HOME,
    Label::DROP,
    Label::GO_LEFT,
    Label::ABORT,
    Label::GET,
];

/// Writes `train/` (repetitions 1–4 of each class), `test/` (repetitions 5–8) and
/// `continuous/session-1.csv` under `dir`; returns the files written. As a trainer would be
/// asked to, the training set shows both hands: repetitions 1–3 right-handed, 4 left-handed;
/// the test set and the session draw the hand at random.
pub fn write_recordings(dir: &Path, seed: u64) -> Result<Vec<PathBuf>, GestureError> {
    let mut written = Vec::new();
    let mut write = |path: PathBuf, frames: &[Frame]| -> Result<(), GestureError> {
        written.push(write_frames(path, frames)?);
        Ok(())
    };
    for (set, reps) in [
        ("train", 1..=REPETITIONS),
        ("test", REPETITIONS + 1..=2 * REPETITIONS),
    ] {
        for label in Label::GESTURE {
            for rep in reps.clone() {
                let hand = match (set, rep) {
                    ("train", REPETITIONS) => Some(Hand::Left),
                    ("train", _) => Some(Hand::Right),
                    _ => None,
                };
                let frames = repetition(label, repetition_seed(seed, label, rep), hand);
                write(dir.join(set).join(format!("{label}-{rep}.csv")), &frames)?;
            }
        }
    }
    let frames = continuous(&SESSION, seed.wrapping_add(1));
    write(dir.join("continuous").join("session-1.csv"), &frames)?;
    Ok(written)
}

/// Single repetitions per class of a trainer profile (`<label>-1.csv` …).
pub const TRAINER_REPETITIONS: usize = 5;

/// The continuous sessions of a trainer profile: every advice gesture once, in two orders
/// (the first is [`SESSION`] without its second *get*).
pub const TRAINER_SESSIONS: [&[Label]; 2] = [
    SESSION.split_at(7).0,
    &[
        Label::GO_LEFT,
        Label::DROP,
        Label::ABORT,
        Label::GET,
        Label::GO_HOME,
        Label::GO_RIGHT,
        Label::CLEAN,
    ],
];

/// A seed for a trainer's files: the base seed mixed with the trainer's name (FNV-1a), so
/// two trainers never share a random stream.
pub fn trainer_seed(seed: u64, name: &str) -> u64 {
    let h = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    seed ^ h
}

/// Writes a trainer's recordings under `dir`: [`TRAINER_REPETITIONS`] of each class and the
/// [`TRAINER_SESSIONS`] as `continuous/session-N.csv`; returns the files written.
pub fn write_trainer_recordings(
    dir: &Path,
    name: &str,
    trainer: &Performer,
    seed: u64,
) -> Result<Vec<PathBuf>, GestureError> {
    let seed = trainer_seed(seed, name);
    let mut written = Vec::new();
    for label in Label::GESTURE {
        for rep in 1..=TRAINER_REPETITIONS {
            let frames =
                performer_repetition(trainer, label, repetition_seed(seed, label, rep), None);
            written.push(write_frames(
                dir.join(format!("{label}-{rep}.csv")),
                &frames,
            )?);
        }
    }
    for (i, session) in TRAINER_SESSIONS.iter().enumerate() {
        let frames = performer_continuous(trainer, session, seed.wrapping_add(1 + i as u64));
        let path = dir
            .join("continuous")
            .join(format!("session-{}.csv", i + 1));
        written.push(write_frames(path, &frames)?);
    }
    Ok(written)
}

fn write_frames(path: PathBuf, frames: &[Frame]) -> Result<PathBuf, GestureError> {
    crate::io::write_atomic(&path, to_native_csv(frames).as_bytes()).map_err(|source| {
        GestureError::Write {
            path: path.clone(),
            source,
        }
    })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gesture::features::{extract, Interaction};
    use crate::gesture::skeleton::{parse_native, Joint};

    #[test]
    fn repetitions_are_deterministic_and_differ_between_seeds() {
        let a = repetition(Label::GO_LEFT, 1, None);
        assert_eq!(a, repetition(Label::GO_LEFT, 1, None));
        assert_ne!(a, repetition(Label::GO_LEFT, 2, None));
    }

    #[test]
    fn go_left_and_go_right_sweep_about_forty_centimetres_the_right_way() {
        for (label, sign) in [(Label::GO_LEFT, -1.0), (Label::GO_RIGHT, 1.0)] {
            for seed in 0..4 {
                let frames = repetition(label, seed, None);
                let xs: Vec<(f64, f64)> = frames
                    .iter()
                    .filter(|f| f.label == Some(label))
                    .flat_map(|f| [f.joint(Joint::LeftHand), f.joint(Joint::RightHand)])
                    .flatten()
                    .map(|p| (p[0], p[1]))
                    .collect();
                let head = frames[0].joint(Joint::Head).unwrap();
                // the raised hand's extreme x relative to where it was raised
                let raised: Vec<f64> = xs
                    .iter()
                    .filter(|(_, y)| *y > head[1] - 0.55)
                    .map(|(x, _)| *x)
                    .collect();
                let (lo, hi) = raised
                    .iter()
                    .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
                assert!(
                    (hi - lo) > 0.3 && (hi - lo) < 0.6,
                    "{label}: span {}",
                    hi - lo
                );
                let start = raised[0];
                let extreme = if sign < 0.0 { lo } else { hi };
                assert!(
                    sign * (extreme - start) > 0.25,
                    "{label} sweeps the wrong way"
                );
            }
        }
    }

    #[test]
    fn two_hand_gestures_have_their_interaction_type() {
        let count = |label: Label, kind: Interaction| -> usize {
            let frames = repetition(label, 11, None);
            let text = to_native_csv(&frames);
            let rec = parse_native(Path::new("s.csv"), &text).unwrap();
            extract(&rec.frames, Default::default())
                .iter()
                .filter(|s| s.interaction == kind)
                .count()
        };
        assert!(count(Label::ABORT, Interaction::Physical) >= 3);
        assert_eq!(count(Label::GO_HOME, Interaction::Physical), 0);
        assert!(count(Label::GO_HOME, Interaction::Symmetric) >= 10);
        assert_eq!(count(Label::GO_LEFT, Interaction::Symmetric), 0);
        assert_eq!(
            count(Label::Still, Interaction::OneHand),
            count(Label::Still, Interaction::OneHand)
        );
        assert!(count(Label::Still, Interaction::Symmetric) == 0);
    }

    #[test]
    fn a_trainer_profile_sets_the_frame_rate_and_the_session_start() {
        let base = Performer {
            dropouts: 0.0,
            ..Performer::default()
        };
        let slow = Performer {
            fps: 25.0,
            ..base.clone()
        };
        let frames = performer_continuous(&slow, &SESSION[..1], 5);
        assert!(frames
            .windows(2)
            .all(|w| (w[1].t - w[0].t - 0.04).abs() < 1e-9));
        // by default a session opens with 1 s of still; `lead_in = -0.2` starts it 0.2 s into
        // its first gesture, the hand already rising
        let rise = |t: &Performer| -> f64 {
            let f = performer_continuous(t, &[Label::GET], 5);
            let rest = |f: &Frame| f.joints[1].zip(f.joints[2]).map(|(l, r)| l[1].max(r[1]));
            rest(&f[0]).unwrap() - rest(&f[f.len() - 1]).unwrap()
        };
        assert!(rise(&base).abs() < 0.06, "{}", rise(&base));
        let late = Performer {
            lead_in: -0.2,
            ..base
        };
        assert!(rise(&late) > 0.06, "{}", rise(&late));
        let f = performer_continuous(&late, &[Label::GET], 5);
        assert_eq!(f[0].t, 0.0);
        assert!(f.iter().any(|f| f.label == Some(Label::GET)));
    }

    #[test]
    fn recordings_drop_frames_and_lose_hands_but_stay_readable() {
        let frames = continuous(&SESSION, 3);
        let n_expected = (frames.last().unwrap().t * FPS).round() as usize + 1;
        assert!(frames.len() < n_expected, "some frames are dropped");
        assert!(frames
            .iter()
            .any(|f| f.joints[1].is_none() || f.joints[2].is_none()));
        let rec = parse_native(Path::new("s.csv"), &to_native_csv(&frames)).unwrap();
        assert!(
            rec.gaps.is_empty(),
            "losses are short enough to interpolate"
        );
        for l in SESSION {
            assert!(rec.frames.iter().any(|f| f.label == Some(l)));
        }
    }
}
