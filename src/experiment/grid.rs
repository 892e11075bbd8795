//! Where fusion helps: speech accuracy × gesture accuracy. Each channel of a cell is the
//! committed pool's channel made as often right as the cell says: every meant class gets
//! `repetitions` recognitions, that share of them right, with confidences resampled from the
//! committed pool's right answers; the others name the other advice classes in turn (as evenly as
//! their number allows), with confidences resampled from the pool's wrong answers (or its right ones when it has none: then
//! a wrong answer looks as sure as a right one). At every cell speech alone, gesture alone and
//! multimodal advice by each fusion method run with the same agent seeds and aligned trainer
//! draws (advice at the same steps, the same repetition of a shared channel), and multimodal is
//! compared, agent by agent, with the better of the two channels alone.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::condition::Condition;
use super::pool::{Channel, Pool, PoolError, Pools};
use super::report::{self, Difference};
use super::trainer::{RecognitionPool, RecordedTrainer, Way, DEFAULT_ADVICE_RATE};
use super::ConditionRun;
use crate::advice::{Confidence, Label, Recognition};
use crate::fusion::reliability::{Evaluation, Reliability};
use crate::fusion::{Fuser, Method};
use crate::plot::{self, DrawResult};

/// The most accuracies along one axis.
pub const MAX_STEPS: usize = 21;
/// The most recognitions per class of a grid channel.
pub const MAX_REPETITIONS: usize = 1000;

/// The cell nearest the paper's Fig. 7 (speech, gesture accuracy): speech heard one `get` as
/// `go home` and the rest right, gesture read `still` on some occasions and the rest right. The
/// paper gives no counts; both channels are mostly but not always right, which on the default
/// grid is the highest accuracy below 1 for both.
pub const PAPER_FIG7: (f64, f64) = (0.9, 0.9);

/// Which cells, methods and channels a grid runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSpec {
    /// Speech accuracies (rows).
    pub speech: Vec<f64>,
    /// Gesture accuracies (columns).
    pub gesture: Vec<f64>,
    /// Fusion methods of the multimodal conditions, each compared with the better channel.
    pub methods: Vec<Method>,
    /// Recognitions per meant class of each grid channel.
    pub repetitions: usize,
}

impl Default for GridSpec {
    /// 0.5 to 1 in steps of 0.1 for both channels; the paper's model and neuron beside the
    /// reliability method.
    fn default() -> Self {
        let steps: Vec<f64> = (5..=10).map(|k| f64::from(k) / 10.0).collect();
        GridSpec {
            speech: steps.clone(),
            gesture: steps,
            methods: vec![Method::Model, Method::Neuron, Method::Reliability],
            repetitions: 60,
        }
    }
}

impl GridSpec {
    /// Checks the spec once: accuracies in [0, 1], distinct, 1 to [`MAX_STEPS`] per axis;
    /// methods distinct and at least one; repetitions 1 to [`MAX_REPETITIONS`].
    pub fn check(&self) -> Result<(), String> {
        for (name, axis) in [("speech", &self.speech), ("gesture", &self.gesture)] {
            if axis.is_empty() || axis.len() > MAX_STEPS {
                return Err(format!(
                    "{name} accuracies: {} given, expected 1 to {MAX_STEPS}",
                    axis.len()
                ));
            }
            if let Some(a) = axis.iter().find(|a| !(0.0..=1.0).contains(*a)) {
                return Err(format!("{name} accuracy {a}: expected a number in [0, 1]"));
            }
            if let Some((_, a)) = axis
                .iter()
                .enumerate()
                .find(|(i, a)| axis[..*i].contains(a))
            {
                return Err(format!("{name} accuracy {a} given twice"));
            }
        }
        if self.methods.is_empty() {
            return Err("no fusion method given".into());
        }
        if let Some(m) = self
            .methods
            .iter()
            .enumerate()
            .find(|(i, m)| self.methods[..*i].contains(m))
        {
            return Err(format!("fusion method {} given twice", m.1));
        }
        if !(1..=MAX_REPETITIONS).contains(&self.repetitions) {
            return Err(format!(
                "{} repetitions: expected 1 to {MAX_REPETITIONS}",
                self.repetitions
            ));
        }
        Ok(())
    }

