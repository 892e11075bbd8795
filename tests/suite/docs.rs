//! The docs' figures that a quick command produces are that command's output. Tables and
//! listings are *generated*: a block between `<!-- make-docs: apprentice ARGS … -->` and
//! `<!-- /make-docs -->` is what that command prints, and `scripts/make-docs` rewrites every
//! such block (this module's `generated_blocks_are_their_commands_output` with `MAKE_DOCS=1`);
//! figures quoted in prose or in a table's cell are checked here against the output of the
//! command the doc names next to them. Each distinct command runs once for all the checks.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use assert_cmd::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn doc(name: &str) -> String {
    std::fs::read_to_string(root().join(name)).unwrap()
}

/// What one run of the program left: its standard output and the folder `{out}` stood for.
struct Run {
    stdout: String,
    out: PathBuf,
}

/// A run, once it has been made.
type Slot = Arc<OnceLock<Arc<Run>>>;

/// Runs `apprentice ARGS` once per process, however many checks ask for it; `{out}` in an
/// argument is a fresh empty folder of the run's own, left under target/tmp.
fn run_once(args: &[&str]) -> Arc<Run> {
    static RUNS: OnceLock<Mutex<HashMap<Vec<String>, Slot>>> = OnceLock::new();
    let key: Vec<String> = args.iter().map(|a| a.to_string()).collect();
    let slot = {
        let mut runs = RUNS.get_or_init(Default::default).lock().unwrap();
        runs.entry(key).or_default().clone()
    };
    slot.get_or_init(|| {
        // Under target/ (the runs live as long as the process, and statics are never dropped,
        // so the folders of runs over an hour old, earlier processes', are removed first).
        static SWEPT: OnceLock<()> = OnceLock::new();
        SWEPT.get_or_init(|| {
            let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
            for entry in std::fs::read_dir(env!("CARGO_TARGET_TMPDIR"))
                .into_iter()
                .flatten()
            {
                let Ok(entry) = entry else { continue };
                let old = entry
                    .metadata()
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t < hour_ago);
                if old && entry.file_name().to_string_lossy().starts_with("docs-") {
                    let _ = std::fs::remove_dir_all(entry.path());
                }
            }
        });
        let out = tempfile::Builder::new()
            .prefix("docs-")
            .tempdir_in(env!("CARGO_TARGET_TMPDIR"))
            .unwrap()
            .keep();
        let args: Vec<String> = args
            .iter()
            .map(|a| a.replace("{out}", &out.display().to_string()))
            .collect();
        let done = Command::cargo_bin("apprentice")
            .unwrap()
            .current_dir(root())
            .args(&args)
            .output()
            .unwrap();
        assert!(
            done.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&done.stderr)
        );
        Arc::new(Run {
            stdout: String::from_utf8(done.stdout).unwrap(),
            out,
        })
    })
    .clone()
}

fn run(args: &[&str]) -> String {
    run_once(args).stdout.clone()
}

/// The docs whose blocks are generated and whose figures are checked: the README and every
/// page of docs/ but the dated history.
fn current_docs() -> Vec<PathBuf> {
    let mut docs = vec![root().join("README.md")];
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md") && !p.ends_with("history.md"))
        .collect();
    pages.sort();
    docs.extend(pages);
    docs
}

const OPEN: &str = "<!-- make-docs: ";
const CLOSE: &str = "<!-- /make-docs -->";

/// One generated block: its command and the filters that cut the command's output (or the
/// table of this module it is, `<!-- make-docs: table NAME -->`, or a committed file that a
/// script writes, `<!-- make-docs: file PATH | … -->`), and where its text lies in the doc (the
/// lines between the two comments).
struct Block {
    args: Vec<String>,
    filters: Vec<(String, String)>,
    table: Option<String>,
    file: Option<String>,
    body: std::ops::Range<usize>,
}

/// The generated blocks of a doc, in order. The opening comment reads
/// `<!-- make-docs: apprentice ARGS [| from TEXT] [| to TEXT] [| before TEXT] -->`: the output
/// from the first line that starts with `from`'s text, to the next line that starts with
/// `to`'s (that line included) or before the next that starts with `before`'s.
fn blocks(text: &str) -> Vec<Block> {
    let mut found = Vec::new();
    let mut at = 0;
    // A comment that opens a line (the docs also name the syntax in a sentence).
    while let Some(start) = text[at..]
        .match_indices(OPEN)
        .map(|(i, _)| at + i)
        .find(|&i| i == 0 || text.as_bytes()[i - 1] == b'\n')
    {
        let line_end = start + text[start..].find('\n').expect("a line after the comment");
        let spec = text[start + OPEN.len()..line_end]
            .strip_suffix(" -->")
            .unwrap_or_else(|| panic!("{:?} should end with -->", &text[start..line_end]));
        let body_start = line_end + 1;
        let body_end = body_start
            + text[body_start..]
                .find(CLOSE)
                .unwrap_or_else(|| panic!("{spec:?}: no {CLOSE}"));
        if let Some(name) = spec.strip_prefix("table ") {
            found.push(Block {
                args: Vec::new(),
                filters: Vec::new(),
                table: Some(name.to_string()),
                file: None,
                body: body_start..body_end,
            });
            at = body_end;
            continue;
        }
        let mut parts = spec.split(" | ");
        let command = parts.next().unwrap();
        let file = command.strip_prefix("file ").map(str::to_string);
        let args: Vec<String> = command
            .strip_prefix("apprentice ")
            .or(file.as_ref().map(|_| ""))
            .unwrap_or_else(|| panic!("{command:?} should start with `apprentice `"))
            .split_whitespace()
            .map(|a| a.trim_matches('"').to_string())
            .collect();
        let filters = parts
            .map(|f| {
                let (kind, arg) = f.split_once(' ').unwrap_or((f, ""));
                assert!(["from", "to", "before"].contains(&kind), "filter {f:?}");
                (kind.to_string(), arg.trim_matches('"').to_string())
            })
            .collect();
        found.push(Block {
            args,
            filters,
            table: None,
            file,
            body: body_start..body_end,
        });
        at = body_end;
    }
    found
}

/// The lines of `output` a block's filters keep.
fn cut(output: &str, filters: &[(String, String)]) -> String {
    let mut lines: Vec<&str> = output.lines().collect();
    for (kind, arg) in filters {
        let starts = |l: &&str| l.starts_with(arg.as_str());
        match kind.as_str() {
            "from" => {
                let i = lines
                    .iter()
                    .position(starts)
                    .unwrap_or_else(|| panic!("no line starts with {arg:?} in\n{output}"));
                lines.drain(..i);
            }
            "to" | "before" => {
                let i = lines
                    .iter()
                    .skip(1)
                    .position(starts)
                    .unwrap_or_else(|| panic!("no line starts with {arg:?} in\n{output}"))
                    + 1;
                lines.truncate(if kind == "to" { i + 1 } else { i });
            }
            _ => unreachable!(),
        }
    }
    let mut text = lines.join("\n");
    text.push('\n');
    text
}

/// A block's text from its command's output now: the output as it is, inside the block's
/// code fence if it has one.
fn generate(block: &Block, old: &str) -> String {
    if let Some(name) = &block.table {
        return table(name);
    }
    let output = match &block.file {
        Some(path) => cut(&doc(path), &block.filters),
        None => {
            let args: Vec<&str> = block.args.iter().map(String::as_str).collect();
            cut(&run_once(&args).stdout, &block.filters)
        }
    };
    match old.lines().next() {
        Some(fence) if fence.starts_with("```") => format!("{fence}\n{output}```\n"),
        _ => output,
    }
}

/// The tables made of several runs' figures, by the name their block gives.
fn table(name: &str) -> String {
    match name {
        "speech-sets" => speech_sets_table(),
        "pair-held-out" => pair_table(&["heldout", "heldout-joe"]),
        "pair-held-out-all" => pair_table(&["heldout", "heldout-joe", "heldout-phrasings"]),
        "hint-by-condition" => hint_by_condition_table(),
        "hint-sets" => hint_sets_table(),
        "one-best-at-its-choice" => one_best_at_its_choice_table(),
        "verified-old-new" => verified_old_new_table(),
        "heard" => heard_table(),
        "spotting-old-new" => spotting_old_new_table(),
        "measured" => measured_table(),
        _ => panic!("no table {name:?}"),
    }
}

/// `k/n`.
#[derive(Clone, Copy, Default)]
struct Count(usize, usize);

impl Count {
    fn of(text: &str) -> Count {
        let (k, n) = text.split_once('/').unwrap_or_else(|| panic!("{text:?}"));
        Count(k.parse().unwrap(), n.trim_end_matches(',').parse().unwrap())
    }

    /// `p` of `p %`, one decimal.
    fn pct(self) -> String {
        format!("{:.1}", 100.0 * self.0 as f64 / self.1 as f64)
    }

    fn add(self, other: Count) -> Count {
        Count(self.0 + other.0, self.1 + other.1)
    }

    /// `k/n = p % (lo–hi)`, the 95 % Wilson interval as `speech-eval` computes it, with the
    /// docs' spacing (`100 %`, not `100.0%`).
    fn share(self) -> String {
        let pct = |x: f64| format!("{:.1}", 100.0 * x).replace("100.0", "100");
        let (lo, hi) = apprentice::stats::wilson(self.0, self.1, 1.96);
        format!(
            "{}/{} = {} % ({}–{})",
            self.0,
            self.1,
            pct(self.0 as f64 / self.1 as f64),
            pct(lo),
            pct(hi)
        )
    }
}

impl std::fmt::Display for Count {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "{}/{}", self.0, self.1)
    }
}

/// The figures of one `speech-eval` report the docs' speech tables are made of.
struct Eval {
    right: Count,
    accepted: Count,
    rejected: Count,
    word_error_rate: String,
    word_for_word: Count,
    /// By condition: right and accepted, labels right, unrelated rejected.
    conditions: Vec<(String, Count, Count, Count)>,
    /// With two recognisers: commands right and accepted by either (the oracle bound).
    oracle: Option<Count>,
    /// By condition: the word error rate of the commands' 1-best and those word for word.
    word_errors: Vec<(String, String, Count)>,
    /// By voice (`accuracy per speaker`): labels right.
    speakers: Vec<(String, Count)>,
}

impl Eval {
    /// `speech-eval --manifest recordings/speech/SET.tsv`, with `--transcripts` or
    /// `--with-transcripts` and a stored Whisper transcript file when given.
    fn of(set: &str, whisper: Option<(&str, &str)>) -> Eval {
        let transcripts = whisper.map(|(o, m)| (o, format!("recordings/speech/whisper/{m}.tsv")));
        let whisper: Vec<&str> = transcripts
            .iter()
            .flat_map(|(o, f)| [*o, f.as_str()])
            .collect();
        Eval::with(set, &whisper)
    }

    /// `speech-eval --manifest recordings/speech/SET.tsv` with these options.
    fn with(set: &str, options: &[&str]) -> Eval {
        let manifest = format!("recordings/speech/{set}.tsv");
        let mut args = vec!["speech-eval", "--manifest", &manifest];
        args.extend(options);
        Eval::of_report(&run(&args))
    }

    /// The figures of a `speech-eval` report.
    fn of_report(report: &str) -> Eval {
        let line = |p: &str| report.lines().find(|l| l.starts_with(p)).unwrap();
        let word = |l: &str, n: usize| l.split_whitespace().nth(n).unwrap().to_string();
        let shares = line("right and accepted:");
        let wer = line("transcripts of the commands");
        let (_, wer) = wer.split_once("word error rate ").unwrap();
        let conditions = report
            .lines()
            .skip_while(|l| !l.starts_with("by condition"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                let c = Count::of;
                (w[0].to_string(), c(w[1]), c(w[4]), c(w[7]))
            })
            .collect();
        Eval {
            right: Count::of(&word(line("overall:"), 1)),
            accepted: Count::of(&word(shares, 3)),
            rejected: Count::of(&word(shares, 9)),
            word_error_rate: wer.split('%').next().unwrap().to_string(),
            word_for_word: Count::of(wer.rsplit(' ').next().unwrap()),
            conditions,
            oracle: report
                .lines()
                .find(|l| l.starts_with("  oracle bound"))
                .map(|l| Count::of(&word(l, 5))),
            word_errors: report
                .lines()
                .skip_while(|l| !l.starts_with("transcripts of the commands"))
                .skip(1)
                .take_while(|l| l.starts_with("  "))
                .map(|l| {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    let rate = w[4].trim_end_matches('%').to_string();
                    (w[0].to_string(), rate, Count::of(w[w.len() - 1]))
                })
                .collect(),
            speakers: report
                .lines()
                .skip_while(|l| !l.starts_with("accuracy per speaker"))
                .skip(1)
                .take_while(|l| l.starts_with("  "))
                .map(|l| {
                    let w: Vec<&str> = l.split_whitespace().collect();
                    (w[0].to_string(), Count::of(w[1]))
                })
                .collect(),
        }
    }
}

/// docs/speech.md's first table: each recogniser on the tuning and the two held-out sets.
fn speech_sets_table() -> String {
    let mut t = String::from(
        "| set | recogniser | word error rate (word for word) | labels right | right and accepted (95 % interval) | unrelated rejected (95 % interval) |\n|---|---|---|---|---|---|\n",
    );
    let sets = [
        ("tuning", "tuning", "tune-all"),
        ("**held out**", "**held out**", "heldout"),
        (
            "**second held out** (neural voice)",
            "**second held out**",
            "heldout-joe",
        ),
    ];
    for (first, then, set) in sets {
        for (i, (name, model)) in [
            ("PocketSphinx, verified (the product)", None),
            ("Whisper tiny.en, 1-best rule", Some("tiny.en")),
            ("Whisper base, 1-best rule", Some("base")),
        ]
        .into_iter()
        .enumerate()
        {
            let e = Eval::of(set, model.map(|m| ("--transcripts", m)));
            t.push_str(&format!(
                "| {} | {name} | {} % ({}) | {} | {} | {} |\n",
                if i == 0 { first } else { then },
                e.word_error_rate,
                e.word_for_word,
                e.right,
                e.accepted.share(),
                e.rejected.share()
            ));
        }
    }
    t
}

/// docs/speech.md's table of Whisper base without and with the lexicon's hint, by condition:
/// right and accepted / labels right / commands, unrelated rejected.
fn hint_by_condition_table() -> String {
    let mut t = String::from(
        "| set | condition | Whisper base, no hint | Whisper base, the lexicon's hint |\n|---|---|---|---|\n",
    );
    let sets = [
        (
            "tuning (`tune.tsv`)",
            "tuning",
            "tune",
            &[
                ("original", "first recordings"),
                ("clean", "clean"),
                ("white20", "white noise 20 dB"),
                ("white10", "white noise 10 dB"),
                ("white5", "white noise 5 dB"),
                ("room", "medium room"),
            ][..],
        ),
        (
            "**held out** (`heldout.tsv`, never tuned on)",
            "**held out**",
            "heldout",
            &[
                ("clean", "clean"),
                ("pink20", "pink noise 20 dB"),
                ("pink10", "pink noise 10 dB"),
                ("pink5", "pink noise 5 dB"),
                ("hall", "large hall"),
            ][..],
        ),
    ];
    for (first, then, set, conditions) in sets {
        let evals = [
            Eval::of(set, Some(("--transcripts", "base"))),
            Eval::of(set, Some(("--transcripts", "base-hint"))),
        ];
        for (i, (condition, name)) in conditions.iter().enumerate() {
            t.push_str(&format!(
                "| {} | {name} |",
                if i == 0 { first } else { then }
            ));
            for e in &evals {
                let (_, a, r, u) = e.conditions.iter().find(|c| c.0 == *condition).unwrap();
                t.push_str(&format!(" {} / {} /{}, {u} |", a.0, r.0, a.1));
            }
            t.push('\n');
        }
        t.push_str(&format!("| {then} | **all** |"));
        for e in &evals {
            let (a, u) = (e.accepted, e.rejected);
            let (lo, hi) = apprentice::stats::wilson(a.0, a.1, 1.96);
            t.push_str(&format!(
                " **{}** ({} %, {:.1}–{:.1}) / {} /{}, **{}**/{} ({} %) |",
                a.0,
                a.pct(),
                100.0 * lo,
                100.0 * hi,
                e.right.0,
                a.1,
                u.0,
                u.1,
                u.pct().replace("100.0", "100")
            ));
        }
        t.push('\n');
    }
    t
}

