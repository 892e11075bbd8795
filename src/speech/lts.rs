//! Letter-to-sound rules for words the pronunciation dictionary lacks.
//!
//! A rule set in the style of the public-domain NRL rules (Elovitz, Johnson, McHugh, Shore:
//! "Automatic translation of English text to phonetics by means of letter-to-sound rules",
//! NRL Report 7948, 1976), written here with ARPAbet phonemes (the CMU dictionary's phone
//! set) and trimmed to the common cases. Each rule is `left [match] right = phonemes`; the
//! first rule of a letter whose match and contexts fit wins, and the match is consumed.
//!
//! Context symbols: ` ` word boundary, `#` one or more vowels, `:` zero or more consonants,
//! `^` one consonant, `.` one voiced consonant, `+` a front vowel (E, I, Y), `&` a sibilant,
//! `@` a consonant after which long U is "oo" (T S R D L Z N J TH CH SH), `%` a suffix
//! (ER E ES ED ING ELY).

/// (left context, match, right context, phonemes separated by spaces).
type Rule = (&'static str, &'static str, &'static str, &'static str);

#[rustfmt::skip]
const RULES: &[Rule] = &[
    // A
    ("", "A", " ", "AH"), (" ", "ARE", " ", "AA R"), (" ", "AR", "O", "ER"), ("", "AR", "#", "EH R"),
    ("^", "AS", "#", "EY S"), ("", "A", "WA", "AH"), ("", "AW", "", "AO"), (" :", "ANY", "", "EH N IY"),
    ("", "A", "^+#", "EY"), ("#:", "ALLY", "", "AH L IY"), (" ", "AL", "#", "AH L"),
    ("", "AGAIN", "", "AH G EH N"), ("#:", "AG", "E", "IH JH"), ("", "A", "^+:#", "AE"),
    (" :", "A", "^+ ", "EY"), ("", "A", "^%", "EY"), (" ", "ARR", "", "AH R"), ("", "ARR", "", "AE R"),
    (" :", "AR", " ", "AA R"), ("", "AR", " ", "ER"), ("", "AR", "", "AA R"), ("", "AIR", "", "EH R"),
    ("", "AI", "", "EY"), ("", "AY", "", "EY"), ("", "AU", "", "AO"), ("#:", "AL", " ", "AH L"),
    ("#:", "ALS", " ", "AH L Z"), ("", "ALK", "", "AO K"), ("", "AL", "^", "AO L"),
    (" :", "ABLE", "", "EY B AH L"), ("", "ABLE", "", "AH B AH L"), ("", "ANG", "+", "EY N JH"),
    ("", "A", "", "AE"),
    // B
    (" ", "BE", "^#", "B IH"), ("", "BEING", "", "B IY IH NG"), (" ", "BOTH", " ", "B OW TH"),
    (" ", "BUS", "#", "B IH Z"), ("", "BUIL", "", "B IH L"), ("", "BB", "", "B"), ("", "B", "", "B"),
    // C
    (" ", "CH", "^", "K"), ("^E", "CH", "", "K"), ("", "CH", "", "CH"), (" S", "CI", "#", "S AY"),
    ("", "CI", "A", "SH"), ("", "CI", "O", "SH"), ("", "CI", "EN", "SH"), ("", "C", "+", "S"),
    ("", "CK", "", "K"), ("", "COM", "%", "K AH M"), ("", "CC", "+", "K S"), ("", "C", "", "K"),
    // D
    ("#:", "DED", " ", "D IH D"), (".E", "D", " ", "D"), ("#:^E", "D", " ", "T"),
    (" ", "DE", "^#", "D IH"), (" ", "DO", " ", "D UW"), (" ", "DOES", "", "D AH Z"),
    (" ", "DOING", "", "D UW IH NG"), (" ", "DOW", "", "D AW"), ("", "DU", "A", "JH UW"),
    ("", "DD", "", "D"), ("", "D", "", "D"),
    // E
    ("#:", "E", " ", ""), ("'^:", "E", " ", ""), (" :", "E", " ", "IY"), ("#", "ED", " ", "D"),
    ("#:", "E", "D ", ""), ("", "EV", "ER", "EH V"), ("", "E", "^%", "IY"), ("", "ERI", "#", "IY R IY"),
    ("", "ERI", "", "EH R IH"), ("#:", "ER", "#", "ER"), ("", "ER", "#", "EH R"), ("", "ER", "", "ER"),
    (" ", "EVEN", "", "IY V EH N"), ("#:", "E", "W", ""), ("@", "EW", "", "UW"), ("", "EW", "", "Y UW"),
    ("", "E", "O", "IY"), ("#:&", "ES", " ", "IH Z"), ("#:", "E", "S ", ""), ("#:", "ELY", " ", "L IY"),
    ("#:", "EMENT", "", "M EH N T"), ("", "EFUL", "", "F UH L"), ("", "EE", "", "IY"),
    ("", "EARN", "", "ER N"), (" ", "EAR", "^", "ER"), ("", "EAD", "", "EH D"), ("#:", "EA", " ", "IY AH"),
    ("", "EA", "SU", "EH"), ("", "EA", "", "IY"), ("", "EIGH", "", "EY"), ("", "EI", "", "IY"),
    (" ", "EYE", "", "AY"), ("", "EY", "", "IY"), ("", "EU", "", "Y UW"), ("", "E", "", "EH"),
    // F
    ("", "FUL", "", "F UH L"), ("", "FF", "", "F"), ("", "F", "", "F"),
    // G
    ("", "GIV", "", "G IH V"), (" ", "G", "I^", "G"), ("", "GE", "T", "G EH"), ("SU", "GGES", "", "G JH EH S"),
    ("", "GG", "", "G"), (" B#", "G", "", "G"), ("", "G", "+", "JH"), ("", "GREAT", "", "G R EY T"),
    ("#", "GH", "", ""), ("", "G", "", "G"),
    // H
    (" ", "HAV", "", "HH AE V"), (" ", "HERE", "", "HH IY R"), (" ", "HOUR", "", "AW ER"),
    ("", "HOW", "", "HH AW"), ("", "H", "#", "HH"), ("", "H", "", ""),
    // I
    (" ", "IN", "", "IH N"), (" ", "I", " ", "AY"), ("", "IN", "D", "AY N"), ("", "IER", "", "IY ER"),
    ("#:R", "IED", "", "IY D"), ("", "IED", " ", "AY D"), ("", "IEN", "", "IY EH N"), ("", "IE", "T", "AY EH"),
    (" :", "I", "%", "AY"), ("", "I", "%", "IY"), ("", "IE", "", "IY"), ("", "I", "^+:#", "IH"),
    ("", "IR", "#", "AY R"), ("", "IZ", "%", "AY Z"), ("", "IS", "%", "AY Z"), ("", "I", "D%", "AY"),
    ("+^", "I", "^+", "IH"), ("", "I", "T%", "AY"), ("#:^", "I", "^+", "IH"), ("", "I", "^+", "AY"),
    ("", "IR", "", "ER"), ("", "IGH", "", "AY"), ("", "ILD", "", "AY L D"), ("", "IGN", " ", "AY N"),
    ("", "IGN", "^", "AY N"), ("", "IGN", "%", "AY N"), ("", "IQUE", "", "IY K"), ("", "I", "", "IH"),
    // J, K
    ("", "J", "", "JH"), (" ", "K", "N", ""), ("", "K", "", "K"),
    // L
    ("", "LO", "C#", "L OW"), ("L", "L", "", ""), ("#:^", "L", "%", "AH L"), ("", "LEAD", "", "L IY D"),
    ("", "L", "", "L"),
    // M
    ("", "MOV", "", "M UW V"), ("", "MM", "", "M"), ("", "M", "", "M"),
    // N
    ("E", "NG", "+", "N JH"), ("", "NG", "R", "NG G"), ("", "NG", "#", "NG G"), ("", "NGL", "%", "NG G AH L"),
    ("", "NG", "", "NG"), ("", "NK", "", "NG K"), (" ", "NOW", " ", "N AW"), ("", "NN", "", "N"),
    ("", "N", "", "N"),
    // O
    ("", "OF", " ", "AH V"), ("", "OROUGH", "", "ER OW"), ("#:", "OR", " ", "ER"), ("#:", "ORS", " ", "ER Z"),
    ("", "OR", "", "AO R"), (" ", "ONE", "", "W AH N"), ("", "OW", "", "OW"), (" ", "OVER", "", "OW V ER"),
    ("", "OV", "", "AH V"), ("", "O", "^%", "OW"), ("", "O", "^EN", "OW"), ("", "O", "^I#", "OW"),
    ("", "OL", "D", "OW L"), ("", "OUGHT", "", "AO T"), ("", "OUGH", "", "AH F"), (" ", "OU", "", "AW"),
    ("H", "OU", "S#", "AW"), ("", "OUS", "", "AH S"), ("", "OUR", "", "AO R"), ("", "OULD", "", "UH D"),
    ("^", "OU", "^L", "AH"), ("", "OUP", "", "UW P"), ("", "OU", "", "AW"), ("", "OY", "", "OY"),
    ("", "OING", "", "OW IH NG"), ("", "OI", "", "OY"), ("", "OOR", "", "AO R"), ("", "OOK", "", "UH K"),
    ("", "OOD", "", "UH D"), ("", "OO", "", "UW"), ("", "O", "E", "OW"), ("", "O", " ", "OW"),
    ("", "OA", "", "OW"), (" ", "ONLY", "", "OW N L IY"), (" ", "ONCE", "", "W AH N S"),
    ("", "ON'T", "", "OW N T"), ("C", "O", "N", "AA"), ("", "O", "NG", "AO"), (" :^", "O", "N", "AH"),
    ("I", "ON", "", "AH N"), ("#:", "ON", " ", "AH N"), ("#^", "ON", "", "AH N"), ("", "O", "ST ", "OW"),
    ("", "OF", "^", "AO F"), ("", "OTHER", "", "AH DH ER"), ("", "OSS", " ", "AO S"),
    ("#:^", "OM", "", "AH M"), ("", "O", "", "AA"),
    // P, Q, R
    ("", "PH", "", "F"), ("", "PEOP", "", "P IY P"), ("", "POW", "", "P AW"), ("", "PUT", " ", "P UH T"),
    ("", "PP", "", "P"), ("", "P", "", "P"), ("", "QUAR", "", "K W AO R"), ("", "QU", "", "K W"),
    ("", "Q", "", "K"), (" ", "RE", "^#", "R IY"), ("", "RR", "", "R"), ("", "R", "", "R"),
    // S
    ("", "SH", "", "SH"), ("#", "SION", "", "ZH AH N"), ("", "SOME", "", "S AH M"), ("#", "SUR", "#", "ZH ER"),
    ("", "SUR", "#", "SH ER"), ("#", "SU", "#", "ZH UW"), ("#", "SSU", "#", "SH UW"), ("#", "SED", " ", "Z D"),
    ("#", "S", "#", "Z"), ("", "SAID", "", "S EH D"), ("^", "SION", "", "SH AH N"), ("", "S", "S", ""),
    (".", "S", " ", "Z"), ("#:.E", "S", " ", "Z"), ("#:^##", "S", " ", "Z"), ("#:^#", "S", " ", "S"),
    ("U", "S", " ", "S"), (" :#", "S", " ", "Z"), (" ", "SCH", "", "S K"), ("", "S", "C+", ""),
    ("#", "SM", "", "Z M"), ("#", "SN", "'", "Z AH N"), ("", "S", "", "S"),
    // T
    (" ", "THE", " ", "DH AH"), ("", "TO", " ", "T UW"), ("", "THAT", " ", "DH AE T"),
    (" ", "THIS", " ", "DH IH S"), (" ", "THEY", "", "DH EY"), (" ", "THERE", "", "DH EH R"),
    ("", "THER", "", "DH ER"), ("", "THEIR", "", "DH EH R"), (" ", "THAN", " ", "DH AE N"),
    (" ", "THEM", " ", "DH EH M"), ("", "THESE", " ", "DH IY Z"), (" ", "THEN", "", "DH EH N"),
    ("", "THROUGH", "", "TH R UW"), ("", "THOSE", "", "DH OW Z"), ("", "THOUGH", " ", "DH OW"),
    (" ", "THUS", "", "DH AH S"), ("", "TH", "", "TH"), ("#:", "TED", " ", "T IH D"), ("S", "TI", "#N", "CH"),
    ("", "TI", "O", "SH"), ("", "TI", "A", "SH"), ("", "TIEN", "", "SH AH N"), ("", "TUR", "#", "CH ER"),
    ("", "TU", "A", "CH UW"), (" ", "TWO", "", "T UW"), ("", "TT", "", "T"), ("", "T", "", "T"),
    // U
    (" ", "UN", "I", "Y UW N"), (" ", "UN", "", "AH N"), (" ", "UPON", "", "AH P AO N"), ("@", "UR", "#", "UH R"),
    ("", "UR", "#", "Y UH R"), ("", "UR", "", "ER"), ("", "U", "^ ", "AH"), ("", "U", "^^", "AH"),
    ("", "UY", "", "AY"), (" G", "U", "#", ""), ("G", "U", "%", ""), ("G", "U", "#", "W"),
    ("#N", "U", "", "Y UW"), ("@", "U", "", "UW"), ("", "U", "", "Y UW"),
    // V, W, X
    ("", "VIEW", "", "V Y UW"), ("", "V", "", "V"), (" ", "WERE", "", "W ER"), ("", "WA", "S", "W AA"),
    ("", "WA", "T", "W AA"), ("", "WHERE", "", "W EH R"), ("", "WHAT", "", "W AH T"),
    ("", "WHOL", "", "HH OW L"), ("", "WHO", "", "HH UW"), ("", "WH", "", "W"), ("", "WAR", "", "W AO R"),
    ("", "WOR", "^", "W ER"), ("", "WR", "", "R"), ("", "W", "", "W"), ("", "X", "", "K S"),
    // Y, Z
    ("", "YOUNG", "", "Y AH NG"), (" ", "YOU", "", "Y UW"), (" ", "YES", "", "Y EH S"), (" ", "Y", "", "Y"),
    ("#:^", "Y", " ", "IY"), ("#:^", "Y", "I", "IY"), (" :", "Y", " ", "AY"), (" :", "Y", "#", "AY"),
    (" :", "Y", "^+:#", "IH"), (" :", "Y", "^#", "AY"), ("", "Y", "", "IH"), ("", "ZZ", "", "Z"),
    ("", "Z", "", "Z"),
];

