//! `apprentice fuse`: fuse one pair, train the neuron, evaluate it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use apprentice::advice::{Confidence, Label};
use apprentice::error::InputError;
use apprentice::fusion::model::Case;
use apprentice::fusion::neuron::{
    Encoding, FusionNeuron, Training, DEFAULT_RATE_TIMES_N2, MAX_HARMONICS,
};
use apprentice::fusion::{plot, Fuser, Method};

/// Fuse a speech and a gesture result (`apprentice fuse go_left 0.8 go_left 0.6`), or train
/// and evaluate the fusion neuron (`apprentice fuse train`, `apprentice fuse eval`).
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct FuseArgs {
    #[command(subcommand)]
    pub command: Option<FuseCommand>,
    #[command(flatten)]
    pub pair: PairArgs,
}

#[derive(Debug, clap::Subcommand)]
pub enum FuseCommand {
    /// Train the fusion neuron on the 20×20 grid of confidences and save it
    Train(NeuronTrainArgs),
    /// Validate the neuron against the model on the 100×100 grid; write Fig. 6 heat maps
    Eval(NeuronEvalArgs),
    /// Evaluate both channels on recordings of known class and save what the reliability
    /// method weighs by (the committed file: models/fusion-reliability.json)
    Reliability(ReliabilityArgs),
}

#[derive(Debug, clap::Args)]
pub struct ReliabilityArgs {
    /// Speech recordings: a manifest.tsv whose recordings have N-best sidecars [default: the
    /// bundled recordings]
    #[arg(long)]
    pub speech_manifest: Option<PathBuf>,
    /// Single-gesture skeleton files [default: the bundled held-out repetitions]
    #[arg(long)]
    pub gesture_dir: Option<PathBuf>,
    /// Where to save the evaluations; an existing file is replaced only with --force
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out file
    #[arg(long)]
    pub force: bool,
}

/// One pair of results: λA γA λV γV.
#[derive(Debug, clap::Args)]
pub struct PairArgs {
    /// Speech label λA (go_left, go_right, go_home, get, drop, clean, abort; still = none)
    #[arg(value_name = "LABEL_A", required = true, value_parser = parse_label)]
    pub label_a: Option<Label>,
    /// Speech confidence γA in [0, 1]
    #[arg(value_name = "CONF_A", required = true, value_parser = parse_confidence)]
    pub conf_a: Option<Confidence>,
    /// Gesture label λV (as λA; still = no gesture advice)
    #[arg(value_name = "LABEL_V", required = true, value_parser = parse_label)]
    pub label_v: Option<Label>,
    /// Gesture confidence γV in [0, 1]
    #[arg(value_name = "CONF_V", required = true, value_parser = parse_confidence)]
    pub conf_v: Option<Confidence>,
    /// Fusion method
    #[arg(long, value_enum, default_value_t = Method::Model)]
    pub method: Method,
    /// Neuron file for --method neuron [default: the committed models/fusion-neuron.json]
    #[arg(long, value_name = "FILE")]
    pub neuron: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct NeuronTrainArgs {
    /// Where to save the trained neuron [default: out/fusion-neuron.json, or -2, -3, … if
    /// taken]; the committed models/fusion-neuron.json is replaced only with --force
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing --out file
    #[arg(long)]
    pub force: bool,
    /// K, harmonics of each confidence in the input X (n = 4K + 1)
    #[arg(long, default_value_t = Training::default().encoding.harmonics)]
    pub harmonics: usize,
    /// ω, phase (radians) of the first harmonic at confidence 1
    #[arg(long, default_value_t = Training::default().encoding.phase)]
    pub phase: f64,
    /// δ of eq. 8: targets snap to a grid with lines 1/δ apart
    #[arg(long, default_value_t = Training::default().delta)]
    pub delta: f64,
    /// Training epochs over the 20×20 grid
    #[arg(long, default_value_t = Training::default().epochs)]
    pub epochs: usize,
    /// α·n², the learning rate of eq. 7 times n² (α falls linearly to 1% of it)
    #[arg(long, default_value_t = DEFAULT_RATE_TIMES_N2)]
    pub rate: f64,
    /// Seed of the initial weights and of the presentation order
    #[arg(long, default_value_t = Training::default().seed)]
    pub seed: u64,
}

#[derive(Debug, clap::Args)]
pub struct NeuronEvalArgs {
    /// Neuron file [default: the committed models/fusion-neuron.json]
    #[arg(long, value_name = "FILE")]
    pub neuron: Option<PathBuf>,
    /// Folder for the heat maps (fig6.svg, fig6.png)
    #[arg(long, default_value = "out/fusion")]
    pub out: PathBuf,
}

fn parse_label(s: &str) -> Result<Label, String> {
    s.parse::<Label>().map_err(|e| e.to_string())
}

fn parse_confidence(s: &str) -> Result<Confidence, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("{s:?} is not a number: expected a confidence in [0, 1]"))?;
    Confidence::new(v).map_err(|e| e.to_string())
}

pub fn fuse(args: FuseArgs) -> anyhow::Result<()> {
    match args.command {
        Some(FuseCommand::Train(a)) => train(a),
        Some(FuseCommand::Eval(a)) => eval(a),
        Some(FuseCommand::Reliability(a)) => reliability(a),
        None => pair(args.pair),
    }
}

fn load(path: Option<&PathBuf>) -> anyhow::Result<FusionNeuron> {
    match path {
        Some(p) => Ok(FusionNeuron::load(p)?),
        None => Ok(FusionNeuron::bundled()),
    }
}