/// docs/speech.md's table of both Whisper models without → with the hint on every set:
/// commands right and accepted, unrelated rejected.
fn hint_sets_table() -> String {
    let mut t = String::from("| set | tiny.en | base |\n|---|---|---|\n");
    for (name, set) in [
        ("whole tuning set (`tune-all.tsv`)", "tune-all"),
        ("held out (`heldout.tsv`)", "heldout"),
        ("second held out (`heldout-joe.tsv`)", "heldout-joe"),
        (
            "third held out (`heldout-phrasings.tsv`, WordNet's phrasings)",
            "heldout-phrasings",
        ),
    ] {
        t.push_str(&format!("| {name} |"));
        for model in ["tiny.en", "base"] {
            let hint = format!("{model}-hint");
            let (a, b) = (
                Eval::of(set, Some(("--transcripts", model))),
                Eval::of(set, Some(("--transcripts", &hint))),
            );
            t.push_str(&format!(
                " {} → {} of {}; {} → {} |",
                a.accepted.0, b.accepted.0, a.accepted.1, a.rejected, b.rejected
            ));
        }
        t.push('\n');
    }
    t
}

/// The verified rule as it was before the spotting match reached it: ρ alone at θρ = −0.45,
/// the N-best rule under the Levenshtein γ, no heard-word-for-word rule.
const OLD_VERIFIED: &[&str] = &[
    "--ratio-threshold=-0.45",
    "--agree",
    "off",
    "--nbest-agree",
    "off",
    "--nbest-insertion-cost",
    "4",
    "--nbest-outside-cost",
    "4",
    "--heard",
    "off",
];

/// The conditions of the tuning set `tune.tsv` and the held-out sets, as the tables name them.
const TUNE_CONDITIONS: &[(&str, &str)] = &[
    ("original", "first recordings"),
    ("clean", "clean"),
    ("white20", "white noise 20 dB"),
    ("white10", "white noise 10 dB"),
    ("white5", "white noise 5 dB"),
    ("room", "medium room"),
];
const HELD_OUT_CONDITIONS: &[(&str, &str)] = &[
    ("clean", "clean"),
    ("pink20", "pink noise 20 dB"),
    ("pink10", "pink noise 10 dB"),
    ("pink5", "pink noise 5 dB"),
    ("hall", "large hall"),
];

impl Eval {
    /// A condition's word error rate (`56.2`) and its commands word for word.
    fn word_error(&self, name: &str) -> (&str, Count) {
        let (_, rate, whole) = self
            .word_errors
            .iter()
            .find(|c| c.0 == name)
            .unwrap_or_else(|| panic!("no condition {name}"));
        (rate, *whole)
    }

    /// A voice's labels right.
    fn speaker(&self, name: &str) -> Count {
        self.speakers
            .iter()
            .find(|s| s.0 == name)
            .unwrap_or_else(|| panic!("no voice {name}"))
            .1
    }

    /// A condition's right and accepted, labels right and unrelated rejected; `all` for the
    /// whole set.
    fn condition(&self, name: &str) -> (Count, Count, Count) {
        if name == "all" {
            return (self.accepted, self.right, self.rejected);
        }
        let (_, a, r, u) = self
            .conditions
            .iter()
            .find(|c| c.0 == name)
            .unwrap_or_else(|| panic!("no condition {name}"));
        (*a, *r, *u)
    }
}

/// docs/speech.md's table of the 1-best rule when it was chosen, with every recogniser at its
/// setting of then: labels right / right and accepted /commands, unrelated rejected.
fn one_best_at_its_choice_table() -> String {
    let mut t = String::from(
        "| set | condition | Whisper tiny.en, 1-best rule | Whisper base, 1-best rule | PocketSphinx, verified (the product) | PocketSphinx 1-best, 1-best rule |\n|---|---|---|---|---|---|\n",
    );
    let levenshtein = [
        "--insertion-cost",
        "4",
        "--outside-cost",
        "4",
        "--heard",
        "off",
    ];
    fn with<'a>(first: &[&'a str], then: &[&'a str]) -> Vec<&'a str> {
        [first, then].concat()
    }
    let whisper = |m| format!("recordings/speech/whisper/{m}.tsv");
    let (tiny, base) = (whisper("tiny.en"), whisper("base"));
    for (name, set, conditions) in [
        ("tuning", "tune", TUNE_CONDITIONS),
        ("**held out**", "heldout", HELD_OUT_CONDITIONS),
    ] {
        let evals = [
            Eval::with(set, &with(&["--transcripts", &tiny], &levenshtein)),
            Eval::with(set, &with(&["--transcripts", &base], &levenshtein)),
            Eval::with(set, OLD_VERIFIED),
            Eval::with(set, &with(&["--one-best"], &levenshtein)),
        ];
        for (condition, label) in conditions.iter().chain([&("all", "**all**")]) {
            t.push_str(&format!("| {name} | {label} |"));
            for e in &evals {
                let (a, r, u) = e.condition(condition);
                t.push_str(&format!(" {} / {} /{}, {u} |", r.0, a.0, a.1));
            }
            t.push('\n');
        }
    }
    t
}

/// docs/speech.md's table of the verified rule and the N-best rule before → since the spotting
/// match reached them (the heard-word-for-word rule, later, left out): right and accepted
/// /commands, unrelated rejected.
fn verified_old_new_table() -> String {
    let mut t = String::from(
        "| set | condition | verified (the product) | N-best rule |\n|---|---|---|---|\n",
    );
    let whole = [
        ("clean", "clean"),
        ("original", "first recordings"),
        ("white20", "white 20 dB"),
        ("white10", "white 10 dB"),
        ("white5", "white 5 dB"),
        ("room", "room"),
    ];
    let held_out = [
        ("clean", "clean"),
        ("pink20", "pink 20 dB"),
        ("pink10", "pink 10 dB"),
        ("pink5", "pink 5 dB"),
        ("hall", "large hall"),
    ];
    let nbest = ["--confidence", "nbest"];
    let old_nbest = [&nbest[..], &OLD_VERIFIED[5..9]].concat();
    for (name, set, conditions) in [
        ("whole tuning set", "tune-all", &whole[..]),
        ("tuning (`tune.tsv`)", "tune", &[][..]),
        ("**held out**", "heldout", &held_out[..]),
        ("**second held out** (Piper joe)", "heldout-joe", &[][..]),
    ] {
        let evals = [
            (
                Eval::with(set, OLD_VERIFIED),
                Eval::with(set, &["--heard", "off"]),
            ),
            (Eval::with(set, &old_nbest), Eval::with(set, &nbest)),
        ];
        for (condition, label) in conditions.iter().chain([&("all", "**all**")]) {
            t.push_str(&format!("| {name} | {label} |"));
            for (old, new) in &evals {
                let ((a, _, u), (b, _, v)) = (old.condition(condition), new.condition(condition));
                let shares = if *condition == "all" && set.starts_with("heldout") {
                    (
                        format!(" ({} → {} %)", a.pct(), b.pct()),
                        format!(" ({} → {} %)", u.pct(), v.pct()),
                    )
                } else {
                    Default::default()
                };
                t.push_str(&format!(
                    " {} → {} /{}{}, {} → {v}{} |",
                    a.0, b.0, a.1, shares.0, u.0, shares.1
                ));
            }
            t.push('\n');
        }
    }
    t
}

/// docs/speech.md's table of the 1-best rule's matching, the paper's Levenshtein → the spotting
/// match (the heard-word-for-word rule, later, left out): labels right / right and accepted,
/// before → since, /commands, unrelated rejected.
fn spotting_old_new_table() -> String {
    let mut t = String::from(
        "| set | condition | Whisper tiny.en | Whisper base | PocketSphinx 1-best (`--one-best`) |\n|---|---|---|---|---|\n",
    );
    let whisper = |m| format!("recordings/speech/whisper/{m}.tsv");
    let (tiny, base) = (whisper("tiny.en"), whisper("base"));
    let recognisers: [&[&str]; 3] = [
        &["--transcripts", &tiny],
        &["--transcripts", &base],
        &["--one-best"],
    ];
    let tune_rest = ["clean", "white20", "white10", "white5", "room"];
    let rows: &[(&str, &str, &str, &[&str])] = &[
        ("tuning", "tune", "first recordings", &["original"]),
        (
            "tuning",
            "tune",
            "clean, white 20 / 10 / 5 dB, room",
            &tune_rest,
        ),
        ("tuning", "tune", "**all**", &["all"]),
        (
            "whole tuning set",
            "tune-all",
            "all (`tune-all.tsv`)",
            &["all"],
        ),
        ("**held out**", "heldout", "clean", &["clean"]),
        ("**held out**", "heldout", "pink noise 20 dB", &["pink20"]),
        ("**held out**", "heldout", "pink noise 10 dB", &["pink10"]),
        ("**held out**", "heldout", "pink noise 5 dB", &["pink5"]),
        ("**held out**", "heldout", "large hall", &["hall"]),
        ("**held out**", "heldout", "**all**", &["all"]),
        (
            "**second held out** (Piper joe)",
            "heldout-joe",
            "all",
            &["all"],
        ),
    ];
    for (name, set, label, conditions) in rows {
        t.push_str(&format!("| {name} | {label} |"));
        for r in recognisers {
            let old = Eval::with(
                set,
                &[
                    r,
                    &[
                        "--insertion-cost",
                        "4",
                        "--outside-cost",
                        "4",
                        "--heard",
                        "off",
                    ],
                ]
                .concat(),
            );
            let new = Eval::with(set, &[r, &["--heard", "off"]].concat());
            let sum = |e: &Eval| {
                conditions.iter().map(|c| e.condition(c)).fold(
                    (Count::default(), Count::default(), Count::default()),
                    |(a, b, c), (x, y, z)| (a.add(x), b.add(y), c.add(z)),
                )
            };
            let ((a, r, u), (b, q, v)) = (sum(&old), sum(&new));
            let shares = if *set == "heldout" && conditions == &["all"] {
                (format!(" ({} %)", b.pct()), format!(" ({} %)", v.pct()))
            } else {
                Default::default()
            };
            t.push_str(&format!(
                " {} / {} → {} / {} /{}{}, {} → {v}{} |",
                r.0, a.0, q.0, b.0, a.1, shares.0, u.0, shares.1
            ));
        }
        t.push('\n');
    }
    t
}

