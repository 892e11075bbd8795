//! `apprentice experiment`: many agents per condition, curves, summary, plots and a report;
//! `--shard K/N` runs a slice and `experiment merge` combines the slices.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::params::ParamArgs;
use apprentice::error::InputError;
use apprentice::experiment::grid::{self, GridSpec};
use apprentice::experiment::output::{self, Meta, Results};
use apprentice::experiment::{
    parse_conditions, profile, run, Pools, Settings, Shard, DEFAULT_CONDITIONS, MAX_AGENTS,
    MAX_THREADS,
};
use apprentice::speech::ConfidenceRule;

/// Run N agents × E episodes per condition, in parallel and deterministic under a seed.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub command: Option<ExperimentCommand>,
    /// Agents per condition
    #[arg(long, default_value_t = Meta::default().agents)]
    pub agents: usize,
    /// Episodes per agent
    #[arg(long, default_value_t = Meta::default().episodes)]
    pub episodes: u32,
    /// Comma-separated conditions: autonomous, oracle[:p=P], noisy[:p=P][:q=Q][:conf=LO-HI][:wrong=LO-HI],
    /// speech[:p=P], gesture[:p=P], multimodal[:p=P][:method=model|neuron|iop|reliability], each with an optional
    /// :theta_min=θmin (default --theta-min); or a preset: paper (Figs. 7, 8 and 9), fig8, fig9, simulated
    /// [default: paper, or none with --profiles]
    #[arg(long)]
    pub conditions: Option<String>,
    /// Trainer profiles (TOML files, or folders of them) run as conditions after --conditions
    #[arg(long, num_args = 1..)]
    pub profiles: Vec<PathBuf>,
    /// Sweep speech accuracy × gesture accuracy: at every cell speech alone, gesture alone and
    /// multimodal by each --methods, channels made from the pools' recognitions right as often
    /// as the cell says; writes heat maps of multimodal − better channel (docs/experiments.md)
    #[arg(long, conflicts_with_all = ["conditions", "profiles"])]
    pub grid: bool,
    /// Speech accuracies of the grid's rows, comma-separated [default: 0.5,0.6,…,1]
    #[arg(long, value_delimiter = ',', requires = "grid")]
    pub speech_accuracies: Option<Vec<f64>>,
    /// Gesture accuracies of the grid's columns [default: 0.5,0.6,…,1]
    #[arg(long, value_delimiter = ',', requires = "grid")]
    pub gesture_accuracies: Option<Vec<f64>>,
    /// Fusion methods of the grid's multimodal conditions [default: model,neuron,reliability]
    #[arg(long, value_delimiter = ',', value_enum, requires = "grid")]
    pub methods: Option<Vec<apprentice::fusion::Method>>,
    /// Recognitions per class of each grid channel
    #[arg(long, default_value_t = GridSpec::default().repetitions, requires = "grid")]
    pub repetitions: usize,
    /// Speech recordings of the speech and multimodal conditions: a manifest.tsv whose
    /// recordings have N-best sidecars [default: the bundled recordings]
    #[arg(long)]
    pub speech_manifest: Option<PathBuf>,
    /// Single-gesture skeleton files of the gesture and multimodal conditions
    /// [default: the bundled held-out repetitions]
    #[arg(long)]
    pub gesture_dir: Option<PathBuf>,
    /// Confidence of the speech channel in the pools: the paper's γA (paper) or the product's
    /// N-best confidence, which rejects unsure utterances (nbest)
    #[arg(long, value_enum, default_value_t = ConfidenceRule::Paper)]
    pub speech_confidence: ConfidenceRule,
    /// Gesture model that classifies the gesture recordings [default: the committed one]
    #[arg(long, visible_alias = "model")]
    pub gesture_model: Option<PathBuf>,
    /// Run only slice K of N of every condition's agents and write partial-K-of-N.json
    /// (combine the slices with `experiment merge`)
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Seed of the whole experiment
    #[arg(long, default_value_t = Meta::default().seed)]
    pub seed: u64,
    /// Output folder (default: a new folder experiments/run-<seed>-<n>); one that holds an
    /// earlier run's results (or this shard's) is refused unless --force
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an earlier run's results in --out
    #[arg(long)]
    pub force: bool,
    /// Moving-average window of the smoothed curves
    #[arg(long, default_value_t = Meta::default().smooth)]
    pub smooth: usize,
    /// Episodes at the end over which the final reward is averaged
    #[arg(long, default_value_t = Meta::default().tail)]
    pub tail: usize,
    /// Reward level whose first crossing by the smoothed curve is reported
    #[arg(long, default_value_t = Meta::default().level)]
    pub level: f64,
    /// Worker threads (default: one per core)
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub params: ParamArgs,
}

