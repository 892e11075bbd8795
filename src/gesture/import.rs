//! Reading skeleton files: the native CSV (or JSONL) and what a trainer can record today —
//! MediaPipe Pose world landmarks (per-frame JSONL or long CSV) and MSRC-12 Kinect skeleton files (SPEC §4.1).
//! Every importer maps its joints onto head and hands in the native sensor space.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

use super::skeleton::{parse_native, parse_number, Frame, Joint, Point, Recording};
use crate::error::InputError;

/// MediaPipe Pose landmark indices: nose (our head), left and right wrist (our hands).
pub const MEDIAPIPE_NOSE: usize = 0;
pub const MEDIAPIPE_LEFT_WRIST: usize = 15;
pub const MEDIAPIPE_RIGHT_WRIST: usize = 16;
/// Landmarks with a visibility below this count as not tracked.
pub const MEDIAPIPE_MIN_VISIBILITY: f64 = 0.5;
/// Frame rate assumed when a MediaPipe file gives frame numbers but no times.
pub const MEDIAPIPE_FPS: f64 = 30.0;
/// MediaPipe world landmarks are centred on the hips with y down; we put the hips 1 m above
/// the floor and the person 2 m from the sensor, y up.
const MEDIAPIPE_OFFSET: Point = [0.0, 1.0, 2.0];

/// MSRC-12 (Kinect SDK) joint indices among its 20 joints.
pub const MSRC12_JOINTS: usize = 20;
pub const MSRC12_HEAD: usize = 3;
pub const MSRC12_HAND_LEFT: usize = 7;
pub const MSRC12_HAND_RIGHT: usize = 11;

/// The skeleton file formats the channel reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Native,
    /// One JSON object a line: native joints or MediaPipe landmarks ([`parse_jsonl_frame`]).
    Jsonl,
    MediaPipeCsv,
    Msrc12,
}

/// Reads a skeleton file of any supported format, recognised from its content.
pub fn read_skeleton(path: &Path) -> Result<Recording, InputError> {
    let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
    parse_skeleton(path, &text)
}

/// Parses skeleton text of any supported format; `path` names it in errors.
pub fn parse_skeleton(path: &Path, text: &str) -> Result<Recording, InputError> {
    // The byte-order mark spreadsheet programs put before a UTF-8 CSV's header.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    match detect(path, text)? {
        Format::Native => parse_native(path, text),
        Format::Jsonl => parse_jsonl(path, text),
        Format::MediaPipeCsv => parse_mediapipe_csv(path, text),
        Format::Msrc12 => parse_msrc12(path, text),
    }
}

/// Recognises the format from the first non-empty line.
pub fn detect(path: &Path, text: &str) -> Result<Format, InputError> {
    let Some(first) = text.lines().map(str::trim).find(|l| !l.is_empty()) else {
        return Err(InputError::new(
            path,
            "empty file: expected skeleton frames",
        ));
    };
    if first.starts_with('{') {
        return Ok(Format::Jsonl);
    }
    if super::skeleton::is_native_header(first) {
        return Ok(Format::Native);
    }
    let lower = first.to_ascii_lowercase();
    if lower.starts_with("frame,") && lower.contains("landmark") {
        return Ok(Format::MediaPipeCsv);
    }
    if first.split_whitespace().count() == 1 + 4 * MSRC12_JOINTS {
        return Ok(Format::Msrc12);
    }
    Err(InputError::at_line(
        path,
        1,
        "unrecognised skeleton format: expected a native CSV header (t,head_x,...), MediaPipe \
         JSONL or long CSV (frame,landmark,x,y,z,visibility), or MSRC-12 lines of 81 numbers",
    ))
}

/// MediaPipe world landmark (x right, y down, z away from the camera, metres, hips at the
/// origin) to sensor space.
fn from_mediapipe(x: f64, y: f64, z: f64) -> Point {
    [
        x + MEDIAPIPE_OFFSET[0],
        -y + MEDIAPIPE_OFFSET[1],
        z + MEDIAPIPE_OFFSET[2],
    ]
}

/// The non-blank lines of a text, trimmed, with their line numbers (from 1).
fn numbered_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty())
}

/// Per-frame JSONL: one object per line (see [`parse_jsonl_frame`]). The same lines are what a
/// live tracker sends (`gesture::live`).
pub fn parse_jsonl(path: &Path, text: &str) -> Result<Recording, InputError> {
    let mut frames = Vec::new();
    let mut line_nos = Vec::new();
    for (n, line) in numbered_lines(text) {
        let frame = parse_jsonl_frame(line).map_err(|m| InputError::at_line(path, n, m))?;
        frames.push(frame);
        line_nos.push(n);
    }
    Recording::from_frames(path, frames, &line_nos)
}