/// docs/speech.md's table of the heard-word-for-word rule: right and accepted without → with
/// it, and the unrelated sentences rejected (the same both ways, or `a → b`).
fn heard_table() -> String {
    let mut t = String::from(
        "| set | recogniser | right and accepted, without | right and accepted, with | unrelated rejected (both) |\n|---|---|---|---|---|\n",
    );
    for (name, set, conditions) in [
        ("held out (`heldout.tsv`)", "heldout", "clean / pink 20 dB"),
        (
            "second held out (`heldout-joe.tsv`)",
            "heldout-joe",
            "clean / pink 20 dB",
        ),
        (
            "third held out (`heldout-phrasings.tsv`, WordNet's phrasings)",
            "heldout-phrasings",
            "clean / pink 20 / pink 10 dB",
        ),
    ] {
        let (off, on) = (Eval::with(set, &["--heard", "off"]), Eval::with(set, &[]));
        let both = |a: Count, b: Count, f: &dyn Fn(Count) -> String| {
            if (a.0, a.1) == (b.0, b.1) {
                f(b)
            } else {
                format!("{} → {}", f(a), f(b))
            }
        };
        t.push_str(&format!(
            "| {name} | PocketSphinx, verified | {} | {} | {} |\n",
            off.accepted.share(),
            on.accepted.share(),
            both(off.rejected, on.rejected, &Count::share)
        ));
        let picked: Vec<&str> = ["clean", "pink20", "pink10"]
            .into_iter()
            .take(conditions.matches('/').count() + 1)
            .collect();
        let list = |e: &Eval, f: fn((Count, Count, Count)) -> Count| {
            picked
                .iter()
                .map(|c| f(e.condition(c)).to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        let (rej_off, rej_on) = (list(&off, |c| c.2), list(&on, |c| c.2));
        t.push_str(&format!(
            "| {}, {conditions} | PocketSphinx, verified | {} | {} | {} |\n",
            name.split(" (").next().unwrap(),
            list(&off, |c| c.0),
            list(&on, |c| c.0),
            if rej_off == rej_on {
                rej_on
            } else {
                format!("{rej_off} → {rej_on}")
            }
        ));
    }
    let mut figures = Vec::new();
    let mut unchanged = true;
    for set in ["heldout", "heldout-joe"] {
        let mut of_set = Vec::new();
        for model in ["tiny.en", "base"] {
            let f = format!("recordings/speech/whisper/{model}.tsv");
            let off = Eval::with(set, &["--transcripts", &f, "--heard", "off"]);
            let on = Eval::with(set, &["--transcripts", &f]);
            unchanged &= (off.accepted.0, off.rejected.0) == (on.accepted.0, on.rejected.0);
            of_set.push(on.accepted.to_string());
        }
        figures.push(of_set.join(", "));
    }
    assert!(
        unchanged,
        "Whisper's held-out figures now change with the rule"
    );
    t.push_str(&format!(
        "| held out, second held out | Whisper tiny.en and base, 1-best rule | unchanged ({}) | unchanged | unchanged |\n",
        figures.join("; ")
    ));
    t
}

/// `speech-eval --confidence paper --manifest recordings/speech/SET.tsv`, in the order of
/// arguments results.md's checks run it (one run for both).
fn paper_eval(set: &str) -> Eval {
    let manifest = format!("recordings/speech/{set}.tsv");
    Eval::of_report(&run(&[
        "speech-eval",
        "--confidence",
        "paper",
        "--manifest",
        &manifest,
    ]))
}

/// docs/speech.md's table "Measured": each set under γA, the N-best rule (the spotting costs;
/// in brackets the paper's Levenshtein γ) and the verified rule without the heard-word-for-word
/// rule (`--heard off`; in brackets ρ alone at θρ = −0.45 as it was before the second
/// evidence): labels right, right and accepted, unrelated rejected.
fn measured_table() -> String {
    let mut t = String::from(
        "| set | rule | right | right and accepted | unrelated rejected |\n|---|---|---|---|---|\n",
    );
    let share = |c: Count| format!("{c} = {} %", c.pct());
    let nbest = ["--confidence", "nbest"];
    let old_nbest = [&nbest[..], &OLD_VERIFIED[5..9]].concat();
    let verified = |set: &str| {
        (
            Eval::with(set, &["--heard", "off"]),
            Eval::with(set, OLD_VERIFIED),
        )
    };
    let product = |set: &str, name: &str, rule: &str| {
        let (e, old) = verified(set);
        format!(
            "| {name} | templates, **verified confidence ≥ 0.5** ({rule}) | **{}** | **{} %** ({} %) | **{}** ({}) |\n",
            share(e.right),
            e.accepted.pct(),
            old.accepted.pct(),
            share(e.rejected),
            old.rejected
        )
    };
    let rows = [
        (
            "tuning",
            "tuning",
            "tune",
            "the product: θρ = 3 and the second evidence; in brackets ρ alone at θρ = −0.45",
        ),
        (
            "**held out**",
            "**held out**",
            "heldout",
            "the product; in brackets ρ alone at θρ = −0.45",
        ),
        (
            "**second held out** (Piper joe, neural; evaluated once)",
            "**second held out**",
            "heldout-joe",
            "the product; in brackets ρ alone",
        ),
    ];
    for (i, (first, then, set, rule)) in rows.into_iter().enumerate() {
        let paper = paper_eval(set);
        t.push_str(&format!(
            "| {first} | templates, γA ≥ 0.5 | {} | {} % | {} |\n",
            share(paper.right),
            paper.accepted.pct(),
            share(paper.rejected)
        ));
        let (e, old) = (Eval::with(set, &nbest), Eval::with(set, &old_nbest));
        t.push_str(&format!(
            "| {then} | templates, N-best confidence ≥ 0.5 (spotting costs ¾; Levenshtein in brackets) | {} | {} % ({} %) | {} ({}) |\n",
            share(e.right),
            e.accepted.pct(),
            old.accepted.pct(),
            share(e.rejected),
            old.rejected
        ));
        t.push_str(&product(set, then, rule));
        if i == 0 {
            t.push_str(&product(
                "tune-all",
                "whole tuning set (`tune-all.tsv`, 11 voices)",
                "the product",
            ));
        }
    }
    // The first recordings, with labels right by voice (`accuracy per speaker`).
    let report = run(&[
        "speech-eval",
        "--manifest",
        "recordings/speech/manifest.tsv",
        "--heard",
        "off",
    ]);
    let (e, old) = verified("manifest");
    let mut voices: Vec<(&str, Count)> = Vec::new();
    for l in report
        .lines()
        .skip_while(|l| !l.starts_with("accuracy per speaker"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
    {
        let w: Vec<&str> = l.split_whitespace().collect();
        let voice = w[0].split('-').next().unwrap();
        match voices.iter_mut().find(|(v, _)| *v == voice) {
            Some((_, c)) => *c = c.add(Count::of(w[1])),
            None => voices.push((voice, Count::of(w[1]))),
        }
    }
    voices.sort_by_key(|(v, _)| std::cmp::Reverse(v.starts_with("festival")));
    let voices: Vec<String> = voices.iter().map(|(v, c)| format!("{v} {c}")).collect();
    t.push_str(&format!(
        "| first recordings | verified confidence ≥ 0.5 | {} ({}) | {} % ({} %) | {} ({}) |\n",
        share(e.right),
        voices.join(", "),
        e.accepted.pct(),
        old.accepted.pct(),
        e.rejected,
        old.rejected
    ));
    t
}

/// docs/speech.md's tables of the two recognisers: the held-out sets' by-condition lines
/// summed, for each recogniser alone and for the pair, with their Wilson intervals.
fn pair_table(sets: &[&str]) -> String {
    let mut t = String::from(
        "| recogniser | clean | pink20 | pink10 | pink5 | hall | all |\n|---|---|---|---|---|---|---|\n",
    );
    for (name, whisper) in [
        ("PocketSphinx (the product's rule)", None),
        ("Whisper base, hint", Some(("--transcripts", "base-hint"))),
        (
            "Whisper tiny.en, hint",
            Some(("--transcripts", "tiny.en-hint")),
        ),
        (
            "pocketsphinx+whisper (base, hint)",
            Some(("--with-transcripts", "base-hint")),
        ),
        (
            "pocketsphinx+whisper (tiny.en, hint)",
            Some(("--with-transcripts", "tiny.en-hint")),
        ),
    ] {
        let evals: Vec<Eval> = sets.iter().map(|s| Eval::of(s, whisper)).collect();
        let mut row = format!("| {name} |");
        for condition in ["clean", "pink20", "pink10", "pink5", "hall"] {
            let (mut accepted, mut rejected) = (Count::default(), Count::default());
            for (c, a, _, r) in evals.iter().flat_map(|e| &e.conditions) {
                if c == condition {
                    accepted = accepted.add(*a);
                    rejected = rejected.add(*r);
                }
            }
            row.push_str(&format!(" {} ({rejected}) |", accepted.share()));
        }
        let sum = |f: fn(&Eval) -> Count| evals.iter().map(f).fold(Count::default(), Count::add);
        row.push_str(&format!(
            " {} ({}) |\n",
            sum(|e| e.accepted).share(),
            sum(|e| e.rejected).share()
        ));
        t.push_str(&row);
    }
    t
}

/// Every generated block of the README and docs/ is what its command prints now; with
/// `MAKE_DOCS=1` (`scripts/make-docs`) each block is rewritten instead. The commands run two
/// at a time, each once.
#[test]
fn generated_blocks_are_their_commands_output() {
    let docs: Vec<(PathBuf, String)> = current_docs()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    let all: Vec<(usize, Block)> = docs
        .iter()
        .enumerate()
        .flat_map(|(i, (_, text))| blocks(text).into_iter().map(move |b| (i, b)))
        .collect();
    assert!(all.len() > 50, "the docs' generated blocks: {}", all.len());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((_, b)) = all.get(i) else { break };
                if b.table.is_some() || b.file.is_some() {
                    continue;
                }
                let args: Vec<&str> = b.args.iter().map(String::as_str).collect();
                run_once(&args);
            });
        }
    });
    let write = std::env::var_os("MAKE_DOCS").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (d, (path, text)) in docs.iter().enumerate() {
        let mut new = String::new();
        let mut at = 0;
        for (_, b) in all.iter().filter(|(i, _)| *i == d) {
            let old = &text[b.body.clone()];
            let now = generate(b, old);
            if now != old {
                stale.push(format!(
                    "{}: {}\n--- the doc\n{old}--- the program\n{now}",
                    path.strip_prefix(root()).unwrap().display(),
                    b.table
                        .clone()
                        .or(b.file.clone())
                        .unwrap_or_else(|| format!("apprentice {}", b.args.join(" ")))
                ));
            }
            new.push_str(&text[at..b.body.start]);
            new.push_str(&now);
            at = b.body.end;
        }
        new.push_str(&text[at..]);
        if write && new != *text {
            let tmp = path.with_extension("md.make-docs");
            std::fs::write(&tmp, &new).unwrap();
            std::fs::rename(&tmp, path).unwrap();
        }
    }
    assert!(
        write || stale.is_empty(),
        "{} generated blocks are stale (scripts/make-docs rewrites them):\n{}",
        stale.len(),
        stale.join("\n")
    );
}

/// docs/speech.md's Fig. 7a is `speech-eval --confidence paper`'s matrix, line for line.
#[test]
fn the_speech_docs_fig_7a_is_the_programs() {
    let report = run(&["speech-eval", "--confidence", "paper"]);
    let matrix: Vec<&str> = report
        .lines()
        .skip_while(|l| !l.starts_with("confusion matrix"))
        .skip(1)
        .take_while(|l| !l.starts_with("accuracy per speaker"))
        .collect();
    assert_eq!(matrix.len(), 8, "{report}");
    let speech = doc("docs/speech.md");
    let at = speech
        .find("The first recordings under the paper's rule")
        .expect("the Fig. 7a section");
    let block: Vec<&str> = speech[at..]
        .lines()
        .skip_while(|l| *l != "```")
        .skip(1)
        .take_while(|l| *l != "```")
        .collect();
    assert_eq!(block, matrix);
}

/// docs/gesture.md's example of `gesture classify --live`: the first advice of the session.
#[test]
fn the_gesture_docs_first_advice_is_the_programs() {
    let out = run(&[
        "gesture",
        "classify",
        "--live",
        "recordings/gestures/continuous/session-1.csv",
    ]);
    let first = out.lines().find(|l| l.contains("→ advice")).unwrap();
    let shown = first.replace("recordings/gestures/continuous/", "…/");
    assert!(
        doc("docs/gesture.md").contains(&format!("#   {shown}")),
        "docs/gesture.md should show {shown:?}"
    );
}

/// `gesture-eval --trainers recordings/gestures/freshN --held-out` with the profiles up to
/// the set's own (`fresh.toml` … `freshN.toml`; the first set is `fresh`), as the docs name it.
fn fresh_eval(n: usize) -> String {
    let g = "recordings/gestures";
    let set = if n == 1 {
        "fresh".to_string()
    } else {
        format!("fresh{n}")
    };
    let mut args = vec![
        "gesture-eval".to_string(),
        "--trainers".into(),
        format!("{g}/{set}"),
        "--held-out".into(),
        "--profiles".into(),
        format!("{g}/trainers.toml"),
        format!("{g}/fresh.toml"),
    ];
    args.extend((2..=n).map(|k| format!("{g}/fresh{k}.toml")));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run(&args)
}

/// The total row of fresh set `n`'s [`fresh_eval`]: profiles, single repetitions right,
/// sessions exact.
fn gesture_totals(n: usize) -> (usize, Count, Count) {
    totals_of(fresh_eval(n).lines().last().unwrap())
}

/// `| **total** | 14 profiles | 559/560 = 99.8 % | 0.98 | 28/28 | +0.23 s |`, or a profile's
/// row (one profile).
fn totals_of(row: &str) -> (usize, Count, Count) {
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let profiles = cells[2].split(' ').next().unwrap().parse().unwrap_or(1);
    let right = Count::of(cells[3].split(' ').next().unwrap());
    (profiles, right, Count::of(cells[5]))
}

/// The held-out gesture figures of docs/results.md and docs/gesture.md (the ten fresh sets
/// and the committed trainers' files, held out and tuned) are the total rows of the commands
/// they name; the test repetitions are `gesture-eval`'s accuracy.
#[test]
fn the_gesture_totals_are_the_programs() {
    let fresh: Vec<(usize, Count, Count)> = (1..=10).map(gesture_totals).collect();
    let [f1, f2, f3, f4, f5, f6, f7, f8, f9, f10] = fresh[..] else {
        unreachable!()
    };
    for (key, (profiles, right, exact)) in [
        ("sixth fresh held-out set", f6),
        ("seventh fresh held-out set", f7),
        ("eighth fresh held-out set", f8),
        ("ninth fresh held-out set", f9),
        ("**tenth fresh held-out set**", f10),
    ] {
        assert_row_holds(
            "docs/results.md",
            key,
            &[
                format!("{profiles} profiles × 40"),
                format!("| {right} ("),
                format!("/ {} exact", exact.0),
            ],
        );
    }
    for (key, f) in [
        ("eighth fresh held-out set", f8),
        ("ninth fresh held-out set", f9),
        ("**tenth fresh held-out set**", f10),
    ] {
        assert_row_holds(
            "docs/gesture.md",
            key,
            &[
                format!("{} profiles × 40 repetitions, {} sessions", f.0, f.2 .1),
                format!("| **{}", f.1),
                format!("sessions **{}", f.2 .0),
            ],
        );
    }
    assert_row_holds(
        "README.md",
        "In short: on voices",
        &[format!(
            "gestures of {} held-out trainer profiles are right {} times of {}",
            f10.0, f10.1 .0, f10.1 .1
        )],
    );
    let seen = [f5, f4, f3, f2, f1];
    let mut figures = vec![format!(
        "({} × 40; seen)",
        seen.map(|(p, _, _)| p.to_string()).join(", ")
    )];
    figures.extend(seen.iter().map(|(_, right, _)| right.to_string()));
    figures.extend(seen.iter().map(|(_, _, exact)| {
        if exact.0 == exact.1 {
            format!("{}", exact.0)
        } else {
            format!("{} of {}", exact.0, exact.1)
        }
    }));
    assert_row_holds("docs/results.md", "fifth … first fresh sets", &figures);
    for (key, (profiles, right, exact)) in [
        ("new trainers, seventh fresh set", f7),
        ("new trainers, sixth fresh set", f6),
        ("new trainers, fifth fresh set", f5),
        ("new trainers, fourth fresh set", f4),
        ("new trainers, third fresh set", f3),
        ("new trainers, second fresh set", f2),
        ("new trainers, fresh set (", f1),
    ] {
        assert_row_holds(
            "docs/gesture.md",
            key,
            &[
                format!("({profiles} × 40, {} sessions", exact.1),
                format!("| **{right}"),
                format!("sessions **{exact}"),
            ],
        );
    }

    // The committed trainers' files, by role.
    let out = run(&["gesture-eval", "--trainers", "recordings/gestures/trainers"]);
    let role = |r: &str| {
        out.lines()
            .filter(|l| l.split('|').nth(2).is_some_and(|c| c.trim() == r))
            .map(totals_of)
            .fold(
                (0, Count::default(), Count::default()),
                |(p, a, e), (q, b, f)| (p + q, a.add(b), e.add(f)),
            )
    };
    let (held_out, tuned) = (role("held out"), role("tuned"));
    assert_row_holds(
        "docs/results.md",
        "new trainers, committed files",
        &[
            format!(
                "{} held-out (seen) + {} tuned profiles",
                held_out.0, tuned.0
            ),
            format!("/ {} sessions", held_out.2 .1 + tuned.2 .1),
            format!("held out {}, tuned {}", held_out.1, tuned.1),
            format!("/ {} exact", held_out.2 .0 + tuned.2 .0),
        ],
    );
    assert_row_holds(
        "docs/gesture.md",
        "new trainers, original held-out set",
        &[
            format!("({} × 40, {} sessions", held_out.0, held_out.2 .1),
            format!("| **{}**", held_out.1),
            format!("sessions **{} exact", held_out.2),
        ],
    );
    assert_row_holds(
        "docs/gesture.md",
        "new trainers, tuned profiles",
        &[
            format!("({} × 40 committed files, {} sessions", tuned.0, tuned.2 .1),
            format!("| **{}**", tuned.1),
            format!("sessions **{}**", tuned.2),
        ],
    );

    // The held-out test repetitions: `gesture-eval`'s accuracy.
    let out = run(&["gesture-eval"]);
    let accuracy = out.lines().find(|l| l.starts_with("accuracy ")).unwrap();
    let n = accuracy.split_whitespace().nth(1).unwrap();
    assert_row_holds(
        "docs/results.md",
        "| gesture, held-out test repetitions",
        &[format!("| {n} = ")],
    );
    assert_row_holds(
        "docs/gesture.md",
        "| accuracy on the 32 test repetitions",
        &[format!("| **{n} = ")],
    );
}

/// The figures of a `speech-eval` report the docs quote: labels right and unrelated
/// rejected ("overall: 66/84 correct (78.6%); unrelated rejected: 22/30 (73.3%); …"), and the
/// share right and accepted with its interval ("right and accepted: 60/84 = 71.4% (61.0-80.0%);
/// …").
struct SpeechFigures {
    right: String,
    rejected: String,
    accepted: String,
    lo: String,
    hi: String,
}