fn is_vowel(c: u8) -> bool {
    matches!(c, b'A' | b'E' | b'I' | b'O' | b'U' | b'Y')
}

fn is_consonant(c: u8) -> bool {
    c.is_ascii_uppercase() && !is_vowel(c)
}

fn is_voiced(c: u8) -> bool {
    matches!(
        c,
        b'B' | b'D' | b'V' | b'G' | b'J' | b'L' | b'M' | b'N' | b'R' | b'W' | b'Z'
    )
}

/// Does the left context `pat` end just before position `end` of `w`? Read right to left.
fn left_matches(pat: &[u8], w: &[u8], end: usize) -> bool {
    let mut j = end as isize - 1;
    let at = |j: isize| if j >= 0 { w[j as usize] } else { b' ' };
    for &p in pat.iter().rev() {
        match p {
            b'#' => {
                if !is_vowel(at(j)) {
                    return false;
                }
                while is_vowel(at(j)) {
                    j -= 1;
                }
            }
            b':' => {
                while is_consonant(at(j)) {
                    j -= 1;
                }
            }
            b'^' | b'.' | b'+' | b'&' | b'@' => {
                let c = at(j);
                let ok = match p {
                    b'^' => is_consonant(c),
                    b'.' => is_voiced(c),
                    b'+' => matches!(c, b'E' | b'I' | b'Y'),
                    b'&' => matches!(c, b'S' | b'C' | b'G' | b'Z' | b'X' | b'J'),
                    _ => matches!(c, b'T' | b'S' | b'R' | b'D' | b'L' | b'Z' | b'N' | b'J'),
                };
                if !ok {
                    return false;
                }
                j -= 1;
            }
            b' ' => {
                if at(j).is_ascii_uppercase() {
                    return false;
                }
                j -= 1;
            }
            c => {
                if at(j) != c {
                    return false;
                }
                j -= 1;
            }
        }
    }
    true
}

