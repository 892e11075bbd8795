use super::*;
use crate::speech::lexicon::{parse_commands, CommandSentence, Lexicon};
use proptest::strategy::Strategy as _;
use std::path::Path;

fn docks() -> (&'static Lexicon, Docks) {
    let lex = Lexicon::bundled();
    (lex, Docks::new(lex))
}

fn phones(v: &[u8]) -> Vec<Phone> {
    v.iter()
        .map(|&i| Phone::from_index(i as usize % Phone::COUNT))
        .collect()
}

proptest::proptest! {
    #[test]
    fn bit_parallel_distance_equals_the_textbook_one(
        a in proptest::collection::vec(0u8..6, 0..70),
        b in proptest::collection::vec(0u8..6, 0..30),
    ) {
        let (a, b) = (phones(&a), phones(&b));
        let s = Sentence::new(Label::GET, String::new(), a.clone());
        proptest::prop_assert_eq!(s.distance(&b), strsim::generic_levenshtein(&a, &b));
    }
}

/// The reference: DOCKS as it was before the graph search, every (hypothesis, sentence)
/// pair whose length does not rule it out, each class's sentences visited outwards from
/// the hypothesis's length (itself tested against [`Docks::best_match_exhaustive`]).
fn analyse_by_pairs(
    d: &Docks,
    texts: &[&str],
    phones: &[Vec<Phone>],
) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
    let mut by_length = vec![Vec::new(); 8];
    for (i, s) in d.sentences.iter().enumerate() {
        by_length[s.label.index()].push(i);
    }
    for v in &mut by_length {
        v.sort_by_key(|&i| d.sentences[i].phones.len());
    }
    let mut overall = [0.0f64; 8];
    let mut each = Vec::with_capacity(phones.len());
    let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
    for (h, hp) in phones.iter().enumerate() {
        let m = hp.len();
        let mut scores = [0.0f64; 8];
        for (label, order) in by_length.iter().enumerate() {
            let split = order.partition_point(|&i| d.sentences[i].phones.len() < m);
            let (shorter, longer) = order.split_at(split);
            let mut visit = |s: usize| -> bool {
                let sentence = &d.sentences[s];
                let n = sentence.phones.len();
                let bound = m.abs_diff(n);
                if best.is_some_and(|(d, ..)| bound > d)
                    && confidence(bound, n).value() < scores[label]
                {
                    return false;
                }
                let distance = sentence.distance(hp);
                let gamma = confidence(distance, n);
                scores[label] = scores[label].max(gamma.value());
                let key = (distance, std::cmp::Reverse(gamma), h, s);
                if best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
                true
            };
            for &s in longer {
                if !visit(s) {
                    break;
                }
            }
            for &s in shorter.iter().rev() {
                if !visit(s) {
                    break;
                }
            }
        }
        for (o, s) in overall.iter_mut().zip(scores) {
            *o = o.max(s);
        }
        each.push(scores);
    }
    let (distance, std::cmp::Reverse(confidence), h, s) = best?;
    Some((
        d.build_match(texts, h, s, distance, confidence, overall),
        each,
    ))
}

/// The graph search gives exactly what the references give: the pair, its distance, γA,
/// the sentence chosen among ties, and every hypothesis's class scores.
fn assert_same_as_by_pairs(
    d: &Docks,
    texts: &[&str],
    phones: &[Vec<Phone>],
) -> Result<(), proptest::test_runner::TestCaseError> {
    let fast = d.analyse(texts, phones);
    proptest::prop_assert_eq!(&fast, &analyse_by_pairs(d, texts, phones), "{:?}", texts);
    proptest::prop_assert_eq!(
        fast.map(|(m, _)| m),
        d.best_match_exhaustive(texts, phones),
        "{:?}",
        texts
    );
    Ok(())
}

const WORDS: [&str; 24] = [
    "go", "left", "right", "the", "it", "pick", "up", "to", "home", "stop", "clean", "table",
    "what", "time", "please", "can", "you", "a", "drop", "cup", "get", "i", "eye", "moved",
];