impl SpeechFigures {
    fn of(report: &str) -> SpeechFigures {
        let line = |p: &str| report.lines().find(|l| l.starts_with(p)).unwrap();
        let overall = line("overall:");
        let rejected = overall
            .split("unrelated rejected: ")
            .nth(1)
            .and_then(|r| r.split_whitespace().next())
            .unwrap();
        let share = line("right and accepted:").split(" = ").nth(1).unwrap();
        let (accepted, rest) = share.split_once("% (").unwrap();
        let (lo, rest) = rest.split_once('-').unwrap();
        SpeechFigures {
            right: overall.split_whitespace().nth(1).unwrap().into(),
            rejected: rejected.into(),
            accepted: accepted.into(),
            lo: lo.into(),
            hi: rest.split('%').next().unwrap().into(),
        }
    }
}

/// Every row of docs/results.md whose command is a plain `speech-eval` (the product's rule over
/// the stored PocketSphinx N-best) starts its figure cell with what that command prints:
/// labels right, then (but for the first recordings) the share right and accepted, then the
/// unrelated sentences rejected.
#[test]
fn the_results_speech_rows_are_the_programs() {
    let results = doc("docs/results.md");
    let mut checked = 0;
    for row in results.lines() {
        let cells: Vec<&str> = row.split(" | ").collect();
        let Some(command) = cells.last() else {
            continue;
        };
        let Some(args) = command
            .trim_end_matches(" |")
            .strip_prefix("`apprentice speech-eval")
            .and_then(|c| c.strip_suffix('`'))
        else {
            continue;
        };
        let args: Vec<&str> = args.split_whitespace().collect();
        if args.iter().any(|a| a.contains("transcripts")) {
            continue;
        }
        let mut all = vec!["speech-eval"];
        all.extend(&args);
        let out = run(&all);
        let f = SpeechFigures::of(&out);
        let figure = cells[cells.len() - 2];
        assert!(figure.starts_with(&format!("{} ", f.right)), "{row}\n{out}");
        assert!(
            figure.contains(&format!("/ {}", f.rejected)),
            "{row}\n{out}"
        );
        if !args.is_empty() {
            assert!(
                figure.contains(&format!("/ {} %", f.accepted)),
                "{row}\n{out}"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 6, "the six speech rows of the product's rule");
}

/// `R/N / P % (lo–hi) / K/M` of a `speech-eval` report: labels right, the share right and
/// accepted with its interval, unrelated rejected — the shape of the Whisper rows.
fn whisper_cell(manifest: &str, transcripts: &str) -> String {
    let out = run(&[
        "speech-eval",
        "--manifest",
        &format!("recordings/speech/{manifest}.tsv"),
        "--transcripts",
        &format!("recordings/speech/whisper/{transcripts}.tsv"),
    ]);
    let f = SpeechFigures::of(&out);
    format!(
        "{} / {} % ({}–{}) / {}",
        f.right, f.accepted, f.lo, f.hi, f.rejected
    )
}

/// The Whisper rows of docs/results.md are what `speech-eval --transcripts` prints for the
/// stored transcripts they name, each cell in the row's order.
#[test]
fn the_results_whisper_rows_are_the_programs() {
    let results = doc("docs/results.md");
    let rows: &[(&str, &str, &[&str])] = &[
        (
            "Whisper tiny.en / base transcripts, 1-best rule",
            "heldout",
            &["tiny.en", "base"],
        ),
        (
            "**second held out**, Whisper tiny.en / base",
            "heldout-joe",
            &["tiny.en", "base"],
        ),
        (
            "(`tune.tsv`), Whisper base without / with",
            "tune",
            &["base", "base-hint"],
        ),
        (
            "**held out**, Whisper base without / with",
            "heldout",
            &["base", "base-hint"],
        ),
        (
            "**second held out**, Whisper base without / with",
            "heldout-joe",
            &["base", "base-hint"],
        ),
    ];
    for (key, manifest, files) in rows {
        let row = results
            .lines()
            .find(|l| l.contains(key))
            .unwrap_or_else(|| panic!("no row {key:?}"));
        let mut rest = row;
        for f in *files {
            let cell = whisper_cell(manifest, f);
            let at = rest
                .find(&cell)
                .unwrap_or_else(|| panic!("{key}: {f} should read {cell:?}:\n{row}"));
            rest = &rest[at + cell.len()..];
        }
    }
}

/// The runs of `scripts/make-experiments`, the folder each wrote under docs/experiments/ and
/// the arguments (`{out}` for `--out`); the docs' blocks that show their tables run the same.
const EXPERIMENTS: &[(&str, &[&str])] = &[
    ("paper", &["experiment", "--out", "{out}"]),
    (
        "fig8",
        &[
            "experiment",
            "--conditions",
            "fig8",
            "--speech-manifest",
            "recordings/speech/heldout.tsv",
            "--gesture-dir",
            "recordings/gestures/trainers/new-user",
            "--out",
            "{out}",
        ],
    ),
    (
        "fig9",
        &[
            "experiment",
            "--conditions",
            "fig9",
            "--speech-manifest",
            "recordings/speech/heldout.tsv",
            "--gesture-dir",
            "recordings/gestures/trainers/new-user",
            "--out",
            "{out}",
        ],
    ),
    (
        "trainers",
        &[
            "experiment",
            "--conditions",
            "autonomous",
            "--profiles",
            "examples/trainers",
            "--out",
            "{out}",
        ],
    ),
];

/// The grid of `scripts/make-experiments`: about 18 s of CPU, beyond the docs checks' share of
/// `make test`, so the docs show it from the committed files (docs/experiments/grid/report.md)
/// and this run is checked by `scripts/make-docs` (`-- --ignored`).
const GRID: (&str, &[&str]) = ("grid", &["experiment", "--grid", "--out", "{out}"]);

/// docs/experiments/ holds, byte for byte, what `scripts/make-experiments`' runs write now
/// (curves, summaries, plots, Fig. 7, reports): a change to a channel or the learner that moves
/// a figure fails here until the script is run again.
#[test]
fn the_committed_experiments_are_what_the_runs_write() {
    assert_experiments_are_current(EXPERIMENTS);
}

/// The same for the grid (`scripts/make-docs` runs it; 18 s of CPU).
#[test]
#[ignore = "18 s of CPU: scripts/make-docs checks it"]
fn the_committed_grid_is_what_its_run_writes() {
    assert_experiments_are_current(&[GRID]);
}

fn assert_experiments_are_current(runs: &[(&str, &[&str])]) {
    std::thread::scope(|s| {
        for (_, args) in runs {
            s.spawn(|| run_once(args));
        }
    });
    let mut stale = Vec::new();
    for (name, args) in runs {
        let committed = root().join("docs/experiments").join(name);
        let made = &run_once(args).out;
        let names = |dir: &Path| {
            let mut n: Vec<_> = std::fs::read_dir(dir)
                .unwrap()
                .map(|e| e.unwrap().file_name())
                .collect();
            n.sort();
            n
        };
        assert_eq!(names(&committed), names(made), "docs/experiments/{name}");
        for file in names(made) {
            if std::fs::read(committed.join(&file)).unwrap()
                != std::fs::read(made.join(&file)).unwrap()
            {
                stale.push(format!(
                    "docs/experiments/{name}/{}",
                    file.to_string_lossy()
                ));
            }
        }
    }
    assert!(
        stale.is_empty(),
        "stale (scripts/make-experiments writes them again): {stale:?}"
    );
}

/// results.md's table of the grid's tallies is the committed report's (better / tie / worse
/// cells, each method).
#[test]
fn the_results_grid_tallies_are_the_reports() {
    let report = doc("docs/experiments/grid/report.md");
    for (method, key) in [
        ("model", "| model (eqs. 2–5) |"),
        ("neuron", "| neuron (the paper's presets) |"),
        ("reliability", "| **reliability** |"),
    ] {
        let tally = report
            .lines()
            .skip_while(|l| !l.starts_with(&format!("multimodal ({method})")))
            .find(|l| l.starts_with("  final reward: better"))
            .unwrap();
        // "  final reward: better 20 / tie 8 / worse 8 of 36 cells (14 / 2 / 0 of 16 where both
        // err ≥ 20 %); episodes to level: 19 / 7 / 10 (14 / 1 / 1)"
        let n: Vec<&str> = tally
            .split(|c: char| !c.is_ascii_digit())
            .filter(|w| !w.is_empty())
            .collect();
        let [a, b, c, _, d, e, f, _, _, g, h, i, j, k, l] = n[..] else {
            panic!("{tally}")
        };
        let cells = [[a, b, c], [g, h, i], [d, e, f], [j, k, l]].map(|x| x.join(" / "));
        let bold = method == "reliability";
        let cells = cells.map(|c| if bold { format!("**{c}**") } else { c });
        assert_row_holds(
            "docs/results.md",
            key,
            &[format!(" {} |", cells.join(" | "))],
        );
    }
}

/// The sum of one recogniser's figures over several sets.
fn pooled(sets: &[&str], whisper: Option<(&str, &str)>) -> (Count, Count, Count) {
    sets.iter()
        .map(|s| Eval::of(s, whisper))
        .fold(Default::default(), |(a, r, o), e| {
            (
                a.add(e.accepted),
                r.add(e.rejected),
                o.add(e.oracle.unwrap_or_default()),
            )
        })
}

/// The table row or paragraph of `doc` that contains `key` holds each of `figures`, in order
/// after the key.
fn assert_row_holds(doc_name: &str, key: &str, figures: &[String]) {
    let text = doc(doc_name);
    let units: Vec<String> = text
        .split("\n\n")
        .flat_map(|p| {
            if p.starts_with('|') {
                p.lines().map(str::to_string).collect()
            } else {
                vec![p.split_whitespace().collect::<Vec<_>>().join(" ")]
            }
        })
        .collect();
    let row = units
        .iter()
        .find(|l| l.contains(key))
        .unwrap_or_else(|| panic!("{doc_name}: no line with {key:?}"));
    // The figures follow the key (a paragraph may hold several list items).
    let mut rest = &row[row.find(key).unwrap()..];
    for f in figures {
        let at = rest
            .find(f.as_str())
            .unwrap_or_else(|| panic!("{doc_name}: {key:?} should read {f:?} (in order):\n{row}"));
        rest = &rest[at + f.len()..];
    }
}

/// The speech figures results.md and the README quote from several runs: the word error
/// rates, the whole tuning set with each recogniser and the pair, and the three held-out sets
/// pooled (the sums of the runs' figures, as docs/speech.md's generated tables).
#[test]
fn the_quoted_speech_figures_are_the_programs() {
    let (ps, joe) = (Eval::of("heldout", None), Eval::of("heldout-joe", None));
    let whisper = |set, model| Eval::of(set, Some(("--transcripts", model)));
    let pair = |set, model| Eval::of(set, Some(("--with-transcripts", model)));
    let wer = |a: &Eval, b: &Eval| format!("{} % / {} %", a.word_error_rate, b.word_error_rate);
    assert_row_holds(
        "docs/results.md",
        "speech, word error rate of the commands' 1-best",
        &[
            format!("PocketSphinx {}", wer(&ps, &joe)),
            format!(
                "tiny.en {}",
                wer(
                    &whisper("heldout", "tiny.en"),
                    &whisper("heldout-joe", "tiny.en")
                )
            ),
            format!(
                "base {}",
                wer(&whisper("heldout", "base"), &whisper("heldout-joe", "base"))
            ),
        ],
    );

    let t = "tune-all";
    let (tiny, base) = (whisper(t, "tiny.en-hint"), whisper(t, "base-hint"));
    let (pair_base, pair_tiny) = (pair(t, "base-hint"), pair(t, "tiny.en-hint"));
    let tuning = Eval::of(t, None);
    assert_row_holds(
        "docs/results.md",
        "speech, **tuning** (`tune-all.tsv`, 11 voices), right and accepted",
        &[
            format!("| {} / {};", tuning.accepted, tuning.rejected),
            format!("tiny.en {} / {}", tiny.accepted, tiny.rejected),
            format!("base {} / {}", base.accepted, base.rejected),
            format!(
                "pair with base {} / {}",
                pair_base.accepted.share(),
                pair_base.rejected
            ),
            format!(
                "with tiny.en {} / {}",
                pair_tiny.accepted, pair_tiny.rejected
            ),
            format!(
                "right if either is: {} and {})",
                pair_base.oracle.unwrap().0,
                pair_tiny.oracle.unwrap().0
            ),
        ],
    );

    let all = ["heldout", "heldout-joe", "heldout-phrasings"];
    let (ps, ps_rejected, _) = pooled(&all, None);
    let (base, base_rejected, _) = pooled(&all, Some(("--transcripts", "base-hint")));
    let (tiny, tiny_rejected, _) = pooled(&all, Some(("--transcripts", "tiny.en-hint")));
    let (pair_base, pair_rejected, oracle) =
        pooled(&all, Some(("--with-transcripts", "base-hint")));
    let (pair_tiny, pair_tiny_rejected, _) =
        pooled(&all, Some(("--with-transcripts", "tiny.en-hint")));
    assert_row_holds(
        "docs/results.md",
        "speech, **all three held-out sets** pooled",
        &[
            format!("({} commands, {} unrelated;", ps.1, ps_rejected.1),
            format!("PocketSphinx {} / {ps_rejected};", ps.share()),
            format!(
                "Whisper base with the hint {} / {base_rejected} = {} %;",
                base.share(),
                base_rejected.pct()
            ),
            format!("tiny.en with the hint {tiny} / {tiny_rejected};"),
            format!(
                "pair with base {} / {pair_rejected} = {} %;",
                pair_base.share(),
                pair_rejected.pct()
            ),
            format!("with tiny.en {pair_tiny} / {pair_tiny_rejected};"),
            format!("oracle bound with base {oracle} |"),
        ],
    );
    assert_row_holds(
        "README.md",
        "Which recogniser `make run` uses",
        &[format!(
            "takes {} of {} commands and rejects {} of {} unrelated",
            base.0, base.1, base_rejected.0, base_rejected.1
        )],
    );
    assert_row_holds(
        "README.md",
        "Which recogniser `make run` uses",
        &[
            format!("PocketSphinx takes {} and rejects {}", ps.0, ps_rejected.0),
            format!("take {} and reject {}", pair_base.0, pair_rejected.0),
        ],
    );
    assert_row_holds(
        "README.md",
        "In short: on voices",
        &[
            format!("the product takes {} of {} commands with", base.0, base.1),
            format!(
                "Whisper base and {} with PocketSphinx, and rejects {} and {} of {} unrelated",
                ps.0, base_rejected.0, ps_rejected.0, ps_rejected.1
            ),
        ],
    );
}

/// The neuron's figures quoted from `fuse eval` (docs/fusion.md's e_q, results.md's row) and
/// the neuron counts of `gesture train` are what those commands print.
#[test]
fn the_fusion_and_training_figures_are_the_programs() {
    let out = run(&["fuse", "eval", "--out", "{out}"]);
    let row = |case: &str| {
        let l = out
            .lines()
            .find(|l| l.starts_with(case) && l.contains("valid"))
            .unwrap();
        let w: Vec<&str> = l.split_whitespace().collect();
        format!("{case} {} / {}", w[3], w[4])
    };
    assert_row_holds(
        "docs/results.md",
        "fusion neuron vs. the model",
        &[format!("| {}, {} |", row("agree"), row("differ"))],
    );
    let eq = out.lines().find(|l| l.starts_with("quantisation")).unwrap();
    let w: Vec<&str> = eq.split_whitespace().collect();
    // "… nearest training 20² point): agree 0.00829, differ 0.01132, average 0.00981 (paper: …"
    let at = w.iter().position(|x| *x == "agree").unwrap();
    assert_row_holds(
        "docs/fusion.md",
        "`fuse eval` also prints the paper's e_q(n)",
        &[format!(
            "agree {} differ {} average **{}**",
            w[at + 1],
            w[at + 3],
            w[at + 5]
        )],
    );

    let out = run(&["gesture", "train", "--out", "{out}/gesture.json"]);
    // "trained on 32 recordings, 100 epochs: layer 1 936 neurons, layer 2 627 neurons (…"
    let w: Vec<&str> = out.split_whitespace().collect();
    let at = w.iter().position(|x| *x == "layer").unwrap();
    let (first, second) = (w[at + 2], w[at + 6]);
    assert_row_holds(
        "docs/results.md",
        "neurons after training",
        &[format!("| {first}, {second} |")],
    );
    assert_row_holds(
        "docs/gesture.md",
        "| neurons after training",
        &[format!("layer 1: **{first}**, layer 2: **{second}**")],
    );
}

/// Every `$ apprentice …` example of the docs (an indented code block, the output on the
/// lines after it) prints what the doc shows: its standard output, or for a failing command
/// the first line of its error.
#[test]
fn the_docs_examples_print_what_they_show() {
    let mut checked = 0;
    for path in current_docs() {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let Some(command) = l.strip_prefix("    $ apprentice ") else {
                continue;
            };
            let args: Vec<&str> = command
                .split('#')
                .next()
                .unwrap()
                .split_whitespace()
                .collect();
            let shown: Vec<&str> = lines[i + 1..]
                .iter()
                .take_while(|l| l.starts_with("    ") && !l.starts_with("    $ "))
                .map(|l| &l[4..])
                .collect();
            let out = Command::cargo_bin("apprentice")
                .unwrap()
                .current_dir(root())
                .args(&args)
                .output()
                .unwrap();
            let printed = if out.status.success() {
                String::from_utf8(out.stdout).unwrap()
            } else {
                let err = String::from_utf8(out.stderr).unwrap();
                err.lines().next().unwrap_or("").to_string()
            };
            let printed: Vec<&str> = printed.lines().collect();
            assert_eq!(printed, shown, "{}: $ apprentice {command}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 9, "the docs' examples: {checked}");
}

/// A paired row of an experiment's report, `b − a`: Δ final reward and Δ episodes to the
/// level as printed (`+0.116 ± 0.032`, `-40.8 ± 7.0`).
fn paired(report: &str, b: &str, a: &str) -> (String, String) {
    let row = report
        .lines()
        .find(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() > 2 && w[0] == b && w[1] == a
        })
        .unwrap_or_else(|| panic!("no paired row {b} − {a}"));
    let w: Vec<&str> = row.split_whitespace().collect();
    let (final_at, episodes_at) = (2, if w[5] == "*" { 6 } else { 5 });
    (
        format!("{} ± {}", w[final_at], w[final_at + 2]),
        format!("{} ± {}", w[episodes_at], w[episodes_at + 2]),
    )
}

/// The docs' way of writing a figure: a minus sign for `-`.
fn minus(figure: &str) -> String {
    figure.replacen('-', "−", 1)
}

/// The figure with its sign turned (`b − a` read as `a − b`).
fn turned(figure: &str) -> String {
    match figure.chars().next() {
        Some('-') => figure.replacen('-', "+", 1),
        Some('+') => minus(&figure.replacen('+', "-", 1)),
        _ => figure.to_string(),
    }
}

/// Without its sign (`40.8 ± 7.0 episodes sooner`).
fn size(figure: &str) -> String {
    figure.trim_start_matches(['+', '-']).to_string()
}

/// The paired differences results.md quotes from the experiments it shows (the paper preset,
/// Figs. 8 and 9, the trainer profiles) are those runs' paired rows.
#[test]
fn the_results_paired_differences_are_the_experiments() {
    let out = |name: &str| {
        let (_, args) = EXPERIMENTS.iter().find(|(n, _)| *n == name).unwrap();
        run_once(args).stdout.clone()
    };
    let (tuned, fig8, fig9, trainers) = (out("paper"), out("fig8"), out("fig9"), out("trainers"));
    let m = |t: &str| format!("multimodal:method=neuron:theta_min={t}");
    let (m0, m25, m5, m75) = (m("0"), m("0.25"), m("0.5"), m("0.75"));
    let r = "docs/results.md";

    let (t, h) = (
        paired(&tuned, &m25, "speech"),
        paired(&fig9, &m25, "speech"),
    );
    assert_row_holds(
        r,
        "**Multimodal beats speech alone**",
        &[
            format!("{} / {} final", t.0, h.0),
            format!("{} / {} episodes sooner", size(&t.1), size(&h.1)),
        ],
    );
    assert_row_holds(
        "README.md",
        "In short: multimodal advice beats speech alone",
        &[format!("({} final reward held out)", h.0)],
    );
    let (t, h) = (
        paired(&tuned, &m25, "gesture"),
        paired(&fig9, &m25, "gesture"),
    );
    assert_row_holds(
        r,
        "**Multimodal does not beat gesture alone**",
        &[
            format!("(tuned {}, held out {})", minus(&t.0), minus(&h.0)),
            format!("({} episodes)", t.1),
            format!("({} episodes)", size(&h.1)),
        ],
    );
    let (t5, t75) = (paired(&tuned, &m5, &m25), paired(&tuned, &m75, &m25));
    let (h5, h75) = (paired(&fig8, &m5, &m25), paired(&fig8, &m75, &m25));
    let (t0, h0) = (paired(&tuned, &m25, &m0), paired(&fig8, &m25, &m0));
    assert_row_holds(
        r,
        "**θmin = 0.25 against the other thresholds**",
        &[
            format!(
                "({} and {} episodes tuned, {} and {} held out)",
                size(&t5.1),
                size(&t75.1),
                size(&h5.1),
                size(&h75.1)
            ),
            format!("above 0.75 ({})", turned(&h75.0)),
            format!("ties with 0.5 ({})", turned(&h5.0)),
            format!("(tuned {}, held out {})", minus(&t0.0), minus(&h0.0)),
            format!("sooner ({} episodes tuned", size(&t0.1)),
            format!("{} held out)", size(&h0.1)),
        ],
    );

    // The pools the runs drew from: the speech channel under the paper's γA, the gesture
    // channel's files, right as often as results.md says.
    let right = |args: &[&str], prefix: &str| {
        let report = run(args);
        let line = report.lines().find(|l| l.starts_with(prefix)).unwrap();
        let share = line
            .split_whitespace()
            .find(|w| w.contains('/'))
            .map(Count::of)
            .unwrap();
        format!("{:.0} %", 100.0 * share.0 as f64 / share.1 as f64)
    };
    let speech = |set: &str| {
        let manifest = format!("recordings/speech/{set}.tsv");
        right(
            &[
                "speech-eval",
                "--confidence",
                "paper",
                "--manifest",
                &manifest,
            ],
            "overall:",
        )
    };
    let gesture = |args: &[&str]| right(args, "accuracy ");
    assert_row_holds(
        r,
        "**Tuned** — the bundled recordings",
        &[format!(
            "speech pool {} right, gesture {}",
            speech("manifest"),
            gesture(&["gesture-eval"])
        )],
    );
    assert_row_holds(
        r,
        "**Held out** — channels as a new user meets them",
        &[
            format!("heldout.tsv`, {} right)", speech("heldout")),
            format!(
                "new-user`, {}",
                gesture(&[
                    "gesture-eval",
                    "--dir",
                    "recordings/gestures/trainers/new-user"
                ])
            ),
        ],
    );

    let final_reward = |condition: &str| {
        let row = trainers
            .lines()
            .find(|l| l.split_whitespace().next() == Some(condition))
            .unwrap();
        let v = row.split_whitespace().nth(2).unwrap();
        if v.starts_with('-') {
            minus(v)
        } else {
            format!("+{v}")
        }
    };
    assert_row_holds(
        r,
        "`paper` (both ways, the neuron, 0.3 of the steps)",
        &[
            format!(
                "{} below",
                minus(&paired(&trainers, "profile:parent", "profile:paper").0)
            ),
            format!("ends near 0 ({})", final_reward("profile:careless")),
            format!("at {};", final_reward("profile:busy-talker")),
            format!(
                "at {}, {} below",
                final_reward("profile:new-gesturer"),
                size(&paired(&trainers, "profile:paper", "profile:new-gesturer").0)
            ),
        ],
    );
}

/// Where docs/gesture.md's table names a profile of a held-out set with its single repetitions
/// right (`small-quick 39/40`), that is the profile's row of the set's `gesture-eval
/// --trainers … --held-out`.
#[test]
fn the_gesture_docs_profiles_are_the_programs() {
    let gesture = doc("docs/gesture.md");
    let mut checked = 0;
    for (n, key) in [
        (10, "**tenth fresh held-out set**"),
        (9, "ninth fresh held-out set"),
        (8, "eighth fresh held-out set"),
        (7, "new trainers, seventh fresh set"),
        (6, "new trainers, sixth fresh set"),
        (5, "new trainers, fifth fresh set"),
        (4, "new trainers, fourth fresh set"),
        (3, "new trainers, third fresh set"),
        (2, "new trainers, second fresh set"),
        (1, "new trainers, fresh set ("),
    ] {
        let out = fresh_eval(n);
        let row = gesture.lines().find(|l| l.contains(key)).unwrap();
        // The figure cell only: the command cell names files, not profiles.
        let figures = row.split(" | ").nth(1).unwrap();
        for profile_row in out.lines().filter(|l| !l.contains("**total**")) {
            let cells: Vec<&str> = profile_row.split('|').map(str::trim).collect();
            let Some(right) = cells.get(3).and_then(|c| c.split(' ').next()) else {
                continue;
            };
            if !right.ends_with("/40") {
                continue;
            }
            let name = cells[1];
            for (at, _) in figures.match_indices(name) {
                let before = figures[..at].chars().last();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '-') {
                    continue;
                }
                let after = &figures[at + name.len()..];
                let shown = after
                    .strip_prefix(' ')
                    .and_then(|a| a.split(' ').next())
                    .map(|w| w.trim_end_matches([',', ';', ')']))
                    .filter(|w| w.ends_with("/40"));
                if let Some(shown) = shown {
                    assert_eq!(shown, right, "docs/gesture.md, {key}: {name}\n{row}");
                    checked += 1;
                }
            }
        }
    }
    assert!(
        checked > 0,
        "no profile figure found in docs/gesture.md's table"
    );
}

/// The figures of the grid's cell nearest the paper's Fig. 7 that results.md and
/// experiments.md quote, rounded, are the committed report's (which
/// `the_committed_grid_is_what_its_run_writes` keeps current).
#[test]
fn the_fig7_cell_figures_are_the_grids() {
    let report = doc("docs/experiments/grid/report.md");
    let cell = |name: &str| {
        let at = report
            .lines()
            .position(|l| l.starts_with("cell nearest"))
            .unwrap();
        let line = report
            .lines()
            .skip(at)
            .find(|l| l.trim_start().starts_with(name))
            .unwrap();
        // "  speech   final reward 0.356 ± 0.026, episodes to 0.3  184.7, advised 29.5%"
        let w: Vec<&str> = line.split_whitespace().collect();
        let i = w.iter().position(|x| *x == "reward").unwrap();
        let number = |s: &str| s.trim_end_matches([',', '%']).parse::<f64>().unwrap();
        (number(w[i + 1]), number(w[i + 7]), number(w[i + 9]))
    };
    let (speech, gesture, neuron) = (cell("speech"), cell("gesture"), cell("multimodal (neuron)"));
    let two = |x: f64| format!("{x:.2}");
    let whole = |x: f64| format!("{x:.0}");
    assert_row_holds(
        "docs/results.md",
        "At the cell nearest the paper's Fig. 7",
        &[
            format!(
                "gives {} final reward against {} (speech) and {} (gesture)",
                two(neuron.0),
                two(speech.0),
                two(gesture.0)
            ),
            format!(
                "after {} episodes against {} and {}",
                whole(neuron.1),
                whole(speech.1),
                whole(gesture.1)
            ),
        ],
    );
    assert_row_holds(
        "docs/experiments.md",
        "This matches Fig. 9 in shape",
        &[
            format!("({} and {})", two(speech.0), two(gesture.0)),
            format!("about {}–{} episodes", whole(speech.1), whole(gesture.1)),
            format!("({} with the paper's neuron", two(neuron.0)),
            format!("sooner ({} episodes", whole(neuron.1)),
            format!(
                "advises at {} % of steps against {} %",
                whole(neuron.2),
                whole(speech.2)
            ),
        ],
    );
}

impl Count {
    /// `p %, lo–hi`: the share and its 95 % Wilson interval, one decimal.
    fn interval(self) -> String {
        let (lo, hi) = apprentice::stats::wilson(self.0, self.1, 1.96);
        format!("{} %, {:.1}–{:.1}", self.pct(), 100.0 * lo, 100.0 * hi)
    }

    /// `k/n = p %`.
    fn of_all(self) -> String {
        format!("{self} = {} %", self.pct())
    }
}

/// The figures docs/speech.md quotes in its prose, section by section, from the same runs as
/// its generated tables (replays of the committed sidecars and Whisper transcripts).
#[test]
fn the_speech_docs_prose_figures_are_the_programs() {
    let d = "docs/speech.md";
    let whisper = |m: &str| format!("recordings/speech/whisper/{m}.tsv");
    let (tiny, base) = (whisper("tiny.en"), whisper("base"));
    let levenshtein = [
        "--insertion-cost",
        "4",
        "--outside-cost",
        "4",
        "--heard",
        "off",
    ];

    // Where the channel stands: the labels' ceiling and the words misheard.
    let ps = Eval::of("heldout", None);
    let ps_off = Eval::with("heldout", &["--heard", "off"]);
    let (t, b) = (
        Eval::of("heldout", Some(("--transcripts", "tiny.en"))),
        Eval::of("heldout", Some(("--transcripts", "base"))),
    );
    let joe = [
        Eval::of("heldout-joe", None),
        Eval::of("heldout-joe", Some(("--transcripts", "tiny.en"))),
        Eval::of("heldout-joe", Some(("--transcripts", "base"))),
    ];
    let best = |e: &[&Eval]| e.iter().map(|e| e.right).max_by_key(|c| c.0).unwrap();
    let (held, neural) = (best(&[&ps, &t, &b]), best(&joe.iter().collect::<Vec<_>>()));
    let (pink5, pink5_whole) = t.word_error("pink5");
    assert_row_holds(
        d,
        "It cannot be met by any rule after these recognisers either",
        &[
            format!(
                "at most {} of {} = {} % held out and {} of {} = {} % on the neural voice",
                held.0,
                held.1,
                held.pct(),
                neural.0,
                neural.1,
                neural.pct()
            ),
            format!(
                "each of Whisper's {} (tiny.en) and {} (base) wrong held-out labels",
                t.right.1 - t.right.0,
                b.right.1 - b.right.0
            ),
            format!(
                "(tiny.en: {pink5} %, {} of {} word for word), against {} % clean",
                pink5_whole.0,
                pink5_whole.1,
                t.word_error("clean").0
            ),
            format!(
                "worse ({} %; {} % at 5 dB)",
                ps.word_error_rate,
                ps.word_error("pink5").0
            ),
            format!(
                "labels {} of {} right ({} with the heard-word-for-word rule",
                ps_off.right.0, ps_off.right.1, ps.right.0
            ),
            format!(
                "nearly all right ({}–{} %)",
                joe[2].word_error_rate, joe[1].word_error_rate
            ),
            format!(
                "a lower bound of {:.1} %",
                100.0 * apprentice::stats::wilson(28, 28, 1.96).0
            ),
        ],
    );

    // The lexicon's hint: the neural voice, and the held-out word error rates.
    let (joe_base, joe_hint) = (
        Eval::of("heldout-joe", Some(("--transcripts", "base"))),
        Eval::of("heldout-joe", Some(("--transcripts", "base-hint"))),
    );
    let cell = |e: &Eval, c: &str| {
        let (a, r, u) = e.condition(c);
        format!("{} / {} /{}, {u}", a.0, r.0, a.1)
    };
    let short = |e: &Eval, c: &str| {
        let (a, r, _) = e.condition(c);
        format!("{} / {}", a.0, r.0)
    };
    let rejected = |e: &Eval, c: &str| e.condition(c).2.to_string();
    assert_row_holds(
        d,
        "Second held out (`heldout-joe.tsv`, the neural voice), the same cells",
        &[
            format!(
                "without the hint {} (right and accepted {})",
                cell(&joe_base, "all"),
                joe_base.accepted.interval()
            ),
            format!(
                "with it **{}** / {} /{}, {} ({}; rejected {})",
                joe_hint.accepted.0,
                joe_hint.right.0,
                joe_hint.accepted.1,
                joe_hint.rejected,
                joe_hint.accepted.interval(),
                joe_hint.rejected.interval()
            ),
            format!("clean {};", cell(&joe_hint, "clean")),
            format!("pink 20 dB {};", cell(&joe_hint, "pink20")),
            format!(
                "10 dB {} ({} without);",
                cell(&joe_hint, "pink10"),
                short(&joe_base, "pink10")
            ),
            format!(
                "5 dB {} ({}, {} without);",
                cell(&joe_hint, "pink5"),
                short(&joe_base, "pink5"),
                rejected(&joe_base, "pink5")
            ),
            format!(
                "hall {} ({} without)",
                cell(&joe_hint, "hall"),
                rejected(&joe_base, "hall")
            ),
            format!(
                "Word error rate {} % → {} %",
                joe_base.word_error_rate, joe_hint.word_error_rate
            ),
        ],
    );
    let hint = Eval::of("heldout", Some(("--transcripts", "base-hint")));
    let (tune_base, tune_hint) = (
        Eval::of("tune", Some(("--transcripts", "base"))),
        Eval::of("tune", Some(("--transcripts", "base-hint"))),
    );
    assert_row_holds(
        d,
        "Word error rate of the commands' 1-best, held out:",
        &[
            format!(
                "{} % without the hint, {} % with it ({} of {} word for word against {})",
                b.word_error_rate,
                hint.word_error_rate,
                hint.word_for_word.0,
                hint.word_for_word.1,
                b.word_for_word.0
            ),
            format!(
                "takes {} more held-out commands",
                hint.accepted.0 - b.accepted.0
            ),
            format!(
                "and {} more of the neural voice",
                joe_hint.accepted.0 - joe_base.accepted.0
            ),
            format!(
                "base goes from {} to {} of {} (tuning;",
                tune_base.accepted.0, tune_hint.accepted.0, tune_hint.accepted.1
            ),
            format!(
                "and {} to {} of {} (held out)",
                b.accepted.0, hint.accepted.0, hint.accepted.1
            ),
        ],
    );
    let tune_all_hint = Eval::of("tune-all", Some(("--transcripts", "base-hint")));
    let phrasings = Eval::of("heldout-phrasings", Some(("--transcripts", "base-hint")));
    let phrasings_tiny = Eval::of("heldout-phrasings", Some(("--transcripts", "tiny.en-hint")));
    assert_row_holds(
        d,
        "The 15 looping replies were decoded again with the limit",
        &[
            format!(
                "→ {} of {}, `tune-all.tsv` 216 → {} of {}",
                tune_hint.accepted.0,
                tune_hint.accepted.1,
                tune_all_hint.accepted.0,
                tune_all_hint.accepted.1
            ),
            format!(
                "({} of {}, {} of {}, {} of {})",
                hint.accepted.0,
                hint.accepted.1,
                joe_hint.accepted.0,
                joe_hint.accepted.1,
                phrasings.accepted.0,
                phrasings.accepted.1
            ),
            format!(
                "(41 → {} of {}:",
                phrasings_tiny.rejected.0, phrasings_tiny.rejected.1
            ),
            format!(
                "is {} % ({} % without the hint)",
                tune_hint.word_error_rate, tune_base.word_error_rate
            ),
        ],
    );

    // The 1-best rule: its choice on the tuning set, then the table's figures in words.
    let tiny_tune = Eval::of("tune", Some(("--transcripts", "tiny.en")));
    assert_row_holds(
        d,
        "The best, 133/168 and 32/32 at the time",
        &[format!(
            "({}/{} and {} today",
            tiny_tune.accepted.0, tiny_tune.accepted.1, tiny_tune.rejected
        )],
    );
    fn with<'a>(first: &[&'a str], then: &[&'a str]) -> Vec<&'a str> {
        [first, then].concat()
    }
    let at_choice = |set: &str| {
        [
            Eval::with(set, &with(&["--transcripts", &tiny], &levenshtein)),
            Eval::with(set, &with(&["--transcripts", &base], &levenshtein)),
            Eval::with(set, OLD_VERIFIED),
        ]
    };
    let [ht, hb, hp] = at_choice("heldout");
    let [tt, tb, tp] = at_choice("tune");
    let labels = |e: &Eval, c: &str| e.condition(c).1.to_string();
    assert_row_holds(
        d,
        "Held out, both Whisper models label more commands right",
        &[
            format!(
                "(tiny.en {}, base {}, PocketSphinx {})",
                ht.right.of_all(),
                hb.right.of_all(),
                hp.right.of_all()
            ),
            format!(
                "(pink, 5 dB: tiny.en {} labels right against {}; 10 dB: {} against {})",
                labels(&ht, "pink5"),
                labels(&hp, "pink5"),
                labels(&ht, "pink10"),
                labels(&hp, "pink10")
            ),
            format!(
                "reject {} of the unrelated sentences (PocketSphinx {})",
                ht.rejected.of_all(),
                hp.rejected.of_all()
            ),
            format!(
                "accepted are {} (tiny.en) and {} (base) against {}",
                ht.accepted.of_all(),
                hb.accepted.of_all(),
                hp.accepted.of_all()
            ),
            format!(
                "({}/{} right and accepted against {} and {})",
                tp.accepted.0, tp.accepted.1, tt.accepted.0, tb.accepted.0
            ),
            format!("({} against {})", tp.rejected, tt.rejected),
            format!(
                "{} against {} labels right on the tuning set",
                tb.right.0, tt.right.0
            ),
            format!(
                "(espeak {} against {}, festival-kal {} against {})",
                tb.speaker("espeak-en-us").0,
                tt.speaker("espeak-en-us").0,
                tb.speaker("festival-kal").0,
                tt.speaker("festival-kal").0
            ),
            format!("{} against {} held out", hb.right.0, ht.right.0),
            format!("({} against {} held out)", hb.accepted.0, ht.accepted.0),
            format!("holds for both models ({} %)", ht.rejected.pct()),
            format!(
                "({} % of the labels are right, {} % right and accepted)",
                ht.right.pct(),
                ht.accepted.pct()
            ),
            format!(
                "({} held out with tiny.en, {} with base)",
                ht.right.0 - ht.accepted.0,
                hb.right.0 - hb.accepted.0
            ),
        ],
    );

    // The spotting match in the 1-best rule: its choice, and the product's figures then and now.
    let (spot, old) = (
        Eval::with("tune", &["--transcripts", &tiny, "--heard", "off"]),
        Eval::with("tune", &with(&["--transcripts", &tiny], &levenshtein)),
    );
    assert_row_holds(
        d,
        "The best: **c_in = c_out = ½**",
        &[format!(
            "θm = 0.10 unchanged: {}/{} right and accepted, {} rejected, against {}/{} and {} for the paper's matching",
            spot.accepted.0, spot.accepted.1, spot.rejected, old.accepted.0, old.accepted.1, old.rejected
        )],
    );
    let joe_old = Eval::with("heldout-joe", OLD_VERIFIED);
    let figures = |e: &Eval| {
        format!(
            "{} / {} /{}, {}",
            e.right.0, e.accepted.0, e.accepted.1, e.rejected
        )
    };
    assert_row_holds(
        d,
        "PocketSphinx's product (verified, both searches) was unchanged by this at the time",
        &[
            format!(
                "held out {}; second held out {} (today, with the later rules: {} and {};",
                figures(&hp),
                figures(&joe_old),
                figures(&ps),
                figures(&joe[0])
            ),
            format!("the best, base, has {} %", b.accepted.pct()),
            format!("({} = {} % < 90 %)", t.rejected, t.rejected.pct()),
            format!("labels right ({} and {})", t.right, b.right),
        ],
    );

    // The spotting match in the verified and the N-best rules: the sweeps' ends.
    let nbest = ["--confidence", "nbest"];
    let old_nbest = [&nbest[..], &OLD_VERIFIED[5..9]].concat();
    let (n, n_old) = (
        Eval::with("tune-all", &nbest),
        Eval::with("tune-all", &old_nbest),
    );
    assert_row_holds(
        d,
        "The best is **c_in = c_out = ¾**",
        &[
            format!(
                "{}/{} right and accepted, {} rejected",
                n.accepted.0, n.accepted.1, n.rejected
            ),
            format!(
                "The Levenshtein distance gives {} and {}",
                n_old.accepted.0, n_old.rejected.0
            ),
        ],
    );
    let criterion = |e: &Eval| {
        let share = |c: Count| c.0 as f64 / c.1 as f64;
        format!("{:.3}", share(e.accepted) + share(e.rejected))
    };
    let (v, v_old) = (
        Eval::with("tune-all", &["--heard", "off"]),
        Eval::with("tune-all", OLD_VERIFIED),
    );
    assert_row_holds(
        d,
        "| before: θρ = −0.45 alone",
        &[format!(
            "| {} | {} | {} |",
            v_old.accepted,
            v_old.rejected,
            criterion(&v_old)
        )],
    );
    assert_row_holds(
        d,
        "the free 1-best's agreement (D 4, θγ 0.5, θm 0.1): the product**",
        &[format!(
            "| **{}** | **{}** | **{}** |",
            v.accepted,
            v.rejected,
            criterion(&v)
        )],
    );

    // Measured: the held-out sets under the rules of then, in words.
    let paper = paper_eval("heldout");
    let n_held = Eval::with("heldout", &old_nbest);
    assert_row_holds(
        d,
        "On the held-out set the product gets",
        &[
            format!(
                "{} % of the commands right and accepted (N-best confidence: {} %, γA: {} %)",
                hp.accepted.pct(),
                n_held.accepted.pct(),
                paper.accepted.pct()
            ),
            format!(
                "rejects {} % of the unrelated sentences (N-best: {} %, γA: {} %)",
                hp.rejected.pct(),
                n_held.rejected.pct(),
                paper.rejected.pct()
            ),
            format!(
                "({} % against {:.0}–{:.0} %)",
                hp.right.pct(),
                100.0 * n_held.right.0 as f64 / n_held.right.1 as f64,
                100.0 * paper.right.0 as f64 / paper.right.1 as f64
            ),
        ],
    );
    let (joe_paper, joe_nbest) = (
        paper_eval("heldout-joe"),
        Eval::with("heldout-joe", &old_nbest),
    );
    let whole = |c: Count| {
        let (lo, hi) = apprentice::stats::wilson(c.0, c.1, 1.96);
        format!("{c}, {:.0}–{:.0} %", 100.0 * lo, 100.0 * hi)
    };
    assert_row_holds(
        d,
        "The second held-out set, a neural voice, fares far better",
        &[
            format!(
                "({} % right, {} % right and accepted, {} % rejected; γA {} % and {} %, N-best {} % and {} %)",
                joe_old.right.pct(),
                joe_old.accepted.pct(),
                joe_old.rejected.pct(),
                joe_paper.right.pct(),
                joe_paper.rejected.pct(),
                joe_nbest.right.pct(),
                joe_nbest.rejected.pct()
            ),
            format!(
                "right and accepted {}; rejected {})",
                whole(joe_old.accepted),
                whole(joe_old.rejected)
            ),
        ],
    );
    let tune_old = Eval::with("tune", OLD_VERIFIED);
    assert_row_holds(
        d,
        "What did help is the fix of the open",
        &[format!(
            "tuning 143 → {} of {} right and accepted, held out 43 → {} of {}",
            tune_old.accepted.0, tune_old.accepted.1, hp.accepted.0, hp.accepted.1
        )],
    );
}

/// docs/speech.md's prose on the rules that came later (the spotting match in the verified
/// rule, the heard-word-for-word rule, the pair of recognisers), from the same runs as their
/// generated tables.
#[test]
fn the_speech_docs_later_rules_figures_are_the_programs() {
    let d = "docs/speech.md";
    let criterion = |e: &Eval| {
        let share = |c: Count| c.0 as f64 / c.1 as f64;
        format!("{:.3}", share(e.accepted) + share(e.rejected))
    };
    let (old, new) = (
        |set: &str| Eval::with(set, OLD_VERIFIED),
        |set: &str| Eval::with(set, &["--heard", "off"]),
    );
    let sets = ["tune-all", "heldout", "heldout-joe"];
    let rights: Vec<String> = sets.iter().map(|s| new(s).right.to_string()).collect();
    assert!(sets.iter().all(|s| old(s).right.0 == new(s).right.0));
    assert_row_holds(
        d,
        "Labels right are unchanged:",
        &[format!("{}, {} and {}.", rights[0], rights[1], rights[2])],
    );
    let (flite, flite_old, joe, joe_old) = (
        new("heldout"),
        old("heldout"),
        new("heldout-joe"),
        old("heldout-joe"),
    );
    let (lo, hi) = apprentice::stats::wilson(joe.rejected.0, joe.rejected.1, 1.96);
    let clean = flite.condition("clean").0;
    assert_row_holds(
        d,
        "The criterion rises on both held-out sets",
        &[
            format!(
                "{} → {} on flite, {} → {} on joe",
                criterion(&flite_old),
                criterion(&flite),
                criterion(&joe_old),
                criterion(&joe)
            ),
            format!(
                "{} → {} % on flite, {} → {} % on joe",
                flite_old.rejected.pct(),
                flite.rejected.pct(),
                joe_old.rejected.pct(),
                joe.rejected.pct()
            ),
            format!(
                "{}, Wilson 95 % {:.0}–{:.0} %",
                joe.rejected,
                100.0 * lo,
                100.0 * hi
            ),
            format!(
                "fall by {} (flite) and {} (joe)",
                flite_old.accepted.0 - flite.accepted.0,
                joe_old.accepted.0 - joe.accepted.0
            ),
            format!(
                "{} % of the commands right and accepted on flite (target 95 %), {} % rejected",
                flite.accepted.pct(),
                flite.rejected.pct()
            ),
            format!("({} of {} on flite", clean.1 - clean.0, clean.1),
        ],
    );

    // The heard-word-for-word rule on the third held-out set.
    let manifest = "recordings/speech/heldout-phrasings.tsv";
    let heard = |args: &[&str]| {
        let report = run(&[&["speech-eval", "--manifest", manifest][..], args].concat());
        let line = report
            .lines()
            .find(|l| l.starts_with("commands heard word for word"))
            .unwrap()
            .to_string();
        let n: Vec<usize> = line
            .split(|c: char| !c.is_ascii_digit())
            .filter_map(|w| w.parse().ok())
            .collect();
        (n[n.len() - 2], n[n.len() - 1])
    };
    let phrasings = Eval::of("heldout-phrasings", None);
    let ((with, taken_not), (without, rejected)) = (heard(&[]), heard(&["--heard", "off"]));
    assert_eq!((with, taken_not), (without, 0));
    assert_row_holds(
        d,
        "On the held-out sets every other condition (pink 10 and 5 dB, the hall) is unchanged",
        &[
            format!(
                "(word error rate {} %, {} of {} commands word for word",
                phrasings.word_error_rate, phrasings.word_for_word.0, phrasings.word_for_word.1
            ),
            format!("of the {with} heard word for word the product without the rule rejected {rejected} and now takes all"),
        ],
    );

    // The pair on the whole tuning set and held out.
    let t = "tune-all";
    let (pair, pair_tiny, base) = (
        Eval::of(t, Some(("--with-transcripts", "base-hint"))),
        Eval::of(t, Some(("--with-transcripts", "tiny.en-hint"))),
        Eval::of(t, Some(("--transcripts", "base-hint"))),
    );
    let (lo, hi) = apprentice::stats::wilson(pair.accepted.0, pair.accepted.1, 1.96);
    assert_row_holds(
        d,
        "Today, with base's looping replies cut",
        &[
            format!(
                "give {} ({} %, {:.1}–{:.1}), {}, against {} for Whisper base alone",
                pair.accepted,
                pair.accepted.pct(),
                100.0 * lo,
                100.0 * hi,
                pair.rejected,
                base.accepted
            ),
            format!("is {}/{}", pair.oracle.unwrap().0, pair.accepted.1),
            format!(
                "(not swept again): {}, {}",
                pair_tiny.accepted, pair_tiny.rejected
            ),
        ],
    );
    let all = ["heldout", "heldout-joe", "heldout-phrasings"];
    let (pair_all, pair_rejected, _) = pooled(&all, Some(("--with-transcripts", "base-hint")));
    let (base_all, base_rejected, _) = pooled(&all, Some(("--transcripts", "base-hint")));
    let oracles: Vec<Count> = all
        .iter()
        .map(|s| {
            Eval::of(s, Some(("--with-transcripts", "base-hint")))
                .oracle
                .unwrap()
        })
        .collect();
    let oracle = oracles.iter().fold(Count::default(), |a, b| a.add(*b));
    let two: Vec<Eval> = all[..2]
        .iter()
        .map(|s| Eval::of(s, Some(("--transcripts", "base-hint"))))
        .collect();
    let two_pair: Vec<Eval> = all[..2]
        .iter()
        .map(|s| Eval::of(s, Some(("--with-transcripts", "base-hint"))))
        .collect();
    let condition = |evals: &[Eval], c: &str| {
        evals
            .iter()
            .map(|e| e.condition(c).0)
            .fold(Count::default(), Count::add)
    };
    let rejected = two_pair
        .iter()
        .map(|e| e.rejected)
        .fold(Count::default(), Count::add);
    assert_row_holds(
        d,
        "So on voices and phrasings it was never tuned on, the pair takes",
        &[
            format!(
                "takes {} more commands than Whisper base alone and rejects {} fewer",
                pair_all.0 - base_all.0,
                base_rejected.0 - pair_rejected.0
            ),
            format!(
                "is {oracle} ({})",
                oracles
                    .iter()
                    .map(Count::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            format!(
                "reach 95 % ({}, {} with Whisper base), 10 dB does not ({})",
                condition(&two, "clean"),
                condition(&two, "pink20"),
                condition(&two, "pink10")
            ),
            format!("rejected {} % of the time", rejected.pct()),
        ],
    );
}

/// docs/speech.md's sweep of θρ for ρ alone on the whole tuning set (how θρ was first chosen)
/// and the best sums of the other confidences there are the replays'.
#[test]
fn the_speech_docs_ratio_sweep_is_the_programs() {
    let at = |x: &str| {
        let threshold = format!("--ratio-threshold={x}");
        let e = Eval::with(
            "tune-all",
            &[
                &threshold,
                "--agree",
                "off",
                "--nbest-agree",
                "off",
                "--heard",
                "off",
            ],
        );
        format!("{} / {}", e.accepted.0, e.rejected.0)
    };
    let mut figures: Vec<String> = ["-6", "-4", "-3", "-2", "-1", "-0.6"]
        .iter()
        .map(|x| format!("{}: {};", minus(x), at(x)))
        .collect();
    assert_eq!(at("-0.5"), at("-0.4"));
    figures.push(format!("**−0.5 … −0.4: {}**;", at("-0.5")));
    figures.extend(
        ["-0.3", "0", "1", "2"]
            .iter()
            .map(|x| format!("{}: {}", minus(x), at(x))),
    );
    // "paper γA  at θ = 0.50: … (best sum at θ = 0.70: 59.4%, 96.7%)"
    let best_sum = |args: &[&str], rule: &str| {
        let manifest = "recordings/speech/tune-all.tsv";
        let report = run(&[&["speech-eval", "--manifest", manifest][..], args].concat());
        let line = report.lines().find(|l| l.starts_with(rule)).unwrap();
        let (_, sum) = line.split_once("(best sum at θ = ").unwrap();
        let (theta, shares) = sum.split_once(": ").unwrap();
        let (a, r) = shares.trim_end_matches(')').split_once(", ").unwrap();
        let pct = |s: &str| s.replace('%', " %");
        format!("{theta}, {} and {}", pct(a), pct(r))
    };
    figures.push(format!(
        "γA at {};",
        best_sum(&["--heard", "off"], "paper γA")
    ));
    figures.push(format!(
        "N-best at {} (",
        best_sum(OLD_VERIFIED, "N-best confidence")
    ));
    figures.push(format!(
        "spotting costs {})",
        best_sum(&["--heard", "off"], "N-best confidence")
    ));
    assert_row_holds(
        "docs/speech.md",
        "How θρ was first chosen, for ρ alone",
        &figures,
    );
}

/// docs/speech.md's figures of the 1-best input (`--one-best`) under the paper's matching, the
/// spotting match and the N-best confidence, against the product with both searches.
#[test]
fn the_speech_docs_one_best_input_figures_are_the_programs() {
    let paper_matching = [
        "--one-best",
        "--insertion-cost",
        "4",
        "--outside-cost",
        "4",
        "--heard",
        "off",
    ];
    let nbest = [
        "--one-best",
        "--confidence",
        "nbest",
        "--nbest-insertion-cost",
        "4",
        "--nbest-outside-cost",
        "4",
    ];
    let cells = |e: &Eval| {
        format!(
            "{} / {} /{} and {}",
            e.right.0, e.accepted.0, e.accepted.1, e.rejected
        )
    };
    let spotted = |set: &str| Eval::with(set, &["--one-best", "--heard", "off"]);
    let (held, tune) = (
        Eval::with("heldout", &paper_matching),
        Eval::with("tune", &paper_matching),
    );
    let (both_held, both_tune) = (
        Eval::with("heldout", OLD_VERIFIED),
        Eval::with("tune", OLD_VERIFIED),
    );
    let three = |e: &Eval| {
        format!(
            "({} %, {} %, {} %)",
            e.right.pct(),
            e.accepted.pct(),
            e.rejected.pct()
        )
    };
    let (n_held, n_tune) = (Eval::with("heldout", &nbest), Eval::with("tune", &nbest));
    assert_row_holds(
        "docs/speech.md",
        "**1-best input** (`--one-best`",
        &[
            format!(
                "held out {}, tuning {}, its",
                cells(&spotted("heldout")),
                cells(&spotted("tune"))
            ),
            format!(
                "held out {} right, {} right and accepted, {} rejected (the product with both searches: {} %, {} %, {} %);",
                held.right.of_all(),
                held.accepted.of_all(),
                held.rejected.of_all(),
                both_held.right.pct(),
                both_held.accepted.pct(),
                both_held.rejected.pct()
            ),
            format!(
                "tuning {} right, {} right and accepted, {} rejected {}",
                tune.right.of_all(),
                tune.accepted.of_all(),
                tune.rejected.of_all(),
                three(&both_tune)
            ),
            format!(
                "held out {} % right and accepted and {} rejected, tuning {} % and {}.",
                n_held.accepted.pct(),
                n_held.rejected.of_all(),
                n_tune.accepted.pct(),
                n_tune.rejected
            ),
        ],
    );
}

/// The sizes docs/speech.md gives its sets and templates: commands and unrelated sentences of
/// each manifest, and the expanded sentences, as `speech-eval` counts them.
#[test]
fn the_speech_docs_set_sizes_are_the_programs() {
    let d = "docs/speech.md";
    let size = |set: &str| {
        let e = Eval::with(set, &["--heard", "off"]);
        (e.accepted.1, e.rejected.1)
    };
    let [tune, held, first, all, joe, voices] = [
        "tune",
        "heldout",
        "manifest",
        "tune-all",
        "heldout-joe",
        "tune-voices",
    ]
    .map(size);
    assert_row_holds(
        d,
        "All figures: `apprentice speech-eval --manifest M",
        &[
            format!(
                "`recordings/speech/tune.tsv` ({} commands, {} unrelated)",
                tune.0, tune.1
            ),
            format!(
                "`recordings/speech/heldout.tsv` ({} commands, {} unrelated)",
                held.0, held.1
            ),
            format!(
                "`recordings/speech/manifest.tsv` ({}, {})",
                first.0, first.1
            ),
            format!("`recordings/speech/tune-all.tsv` ({}, {})", all.0, all.1),
            format!("`recordings/speech/heldout-joe.tsv` ({}, {})", joe.0, joe.1),
        ],
    );
    assert_row_holds(
        d,
        "All figures below from `apprentice speech-eval --manifest recordings/speech/SET.tsv`",
        &[
            format!("{} commands, {}\nunrelated", all.0, all.1).replace('\n', " "),
            format!("a large hall; {} and {})", held.0, held.1),
            format!("conditions; {} and {};", joe.0, joe.1),
        ],
    );
    assert_row_holds(
        d,
        "saying the same phrasings and unrelated sentences",
        &[format!(
            "{} commands and {} unrelated sentences",
            voices.0, voices.1
        )],
    );
    assert_row_holds(
        d,
        "lists both: the **whole tuning set**",
        &[format!(
            "eleven voices, {} commands, {} unrelated",
            all.0, all.1
        )],
    );
    let report = run(&["speech-eval", "--confidence", "paper"]);
    // "speech channel, backend replay, 2662 sentences"
    let sentences: usize = report
        .lines()
        .next()
        .unwrap()
        .split_whitespace()
        .rev()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let with_comma = format!("{},{:03}", sentences / 1000, sentences % 1000);
    assert_row_holds(
        d,
        "The sentences are **templates**",
        &[format!("({with_comma} sentences from")],
    );
}

/// results.md's speech rows beyond their first figures: the voices of the first recordings,
/// the third held-out set's word error rate, and each held-out set before the
/// heard-word-for-word rule (`--heard off`).
#[test]
fn the_results_speech_rows_before_the_heard_rule_are_the_programs() {
    let r = "docs/results.md";
    let first = Eval::with("manifest", &["--heard", "off"]);
    let festival = ["festival-kal", "festival-ked", "festival-slt"]
        .iter()
        .map(|v| first.speaker(v))
        .fold(Count::default(), Count::add);
    let product = Eval::with("manifest", &[]);
    assert_eq!(product.right.0, first.right.0);
    assert_row_holds(
        r,
        "| speech, first recordings (4 synthetic voices)",
        &[format!("| {} (festival {festival}) / ", product.right)],
    );
    let off = |set: &str| Eval::with(set, &["--heard", "off"]);
    let (held, joe, phrasings) = (off("heldout"), off("heldout-joe"), off("heldout-phrasings"));
    assert_row_holds(
        r,
        "| speech, **held out** (other voices",
        &[format!(
            "(before the heard-word-for-word rule: {} / {} %)",
            held.right,
            held.accepted.pct()
        )],
    );
    assert_row_holds(
        r,
        "| speech, **second held out** (a neural voice",
        &[format!("(before: {} %)", joe.accepted.pct())],
    );
    let now = Eval::of("heldout-phrasings", None);
    assert_row_holds(
        r,
        "| speech, **third held out**",
        &[
            format!(
                "word error rate {:.0} %)",
                now.word_error_rate.parse::<f64>().unwrap()
            ),
            format!(
                "(before: {} / {} %)",
                phrasings.right,
                phrasings.accepted.pct()
            ),
        ],
    );
}

/// docs/fusion.md's figures from the commands it names: the agreement example, and the pools
/// behind the committed reliability evaluation (speech under γA, the held-out gestures).
#[test]
fn the_fusion_docs_figures_are_the_programs() {
    let d = "docs/fusion.md";
    let out = run(&["fuse", "get", "0.9", "get", "0.05"]);
    let fused: f64 = out.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert_row_holds(
        d,
        "Agreement *can* fall below a raw input",
        &[format!("get 0.9 and get 0.05 fuse to {fused:.2}")],
    );
    let speech = Eval::of_report(&run(&["speech-eval", "--confidence", "paper"]));
    let gesture = run(&["gesture-eval"]);
    let accuracy = gesture
        .lines()
        .find(|l| l.starts_with("accuracy "))
        .unwrap();
    let right = Count::of(accuracy.split_whitespace().nth(1).unwrap());
    let whole = |c: Count| format!("{:.0} %", 100.0 * c.0 as f64 / c.1 as f64);
    assert_row_holds(
        d,
        "**Where the evaluations come from.**",
        &[
            format!(
                "the bundled speech recordings ({} % right)",
                speech.right.pct()
            ),
            format!("held-out gestures ({})", whole(right)),
        ],
    );
    assert_row_holds(
        d,
        "Examples, with the committed evaluations",
        &[format!(
            "(speech {} right, gesture {})",
            whole(speech.right),
            whole(right)
        )],
    );
    // The gesture test set: the same number of repetitions of each of the 8 classes.
    assert_row_holds(
        d,
        "The third example shows what the evaluation knows",
        &[format!(
            "evaluated on only {} repetitions a class",
            right.1 / 8
        )],
    );
}

/// The README's short figures beside the checked ones: the held-out voices' word error rates
/// (the range over the three recognisers, whole per cent outward), the eighth fresh set's
/// weakest profile and its sessions exact.
#[test]
fn the_readme_short_figures_are_the_programs() {
    let rates: Vec<f64> = [
        Eval::of("heldout", None),
        Eval::of("heldout", Some(("--transcripts", "tiny.en"))),
        Eval::of("heldout", Some(("--transcripts", "base"))),
    ]
    .iter()
    .map(|e| e.word_error_rate.parse().unwrap())
    .collect();
    let (lo, hi) = rates
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &r| (a.min(r), b.max(r)));
    assert_row_holds(
        "README.md",
        "`speech-eval` prints why",
        &[format!(
            "get {}–{} % of the held-out synthetic voices' words wrong",
            lo.floor(),
            hi.ceil()
        )],
    );
    let (_, _, exact) = gesture_totals(10);
    let weakest = fresh_eval(10)
        .lines()
        .filter(|l| l.starts_with("| ") && !l.contains("**total**"))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let right = cells.get(3)?.split(' ').next()?;
            right.contains('/').then(|| Count::of(right))
        })
        .min_by_key(|c| c.0)
        .unwrap();
    assert_row_holds(
        "README.md",
        "In short: on voices",
        &[
            format!("small movements, {} of {})", weakest.0, weakest.1),
            format!(
                "and {} of their {} continuous sessions give exactly",
                exact.0, exact.1
            ),
        ],
    );
}

/// experiments.md's reading of the grid: the model's largest loss, the reliability method
/// against a perfect channel, and the neuron's gain at the cell nearest Fig. 7, as the
/// committed report (`the_committed_grid_is_what_its_run_writes` keeps it current) prints them.
#[test]
fn the_experiments_grid_reading_is_the_reports() {
    let report = doc("docs/experiments/grid/report.md");
    let heat = |method: &str| -> Vec<Vec<f64>> {
        report
            .lines()
            .skip_while(|l| !l.starts_with(&format!("multimodal ({method}) − better")))
            .skip(2)
            .take(6)
            .map(|l| {
                l.split_whitespace()
                    .skip(1)
                    .map(|c| c.trim_end_matches('*').parse().unwrap())
                    .collect()
            })
            .collect()
    };
    let (model, reliability) = (heat("model"), heat("reliability"));
    let worst = model.iter().flatten().fold(0.0f64, |a, &b| a.min(b));
    let column: Vec<f64> = reliability.iter().map(|r| r[5]).collect();
    let row = &reliability[5];
    assert!(column[..4].iter().chain(&column[5..]).all(|&x| x == 0.0));
    assert!(row[..5].iter().all(|&x| x == row[0]));
    let d = "docs/experiments.md";
    assert_row_holds(
        d,
        "**It fails against a sure channel whose errors are as sure.**",
        &[format!("the model loses up to {:.2}", -worst)],
    );
    assert_row_holds(
        d,
        "**The reliability method** (docs/fusion.md)",
        &[
            format!("ties it: +0.000 in column 1 (the same agents as gesture alone, but {} at speech 0.9), and", minus(&format!("{:.3}", column[4]))),
            format!("+{:.3} in row 1", row[0]),
        ],
    );
    let neuron = report
        .lines()
        .skip_while(|l| !l.starts_with("  multimodal (neuron)"))
        .nth(1)
        .unwrap();
    // "− better (speech): Δ final +0.126 ± 0.033 *, Δ episodes -19.5 ± 7.7 *"
    let w: Vec<&str> = neuron.split_whitespace().collect();
    let at = w.iter().position(|x| *x == "final").unwrap();
    let two = |x: &str| format!("{:+.2}", x.parse::<f64>().unwrap());
    let gain = format!(
        "{} ± {:.2}",
        two(w[at + 1]),
        w[at + 3].parse::<f64>().unwrap()
    );
    let sooner = format!("{} ± {}", w[at + 7].trim_start_matches('-'), w[at + 9]);
    // "  multimodal (neuron)      final reward 0.448 ± 0.030, episodes to 0.3  166.9, …"
    let episodes = report
        .lines()
        .find(|l| l.starts_with("  multimodal (neuron)"))
        .and_then(|l| l.split(", ").nth(1))
        .and_then(|e| e.split_whitespace().last())
        .map(|e| format!("{:.0}", e.parse::<f64>().unwrap()))
        .unwrap();
    assert_row_holds(
        d,
        "This matches Fig. 9 in shape",
        &[format!(
            "neuron, {gain}\nover speech) and sooner ({episodes} episodes, {sooner} sooner)"
        )
        .replace('\n', " ")],
    );
}

/// docs/gesture.md's table beyond its totals: the test repetitions' mean confidence, each
/// fresh set's range of the profiles' mean confidences, and the hardest profile over the fifth
/// and sixth sets.
#[test]
fn the_gesture_docs_confidences_are_the_programs() {
    let d = "docs/gesture.md";
    let out = run(&["gesture-eval"]);
    let mean = out
        .lines()
        .find(|l| l.starts_with("mean confidence of right gesture answers"))
        .and_then(|l| l.split_whitespace().last())
        .unwrap();
    assert_row_holds(
        d,
        "| accuracy on the 32 test repetitions",
        &[format!("mean confidence of right answers {mean} |")],
    );
    // The profiles' rows of a fresh set's `gesture-eval --held-out --profiles …`: name,
    // single repetitions right, mean confidence of the right ones.
    let profiles = |n: usize| -> Vec<(String, Count, String)> {
        fresh_eval(n)
            .lines()
            .filter(|l| l.starts_with("| ") && !l.contains("**total**"))
            .filter_map(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                let right = cells.get(3)?.split(' ').next()?;
                right
                    .ends_with("/40")
                    .then(|| (cells[1].to_string(), Count::of(right), cells[4].to_string()))
            })
            .collect()
    };
    for (n, key) in [
        (6, "new trainers, sixth fresh set"),
        (4, "new trainers, fourth fresh set"),
        (3, "new trainers, third fresh set"),
        (2, "new trainers, second fresh set"),
        (1, "new trainers, fresh set ("),
    ] {
        let rows = profiles(n);
        let min = rows.iter().map(|r| r.2.as_str()).min().unwrap();
        let max = rows.iter().map(|r| r.2.as_str()).max().unwrap();
        assert_row_holds(d, key, &[format!("confidence {min}–{max}")]);
    }
    let hardest = "tall-quick-small-24fps";
    let of = |n: usize| profiles(n).into_iter().find(|r| r.0 == hardest).unwrap().1;
    let (fifth, sixth) = (of(5), of(6));
    let both = fifth.add(sixth);
    assert_row_holds(
        d,
        "So a trainer both very tall and",
        &[
            format!("reads {} of that profile's", fifth.0),
            format!("fifth-fresh {} right", fifth.1),
            format!("and all {} of the sixth", sixth.0),
            format!(
                "it is {both} =\n{:.0} %",
                100.0 * both.0 as f64 / both.1 as f64
            )
            .replace('\n', " "),
        ],
    );
    assert_eq!(sixth.0, sixth.1, "all of the sixth");
}