fn pair(args: PairArgs) -> anyhow::Result<()> {
    let (Some(la), Some(ca), Some(lv), Some(cv)) =
        (args.label_a, args.conf_a, args.label_v, args.conf_v)
    else {
        anyhow::bail!("expected LABEL_A CONF_A LABEL_V CONF_V"); // clap enforces this
    };
    let fuser = match args.method {
        Method::Neuron => Fuser::with_neuron(load(args.neuron.as_ref())?),
        m => Fuser::new(m),
    };
    match fuser.fuse_pair(la, ca, lv, cv) {
        Some(advice) => outln!("{} {:.4}", advice.label, advice.confidence.value()),
        None => outln!("none"),
    }
    Ok(())
}

/// Checks the training options from the command line (bad values are exit status 2).
fn check_training(args: &NeuronTrainArgs) -> Result<(), InputError> {
    let bad = |m: String| Err(InputError::new("command line", m));
    if !(1..=MAX_HARMONICS).contains(&args.harmonics) {
        return bad(format!(
            "--harmonics {}: expected 1 to {MAX_HARMONICS}",
            args.harmonics
        ));
    }
    if !(args.delta.is_finite() && (1.0..=1e6).contains(&args.delta)) {
        return bad(format!(
            "--delta {}: expected a number from 1 to 1e6 (grid lines 1/δ apart)",
            args.delta
        ));
    }
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 100.0) {
        return bad(format!(
            "--rate {}: expected a number above 0 and at most 100",
            args.rate
        ));
    }
    if !args.phase.is_finite() {
        return bad(format!("--phase {}: expected a finite number", args.phase));
    }
    if args.epochs == 0 {
        return bad("--epochs 0: expected at least 1".into());
    }
    Ok(())
}

fn train(args: NeuronTrainArgs) -> anyhow::Result<()> {
    check_training(&args)?;
    let encoding = Encoding {
        harmonics: args.harmonics,
        phase: args.phase,
    };
    // A new file unless --out names one (and an existing one only with --force): the
    // committed neuron is never replaced by accident.
    let out = match &args.out {
        Some(p) if p.exists() && !args.force => {
            return Err(InputError::new(
                p,
                "exists already; pass --force to replace it, or choose another --out",
            )
            .into())
        }
        Some(p) => p.clone(),
        None => {
            let base = Path::new("out/fusion-neuron.json");
            std::fs::create_dir_all("out").context("cannot create out/")?;
            apprentice::io::create_fresh(|n| apprentice::io::numbered(base, n))
                .context("cannot create a file in out/")?
                .0
        }
    };
    let n = encoding.len() as f64;
    let training = Training {
        encoding,
        delta: args.delta,
        learning_rate: args.rate / (n * n),
        epochs: args.epochs,
        seed: args.seed,
        ..Training::default()
    };
    let neuron = FusionNeuron::train(&training);
    neuron.save(&out)?;
    outln!("saved {}", out.display());
    print_errors(&neuron)?;
    Ok(())
}

fn reliability(args: ReliabilityArgs) -> anyhow::Result<()> {
    if args.out.exists() && !args.force {
        return Err(InputError::new(
            &args.out,
            "exists already; pass --force to replace it, or choose another --out",
        )
        .into());
    }
    let bundled = apprentice::experiment::Pools::bundled();
    let pools = apprentice::experiment::Pools::new(
        args.speech_manifest.unwrap_or(bundled.speech_manifest),
        args.gesture_dir.unwrap_or(bundled.gesture_dir),
    );
    let (speech, gesture) = (pools.speech(None)?, pools.gesture(None)?);
    let r = apprentice::fusion::reliability::Reliability::new(
        speech.evaluation(),
        gesture.evaluation(),
    );
    let json = serde_json::to_string_pretty(&r.to_file()).expect("evaluations serialise");
    apprentice::io::write_atomic(&args.out, format!("{json}\n").as_bytes())
        .with_context(|| format!("{}: cannot write", args.out.display()))?;
    outln!(
        "speech {:.1}% right ({}), gesture {:.1}% right ({}); saved {}",
        100.0 * r.speech().accuracy(),
        speech.source.display(),
        100.0 * r.gesture().accuracy(),
        gesture.source.display(),
        args.out.display()
    );
    Ok(())
}

fn eval(args: NeuronEvalArgs) -> anyhow::Result<()> {
    let neuron = load(args.neuron.as_ref())?;
    print_errors(&neuron)?;
    for path in plot::heat_maps(&neuron, &args.out.join("fig6"))? {
        outln!("wrote {}", path.display());
    }
    Ok(())
}

fn print_errors(neuron: &FusionNeuron) -> anyhow::Result<()> {
    let t = *neuron.training();
    outln!(
        "quadratic neuron: K = {} harmonics (n = {}), ω = {}, δ = {} (grid lines {} apart), \
         α = {:.3e}, {} epochs, seed {}",
        t.encoding.harmonics,
        t.encoding.len(),
        t.encoding.phase,
        t.delta,
        1.0 / t.delta,
        t.learning_rate,
        t.epochs,
        t.seed
    );
    outln!("case     grid      mean |error|  max |error|");
    for case in Case::ALL {
        for (name, points) in [("train", t.grid), ("valid", 100)] {
            let e = neuron.errors(case, points);
            outln!(
                "{:<8} {name} {points:>3}² {:>12.5} {:>12.5}",
                case.as_str(),
                e.mean,
                e.max
            );
        }
    }
    let eq: Vec<f64> = Case::ALL
        .iter()
        .map(|&c| neuron.quantisation_error(c, t.grid, 100))
        .collect();
    outln!(
        "quantisation error e_q (validation 100² against the nearest training {}² point): agree {:.5}, differ {:.5}, average {:.5} (paper: 0.05984)",
        t.grid,
        eq[0],
        eq[1],
        eq.iter().sum::<f64>() / eq.len() as f64
    );
    Ok(())
}
