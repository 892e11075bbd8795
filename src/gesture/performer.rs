//! Performers: who performs the synthetic gestures (body, distance, hand, speed, tracker), not to
//! be confused with the experiments' trainer profiles, which say how a simulated trainer
//! teaches. The training set's performer is [`Performer::default`];
//! `recordings/gestures/trainers.toml` names other trainers as performers (another
//! build, distance, hand, speed, amplitude, tracker) so the channel is measured as a new user
//! would meet it. Performers marked `held_out` are never tuned on.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::InputError;

/// Where the committed profiles live, relative to the project root.
pub const DEFAULT_PERFORMERS: &str = "recordings/gestures/trainers.toml";

/// How one trainer performs: each repetition still varies around these (body size ×0.92–1.08,
/// position ±15 cm, speed ×0.8–1.25, amplitude ×0.85–1.15), as the training set's do.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Performer {
    /// One line on who this is.
    pub description: String,
    /// Never tuned on: reported as a new user's figure.
    pub held_out: bool,
    /// Body size (head height, reach) relative to the training set's trainer.
    pub size: f64,
    /// Distance from the sensor, metres.
    pub distance: f64,
    /// Off-centre position (sensor x), metres.
    pub offset: f64,
    /// Probability that a one-hand gesture is made with the right hand.
    pub right_handed: f64,
    /// Speed factor (higher is faster).
    pub speed: f64,
    /// Amplitude factor of every movement.
    pub amplitude: f64,
    /// Standard deviation of the per-coordinate tracking noise, metres.
    pub noise: f64,
    /// Probability that a frame is dropped altogether.
    pub dropouts: f64,
    /// Probability per frame and hand that tracking of the hand is lost for 1–4 frames.
    pub losses: f64,
    /// The tracker's frame rate, frames per second.
    pub fps: f64,
    /// Seconds of still before a continuous session's first gesture; negative: the recording
    /// starts that long after the first gesture began (its hand already rising).
    pub lead_in: f64,
}

impl Performer {
    /// The training set's distance from the sensor, metres.
    pub const DISTANCE: f64 = 2.0;

    /// Checks the ranges the synthesiser can render.
    fn validate(&self) -> Result<(), String> {
        let checks: [(&str, f64, f64, f64); 11] = [
            ("size", self.size, 0.5, 1.5),
            ("distance", self.distance, 1.0, 5.0),
            ("offset", self.offset, -1.0, 1.0),
            ("right_handed", self.right_handed, 0.0, 1.0),
            ("speed", self.speed, 0.3, 3.0),
            ("amplitude", self.amplitude, 0.3, 2.0),
            ("noise", self.noise, 0.0, 0.1),
            ("dropouts", self.dropouts, 0.0, 0.5),
            ("losses", self.losses, 0.0, 0.2),
            ("fps", self.fps, 10.0, 60.0),
            ("lead_in", self.lead_in, -0.25, 5.0),
        ];
        for (name, v, lo, hi) in checks {
            if !(lo..=hi).contains(&v) {
                return Err(format!("{name} = {v}: expected {lo} to {hi}"));
            }
        }
        Ok(())
    }
}

impl Default for Performer {
    /// The trainer of `recordings/gestures/{train,test}`.
    fn default() -> Self {
        Performer {
            description: "the training set's trainer".into(),
            held_out: false,
            size: 1.0,
            distance: Performer::DISTANCE,
            offset: 0.0,
            right_handed: 0.7,
            speed: 1.0,
            amplitude: 1.0,
            noise: 0.006,
            dropouts: 0.02,
            losses: 0.008,
            fps: 30.0,
            lead_in: 1.0,
        }
    }
}

/// Named trainer profiles, in file order of their names (sorted).
#[derive(Clone, Debug, PartialEq)]
pub struct Performers {
    pub path: PathBuf,
    pub trainers: BTreeMap<String, Performer>,
}

impl Performers {
    /// The committed profiles file under the working directory, else the source folder.
    pub fn default_path() -> PathBuf {
        let local = PathBuf::from(DEFAULT_PERFORMERS);
        if local.exists() {
            local
        } else {
            Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_PERFORMERS)
        }
    }

    /// Reads a profiles file: one TOML table per trainer, `[trainer.NAME]`.
    pub fn load(path: &Path) -> Result<Performers, InputError> {
        let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
        Self::parse(path, &text)
    }

    pub fn parse(path: &Path, text: &str) -> Result<Performers, InputError> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            trainer: BTreeMap<String, Performer>,
        }
        let line_of = |offset: usize| text[..offset.min(text.len())].lines().count().max(1);
        let file: File = toml::from_str(text).map_err(|e| match e.span() {
            Some(span) => InputError::at_line(path, line_of(span.start), e.message()),
            None => InputError::new(path, e.message()),
        })?;
        for (name, t) in &file.trainer {
            t.validate().map_err(|m| {
                let line = text
                    .find(&format!("[trainer.{name}]"))
                    .map_or(1, |o| line_of(o + 1));
                InputError::at_line(path, line, format!("trainer {name}: {m}"))
            })?;
        }
        if file.trainer.is_empty() {
            return Err(InputError::new(
                path,
                "no trainers: expected [trainer.NAME] tables",
            ));
        }
        Ok(Performers {
            path: path.to_path_buf(),
            trainers: file.trainer,
        })
    }

    /// A named profile, or an error listing the names there are.
    pub fn get(&self, name: &str) -> Result<&Performer, InputError> {
        self.trainers.get(name).ok_or_else(|| {
            InputError::new(
                &self.path,
                format!(
                    "no trainer {name:?}: expected one of {}",
                    self.trainers.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_profiles_load_with_five_held_out_new_trainers() {
        let p = Performers::load(&Performers::default_path()).unwrap();
        let held_out: Vec<_> = p.trainers.values().filter(|t| t.held_out).collect();
        assert!(held_out.len() >= 5);
        assert!(p.trainers.values().all(|t| *t != Performer::default()));
    }

    #[test]
    fn bad_profiles_name_the_line() {
        let text = "[trainer.a]\nsize = 1.1\n\n[trainer.b]\nspeed = 9.0\n";
        let e = Performers::parse(Path::new("t.toml"), text).unwrap_err();
        assert_eq!(e.line, Some(4), "{e}");
        assert!(e.message.contains("speed = 9"), "{e}");
        let e =
            Performers::parse(Path::new("t.toml"), "[trainer.a]\nsize = \"big\"\n").unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        let e = Performers::parse(Path::new("t.toml"), "[trainer.a]\nheight = 2\n").unwrap_err();
        assert!(e.message.contains("height"), "{e}");
        let p = Performers::parse(Path::new("t.toml"), text.replace("9.0", "1.2").as_str());
        assert!(p.unwrap().get("c").unwrap_err().message.contains("a, b"));
    }
}
