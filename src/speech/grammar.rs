//! The closed-domain baseline: PocketSphinx restricted to a JSGF grammar generated from the
//! command sentences, so every hypothesis is one of them.

use super::lexicon::Lexicon;
use super::pocketsphinx::{PocketSphinx, PocketSphinxModel, Search};
use super::recognizer::{Hypothesis, Recognizer};
use super::{Audio, SpeechError};

/// A JSGF grammar whose one public rule is any command sentence. The expanded templates are
/// written as a word tree (shared beginnings once), so the grammar stays small enough for
/// the decoder to compile quickly.
pub fn jsgf(lexicon: &Lexicon) -> String {
    let mut tree = Node::default();
    for c in &lexicon.commands {
        c.text.split(' ').fold(&mut tree, |n, w| n.child(w)).end = true;
    }
    format!(
        "#JSGF V1.0;\ngrammar commands;\npublic <command> = {};\n",
        tree.alternatives()
    )
}

/// A word tree of the sentences: children in first-seen order, `end` where a sentence stops.
#[derive(Default)]
struct Node {
    children: Vec<(String, Node)>,
    end: bool,
}

impl Node {
    fn child(&mut self, word: &str) -> &mut Node {
        let i = match self.children.iter().position(|(w, _)| w == word) {
            Some(i) => i,
            None => {
                self.children.push((word.to_string(), Node::default()));
                self.children.len() - 1
            }
        };
        &mut self.children[i].1
    }

    /// The sentences below this node as one JSGF expansion.
    fn alternatives(&self) -> String {
        let alts: Vec<String> = self
            .children
            .iter()
            .map(|(w, n)| match n.children.len() {
                0 => w.clone(),
                _ if n.end => format!("{w} [{}]", n.alternatives()),
                _ => format!("{w} {}", n.group()),
            })
            .collect();
        alts.join(" | ")
    }

    fn group(&self) -> String {
        match self.children.len() {
            1 => self.alternatives(),
            _ => format!("({})", self.alternatives()),
        }
    }
}

/// The grammar recogniser.
pub struct Grammar {
    decoder: PocketSphinx,
    sentences: Vec<String>,
}

/// The decoder's search for the grammar of the lexicon's sentences.
pub fn search(lexicon: &Lexicon) -> Search {
    named(jsgf(lexicon))
}

fn named(jsgf: String) -> Search {
    Search::Grammar {
        // One grammar per distinct sentence set, so two lexicons never share a search.
        name: format!("commands{:016x}", fnv(&jsgf)),
        jsgf,
    }
}

impl Grammar {
    pub fn new(model: &PocketSphinxModel, lexicon: &Lexicon) -> Result<Grammar, SpeechError> {
        Ok(Grammar {
            decoder: PocketSphinx::with_search(model, search(lexicon), "grammar")?,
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
    fn the_grammar_is_the_sentences_as_a_word_tree() {
        let p = std::path::Path::new("t.txt");
        let text = "go_left: go left | go to the left\ngo_right: go right\ngo_home: go\n\
                    get: get [it]\ndrop: drop\nclean: clean\nabort: abort\n";
        let lex =
            Lexicon::with_commands(crate::speech::lexicon::parse_commands(text, p).unwrap(), p);
        assert_eq!(
            jsgf(&lex),
            "#JSGF V1.0;\ngrammar commands;\npublic <command> = \
             go [left | to the left | right] | get [it] | drop | clean | abort;\n"
        );
        let g = jsgf(Lexicon::bundled());
        assert!(g.len() < 25_000, "{} bytes", g.len());
    }
}
