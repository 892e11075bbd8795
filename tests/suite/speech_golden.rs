//! The golden figures of the speech channel: every committed speech set (its N-best sidecars,
//! and the Whisper transcripts of the sets they cover) replayed through the product's rule and
//! the paper's γA gives exactly the figures the project reports (docs/speech.md). A change to
//! the speech path that moves any count, per condition, fails here.

use assert_cmd::Command;

/// One `speech-eval` run and the lines of its report that carry figures.
struct Case {
    manifest: &'static str,
    transcripts: Option<&'static str>,
    rule: &'static str,
    figures: &'static [&'static str],
}

/// The report's figure lines (overall, right and accepted, every condition, the three curves'
/// points), trimmed.
fn figures(report: &str) -> Vec<String> {
    let mut keep = Vec::new();
    let mut conditions = false;
    for line in report.lines() {
        if line.starts_with("by condition") {
            conditions = true;
            continue;
        }
        if conditions && line.starts_with("  ") {
            keep.push(line.trim().to_string());
            continue;
        }
        conditions = false;
        if [
            "overall:",
            "right and accepted:",
            "paper γA",
            "N-best confidence",
            "product's confidence",
        ]
        .iter()
        .any(|p| line.starts_with(p))
        {
            keep.push(line.trim().to_string());
        }
    }
    keep
}

