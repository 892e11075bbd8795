//! Curves, summary and plots of an experiment (SPEC §6).

use crate::stats::moving_average;
use std::fmt::Write as _;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::Serialize;

use super::{AgentRun, ConditionRun};
use crate::plot::{self, DrawResult};
use crate::world::Outcome;

/// The two-sided 95% quantile of Student's t with `df` degrees of freedom: exact to three
/// decimals for df ≤ 5, the Cornish–Fisher expansion around z = 1.96 beyond (Abramowitz and
/// Stegun 26.7.5), which is within 0.001 of the tables from df = 6 on.
pub fn t95(df: usize) -> f64 {
    const SMALL: [f64; 5] = [12.706, 4.303, 3.182, 2.776, 2.571];
    match df {
        0 => f64::INFINITY,
        1..=5 => SMALL[df - 1],
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let n = df as f64;
            let g1 = (z.powi(3) + z) / 4.0;
            let g2 = (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / 96.0;
            let g3 = (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z) / 384.0;
            let g4 = (79.0 * z.powi(9) + 776.0 * z.powi(7) + 1482.0 * z.powi(5)
                - 1920.0 * z.powi(3)
                - 945.0 * z)
                / 92160.0;
            z + g1 / n + g2 / n.powi(2) + g3 / n.powi(3) + g4 / n.powi(4)
        }
    }
}

/// Half-width of the 95% interval of a mean of `n` values with standard deviation `sd`.
fn ci95(sd: f64, n: usize) -> f64 {
    if n < 2 {
        0.0
    } else {
        t95(n - 1) * sd / (n as f64).sqrt()
    }
}

/// The per-episode curve of one condition.
#[derive(Clone, Debug, Serialize)]
pub struct Curve {
    pub condition: String,
    pub mean: Vec<f64>,
    pub sd: Vec<f64>,
    /// Half-width of the 95% interval of the mean.
    pub ci95: Vec<f64>,
    /// Trailing moving average of `mean`.
    pub smoothed: Vec<f64>,
    /// The same moving average of `ci95`, for the plotted band.
    pub smoothed_ci95: Vec<f64>,
}

/// One row of the summary table.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub condition: String,
    pub theta_min: f64,
    pub agents: usize,
    pub episodes: usize,
    /// Mean over agents of each agent's mean reward in the last `tail` episodes.
    pub final_reward: f64,
    pub final_ci95: f64,
    pub tail: usize,
    /// First episode (1-based) at which the smoothed curve reaches `level`.
    pub first_reaching_level: Option<usize>,
    pub level: f64,
    pub success_rate: f64,
    pub failure_rate: f64,
    pub truncation_rate: f64,
    /// Share of steps that followed advice.
    pub advised_rate: f64,
}