    /// The cell nearest `(speech, gesture)`: its row and column.
    pub fn nearest(&self, (speech, gesture): (f64, f64)) -> (usize, usize) {
        let near = |axis: &[f64], x: f64| {
            (0..axis.len())
                .min_by(|&i, &j| (axis[i] - x).abs().total_cmp(&(axis[j] - x).abs()))
                .expect("a checked axis is not empty")
        };
        (near(&self.speech, speech), near(&self.gesture, gesture))
    }
}

fn speech_name(a: f64) -> String {
    format!("speech@{a}")
}

fn gesture_name(b: f64) -> String {
    format!("gesture@{b}")
}

fn multimodal_name(a: f64, b: f64, m: Method) -> String {
    format!("multimodal@{a},{b}:method={m}")
}

/// A channel of the grid: the recognitions of `real`'s channel, right `accuracy` of the time.
pub fn channel(
    real: &Pool,
    accuracy: f64,
    repetitions: usize,
    rng: &mut ChaCha8Rng,
) -> Vec<(Label, Recognition)> {
    let (right, wrong): (Vec<Confidence>, Vec<Confidence>) = {
        let (r, w): (Vec<_>, Vec<_>) = real
            .items
            .iter()
            .filter(|i| i.meant.is_advice())
            .partition(|i| i.recognition.label == i.meant);
        let conf =
            |v: Vec<&super::pool::Item>| v.iter().map(|i| i.recognition.confidence).collect();
        (conf(r), conf(w))
    };
    let wrong = if wrong.is_empty() { &right } else { &wrong };
    let draw = |v: &[Confidence], rng: &mut ChaCha8Rng| v[rng.random_range(0..v.len())];
    let n_right = (accuracy * repetitions as f64).round() as usize;
    let mut out = Vec::with_capacity(Label::ADVICE.len() * repetitions);
    for meant in Label::ADVICE {
        let others: Vec<Label> = Label::ADVICE.into_iter().filter(|&l| l != meant).collect();
        // The wrong answers go round the other classes from a random one: as evenly as their
        // number allows, so no cell's channel happens to err only in harmless ways.
        let offset = rng.random_range(0..others.len());
        for k in 0..repetitions {
            let (label, confidence) = if k < n_right {
                (meant, draw(&right, rng))
            } else {
                let turn = (offset + k - n_right) % others.len();
                (others[turn], draw(wrong, rng))
            };
            let mut scores = [0.0; 8];
            scores[label.index()] = confidence.value();
            out.push((
                meant,
                Recognition {
                    label,
                    confidence,
                    scores,
                },
            ));
        }
    }
    out
}

/// The seed of one grid channel: the experiment's, the channel's and the accuracy's.
fn channel_seed(seed: u64, which: Channel, accuracy: f64) -> u64 {
    let tag = match which {
        Channel::Speech => 1,
        Channel::Gesture => 2,
    };
    super::mix(seed ^ super::mix(tag ^ accuracy.to_bits().rotate_left(7)))
}

