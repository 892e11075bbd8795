//! A command heard word for word: a hypothesis that is, after the lexicon's normalisation, one
//! of the command sentences (`lexicon/sentences.txt`, and the phrasings DOCKS does not match,
//! `lexicon/phrasings.txt`) with at most filler words around it (`lexicon/fillers.txt`:
//! "um", "could you", "please", …). The product takes such a command whatever its other
//! evidence says (`evidence::heard_rule`); an unrelated sentence that merely contains a
//! command word is not a sentence, so it is never heard word for word.

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::advice::Label;
use crate::error::InputError;

use super::lexicon::{normalize, CommandSentence, Lexicon};

/// Words that say no: a filler made of one would turn "don't stop" into "stop".
const NEGATIONS: [&str; 9] = [
    "no", "not", "never", "don't", "dont", "can't", "cannot", "won't", "nothing",
];

/// Reads a filler list: one filler a line (one or more words, normalised as hypotheses are),
/// `#` comments and blank lines skipped. A line without words, or one that says no, is an
/// error naming the file and line.
pub fn parse_fillers(text: &str, path: &Path) -> Result<Vec<Vec<String>>, InputError> {
    Ok(numbered_fillers(text, path)?
        .into_iter()
        .map(|(_, words)| words)
        .collect())
}

/// The fillers of `text` with their line numbers (from 1).
fn numbered_fillers(text: &str, path: &Path) -> Result<Vec<(usize, Vec<String>)>, InputError> {
    let mut fillers = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let words = normalize(line);
        if words.is_empty() {
            return Err(InputError::at_line(path, n + 1, "a filler without words"));
        }
        if let Some(w) = words.iter().find(|w| NEGATIONS.contains(&w.as_str())) {
            return Err(InputError::at_line(
                path,
                n + 1,
                format!("{line:?} says no ({w:?}): a filler must not change what a command means"),
            ));
        }
        fillers.push((n + 1, words));
    }
    Ok(fillers)
}

/// Checks a filler list against the sentences: a filler that is itself a command sentence
/// ("stop", "right") would turn a command into another. The error names the filler's line.
pub fn check_fillers(
    text: &str,
    path: &Path,
    sentences: &[&[CommandSentence]],
) -> Result<Vec<Vec<String>>, InputError> {
    let fillers = numbered_fillers(text, path)?;
    for (line, f) in &fillers {
        let joined = f.join(" ");
        if let Some(s) = sentences
            .iter()
            .flat_map(|s| s.iter())
            .find(|s| s.text == joined)
        {
            return Err(InputError::at_line(
                path,
                *line,
                format!(
                    "{joined:?} is a sentence of {}: a filler cannot be a command",
                    s.label
                ),
            ));
        }
    }
    Ok(fillers.into_iter().map(|(_, words)| words).collect())
}

/// What was heard word for word: the sentence and its class.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct HeardSentence {
    pub label: Label,
    pub sentence: String,
}

/// The index the rule looks hypotheses up in: every sentence and phrasing with its class, and
/// the fillers. Built once with the channel.
#[derive(Clone, Debug)]
pub struct Heard {
    sentences: HashMap<String, Label>,
    fillers: Vec<Vec<String>>,
}

impl Heard {
    /// The index of a lexicon: its sentences, then its phrasings (a phrasing that is a
    /// sentence of another class of the lexicon's own sentences is left out: DOCKS's
    /// sentences decide), and its fillers.
    pub fn new(lexicon: &Lexicon) -> Heard {
        let mut sentences =
            HashMap::with_capacity(lexicon.commands.len() + lexicon.phrasings.len());
        for c in lexicon.commands.iter().chain(&lexicon.phrasings) {
            sentences.entry(c.text.clone()).or_insert(c.label);
        }
        Heard {
            sentences,
            fillers: lexicon.fillers.clone(),
        }
    }

    /// The sentence `text` is word for word, with at most fillers before and after it: the
    /// longest such sentence (the fewest words taken for fillers).
    pub fn sentence(&self, text: &str) -> Option<HeardSentence> {
        let words = normalize(text);
        let n = words.len();
        // before[i]: the first i words are all fillers; after[j]: the words from j on are.
        let mut before = vec![false; n + 1];
        let mut after = vec![false; n + 1];
        before[0] = true;
        after[n] = true;
        for i in 1..=n {
            before[i] = self
                .fillers
                .iter()
                .any(|f| f.len() <= i && before[i - f.len()] && words[i - f.len()..i] == f[..]);
        }
        for j in (0..n).rev() {
            after[j] = self
                .fillers
                .iter()
                .any(|f| j + f.len() <= n && after[j + f.len()] && words[j..j + f.len()] == f[..]);
        }
        let mut spans: Vec<(usize, usize)> = (0..n)
            .filter(|&i| before[i])
            .flat_map(|i| (i + 1..=n).filter(|&j| after[j]).map(move |j| (i, j)))
            .collect();
        spans.sort_by_key(|&(i, j)| (std::cmp::Reverse(j - i), i));
        spans.into_iter().find_map(|(i, j)| {
            let sentence = words[i..j].join(" ");
            self.sentences
                .get(&sentence)
                .map(|&label| HeardSentence { label, sentence })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heard(text: &str) -> Option<(Label, String)> {
        Heard::new(Lexicon::bundled())
            .sentence(text)
            .map(|h| (h.label, h.sentence))
    }

    #[test]
    fn a_sentence_with_fillers_around_it_is_heard() {
        assert_eq!(heard("go left"), Some((Label::GO_LEFT, "go left".into())));
        assert_eq!(
            heard("Um, could you go left now, please?"),
            Some((Label::GO_LEFT, "go left now".into()))
        );
        // A phrasing DOCKS does not match: a particle after the verb.
        assert_eq!(
            heard("okay move over to the left"),
            Some((Label::GO_LEFT, "move over to the left".into()))
        );
        assert_eq!(
            heard("so uh drop the sponge"),
            Some((Label::DROP, "drop the sponge".into()))
        );
    }

    #[test]
    fn spotting_a_command_word_is_not_hearing_a_command() {
        for unrelated in [
            "pick up the phone",
            "go get the mail",
            "drop me a line",
            "i will go home later",
            "what is left to do",
            "don't stop",
            "um",
            "",
            "stop by tomorrow",
            "go left the building",
        ] {
            assert_eq!(heard(unrelated), None, "{unrelated}");
        }
        // A filler only counts around the sentence, not inside it.
        assert_eq!(heard("go um left"), None);
    }

    #[test]
    fn the_bundled_fillers_and_phrasings_load() {
        let lex = Lexicon::bundled();
        assert!(lex.fillers.len() >= 20);
        assert!(lex.phrasings.len() > lex.commands.len());
    }

    #[test]
    fn a_bad_filler_names_its_file_and_line() {
        let p = Path::new("fillers.txt");
        let lex = Lexicon::bundled();
        let e = check_fillers("um\n# note\n\nstop\n", p, &[&lex.commands]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "fillers.txt:4: \"stop\" is a sentence of abort: a filler cannot be a command"
        );
        let e = parse_fillers("um\n...\n", p).unwrap_err();
        assert_eq!(e.to_string(), "fillers.txt:2: a filler without words");
        let e = parse_fillers("uh\ndon't\n", p).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.message.contains("says no"), "{e}");
    }
}
