//! The poses of the eyes/brows layer.

use std::fmt;
use std::str::FromStr;

use xsheet_core::{Emotion, Error};

/// One image of the eyes/brows layer: the three blink states, one pose per emotion tag
/// (METHOD.md 7), and the two optional idle glances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pose {
    /// Eyes open, looking ahead: what the keyframes themselves show.
    Open,
    /// Lids half down: a blink on its way down or up.
    Half,
    /// Lids closed: the middle of a blink.
    Closed,
    /// The pose of an emotion tag.
    Emotion(Emotion),
    /// An idle glance to the viewer's left (optional in a package).
    GlanceLeft,
    /// An idle glance to the viewer's right (optional in a package).
    GlanceRight,
}

impl Pose {
    /// The 11 poses every package has: open, half, closed and the 8 emotions, in that order.
    pub const REQUIRED: [Pose; 11] = [
        Pose::Open,
        Pose::Half,
        Pose::Closed,
        Pose::Emotion(Emotion::Love),
        Pose::Emotion(Emotion::Confused),
        Pose::Emotion(Emotion::Question),
        Pose::Emotion(Emotion::Shrug),
        Pose::Emotion(Emotion::Angry),
        Pose::Emotion(Emotion::Bored),
        Pose::Emotion(Emotion::Suspicious),
        Pose::Emotion(Emotion::Scared),
    ];

    /// The 2 poses a package may have: the idle glances.
    pub const OPTIONAL: [Pose; 2] = [Pose::GlanceLeft, Pose::GlanceRight];

    /// Every pose, required ones first.
    pub fn all() -> impl Iterator<Item = Pose> {
        Self::REQUIRED.into_iter().chain(Self::OPTIONAL)
    }

    /// Whether a package must have this pose.
    pub fn is_required(self) -> bool {
        !matches!(self, Pose::GlanceLeft | Pose::GlanceRight)
    }

    /// The pose's name: its file stem in a package (`eyes/<name>.png`) and its key in the
    /// manifest's `[eyes]` table.
    pub fn name(self) -> &'static str {
        match self {
            Pose::Open => "open",
            Pose::Half => "half",
            Pose::Closed => "closed",
            Pose::Emotion(e) => e.name(),
            Pose::GlanceLeft => "glance-left",
            Pose::GlanceRight => "glance-right",
        }
    }

    /// A position in [`Pose::all`]'s order, for table lookups.
    pub(crate) fn index(self) -> usize {
        Pose::all().position(|p| p == self).unwrap_or(0)
    }
}

impl fmt::Display for Pose {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Pose {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        Pose::all().find(|p| p.name() == s).ok_or_else(|| {
            Error::Config(format!(
                "unknown eyes pose '{s}' (known: {})",
                Pose::all().map(Pose::name).collect::<Vec<_>>().join(", ")
            ))
        })
    }
}