/// Every condition of the grid, in a fixed order: speech alone at each speech accuracy,
/// gesture alone at each gesture accuracy, then each cell's multimodal conditions, one per
/// method. Speech alone does not depend on the gesture accuracy (nor gesture on speech's), so
/// it runs once per row and is the same for every cell of it.
pub fn conditions(spec: &GridSpec, pools: &Pools, seed: u64) -> Result<Vec<Condition>, PoolError> {
    let (real_s, real_g) = (pools.speech(None)?, pools.gesture(None)?);
    let make = |real: &Pool, which, a: f64| {
        let mut rng = ChaCha8Rng::seed_from_u64(channel_seed(seed, which, a));
        channel(real, a, spec.repetitions, &mut rng)
    };
    let speech: Vec<_> = spec
        .speech
        .iter()
        .map(|&a| make(&real_s, Channel::Speech, a))
        .collect();
    let gesture: Vec<_> = spec
        .gesture
        .iter()
        .map(|&b| make(&real_g, Channel::Gesture, b))
        .collect();
    let pool = |items: &[(Label, Recognition)]| RecognitionPool::new(items.iter().copied());
    let trainer = |way, s, g, fuser| {
        let mut t = RecordedTrainer::single(way, DEFAULT_ADVICE_RATE, s, g, fuser);
        t.aligned = true;
        Arc::new(t)
    };
    let single = |name: String, way, s, g| Condition {
        name,
        theta_min: None,
        trainer: trainer(way, s, g, Fuser::new(Method::Model)),
    };
    let mut out = Vec::new();
    for (a, items) in spec.speech.iter().zip(&speech) {
        out.push(single(
            speech_name(*a),
            Way::Speech,
            Some(pool(items)),
            None,
        ));
    }
    for (b, items) in spec.gesture.iter().zip(&gesture) {
        out.push(single(
            gesture_name(*b),
            Way::Gesture,
            None,
            Some(pool(items)),
        ));
    }
    for (a, s) in spec.speech.iter().zip(&speech) {
        for (b, g) in spec.gesture.iter().zip(&gesture) {
            for &m in &spec.methods {
                let fuser = match m {
                    Method::Reliability => Fuser::with_reliability(Reliability::new(
                        Evaluation::of(s.iter().copied()),
                        Evaluation::of(g.iter().copied()),
                    )),
                    m => Fuser::new(m),
                };
                out.push(Condition {
                    name: multimodal_name(*a, *b, m),
                    theta_min: None,
                    trainer: trainer(Way::Both, Some(pool(s)), Some(pool(g)), fuser),
                });
            }
        }
    }
    Ok(out)
}

/// A channel alone at one cell: its final reward and episodes to the level.
#[derive(Clone, Debug, Serialize)]
pub struct Alone {
    pub final_reward: f64,
    pub final_ci95: f64,
    /// Mean over agents of the first episode each agent's moving average reaches the level.
    pub episodes_to_level: f64,
    pub advised_rate: f64,
}

/// One fusion method at one cell, against the better channel alone.
#[derive(Clone, Debug, Serialize)]
pub struct Fused {
    pub method: Method,
    pub final_reward: f64,
    pub final_ci95: f64,
    pub episodes_to_level: f64,
    pub advised_rate: f64,
    /// Multimodal − the channel with the higher final reward, paired by agent.
    pub vs_better_final_reward: Difference,
    /// Which channel that was.
    pub better_final: Channel,
    /// Multimodal − the channel that reached the level sooner, paired by agent (negative:
    /// multimodal learns faster).
    pub vs_better_episodes: Difference,
    pub better_episodes: Channel,
}

/// One cell of the grid.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    pub speech_accuracy: f64,
    pub gesture_accuracy: f64,
    pub speech: Alone,
    pub gesture: Alone,
    pub fused: Vec<Fused>,
}