/// Does the right context `pat` start at position `start` of `w`? Read left to right.
fn right_matches(pat: &[u8], w: &[u8], start: usize) -> bool {
    let mut j = start;
    let at = |j: usize| w.get(j).copied().unwrap_or(b' ');
    for &p in pat {
        match p {
            b'#' => {
                if !is_vowel(at(j)) {
                    return false;
                }
                while is_vowel(at(j)) {
                    j += 1;
                }
            }
            b':' => {
                while is_consonant(at(j)) {
                    j += 1;
                }
            }
            b'%' => {
                let rest = &w[j.min(w.len())..];
                let suffix = [&b"ING"[..], b"ELY", b"ER", b"ES", b"ED", b"E"]
                    .into_iter()
                    .find(|s| rest.starts_with(s));
                match suffix {
                    Some(s) => j += s.len(),
                    None => return false,
                }
            }
            b'^' | b'.' | b'+' | b'&' | b'@' => {
                let c = at(j);
                let ok = match p {
                    b'^' => is_consonant(c),
                    b'.' => is_voiced(c),
                    b'+' => matches!(c, b'E' | b'I' | b'Y'),
                    b'&' => matches!(c, b'S' | b'C' | b'G' | b'Z' | b'X' | b'J'),
                    _ => matches!(c, b'T' | b'S' | b'R' | b'D' | b'L' | b'Z' | b'N' | b'J'),
                };
                if !ok {
                    return false;
                }
                j += 1;
            }
            b' ' => {
                if at(j).is_ascii_uppercase() {
                    return false;
                }
                j += 1;
            }
            c => {
                if at(j) != c {
                    return false;
                }
                j += 1;
            }
        }
    }
    true
}