/// docs/speech.md's sweep of the 1-best rule's matching (`--sweep-matching`, tiny.en on the
/// tuning set): how many settings today, the best, the paper's matching's rank and the
/// semi-global costs' best.
#[test]
fn the_speech_docs_matching_sweep_is_the_programs() {
    let out = run(&[
        "speech-eval",
        "--transcripts",
        "recordings/speech/whisper/tiny.en.tsv",
        "--manifest",
        "recordings/speech/tune.tsv",
        "--sweep-matching",
    ]);
    // "1-best matching, 2002 settings, best first (…):"
    let settings: usize = out
        .lines()
        .next()
        .unwrap()
        .split_whitespace()
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    // "  7  insertion 2/4  outside 1/4  γ ≥ 0.75  margin ≥ 0.10  right and accepted 138/168, …"
    let rows: Vec<(String, String, String, String)> = out
        .lines()
        .skip(1)
        .take_while(|l| {
            l.trim_start()
                .starts_with(|c: char| c.is_ascii_digit() || c == '#')
        })
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            (
                w[0].trim_start_matches('#').to_string(),
                format!("{} {}", w[2], w[4]),
                w[14].trim_end_matches(',').to_string(),
                w[16].trim_end_matches(',').to_string(),
            )
        })
        .collect();
    let rank = |costs: &str| rows.iter().find(|r| r.1 == costs).unwrap();
    let ordinal = |n: &str| {
        let suffix = match (n.parse::<usize>().unwrap() % 100, n.chars().last()) {
            (11..=13, _) => "th",
            (_, Some('1')) => "st",
            (_, Some('2')) => "nd",
            (_, Some('3')) => "rd",
            _ => "th",
        };
        format!("{n}{suffix}")
    };
    let (best, paper, semi) = (rank("2/4 2/4"), rank("4/4 4/4"), rank("2/4 1/4"));
    assert_eq!(best.0, "1");
    let with_comma = format!("{},{:03}", settings / 1000, settings % 1000);
    assert_row_holds(
        "docs/speech.md",
        "**Chosen on `tune.tsv` through tiny.en only**",
        &[
            format!("({with_comma} today,"),
            format!(
                "θm = 0.10 unchanged: {} right and accepted, {} rejected, against {} and {} for the",
                best.2, best.3, paper.2, paper.3
            ),
            format!("{} of today's {with_comma})", ordinal(&paper.0)),
            format!(
                "(c_in ½, c_out ¼: {} and {}, {})",
                semi.2,
                semi.3,
                ordinal(&semi.0)
            ),
        ],
    );
}

