//! Small text helpers shared by the parsers: edit distance, nearest-name suggestions and
//! numbers in messages.

/// Levenshtein distance between two strings, counted in characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The candidate closest to `word`, if it is within `max(slack, len/3)` edits; of equally
/// close candidates the one sharing the longest prefix with `word`.
pub fn nearest<'a, I>(word: &str, candidates: I, slack: usize) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let limit = slack.max(word.chars().count() / 3);
    let w = word.to_lowercase();
    candidates
        .into_iter()
        .map(|c| {
            let lc = c.to_lowercase();
            let prefix = w
                .chars()
                .zip(lc.chars())
                .take_while(|(a, b)| a == b)
                .count();
            (edit_distance(&w, &lc), usize::MAX - prefix, c)
        })
        .filter(|(d, _, _)| *d <= limit)
        .min_by_key(|(d, p, _)| (*d, *p))
        .map(|(_, _, c)| c)
}

/// A number for a message as a user would write it: plain where that is short (1e-4 ≤ |x| <
/// 1e7, and 0), else in exponent form (`1e30`, not its 31 digits).
pub fn number(x: f64) -> String {
    if x == 0.0 || (1e-4..1e7).contains(&x.abs()) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("mass", "mass"), 0);
    }

    #[test]
    fn suggestions() {
        let keys = ["mass", "length", "rotating_mass_factor"];
        assert_eq!(nearest("mas", keys, 2), Some("mass"));
        assert_eq!(nearest("lenght", keys, 2), Some("length"));
        assert_eq!(nearest("zzzzzz", keys, 2), None);
        // Ties go to the longer common prefix.
        assert_eq!(nearest("v_kmh", ["x_m", "v_mps"], 3), Some("v_mps"));
    }

    #[test]
    fn numbers_are_plain_where_short_and_in_exponent_form_else() {
        assert_eq!(number(10.0), "10");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-2.5e-3), "-0.0025");
        assert_eq!(number(1e6), "1000000");
        assert_eq!(number(1e30), "1e30");
        assert_eq!(number(1.5e-9), "1.5e-9");
        assert_eq!(number(f64::INFINITY), "inf");
    }
}
