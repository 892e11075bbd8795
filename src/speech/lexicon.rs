//! The lexicon: command sentences and the pronunciation dictionary, and the phonemic
//! representation DOCKS compares (paper §IV-A).
//!
//! Text becomes phonemes word by word: numbers are spelled out first, a word is looked up in
//! the CMU dictionary and, if missing, given phonemes by the letter-to-sound rules; a
//! word-boundary token separates words, so "go left" and "goal eft" differ.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crate::advice::Label;
use crate::error::InputError;

use super::{heard, lts, numbers, templates};

/// The CMU phone set of the PocketSphinx US-English model (39 phonemes, no stress marks).
pub const PHONES: [&str; 39] = [
    "AA", "AE", "AH", "AO", "AW", "AY", "B", "CH", "D", "DH", "EH", "ER", "EY", "F", "G", "HH",
    "IH", "IY", "JH", "K", "L", "M", "N", "NG", "OW", "OY", "P", "R", "S", "SH", "T", "TH", "UH",
    "UW", "V", "W", "Y", "Z", "ZH",
];

/// One phoneme, or the word boundary: an index into [`PHONES`], or [`Phone::BOUNDARY`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Phone(u8);

impl Phone {
    /// The token between two words.
    pub const BOUNDARY: Phone = Phone(PHONES.len() as u8);

    /// The phone named `s` (ARPAbet, stress digits ignored).
    pub fn parse(s: &str) -> Option<Phone> {
        let s = s.trim_end_matches(|c: char| c.is_ascii_digit());
        PHONES.iter().position(|p| *p == s).map(|i| Phone(i as u8))
    }

    /// How many distinct tokens there are: the phonemes and the boundary.
    pub const COUNT: usize = PHONES.len() + 1;

    pub fn as_str(self) -> &'static str {
        PHONES.get(self.0 as usize).copied().unwrap_or("|")
    }

    /// The token's index, below [`Phone::COUNT`].
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The token of an index below [`Phone::COUNT`] (the boundary for anything above).
    pub fn from_index(i: usize) -> Phone {
        Phone(i.min(PHONES.len()) as u8)
    }
}

/// Writes a phoneme sequence as text: `G OW | L EH F T`.
pub fn phones_to_string(phones: &[Phone]) -> String {
    phones
        .iter()
        .map(|p| p.as_str())
        .collect::<Vec<_>>()
        .join(" ")
}

/// One command sentence: the advice class it expresses and its words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CommandSentence {
    pub label: Label,
    pub text: String,
}

/// The bundled sentence templates (`lexicon/sentences.txt`).
pub const BUNDLED_COMMANDS: &str = include_str!("../../lexicon/sentences.txt");
/// The bundled phrasings a hypothesis may be heard word for word as (`lexicon/phrasings.txt`).
pub const BUNDLED_PHRASINGS: &str = include_str!("../../lexicon/phrasings.txt");
/// The bundled filler words (`lexicon/fillers.txt`).
pub const BUNDLED_FILLERS: &str = include_str!("../../lexicon/fillers.txt");
const BUNDLED_DICT: &str = include_str!("../../lexicon/cmudict-en-us.dict");

/// Reads command sentence templates (see [`super::templates`]; a plain `label: sentence` line
/// is one too) and expands them: every sentence normalized, duplicates removed. Every advice
/// class needs at least one sentence; `still` is not a spoken command; a sentence given to
/// two classes is an error.
pub fn parse_commands(text: &str, path: &Path) -> Result<Vec<CommandSentence>, InputError> {
    let commands = expand_sentences(text, path, &[])?;
    if let Some(l) = Label::ADVICE
        .into_iter()
        .find(|l| !commands.iter().any(|c| c.label == *l))
    {
        return Err(InputError::new(
            path,
            format!("no sentence for the advice class {l}"),
        ));
    }
    Ok(commands)
}

/// Reads phrasings (templates, as [`parse_commands`], that DOCKS does not match): a class may
/// have none; a phrasing that is a sentence of another class in `commands` is an error naming
/// the line.
pub fn parse_phrasings(
    text: &str,
    path: &Path,
    commands: &[CommandSentence],
) -> Result<Vec<CommandSentence>, InputError> {
    expand_sentences(text, path, commands)
}