/// The grid's cells, row by row (speech accuracy), from the runs of [`conditions`].
pub fn cells(
    spec: &GridSpec,
    runs: &[ConditionRun],
    tail: usize,
    window: usize,
    level: f64,
) -> Result<Vec<Cell>, String> {
    let find = |name: String| {
        runs.iter()
            .find(|r| r.name == name)
            .ok_or_else(|| format!("the grid's condition {name} did not run"))
    };
    let alone = |r: &ConditionRun| {
        let finals: Vec<f64> = r
            .agents
            .iter()
            .map(|a| report::final_reward(a, tail))
            .collect();
        let d = Difference::of(finals.iter().copied());
        Alone {
            final_reward: d.mean,
            final_ci95: d.ci95,
            episodes_to_level: mean(
                r.agents
                    .iter()
                    .map(|a| report::episodes_to_level(a, window, level) as f64),
            ),
            advised_rate: advised(r),
        }
    };
    let mut out = Vec::new();
    for &a in &spec.speech {
        let s = find(speech_name(a))?;
        for &b in &spec.gesture {
            let g = find(gesture_name(b))?;
            let (sa, ga) = (alone(s), alone(g));
            let (better_final, bf) = if ga.final_reward > sa.final_reward {
                (Channel::Gesture, g)
            } else {
                (Channel::Speech, s)
            };
            let (better_episodes, be) = if ga.episodes_to_level < sa.episodes_to_level {
                (Channel::Gesture, g)
            } else {
                (Channel::Speech, s)
            };
            let mut fused = Vec::new();
            for &m in &spec.methods {
                let f = find(multimodal_name(a, b, m))?;
                let fa = alone(f);
                fused.push(Fused {
                    method: m,
                    final_reward: fa.final_reward,
                    final_ci95: fa.final_ci95,
                    episodes_to_level: fa.episodes_to_level,
                    advised_rate: fa.advised_rate,
                    vs_better_final_reward: report::pair(bf, f, tail, window, level).final_reward,
                    better_final,
                    vs_better_episodes: report::pair(be, f, tail, window, level).episodes_to_level,
                    better_episodes,
                });
            }
            out.push(Cell {
                speech_accuracy: a,
                gesture_accuracy: b,
                speech: sa,
                gesture: ga,
                fused,
            });
        }
    }
    Ok(out)
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (n, sum) = xs.fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    sum / n.max(1) as f64
}

fn advised(r: &ConditionRun) -> f64 {
    let steps: u64 = r.agents.iter().map(|a| a.steps).sum();
    let advised: u64 = r.agents.iter().map(|a| a.advised_steps).sum();
    advised as f64 / steps.max(1) as f64
}

/// How one method fared over the grid: cells where multimodal was significantly better than
/// the better channel, not significantly different, or significantly worse.
#[derive(Clone, Debug, Default, Serialize, PartialEq, Eq)]
pub struct Tally {
    pub better: usize,
    pub tie: usize,
    pub worse: usize,
}

/// Per method, the tally of final reward and of episodes to the level over `cells`.
pub fn tallies(spec: &GridSpec, cells: &[&Cell]) -> Vec<(Method, Tally, Tally)> {
    let count = |t: &mut Tally, d: &Difference, better_is_higher: bool| match (
        d.significant,
        (d.mean > 0.0) == better_is_higher,
    ) {
        (false, _) => t.tie += 1,
        (true, true) => t.better += 1,
        (true, false) => t.worse += 1,
    };
    spec.methods
        .iter()
        .enumerate()
        .map(|(k, &m)| {
            let (mut fr, mut ep) = (Tally::default(), Tally::default());
            for c in cells {
                count(&mut fr, &c.fused[k].vs_better_final_reward, true);
                count(&mut ep, &c.fused[k].vs_better_episodes, false);
            }
            (m, fr, ep)
        })
        .collect()
}

/// Cells where both channels err 20 % of the time or more.
pub fn both_err(cells: &[Cell]) -> Vec<&Cell> {
    cells
        .iter()
        .filter(|c| c.speech_accuracy <= 0.8 + 1e-9 && c.gesture_accuracy <= 0.8 + 1e-9)
        .collect()
}

