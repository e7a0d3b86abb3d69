//! The team's words over Say/hear (spec §3.4: a text of at most 100 characters, heard in the
//! same step by every robot within 8 units, the speaker included; one text a robot a step).
//!
//! Version 1 of the message set, one word a text: `cr1:TTTT:WORD`, with `TTTT` the team's tag
//! (four hex digits from the team's name, so two teams of our client in one simulator do not
//! act on each other's words) and `WORD` one of
//!
//! | word | meaning |
//! |---|---|
//! | `start:K` / `start:-` | the speaker started on target K / on none (home areas, spec §7.1) |
//! | `jam` / `jamh` | a close call while exploring / while driving home (MakeWay) |
//! | `fin` | the speaker has finished (GiveWay) |
//!
//! Anything else heard (another version, another team's tag, another client's text, garbage)
//! is ignored and counted, never acted on. A later version adds words after the tag; a robot
//! of version 1 ignores the texts of other versions whole.

use std::fmt;

/// The version prefix of every text.
pub const VERSION: &str = "cr1";

/// The simulator ignores longer texts entirely.
pub const MAX_TEXT: usize = 100;

/// A team's tag: who counts as a team-mate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TeamTag(pub u16);

impl TeamTag {
    /// The tag of a team name (16-bit FNV-1a: stable across builds and machines).
    pub fn of(name: &str) -> TeamTag {
        let mut hash: u32 = 0x811c_9dc5;
        for byte in name.bytes() {
            hash ^= u32::from(byte);
            hash = hash.wrapping_mul(0x0100_0193);
        }
        TeamTag(((hash >> 16) ^ (hash & 0xffff)) as u16)
    }
}

impl Default for TeamTag {
    fn default() -> Self {
        TeamTag::of("ciberrato")
    }
}

/// One word of the team protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Word {
    /// The target the speaker's start lies on, or none.
    Start(Option<usize>),
    /// A close call; `homing` while it drives home after its visit.
    Jam {
        homing: bool,
    },
    Finished,
}

/// Why a heard text is not a team-mate's word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Unheard {
    #[error("not a ciberrato text of version 1")]
    Foreign,
    #[error("another team's word")]
    Stranger,
    #[error("a malformed word")]
    Malformed,
}

impl fmt::Display for Word {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Word::Start(Some(k)) => write!(f, "start:{k}"),
            Word::Start(None) => f.write_str("start:-"),
            Word::Jam { homing: false } => f.write_str("jam"),
            Word::Jam { homing: true } => f.write_str("jamh"),
            Word::Finished => f.write_str("fin"),
        }
    }
}

/// The text team `team` says for `word`.
pub fn encode(team: TeamTag, word: Word) -> String {
    format!("{VERSION}:{:04x}:{word}", team.0)
}

/// The word of a heard `text`, if a team-mate of `team` said it.
pub fn decode(team: TeamTag, text: &str) -> Result<Word, Unheard> {
    let mut parts = text.splitn(3, ':');
    if parts.next() != Some(VERSION) || text.len() > MAX_TEXT {
        return Err(Unheard::Foreign);
    }
    let tag = parts.next().ok_or(Unheard::Foreign)?;
    if tag.len() != 4 || !tag.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(Unheard::Foreign);
    }
    let tag = u16::from_str_radix(tag, 16).map_err(|_| Unheard::Foreign)?;
    if tag != team.0 {
        return Err(Unheard::Stranger);
    }
    match parts.next().ok_or(Unheard::Malformed)? {
        "jam" => Ok(Word::Jam { homing: false }),
        "jamh" => Ok(Word::Jam { homing: true }),
        "fin" => Ok(Word::Finished),
        "start:-" => Ok(Word::Start(None)),
        other => {
            let k = other.strip_prefix("start:").ok_or(Unheard::Malformed)?;
            if k.is_empty() || k.len() > 3 || !k.bytes().all(|b| b.is_ascii_digit()) {
                return Err(Unheard::Malformed);
            }
            k.parse()
                .map(|k| Word::Start(Some(k)))
                .map_err(|_| Unheard::Malformed)
        }
    }
}

/// What a robot heard this cycle: its team-mates' words (speaker id, word) and how many texts
/// it ignored.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Heard {
    pub words: Vec<(u32, Word)>,
    pub ignored: u32,
}

impl Heard {
    pub fn from_texts<'a>(team: TeamTag, texts: impl IntoIterator<Item = (u32, &'a str)>) -> Heard {
        let mut heard = Heard::default();
        for (from, text) in texts {
            match decode(team, text) {
                Ok(word) => heard.words.push((from, word)),
                Err(_) => heard.ignored += 1,
            }
        }
        heard
    }

    /// Whether a team-mate said `word`.
    pub fn any(&self, word: Word) -> bool {
        self.words.iter().any(|&(_, w)| w == word)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Word; 7] = [
        Word::Start(None),
        Word::Start(Some(0)),
        Word::Start(Some(1)),
        Word::Start(Some(999)),
        Word::Jam { homing: false },
        Word::Jam { homing: true },
        Word::Finished,
    ];

    #[test]
    fn every_word_round_trips_within_the_simulators_limit() {
        let team = TeamTag::of("ciberrato");
        for word in ALL {
            let text = encode(team, word);
            assert!(text.len() <= MAX_TEXT && text.is_ascii(), "{text}");
            assert!(!text.contains("]]>"), "CDATA-safe");
            assert_eq!(decode(team, &text), Ok(word), "{text}");
        }
        assert_eq!(encode(TeamTag(0x1a2b), Word::Finished), "cr1:1a2b:fin");
    }

    #[test]
    fn another_teams_words_are_strangers() {
        let (ours, theirs) = (TeamTag::of("ciberrato"), TeamTag::of("rivals"));
        assert_ne!(ours, theirs);
        for word in ALL {
            assert_eq!(decode(ours, &encode(theirs, word)), Err(Unheard::Stranger));
        }
    }

    #[test]
    fn garbage_and_other_clients_are_ignored_and_counted() {
        let team = TeamTag(0x1a2b);
        let texts = [
            "hello",
            "",
            "cr1",
            "cr1:",
            "cr1:1a2b",
            "cr1:1a2b:",
            "cr1:1a2b:start:",
            "cr1:1a2b:start:x",
            "cr1:1a2b:start:9999",
            "cr1:1a2b:start:-1",
            "cr1:1a2b:jamjam",
            "cr1:zzzz:jam",
            "cr1:1a2:jam",
            "cr2:1a2b:jam",
            "ciberrato:jam",
            "]]>",
            "cr1:1a2b:fin\u{e9}",
        ];
        for text in texts {
            assert!(decode(team, text).is_err(), "{text:?}");
        }
        let long = format!("cr1:1a2b:fin{}", " ".repeat(MAX_TEXT));
        assert_eq!(decode(team, &long), Err(Unheard::Foreign));
        let heard = Heard::from_texts(
            team,
            texts.iter().map(|t| (2, *t)).chain([(3, "cr1:1a2b:jamh")]),
        );
        assert_eq!(heard.words, vec![(3, Word::Jam { homing: true })]);
        assert_eq!(heard.ignored, texts.len() as u32);
    }

    #[test]
    fn tags_are_stable_and_spread() {
        assert_eq!(TeamTag::of("ciberrato"), TeamTag::of("ciberrato"));
        let tags: std::collections::HashSet<TeamTag> =
            (0..200).map(|k| TeamTag::of(&format!("team{k}"))).collect();
        assert!(tags.len() >= 199, "{} distinct of 200", tags.len());
    }
}
