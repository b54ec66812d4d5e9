//! `xsheet models`: which recogniser models are installed, and installing one.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};

use xsheet::whisper::ggml::FileType;
use xsheet::whisper::models;

/// `xsheet models` arguments.
#[derive(Args)]
pub struct ModelsArgs {
    #[command(subcommand)]
    command: Option<ModelsCommand>,
}

#[derive(Subcommand)]
enum ModelsCommand {
    /// List the installed models (the default).
    List,
    /// Convert a CTranslate2 Whisper model folder (model.bin, vocabulary.txt) and install it.
    Install {
        /// The folder holding model.bin and vocabulary.txt.
        #[arg(long, value_name = "DIR")]
        from: PathBuf,
        /// The model's name: tiny.en or base.
        #[arg(long, default_value = "tiny.en")]
        name: String,
        /// The type of its matrices: q8_0 (default), f16 or f32.
        #[arg(long = "type", default_value = "q8_0")]
        ftype: String,
    },
}

/// Runs `xsheet models`.
pub fn models(args: ModelsArgs) -> Result<()> {
    match args.command.unwrap_or(ModelsCommand::List) {
        ModelsCommand::List => {
            let dir = models::models_dir();
            println!(
                "Whisper models in {} (XSHEET_MODELS overrides):",
                dir.display()
            );
            let installed = models::installed();
            if installed.is_empty() {
                println!("  none: {}", models::INSTALL_HINT);
            }
            for m in installed {
                let what = match &m.hparams {
                    Ok(h) => format!(
                        "{} layers, width {}, {} vocabulary, {}",
                        h.n_audio_layer,
                        h.n_audio_state,
                        h.n_vocab,
                        h.ftype.name()
                    ),
                    Err(e) => format!("unreadable: {e}"),
                };
                println!(
                    "  {}  {:.1} MB  {what}",
                    m.path
                        .file_name()
                        .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                    m.bytes as f64 / 1e6
                );
            }
            for name in models::ModelName::ALL {
                let state = match models::find(name) {
                    Ok(path) => format!("installed ({})", path.display()),
                    Err(_) => "not installed".to_string(),
                };
                println!("{name}: {state}");
            }
            Ok(())
        }
        ModelsCommand::Install { from, name, ftype } => {
            let name: models::ModelName = name.parse()?;
            let ftype: FileType = ftype.parse()?;
            let path = models::install_from_ct2(&from, name, ftype)?;
            println!(
                "installed Whisper {name} ({}) at {}",
                ftype.name(),
                path.display()
            );
            Ok(())
        }
    }
}