/// docs/speech.md's sweep of the N-best rule's costs on the whole tuning set
/// (`--sweep-nbest-costs`) and the size and best of the 1-best rule's sweep
/// (`--sweep-one-best`).
#[test]
fn the_speech_docs_cost_sweeps_are_the_programs() {
    let out = run(&[
        "speech-eval",
        "--manifest",
        "recordings/speech/tune-all.tsv",
        "--sweep-nbest-costs",
    ]);
    // "  insertion 4/4  outside 4/4 (Levenshtein)  right and accepted 144/266, rejected 54/60"
    let rows: Vec<(String, Count, Count)> = out
        .lines()
        .skip(1)
        .take_while(|l| l.starts_with("  insertion"))
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let n = w.len();
            (
                format!("{} {}", w[1], w[3]),
                Count::of(w[n - 3].trim_end_matches(',')),
                Count::of(w[n - 1]),
            )
        })
        .collect();
    let ordinal = [
        "1st", "2nd", "3rd", "4th", "5th", "6th", "7th", "8th", "9th",
    ];
    let at = |costs: &str| rows.iter().position(|r| r.0 == costs).unwrap();
    let (best, half, paper) = (&rows[0], &rows[at("2/4 2/4")], at("4/4 4/4"));
    assert_eq!(best.0, "3/4 3/4");
    let free: Vec<usize> = rows
        .iter()
        .filter(|r| r.0.ends_with(" 0/4"))
        .map(|r| r.2 .0)
        .collect();
    assert_row_holds(
        "docs/speech.md",
        "The best is **c_in = c_out = ¾**",
        &[
            format!(
                "The Levenshtein distance gives {} and {} ({}).",
                rows[paper].1 .0, rows[paper].2 .0, ordinal[paper]
            ),
            format!(
                "½ and ½ give {} and {} ({})",
                half.1 .0,
                half.2 .0,
                ordinal[at("2/4 2/4")]
            ),
            format!(
                "(c_out = 0: {}–{}/{} rejected)",
                free.iter().min().unwrap(),
                free.iter().max().unwrap(),
                best.2 .1
            ),
        ],
    );

    let out = run(&[
        "speech-eval",
        "--transcripts",
        "recordings/speech/whisper/tiny.en.tsv",
        "--manifest",
        "recordings/speech/tune.tsv",
        "--sweep-one-best",
    ]);
    // "1-best rule, 13860 settings, best first (…):"
    let head = out
        .lines()
        .find(|l| l.starts_with("1-best rule, "))
        .unwrap();
    let settings: usize = head.split_whitespace().nth(2).unwrap().parse().unwrap();
    let first = out
        .lines()
        .find(|l| l.trim_start().starts_with("1 "))
        .unwrap();
    let w: Vec<&str> = first.split_whitespace().collect();
    let n = w.len();
    let (accepted, rejected) = (
        w[n - 5].trim_end_matches(','),
        w[n - 3].trim_end_matches(','),
    );
    assert_row_holds(
        "docs/speech.md",
        "Chosen on the **tuning set only**, through tiny.en",
        &[
            format!("({},{:03} settings)", settings / 1000, settings % 1000),
            format!("({accepted} and {rejected} today"),
        ],
    );
}