/// The sentences of a template file, normalized, duplicates removed; a sentence of two
/// classes (in the file, or the file and `known`) is an error naming the line.
fn expand_sentences(
    text: &str,
    path: &Path,
    known: &[CommandSentence],
) -> Result<Vec<CommandSentence>, InputError> {
    let mut commands: Vec<CommandSentence> = Vec::new();
    let mut seen: HashMap<String, (Label, usize)> = HashMap::new();
    let known: HashMap<&str, Label> = known.iter().map(|c| (c.text.as_str(), c.label)).collect();
    for line in templates::parse(text, path)? {
        for words in &line.sentences {
            let text = normalize(&words.join(" ")).join(" ");
            if text.is_empty() {
                return Err(InputError::at_line(path, line.line, "empty sentence"));
            }
            if let Some(l) = known.get(text.as_str()).filter(|l| **l != line.label) {
                return Err(InputError::at_line(
                    path,
                    line.line,
                    format!("{text:?} is a sentence of {l} in the command sentences"),
                ));
            }
            match seen.get(&text) {
                Some((l, _)) if *l == line.label => continue,
                Some((l, n)) => {
                    return Err(InputError::at_line(
                        path,
                        line.line,
                        format!("{text:?} is also a sentence of {l} (line {n})"),
                    ))
                }
                None => {
                    seen.insert(text.clone(), (line.label, line.line));
                }
            }
            commands.push(CommandSentence {
                label: line.label,
                text,
            });
        }
    }
    Ok(commands)
}