/// The grid as text: per method, a row per speech accuracy and a column per gesture accuracy
/// of Δ final reward (multimodal − better channel), `*` where the interval excludes 0.
pub fn table(spec: &GridSpec, cells: &[Cell]) -> String {
    let mut s = String::new();
    let all: Vec<&Cell> = cells.iter().collect();
    let tally = tallies(spec, &all);
    let hard = tallies(spec, &both_err(cells));
    for (k, m) in spec.methods.iter().enumerate() {
        writeln!(
            s,
            "multimodal ({m}) − better channel alone, Δ final reward; rows speech, columns gesture accuracy"
        )
        .expect("writing to a String cannot fail");
        s.push_str("speech\\gesture");
        for b in &spec.gesture {
            write!(s, " {b:>9.2}").expect("writing to a String cannot fail");
        }
        s.push('\n');
        for (i, a) in spec.speech.iter().enumerate() {
            write!(s, "{a:>14.2}").expect("writing to a String cannot fail");
            for j in 0..spec.gesture.len() {
                let d = &cells[i * spec.gesture.len() + j].fused[k].vs_better_final_reward;
                write!(
                    s,
                    " {:>+8.3}{}",
                    d.mean,
                    if d.significant { '*' } else { ' ' }
                )
                .expect("writing to a String cannot fail");
            }
            s.push('\n');
        }
        let (_, fr, ep) = &tally[k];
        let (_, hfr, hep) = &hard[k];
        writeln!(
            s,
            "  final reward: better {} / tie {} / worse {} of {} cells ({} / {} / {} of {} where both err ≥ 20 %); \
             episodes to level: {} / {} / {} ({} / {} / {})\n",
            fr.better, fr.tie, fr.worse, cells.len(), hfr.better, hfr.tie, hfr.worse,
            both_err(cells).len(), ep.better, ep.tie, ep.worse, hep.better, hep.tie, hep.worse
        )
        .expect("writing to a String cannot fail");
    }
    s
}

/// The cell nearest the paper's Fig. 7, against the paper's Fig. 9.
pub fn fig7_cell_text(cell: &Cell, level: f64) -> String {
    let mut s = format!(
        "cell nearest the paper's Fig. 7: speech {:.2}, gesture {:.2} accurate\n\
         paper's Fig. 9: speech and gesture alone ≈ 0.3 final reward, reaching it in more than 200 episodes; multimodal ≈ 0.4, reaching 0.3 in fewer than 200\n",
        cell.speech_accuracy, cell.gesture_accuracy
    );
    let row = |s: &mut String, name: &str, f: f64, ci: f64, e: f64, adv: f64| {
        writeln!(
            s,
            "  {name:<24} final reward {f:.3} ± {ci:.3}, episodes to {level} {e:>6.1}, advised {:.1}%",
            100.0 * adv
        )
        .expect("writing to a String cannot fail");
    };
    let (sp, ge) = (&cell.speech, &cell.gesture);
    row(
        &mut s,
        "speech",
        sp.final_reward,
        sp.final_ci95,
        sp.episodes_to_level,
        sp.advised_rate,
    );
    row(
        &mut s,
        "gesture",
        ge.final_reward,
        ge.final_ci95,
        ge.episodes_to_level,
        ge.advised_rate,
    );
    for f in &cell.fused {
        row(
            &mut s,
            &format!("multimodal ({})", f.method),
            f.final_reward,
            f.final_ci95,
            f.episodes_to_level,
            f.advised_rate,
        );
        writeln!(
            s,
            "  {:<24} − better ({}): Δ final {:+.3} ± {:.3}{}, Δ episodes {:+.1} ± {:.1}{}",
            "",
            channel_name(f.better_final),
            f.vs_better_final_reward.mean,
            f.vs_better_final_reward.ci95,
            star(&f.vs_better_final_reward),
            f.vs_better_episodes.mean,
            f.vs_better_episodes.ci95,
            star(&f.vs_better_episodes),
        )
        .expect("writing to a String cannot fail");
    }
    s
}

fn star(d: &Difference) -> &'static str {
    if d.significant {
        " *"
    } else {
        ""
    }
}

fn channel_name(c: Channel) -> &'static str {
    match c {
        Channel::Speech => "speech",
        Channel::Gesture => "gesture",
    }
}

