//! Secrets: room tokens and upload keys, 128 bits from the operating system's CSPRNG, written
//! as 32 hex digits, compared in constant time.

use subtle::ConstantTimeEq;

/// A secret of 16 random bytes.
#[derive(Clone, PartialEq, Eq)]
pub struct Secret([u8; 16]);

impl std::fmt::Debug for Secret {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Secret(…)")
    }
}

impl Secret {
    /// A fresh secret from the operating system's random source.
    pub fn random() -> Result<Secret, getrandom::Error> {
        let mut b = [0u8; 16];
        getrandom::fill(&mut b)?;
        Ok(Secret(b))
    }

    /// The secret as 32 lowercase hex digits.
    pub fn hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Whether `text` is this secret written in hex (either case). The comparison of the bytes
    /// takes the same time wherever they differ; a text of the wrong length or with a non-hex
    /// digit is refused before it (the length and the alphabet are not secret).
    pub fn matches(&self, text: &str) -> bool {
        let Some(given) = parse_hex(text) else {
            return false;
        };
        bool::from(self.0.ct_eq(&given))
    }
}

fn parse_hex(text: &str) -> Option<[u8; 16]> {
    let t = text.as_bytes();
    if t.len() != 32 {
        return None;
    }
    let digit = |c: u8| -> Option<u8> {
        match c {
            b'0'..=b'9' => Some(c - b'0'),
            b'a'..=b'f' => Some(c - b'a' + 10),
            b'A'..=b'F' => Some(c - b'A' + 10),
            _ => None,
        }
    };
    let mut out = [0u8; 16];
    for (i, pair) in t.chunks_exact(2).enumerate() {
        out[i] = (digit(pair[0])? << 4) | digit(pair[1])?;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_secret_matches_itself_only() {
        let a = Secret::random().expect("random");
        let b = Secret::random().expect("random");
        assert_ne!(a, b, "two draws of 128 bits agree");
        assert!(a.matches(&a.hex()));
        assert!(a.matches(&a.hex().to_uppercase()));
        assert!(!a.matches(&b.hex()));
        assert!(!a.matches(&a.hex()[..31]));
        assert!(!a.matches(""));
        let mut wrong = a.hex();
        wrong.replace_range(31.., "g");
        assert!(!a.matches(&wrong));
        assert_eq!(a.hex().len(), 32);
        assert!(!format!("{a:?}").contains(&a.hex()));
    }
}
