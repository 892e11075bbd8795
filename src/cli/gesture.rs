//! `apprentice gesture …` and `gesture-eval`: the gesture channel from the command line.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context as _;

use apprentice::advisor::load_gesture_model;
use apprentice::error::InputError;
use apprentice::gesture::augment::Augmentation;
use apprentice::gesture::eval::{skeleton_files, Report, TRAINER_TABLE_HEADER};
use apprentice::gesture::features::FeatureOptions;
use apprentice::gesture::import::read_skeleton;
use apprentice::gesture::live::{StreamAddr, STALL};
use apprentice::gesture::model::{GestureModel, TrainOptions, DEFAULT_MODEL};
use apprentice::gesture::performer::Performers;
use apprentice::gesture::skeleton::to_native_csv;
use apprentice::gesture::synth;

/// Gesture files: synthesise, train, classify.
#[derive(Debug, clap::Args)]
pub struct GestureArgs {
    #[command(subcommand)]
    pub command: GestureCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum GestureCommand {
    /// Write synthetic skeleton recordings: train/, test/ and continuous/
    Synth(SynthArgs),
    /// Train both GWR layers on labelled recordings and save the model
    Train(GestureTrainArgs),
    /// Classify gesture files: final label and confidence, or the live window
    Classify(ClassifyArgs),
    /// Convert a MediaPipe or MSRC-12 file to the native CSV format
    Convert(ConvertArgs),
}

#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Folder to write into [default: recordings/gestures, with --trainer
    /// recordings/gestures/trainers/PROFILE]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of every variation
    #[arg(long, default_value_t = synth::DEFAULT_SEED)]
    pub seed: u64,
    /// Write another trainer's recordings: a profile of --profiles (single repetitions and
    /// continuous sessions), instead of the training and test sets
    #[arg(long)]
    pub trainer: Option<String>,
    /// Performer profiles file [default: the committed recordings/gestures/trainers.toml]
    #[arg(long)]
    pub profiles: Option<PathBuf>,
    /// Write into a folder that holds files already (the committed recordings among them)
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, clap::Args)]
pub struct GestureTrainArgs {
    /// Labelled training recordings: folders of them or files
    #[arg(default_value = "recordings/gestures/train")]
    pub inputs: Vec<PathBuf>,
    /// Enrolment: continue training this model on the inputs instead of starting over
    #[arg(long, value_name = "MODEL")]
    pub from: Option<PathBuf>,
    /// Do not add mirrored copies (left ↔ right, go_left ↔ go_right) of the recordings
    #[arg(long)]
    pub no_mirror: bool,
    /// Mirrored copies as they are, not varied (an earlier committed model's training)
    #[arg(long)]
    pub plain_mirrors: bool,
    /// Variants keep the recordings' heights (no taller or shorter trainer with the same reach)
    #[arg(long)]
    pub same_height: bool,
    /// Seeded variants (speed, amplitude, height, position, noise, dropouts) per recording
    #[arg(long, default_value_t = Augmentation::default().variants)]
    pub variants: usize,
    /// Absolute lengths instead of lengths relative to the person's size
    #[arg(long)]
    pub absolute: bool,
    /// The paper's descriptors only: no depth of the hand in front of the head
    #[arg(long)]
    pub no_depth: bool,
    /// No sideways position of the hand within its recent range (the model before it; with
    /// `--no-depth` too: the paper's descriptors only)
    #[arg(long)]
    pub no_extent: bool,
    /// α: sideways and forward lengths are divided by the person's reach, size^α (1: reach
    /// proportional to height, the model before; 0: a reach that does not follow the height)
    #[arg(long, value_name = "ALPHA", value_parser = parse_exponent,
          default_value_t = FeatureOptions::default().reach_exponent)]
    pub reach_exponent: f64,
    /// Layer 2 says still only if its nearest gesture neuron is more than 1 + MARGIN times as
    /// far as its nearest still neuron (0: the nearest neuron's label, the paper's rule)
    /// [default: 0.3; with --from: the model's own]
    #[arg(long, value_name = "MARGIN", value_parser = parse_margin)]
    pub still_margin: Option<f64>,
    /// Where to save the model (an existing file, the committed model among them, is
    /// replaced only with --force)
    #[arg(long, default_value = DEFAULT_MODEL)]
    pub out: PathBuf,
    /// Replace an existing --out file
    #[arg(long)]
    pub force: bool,
    /// Training epochs of each layer (Table I: 100)
    #[arg(long, default_value_t = TrainOptions::default().layer1.epochs)]
    pub epochs: usize,
    /// Seed of the initial neurons and the presentation order
    #[arg(long, default_value_t = TrainOptions::default().seed)]
    pub seed: u64,
}