/// Reads a pronunciation dictionary in the CMU/Sphinx format: `word PH PH …` a line, variants
/// written `word(2)`; the first pronunciation of each word is kept.
pub fn parse_dictionary(
    text: &str,
    path: &Path,
) -> Result<HashMap<String, Vec<Phone>>, InputError> {
    let mut dict = HashMap::with_capacity(140_000);
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with(";;;") {
            continue;
        }
        let mut parts = line.split_whitespace();
        let word = parts.next().unwrap_or_default();
        if word.ends_with(')') {
            continue; // a pronunciation variant
        }
        let phones = parts
            .map(|p| {
                Phone::parse(p).ok_or_else(|| {
                    InputError::at_line(path, n + 1, format!("unknown phoneme {p:?}"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if phones.is_empty() {
            return Err(InputError::at_line(path, n + 1, "a word without phonemes"));
        }
        dict.entry(word.to_lowercase()).or_insert(phones);
    }
    Ok(dict)
}

/// Lower-case words of a text: punctuation dropped, numbers spelled out, the decoder's filler
/// tokens (`<sil>`, `[noise]`, `++garbage++`) and variant marks (`word(2)`) removed.
pub fn normalize(text: &str) -> Vec<String> {
    let mut words = Vec::new();
    let tokens = text
        .split_whitespace()
        .filter(|t| !(t.starts_with('<') || t.starts_with('[') || t.starts_with("++")))
        .flat_map(|t| t.split(['-', '_', '/']));
    for raw in tokens {
        let raw = match raw.find('(') {
            Some(i) if raw.ends_with(')') => &raw[..i],
            _ => raw,
        };
        let lower = raw.to_lowercase();
        let token: String = lower
            .trim_matches(|c: char| !c.is_alphanumeric())
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == '\'' || *c == '.')
            .collect();
        if token.is_empty() {
            continue;
        }
        match numbers::spell_number(&token) {
            Some(spelled) => words.extend(spelled.split(' ').map(str::to_string)),
            None => words.extend(
                token
                    .split('.')
                    .filter(|w| !w.is_empty())
                    .map(str::to_string),
            ),
        }
    }
    words
}

/// Command sentences and pronunciations: everything DOCKS needs to turn text into phonemes.
#[derive(Clone, Debug)]
pub struct Lexicon {
    pub commands: Vec<CommandSentence>,
    /// More ways to say a command, taken only when heard word for word (`heard.rs`); DOCKS
    /// and the grammar search do not see them.
    pub phrasings: Vec<CommandSentence>,
    /// The words that may stand around a command heard word for word.
    pub fillers: Vec<Vec<String>>,
    dict: &'static HashMap<String, Vec<Phone>>,
    pub source: PathBuf,
}

impl Lexicon {
    /// The bundled lexicon (`lexicon/sentences.txt` expanded, and the CMU dictionary), parsed once per
    /// process.
    pub fn bundled() -> &'static Lexicon {
        static LEXICON: OnceLock<Lexicon> = OnceLock::new();
        LEXICON.get_or_init(|| {
            Lexicon::with_commands(
                bundled_commands().clone(),
                Path::new("lexicon/sentences.txt"),
            )
        })
    }

    /// The bundled dictionary, phrasings and fillers with other command sentences.
    pub fn with_commands(commands: Vec<CommandSentence>, source: &Path) -> Lexicon {
        let (phrasings, fillers) = bundled_heard();
        Lexicon {
            commands,
            phrasings: phrasings.clone(),
            fillers: fillers.clone(),
            dict: bundled_dictionary(),
            source: source.to_path_buf(),
        }
    }

    /// The same lexicon with the fillers of a file (`lexicon/fillers.txt`'s format); a bad
    /// line, or a filler that is a command sentence or phrasing, is an error naming the line.
    pub fn with_fillers_file(mut self, path: &Path) -> Result<Lexicon, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        self.fillers = heard::check_fillers(&text, path, &[&self.commands, &self.phrasings])?;
        Ok(self)
    }

    /// The same lexicon with the phrasings of a file (`lexicon/phrasings.txt`'s format).
    pub fn with_phrasings_file(mut self, path: &Path) -> Result<Lexicon, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        self.phrasings = parse_phrasings(&text, path, &self.commands)?;
        Ok(self)
    }

    /// Command sentences from a file, with the bundled dictionary.
    pub fn from_commands_file(path: &Path) -> Result<Lexicon, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        Ok(Lexicon::with_commands(parse_commands(&text, path)?, path))
    }

    /// The dictionary pronunciation of a (normalized) word, if it has one.
    pub fn lookup(&self, word: &str) -> Option<&[Phone]> {
        self.dict.get(word).map(Vec::as_slice)
    }

    /// Whether the dictionary knows the word.
    pub fn knows(&self, word: &str) -> bool {
        self.dict.contains_key(word)
    }

    /// Phonemes of one normalized word: the dictionary's, else the letter-to-sound rules'.
    pub fn word_phones(&self, word: &str) -> Vec<Phone> {
        match self.lookup(word) {
            Some(p) => p.to_vec(),
            None => lts::word_to_phonemes(word)
                .into_iter()
                .filter_map(Phone::parse)
                .collect(),
        }
    }

    /// Phonemes of a text, with [`Phone::BOUNDARY`] between words.
    pub fn phonemes(&self, text: &str) -> Vec<Phone> {
        let mut out = Vec::new();
        // Plain lower-case words (what the recognisers' lists hold once tidied) are their own
        // normal form: no need to allocate every word anew.
        if text.bytes().all(|b| b.is_ascii_lowercase() || b == b' ') {
            for word in text.split(' ').filter(|w| !w.is_empty()) {
                self.push_word(&mut out, word);
            }
        } else {
            for word in normalize(text) {
                self.push_word(&mut out, &word);
            }
        }
        out
    }

    /// Appends a normalized word's phonemes (after a boundary if `out` has some already); a
    /// word without phonemes adds nothing.
    fn push_word(&self, out: &mut Vec<Phone>, word: &str) {
        let rules;
        let phones = match self.lookup(word) {
            Some(p) => p,
            None => {
                rules = self.word_phones(word);
                &rules[..]
            }
        };
        if phones.is_empty() {
            return;
        }
        if !out.is_empty() {
            out.push(Phone::BOUNDARY);
        }
        out.extend_from_slice(phones);
    }

    /// Each advice class's first sentence, in the order of [`Label::ADVICE`]: the short forms
    /// of the seven commands in the bundled templates ("go left", …, "abort").
    pub fn short_forms(&self) -> Vec<&str> {
        Label::ADVICE
            .iter()
            .filter_map(|l| self.commands.iter().find(|c| c.label == *l))
            .map(|c| c.text.as_str())
            .collect()
    }

    /// Every distinct word of the command sentences, sorted.
    pub fn command_words(&self) -> Vec<String> {
        let mut words: Vec<String> = self
            .commands
            .iter()
            .flat_map(|c| c.text.split(' ').map(str::to_string))
            .collect();
        words.sort();
        words.dedup();
        words
    }
}

