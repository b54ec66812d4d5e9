//! What the engine is asked to do: fps, rounding, and which rules run.

use std::fmt;
use std::str::FromStr;

use xsheet_core::{Error, KeyMap};

/// How phone durations become frames (METHOD.md 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rounding {
    /// Frame boundaries are `round(end × fps)` on the running clock: the total is exactly
    /// `round(total × fps)` and sync never drifts. The default.
    #[default]
    Cumulative,
    /// The thesis's own per-phone `max(1, round(duration × fps))`, which drifts (Table 5.1).
    Thesis,
}

impl FromStr for Rounding {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        match s.to_ascii_lowercase().as_str() {
            "cumulative" => Ok(Rounding::Cumulative),
            "thesis" => Ok(Rounding::Thesis),
            _ => Err(Error::Config(format!(
                "unknown rounding '{s}' (known: cumulative, thesis)"
            ))),
        }
    }
}

/// One switchable rule of METHOD.md section 6. Simple blending (6.1) always runs: it is what
/// turns keys into frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rule {
    /// 6.2: a diphthong with frames enough shows both its keys.
    Diphthongs,
    /// 6.4: of two phones on the same key, the first keeps one frame.
    Steal,
    /// 6.5: b, p, m before a vowel hold keyframe 2 for at least 2 frames at 30 fps.
    Accent,
    /// 3 and 6.6: d, l, v take their at-start or elsewhere key. Off, they always take the
    /// at-start key (the table's first).
    Allophones,
    /// 6.3: a pause holds rest and opens toward the next phone only in its last frames.
    Pauses,
    /// 6.3: blinks on pauses, after sentences and while idle, on the eyes layer.
    Blinks,
    /// 7: emotion tags play as an overlay.
    Emotions,
}

impl Rule {
    /// Every rule, in the order `--help` lists them.
    pub const ALL: [Rule; 7] = [
        Rule::Diphthongs,
        Rule::Steal,
        Rule::Accent,
        Rule::Allophones,
        Rule::Pauses,
        Rule::Blinks,
        Rule::Emotions,
    ];

    /// The name `--rules` takes.
    pub fn name(self) -> &'static str {
        match self {
            Rule::Diphthongs => "diphthongs",
            Rule::Steal => "steal",
            Rule::Accent => "accent",
            Rule::Allophones => "allophones",
            Rule::Pauses => "pauses",
            Rule::Blinks => "blinks",
            Rule::Emotions => "emotions",
        }
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// A set of rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rules(u8);

impl Rules {
    /// Every rule.
    pub fn all() -> Rules {
        Rules(Rule::ALL.iter().fold(0, |acc, r| acc | r.bit()))
    }

    /// The thesis's chapter 6: keyframe assignment (with the allophones that Tables 5.1 and 6.1
    /// already show) and simple blending, nothing else.
    pub fn simple() -> Rules {
        Rules(Rule::Allophones.bit())
    }

    /// No optional rule at all: plain table keys and simple blending.
    pub fn none() -> Rules {
        Rules(0)
    }

    /// True when `rule` is on.
    pub fn has(self, rule: Rule) -> bool {
        self.0 & rule.bit() != 0
    }

    /// The set with `rule` switched on or off.
    pub fn with(self, rule: Rule, on: bool) -> Rules {
        if on {
            Rules(self.0 | rule.bit())
        } else {
            Rules(self.0 & !rule.bit())
        }
    }
}

impl Default for Rules {
    fn default() -> Self {
        Rules::all()
    }
}

impl FromStr for Rules {
    type Err = Error;

    /// `all`, `simple`, `none`, or a comma list of those and rule names, each optionally
    /// prefixed with `-` to switch it off: `all,-steal`, `simple,diphthongs`.
    fn from_str(s: &str) -> Result<Self, Error> {
        let mut set = Rules::none();
        for (i, item) in s.split(',').map(str::trim).enumerate() {
            let (off, name) = match item.strip_prefix('-') {
                Some(rest) => (true, rest),
                None => (false, item),
            };
            match name {
                "all" if !off => set = Rules::all(),
                "simple" if !off => set = Rules::simple(),
                "none" if !off => set = Rules::none(),
                "" if i == 0 && s.trim().is_empty() => {}
                _ => {
                    let rule = Rule::ALL
                        .into_iter()
                        .find(|r| r.name() == name)
                        .ok_or_else(|| {
                            Error::Config(format!(
                                "unknown rule '{name}' (known: all, simple, none, {})",
                                Rule::ALL.map(Rule::name).join(", ")
                            ))
                        })?;
                    set = set.with(rule, !off);
                }
            }
        }
        Ok(set)
    }
}

impl fmt::Display for Rules {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = Rule::ALL
            .into_iter()
            .filter(|r| self.has(*r))
            .map(Rule::name)
            .collect();
        if names.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&names.join(","))
        }
    }
}

/// Everything the engine needs to know besides the cuts.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Frames per second, 1 to 1000.
    pub fps: f64,
    /// Frame rounding.
    pub rounding: Rounding,
    /// Which rules run.
    pub rules: Rules,
    /// Phone→keyframe table (the avatar's; the thesis's by default).
    pub keymap: KeyMap,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            fps: 30.0,
            rounding: Rounding::Cumulative,
            rules: Rules::all(),
            keymap: KeyMap::default(),
        }
    }
}

impl Config {
    /// The default configuration at another fps.
    pub fn at_fps(fps: f64) -> Self {
        Config {
            fps,
            ..Config::default()
        }
    }

    /// The same settings with another phone→keyframe table: an avatar's
    /// (`config.with_keymap(avatar.keymap().clone())`).
    pub fn with_keymap(self, keymap: KeyMap) -> Self {
        Config { keymap, ..self }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), Error> {
        if !(1.0..=1000.0).contains(&self.fps) {
            return Err(Error::Config(format!(
                "fps must be between 1 and 1000, not {}",
                self.fps
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_lists_parse() {
        assert_eq!("all".parse::<Rules>().ok(), Some(Rules::all()));
        assert_eq!("simple".parse::<Rules>().ok(), Some(Rules::simple()));
        let r: Rules = "all,-steal".parse().expect("parses");
        assert!(!r.has(Rule::Steal) && r.has(Rule::Accent));
        let r: Rules = "simple,diphthongs".parse().expect("parses");
        assert!(r.has(Rule::Diphthongs) && r.has(Rule::Allophones) && !r.has(Rule::Blinks));
        assert!("all,-bogus".parse::<Rules>().is_err());
        assert_eq!(Rules::all().to_string().split(',').count(), 7);
    }

    #[test]
    fn with_keymap_changes_the_keymap_only() {
        let mut keymap = KeyMap::default();
        keymap
            .set(
                xsheet_core::Phone::Aa,
                xsheet_core::KeySpec::Single(xsheet_core::Key::REST),
            )
            .expect("set");
        let base = Config {
            rules: Rules::simple(),
            ..Config::at_fps(24.0)
        };
        let with = base.clone().with_keymap(keymap.clone());
        assert_eq!(with.keymap, keymap);
        assert_ne!(with.keymap, base.keymap);
        assert_eq!(
            (with.fps, with.rounding, with.rules),
            (base.fps, base.rounding, base.rules)
        );
    }

    #[test]
    fn fps_is_bounded() {
        assert!(Config::at_fps(0.0).validate().is_err());
        assert!(Config::at_fps(f64::NAN).validate().is_err());
        assert!(Config::at_fps(24.0).validate().is_ok());
    }
}