fn words(max: usize) -> impl proptest::strategy::Strategy<Value = String> {
    proptest::collection::vec(proptest::sample::select(WORDS.to_vec()), 0..max)
        .prop_map(|w| w.join(" "))
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(48))]
    #[test]
    fn the_graph_search_equals_every_pair_on_the_bundled_sentences(
        texts in proptest::collection::vec(words(9), 1..20),
        noise in proptest::collection::vec(proptest::collection::vec(0u8..40, 0..40), 0..3),
    ) {
        let (lex, d) = docks();
        let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
        let mut phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
        // Phoneme strings no text would give (and no text for them: texts run short).
        phones.extend(noise.iter().map(|v| super::tests::phones(v)));
        assert_same_as_by_pairs(&d, &texts, &phones)?;
    }

    #[test]
    fn the_graph_search_equals_every_pair_on_random_sentence_sets(
        sentences in proptest::collection::vec((1usize..8, words(6)), 1..60),
        texts in proptest::collection::vec(words(7), 1..12),
    ) {
        let commands = sentences
            .iter()
            .map(|(l, text)| CommandSentence { label: Label::ADVICE[*l - 1], text: text.clone() })
            .collect();
        let lex = Lexicon::with_commands(commands, Path::new("random.txt"));
        let d = Docks::new(&lex);
        let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
        let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
        assert_same_as_by_pairs(&d, &texts, &phones)?;
    }
}

#[test]
fn the_graph_search_equals_every_pair_on_the_committed_nbest_lists() {
    let (lex, d) = docks();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech");
    let mut lists = 0;
    let mut dirs = vec![root];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.to_string_lossy().ends_with(".nbest.json") {
                let sidecar = crate::speech::replay::read_sidecar(
                    &path.with_extension("").with_extension("wav"),
                )
                .unwrap();
                let texts: Vec<&str> = sidecar.nbest.iter().map(|h| h.text.as_str()).collect();
                let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
                let fast = d.analyse(&texts, &phones);
                let r = analyse_by_pairs(&d, &texts, &phones);
                assert_eq!(fast, r, "{}", path.display());
                lists += 1;
            }
        }
    }
    assert!(lists > 300, "{lists} lists");
}

/// The best pair (distance, γ, hypothesis, sentence) and every hypothesis's class γs.
type ByPairs = ((usize, Confidence, usize, String), Vec<[f64; 8]>);

/// The spotting match by every pair: per hypothesis the best γ of each class, and the
/// best pair (smallest distance, then higher γ, then earlier hypothesis and sentence).
fn spotting_by_pairs(d: &Docks, costs: &Costs, phones: &[Vec<Phone>]) -> Option<ByPairs> {
    let mut each = Vec::new();
    let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
    for (h, hp) in phones.iter().enumerate() {
        let mut scores = [0.0f64; 8];
        for (s, sentence) in d.sentences.iter().enumerate() {
            let distance = costs.distance(&sentence.phones, hp);
            let gamma = costs.confidence(distance, sentence.phones.len());
            let slot = &mut scores[sentence.label.index()];
            *slot = slot.max(gamma.value());
            let key = (distance, std::cmp::Reverse(gamma), h, s);
            if best.is_none_or(|b| key < b) {
                best = Some(key);
            }
        }
        each.push(scores);
    }
    let (distance, std::cmp::Reverse(gamma), h, s) = best?;
    Some(((distance, gamma, h, d.sentences[s].text.clone()), each))
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(32))]
    #[test]
    fn the_weighted_distance_with_unit_costs_is_levenshtein(
        a in proptest::collection::vec(0u8..6, 0..30),
        b in proptest::collection::vec(0u8..6, 0..30),
    ) {
        let (a, b) = (phones(&a), phones(&b));
        proptest::prop_assert_eq!(
            Costs::LEVENSHTEIN.distance(&a, &b),
            strsim::generic_levenshtein(&a, &b)
        );
        proptest::prop_assert_eq!(
            Costs::quarters(4, 4).distance(&a, &b),
            4 * strsim::generic_levenshtein(&a, &b)
        );
    }

    #[test]
    fn the_graph_search_equals_every_pair_under_spotting_costs(
        texts in proptest::collection::vec(words(9), 1..18),
        insertion in 1u8..=4,
        outside in 0u8..=4,
    ) {
        let (lex, d) = docks();
        let costs = Costs::quarters(insertion, outside);
        let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
        let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
        let fast = d.analyse_with(&costs, &texts, &phones);
        let slow = spotting_by_pairs(&d, &costs, &phones);
        let fast = fast.map(|(m, each)| {
            ((m.distance, m.confidence, m.hypothesis_index, m.sentence), each)
        });
        proptest::prop_assert_eq!(fast, slow, "{:?} {:?}", texts, costs);
    }
}

