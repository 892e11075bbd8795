//! `apprentice experiment`: many agents per condition, curves, summary and plots.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::params::ParamArgs;
use apprentice::error::InputError;
use apprentice::experiment::{parse_conditions, report, run, Settings, DEFAULT_CONDITIONS};

/// Run N agents × E episodes per condition, in parallel and deterministic under a seed.
#[derive(Debug, clap::Args)]
pub struct ExperimentArgs {
    /// Agents per condition
    #[arg(long, default_value_t = 100)]
    pub agents: usize,
    /// Episodes per agent
    #[arg(long, default_value_t = 500)]
    pub episodes: u32,
    /// Comma-separated conditions: autonomous, oracle[:p=P], noisy[:p=P][:q=Q][:conf=LO-HI][:wrong=LO-HI],
    /// speech[:p=P], gesture[:p=P], multimodal[:p=P][:method=model|neuron|iop], each with an optional
    /// :theta_min=θmin (default --theta-min); or a preset: paper (Figs. 8 and 9), fig8, fig9, simulated
    #[arg(long, default_value = DEFAULT_CONDITIONS)]
    pub conditions: String,
    /// Seed of the whole experiment
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (default: a new folder experiments/run-<seed>-<n>)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Moving-average window of the smoothed curves
    #[arg(long, default_value_t = 20)]
    pub smooth: usize,
    /// Episodes at the end over which the final reward is averaged
    #[arg(long, default_value_t = 50)]
    pub tail: usize,
    /// Reward level whose first crossing by the smoothed curve is reported
    #[arg(long, default_value_t = 0.3)]
    pub level: f64,
    /// Worker threads (default: one per core)
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn experiment(args: ExperimentArgs) -> anyhow::Result<()> {
    let bad = |m: String| anyhow::Error::from(InputError::new("command line", m));
    let conditions =
        parse_conditions(&args.conditions).map_err(|e| bad(format!("--conditions: {e}")))?;
    if args.agents == 0 || args.episodes == 0 {
        return Err(bad("--agents and --episodes must be at least 1".into()));
    }
    let settings = Settings {
        agents: args.agents,
        episodes: args.episodes,
        seed: args.seed,
        params: args.params.params()?,
    };
    let out = match args.out.clone() {
        Some(out) => std::fs::create_dir_all(&out).map(|()| out),
        // A new folder, taken atomically: two runs of the same seed never share one.
        None => apprentice::io::create_dir_fresh(|n| {
            format!("experiments/run-{}-{n}", args.seed).into()
        }),
    }
    .context("cannot create the output folder")?;

    let total = (conditions.len() * args.agents) as u64;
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

    let curves: Vec<_> = runs.iter().map(|r| report::curve(r, args.smooth)).collect();
    let summaries: Vec<_> = runs
        .iter()
        .zip(&curves)
        .map(|(r, c)| report::summary(r, c, args.tail, args.level))
        .collect();
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        apprentice::io::write_atomic(&p, bytes)
            .with_context(|| format!("{}: cannot write", p.display()))
    };
    write("curves.csv", report::curves_csv(&curves).as_bytes())?;
    let summary = serde_json::json!({
        "agents": args.agents,
        "episodes": args.episodes,
        "seed": args.seed,
        "smooth": args.smooth,
        "params": settings.params,
        "seconds": elapsed.as_secs_f64(),
        "conditions": summaries,
    });
    write(
        "summary.json",
        serde_json::to_string_pretty(&summary)?.as_bytes(),
    )?;
    let title = format!(
        "{} agents × {} episodes, seed {}",
        args.agents, args.episodes, args.seed
    );
    report::plots(&out, &curves, &title).map_err(anyhow::Error::msg)?;
    print!("{}", report::table(&summaries));
    println!(
        "{} conditions × {} agents × {} episodes in {:.2} s; wrote {}/{{curves.csv,summary.json,rewards.svg,rewards.png}}",
        conditions.len(),
        args.agents,
        args.episodes,
        elapsed.as_secs_f64(),
        out.display()
    );
    Ok(())
}
