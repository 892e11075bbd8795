//! Vocabulary hints for the recognisers that take them: the words a trainer is expected to
//! say, sent with every utterance (the OpenAI-compatible transcription API's `prompt`, which
//! primes a Whisper decoder with its text; Google's `speechContexts` phrases, which bias its
//! search towards them). By default the short forms of the seven commands from the lexicon;
//! a user can give other text or none.

use super::lexicon::Lexicon;

/// Which hint the recognisers get.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum HintChoice {
    /// The lexicon's short forms, one phrase a command ("go left, go right, …, abort.").
    #[default]
    Lexicon,
    /// The user's text: the prompt as written, its comma-separated parts the phrases.
    Text(String),
    /// No hint at all: the requests carry neither a prompt nor phrases.
    Off,
}

/// A hint as sent: a prompt for a Whisper-class server and phrases for Google.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VocabularyHint {
    pub prompt: String,
    pub phrases: Vec<String>,
}

impl HintChoice {
    /// The hint for `lexicon`; `None` when it is off (or the text has no words).
    pub fn resolve(&self, lexicon: &Lexicon) -> Option<VocabularyHint> {
        match self {
            HintChoice::Lexicon => {
                let phrases: Vec<String> = lexicon
                    .short_forms()
                    .into_iter()
                    .map(String::from)
                    .collect();
                Some(VocabularyHint {
                    prompt: format!("{}.", phrases.join(", ")),
                    phrases,
                })
            }
            HintChoice::Text(text) => {
                let phrases: Vec<String> = text
                    .split(',')
                    .map(|p| p.split_whitespace().collect::<Vec<_>>().join(" "))
                    .filter(|p| !p.is_empty())
                    .collect();
                (!phrases.is_empty()).then(|| VocabularyHint {
                    prompt: text.trim().to_string(),
                    phrases,
                })
            }
            HintChoice::Off => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_hint_is_the_seven_short_commands_of_the_lexicon() {
        let h = HintChoice::default().resolve(Lexicon::bundled()).unwrap();
        assert_eq!(
            h.phrases,
            ["go left", "go right", "go home", "get", "drop", "clean", "abort"]
        );
        assert_eq!(
            h.prompt,
            "go left, go right, go home, get, drop, clean, abort."
        );
        // Another lexicon, another hint: it is read from the sentences, not written twice.
        let path = std::path::Path::new("t.txt");
        let text = "go_left: left\ngo_right: right\ngo_home: home\nget: take\n\
                    drop: release\nclean: wipe\nabort: halt\n";
        let lex = Lexicon::with_commands(
            crate::speech::lexicon::parse_commands(text, path).unwrap(),
            path,
        );
        let h = HintChoice::Lexicon.resolve(&lex).unwrap();
        assert_eq!(h.prompt, "left, right, home, take, release, wipe, halt.");
    }

    #[test]
    fn a_users_text_is_the_prompt_and_its_parts_the_phrases() {
        let h = HintChoice::Text("  Robot commands: go left,  wipe   the table, ,halt ".into())
            .resolve(Lexicon::bundled())
            .unwrap();
        assert_eq!(
            h.prompt,
            "Robot commands: go left,  wipe   the table, ,halt"
        );
        assert_eq!(
            h.phrases,
            ["Robot commands: go left", "wipe the table", "halt"]
        );
        assert_eq!(
            HintChoice::Text(" , ".into()).resolve(Lexicon::bundled()),
            None
        );
        assert_eq!(HintChoice::Off.resolve(Lexicon::bundled()), None);
    }
}
