//! Words as dictionaries and recognisers compare them.

/// A word as a pronouncing dictionary spells it: lower case, letters, digits, apostrophes and
/// hyphens kept (an apostrophe or hyphen at either end dropped).
pub fn normalize(word: &str) -> String {
    word.chars()
        .filter(|c| c.is_alphanumeric() || *c == '\'' || *c == '-')
        .flat_map(char::to_lowercase)
        .collect::<String>()
        .trim_matches(|c| c == '\'' || c == '-')
        .to_string()
}

#[cfg(test)]
mod tests {
    #[test]
    fn punctuation_and_case_go() {
        assert_eq!(super::normalize("Hello,"), "hello");
        assert_eq!(super::normalize("'Tis"), "tis");
        assert_eq!(super::normalize("don't"), "don't");
        assert_eq!(super::normalize("—"), "");
    }
}