#[test]
fn hypotheses_too_long_for_the_graph_are_matched_pair_by_pair() {
    let (lex, d) = docks();
    let long = ["go left please "; 30].concat();
    let texts = ["go lift", long.as_str(), "stop"];
    let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
    assert!(phones[1].len() > GRAPH_MAX_TOKENS);
    assert_same_as_by_pairs(&d, &texts, &phones).unwrap();
    // A sentence too long for the graph: everything goes pair by pair.
    let p = Path::new("long.txt");
    let mut commands = vec![CommandSentence {
        label: Label::GO_LEFT,
        text: long.clone(),
    }];
    commands.push(CommandSentence {
        label: Label::ABORT,
        text: "stop".into(),
    });
    let lex = Lexicon::with_commands(commands, p);
    let d = Docks::new(&lex);
    assert!(d.graph.is_none());
    let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
    assert_same_as_by_pairs(&d, &texts, &phones).unwrap();
    assert_eq!(d.best_match(&texts, &phones).unwrap().distance, 0);
}

#[test]
fn the_graph_shares_prefixes_and_endings() {
    let (_, d) = docks();
    let g = d.graph.as_ref().unwrap();
    let tokens: usize = d.sentences.iter().map(|s| s.phones.len()).sum();
    // 2,662 sentences of 50,000 tokens: fewer than one edge in ten tokens.
    assert!(
        g.edges.len() * 10 < tokens,
        "{} edges, {tokens} tokens",
        g.edges.len()
    );
}

#[test]
fn the_templates_expand_to_every_class_and_keep_the_paper_forms() {
    let (lex, d) = docks();
    assert!(d.len() > 500, "{} sentences", d.len());
    for s in [
        "go left", "get", "drop", "clean", "abort", "go home", "go right",
    ] {
        let m = d.match_texts(lex, &[s]).unwrap();
        assert_eq!((m.sentence.as_str(), m.distance), (s, 0));
    }
    for (s, l) in [
        ("can you pick the cup up please", Label::GET),
        ("grab it", Label::GET),
        ("set the sponge down", Label::DROP),
        ("wipe the table now", Label::CLEAN),
        ("please head to the right", Label::GO_RIGHT),
        ("go back home", Label::GO_HOME),
        ("never mind", Label::ABORT),
    ] {
        let m = d.match_texts(lex, &[s]).unwrap();
        assert_eq!((m.label, m.distance), (l, 0), "{s}");
    }
}

#[test]
fn an_exact_sentence_matches_with_confidence_one() {
    let (lex, d) = docks();
    let m = d.match_texts(lex, &["move to the left"]).unwrap();
    assert_eq!(m.label, Label::GO_LEFT);
    assert_eq!(m.distance, 0);
    assert_eq!(m.confidence, Confidence::ONE);
    assert_eq!(m.scores[Label::GO_LEFT.index()], 1.0);
    assert_eq!(m.scores[Label::Still.index()], 0.0);
}

#[test]
fn a_misrecognition_is_pulled_to_the_nearest_command() {
    let (lex, d) = docks();
    // "go write" sounds like "go right": G OW | R AY T vs G OW | R AY T.
    let m = d.match_texts(lex, &["go write"]).unwrap();
    assert_eq!(m.label, Label::GO_RIGHT);
    assert_eq!(m.distance, 0);
    // "grab this punch" is no sentence, but closest to one of grabbing.
    let m = d.match_texts(lex, &["grab this punch"]).unwrap();
    assert_eq!(m.label, Label::GET);
    assert!(m.sentence.starts_with("grab "), "{}", m.sentence);
    assert!(m.distance > 0 && m.confidence.value() < 1.0);
}

#[test]
fn confidence_follows_the_formula() {
    // "go lift": G OW | L IH F T vs "go left" G OW | L EH F T: L = 1, |s| = 7.
    let (lex, d) = docks();
    let m = d.match_texts(lex, &["go lift"]).unwrap();
    assert_eq!((m.distance, m.sentence_length), (1, 7));
    assert!((m.confidence.value() - (1.0 - 1.0 / 7.0)).abs() < 1e-12);
    assert_eq!(confidence(9, 4), Confidence::ZERO);
}

#[test]
fn the_best_hypothesis_of_the_list_wins() {
    let (lex, d) = docks();
    let m = d
        .match_texts(
            lex,
            &["what time is it", "wipe the table", "why the tables"],
        )
        .unwrap();
    assert_eq!(m.hypothesis_index, 1);
    assert_eq!(m.hypothesis, "wipe the table");
    assert_eq!(m.label, Label::CLEAN);
    assert!(d.match_texts(lex, &[]).is_none());
}

