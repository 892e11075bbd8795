//! The closed-domain baseline: PocketSphinx restricted to a JSGF grammar generated from the
//! command sentences, so every hypothesis is one of them.

use super::lexicon::Lexicon;
use super::pocketsphinx::{PocketSphinx, Search};
use super::recognizer::{BackendConfig, Hypothesis, Recognizer};
use super::{Audio, SpeechError};

/// A JSGF grammar whose one public rule is any command sentence.
pub fn jsgf(lexicon: &Lexicon) -> String {
    let mut sentences: Vec<&str> = lexicon.commands.iter().map(|c| c.text.as_str()).collect();
    sentences.dedup();
    format!(
        "#JSGF V1.0;\ngrammar commands;\npublic <command> = {};\n",
        sentences.join(" | ")
    )
}

/// The grammar recogniser.
pub struct Grammar {
    decoder: PocketSphinx,
    sentences: Vec<String>,
}

impl Grammar {
    pub fn new(config: &BackendConfig, lexicon: &Lexicon) -> Result<Grammar, SpeechError> {
        let search = Search::Grammar {
            // One grammar per distinct sentence set, so two lexicons never share a search.
            name: format!("commands{:016x}", fnv(&jsgf(lexicon))),
            jsgf: jsgf(lexicon),
        };
        Ok(Grammar {
            decoder: PocketSphinx::with_search(config, search, "grammar")?,
            sentences: lexicon.commands.iter().map(|c| c.text.clone()).collect(),
        })
    }
}

fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf29ce484222325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100000001b3)
    })
}

impl Recognizer for Grammar {
    fn name(&self) -> &'static str {
        "grammar"
    }

    /// Only complete sentences of the grammar: the decoder also reports the best partial
    /// path when no final state was reached, which is not a sentence of the grammar.
    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        let hyps: Vec<Hypothesis> = self
            .decoder
            .recognize(audio)?
            .into_iter()
            .filter(|h| self.sentences.contains(&h.text))
            .collect();
        if hyps.is_empty() {
            return Err(SpeechError::backend(
                "grammar",
                "empty result: no complete command sentence was recognised",
            ));
        }
        Ok(hyps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grammar_lists_every_command_sentence() {
        let lex = Lexicon::bundled();
        let g = jsgf(lex);
        assert!(g.starts_with("#JSGF V1.0;\ngrammar commands;\npublic <command> = "));
        for c in &lex.commands {
            assert!(g.contains(&c.text), "{}", c.text);
        }
        assert_eq!(g.matches(" | ").count(), lex.commands.len() - 1);
    }
}
