//! What an experiment writes, from one place for a whole run and for merged shards alike, so
//! both give the same bytes: `curves.csv`, `summary.json`, `rewards.{svg,png}`, Fig. 7's
//! confusion matrices `fig7a.{svg,png}` (speech) and `fig7b.{svg,png}` (gesture), `report.md`;
//! and a shard's partial result `partial-K-of-N.json`, which `experiment merge` combines.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use super::grid::{self, GridSpec};
use super::pool::{Channel, Confusion, Pool};
use super::{report, ConditionRun, Shard};
use crate::advice::Label;
use crate::engine::Params;
use crate::error::InputError;
use crate::plot::{self, DrawResult};

/// The format of a partial result; merging another is refused.
const PARTIAL_VERSION: u32 = 1;

/// Everything but the agents that the outputs depend on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub agents: usize,
    pub episodes: u32,
    pub seed: u64,
    pub smooth: usize,
    pub tail: usize,
    pub level: f64,
    pub params: Params,
    /// The grid of channel accuracies this run sweeps, if it is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridSpec>,
}

impl Default for Meta {
    /// The paper's runs: 100 agents × 500 episodes, seed 0; final reward over the last 50
    /// episodes, curves smoothed over 20, the level 0.3 (Fig. 9's uni-modal reward).
    fn default() -> Self {
        Meta {
            agents: 100,
            episodes: 500,
            seed: 0,
            smooth: 20,
            tail: 50,
            level: 0.3,
            params: Params::default(),
            grid: None,
        }
    }
}

/// One of Fig. 7's confusion matrices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// File stem: `fig7a` (speech), `fig7b` (gesture), `fig7a-2` for a second speech pool, …
    pub name: String,
    pub channel: Channel,
    /// The recordings, as named on the command line or in a profile.
    pub source: String,
    pub confusion: Confusion,
}

/// Fig. 7 for every pool an experiment used, numbered in the order the pools were loaded.
pub fn figures(pools: &[std::sync::Arc<Pool>]) -> Vec<Figure> {
    let (mut speech, mut gesture) = (0, 0);
    pools
        .iter()
        .map(|p| {
            let (letter, n) = match p.channel {
                Channel::Speech => ('a', &mut speech),
                Channel::Gesture => ('b', &mut gesture),
            };
            *n += 1;
            Figure {
                name: match *n {
                    1 => format!("fig7{letter}"),
                    k => format!("fig7{letter}-{k}"),
                },
                channel: p.channel,
                source: p.source.to_string_lossy().into_owned(),
                confusion: p.confusion(),
            }
        })
        .collect()
}

/// A whole experiment's results (or a shard's part of them).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Results {
    pub meta: Meta,
    pub runs: Vec<ConditionRun>,
    pub figures: Vec<Figure>,
}

