//! Dataset splits: every scene belongs to one (`Split`); a command works on one split or all of
//! them (`Splits`, the command line's `--split train|val|test|all`).

use serde::{Deserialize, Serialize};

/// The split a scene belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Split {
    Train,
    Val,
    Test,
}

impl Split {
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// The scenes a command works on: one split, or all of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Splits {
    All,
    Only(Split),
}

impl Splits {
    pub fn contains(self, s: Split) -> bool {
        match self {
            Splits::All => true,
            Splits::Only(x) => x == s,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Splits::All => "all",
            Splits::Only(s) => s.name(),
        }
    }
}

impl std::fmt::Display for Splits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl std::str::FromStr for Splits {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Splits, String> {
        if s == "all" {
            return Ok(Splits::All);
        }
        Split::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .map(Splits::Only)
            .ok_or_else(|| format!("'{s}': expected train, val, test or all"))
    }
}

impl Serialize for Splits {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}
