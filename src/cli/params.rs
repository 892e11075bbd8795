//! Options shared by the subcommands that run agents and recognise recordings. Every default
//! is read from the library's own `Default`, so it is written once.

use std::path::PathBuf;

use apprentice::advisor::ChannelOptions;
use apprentice::engine::Params;
use apprentice::error::InputError;
use apprentice::fusion::Method;
use apprentice::learn::LearnParams;
use apprentice::speech::whisper::WhisperModel;
use apprentice::speech::{Backend, BackendConfig, HintChoice};
use apprentice::world::{Side, WorldParams};

/// Learning and world parameters.
#[derive(Debug, Clone, clap::Args)]
pub struct ParamArgs {
    /// Learning rate α
    #[arg(long, default_value_t = LearnParams::default().alpha)]
    pub alpha: f64,
    /// Discount factor γ
    #[arg(long, default_value_t = LearnParams::default().gamma)]
    pub gamma: f64,
    /// Exploration rate ε
    #[arg(long, default_value_t = LearnParams::default().epsilon)]
    pub epsilon: f64,
    /// Advice is followed when its confidence exceeds θmin
    #[arg(long, alias = "theta", default_value_t = LearnParams::default().theta_min)]
    pub theta_min: f64,
    /// Steps after which an episode is truncated
    #[arg(long, default_value_t = WorldParams::default().max_steps)]
    pub max_steps: u32,
    /// Strict world: every refused action is a failure
    #[arg(long)]
    pub strict: bool,
    /// Fix the cup's start side (default: drawn per episode)
    #[arg(long, value_enum)]
    pub cup: Option<Side>,
}

impl ParamArgs {
    /// The parameters, validated.
    pub fn params(&self) -> Result<Params, InputError> {
        let p = Params {
            world: WorldParams {
                max_steps: self.max_steps,
                strict: self.strict,
                start_cup: self.cup,
            },
            learn: LearnParams {
                alpha: self.alpha,
                gamma: self.gamma,
                epsilon: self.epsilon,
                theta_min: self.theta_min,
            },
        };
        p.validate()
            .map_err(|e| InputError::new("command line", e.to_string()))?;
        Ok(p)
    }
}

/// How recordings become advice: the speech recogniser, the gesture model, the fusion method.
#[derive(Debug, Clone, clap::Args)]
pub struct ChannelArgs {
    /// Speech recogniser (in scripts: for advice that names none)
    #[arg(long, value_enum, default_value_t = ChannelOptions::default().asr)]
    pub asr: Backend,
    /// How speech and gesture advice of one moment are fused
    #[arg(long, value_enum, default_value_t = ChannelOptions::default().fusion)]
    pub fusion: Method,
    #[command(flatten)]
    pub recogniser: RecogniserArgs,
    /// Gesture model, e.g. one enrolled with `gesture train --from` (default: the committed one)
    #[arg(long, visible_alias = "model")]
    pub gesture_model: Option<PathBuf>,
}

/// How the recognisers are set up beyond the environment's `APPRENTICE_*` variables.
#[derive(Debug, Clone, clap::Args)]
pub struct RecogniserArgs {
    /// Vocabulary hint for the recognisers that take one (Whisper's prompt as written, Google's
    /// phrases split at commas), instead of the lexicon's short commands
    #[arg(long, value_name = "TEXT", conflicts_with = "no_hint")]
    pub hint: Option<String>,
    /// Send no vocabulary hint
    #[arg(long)]
    pub no_hint: bool,
    /// The model of the Whisper server `--asr whisper` starts (when APPRENTICE_OPENAI_BASE_URL
    /// names none)
    #[arg(long, value_enum, default_value_t = WhisperModel::default())]
    pub whisper_model: WhisperModel,
}

impl RecogniserArgs {
    /// The recognisers' configuration: the environment's, with these options.
    pub fn config(&self) -> anyhow::Result<BackendConfig> {
        let hint = match (&self.hint, self.no_hint) {
            (_, true) => HintChoice::Off,
            (Some(t), _) if t.split(',').all(|p| p.trim().is_empty()) => {
                anyhow::bail!("--hint {t:?}: no words; use --no-hint for no hint")
            }
            (Some(t), _) => HintChoice::Text(t.clone()),
            (None, false) => HintChoice::Lexicon,
        };
        Ok(BackendConfig {
            hint,
            whisper_model: self.whisper_model,
            ..super::speech::backend_config()
        })
    }
}

impl ChannelArgs {
    pub fn options(&self) -> anyhow::Result<ChannelOptions> {
        Ok(ChannelOptions {
            asr: self.asr,
            fusion: self.fusion,
            gesture_model: self.gesture_model.clone(),
            speech_config: self.recogniser.config()?,
        })
    }
}