/// One JSONL frame: a time (`t` in seconds, `timestamp_ms`, or `frame` at 30 fps) and either
/// the native joints (`head`, `left_hand`, `right_hand`, each `[x, y, z]` in sensor space or
/// `null` when not tracked) or MediaPipe's 33 landmarks under `world_landmarks` (or
/// `pose_world_landmarks`, `landmarks`), each an object `{x, y, z, visibility}` or an array
/// `[x, y, z, visibility]`; no landmarks: nothing tracked. The error says what was wrong.
pub fn parse_jsonl_frame(line: &str) -> Result<Frame, String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("invalid JSON: {e}"))?;
    if !v.is_object() {
        return Err("expected a JSON object per line".into());
    }
    let t = if let Some(t) = v.get("t").and_then(Value::as_f64) {
        t
    } else if let Some(ms) = v.get("timestamp_ms").and_then(Value::as_f64) {
        ms / 1000.0
    } else if let Some(f) = v.get("frame").and_then(Value::as_f64) {
        f / MEDIAPIPE_FPS
    } else {
        return Err("expected a time: \"t\", \"timestamp_ms\" or \"frame\"".into());
    };
    if !t.is_finite() {
        return Err("time is not a finite number".into());
    }
    let joints = if v.get("head").is_some() {
        native_joints(&v)?
    } else {
        mediapipe_joints(&v)?
    };
    Ok(Frame {
        t,
        joints,
        label: None,
    })
}

/// The native JSONL joints: `head`, `left_hand`, `right_hand` as `[x, y, z]` or `null`.
fn native_joints(v: &Value) -> Result<[Option<Point>; 3], String> {
    let mut joints = [None; 3];
    for j in Joint::ALL {
        joints[j as usize] = match v.get(j.as_str()) {
            None | Some(Value::Null) => None,
            Some(Value::Array(a)) if a.len() == 3 => {
                let mut p = [0.0; 3];
                for (c, x) in p.iter_mut().zip(a) {
                    *c = x.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                        format!("{}: expected finite numbers [x, y, z]", j.as_str())
                    })?;
                }
                Some(p)
            }
            Some(_) => return Err(format!("{}: expected [x, y, z] or null", j.as_str())),
        };
    }
    Ok(joints)
}

/// MediaPipe's landmarks: the nose and both wrists, those seen well enough, in sensor space.
fn mediapipe_joints(v: &Value) -> Result<[Option<Point>; 3], String> {
    let lms = v
        .get("world_landmarks")
        .or_else(|| v.get("pose_world_landmarks"))
        .or_else(|| v.get("landmarks"));
    let lms: &[Value] = match lms {
        None | Some(Value::Null) => &[],
        Some(Value::Array(a)) => a,
        Some(_) => return Err("landmarks must be an array".into()),
    };
    if !lms.is_empty() && lms.len() <= MEDIAPIPE_RIGHT_WRIST {
        return Err(format!("expected 33 pose landmarks, found {}", lms.len()));
    }
    let mut joints = [None; 3];
    if lms.is_empty() {
        return Ok(joints);
    }
    for (k, idx_lm) in [MEDIAPIPE_NOSE, MEDIAPIPE_LEFT_WRIST, MEDIAPIPE_RIGHT_WRIST]
        .into_iter()
        .enumerate()
    {
        let lm = &lms[idx_lm];
        let get = |key: &str, pos: usize| -> Option<f64> {
            lm.get(key)
                .and_then(Value::as_f64)
                .or_else(|| lm.get(pos).and_then(Value::as_f64))
        };
        let (Some(x), Some(y), Some(z)) = (get("x", 0), get("y", 1), get("z", 2)) else {
            return Err(format!("landmark {idx_lm}: expected numbers x, y, z"));
        };
        if ![x, y, z].iter().all(|c| c.is_finite()) {
            return Err(format!("landmark {idx_lm}: NaN or infinite coordinate"));
        }
        let vis = get("visibility", 3).unwrap_or(1.0);
        if vis >= MEDIAPIPE_MIN_VISIBILITY {
            joints[k] = Some(from_mediapipe(x, y, z));
        }
    }
    Ok(joints)
}