#[test]
fn per_label_scores_keep_the_runner_up() {
    let p = Path::new("t.txt");
    let text = "go_left: go left\ngo_right: go right\ngo_home: go home\nget: get\n\
                drop: drop\nclean: clean\nabort: abort\n";
    let lex = Lexicon::with_commands(parse_commands(text, p).unwrap(), p);
    let d = Docks::new(&lex);
    let m = d.match_texts(&lex, &["go left"]).unwrap();
    assert_eq!(m.label, Label::GO_LEFT);
    // "go right" (G OW | R AY T, 6 tokens) is 3 edits from "go left": γ = 1 − 3/6.
    let right = m.scores[Label::GO_RIGHT.index()];
    assert!((right - 0.5).abs() < 1e-12, "{right}");
    assert!(m.scores.iter().all(|s| (0.0..=1.0).contains(s)));
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(32))]
    #[test]
    fn one_search_over_several_lists_equals_each_list_searched_alone(
        lists in proptest::collection::vec(
            (proptest::collection::vec(words(12), 1..14), 0u8..=4, 0u8..=4, proptest::bool::ANY),
            1..5,
        ),
    ) {
        let (lex, d) = docks();
        let texts: Vec<Vec<&str>> = lists
            .iter()
            .map(|(t, ..)| t.iter().map(String::as_str).collect())
            .collect();
        let phones: Vec<Vec<Vec<Phone>>> = texts
            .iter()
            .map(|t| t.iter().map(|t| lex.phonemes(t)).collect())
            .collect();
        // Insertion 0 stands for the paper's Levenshtein costs.
        let queries: Vec<Query> = lists
            .iter()
            .zip(texts.iter().zip(&phones))
            .map(|((_, insertion, outside, own), (texts, phones))| Query {
                costs: match insertion {
                    0 => Costs::LEVENSHTEIN,
                    i => Costs::quarters(*i, *outside),
                },
                texts,
                phones,
                own_matches: *own,
            })
            .collect();
        PASSES.with(|p| p.set(0));
        let together = d.analyse_lists(&queries);
        proptest::prop_assert_eq!(PASSES.with(|p| p.get()), 1);
        for (q, a) in queries.iter().zip(together) {
            let a = a.expect("a non-empty list has a match");
            let (best, each) = d.analyse_with(&q.costs, q.texts, q.phones).unwrap();
            proptest::prop_assert_eq!(&a.best, &best);
            proptest::prop_assert_eq!(&a.each, &each);
            if q.own_matches {
                // Each hypothesis's own match: its list's search of that hypothesis alone.
                proptest::prop_assert_eq!(a.matches.len(), q.phones.len());
                for (h, m) in a.matches.iter().enumerate() {
                    let (alone, _) = d
                        .analyse_with(&q.costs, &q.texts[h..h + 1], &q.phones[h..h + 1])
                        .unwrap();
                    proptest::prop_assert_eq!(
                        (&m.sentence, m.distance, m.confidence),
                        (&alone.sentence, alone.distance, alone.confidence.value())
                    );
                }
            } else {
                proptest::prop_assert!(a.matches.is_empty());
            }
        }
    }
}

#[test]
fn a_search_mixes_hypotheses_inside_and_beyond_the_graphs_limit() {
    // Under spotting costs the graph takes fewer tokens than under the paper's: the same
    // long hypothesis goes through the graph in one list and pair by pair in the other.
    let (lex, d) = docks();
    let spotting = Costs::quarters(2, 2);
    let long = ["could you go left please "; 4].concat();
    let texts = ["go lift", long.as_str(), "stop"];
    let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
    assert!(phones[1].len() <= d.graph_limit(&Costs::LEVENSHTEIN));
    assert!(phones[1].len() > d.graph_limit(&spotting));
    let query = |costs| Query {
        costs,
        texts: &texts,
        phones: &phones,
        own_matches: false,
    };
    let together = d.analyse_lists(&[query(Costs::LEVENSHTEIN), query(spotting)]);
    for (costs, a) in [Costs::LEVENSHTEIN, spotting].iter().zip(together) {
        let a = a.unwrap();
        let slow = spotting_by_pairs(&d, costs, &phones).unwrap();
        assert_eq!(
            (
                (
                    a.best.distance,
                    a.best.confidence,
                    a.best.hypothesis_index,
                    a.best.sentence
                ),
                a.each
            ),
            slow
        );
    }
}