fn mean_sd(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let mean = xs.clone().sum::<f64>() / n;
    let var = if n > 1.0 {
        xs.map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

pub fn curve(run: &ConditionRun, window: usize) -> Curve {
    let episodes = run.agents.first().map_or(0, |a| a.rewards.len());
    let (mut mean, mut sd, mut ci95) = (Vec::new(), Vec::new(), Vec::new());
    for e in 0..episodes {
        let (m, s) = mean_sd(run.agents.iter().map(|a| a.rewards[e]));
        mean.push(m);
        sd.push(s);
        ci95.push(self::ci95(s, run.agents.len()));
    }
    Curve {
        condition: run.name.clone(),
        smoothed: moving_average(&mean, window),
        smoothed_ci95: moving_average(&ci95, window),
        mean,
        sd,
        ci95,
    }
}

pub fn summary(run: &ConditionRun, curve: &Curve, tail: usize, level: f64) -> Summary {
    let episodes = curve.mean.len();
    let tail = tail.min(episodes).max(1);
    let finals = run.agents.iter().map(|a| final_reward(a, tail));
    let (final_reward, sd) = mean_sd(finals);
    let total = (run.agents.len() * episodes) as f64;
    let rate = |o: Outcome| {
        run.agents
            .iter()
            .flat_map(|a| &a.outcomes)
            .filter(|&&x| x == o)
            .count() as f64
            / total
    };
    let steps: u64 = run.agents.iter().map(|a| a.steps).sum();
    let advised: u64 = run.agents.iter().map(|a| a.advised_steps).sum();
    Summary {
        condition: run.name.clone(),
        theta_min: run.theta_min,
        agents: run.agents.len(),
        episodes,
        final_reward,
        final_ci95: ci95(sd, run.agents.len()),
        tail,
        first_reaching_level: curve
            .smoothed
            .iter()
            .position(|&v| v >= level)
            .map(|i| i + 1),
        level,
        success_rate: rate(Outcome::Success),
        failure_rate: rate(Outcome::Failure),
        truncation_rate: rate(Outcome::Truncated),
        advised_rate: advised as f64 / steps.max(1) as f64,
    }
}

/// An agent's mean reward over its last `tail` episodes.
pub fn final_reward(agent: &AgentRun, tail: usize) -> f64 {
    let n = agent.rewards.len();
    let tail = tail.min(n).max(1);
    agent.rewards[n - tail..].iter().sum::<f64>() / tail as f64
}

/// The first episode (1-based) at which an agent's own moving average over `window` episodes
/// reaches `level`; an agent that never does counts as one episode past the end (censored).
pub fn episodes_to_level(agent: &AgentRun, window: usize, level: f64) -> usize {
    moving_average(&agent.rewards, window)
        .iter()
        .position(|&v| v >= level)
        .map_or(agent.rewards.len() + 1, |i| i + 1)
}

/// A paired difference over agents (agent a of one condition against agent a of the other:
/// same seeds), its 95% interval, and whether the interval excludes 0.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Difference {
    pub mean: f64,
    pub ci95: f64,
    pub significant: bool,
}

impl Difference {
    /// The mean of paired differences and its 95 % interval.
    pub fn of(diffs: impl Iterator<Item = f64> + Clone) -> Difference {
        let n = diffs.clone().count();
        let (mean, sd) = mean_sd(diffs);
        let ci95 = ci95(sd, n);
        Difference {
            mean,
            ci95,
            significant: n > 1 && mean.abs() > ci95,
        }
    }
}

/// Condition `b` against condition `a`, agent by agent: `b − a`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Paired {
    pub a: String,
    pub b: String,
    /// Difference of final reward (positive: b collects more).
    pub final_reward: Difference,
    /// Difference of episodes to reach the level (negative: b learns faster).
    pub episodes_to_level: Difference,
}

/// Condition `b` against condition `a`, paired by agent.
pub fn pair(a: &ConditionRun, b: &ConditionRun, tail: usize, window: usize, level: f64) -> Paired {
    let pairs = a.agents.iter().zip(&b.agents);
    Paired {
        a: a.name.clone(),
        b: b.name.clone(),
        final_reward: Difference::of(
            pairs
                .clone()
                .map(|(x, y)| final_reward(y, tail) - final_reward(x, tail)),
        ),
        episodes_to_level: Difference::of(pairs.map(|(x, y)| {
            episodes_to_level(y, window, level) as f64 - episodes_to_level(x, window, level) as f64
        })),
    }
}

/// Every pair of conditions (each later one against each earlier one), paired by agent.
pub fn paired(runs: &[ConditionRun], tail: usize, window: usize, level: f64) -> Vec<Paired> {
    let mut out = Vec::new();
    for (i, a) in runs.iter().enumerate() {
        for b in &runs[i + 1..] {
            out.push(pair(a, b, tail, window, level));
        }
    }
    out
}

/// The paired differences as a table for the terminal and the report.
pub fn paired_table(rows: &[Paired]) -> String {
    let width = rows
        .iter()
        .map(|r| r.a.len().max(r.b.len()))
        .max()
        .unwrap_or(1);
    let mut s = format!(
        "{:<width$}  {:<width$}  {:>22}  {:>22}\n",
        "b", "− a", "Δ final reward", "Δ episodes to level"
    );
    let cell = |d: &Difference, digits: usize| {
        format!(
            "{:>+8.digits$} ± {:<8.digits$} {}",
            d.mean,
            d.ci95,
            if d.significant { "*" } else { " " }
        )
    };
    for r in rows {
        writeln!(
            s,
            "{:<width$}  {:<width$}  {:>22}  {:>22}",
            r.b,
            r.a,
            cell(&r.final_reward, 3),
            cell(&r.episodes_to_level, 1)
        )
        .expect("writing to a String cannot fail");
    }
    s.push_str(
        "paired by agent (same seeds), b − a, ± 95% interval; * the interval excludes 0; an agent that never reaches the level counts as one episode past the end\n",
    );
    s
}