/// A shard's results, as written to `partial-K-of-N.json`.
#[derive(Serialize, Deserialize)]
struct Partial {
    format_version: u32,
    shard: Shard,
    results: Results,
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> anyhow::Result<PathBuf> {
    let p = dir.join(name);
    crate::io::write_atomic(&p, bytes)
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", p.display()))?;
    Ok(p)
}

/// The file a shard writes.
pub fn partial_name(shard: Shard) -> String {
    format!("partial-{}-of-{}.json", shard.index + 1, shard.count)
}

/// Writes a shard's partial result into `dir`.
pub fn write_partial(dir: &Path, shard: Shard, results: Results) -> anyhow::Result<PathBuf> {
    let p = Partial {
        format_version: PARTIAL_VERSION,
        shard,
        results,
    };
    write(
        dir,
        &partial_name(shard),
        &serde_json::to_vec(&p).expect("results always serialise"),
    )
}

/// Checks a partial result's sizes and shape before anything is allocated or indexed by them:
/// the experiment's sizes within the limits of a run ([`super::check_sizes`]), a shard within
/// its count, and every agent with one id and a reward and an outcome for each episode.
fn check_partial(f: &Path, part: &Partial) -> Result<(), InputError> {
    let bad = |m: String| Err(InputError::new(f, m));
    let m = &part.results.meta;
    super::check_sizes(m.agents, m.episodes).or_else(bad)?;
    if part.shard.count == 0
        || part.shard.count > super::MAX_AGENTS
        || part.shard.index >= part.shard.count
    {
        return bad(format!(
            "shard {} of {}: expected K of N with 1 <= K <= N <= {}",
            part.shard.index.saturating_add(1),
            part.shard.count,
            super::MAX_AGENTS
        ));
    }
    if !m.level.is_finite() {
        return bad(format!("level {}: expected a finite reward", m.level));
    }
    for r in &part.results.runs {
        if r.ids.len() != r.agents.len() {
            return bad(format!(
                "condition {}: {} ids for {} agents",
                r.name,
                r.ids.len(),
                r.agents.len()
            ));
        }
        if let Some(&id) = r.ids.iter().find(|&&id| id >= m.agents) {
            return bad(format!(
                "condition {}: agent {id} of {} agents",
                r.name, m.agents
            ));
        }
        for (id, a) in r.ids.iter().zip(&r.agents) {
            let episodes = m.episodes as usize;
            if a.rewards.len() != episodes || a.outcomes.len() != episodes {
                return bad(format!(
                    "condition {}, agent {id}: {} rewards and {} outcomes for {episodes} episodes",
                    r.name,
                    a.rewards.len(),
                    a.outcomes.len()
                ));
            }
            if let Some(x) = a.rewards.iter().find(|x| !x.is_finite()) {
                return bad(format!(
                    "condition {}, agent {id}: reward {x}: expected a finite number",
                    r.name
                ));
            }
        }
    }
    Ok(())
}

/// The partial results under `paths` (files, or folders whose `partial-*.json` are taken),
/// checked to be the shards of one experiment, each once, combined into the whole.
pub fn merge(paths: &[PathBuf]) -> Result<Results, InputError> {
    let files = super::expand_folders(
        paths,
        |name| name.starts_with("partial-") && name.ends_with(".json"),
        "no partial-*.json in this folder",
    )?;
    let mut parts: Vec<(PathBuf, Partial)> = Vec::new();
    for f in files {
        let bytes = std::fs::read(&f).map_err(|e| InputError::io(&f, &e))?;
        let part: Partial = serde_json::from_slice(&bytes)
            .map_err(|e| InputError::new(&f, format!("not a partial experiment result: {e}")))?;
        if part.format_version != PARTIAL_VERSION {
            return Err(InputError::new(
                &f,
                format!(
                    "partial result format {}: expected {PARTIAL_VERSION}",
                    part.format_version
                ),
            ));
        }
        check_partial(&f, &part)?;
        parts.push((f, part));
    }
    let (first_path, first) = parts.first().ok_or_else(|| {
        InputError::new(
            paths.first().map_or(Path::new("."), |p| p.as_path()),
            "nothing to merge",
        )
    })?;
    let count = first.shard.count;
    let mut seen = vec![None::<&Path>; count];
    for (f, p) in &parts {
        let same = p.results.meta == first.results.meta
            && p.results.figures == first.results.figures
            && p.shard.count == count
            && p.results.runs.len() == first.results.runs.len()
            && p.results
                .runs
                .iter()
                .zip(&first.results.runs)
                .all(|(a, b)| a.name == b.name);
        if !same {
            return Err(InputError::new(
                f,
                format!(
                    "not a shard of the same experiment as {} (settings, conditions or shard count differ)",
                    first_path.display()
                ),
            ));
        }
        match seen.get_mut(p.shard.index) {
            Some(Some(other)) => {
                return Err(InputError::new(
                    f,
                    format!(
                        "shard {}/{count} given twice (also {})",
                        p.shard.index + 1,
                        other.display()
                    ),
                ))
            }
            Some(slot) => *slot = Some(f),
            None => return Err(InputError::new(f, "shard number out of range")),
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(InputError::new(
            first_path,
            format!("shard {}/{count} is missing", k + 1),
        ));
    }
    let agents = first.results.meta.agents;
    let runs = (0..first.results.runs.len())
        .map(|c| {
            let mut all: Vec<_> = parts
                .iter()
                .flat_map(|(_, p)| {
                    let r = &p.results.runs[c];
                    r.ids.iter().copied().zip(r.agents.iter().cloned())
                })
                .collect();
            all.sort_by_key(|(id, _)| *id);
            let ids: Vec<usize> = all.iter().map(|(id, _)| *id).collect();
            if ids != (0..agents).collect::<Vec<_>>() {
                return Err(InputError::new(
                    first_path,
                    format!(
                        "condition {}: the shards do not hold agents 0..{agents} once each",
                        first.results.runs[c].name
                    ),
                ));
            }
            Ok(ConditionRun {
                name: first.results.runs[c].name.clone(),
                theta_min: first.results.runs[c].theta_min,
                ids,
                agents: all.into_iter().map(|(_, a)| a).collect(),
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(Results {
        meta: first.results.meta.clone(),
        runs,
        figures: first.results.figures.clone(),
    })
}

/// What [`write_all`] wrote and what the terminal shows.
pub struct Written {
    pub files: Vec<PathBuf>,
    pub table: String,
    pub paired: String,
}

/// Writes every output of a whole experiment into `dir`.
pub fn write_all(dir: &Path, results: &Results) -> anyhow::Result<Written> {
    let m = &results.meta;
    if let Some(spec) = &m.grid {
        return write_grid(dir, results, spec);
    }
    let curves: Vec<_> = results
        .runs
        .iter()
        .map(|r| report::curve(r, m.smooth))
        .collect();
    let summaries: Vec<_> = results
        .runs
        .iter()
        .zip(&curves)
        .map(|(r, c)| report::summary(r, c, m.tail, m.level))
        .collect();
    let paired = report::paired(&results.runs, m.tail, m.smooth, m.level);
    let mut files = vec![write(
        dir,
        "curves.csv",
        report::curves_csv(&curves).as_bytes(),
    )?];
    let summary = serde_json::json!({
        "agents": m.agents,
        "episodes": m.episodes,
        "seed": m.seed,
        "smooth": m.smooth,
        "tail": m.tail,
        "level": m.level,
        "params": m.params,
        "conditions": summaries,
        "paired": paired,
        "fig7": fig7_json(results),
    });
    files.push(write(
        dir,
        "summary.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?);
    let title = format!(
        "{} agents × {} episodes, seed {}",
        m.agents, m.episodes, m.seed
    );
    report::plots(dir, &curves, &title).map_err(anyhow::Error::msg)?;
    files.push(dir.join("rewards.svg"));
    files.push(dir.join("rewards.png"));
    files.extend(fig7_plots(dir, results)?);
    let table = report::table(&summaries);
    let paired_table = report::paired_table(&paired);
    files.push(write(
        dir,
        "report.md",
        report_md(results, &table, &paired_table).as_bytes(),
    )?);
    Ok(Written {
        files,
        table,
        paired: paired_table,
    })
}

fn fig7_json(results: &Results) -> serde_json::Value {
    results
        .figures
        .iter()
        .map(|f| {
            serde_json::json!({
                "name": f.name,
                "channel": f.channel,
                "source": f.source,
                "accuracy": f.confusion.accuracy(),
            })
        })
        .collect()
}

/// Fig. 7 of every pool, as SVG and PNG.
fn fig7_plots(dir: &Path, results: &Results) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for f in &results.figures {
        confusion_plots(dir, f).map_err(anyhow::Error::msg)?;
        files.push(dir.join(format!("{}.svg", f.name)));
        files.push(dir.join(format!("{}.png", f.name)));
    }
    Ok(files)
}

/// The outputs of a grid run: `summary.json` with every cell, the heat maps
/// `grid-METHOD.{svg,png}`, Fig. 7 of the pools the channels were made from, and `report.md`.
fn write_grid(dir: &Path, results: &Results, spec: &GridSpec) -> anyhow::Result<Written> {
    let m = &results.meta;
    let cells =
        grid::cells(spec, &results.runs, m.tail, m.smooth, m.level).map_err(anyhow::Error::msg)?;
    let all: Vec<&grid::Cell> = cells.iter().collect();
    let hard = grid::both_err(&cells);
    let tally = |cells: &[&grid::Cell]| {
        grid::tallies(spec, cells)
            .into_iter()
            .map(|(method, fr, ep)| {
                serde_json::json!({"method": method, "final_reward": fr, "episodes_to_level": ep})
            })
            .collect::<Vec<_>>()
    };
    let (r, c) = spec.nearest(grid::PAPER_FIG7);
    let fig7_cell = &cells[r * spec.gesture.len() + c];
    let summary = serde_json::json!({
        "agents": m.agents,
        "episodes": m.episodes,
        "seed": m.seed,
        "smooth": m.smooth,
        "tail": m.tail,
        "level": m.level,
        "params": m.params,
        "grid": spec,
        "cells": cells,
        "tally": tally(&all),
        "tally_both_err_20": tally(&hard),
        "fig7_cell": fig7_cell,
        "fig7": fig7_json(results),
    });
    let mut files = vec![write(
        dir,
        "summary.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?];
    files.extend(grid::plots(dir, spec, &cells, m.level)?);
    files.extend(fig7_plots(dir, results)?);
    let table = grid::table(spec, &cells);
    let fig7 = grid::fig7_cell_text(fig7_cell, m.level);
    let mut report = format!(
        "# Grid: speech accuracy × gesture accuracy, {} agents × {} episodes, seed {}\n\n\
         Each cell runs speech alone, gesture alone and multimodal advice by {}; multimodal is \
         compared agent by agent with the better channel alone (final reward over the last {} \
         episodes; episodes until an agent's {}-episode moving average reaches {}).\n\n\
         ```\n{table}```\n\n## The cell nearest the paper's Fig. 7\n\n```\n{fig7}```\n",
        m.agents,
        m.episodes,
        m.seed,
        spec.methods
            .iter()
            .map(|x| format!("`{x}`"))
            .collect::<Vec<_>>()
            .join(", "),
        m.tail,
        m.smooth,
        m.level,
    );
    for x in &spec.methods {
        writeln!(report, "\n![grid-{x}](grid-{x}.svg)").expect("writing to a String cannot fail");
    }
    files.push(write(dir, "report.md", report.as_bytes())?);
    Ok(Written {
        files,
        table,
        paired: fig7,
    })
}

/// The one-page report: settings, the table, the paired differences and the figures.
fn report_md(results: &Results, table: &str, paired: &str) -> String {
    let m = &results.meta;
    let mut s = format!(
        "# Experiment: {} agents × {} episodes, seed {}\n\n\
         Conditions: {}.\n\nα = {}, γ = {}, ε = {}; final reward over the last {} episodes; \
         smoothed over {} episodes; level {}.\n\n## Summary\n\n```\n{table}```\n\n\
         ## Paired differences\n\n```\n{paired}```\n\n## Rewards\n\n![rewards](rewards.svg)\n",
        m.agents,
        m.episodes,
        m.seed,
        results
            .runs
            .iter()
            .map(|r| format!("`{}`", r.name))
            .collect::<Vec<_>>()
            .join(", "),
        m.params.learn.alpha,
        m.params.learn.gamma,
        m.params.learn.epsilon,
        m.tail,
        m.smooth,
        m.level,
    );
    if !results.figures.is_empty() {
        s.push_str("\n## Fig. 7: what the channels sent\n\n");
        for f in &results.figures {
            writeln!(
                s,
                "{} ({}, accuracy {:.1}%):\n\n![{}]({}.svg)\n",
                f.source,
                caption(f.channel),
                100.0 * f.confusion.accuracy(),
                f.name,
                f.name
            )
            .expect("writing to a String cannot fail");
        }
    }
    s
}

fn caption(channel: Channel) -> &'static str {
    match channel {
        Channel::Speech => "speech",
        Channel::Gesture => "gesture",
    }
}

/// The labels of a confusion's rows and columns: speech never says `still`.
fn labels(channel: Channel) -> &'static [Label] {
    match channel {
        Channel::Speech => &Label::ADVICE,
        Channel::Gesture => &Label::GESTURE,
    }
}

/// A confusion matrix: a row per meant class, a column per recognised label, each cell shaded
/// by its share of the row and labelled with its average confidence and count.
struct ConfusionPlot<'a>(&'a Figure);

impl plot::Figure for ConfusionPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        draw_confusion(root, self.0)
    }
}

fn draw_confusion<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Figure) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let labels = labels(f.channel);
    let n = labels.len();
    let title = format!(
        "Fig. 7{}: {} ({:.1}% right)",
        if f.channel == Channel::Speech {
            'a'
        } else {
            'b'
        },
        caption(f.channel),
        100.0 * f.confusion.accuracy()
    );
    let mut chart = plot::chart(root, &title, 22)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d((0..n - 1).into_segmented(), (0..n - 1).into_segmented())?;
    // Rows top to bottom in the labels' order: row r is drawn at y = n − 1 − r.
    let name = |v: &SegmentValue<usize>, flip: bool| match v {
        SegmentValue::CenterOf(i) if *i < n => labels[if flip { n - 1 - i } else { *i }]
            .as_str()
            .to_string(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("recognised")
        .y_desc("meant")
        .x_labels(n)
        .y_labels(n)
        .x_label_formatter(&|v| name(v, false))
        .y_label_formatter(&|v| name(v, true))
        .draw()?;
    for (r, &meant) in labels.iter().enumerate() {
        let row: u32 = labels
            .iter()
            .map(|p| f.confusion.count[meant.index()][p.index()])
            .sum();
        for (c, &recognised) in labels.iter().enumerate() {
            let count = f.confusion.count[meant.index()][recognised.index()];
            let share = f64::from(count) / f64::from(row.max(1));
            let y = n - 1 - r;
            let shade = (255.0 * (1.0 - 0.75 * share)) as u8;
            let (x0, x1) = (SegmentValue::Exact(c), SegmentValue::Exact(c + 1));
            let (y0, y1) = (SegmentValue::Exact(y), SegmentValue::Exact(y + 1));
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x0.clone(), y0.clone()), (x1.clone(), y1.clone())],
                RGBColor(shade, shade, 255).filled(),
            )))?;
            if let Some(avg) = f.confusion.average(meant, recognised) {
                let (px, py) = chart.backend_coord(&(x0, y1));
                let (qx, qy) = chart.backend_coord(&(x1, y0));
                let (cx, cy) = ((px + qx) / 2, (py + qy) / 2);
                let ink = if share > 0.5 { WHITE } else { BLACK };
                root.draw(&Text::new(
                    format!("{avg:.2}"),
                    (cx - 16, cy - 14),
                    ("sans-serif", 16).into_font().color(&ink),
                ))?;
                root.draw(&Text::new(
                    format!("({count})"),
                    (cx - 12, cy + 3),
                    ("sans-serif", 13).into_font().color(&ink),
                ))?;
            }
        }
    }
    Ok(())
}

/// Writes `NAME.svg` and `NAME.png` of a figure into `dir`.
fn confusion_plots(dir: &Path, f: &Figure) -> Result<(), String> {
    plot::svg_and_png(&ConfusionPlot(f), &dir.join(&f.name), (760, 640))
        .map(drop)
        .map_err(|e| e.to_string())
}
