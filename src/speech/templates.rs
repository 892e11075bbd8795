//! Sentence templates (in the spirit of Rhasspy's `sentences.ini` and Home Assistant's hassil):
//! a trainer writes the ways to say a command once, with alternatives, optional words and
//! named lists, and the file is expanded once at load into the sentences DOCKS matches.
//!
//! ```text
//! {object} = it | that | the (cup | sponge | object)
//! get: [can you] (grab | take | pick up) {object} [please]
//! ```
//!
//! - `(a | b c)`: one of the alternatives; `[a | b]`: one of them or nothing;
//! - `{name}`: a list defined earlier in the file by `{name} = alternatives`;
//! - `label: template`: the sentences of an advice class (`go_left` … `abort`);
//! - `#` starts a comment line. A plain `label: words` line is a template too.

use std::collections::HashMap;
use std::path::Path;

use crate::advice::Label;
use crate::error::InputError;

/// The most sentences one line may expand to: a guard against a template that would make
/// DOCKS slow (every expansion is matched against every hypothesis).
pub const MAX_EXPANSIONS: usize = 2000;
/// The most sentences a whole file may expand to (lists included).
pub const MAX_SENTENCES: usize = 50_000;
/// The most words one expanded sentence may have: DOCKS's table grows with a sentence's phones.
pub const MAX_SENTENCE_WORDS: usize = 40;
/// The deepest brackets may nest in a template (the expander recurses once a level).
pub const MAX_NESTING: usize = 16;

/// One line of a template file, expanded: the advice class and its sentences (word lists).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Expanded {
    pub label: Label,
    pub line: usize,
    pub sentences: Vec<Vec<String>>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Token {
    Word(String),
    List(String),
    Open(char),
    Close(char),
    Bar,
}

fn tokenize(text: &str) -> Result<Vec<Token>, String> {
    let mut tokens = Vec::new();
    let mut chars = text.chars().peekable();
    while let Some(&c) = chars.peek() {
        match c {
            c if c.is_whitespace() => {
                chars.next();
            }
            '(' | '[' => {
                tokens.push(Token::Open(c));
                chars.next();
            }
            ')' | ']' => {
                tokens.push(Token::Close(c));
                chars.next();
            }
            '|' => {
                tokens.push(Token::Bar);
                chars.next();
            }
            '{' => {
                chars.next();
                let name: String = chars.by_ref().take_while(|c| *c != '}').collect();
                let name = name.trim();
                if name.is_empty() || name.contains(char::is_whitespace) {
                    return Err(format!("bad list name {{{name}}}"));
                }
                tokens.push(Token::List(name.to_string()));
            }
            '}' => return Err("`}` without `{`".into()),
            _ => {
                let mut word = String::new();
                while let Some(&c) = chars.peek() {
                    if c.is_whitespace() || "()[]{}|".contains(c) {
                        break;
                    }
                    word.push(c);
                    chars.next();
                }
                tokens.push(Token::Word(word));
            }
        }
    }
    Ok(tokens)
}

/// Expands a token stream (alternatives at the top level) into word sequences.
struct Expander<'a> {
    tokens: &'a [Token],
    pos: usize,
    depth: usize,
    lists: &'a HashMap<String, Vec<Vec<String>>>,
}

