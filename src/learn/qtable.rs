//! The Q-table: one value per (state, action), saved as versioned JSON.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::InputError;
use crate::world::{Action, State, StateId};

const FORMAT: &str = "apprentice-qtable";
const VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq)]
pub struct QTable {
    values: Vec<f64>,
}

/// A Q-table file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum QTableError {
    // The input error is the source (not `transparent`), so the exit-code walk finds it.
    #[error("{0}")]
    Input(#[from] InputError),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: String,
        source: std::io::Error,
    },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct QFile {
    format: String,
    version: u32,
    actions: Vec<Action>,
    /// One row of 7 values per state id.
    values: Vec<Vec<f64>>,
}

impl Default for QTable {
    fn default() -> Self {
        QTable::zeros()
    }
}

impl QTable {
    /// All values 0 (SPEC §2).
    pub fn zeros() -> QTable {
        QTable {
            values: vec![0.0; StateId::COUNT * Action::COUNT],
        }
    }

    #[inline]
    pub fn get(&self, s: State, a: Action) -> f64 {
        self.values[s.id().index() * Action::COUNT + a.index()]
    }

    #[inline]
    pub fn get_mut(&mut self, s: State, a: Action) -> &mut f64 {
        &mut self.values[s.id().index() * Action::COUNT + a.index()]
    }

    /// The 7 action values of a state, in [`Action::ALL`] order.
    #[inline]
    pub fn row(&self, s: State) -> &[f64] {
        let i = s.id().index() * Action::COUNT;
        &self.values[i..i + Action::COUNT]
    }

    /// A short fingerprint of every value, bit for bit (SHA-256, first 16 hex digits).
    pub fn hash(&self) -> String {
        let mut h = Sha256::new();
        for v in &self.values {
            h.update(v.to_bits().to_le_bytes());
        }
        h.finalize()[..8]
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    pub fn to_json(&self) -> String {
        let file = QFile {
            format: FORMAT.to_string(),
            version: VERSION,
            actions: Action::ALL.to_vec(),
            values: self
                .values
                .chunks(Action::COUNT)
                .map(|c| c.to_vec())
                .collect(),
        };
        serde_json::to_string_pretty(&file).expect("a Q-table always serialises")
    }

    /// Writes the table atomically (temporary file, then rename).
    pub fn save(&self, path: &Path) -> Result<(), QTableError> {
        crate::io::write_atomic(path, self.to_json().as_bytes()).map_err(|source| {
            QTableError::Write {
                path: path.display().to_string(),
                source,
            }
        })
    }

    pub fn load(path: &Path) -> Result<QTable, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        QTable::from_json(path, &text)
    }

    /// Parses a saved table; `path` names the source in errors.
    pub fn from_json(path: &Path, text: &str) -> Result<QTable, InputError> {
        let file: QFile = serde_json::from_str(text).map_err(|e| {
            InputError::at_line(
                path,
                e.line(),
                format!(
                    "not a Q-table file ({e}); expected JSON with format, version, actions, values"
                ),
            )
        })?;
        if file.format != FORMAT {
            return Err(InputError::new(
                path,
                format!("format is {:?}, expected {FORMAT:?}", file.format),
            ));
        }
        if file.version != VERSION {
            return Err(InputError::new(
                path,
                format!(
                    "version {} is not supported (expected {VERSION})",
                    file.version
                ),
            ));
        }
        if file.actions != Action::ALL {
            return Err(InputError::new(
                path,
                "field actions: expected go_left, go_right, go_home, get, drop, clean, abort in that order",
            ));
        }
        if file.values.len() != StateId::COUNT {
            return Err(InputError::new(
                path,
                format!(
                    "field values: {} rows, expected {}",
                    file.values.len(),
                    StateId::COUNT
                ),
            ));
        }
        let mut values = Vec::with_capacity(StateId::COUNT * Action::COUNT);
        for (i, row) in file.values.iter().enumerate() {
            if row.len() != Action::COUNT || row.iter().any(|v| !v.is_finite()) {
                return Err(InputError::new(
                    path,
                    format!("field values[{i}]: expected 7 finite numbers"),
                ));
            }
            values.extend_from_slice(row);
        }
        Ok(QTable { values })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Side;

    #[test]
    fn save_and_load_round_trip_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("q.json");
        let mut q = QTable::zeros();
        *q.get_mut(State::start(Side::Left), Action::Get) = 0.123456789012345;
        *q.get_mut(State::start(Side::Right), Action::Abort) = -1.0 / 3.0;
        q.save(&path).unwrap();
        let back = QTable::load(&path).unwrap();
        assert_eq!(back, q);
        assert_eq!(back.hash(), q.hash());
        assert_ne!(q.hash(), QTable::zeros().hash());
    }

    #[test]
    fn malformed_files_name_the_file_and_the_problem() {
        let p = Path::new("bad.json");
        let e = QTable::from_json(p, "{\"format\": 3").unwrap_err();
        assert!(e.to_string().starts_with("bad.json:1:"), "{e}");
        let mut good: serde_json::Value = serde_json::from_str(&QTable::zeros().to_json()).unwrap();
        good["version"] = 9.into();
        let e = QTable::from_json(p, &good.to_string()).unwrap_err();
        assert!(e.to_string().contains("version 9"), "{e}");
        good["version"] = 1.into();
        good["values"][3] = serde_json::json!([1, 2]);
        let e = QTable::from_json(p, &good.to_string()).unwrap_err();
        assert!(e.to_string().contains("values[3]"), "{e}");
    }
}