#[derive(Debug, clap::Args)]
pub struct ClassifyArgs {
    /// Gesture files (native CSV or JSONL, MediaPipe JSONL or long CSV, MSRC-12)
    #[arg(required_unless_present = "stream")]
    pub files: Vec<PathBuf>,
    /// Listen for a live skeleton stream instead (a FIFO path or tcp://127.0.0.1:PORT, port 0:
    /// any free one, said on stderr) and print each advice as it fires, until the tracker leaves
    #[arg(long, value_name = "ADDR", conflicts_with_all = ["files", "live"])]
    pub stream: Option<StreamAddr>,
    /// One JSON object per line
    #[arg(long)]
    pub json: bool,
    /// Print the window's (time, label, confidence) every 3 frames
    #[arg(long)]
    pub live: bool,
    /// With --live, pace the output at the recording's own speed
    #[arg(long, requires = "live")]
    pub realtime: bool,
    /// Trained gesture model [default: the committed models/gesture.json]
    #[arg(long = "gesture-model", visible_alias = "model")]
    pub model: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// A skeleton file in any supported format
    pub input: PathBuf,
    /// The native CSV to write
    pub output: PathBuf,
}

pub fn gesture(args: GestureArgs) -> anyhow::Result<()> {
    match args.command {
        GestureCommand::Synth(a) => synth_cmd(a),
        GestureCommand::Train(a) => train_cmd(a),
        GestureCommand::Classify(a) => classify_cmd(a),
        GestureCommand::Convert(a) => convert_cmd(a),
    }
}

fn load_model(path: Option<PathBuf>) -> anyhow::Result<Arc<GestureModel>> {
    Ok(Arc::new(load_gesture_model(path.as_deref())?))
}

/// An error naming `path` when it is a file, or a folder with something in it, unless `force`:
/// nothing recorded is replaced by accident.
fn refuse_to_overwrite(path: &std::path::Path, force: bool) -> anyhow::Result<()> {
    let what = match std::fs::read_dir(path).map(|mut entries| entries.next().is_some()) {
        Ok(true) => "holds files already",
        Ok(false) => return Ok(()),
        Err(_) if path.exists() => "exists already",
        Err(_) => return Ok(()),
    };
    if force {
        return Ok(());
    }
    Err(apprentice::error::InputError::new(
        path,
        format!("{what}; pass --force to replace it, or choose another --out"),
    )
    .into())
}

fn synth_cmd(a: SynthArgs) -> anyhow::Result<()> {
    let (files, out) = match &a.trainer {
        Some(name) => {
            let path = a.profiles.clone().unwrap_or_else(Performers::default_path);
            let profiles = Performers::load(&path)?;
            let trainer = profiles.get(name)?;
            let out = a
                .out
                .unwrap_or_else(|| PathBuf::from("recordings/gestures/trainers").join(name));
            refuse_to_overwrite(&out, a.force)?;
            let files = synth::write_trainer_recordings(&out, name, trainer, a.seed);
            (files, out)
        }
        None => {
            let out = a
                .out
                .unwrap_or_else(|| PathBuf::from("recordings/gestures"));
            refuse_to_overwrite(&out, a.force)?;
            (synth::write_recordings(&out, a.seed), out)
        }
    };
    let files = files?;
    outln!(
        "wrote {} synthetic recordings under {} (seed {})",
        files.len(),
        out.display(),
        a.seed
    );
    Ok(())
}

