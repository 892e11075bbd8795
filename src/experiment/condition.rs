//! Experimental conditions named on the command line: `KIND[:key=value]...`, for example
//! `autonomous`, `oracle:p=0.3`, `noisy:q=0.3:conf=0.5-1:wrong=0-0.5:theta_min=0.25`
//! (`theta=` is the old spelling of `theta_min=`, still accepted).

use std::sync::Arc;

use super::pool::Pools;
use super::trainer::{
    Autonomous, NoisyTrainer, OracleTrainer, RecordedTrainer, Trainer, Way, DEFAULT_ADVICE_RATE,
};
use crate::fusion::{Fuser, Method};

/// The paper's conditions, run when none are given: autonomous SARSA, speech-only and
/// gesture-only advice (Fig. 9), and multimodal advice under the four thresholds of Fig. 8.
pub const DEFAULT_CONDITIONS: &str = "paper";

/// Named sets of conditions.
pub const PRESETS: [(&str, &str); 4] = [
    (
        "paper",
        "autonomous,speech,gesture,multimodal:method=neuron:theta_min=0,multimodal:method=neuron:theta_min=0.25,multimodal:method=neuron:theta_min=0.5,multimodal:method=neuron:theta_min=0.75",
    ),
    (
        "fig8",
        "autonomous,multimodal:method=neuron:theta_min=0,multimodal:method=neuron:theta_min=0.25,multimodal:method=neuron:theta_min=0.5,multimodal:method=neuron:theta_min=0.75",
    ),
    (
        "fig9",
        "autonomous,speech,gesture,multimodal:method=neuron:theta_min=0.25",
    ),
    (
        "simulated",
        "autonomous,oracle,noisy:theta_min=0,noisy:theta_min=0.25,noisy:theta_min=0.5,noisy:theta_min=0.75",
    ),
];

/// One condition: a name, a simulated trainer and the threshold θmin its agents use.
#[derive(Clone)]
pub struct Condition {
    pub name: String,
    /// θmin of this condition; `None` keeps the experiment's own (`--theta-min`).
    pub theta_min: Option<f64>,
    pub trainer: Arc<dyn Trainer>,
}

impl std::fmt::Debug for Condition {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Condition")
            .field("name", &self.name)
            .field("theta_min", &self.theta_min)
            .finish()
    }
}

/// A condition name that could not be understood.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("condition {name:?}: {problem}")]
pub struct ConditionError {
    pub name: String,
    pub problem: String,
}

/// Parses a comma-separated list of conditions; a preset name (`paper`, `fig8`, `fig9`,
/// `simulated`) stands for its list. Recognition-driven conditions draw from `pools`.
pub fn parse_conditions(list: &str, pools: &Pools) -> Result<Vec<Condition>, ConditionError> {
    let expanded: Vec<&str> = list
        .split(',')
        .map(str::trim)
        .map(|item| {
            PRESETS
                .iter()
                .find(|(name, _)| *name == item)
                .map_or(item, |(_, set)| *set)
        })
        .collect();
    let expanded = expanded.join(",");
    let conditions: Vec<Condition> = expanded
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|c| Condition::parse(c, pools))
        .collect::<Result<_, _>>()?;
    if conditions.is_empty() {
        return Err(ConditionError {
            name: list.to_string(),
            problem: "no condition given".to_string(),
        });
    }
    Ok(conditions)
}