fn run(case: &Case) -> Vec<String> {
    let mut cmd = Command::cargo_bin("apprentice").unwrap();
    cmd.current_dir(env!("CARGO_MANIFEST_DIR")).args([
        "speech-eval",
        "--manifest",
        case.manifest,
        "--confidence",
        case.rule,
    ]);
    if let Some(t) = case.transcripts {
        cmd.args(["--transcripts", t]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{} {:?}: {}",
        case.manifest,
        case.transcripts,
        String::from_utf8_lossy(&out.stderr)
    );
    figures(&String::from_utf8_lossy(&out.stdout))
}

#[test]
fn every_committed_speech_set_gives_todays_figures_under_the_product_and_the_paper() {
    // Every manifest and every stored transcript file is covered.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech");
    let listed = |dir: &std::path::Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "tsv"))
            .map(|p| {
                p.strip_prefix(env!("CARGO_MANIFEST_DIR"))
                    .unwrap()
                    .display()
                    .to_string()
            })
            .collect();
        v.sort();
        v
    };
    for m in listed(&dir) {
        assert!(
            GOLDEN.iter().any(|c| c.manifest == m),
            "{m} has no golden figures"
        );
    }
    for t in listed(&dir.join("whisper")) {
        assert!(
            GOLDEN.iter().any(|c| c.transcripts == Some(t.as_str())),
            "{t} has no golden figures"
        );
    }
    // The runs are independent: a few threads keep the test to seconds on two cores.
    let results: Vec<Vec<String>> = std::thread::scope(|s| {
        let chunks: Vec<_> = GOLDEN
            .chunks(GOLDEN.len().div_ceil(4))
            .map(|chunk| s.spawn(move || chunk.iter().map(run).collect::<Vec<_>>()))
            .collect();
        chunks.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    for (case, got) in GOLDEN.iter().zip(results) {
        assert_eq!(
            got, case.figures,
            "{} {:?} --confidence {}",
            case.manifest, case.transcripts, case.rule
        );
    }
}

const GOLDEN: &[Case] = &[
    Case {
        manifest: "recordings/speech/heldout-phrasings.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 30/72 correct (41.7%); out-of-domain rejected: 34/42 (81.0%); in-domain accepted: 13/72",
            "right and accepted: 10/72 = 13.9% (7.7-23.7%); out-of-domain rejected: 34/42 = 81.0% (66.7-90.0%) (95% Wilson intervals)",
            "clean        1/24     4.2%   right: 8/24   out-of-domain rejected: 10/15",
            "pink10       2/24     8.3%   right: 8/24   out-of-domain rejected: 12/12",
            "pink20       7/24    29.2%   right: 14/24   out-of-domain rejected: 12/15",
            "paper γA           at θ = 0.50: right and accepted 30.6%, out-of-domain rejected 81.0% (best sum at θ = 0.64: 18.1%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 19.4%, out-of-domain rejected 97.6% (best sum at θ = 0.51: 18.1%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 13.9%, out-of-domain rejected 81.0% (best sum at θ = 0.88: 12.5%, 97.6%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-phrasings.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 34/72 correct (47.2%); out-of-domain rejected: 34/42 (81.0%); in-domain accepted: 36/72",
            "right and accepted: 22/72 = 30.6% (21.1-42.0%); out-of-domain rejected: 34/42 = 81.0% (66.7-90.0%) (95% Wilson intervals)",
            "clean        6/24    25.0%   right: 10/24   out-of-domain rejected: 12/15",
            "pink10       7/24    29.2%   right: 10/24   out-of-domain rejected: 11/12",
            "pink20       9/24    37.5%   right: 14/24   out-of-domain rejected: 11/15",
            "paper γA           at θ = 0.50: right and accepted 30.6%, out-of-domain rejected 81.0% (best sum at θ = 0.64: 18.1%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 19.4%, out-of-domain rejected 97.6% (best sum at θ = 0.51: 18.1%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 30.6%, out-of-domain rejected 81.0% (best sum at θ = 0.64: 18.1%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/manifest.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 111/112 correct (99.1%); out-of-domain rejected: 15/16 (93.8%); in-domain accepted: 102/112",
            "right and accepted: 102/112 = 91.1% (84.3-95.1%); out-of-domain rejected: 15/16 = 93.8% (71.7-98.9%) (95% Wilson intervals)",
            "original   102/112   91.1%   right: 111/112   out-of-domain rejected: 15/16",
            "paper γA           at θ = 0.50: right and accepted 83.0%, out-of-domain rejected 68.8% (best sum at θ = 0.70: 70.5%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 71.4%, out-of-domain rejected 87.5% (best sum at θ = 0.51: 69.6%, 93.8%)",
            "product's confidence at θ = 0.50: right and accepted 91.1%, out-of-domain rejected 93.8% (best sum at θ = 0.51: 91.1%, 93.8%)",
        ],
    },
    Case {
        manifest: "recordings/speech/manifest.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 99/112 correct (88.4%); out-of-domain rejected: 11/16 (68.8%); in-domain accepted: 100/112",
            "right and accepted: 93/112 = 83.0% (75.0-88.9%); out-of-domain rejected: 11/16 = 68.8% (44.4-85.8%) (95% Wilson intervals)",
            "original    93/112   83.0%   right: 99/112   out-of-domain rejected: 11/16",
            "paper γA           at θ = 0.50: right and accepted 83.0%, out-of-domain rejected 68.8% (best sum at θ = 0.70: 70.5%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 71.4%, out-of-domain rejected 87.5% (best sum at θ = 0.51: 69.6%, 93.8%)",
            "product's confidence at θ = 0.50: right and accepted 83.0%, out-of-domain rejected 68.8% (best sum at θ = 0.70: 70.5%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 160/168 correct (95.2%); out-of-domain rejected: 26/32 (81.2%); in-domain accepted: 142/168",
            "right and accepted: 142/168 = 84.5% (78.3-89.2%); out-of-domain rejected: 26/32 = 81.2% (64.7-91.1%) (95% Wilson intervals)",
            "clean        8/10    80.0%   right: 9/10   out-of-domain rejected: 2/3",
            "original   102/112   91.1%   right: 111/112   out-of-domain rejected: 15/16",
            "room         9/11    81.8%   right: 11/11   out-of-domain rejected: 2/3",
            "white10      8/12    66.7%   right: 10/12   out-of-domain rejected: 1/3",
            "white20     11/11   100.0%   right: 11/11   out-of-domain rejected: 3/3",
            "white5       4/12    33.3%   right: 8/12   out-of-domain rejected: 3/4",
            "paper γA           at θ = 0.50: right and accepted 77.4%, out-of-domain rejected 53.1% (best sum at θ = 0.70: 65.5%, 96.9%)",
            "N-best confidence  at θ = 0.50: right and accepted 66.7%, out-of-domain rejected 87.5% (best sum at θ = 0.51: 64.9%, 90.6%)",
            "product's confidence at θ = 0.50: right and accepted 84.5%, out-of-domain rejected 81.2% (best sum at θ = 0.51: 84.5%, 81.2%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 139/168 correct (82.7%); out-of-domain rejected: 17/32 (53.1%); in-domain accepted: 146/168",
            "right and accepted: 130/168 = 77.4% (70.5-83.1%); out-of-domain rejected: 17/32 = 53.1% (36.4-69.1%) (95% Wilson intervals)",
            "clean        7/10    70.0%   right: 7/10   out-of-domain rejected: 1/3",
            "original    93/112   83.0%   right: 99/112   out-of-domain rejected: 11/16",
            "room        10/11    90.9%   right: 10/11   out-of-domain rejected: 1/3",
            "white10      6/12    50.0%   right: 9/12   out-of-domain rejected: 1/3",
            "white20     10/11    90.9%   right: 10/11   out-of-domain rejected: 0/3",
            "white5       4/12    33.3%   right: 4/12   out-of-domain rejected: 3/4",
            "paper γA           at θ = 0.50: right and accepted 77.4%, out-of-domain rejected 53.1% (best sum at θ = 0.70: 65.5%, 96.9%)",
            "N-best confidence  at θ = 0.50: right and accepted 66.7%, out-of-domain rejected 87.5% (best sum at θ = 0.51: 64.9%, 90.6%)",
            "product's confidence at θ = 0.50: right and accepted 77.4%, out-of-domain rejected 53.1% (best sum at θ = 0.70: 65.5%, 96.9%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 243/266 correct (91.4%); out-of-domain rejected: 54/60 (90.0%); in-domain accepted: 207/266",
            "right and accepted: 205/266 = 77.1% (71.7-81.7%); out-of-domain rejected: 54/60 = 90.0% (79.9-95.3%) (95% Wilson intervals)",
            "clean       23/29    79.3%   right: 26/29   out-of-domain rejected: 7/8",
            "original   102/112   91.1%   right: 111/112   out-of-domain rejected: 15/16",
            "room        21/29    72.4%   right: 26/29   out-of-domain rejected: 7/8",
            "white10     21/33    63.6%   right: 27/33   out-of-domain rejected: 7/9",
            "white20     29/32    90.6%   right: 31/32   out-of-domain rejected: 9/9",
            "white5       9/31    29.0%   right: 22/31   out-of-domain rejected: 9/10",
            "paper γA           at θ = 0.50: right and accepted 69.9%, out-of-domain rejected 53.3% (best sum at θ = 0.70: 59.4%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 56.4%, out-of-domain rejected 90.0% (best sum at θ = 0.51: 55.3%, 91.7%)",
            "product's confidence at θ = 0.50: right and accepted 77.1%, out-of-domain rejected 90.0% (best sum at θ = 0.50: 77.1%, 90.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 200/266 correct (75.2%); out-of-domain rejected: 32/60 (53.3%); in-domain accepted: 224/266",
            "right and accepted: 186/266 = 69.9% (64.2-75.1%); out-of-domain rejected: 32/60 = 53.3% (40.9-65.4%) (95% Wilson intervals)",
            "clean       21/29    72.4%   right: 21/29   out-of-domain rejected: 3/8",
            "original    93/112   83.0%   right: 99/112   out-of-domain rejected: 11/16",
            "room        22/29    75.9%   right: 22/29   out-of-domain rejected: 4/8",
            "white10     15/33    45.5%   right: 20/33   out-of-domain rejected: 4/9",
            "white20     24/32    75.0%   right: 25/32   out-of-domain rejected: 3/9",
            "white5      11/31    35.5%   right: 13/31   out-of-domain rejected: 7/10",
            "paper γA           at θ = 0.50: right and accepted 69.9%, out-of-domain rejected 53.3% (best sum at θ = 0.70: 59.4%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 56.4%, out-of-domain rejected 90.0% (best sum at θ = 0.51: 55.3%, 91.7%)",
            "product's confidence at θ = 0.50: right and accepted 69.9%, out-of-domain rejected 53.3% (best sum at θ = 0.70: 59.4%, 96.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-voices.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 83/98 correct (84.7%); out-of-domain rejected: 28/28 (100.0%); in-domain accepted: 65/98",
            "right and accepted: 63/98 = 64.3% (54.4-73.1%); out-of-domain rejected: 28/28 = 100.0% (87.9-100.0%) (95% Wilson intervals)",
            "clean       15/19    78.9%   right: 17/19   out-of-domain rejected: 5/5",
            "room        12/18    66.7%   right: 15/18   out-of-domain rejected: 5/5",
            "white10     13/21    61.9%   right: 17/21   out-of-domain rejected: 6/6",
            "white20     18/21    85.7%   right: 20/21   out-of-domain rejected: 6/6",
            "white5       5/19    26.3%   right: 14/19   out-of-domain rejected: 6/6",
            "paper γA           at θ = 0.50: right and accepted 57.1%, out-of-domain rejected 53.6% (best sum at θ = 0.71: 49.0%, 96.4%)",
            "N-best confidence  at θ = 0.50: right and accepted 38.8%, out-of-domain rejected 92.9% (best sum at θ = 0.48: 41.8%, 92.9%)",
            "product's confidence at θ = 0.50: right and accepted 64.3%, out-of-domain rejected 100.0% (best sum at θ = 0.50: 64.3%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-voices.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 61/98 correct (62.2%); out-of-domain rejected: 15/28 (53.6%); in-domain accepted: 78/98",
            "right and accepted: 56/98 = 57.1% (47.3-66.5%); out-of-domain rejected: 15/28 = 53.6% (35.8-70.5%) (95% Wilson intervals)",
            "clean       14/19    73.7%   right: 14/19   out-of-domain rejected: 2/5",
            "room        12/18    66.7%   right: 12/18   out-of-domain rejected: 3/5",
            "white10      9/21    42.9%   right: 11/21   out-of-domain rejected: 3/6",
            "white20     14/21    66.7%   right: 15/21   out-of-domain rejected: 3/6",
            "white5       7/19    36.8%   right: 9/19   out-of-domain rejected: 4/6",
            "paper γA           at θ = 0.50: right and accepted 57.1%, out-of-domain rejected 53.6% (best sum at θ = 0.71: 49.0%, 96.4%)",
            "N-best confidence  at θ = 0.50: right and accepted 38.8%, out-of-domain rejected 92.9% (best sum at θ = 0.48: 41.8%, 92.9%)",
            "product's confidence at θ = 0.50: right and accepted 57.1%, out-of-domain rejected 53.6% (best sum at θ = 0.71: 49.0%, 96.4%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 66/84 correct (78.6%); out-of-domain rejected: 22/30 (73.3%); in-domain accepted: 54/84",
            "right and accepted: 45/84 = 53.6% (43.0-63.8%); out-of-domain rejected: 22/30 = 73.3% (55.6-85.8%) (95% Wilson intervals)",
            "clean       12/16    75.0%   right: 15/16   out-of-domain rejected: 6/6",
            "hall        14/17    82.4%   right: 15/17   out-of-domain rejected: 3/6",
            "pink10       5/17    29.4%   right: 14/17   out-of-domain rejected: 4/6",
            "pink20      12/16    75.0%   right: 13/16   out-of-domain rejected: 4/6",
            "pink5        2/18    11.1%   right: 9/18   out-of-domain rejected: 5/6",
            "paper γA           at θ = 0.50: right and accepted 61.9%, out-of-domain rejected 33.3% (best sum at θ = 0.72: 44.0%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 48.8%, out-of-domain rejected 76.7% (best sum at θ = 0.58: 46.4%, 90.0%)",
            "product's confidence at θ = 0.50: right and accepted 53.6%, out-of-domain rejected 73.3% (best sum at θ = 0.68: 52.4%, 86.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 56/84 correct (66.7%); out-of-domain rejected: 10/30 (33.3%); in-domain accepted: 68/84",
            "right and accepted: 52/84 = 61.9% (51.2-71.6%); out-of-domain rejected: 10/30 = 33.3% (19.2-51.2%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 3/6",
            "hall        14/17    82.4%   right: 14/17   out-of-domain rejected: 2/6",
            "pink10       7/17    41.2%   right: 7/17   out-of-domain rejected: 3/6",
            "pink20      14/16    87.5%   right: 14/16   out-of-domain rejected: 1/6",
            "pink5        2/18    11.1%   right: 6/18   out-of-domain rejected: 1/6",
            "paper γA           at θ = 0.50: right and accepted 61.9%, out-of-domain rejected 33.3% (best sum at θ = 0.72: 44.0%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 48.8%, out-of-domain rejected 76.7% (best sum at θ = 0.58: 46.4%, 90.0%)",
            "product's confidence at θ = 0.50: right and accepted 61.9%, out-of-domain rejected 33.3% (best sum at θ = 0.72: 44.0%, 96.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: None,
        rule: "verified",
        figures: &[
            "overall: 25/28 correct (89.3%); out-of-domain rejected: 15/16 (93.8%); in-domain accepted: 23/28",
            "right and accepted: 23/28 = 82.1% (64.4-92.1%); out-of-domain rejected: 15/16 = 93.8% (71.7-98.9%) (95% Wilson intervals)",
            "clean        4/5     80.0%   right: 4/5   out-of-domain rejected: 4/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 3/3",
            "pink10       5/6     83.3%   right: 5/6   out-of-domain rejected: 3/3",
            "pink20       5/6     83.3%   right: 6/6   out-of-domain rejected: 2/3",
            "pink5        5/6     83.3%   right: 6/6   out-of-domain rejected: 3/3",
            "paper γA           at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 25.0% (best sum at θ = 0.75: 64.3%, 87.5%)",
            "N-best confidence  at θ = 0.50: right and accepted 67.9%, out-of-domain rejected 62.5% (best sum at θ = 0.60: 60.7%, 87.5%)",
            "product's confidence at θ = 0.50: right and accepted 82.1%, out-of-domain rejected 93.8% (best sum at θ = 0.55: 78.6%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: None,
        rule: "paper",
        figures: &[
            "overall: 22/28 correct (78.6%); out-of-domain rejected: 4/16 (25.0%); in-domain accepted: 25/28",
            "right and accepted: 22/28 = 78.6% (60.5-89.8%); out-of-domain rejected: 4/16 = 25.0% (10.2-49.5%) (95% Wilson intervals)",
            "clean        4/5     80.0%   right: 4/5   out-of-domain rejected: 2/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 0/3",
            "pink10       6/6    100.0%   right: 6/6   out-of-domain rejected: 0/3",
            "pink20       5/6     83.3%   right: 5/6   out-of-domain rejected: 2/3",
            "pink5        3/6     50.0%   right: 3/6   out-of-domain rejected: 0/3",
            "paper γA           at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 25.0% (best sum at θ = 0.75: 64.3%, 87.5%)",
            "N-best confidence  at θ = 0.50: right and accepted 67.9%, out-of-domain rejected 62.5% (best sum at θ = 0.60: 60.7%, 87.5%)",
            "product's confidence at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 25.0% (best sum at θ = 0.75: 64.3%, 87.5%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "verified",
        figures: &[
            "overall: 238/266 correct (89.5%); out-of-domain rejected: 60/60 (100.0%); in-domain accepted: 212/266",
            "right and accepted: 211/266 = 79.3% (74.1-83.8%); out-of-domain rejected: 60/60 = 100.0% (94.0-100.0%) (95% Wilson intervals)",
            "clean       24/29    82.8%   right: 27/29   out-of-domain rejected: 8/8",
            "original    99/112   88.4%   right: 107/112   out-of-domain rejected: 16/16",
            "room        28/29    96.6%   right: 29/29   out-of-domain rejected: 8/8",
            "white10     23/33    69.7%   right: 27/33   out-of-domain rejected: 9/9",
            "white20     26/32    81.2%   right: 28/32   out-of-domain rejected: 9/9",
            "white5      11/31    35.5%   right: 20/31   out-of-domain rejected: 10/10",
            "paper γA           at θ = 0.50: right and accepted 85.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 71.1%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 86.1%, out-of-domain rejected 56.7% (best sum at θ = 0.63: 79.7%, 93.3%)",
            "product's confidence at θ = 0.50: right and accepted 79.3%, out-of-domain rejected 100.0% (best sum at θ = 0.51: 79.3%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "paper",
        figures: &[
            "overall: 244/266 correct (91.7%); out-of-domain rejected: 36/60 (60.0%); in-domain accepted: 234/266",
            "right and accepted: 227/266 = 85.3% (80.6-89.1%); out-of-domain rejected: 36/60 = 60.0% (47.4-71.4%) (95% Wilson intervals)",
            "clean       27/29    93.1%   right: 28/29   out-of-domain rejected: 2/8",
            "original   101/112   90.2%   right: 108/112   out-of-domain rejected: 13/16",
            "room        28/29    96.6%   right: 28/29   out-of-domain rejected: 5/8",
            "white10     26/33    78.8%   right: 28/33   out-of-domain rejected: 6/9",
            "white20     26/32    81.2%   right: 29/32   out-of-domain rejected: 3/9",
            "white5      19/31    61.3%   right: 23/31   out-of-domain rejected: 7/10",
            "paper γA           at θ = 0.50: right and accepted 85.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 71.1%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 86.1%, out-of-domain rejected 56.7% (best sum at θ = 0.63: 79.7%, 93.3%)",
            "product's confidence at θ = 0.50: right and accepted 85.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 71.1%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "verified",
        figures: &[
            "overall: 75/84 correct (89.3%); out-of-domain rejected: 26/30 (86.7%); in-domain accepted: 61/84",
            "right and accepted: 60/84 = 71.4% (61.0-80.0%); out-of-domain rejected: 26/30 = 86.7% (70.3-94.7%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 6/6",
            "hall        13/17    76.5%   right: 16/17   out-of-domain rejected: 6/6",
            "pink10      11/17    64.7%   right: 15/17   out-of-domain rejected: 5/6",
            "pink20      13/16    81.2%   right: 16/16   out-of-domain rejected: 4/6",
            "pink5        8/18    44.4%   right: 13/18   out-of-domain rejected: 5/6",
            "paper γA           at θ = 0.50: right and accepted 81.0%, out-of-domain rejected 60.0% (best sum at θ = 0.69: 65.5%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 84.5%, out-of-domain rejected 43.3% (best sum at θ = 0.69: 67.9%, 96.7%)",
            "product's confidence at θ = 0.50: right and accepted 71.4%, out-of-domain rejected 86.7% (best sum at θ = 0.34: 78.6%, 86.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "paper",
        figures: &[
            "overall: 74/84 correct (88.1%); out-of-domain rejected: 18/30 (60.0%); in-domain accepted: 73/84",
            "right and accepted: 68/84 = 81.0% (71.3-87.9%); out-of-domain rejected: 18/30 = 60.0% (42.3-75.4%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 3/6",
            "hall        15/17    88.2%   right: 15/17   out-of-domain rejected: 5/6",
            "pink10      15/17    88.2%   right: 15/17   out-of-domain rejected: 4/6",
            "pink20      13/16    81.2%   right: 15/16   out-of-domain rejected: 2/6",
            "pink5       10/18    55.6%   right: 14/18   out-of-domain rejected: 4/6",
            "paper γA           at θ = 0.50: right and accepted 81.0%, out-of-domain rejected 60.0% (best sum at θ = 0.69: 65.5%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 84.5%, out-of-domain rejected 43.3% (best sum at θ = 0.69: 67.9%, 96.7%)",
            "product's confidence at θ = 0.50: right and accepted 81.0%, out-of-domain rejected 60.0% (best sum at θ = 0.69: 65.5%, 96.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "verified",
        figures: &[
            "overall: 25/28 correct (89.3%); out-of-domain rejected: 13/16 (81.2%); in-domain accepted: 26/28",
            "right and accepted: 25/28 = 89.3% (72.8-96.3%); out-of-domain rejected: 13/16 = 81.2% (57.0-93.4%) (95% Wilson intervals)",
            "clean        5/5    100.0%   right: 5/5   out-of-domain rejected: 4/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 2/3",
            "pink10       4/6     66.7%   right: 4/6   out-of-domain rejected: 3/3",
            "pink20       6/6    100.0%   right: 6/6   out-of-domain rejected: 2/3",
            "pink5        6/6    100.0%   right: 6/6   out-of-domain rejected: 2/3",
            "paper γA           at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 37.5% (best sum at θ = 0.69: 82.1%, 87.5%)",
            "N-best confidence  at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 25.0% (best sum at θ = 0.77: 78.6%, 93.8%)",
            "product's confidence at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 81.2% (best sum at θ = 0.93: 82.1%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: Some("recordings/speech/whisper/tiny.en.tsv"),
        rule: "paper",
        figures: &[
            "overall: 25/28 correct (89.3%); out-of-domain rejected: 6/16 (37.5%); in-domain accepted: 26/28",
            "right and accepted: 25/28 = 89.3% (72.8-96.3%); out-of-domain rejected: 6/16 = 37.5% (18.5-61.4%) (95% Wilson intervals)",
            "clean        5/5    100.0%   right: 5/5   out-of-domain rejected: 0/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 1/3",
            "pink10       4/6     66.7%   right: 4/6   out-of-domain rejected: 2/3",
            "pink20       6/6    100.0%   right: 6/6   out-of-domain rejected: 2/3",
            "pink5        6/6    100.0%   right: 6/6   out-of-domain rejected: 1/3",
            "paper γA           at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 37.5% (best sum at θ = 0.69: 82.1%, 87.5%)",
            "N-best confidence  at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 25.0% (best sum at θ = 0.77: 78.6%, 93.8%)",
            "product's confidence at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 37.5% (best sum at θ = 0.69: 82.1%, 87.5%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "verified",
        figures: &[
            "overall: 233/266 correct (87.6%); out-of-domain rejected: 60/60 (100.0%); in-domain accepted: 207/266",
            "right and accepted: 205/266 = 77.1% (71.7-81.7%); out-of-domain rejected: 60/60 = 100.0% (94.0-100.0%) (95% Wilson intervals)",
            "clean       24/29    82.8%   right: 26/29   out-of-domain rejected: 8/8",
            "original    96/112   85.7%   right: 105/112   out-of-domain rejected: 16/16",
            "room        25/29    86.2%   right: 28/29   out-of-domain rejected: 8/8",
            "white10     19/33    57.6%   right: 24/33   out-of-domain rejected: 9/9",
            "white20     29/32    90.6%   right: 30/32   out-of-domain rejected: 9/9",
            "white5      12/31    38.7%   right: 20/31   out-of-domain rejected: 10/10",
            "paper γA           at θ = 0.50: right and accepted 82.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 72.6%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 83.5%, out-of-domain rejected 58.3% (best sum at θ = 0.77: 73.7%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 77.1%, out-of-domain rejected 100.0% (best sum at θ = 0.43: 79.7%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune-all.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "paper",
        figures: &[
            "overall: 238/266 correct (89.5%); out-of-domain rejected: 36/60 (60.0%); in-domain accepted: 231/266",
            "right and accepted: 219/266 = 82.3% (77.3-86.4%); out-of-domain rejected: 36/60 = 60.0% (47.4-71.4%) (95% Wilson intervals)",
            "clean       26/29    89.7%   right: 27/29   out-of-domain rejected: 2/8",
            "original    98/112   87.5%   right: 107/112   out-of-domain rejected: 13/16",
            "room        27/29    93.1%   right: 28/29   out-of-domain rejected: 4/8",
            "white10     22/33    66.7%   right: 25/33   out-of-domain rejected: 6/9",
            "white20     29/32    90.6%   right: 30/32   out-of-domain rejected: 4/9",
            "white5      17/31    54.8%   right: 21/31   out-of-domain rejected: 7/10",
            "paper γA           at θ = 0.50: right and accepted 82.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 72.6%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 83.5%, out-of-domain rejected 58.3% (best sum at θ = 0.77: 73.7%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 82.3%, out-of-domain rejected 60.0% (best sum at θ = 0.77: 72.6%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "verified",
        figures: &[
            "overall: 74/84 correct (88.1%); out-of-domain rejected: 26/30 (86.7%); in-domain accepted: 64/84",
            "right and accepted: 64/84 = 76.2% (66.1-84.0%); out-of-domain rejected: 26/30 = 86.7% (70.3-94.7%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 6/6",
            "hall        16/17    94.1%   right: 16/17   out-of-domain rejected: 6/6",
            "pink10      10/17    58.8%   right: 14/17   out-of-domain rejected: 5/6",
            "pink20      15/16    93.8%   right: 15/16   out-of-domain rejected: 4/6",
            "pink5        8/18    44.4%   right: 14/18   out-of-domain rejected: 5/6",
            "paper γA           at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 56.7% (best sum at θ = 0.69: 66.7%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 81.0%, out-of-domain rejected 40.0% (best sum at θ = 0.70: 70.2%, 96.7%)",
            "product's confidence at θ = 0.50: right and accepted 76.2%, out-of-domain rejected 86.7% (best sum at θ = 0.65: 73.8%, 93.3%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "paper",
        figures: &[
            "overall: 73/84 correct (86.9%); out-of-domain rejected: 17/30 (56.7%); in-domain accepted: 72/84",
            "right and accepted: 66/84 = 78.6% (68.7-86.0%); out-of-domain rejected: 17/30 = 56.7% (39.2-72.6%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 3/6",
            "hall        16/17    94.1%   right: 16/17   out-of-domain rejected: 4/6",
            "pink10      12/17    70.6%   right: 14/17   out-of-domain rejected: 5/6",
            "pink20      15/16    93.8%   right: 15/16   out-of-domain rejected: 1/6",
            "pink5        8/18    44.4%   right: 13/18   out-of-domain rejected: 4/6",
            "paper γA           at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 56.7% (best sum at θ = 0.69: 66.7%, 96.7%)",
            "N-best confidence  at θ = 0.50: right and accepted 81.0%, out-of-domain rejected 40.0% (best sum at θ = 0.70: 70.2%, 96.7%)",
            "product's confidence at θ = 0.50: right and accepted 78.6%, out-of-domain rejected 56.7% (best sum at θ = 0.69: 66.7%, 96.7%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "verified",
        figures: &[
            "overall: 25/28 correct (89.3%); out-of-domain rejected: 15/16 (93.8%); in-domain accepted: 24/28",
            "right and accepted: 23/28 = 82.1% (64.4-92.1%); out-of-domain rejected: 15/16 = 93.8% (71.7-98.9%) (95% Wilson intervals)",
            "clean        5/5    100.0%   right: 5/5   out-of-domain rejected: 4/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 3/3",
            "pink10       4/6     66.7%   right: 4/6   out-of-domain rejected: 3/3",
            "pink20       6/6    100.0%   right: 6/6   out-of-domain rejected: 3/3",
            "pink5        4/6     66.7%   right: 6/6   out-of-domain rejected: 2/3",
            "paper γA           at θ = 0.50: right and accepted 85.7%, out-of-domain rejected 43.8% (best sum at θ = 0.78: 71.4%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 85.7%, out-of-domain rejected 25.0% (best sum at θ = 0.78: 75.0%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 82.1%, out-of-domain rejected 93.8% (best sum at θ = 0.93: 82.1%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: Some("recordings/speech/whisper/base.tsv"),
        rule: "paper",
        figures: &[
            "overall: 25/28 correct (89.3%); out-of-domain rejected: 7/16 (43.8%); in-domain accepted: 25/28",
            "right and accepted: 24/28 = 85.7% (68.5-94.3%); out-of-domain rejected: 7/16 = 43.8% (23.1-66.8%) (95% Wilson intervals)",
            "clean        5/5    100.0%   right: 5/5   out-of-domain rejected: 0/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 1/3",
            "pink10       4/6     66.7%   right: 4/6   out-of-domain rejected: 2/3",
            "pink20       6/6    100.0%   right: 6/6   out-of-domain rejected: 2/3",
            "pink5        5/6     83.3%   right: 6/6   out-of-domain rejected: 2/3",
            "paper γA           at θ = 0.50: right and accepted 85.7%, out-of-domain rejected 43.8% (best sum at θ = 0.78: 71.4%, 100.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 85.7%, out-of-domain rejected 25.0% (best sum at θ = 0.78: 75.0%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 85.7%, out-of-domain rejected 43.8% (best sum at θ = 0.78: 71.4%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/tune.tsv",
        transcripts: Some("recordings/speech/whisper/base-hint.tsv"),
        rule: "verified",
        figures: &[
            "overall: 162/168 correct (96.4%); out-of-domain rejected: 32/32 (100.0%); in-domain accepted: 148/168",
            "right and accepted: 147/168 = 87.5% (81.6-91.7%); out-of-domain rejected: 32/32 = 100.0% (89.3-100.0%) (95% Wilson intervals)",
            "clean        8/10    80.0%   right: 10/10   out-of-domain rejected: 3/3",
            "original   100/112   89.3%   right: 111/112   out-of-domain rejected: 16/16",
            "room        10/11    90.9%   right: 10/11   out-of-domain rejected: 3/3",
            "white10      9/12    75.0%   right: 11/12   out-of-domain rejected: 3/3",
            "white20     10/11    90.9%   right: 10/11   out-of-domain rejected: 3/3",
            "white5      10/12    83.3%   right: 10/12   out-of-domain rejected: 4/4",
            "paper γA           at θ = 0.50: right and accepted 88.7%, out-of-domain rejected 56.2% (best sum at θ = 0.71: 82.1%, 96.9%)",
            "N-best confidence  at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 56.2% (best sum at θ = 0.78: 80.4%, 100.0%)",
            "product's confidence at θ = 0.50: right and accepted 87.5%, out-of-domain rejected 100.0% (best sum at θ = 0.56: 87.5%, 100.0%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout.tsv",
        transcripts: Some("recordings/speech/whisper/base-hint.tsv"),
        rule: "verified",
        figures: &[
            "overall: 74/84 correct (88.1%); out-of-domain rejected: 25/30 (83.3%); in-domain accepted: 68/84",
            "right and accepted: 67/84 = 79.8% (70.0-87.0%); out-of-domain rejected: 25/30 = 83.3% (66.4-92.7%) (95% Wilson intervals)",
            "clean       15/16    93.8%   right: 15/16   out-of-domain rejected: 6/6",
            "hall        16/17    94.1%   right: 16/17   out-of-domain rejected: 5/6",
            "pink10      11/17    64.7%   right: 15/17   out-of-domain rejected: 5/6",
            "pink20      15/16    93.8%   right: 15/16   out-of-domain rejected: 4/6",
            "pink5       10/18    55.6%   right: 13/18   out-of-domain rejected: 5/6",
            "paper γA           at θ = 0.50: right and accepted 83.3%, out-of-domain rejected 60.0% (best sum at θ = 0.69: 71.4%, 90.0%)",
            "N-best confidence  at θ = 0.50: right and accepted 84.5%, out-of-domain rejected 36.7% (best sum at θ = 0.70: 72.6%, 90.0%)",
            "product's confidence at θ = 0.50: right and accepted 79.8%, out-of-domain rejected 83.3% (best sum at θ = 0.44: 82.1%, 83.3%)",
        ],
    },
    Case {
        manifest: "recordings/speech/heldout-joe.tsv",
        transcripts: Some("recordings/speech/whisper/base-hint.tsv"),
        rule: "verified",
        figures: &[
            "overall: 26/28 correct (92.9%); out-of-domain rejected: 14/16 (87.5%); in-domain accepted: 26/28",
            "right and accepted: 25/28 = 89.3% (72.8-96.3%); out-of-domain rejected: 14/16 = 87.5% (64.0-96.5%) (95% Wilson intervals)",
            "clean        5/5    100.0%   right: 5/5   out-of-domain rejected: 4/4",
            "hall         4/5     80.0%   right: 4/5   out-of-domain rejected: 2/3",
            "pink10       5/6     83.3%   right: 5/6   out-of-domain rejected: 3/3",
            "pink20       6/6    100.0%   right: 6/6   out-of-domain rejected: 3/3",
            "pink5        5/6     83.3%   right: 6/6   out-of-domain rejected: 2/3",
            "paper γA           at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 37.5% (best sum at θ = 0.78: 78.6%, 93.8%)",
            "N-best confidence  at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 25.0% (best sum at θ = 0.78: 82.1%, 93.8%)",
            "product's confidence at θ = 0.50: right and accepted 89.3%, out-of-domain rejected 87.5% (best sum at θ = 0.93: 85.7%, 100.0%)",
        ],
    },
];