fn train_cmd(a: GestureTrainArgs) -> anyhow::Result<()> {
    // Before the training, not after it: the answer is the same, and quicker.
    refuse_to_overwrite(&a.out, a.force)?;
    let mut recordings = Vec::new();
    for input in a.inputs.iter().map(|i| apprentice::bundled::resolve(i)) {
        let files = if input.is_dir() {
            skeleton_files(&input)?
        } else {
            vec![input]
        };
        for f in files {
            let rec = read_skeleton(&f)?;
            recordings.push((f, rec));
        }
    }
    let start = Instant::now();
    let mut model = match &a.from {
        Some(base) => GestureModel::load(base)?.enrol(&recordings, a.epochs, a.seed),
        None => {
            let mut options = TrainOptions {
                seed: a.seed,
                features: FeatureOptions {
                    body_relative: !a.absolute,
                    depth: !a.no_depth,
                    reach_exponent: a.reach_exponent,
                    extent: !a.no_extent,
                },
                augmentation: Augmentation {
                    mirror: !a.no_mirror,
                    vary_mirrors: !a.plain_mirrors,
                    variants: a.variants,
                    ..if a.same_height {
                        Augmentation::same_height()
                    } else {
                        Augmentation::default()
                    }
                },
                ..TrainOptions::default()
            };
            options.layer1.epochs = a.epochs;
            options.layer2.epochs = a.epochs;
            GestureModel::train(&recordings, options)
        }
    }?;
    if let Some(m) = a.still_margin {
        model.hierarchy.still_margin = m;
    }
    let elapsed = start.elapsed();
    model.save(&a.out)?;
    outln!(
        "trained on {} recordings, {} epochs: layer 1 {} neurons, layer 2 {} neurons (paper: 337, 316) in {:.2} s",
        recordings.len(),
        a.epochs,
        model.hierarchy.layer1.len(),
        model.hierarchy.layer2.len(),
        elapsed.as_secs_f64()
    );
    outln!("saved {}", a.out.display());
    Ok(())
}

fn classify_cmd(a: ClassifyArgs) -> anyhow::Result<()> {
    let model = load_model(a.model)?;
    if let Some(addr) = &a.stream {
        return classify_stream_cmd(addr, model, a.json);
    }
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for f in &a.files {
        let rec = read_skeleton(f)?;
        for g in &rec.gaps {
            eprintln!(
                "{}: warning: {} not tracked from {:.2} s to {:.2} s ({} frames), held at its last position",
                f.display(),
                g.joint.as_str(),
                g.from,
                g.to,
                g.frames
            );
        }
        if a.live {
            let mut s = model.stream();
            let (start, t0) = (Instant::now(), rec.frames.first().map_or(0.0, |f| f.t));
            for frame in &rec.frames {
                if a.realtime {
                    let due = Duration::from_secs_f64((frame.t - t0).max(0.0));
                    if let Some(wait) = due.checked_sub(start.elapsed()) {
                        std::thread::sleep(wait);
                    }
                }
                let Some(o) = s.push(frame) else { continue };
                if a.json {
                    let v = serde_json::json!({
                        "file": f, "time": o.time, "label": o.label,
                        "confidence": o.confidence, "advice": o.advice,
                    });
                    writeln!(out, "{v}")?;
                } else {
                    let advice = o
                        .advice
                        .map_or(String::new(), |a| format!("  → advice {}", a.label));
                    writeln!(
                        out,
                        "{}\t{:.2}\t{}\t{}{advice}",
                        f.display(),
                        o.time,
                        o.label,
                        o.confidence
                    )?;
                }
                out.flush()?;
            }
        } else {
            let r = model.classify_recording(f, &rec);
            if a.json {
                writeln!(
                    out,
                    "{}",
                    serde_json::to_string(&r).context("serialising a result")?
                )?;
            } else {
                writeln!(out, "{}\t{}\t{}", f.display(), r.label, r.confidence)?;
            }
        }
    }
    Ok(())
}

fn convert_cmd(a: ConvertArgs) -> anyhow::Result<()> {
    let rec = read_skeleton(&a.input)?;
    apprentice::io::write_atomic(&a.output, to_native_csv(&rec.frames).as_bytes())
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    outln!(
        "wrote {} frames to {}",
        rec.frames.len(),
        a.output.display()
    );
    Ok(())
}

/// Evaluate the gesture channel over the test recordings.
#[derive(Debug, clap::Args)]
pub struct GestureEvalArgs {
    /// Folder of labelled single repetitions; its `continuous/` sessions are scored too
    #[arg(long, default_value = "recordings/gestures/test")]
    pub dir: PathBuf,
    /// Trained gesture model [default: the committed models/gesture.json]
    #[arg(long = "gesture-model", visible_alias = "model")]
    pub model: Option<PathBuf>,
    /// Print the matrix and the per-file results as one JSON object
    #[arg(long)]
    pub json: bool,
    /// One table row per trainer profile: ROOT/PROFILE for every profile of --profiles
    #[arg(long, value_name = "ROOT", conflicts_with = "dir")]
    pub trainers: Option<PathBuf>,
    /// Performer profiles files, one or more (their profiles together; a name in two files is
    /// an error) [default: the committed recordings/gestures/trainers.toml]
    #[arg(long, num_args = 1..)]
    pub profiles: Vec<PathBuf>,
    /// With --trainers: only the profiles marked held_out (the fresh held-out set has no others)
    #[arg(long, requires = "trainers")]
    pub held_out: bool,
}