/// docs/speech.md's sweep of the pair's thresholds (`--sweep-pair`): its size, and that its
/// best today is still the default the doc names.
#[test]
fn the_speech_docs_pair_sweep_is_the_programs() {
    let out = run(&[
        "speech-eval",
        "--manifest",
        "recordings/speech/tune-all.tsv",
        "--with-transcripts",
        "recordings/speech/whisper/base-hint.tsv",
        "--sweep-pair",
    ]);
    let mut lines = out.lines();
    // "two-recogniser thresholds …, best first (3087 settings; criterion: …):"
    let head = lines.next().unwrap();
    let settings: usize = head
        .split_once("best first (")
        .and_then(|(_, r)| r.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let best = lines.next().unwrap().split_whitespace().next().unwrap();
    assert_row_holds(
        "docs/speech.md",
        "The four thresholds",
        &[
            format!(
                "--sweep-pair`: {},{:03} settings",
                settings / 1000,
                settings % 1000
            ),
            format!("(`--pair {best}`, the default)"),
        ],
    );
}

/// docs/speech.md's reasons for `--asr whisper`'s default model: base against tiny.en on the
/// neural voice's words and on the held-out commands right and accepted.
#[test]
fn the_speech_docs_whisper_default_is_the_programs() {
    let joe = |m: &str| Eval::of("heldout-joe", Some(("--transcripts", m)));
    let held = |m: &str| Eval::of("heldout", Some(("--transcripts", m)));
    let (base, tiny) = (held("base"), held("tiny.en"));
    assert_row_holds(
        "docs/speech.md",
        "**Whisper one flag away: `--asr whisper`.**",
        &[
            format!(
                "held-out voice, {} % against {} %",
                joe("base").word_error_rate,
                joe("tiny.en").word_error_rate
            ),
            format!(
                "`heldout.tsv`, {} against {} of {}",
                base.accepted.0, tiny.accepted.0, base.accepted.1
            ),
        ],
    );
}

/// The rows of docs/speech.md's table of the verified rule's sweep that one setting each
/// gives (the whole tuning set, `--heard off`, the rule that came later): right and accepted,
/// rejected, criterion.
#[test]
fn the_speech_docs_verified_sweep_rows_are_the_programs() {
    let d = "docs/speech.md";
    let row = |options: &[&str]| {
        let e = Eval::with("tune-all", &[options, &["--heard", "off"]].concat());
        let share = |c: Count| c.0 as f64 / c.1 as f64;
        (
            e.accepted,
            format!(
                "| {} | {} | {:.3} |",
                e.accepted,
                e.rejected,
                share(e.accepted) + share(e.rejected)
            ),
        )
    };
    let alone = |theta: &str| {
        row(&[
            &format!("--ratio-threshold={theta}"),
            "--agree",
            "off",
            "--nbest-agree",
            "off",
        ])
    };
    let (three, three_row) = alone("3");
    let (with_nbest, nbest_row) = row(&["--agree", "off"]);
    for (key, figures) in [
        (
            "| the best θρ alone under this criterion: −0.25 |",
            alone("-0.25").1,
        ),
        (
            "| the free 1-best's pieces only",
            row(&[
                "--ratio-threshold=1",
                "--nbest-agree",
                "off",
                "--agree",
                "2:0.5:0.1",
            ])
            .1,
        ),
        ("| θρ = 3 alone |", three_row),
        (
            "| θρ = 3 + the N-best rule's agreement (D 2, c ≥ 0.4) |",
            nbest_row,
        ),
    ] {
        assert_row_holds(d, key, &[figures]);
    }
    assert_row_holds(
        d,
        "**The N-best rule's agreement does the work.**",
        &[format!("({} → {})", three.0, with_nbest.0)],
    );
}
