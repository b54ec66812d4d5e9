//! `xsheet render`, `xsheet sync --render` and `xsheet avatar build`: frames made visible.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use xsheet::avatar::Avatar;
use xsheet::render::{render, RenderOptions, RenderTarget};
use xsheet::Animation;

/// Which avatar draws the frames, and where the render goes.
#[derive(Args, Clone)]
pub struct RenderArgs {
    /// Render to OUT: a folder (PNG frames), .png (sprite sheet), .gif, .apng, or a video
    /// (.mp4, .mkv, .mov, .webm; through ffmpeg, with the audio muxed in).
    #[arg(long, value_name = "OUT")]
    pub render: Option<PathBuf>,
    /// The avatar: a name under models/avatars/ (default, horsie) or a package folder.
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub avatar: String,
    /// No idle glances and shrugs.
    #[arg(long)]
    pub no_idle: bool,
}

/// Finds an avatar by name (in models/avatars/, see `xsheet::avatar::avatar_dirs`) or package
/// folder.
pub fn load_avatar(name: &str) -> Result<Avatar> {
    Ok(xsheet::avatar::load_avatar(name)?)
}

/// Renders an animation, with a progress bar on a terminal for long renders.
pub fn render_to(
    animation: &Animation,
    args: &RenderArgs,
    out: &Path,
    audio: Option<&Path>,
) -> Result<()> {
    let avatar = load_avatar(&args.avatar)?;
    let target = RenderTarget::from_path(out, audio)?;
    let mut options = RenderOptions::default();
    options.draw.idle = !args.no_idle;
    let total = animation.frames.len();
    let bar = (std::io::stderr().is_terminal() && total > 300).then(|| {
        let bar = indicatif::ProgressBar::new(total as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "rendering [{bar:40}] {pos}/{len} frames, {eta} left",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    render(animation, &avatar, &target, &options, &mut |done, _| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
        }
    })?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    Ok(())
}

/// `xsheet render`.
#[derive(Args)]
pub struct RenderCommand {
    /// Frames from `xsheet animate --format json` or `xsheet sync --format json`.
    #[arg(long, value_name = "FILE.json")]
    pub frames: PathBuf,
    /// The speech, to mux into a video.
    #[arg(long, value_name = "AUDIO")]
    pub audio: Option<PathBuf>,
    #[command(flatten)]
    pub render: RenderArgs,
}

/// Runs `xsheet render`.
pub fn render_command(args: RenderCommand) -> Result<()> {
    let out = args
        .render
        .render
        .clone()
        .context("give --render OUT: a folder, .png, .gif, .apng or a video file")?;
    let animation = xsheet::render::frames_from_json(&args.frames)?;
    render_to(&animation, &args.render, &out, args.audio.as_deref())
}

/// `xsheet avatar ...`.
#[derive(Subcommand)]
pub enum AvatarCommand {
    /// Build an avatar package from 8 drawings or photos (1.png ... 8.png, optionally eyes/):
    /// the 28 strips of in-betweens by optical-flow morphing.
    Build {
        /// The folder of keyframes.
        #[arg(long, value_name = "DIR")]
        keyframes: PathBuf,
        /// The package folder to write (models/avatars/NAME).
        #[arg(short, long, value_name = "DIR")]
        output: PathBuf,
        /// The avatar's name (default: the output folder's name).
        #[arg(long)]
        name: Option<String>,
    },
    /// Check an avatar package and report its size.
    Check {
        /// The package folder or name.
        avatar: String,
    },
}

/// Runs `xsheet avatar ...`.
pub fn avatar_command(cmd: AvatarCommand) -> Result<()> {
    match cmd {
        AvatarCommand::Build {
            keyframes,
            output,
            name,
        } => {
            let name = name.unwrap_or_else(|| {
                output.file_name().map_or_else(
                    || "avatar".to_string(),
                    |n| n.to_string_lossy().into_owned(),
                )
            });
            let report = xsheet::avatar::build_avatar_with(
                &keyframes,
                &output,
                &name,
                &xsheet::avatar::BuildOptions::default(),
                &mut |done, total| eprint!("\rmorphing strips: {done}/{total}"),
            )?;
            eprintln!();
            println!(
                "built {} ({} keyframes{}); {} bytes on disk, {} bytes loaded",
                output.display(),
                report.keyframes.len(),
                if report.derived_eyes {
                    ", eyes derived"
                } else {
                    ""
                },
                xsheet::avatar::package_bytes(&output)?,
                report.byte_size
            );
            Ok(())
        }
        AvatarCommand::Check { avatar } => {
            let loaded = load_avatar(&avatar)?;
            println!("{avatar}: ok, {} bytes loaded", loaded.byte_size());
            Ok(())
        }
    }
}