/// One method's heat maps: Δ final reward and Δ episodes to the level, side by side.
struct HeatMaps<'a> {
    spec: &'a GridSpec,
    cells: &'a [Cell],
    method: usize,
    level: f64,
}

impl plot::Figure for HeatMaps<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let m = self.spec.methods[self.method];
        let (title, body) = root.split_vertically(40);
        title.titled(
            &format!(
                "multimodal ({m}) − better channel alone, by agent; * 95 % interval excludes 0"
            ),
            ("sans-serif", 20),
        )?;
        let (left, right) = body.split_horizontally(body.dim_in_pixel().0 / 2);
        let k = self.method;
        heat_map(
            &left,
            self,
            "Δ final reward (higher: fusion better)",
            3,
            true,
            |c| &c.fused[k].vs_better_final_reward,
        )?;
        heat_map(
            &right,
            self,
            &format!("Δ episodes to {} (lower: fusion faster)", self.level),
            1,
            false,
            |c| &c.fused[k].vs_better_episodes,
        )?;
        Ok(())
    }
}

/// A diverging colour: blue where fusion is better, red where it is worse, white at 0.
fn shade(x: f64) -> RGBColor {
    let t = x.clamp(-1.0, 1.0);
    let fade = |c: f64| (255.0 * (1.0 - 0.8 * t.abs()) + c * 0.8 * t.abs()) as u8;
    if t >= 0.0 {
        RGBColor(fade(40.0), fade(90.0), fade(200.0))
    } else {
        RGBColor(fade(200.0), fade(40.0), fade(40.0))
    }
}

fn heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    grid: &HeatMaps,
    title: &str,
    digits: usize,
    higher_is_better: bool,
    value: impl Fn(&Cell) -> &Difference,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let spec = grid.spec;
    let (rows, cols) = (spec.speech.len(), spec.gesture.len());
    let scale = grid
        .cells
        .iter()
        .map(|c| value(c).mean.abs())
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let mut chart = plot::chart(area, title, 16)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..cols as f64, 0.0..rows as f64)?;
    let axis = |v: &f64, axis: &[f64]| {
        let i = v.floor() as usize;
        if (v - v.floor() - 0.5).abs() < 1e-6 && i < axis.len() {
            format!("{:.2}", axis[i])
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("gesture accuracy")
        .y_desc("speech accuracy")
        .x_labels(2 * cols + 1)
        .y_labels(2 * rows + 1)
        .x_label_formatter(&|v| axis(v, &spec.gesture))
        .y_label_formatter(&|v| axis(v, &spec.speech))
        .draw()?;
    for (i, _) in spec.speech.iter().enumerate() {
        for j in 0..cols {
            let d = value(&grid.cells[i * cols + j]);
            let good = if higher_is_better { d.mean } else { -d.mean };
            let (x, y) = (j as f64, i as f64);
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                shade(good / scale).filled(),
            )))?;
            if d.significant {
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x + 0.04, y + 0.04), (x + 0.96, y + 0.96)],
                    BLACK.stroke_width(3),
                )))?;
            }
            let text = format!(
                "{:+.digits$}{}",
                d.mean,
                if d.significant { "*" } else { "" }
            );
            let centred = ("sans-serif", 14)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center));
            chart.draw_series(std::iter::once(Text::new(
                text,
                (x + 0.5, y + 0.5),
                centred,
            )))?;
        }
    }
    Ok(())
}