/// `curves.csv`: `episode,condition,mean,sd,ci95,smoothed`, one row per episode and condition.
pub fn curves_csv(curves: &[Curve]) -> String {
    // A CSV writer: a condition's name (a profile's) may hold commas or quotes.
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let row = |w: &mut csv::Writer<Vec<u8>>, fields: &[&str]| {
        w.write_record(fields)
            .expect("writing to memory cannot fail")
    };
    row(
        &mut w,
        &["episode", "condition", "mean", "sd", "ci95", "smoothed"],
    );
    for c in curves {
        for e in 0..c.mean.len() {
            let f = |x: f64| format!("{x:.6}");
            row(
                &mut w,
                &[
                    &(e + 1).to_string(),
                    &c.condition,
                    &f(c.mean[e]),
                    &f(c.sd[e]),
                    &f(c.ci95[e]),
                    &f(c.smoothed[e]),
                ],
            );
        }
    }
    String::from_utf8(w.into_inner().expect("writing to memory cannot fail"))
        .expect("the fields are UTF-8")
}

/// The summary as a table for the terminal.
pub fn table(rows: &[Summary]) -> String {
    let width = rows
        .iter()
        .map(|r| r.condition.len())
        .max()
        .unwrap_or(9)
        .max(9);
    let mut s = format!(
        "{:<width$}  {:>5}  {:>16}  {:>8}  {:>7}  {:>7}  {:>7}  {:>7}\n",
        "condition", "θmin", "final reward", "reaches", "success", "failure", "trunc.", "advised"
    );
    for r in rows {
        let reach = r
            .first_reaching_level
            .map_or("never".to_string(), |e| e.to_string());
        writeln!(
            s,
            "{:<width$}  {:>5.2}  {:>7.3} ± {:<6.3}  {:>8}  {:>6.1}%  {:>6.1}%  {:>6.1}%  {:>6.1}%",
            r.condition,
            r.theta_min,
            r.final_reward,
            r.final_ci95,
            reach,
            100.0 * r.success_rate,
            100.0 * r.failure_rate,
            100.0 * r.truncation_rate,
            100.0 * r.advised_rate,
        )
        .expect("writing to a String cannot fail");
    }
    if let Some(r) = rows.first() {
        writeln!(
            s,
            "final reward: mean of the last {} episodes, ± 95% interval over {} agents; reaches: first episode whose smoothed reward is ≥ {}",
            r.tail, r.agents, r.level
        )
        .expect("writing to a String cannot fail");
    }
    s
}

/// Draws the smoothed curves with their 95% bands.
struct Rewards<'a> {
    curves: &'a [Curve],
    title: &'a str,
}