impl Expander<'_> {
    fn too_many() -> String {
        format!(
            "expands to more than {MAX_EXPANSIONS} sentences; split it or use fewer optional words"
        )
    }

    /// alternatives := sequence ('|' sequence)*
    fn alternatives(&mut self) -> Result<Vec<Vec<String>>, String> {
        let mut out = self.sequence()?;
        while self.tokens.get(self.pos) == Some(&Token::Bar) {
            self.pos += 1;
            out.extend(self.sequence()?);
            if out.len() > MAX_EXPANSIONS {
                return Err(Self::too_many());
            }
        }
        Ok(out)
    }

    /// sequence := item*, the cartesian product of its items' expansions.
    fn sequence(&mut self) -> Result<Vec<Vec<String>>, String> {
        let mut out: Vec<Vec<String>> = vec![Vec::new()];
        loop {
            let item: Vec<Vec<String>> = match self.tokens.get(self.pos) {
                None | Some(Token::Bar) | Some(Token::Close(_)) => return Ok(out),
                Some(Token::Word(w)) => {
                    self.pos += 1;
                    vec![vec![w.clone()]]
                }
                Some(Token::List(name)) => {
                    self.pos += 1;
                    self.lists
                        .get(name)
                        .ok_or_else(|| {
                            format!(
                                "unknown list {{{name}}} (define it above with `{{{name}}} = …`)"
                            )
                        })?
                        .clone()
                }
                Some(Token::Open(open)) => {
                    let open = *open;
                    self.pos += 1;
                    if self.depth == MAX_NESTING {
                        return Err(format!("brackets nested more than {MAX_NESTING} deep"));
                    }
                    self.depth += 1;
                    let mut inner = self.alternatives()?;
                    self.depth -= 1;
                    let close = if open == '(' { ')' } else { ']' };
                    if self.tokens.get(self.pos) != Some(&Token::Close(close)) {
                        return Err(format!("`{open}` without its `{close}`"));
                    }
                    self.pos += 1;
                    if open == '[' {
                        inner.push(Vec::new());
                    }
                    inner
                }
            };
            if out.len() * item.len() > MAX_EXPANSIONS {
                return Err(Self::too_many());
            }
            let longest = |v: &[Vec<String>]| v.iter().map(Vec::len).max().unwrap_or(0);
            if longest(&out) + longest(&item) > MAX_SENTENCE_WORDS {
                return Err(format!(
                    "a sentence of more than {MAX_SENTENCE_WORDS} words; no command is that long"
                ));
            }
            out = out
                .iter()
                .flat_map(|prefix| {
                    item.iter().map(move |alt| {
                        let mut s = prefix.clone();
                        s.extend(alt.iter().cloned());
                        s
                    })
                })
                .collect();
        }
    }
}

fn expand(
    text: &str,
    lists: &HashMap<String, Vec<Vec<String>>>,
) -> Result<Vec<Vec<String>>, String> {
    let tokens = tokenize(text)?;
    let mut e = Expander {
        tokens: &tokens,
        pos: 0,
        depth: 0,
        lists,
    };
    let out = e.alternatives()?;
    match tokens.get(e.pos) {
        None => Ok(out),
        Some(Token::Close(c)) => Err(format!("`{c}` without its opening bracket")),
        Some(t) => Err(format!("unexpected {t:?}")),
    }
}