/// Writes `grid-METHOD.svg` and `grid-METHOD.png` for every method into `dir`; returns them.
pub fn plots(
    dir: &Path,
    spec: &GridSpec,
    cells: &[Cell],
    level: f64,
) -> Result<Vec<std::path::PathBuf>, plot::PlotError> {
    let mut files = Vec::new();
    for (k, m) in spec.methods.iter().enumerate() {
        let fig = HeatMaps {
            spec,
            cells,
            method: k,
            level,
        };
        let size = (
            (260 + 2 * 90 * spec.gesture.len()).max(1000) as u32,
            (150 + 60 * spec.speech.len()) as u32,
        );
        files.extend(plot::svg_and_png(
            &fig,
            &dir.join(format!("grid-{m}")),
            size,
        )?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_channel_is_right_as_often_as_asked_with_the_pools_confidences() {
        let pools = Pools::bundled();
        let real = pools.speech(None).unwrap();
        for a in [0.5, 0.7, 1.0] {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let items = channel(&real, a, 60, &mut rng);
            let e = Evaluation::of(items.iter().copied());
            assert!((e.accuracy() - a).abs() < 1e-12, "{a}: {}", e.accuracy());
            assert_eq!(items.len(), 420);
            // Each class's wrong answers are spread evenly over the six others.
            for (m, row) in Label::ADVICE.into_iter().zip(&e.confusion) {
                let wrong: Vec<u32> = Label::ADVICE
                    .into_iter()
                    .filter(|&l| l != m)
                    .map(|l| row[l.index()])
                    .collect();
                let n = (60.0 * (1.0 - a)).round() as u32 / 6;
                assert_eq!(wrong, vec![n; 6], "{a} {m}");
            }
            assert!(items.iter().all(|(_, r)| r.label.is_advice()));
        }
        // Wrong answers take the confidences of the pool's wrong answers (all below 0.9).
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let items = channel(&real, 0.5, 20, &mut rng);
        assert!(items
            .iter()
            .filter(|(m, r)| r.label != *m)
            .all(|(_, r)| r.confidence.value() < 0.9));
    }

    #[test]
    fn where_both_channels_err_reliability_fusion_beats_the_better_one_alone() {
        let spec = GridSpec {
            speech: vec![0.6],
            gesture: vec![0.7],
            methods: vec![Method::Model, Method::Reliability],
            ..GridSpec::default()
        };
        let conditions = conditions(&spec, &Pools::bundled(), 0).unwrap();
        let names: Vec<&str> = conditions.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "speech@0.6",
                "gesture@0.7",
                "multimodal@0.6,0.7:method=model",
                "multimodal@0.6,0.7:method=reliability"
            ]
        );
        let settings = super::super::Settings::new(20, 200, 0);
        let runs = super::super::run(&conditions, &settings, &|| {}).unwrap();
        let cells = cells(&spec, &runs, 50, 20, 0.3).unwrap();
        let c = &cells[0];
        let reliability = &c.fused[1];
        assert_eq!(reliability.method, Method::Reliability);
        assert!(
            reliability.vs_better_final_reward.significant
                && reliability.vs_better_final_reward.mean > 0.0,
            "{c:?}"
        );
        assert_eq!(
            tallies(&spec, &[c])[1].1,
            Tally {
                better: 1,
                tie: 0,
                worse: 0
            }
        );
    }

    #[test]
    fn bad_specs_are_refused_naming_what_is_wrong() {
        assert!(GridSpec::default().check().is_ok());
        for (spec, expect) in [
            (
                GridSpec {
                    speech: vec![0.5, 1.2],
                    ..GridSpec::default()
                },
                "speech accuracy 1.2",
            ),
            (
                GridSpec {
                    gesture: vec![],
                    ..GridSpec::default()
                },
                "gesture accuracies: 0 given",
            ),
            (
                GridSpec {
                    methods: vec![Method::Model, Method::Model],
                    ..GridSpec::default()
                },
                "model given twice",
            ),
            (
                GridSpec {
                    repetitions: 0,
                    ..GridSpec::default()
                },
                "0 repetitions",
            ),
        ] {
            let e = spec.check().unwrap_err();
            assert!(e.contains(expect), "{e}");
        }
        assert_eq!(GridSpec::default().nearest(PAPER_FIG7), (4, 4));
    }
}