impl Condition {
    pub fn parse(name: &str, pools: &Pools) -> Result<Condition, ConditionError> {
        let err = |problem: String| ConditionError {
            name: name.to_string(),
            problem,
        };
        let mut parts = name.split(':');
        let kind = parts.next().unwrap_or_default();
        let mut opts = std::collections::BTreeMap::new();
        for part in parts {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| err(format!("option {part:?} is not key=value")))?;
            opts.insert(k.to_string(), v.to_string());
        }
        let spelt = (opts.contains_key("theta_min"), opts.contains_key("theta"));
        let mut take = |key: &str, default: f64| -> Result<f64, ConditionError> {
            match opts.remove(key) {
                None => Ok(default),
                Some(v) => v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| (0.0..=1.0).contains(x))
                    .ok_or_else(|| err(format!("{key}={v}: expected a number in [0, 1]"))),
            }
        };
        let theta_min = match spelt {
            (true, true) => {
                return Err(err(
                    "theta_min and theta (its old spelling) given both".to_string()
                ))
            }
            (true, false) => Some(take("theta_min", 0.0)?),
            (false, true) => Some(take("theta", 0.0)?),
            (false, false) => None,
        };
        let trainer: Arc<dyn Trainer> = match kind {
            "autonomous" => Arc::new(Autonomous),
            "oracle" => Arc::new(OracleTrainer { p: take("p", DEFAULT_ADVICE_RATE)? }),
            "noisy" => {
                let p = take("p", DEFAULT_ADVICE_RATE)?;
                let d = NoisyTrainer::default();
                let q = take("q", d.q)?;
                let right = range(&mut opts, "conf", d.right).map_err(&err)?;
                let wrong = range(&mut opts, "wrong", d.wrong).map_err(&err)?;
                Arc::new(NoisyTrainer { p, q, right, wrong })
            }
            "speech" | "gesture" | "multimodal" => {
                let p = take("p", DEFAULT_ADVICE_RATE)?;
                let method = match opts.remove("method") {
                    None => Method::Model,
                    Some(m) if kind == "multimodal" => m.parse::<Method>().map_err(|e| err(e.to_string()))?,
                    Some(_) => return Err(err(format!("option \"method\" does not apply to {kind}"))),
                };
                let pool_err = |e: super::pool::PoolError| err(e.to_string());
                let speech = match kind {
                    "gesture" => None,
                    _ => Some(pools.speech(None).map_err(pool_err)?.recognitions()),
                };
                let gesture = match kind {
                    "speech" => None,
                    _ => Some(pools.gesture(None).map_err(pool_err)?.recognitions()),
                };
                let way = match kind {
                    "speech" => Way::Speech,
                    "gesture" => Way::Gesture,
                    _ => Way::Both,
                };
                Arc::new(RecordedTrainer::single(way, p, speech, gesture, Fuser::new(method)))
            }
            other => {
                return Err(err(format!(
                    "unknown kind {other:?}: expected autonomous, oracle, noisy, speech, gesture, multimodal or a preset (paper, fig8, fig9, simulated)"
                )))
            }
        };
        if let Some(k) = opts.keys().next() {
            return Err(err(format!("option {k:?} does not apply to {kind}")));
        }
        Ok(Condition {
            name: name.to_string(),
            theta_min,
            trainer,
        })
    }
}

/// `key=lo-hi` with 0 <= lo <= hi <= 1.
fn range(
    opts: &mut std::collections::BTreeMap<String, String>,
    key: &str,
    default: (f64, f64),
) -> Result<(f64, f64), String> {
    let Some(v) = opts.remove(key) else {
        return Ok(default);
    };
    let parsed = v
        .split_once('-')
        .and_then(|(a, b)| Some((a.parse::<f64>().ok()?, b.parse::<f64>().ok()?)));
    match parsed {
        Some((lo, hi)) if 0.0 <= lo && lo <= hi && hi <= 1.0 => Ok((lo, hi)),
        _ => Err(format!("{key}={v}: expected LO-HI with 0 <= LO <= HI <= 1")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_default_set_and_options() {
        let c = parse_conditions("simulated", &Pools::bundled()).unwrap();
        assert_eq!(c.len(), 6);
        assert_eq!(c[1].theta_min, None);
        assert_eq!(c[3].theta_min, Some(0.25));
        assert_eq!(c[5].theta_min, Some(0.75));
        let c =
            Condition::parse("noisy:q=0.1:conf=0.2-0.9:theta_min=0.5", &Pools::bundled()).unwrap();
        assert_eq!(c.theta_min, Some(0.5));
        let old =
            Condition::parse("noisy:q=0.1:conf=0.2-0.9:theta=0.5", &Pools::bundled()).unwrap();
        assert_eq!(old.theta_min, Some(0.5));
        assert!(Condition::parse("oracle:theta=0.5:theta_min=0.5", &Pools::bundled()).is_err());
    }

    #[test]
    fn rejects_what_it_does_not_understand() {
        for bad in [
            "robot",
            "oracle:p=2",
            "oracle:q=0.1",
            "noisy:conf=0.9-0.1",
            "noisy:q",
            "",
        ] {
            assert!(parse_conditions(bad, &Pools::bundled()).is_err(), "{bad}");
        }
    }
}