/// Long CSV: header `frame,landmark,x,y,z,visibility`, one landmark per row; `landmark` is an
/// index (0–32) or a name (`nose`, `left_wrist`, `right_wrist`); other landmarks are skipped.
/// Time is `frame / 30` s.
pub fn parse_mediapipe_csv(path: &Path, text: &str) -> Result<Recording, InputError> {
    let mut rows = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = rows
        .next()
        .ok_or_else(|| InputError::new(path, "empty file"))?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let col = |n: &str| {
        names.iter().position(|c| c == n).ok_or_else(|| {
            InputError::at_line(
                path,
                1,
                format!("header lacks column {n:?}: expected frame,landmark,x,y,z,visibility"),
            )
        })
    };
    let (cf, cl, cx, cy, cz) = (
        col("frame")?,
        col("landmark")?,
        col("x")?,
        col("y")?,
        col("z")?,
    );
    let cv = names.iter().position(|c| c == "visibility");
    // frame number → (first line, joints)
    let mut by_frame: BTreeMap<i64, (usize, [Option<Point>; 3])> = BTreeMap::new();
    for (idx, line) in rows {
        let n = idx + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(InputError::at_line(
                path,
                n,
                format!("expected {} fields, found {}", names.len(), cells.len()),
            ));
        }
        let frame: i64 = cells[cf].parse().map_err(|_| {
            InputError::at_line(path, n, format!("frame {:?} is not an integer", cells[cf]))
        })?;
        let slot = match cells[cl].to_ascii_lowercase().as_str() {
            "0" | "nose" => Some(0),
            "15" | "left_wrist" => Some(1),
            "16" | "right_wrist" => Some(2),
            other => {
                if other.parse::<u32>().is_err()
                    && !other.chars().all(|c| c.is_ascii_alphabetic() || c == '_')
                {
                    return Err(InputError::at_line(
                        path,
                        n,
                        format!("landmark {other:?}: expected an index or a name"),
                    ));
                }
                None
            }
        };
        let entry = by_frame.entry(frame).or_insert((n, [None; 3]));
        let Some(slot) = slot else { continue };
        let num = |c: usize, name: &str| -> Result<Option<f64>, InputError> {
            parse_number(path, n, name, cells[c])
        };
        let (x, y, z) = (num(cx, "x")?, num(cy, "y")?, num(cz, "z")?);
        let vis = match cv {
            Some(c) => num(c, "visibility")?.unwrap_or(1.0),
            None => 1.0,
        };
        if let (Some(x), Some(y), Some(z)) = (x, y, z) {
            if vis >= MEDIAPIPE_MIN_VISIBILITY {
                entry.1[slot] = Some(from_mediapipe(x, y, z));
            }
        }
    }
    let mut frames = Vec::new();
    let mut line_nos = Vec::new();
    for (frame, (n, joints)) in by_frame {
        frames.push(Frame {
            t: frame as f64 / MEDIAPIPE_FPS,
            joints,
            label: None,
        });
        line_nos.push(n);
    }
    Recording::from_frames(path, frames, &line_nos)
}