/// `experiment merge`.
#[derive(Debug, clap::Subcommand)]
pub enum ExperimentCommand {
    /// Combine the partial results of `--shard` runs into the files one whole run writes
    Merge(MergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Partial results: partial-K-of-N.json files, or folders holding them
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Output folder (one that holds an earlier run's results is refused unless --force)
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an earlier run's results in --out
    #[arg(long)]
    pub force: bool,
}

/// `K/N` with 1 ≤ K ≤ N.
fn parse_shard(s: &str) -> Result<Shard, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{s:?}: expected K/N, e.g. 2/8"))?;
    match (k.trim().parse::<usize>(), n.trim().parse::<usize>()) {
        (_, Ok(n)) if n > MAX_AGENTS => Err(format!("{s:?}: at most {MAX_AGENTS} shards")),
        (Ok(k), Ok(n)) if 1 <= k && k <= n => Ok(Shard {
            index: k - 1,
            count: n,
        }),
        _ => Err(format!("{s:?}: expected K/N with 1 <= K <= N")),
    }
}

pub fn experiment(args: ExperimentArgs) -> anyhow::Result<()> {
    if let Some(ExperimentCommand::Merge(m)) = args.command {
        return merge(m);
    }
    let bad = |m: String| anyhow::Error::from(InputError::new("command line", m));
    let bundled = Pools::bundled();
    let mut pools = Pools::new(
        args.speech_manifest
            .clone()
            .unwrap_or(bundled.speech_manifest),
        args.gesture_dir.clone().unwrap_or(bundled.gesture_dir),
    );
    pools.gesture_model = args.gesture_model.clone();
    pools.speech_rule = args.speech_confidence;
    let list = match (&args.conditions, args.profiles.is_empty()) {
        (Some(c), _) => Some(c.as_str()),
        (None, true) => Some(DEFAULT_CONDITIONS),
        (None, false) => None,
    };
    let spec = args.grid.then(|| {
        let d = GridSpec::default();
        GridSpec {
            speech: args.speech_accuracies.clone().unwrap_or(d.speech),
            gesture: args.gesture_accuracies.clone().unwrap_or(d.gesture),
            methods: args.methods.clone().unwrap_or(d.methods),
            repetitions: args.repetitions,
        }
    });
    let mut conditions = match (&spec, list) {
        (Some(spec), _) => {
            spec.check().map_err(|e| bad(format!("--grid: {e}")))?;
            grid::conditions(spec, &pools, args.seed)?
        }
        (None, Some(l)) => {
            parse_conditions(l, &pools).map_err(|e| bad(format!("--conditions: {e}")))?
        }
        (None, None) => Vec::new(),
    };
    let shard = args.shard.unwrap_or_default();
    for f in profile::files(&args.profiles)? {
        conditions.push(profile::load(&f, &pools)?);
    }
    for note in pools.take_notes() {
        eprintln!("apprentice: {note}");
    }
    if let Some(dup) = conditions
        .iter()
        .enumerate()
        .find(|(i, c)| conditions[..*i].iter().any(|d| d.name == c.name))
    {
        return Err(bad(format!("condition {:?} given twice", dup.1.name)));
    }
    if args.agents == 0 || args.episodes == 0 {
        return Err(bad("--agents and --episodes must be at least 1".into()));
    }
    apprentice::experiment::check_sizes(args.agents, args.episodes)
        .map_err(|e| bad(format!("--agents, --episodes: {e}")))?;
    if let Some(n) = args.threads {
        if !(1..=MAX_THREADS).contains(&n) {
            return Err(bad(format!("--threads {n}: expected 1 to {MAX_THREADS}")));
        }
    }
    if !args.level.is_finite() {
        return Err(bad(format!(
            "--level {}: expected a finite reward",
            args.level
        )));
    }
    let settings = Settings {
        agents: args.agents,
        episodes: args.episodes,
        seed: args.seed,
        params: args.params.params()?,
        shard,
    };
    if let Some(out) = args.out.as_ref().filter(|o| o.exists() && !o.is_dir()) {
        return Err(InputError::new(out, "--out names a file: expected a folder").into());
    }
    if let Some(out) = &args.out {
        // Shards of one run share a folder: each refuses only its own earlier partial.
        let mine = match args.shard {
            Some(_) => vec![output::partial_name(shard)],
            None => vec!["summary.json".into(), "curves.csv".into()],
        };
        refuse_earlier_results(out, &mine, args.force)?;
    }
    let out = match args.out.clone() {
        Some(out) => std::fs::create_dir_all(&out).map(|()| out),
        // A new folder, taken atomically: two runs of the same seed never share one.
        None => apprentice::io::create_dir_fresh(|n| {
            format!("experiments/run-{}-{n}", args.seed).into()
        }),
    }
    .context("cannot create the output folder")?;

    let total = (conditions.len() * shard.agents(args.agents).count()) as u64;
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(total);
        b.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} agents {eta}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let started = std::time::Instant::now();
    let go = || run(&conditions, &settings, &|| bar.inc(1));
    let runs = match args.threads {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("starting worker threads")?
            .install(go),
        None => go(),
    }
    .map_err(|e| bad(e.to_string()))?;
    bar.finish_and_clear();
    let elapsed = started.elapsed();
    let results = Results {
        meta: Meta {
            agents: args.agents,
            episodes: args.episodes,
            seed: args.seed,
            smooth: args.smooth,
            tail: args.tail,
            level: args.level,
            params: settings.params,
            grid: spec,
        },
        runs,
        figures: output::figures(&pools.loaded()),
    };
    if args.shard.is_some() {
        let p = output::write_partial(&out, shard, results)?;
        outln!(
            "shard {}/{}: {} conditions × {} of {} agents × {} episodes in {:.2} s; wrote {}",
            shard.index + 1,
            shard.count,
            conditions.len(),
            shard.agents(args.agents).count(),
            args.agents,
            args.episodes,
            elapsed.as_secs_f64(),
            p.display()
        );
        return Ok(());
    }
    let written = output::write_all(&out, &results)?;
    out!("{}\n{}", written.table, written.paired);
    outln!(
        "{} conditions × {} agents × {} episodes in {:.2} s; wrote {} files to {}",
        conditions.len(),
        args.agents,
        args.episodes,
        elapsed.as_secs_f64(),
        written.files.len(),
        out.display()
    );
    Ok(())
}

/// An error naming `out` when it holds one of `files` (an earlier run's results), unless
/// `force`: nothing recorded is replaced by accident.
fn refuse_earlier_results(out: &Path, files: &[String], force: bool) -> anyhow::Result<()> {
    match files.iter().find(|f| out.join(f).exists()) {
        Some(f) if !force => Err(InputError::new(
            out,
            format!(
                "holds an earlier run's results ({f}); pass --force to replace them, or \
                 choose another --out"
            ),
        )
        .into()),
        _ => Ok(()),
    }
}

fn merge(args: MergeArgs) -> anyhow::Result<()> {
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::new(&args.out, "--out names a file: expected a folder").into());
    }
    refuse_earlier_results(
        &args.out,
        &["summary.json".into(), "curves.csv".into()],
        args.force,
    )?;
    let results = output::merge(&args.parts)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create", args.out.display()))?;
    let written = output::write_all(&args.out, &results)?;
    out!("{}\n{}", written.table, written.paired);
    outln!(
        "merged {} conditions × {} agents; wrote {} files to {}",
        results.runs.len(),
        results.meta.agents,
        written.files.len(),
        args.out.display()
    );
    Ok(())
}
