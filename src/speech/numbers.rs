//! Numbers spelled out as words, so a hypothesis such as "go 2 the left" has phonemes.

const ONES: [&str; 20] = [
    "zero",
    "one",
    "two",
    "three",
    "four",
    "five",
    "six",
    "seven",
    "eight",
    "nine",
    "ten",
    "eleven",
    "twelve",
    "thirteen",
    "fourteen",
    "fifteen",
    "sixteen",
    "seventeen",
    "eighteen",
    "nineteen",
];
const TENS: [&str; 10] = [
    "", "", "twenty", "thirty", "forty", "fifty", "sixty", "seventy", "eighty", "ninety",
];

/// A whole number in words: 21 → "twenty one", 1005 → "one thousand five".
pub fn spell_integer(n: u64) -> String {
    let mut words = Vec::new();
    push_integer(n, &mut words);
    words.join(" ")
}

fn push_integer(n: u64, out: &mut Vec<&'static str>) {
    const SCALES: [(u64, &str); 4] = [
        (1_000_000_000_000, "trillion"),
        (1_000_000_000, "billion"),
        (1_000_000, "million"),
        (1_000, "thousand"),
    ];
    if n < 20 {
        out.push(ONES[n as usize]);
        return;
    }
    if n < 100 {
        out.push(TENS[(n / 10) as usize]);
        if n % 10 != 0 {
            out.push(ONES[(n % 10) as usize]);
        }
        return;
    }
    if n < 1000 {
        out.push(ONES[(n / 100) as usize]);
        out.push("hundred");
        if n % 100 != 0 {
            push_integer(n % 100, out);
        }
        return;
    }
    for (scale, name) in SCALES {
        if n >= scale {
            push_integer(n / scale, out);
            out.push(name);
            if n % scale != 0 {
                push_integer(n % scale, out);
            }
            return;
        }
    }
}

/// A token made of digits (optionally with one decimal point, or an ordinal suffix such as
/// "2nd") spelled out in words; `None` if the token is not a number.
pub fn spell_number(token: &str) -> Option<String> {
    let digits_end = token
        .find(|c: char| !c.is_ascii_digit())
        .unwrap_or(token.len());
    if digits_end == 0 {
        return None;
    }
    let (head, rest) = token.split_at(digits_end);
    // Very long digit strings are read digit by digit, like a phone number.
    let whole = match head.parse::<u64>() {
        Ok(n) if head.len() <= 15 => spell_integer(n),
        _ => digit_by_digit(head),
    };
    match rest {
        "" => Some(whole),
        "st" | "nd" | "rd" | "th" => Some(ordinal(&whole)),
        _ => {
            let frac = rest.strip_prefix('.')?;
            if frac.is_empty() || !frac.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            Some(format!("{whole} point {}", digit_by_digit(frac)))
        }
    }
}

fn digit_by_digit(digits: &str) -> String {
    digits
        .bytes()
        .map(|b| ONES[(b - b'0') as usize])
        .collect::<Vec<_>>()
        .join(" ")
}

/// "twenty one" → "twenty first": the last word made ordinal.
fn ordinal(words: &str) -> String {
    let (init, last) = match words.rsplit_once(' ') {
        Some((i, l)) => (format!("{i} "), l),
        None => (String::new(), words),
    };
    let last = match last {
        "one" => "first".to_string(),
        "two" => "second".to_string(),
        "three" => "third".to_string(),
        "five" => "fifth".to_string(),
        "eight" => "eighth".to_string(),
        "nine" => "ninth".to_string(),
        "twelve" => "twelfth".to_string(),
        w if w.ends_with('y') => format!("{}ieth", &w[..w.len() - 1]),
        w => format!("{w}th"),
    };
    format!("{init}{last}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integers_are_spelled_in_words() {
        assert_eq!(spell_integer(0), "zero");
        assert_eq!(spell_integer(13), "thirteen");
        assert_eq!(spell_integer(21), "twenty one");
        assert_eq!(spell_integer(100), "one hundred");
        assert_eq!(spell_integer(1005), "one thousand five");
        assert_eq!(
            spell_integer(2_300_040),
            "two million three hundred thousand forty"
        );
    }

    #[test]
    fn tokens_with_decimals_and_ordinals() {
        assert_eq!(spell_number("3.5").as_deref(), Some("three point five"));
        assert_eq!(spell_number("2nd").as_deref(), Some("second"));
        assert_eq!(spell_number("21st").as_deref(), Some("twenty first"));
        assert_eq!(spell_number("40th").as_deref(), Some("fortieth"));
        assert_eq!(spell_number("left"), None);
        assert_eq!(spell_number("3x"), None);
        assert_eq!(
            spell_number("12345678901234567890")
                .as_deref()
                .map(|s| s.split(' ').count()),
            Some(20)
        );
    }
}