/// ARPAbet phonemes for one word by the rules (letters other than A–Z and `'` are skipped).
/// Every word with at least one letter gets at least one phoneme.
pub fn word_to_phonemes(word: &str) -> Vec<&'static str> {
    let w: Vec<u8> = word
        .bytes()
        .filter(|b| b.is_ascii_alphabetic() || *b == b'\'')
        .map(|b| b.to_ascii_uppercase())
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < w.len() {
        let c = w[i];
        let rule = RULES.iter().find(|(left, m, right, _)| {
            let m = m.as_bytes();
            m[0] == c
                && w[i..].starts_with(m)
                && left_matches(left.as_bytes(), &w, i)
                && right_matches(right.as_bytes(), &w, i + m.len())
        });
        match rule {
            Some((_, m, _, phones)) => {
                out.extend(phones.split_whitespace());
                i += m.len();
            }
            None => i += 1, // an apostrophe, or a letter with no rule left: silent
        }
    }
    if out.is_empty() && w.iter().any(u8::is_ascii_alphabetic) {
        // A word like "e" that the rules make silent still sounds like its letter.
        out.push("AH");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lts(w: &str) -> String {
        word_to_phonemes(w).join(" ")
    }

    #[test]
    fn common_spellings_follow_the_rules() {
        assert_eq!(lts("go"), "G OW");
        assert_eq!(lts("left"), "L EH F T");
        assert_eq!(lts("the"), "DH AH");
        assert_eq!(lts("sheet"), "SH IY T");
        assert_eq!(lts("phone"), "F OW N");
        assert_eq!(lts("cake"), "K EY K");
        assert_eq!(lts("knot"), "N AA T");
    }

    #[test]
    fn invented_words_still_get_phonemes() {
        assert_eq!(lts("blorf"), "B L AO R F");
        assert_eq!(lts("zibbo"), "Z IH B OW");
        assert!(!word_to_phonemes("e").is_empty());
        assert!(word_to_phonemes("'").is_empty());
    }
}
