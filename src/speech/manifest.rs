//! The speech recordings' manifests: which recording says what, in which voice. The TUI's
//! demo and the simulated trainer draw recordings from them; the laboratory (`crate::lab`)
//! evaluates the channel over them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::advice::Label;
use crate::error::InputError;

/// The speech recordings' manifest, relative to the working directory.
pub const DEFAULT_MANIFEST: &str = "recordings/speech/manifest.tsv";

/// One recording of the manifest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Item {
    pub file: PathBuf,
    pub speaker: String,
    /// The advice class spoken; `None` for an unrelated utterance.
    pub label: Option<Label>,
    pub text: String,
}

/// Reads `manifest.tsv`: a header `file speaker label text` (tab-separated), then one
/// recording a line; `label` is `ood` for unrelated speech; files are relative to the
/// manifest's folder.
pub fn read_manifest(path: &Path) -> Result<Vec<Item>, InputError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut items = Vec::new();
    for (line, f) in read_tsv(path, &["file", "speaker", "label", "text"])? {
        let label = match f[2].as_str() {
            "ood" => None,
            l => Some(
                l.parse::<Label>()
                    .map_err(|e| InputError::at_line(path, line, e.to_string()))?,
            ),
        };
        items.push(Item {
            file: dir.join(&f[0]),
            speaker: f[1].clone(),
            label,
            text: f[3].clone(),
        });
    }
    if items.is_empty() {
        return Err(InputError::new(
            path,
            "no recordings: expected a line per recording after the header",
        ));
    }
    Ok(items)
}

/// The rows of a tab-separated file whose first line is `header`, with their line numbers
/// (from 1), blank lines skipped; every row must have the header's number of fields.
pub(crate) fn read_tsv(
    path: &Path,
    header: &[&str],
) -> Result<Vec<(usize, Vec<String>)>, InputError> {
    let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split('\t').collect();
        if n == 0 {
            if f != header {
                return Err(InputError::at_line(
                    path,
                    1,
                    format!("expected the header `{}`", header.join("\t")),
                ));
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        if f.len() != header.len() {
            return Err(InputError::at_line(
                path,
                n + 1,
                format!(
                    "expected {} tab-separated fields, found {}",
                    header.len(),
                    f.len()
                ),
            ));
        }
        rows.push((n + 1, f.into_iter().map(str::to_string).collect()));
    }
    Ok(rows)
}

/// The recordings of each advice class (unrelated ones left out), in manifest order: what
/// a simulated trainer draws a random repetition from.
pub fn by_label(items: &[Item]) -> BTreeMap<Label, Vec<&Item>> {
    let mut map: BTreeMap<Label, Vec<&Item>> = BTreeMap::new();
    for item in items {
        if let Some(l) = item.label {
            map.entry(l).or_default().push(item);
        }
    }
    map
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_saved_by_a_spreadsheet_reads_like_any_other() {
        let dir = tempfile::tempdir().unwrap();
        let plain = "file\tspeaker\tlabel\ttext\na.wav\tkal\tget\tpick it up\n";
        let p = dir.path().join("plain.tsv");
        std::fs::write(&p, plain).unwrap();
        // The byte-order mark and the line ends a spreadsheet program writes.
        let q = dir.path().join("saved.tsv");
        let saved = format!("\u{feff}{}", plain.replace('\n', "\r\n"));
        std::fs::write(&q, saved).unwrap();
        let (a, b) = (read_manifest(&p).unwrap(), read_manifest(&q).unwrap());
        assert_eq!(a, b);
        assert_eq!(a[0].label, Some(Label::GET));
    }
}