/// MSRC-12: space-separated lines of a time stamp and 20 joints × (x, y, z, w) in the Kinect
/// SDK's skeleton space (metres, y up, z away from the sensor). A joint at exactly (0, 0, 0) is
/// not tracked; w is ignored. Time stamps larger than 1000 times the frame step are taken as
/// milliseconds.
pub fn parse_msrc12(path: &Path, text: &str) -> Result<Recording, InputError> {
    let mut frames = Vec::new();
    let mut line_nos = Vec::new();
    for (n, line) in numbered_lines(text) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        if cells.len() != 1 + 4 * MSRC12_JOINTS {
            return Err(InputError::at_line(
                path,
                n,
                format!(
                    "expected {} space-separated numbers (time and 20 joints × x, y, z, w), found {}",
                    1 + 4 * MSRC12_JOINTS,
                    cells.len()
                ),
            ));
        }
        let mut vals = [0.0; 1 + 4 * MSRC12_JOINTS];
        for (k, c) in cells.iter().enumerate() {
            let name = if k == 0 {
                "time".to_string()
            } else {
                format!("value {}", k + 1)
            };
            vals[k] =
                parse_number(path, n, &name, c)?.expect("split_whitespace gives no empty cells");
        }
        let joint = |j: usize| -> Option<Point> {
            let p = [vals[1 + 4 * j], vals[2 + 4 * j], vals[3 + 4 * j]];
            (p != [0.0; 3]).then_some(p)
        };
        frames.push(Frame {
            t: vals[0],
            joints: [
                joint(MSRC12_HEAD),
                joint(MSRC12_HAND_LEFT),
                joint(MSRC12_HAND_RIGHT),
            ],
            label: None,
        });
        line_nos.push(n);
    }
    // Milliseconds: a 30 fps step of ~33 rather than ~0.033.
    if frames.len() >= 2 {
        let step = (frames[frames.len() - 1].t - frames[0].t) / (frames.len() - 1) as f64;
        if step > 1.0 {
            for f in &mut frames {
                f.t /= 1000.0;
            }
        }
    }
    Recording::from_frames(path, frames, &line_nos)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("in.txt")
    }

    fn landmarks(nose_y: f64, vis_left: f64) -> String {
        let lms: Vec<String> = (0..33)
            .map(|i| {
                let (x, y, vis) = match i {
                    0 => (0.0, nose_y, 0.99),
                    15 => (0.2, 0.1, vis_left),
                    16 => (-0.2, 0.1, 0.9),
                    _ => (9.0, 9.0, 0.9),
                };
                format!("{{\"x\":{x},\"y\":{y},\"z\":0.1,\"visibility\":{vis}}}")
            })
            .collect();
        format!("[{}]", lms.join(","))
    }

    #[test]
    fn mediapipe_jsonl_maps_nose_and_wrists_into_sensor_space() {
        let text = format!(
            "{{\"t\":0.0,\"world_landmarks\":{}}}\n{{\"t\":0.033,\"world_landmarks\":{}}}\n{{\"t\":0.066,\"world_landmarks\":{}}}\n",
            landmarks(-0.6, 0.9),
            landmarks(-0.6, 0.1),
            landmarks(-0.5, 0.9)
        );
        assert_eq!(detect(p(), &text).unwrap(), Format::Jsonl);
        let rec = parse_skeleton(p(), &text).unwrap();
        assert_eq!(rec.frames.len(), 3);
        let head = rec.frames[0].joint(Joint::Head).unwrap();
        assert!((head[1] - 1.6).abs() < 1e-9 && (head[2] - 2.1).abs() < 1e-9);
        // the low-visibility wrist of frame 1 is interpolated between its neighbours
        let lh = rec.frames[1].joint(Joint::LeftHand).unwrap();
        assert!((lh[0] - 0.2).abs() < 1e-9);
        let bad = "{\"t\":0.0,\"world_landmarks\":[{\"x\":1}]}\n";
        let err = parse_skeleton(p(), bad).unwrap_err();
        assert_eq!(err.line, Some(1));
    }

    #[test]
    fn mediapipe_long_csv_groups_rows_by_frame() {
        let mut text = String::from("frame,landmark,x,y,z,visibility\n");
        for f in 0..4 {
            text.push_str(&format!("{f},0,0.0,-0.6,0.0,0.99\n"));
            text.push_str(&format!("{f},left_wrist,0.2,0.1,0.0,0.9\n"));
            text.push_str(&format!("{f},16,-0.2,{},0.0,0.9\n", 0.1 - 0.01 * f as f64));
            text.push_str(&format!("{f},11,0.3,0.3,0.0,0.9\n"));
        }
        let rec = parse_skeleton(p(), &text).unwrap();
        assert_eq!(rec.frames.len(), 4);
        assert!((rec.frames[3].t - 0.1).abs() < 1e-9);
        let rh = rec.frames[3].joint(Joint::RightHand).unwrap();
        assert!((rh[1] - 0.93).abs() < 1e-9);
        let err =
            parse_skeleton(p(), "frame,landmark,x,y,z,visibility\n0,0,NaN,0,0,1\n").unwrap_err();
        assert!(err.to_string().contains("in.txt:2"), "{err}");
    }

    #[test]
    fn msrc12_reads_head_and_hands_and_rejects_short_lines() {
        let mut text = String::new();
        for f in 0..3 {
            let mut vals = vec![format!("{}", 33 * f)];
            for j in 0..20 {
                let y = j as f64 * 0.1;
                vals.extend([
                    format!("{}", 0.01 * j as f64),
                    format!("{y}"),
                    "2.5".into(),
                    "1".into(),
                ]);
            }
            text.push_str(&vals.join(" "));
            text.push('\n');
        }
        assert_eq!(detect(p(), &text).unwrap(), Format::Msrc12);
        let rec = parse_skeleton(p(), &text).unwrap();
        assert!((rec.frames[1].t - 0.033).abs() < 1e-9, "ms converted to s");
        let head = rec.frames[0].joint(Joint::Head).unwrap();
        assert!((head[1] - 0.3).abs() < 1e-9);
        let rh = rec.frames[0].joint(Joint::RightHand).unwrap();
        assert!((rh[1] - 1.1).abs() < 1e-9);
        let short = text.replacen(" 2.5 1\n", "\n", 1);
        let err = parse_msrc12(p(), &short).unwrap_err();
        assert_eq!(err.line, Some(1));
        assert!(err.to_string().contains("81"), "{err}");
    }

    #[test]
    fn unknown_formats_and_empty_files_are_errors() {
        assert!(parse_skeleton(p(), "")
            .unwrap_err()
            .to_string()
            .contains("empty"));
        assert!(parse_skeleton(p(), "a;b;c\n")
            .unwrap_err()
            .to_string()
            .contains("unrecognised"));
    }
}