impl plot::Figure for Rewards<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        draw(root, self.curves, self.title)
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    title: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let episodes = curves
        .iter()
        .map(|c| c.mean.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let lo = curves
        .iter()
        .flat_map(|c| c.smoothed.iter().zip(&c.smoothed_ci95).map(|(m, h)| m - h))
        .fold(f64::INFINITY, f64::min)
        .max(-2.0);
    let hi = curves
        .iter()
        .flat_map(|c| c.smoothed.iter().zip(&c.smoothed_ci95).map(|(m, h)| m + h))
        .fold(f64::NEG_INFINITY, f64::max)
        .min(1.0);
    let (lo, hi) = if lo < hi {
        (lo - 0.05, hi + 0.05)
    } else {
        (-1.0, 1.0)
    };
    let mut chart = plot::chart(root, title, 22)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(1..episodes, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc("reward per episode (smoothed mean)")
        .light_line_style(RGBColor(236, 236, 236))
        .y_label_formatter(&|v| format!("{:.1}", if v.abs() < 1e-9 { 0.0 } else { *v }))
        .draw()?;
    for (i, c) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        let upper = c.smoothed.iter().zip(&c.smoothed_ci95).map(|(m, h)| m + h);
        let lower = c.smoothed.iter().zip(&c.smoothed_ci95).map(|(m, h)| m - h);
        let band: Vec<(usize, f64)> = upper
            .enumerate()
            .map(|(e, v)| (e + 1, v))
            .chain(lower.enumerate().map(|(e, v)| (e + 1, v)).rev())
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(
            band,
            color.mix(0.18).filled(),
        )))?;
        chart
            .draw_series(LineSeries::new(
                c.smoothed.iter().enumerate().map(|(e, &v)| (e + 1, v)),
                color.stroke_width(2),
            ))?
            .label(c.condition.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// Writes `rewards.svg` and `rewards.png` into `dir`.
pub fn plots(dir: &Path, curves: &[Curve], title: &str) -> Result<(), String> {
    plot::svg_and_png(&Rewards { curves, title }, &dir.join("rewards"), (960, 600))
        .map(drop)
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_of(rewards: &[&[f64]]) -> ConditionRun {
        ConditionRun {
            name: "c".into(),
            theta_min: 0.25,
            ids: (0..rewards.len()).collect(),
            agents: rewards
                .iter()
                .map(|r| AgentRun {
                    rewards: r.to_vec(),
                    outcomes: r
                        .iter()
                        .map(|&x| {
                            if x > 0.0 {
                                Outcome::Success
                            } else {
                                Outcome::Truncated
                            }
                        })
                        .collect(),
                    advised_steps: 1,
                    steps: 4,
                })
                .collect(),
        }
    }

    #[test]
    fn curve_and_summary_statistics() {
        let run = run_of(&[&[-1.0, 0.0, 1.0], &[-1.0, 1.0, 0.5]]);
        let c = curve(&run, 2);
        assert_eq!(c.mean, vec![-1.0, 0.5, 0.75]);
        assert!((c.sd[1] - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((c.ci95[1] - 12.706 * 0.5f64.sqrt() / 2f64.sqrt()).abs() < 1e-12);
        let s = summary(&run, &c, 2, 0.6);
        assert!((s.final_reward - 0.625).abs() < 1e-12);
        assert_eq!(s.first_reaching_level, Some(3));
        assert!((s.success_rate - 0.5).abs() < 1e-12);
        assert!((s.advised_rate - 0.25).abs() < 1e-12);
        let csv = curves_csv(&[c]);
        assert_eq!(csv.lines().count(), 4);
        assert!(csv.starts_with("episode,condition,mean,sd,ci95,smoothed\n1,c,-1.000000,"));
    }

    #[test]
    fn a_condition_named_with_commas_and_quotes_stays_one_csv_field() {
        let mut c = curve(&run_of(&[&[-1.0, 0.5]]), 1);
        c.condition = "kind, \"patient\" trainer".into();
        let text = curves_csv(&[c]);
        let mut r = csv::Reader::from_reader(text.as_bytes());
        assert_eq!(r.headers().unwrap().len(), 6);
        let rows: Vec<_> = r.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 2);
        for row in rows {
            assert_eq!(row.len(), 6, "{row:?}");
            assert_eq!(&row[1], "kind, \"patient\" trainer");
        }
    }

    #[test]
    fn t_quantiles_match_the_tables() {
        for (df, t) in [
            (1, 12.706),
            (5, 2.571),
            (6, 2.447),
            (10, 2.228),
            (30, 2.042),
            (99, 1.984),
        ] {
            assert!((t95(df) - t).abs() < 1e-3, "df {df}: {}", t95(df));
        }
    }

    #[test]
    fn paired_differences_are_agent_by_agent() {
        // b is a + 0.5 for every agent: the difference has no spread and is significant,
        // although the two conditions' own intervals overlap.
        let a = run_of(&[&[-1.0, 0.0, 1.0], &[-1.0, 1.0, -0.5], &[0.0, -1.0, 0.2]]);
        let mut b = run_of(&[&[-0.5, 0.5, 1.5], &[-0.5, 1.5, 0.0], &[0.5, -0.5, 0.7]]);
        b.name = "b".into();
        let p = &paired(&[a.clone(), b], 1, 1, 0.9)[0];
        assert_eq!((p.a.as_str(), p.b.as_str()), ("c", "b"));
        assert!((p.final_reward.mean - 0.5).abs() < 1e-12);
        assert!(p.final_reward.ci95 < 1e-12 && p.final_reward.significant);
        // Reaching 0.9: a's agents at 3, 2, never (4); b's at 3, 2, never (4).
        assert_eq!(p.episodes_to_level.mean, 0.0);
        assert!(!p.episodes_to_level.significant);
        let same = &paired(&[a.clone(), a], 1, 1, 0.9)[0];
        assert!(!same.final_reward.significant);
        assert!(paired_table(std::slice::from_ref(p)).contains("+0.500 ± 0.000    *"));
    }

    #[test]
    fn plots_are_written_as_svg_and_png() {
        let dir = tempfile::tempdir().unwrap();
        let run = run_of(&[&[-1.0, 0.0, 1.0, 0.2], &[-1.0, 1.0, 0.5, 0.3]]);
        plots(dir.path(), &[curve(&run, 2)], "test").unwrap();
        let svg = std::fs::read_to_string(dir.path().join("rewards.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("episode"));
        let png = std::fs::read(dir.path().join("rewards.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