/// The bundled command sentences, expanded once per process.
fn bundled_commands() -> &'static Vec<CommandSentence> {
    static COMMANDS: OnceLock<Vec<CommandSentence>> = OnceLock::new();
    COMMANDS.get_or_init(|| {
        parse_commands(BUNDLED_COMMANDS, Path::new("lexicon/sentences.txt"))
            .expect("the bundled command sentences are valid (tested)")
    })
}

/// The bundled phrasings and fillers, parsed once per process.
fn bundled_heard() -> &'static (Vec<CommandSentence>, Vec<Vec<String>>) {
    static HEARD: OnceLock<(Vec<CommandSentence>, Vec<Vec<String>>)> = OnceLock::new();
    HEARD.get_or_init(|| {
        let commands = bundled_commands();
        let phrasings = parse_phrasings(
            BUNDLED_PHRASINGS,
            Path::new("lexicon/phrasings.txt"),
            commands,
        )
        .expect("the bundled phrasings are valid (tested)");
        let fillers = heard::check_fillers(
            BUNDLED_FILLERS,
            Path::new("lexicon/fillers.txt"),
            &[commands, &phrasings],
        )
        .expect("the bundled fillers are valid (tested)");
        (phrasings, fillers)
    })
}

fn bundled_dictionary() -> &'static HashMap<String, Vec<Phone>> {
    static DICT: OnceLock<HashMap<String, Vec<Phone>>> = OnceLock::new();
    DICT.get_or_init(|| {
        parse_dictionary(BUNDLED_DICT, Path::new("lexicon/cmudict-en-us.dict"))
            .expect("the bundled dictionary is valid (tested)")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_commands_cover_every_class_with_four_phrasings() {
        let lex = Lexicon::bundled();
        for l in Label::ADVICE {
            let n = lex.commands.iter().filter(|c| c.label == l).count();
            assert!(n >= 4, "{l} has {n} phrasings");
        }
        // Every command word is in the dictionary, so command phonemes are exact.
        for w in lex.command_words() {
            assert!(lex.knows(&w), "{w} missing from the dictionary");
        }
    }

    #[test]
    fn phonemes_have_word_boundaries() {
        let lex = Lexicon::bundled();
        assert_eq!(
            phones_to_string(&lex.phonemes("Go left!")),
            "G OW | L EH F T"
        );
        assert_eq!(
            phones_to_string(&lex.phonemes("<s> go(2) [noise] left </s>")),
            "G OW | L EH F T"
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]
        #[test]
        fn plain_words_skip_normalizing_without_changing_the_phonemes(
            text in "[a-z ]{0,40}|[a-z' .]{0,20}",
        ) {
            let lex = Lexicon::bundled();
            let slow: Vec<Phone> = {
                let mut out = Vec::new();
                for word in normalize(&text) {
                    let p = lex.word_phones(&word);
                    if p.is_empty() {
                        continue;
                    }
                    if !out.is_empty() {
                        out.push(Phone::BOUNDARY);
                    }
                    out.extend(p);
                }
                out
            };
            proptest::prop_assert_eq!(lex.phonemes(&text), slow);
        }
    }

    #[test]
    fn numbers_are_spelled_before_lookup() {
        let lex = Lexicon::bundled();
        assert_eq!(
            lex.phonemes("go 2 the left"),
            lex.phonemes("go two the left")
        );
        assert_eq!(normalize("turn 90 degrees"), ["turn", "ninety", "degrees"]);
    }

    #[test]
    fn out_of_dictionary_words_get_rule_phonemes() {
        let lex = Lexicon::bundled();
        assert!(!lex.knows("blorfish"));
        let p = lex.phonemes("blorfish left");
        assert_eq!(phones_to_string(&p), "B L AO R F IH SH | L EH F T");
    }

    #[test]
    fn malformed_command_files_name_the_line() {
        let p = Path::new("cmds.txt");
        let e = parse_commands("go_left: go left\nwalk about\n", p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cmds.txt:2: expected `label: sentence template`, e.g. `go_left: (go | move) [to the] left`"
        );
        let e = parse_commands("jump: jump\n", p).unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = parse_commands("go_left: go left\n", p).unwrap_err();
        assert!(e.message.contains("go_right"), "{e}");
        let e = parse_dictionary("go G OW\nleft L EH F XX\n", p).unwrap_err();
        assert_eq!(e.line, Some(2));
    }
}