pub fn gesture_eval(args: GestureEvalArgs) -> anyhow::Result<()> {
    let model = load_model(args.model)?;
    if let Some(root) = &args.trainers {
        let files = match args.profiles.is_empty() {
            true => vec![Performers::default_path()],
            false => args.profiles.clone(),
        };
        // Every file's profiles, in the files' order; a name twice is an error naming both.
        let mut trainers: Vec<(String, bool, PathBuf)> = Vec::new();
        for path in &files {
            for (name, t) in Performers::load(path)?.trainers {
                if let Some((_, _, first)) = trainers.iter().find(|(n, ..)| *n == name) {
                    return Err(apprentice::error::InputError::new(
                        path,
                        format!("trainer {name:?} is also in {}", first.display()),
                    )
                    .into());
                }
                trainers.push((name, t.held_out, path.clone()));
            }
        }
        if !args.json {
            outln!("{TRAINER_TABLE_HEADER}");
        }
        let mut reports = Vec::new();
        for (name, held_out, _) in trainers.iter().filter(|(_, h, _)| *h || !args.held_out) {
            let r = Report::of_dir(&model, &root.join(name))?;
            if args.json {
                outln!(
                    "{}",
                    serde_json::json!({"trainer": name, "held_out": held_out, "report": r.to_json()})
                );
            } else {
                outln!(
                    "{}",
                    r.row(name, if *held_out { "held out" } else { "tuned" })
                );
            }
            reports.push(r);
        }
        if reports.len() > 1 && !args.json {
            let role = format!("{} profiles", reports.len());
            outln!("{}", Report::merged(&reports).row("**total**", &role));
        }
        return Ok(());
    }
    let r = Report::of_dir(&model, &apprentice::bundled::resolve(&args.dir))?;
    if args.json {
        outln!("{}", r.to_json());
    } else {
        write!(std::io::stdout(), "{}", r.render())?;
    }
    Ok(())
}

/// α of `--reach-exponent`: a number from 0 to 1.
fn parse_exponent(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(a) if (0.0..=1.0).contains(&a) => Ok(a),
        _ => Err(format!("expected a number from 0 to 1, got {s:?}")),
    }
}

fn parse_margin(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(m) if (0.0..=10.0).contains(&m) => Ok(m),
        _ => Err(format!("expected a number from 0 to 10, got {s:?}")),
    }
}

/// `gesture classify --stream`: each advice on stdout as it fires, the stream's events on
/// stderr, until the first tracker leaves.
fn classify_stream_cmd(
    addr: &StreamAddr,
    model: Arc<GestureModel>,
    json: bool,
) -> anyhow::Result<()> {
    use apprentice::gesture::live::{classify_stream, listen, Heard};
    let listener =
        listen(addr, true).map_err(|e| InputError::new(addr.to_string(), e.to_string()))?;
    let addr = listener.addr.to_string();
    eprintln!("listening on {addr}");
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut failed: Option<std::io::Error> = None;
    let advise = |out: &mut std::io::StdoutLock, time: f64, advice: &apprentice::advice::Advice| {
        let line = if json {
            serde_json::json!({"stream": addr, "time": time, "advice": advice}).to_string()
        } else {
            format!("{addr}\t{time:.2}\t{}\t{}", advice.label, advice.confidence)
        };
        writeln!(out, "{line}").and_then(|()| out.flush())
    };
    classify_stream(&listener, model, &mut |heard, status| {
        let written = match heard {
            Heard::Connected => {
                eprintln!("{addr}: tracker connected");
                Ok(())
            }
            Heard::Output(o) => match o.advice {
                Some(a) => advise(&mut out, o.time, &a),
                None => Ok(()),
            },
            Heard::Skipped => {
                eprintln!(
                    "{addr}: skipped {}",
                    status.problem.as_deref().unwrap_or("a line")
                );
                Ok(())
            }
            Heard::Gap => {
                eprintln!("{addr}: no frame for {} s: a gap", STALL.as_secs_f64());
                Ok(())
            }
            Heard::Closed(flushed) => {
                let r = flushed.map_or(Ok(()), |(t, a)| advise(&mut out, t, &a));
                eprintln!(
                    "{addr}: tracker left: {} frames, {} lines skipped, {} gaps",
                    status.frames, status.skipped, status.gaps
                );
                r
            }
        };
        if let Err(e) = written {
            failed.get_or_insert(e);
        }
    });
    match failed {
        Some(e) => Err(e).context("writing the advice"),
        None => Ok(()),
    }
}