/// Parses and expands a template file. Errors name the file and line.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Expanded>, InputError> {
    let mut lists: HashMap<String, Vec<Vec<String>>> = HashMap::new();
    let mut out: Vec<Expanded> = Vec::new();
    let mut total = 0;
    for (n, line) in text.lines().enumerate() {
        let at = |m: String| InputError::at_line(path, n + 1, m);
        if total > MAX_SENTENCES {
            return Err(at(format!(
                "the file expands to more than {MAX_SENTENCES} sentences; split it"
            )));
        }
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if line.starts_with('{') {
            let (name, body) = line
                .split_once('=')
                .ok_or_else(|| at("expected `{name} = alternatives`".into()))?;
            let name = name.trim();
            let name = name
                .strip_prefix('{')
                .and_then(|n| n.strip_suffix('}'))
                .filter(|n| !n.is_empty() && !n.contains(char::is_whitespace))
                .ok_or_else(|| at(format!("bad list name {name:?}; expected `{{name}} = …`")))?;
            let alts = expand(body, &lists).map_err(at)?;
            total += alts.len();
            lists.insert(name.to_string(), alts);
            continue;
        }
        let (label, template) = line.split_once(':').ok_or_else(|| {
            at(
                "expected `label: sentence template`, e.g. `go_left: (go | move) [to the] left`"
                    .into(),
            )
        })?;
        let label: Label = label.trim().parse().map_err(|e| at(format!("{e}")))?;
        if !label.is_advice() {
            return Err(at("`still` is not a spoken command".into()));
        }
        let sentences = expand(template, &lists).map_err(at)?;
        total += sentences.len();
        out.push(Expanded {
            label,
            line: n + 1,
            sentences,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_past_the_limits_are_refused_naming_the_line() {
        let err = |text: &str| parse(text, Path::new("s.txt")).unwrap_err().to_string();
        // Nested some thousands deep: an error, not a stack overflow.
        let deep = format!("get: {}cup{}\n", "(".repeat(5000), ")".repeat(5000));
        assert!(err(&deep).contains("s.txt:1: brackets nested more than 16 deep"));
        // Each line short, each list doubling the last one's sentence length.
        let mut text = String::from("{l0} = a b c d\n");
        for i in 1..40 {
            text.push_str(&format!("{{l{i}}} = {{l{}}} {{l{}}}\n", i - 1, i - 1));
        }
        text.push_str("get: {l39}\n");
        assert!(err(&text).contains("more than 40 words"), "{}", err(&text));
        // Many lines, each within the per-line cap.
        let many = "get: (a | b | c | d | e | f | g | h | i | j) (a | b | c | d | e | f | g | h | i | j) (k | l | m | n | o | p | q | r | s | t)\n".repeat(60);
        assert!(
            err(&many).contains("more than 50000 sentences"),
            "{}",
            err(&many)
        );
        // The bundled templates stay well inside.
        let bundled = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("lexicon/sentences.txt"),
        )
        .unwrap();
        assert!(parse(&bundled, Path::new("sentences.txt")).is_ok());
    }

    fn sentences(template: &str) -> Vec<String> {
        let text = format!("{{object}} = it | the (cup | sponge)\nget: {template}\n");
        parse(&text, Path::new("s.txt")).unwrap()[0]
            .sentences
            .iter()
            .map(|s| s.join(" "))
            .collect()
    }

    #[test]
    fn alternatives_optional_words_and_lists_expand() {
        assert_eq!(sentences("get"), ["get"]);
        assert_eq!(sentences("(grab | pick up) it"), ["grab it", "pick up it"]);
        assert_eq!(sentences("take it [please]"), ["take it please", "take it"]);
        assert_eq!(
            sentences("take {object}"),
            ["take it", "take the cup", "take the sponge"]
        );
        assert_eq!(
            sentences("[can you] (get | take [up]) it"),
            [
                "can you get it",
                "can you take up it",
                "can you take it",
                "get it",
                "take up it",
                "take it"
            ]
        );
        assert_eq!(sentences("get | fetch it"), ["get", "fetch it"]);
    }

    #[test]
    fn malformed_templates_name_the_line_and_the_fault() {
        let p = Path::new("s.txt");
        let err = |t: &str| parse(t, p).unwrap_err().to_string();
        assert_eq!(
            err("get: (grab | take it\n"),
            "s.txt:1: `(` without its `)`"
        );
        assert_eq!(
            err("\nget: grab ] it\n"),
            "s.txt:2: `]` without its opening bracket"
        );
        assert!(err("get: take {thing}\n").contains("unknown list {thing}"));
        assert!(err("{x} cup\n").contains("expected `{name} = alternatives`"));
        assert!(err("jump: jump\n").starts_with("s.txt:1:"));
        assert!(err("still: wait\n").contains("not a spoken command"));
        assert!(err("grab it\n").contains("expected `label: sentence template`"));
        let huge = "get: [a] [b] [c] [d] [e] [f] [g] [h] [i] [j] [k] [l]\n";
        assert!(
            err(huge).contains("more than 2000 sentences"),
            "{}",
            err(huge)
        );
    }
}
