//! Video through `ffmpeg`, run as an external program: raw RGBA frames on its standard input,
//! the audio muxed in.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use xsheet_core::{Error, Location};

/// How a video is encoded, chosen by the file's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Codec {
    /// H.264 and AAC (`.mp4`, `.mkv`, `.mov`).
    H264,
    /// VP9 and Opus (`.webm`).
    Vp9,
}

/// A running ffmpeg that takes frames.
pub(crate) struct Encoder {
    child: Child,
    stderr: Option<std::thread::JoinHandle<String>>,
    out: PathBuf,
}

fn io_at(path: &Path, message: String) -> Error {
    Error::Io {
        at: Location {
            file: Some(path.to_path_buf()),
            line: None,
        },
        source: std::io::Error::other(message),
    }
}

/// The arguments after `ffmpeg`, for `w × h` frames at `fps` lasting `duration` seconds in all.
#[allow(clippy::too_many_arguments)]
pub(crate) fn arguments(
    w: u32,
    h: u32,
    fps: f64,
    frames: usize,
    duration: f64,
    audio: Option<&Path>,
    codec: Codec,
    out: &Path,
) -> Vec<String> {
    let mut a: Vec<String> = [
        "-hide_banner",
        "-nostdin",
        "-loglevel",
        "error",
        "-y",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgba",
        "-s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(format!("{w}x{h}"));
    a.push("-framerate".into());
    a.push(fps_arg(fps));
    a.extend(["-i".into(), "-".into()]);
    if let Some(audio) = audio {
        a.extend(["-i".into(), audio.display().to_string()]);
    }
    // yuv420p needs even sides; hold the last frame when the audio runs longer.
    let video_len = frames as f64 / fps;
    let mut filters = vec!["pad=ceil(iw/2)*2:ceil(ih/2)*2".to_string()];
    if duration > video_len + 1e-6 {
        filters.push(format!(
            "tpad=stop_mode=clone:stop_duration={:.6}",
            duration - video_len
        ));
    }
    a.extend(["-map".into(), "0:v:0".into()]);
    a.extend(["-vf".into(), filters.join(",")]);
    match codec {
        Codec::H264 => a.extend(
            [
                "-c:v", "libx264", "-preset", "medium", "-crf", "18", "-pix_fmt", "yuv420p",
            ]
            .map(String::from),
        ),
        Codec::Vp9 => a.extend(
            [
                "-c:v",
                "libvpx-vp9",
                "-b:v",
                "0",
                "-crf",
                "32",
                "-pix_fmt",
                "yuv420p",
            ]
            .map(String::from),
        ),
    }
    if audio.is_some() {
        a.extend(["-map".into(), "1:a:0".into()]);
        // Pad the audio with silence when the video runs longer; 48 kHz keeps the audio's
        // frames (1024 samples for AAC) well under one video frame.
        a.extend(["-af".into(), "apad".into(), "-ar".into(), "48000".into()]);
        match codec {
            Codec::H264 => a.extend(["-c:a", "aac", "-b:a", "128k"].map(String::from)),
            Codec::Vp9 => a.extend(["-c:a", "libopus", "-b:a", "96k"].map(String::from)),
        }
    }
    a.extend(["-t".into(), format!("{duration:.6}")]);
    if out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mp4") || e.eq_ignore_ascii_case("mov"))
    {
        a.extend(["-movflags".into(), "+faststart".into()]);
    }
    a.push(out.display().to_string());
    a
}

/// The frame rate as ffmpeg reads it: exact for whole numbers and the NTSC rates.
fn fps_arg(fps: f64) -> String {
    for (n, d) in [(24000u32, 1001u32), (30000, 1001), (60000, 1001)] {
        if (fps - f64::from(n) / f64::from(d)).abs() < 1e-3 {
            return format!("{n}/{d}");
        }
    }
    if fps.fract() == 0.0 {
        format!("{}", fps as u64)
    } else {
        format!("{fps}")
    }
}

impl Encoder {
    /// Starts `ffmpeg` writing `out` (the caller's temporary name) with these arguments.
    pub(crate) fn start(ffmpeg: &Path, args: &[String], out: &Path) -> Result<Encoder, Error> {
        let mut child = Command::new(ffmpeg)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                io_at(
                    out,
                    if e.kind() == std::io::ErrorKind::NotFound {
                        format!(
                            "cannot write video: '{}' not found (install ffmpeg, e.g. apt-get install ffmpeg)",
                            ffmpeg.display()
                        )
                    } else {
                        format!("cannot start '{}': {e}", ffmpeg.display())
                    },
                )
            })?;
        let stderr = child.stderr.take().map(|mut s| {
            std::thread::spawn(move || {
                let mut text = String::new();
                let _ = s.read_to_string(&mut text);
                text
            })
        });
        Ok(Encoder {
            child,
            stderr,
            out: out.to_path_buf(),
        })
    }

    /// Sends one RGBA frame.
    pub(crate) fn frame(&mut self, rgba: &[u8]) -> Result<(), Error> {
        let Some(stdin) = self.child.stdin.as_mut() else {
            return Err(io_at(&self.out, "ffmpeg's input is closed".into()));
        };
        if let Err(e) = stdin.write_all(rgba) {
            let message = self.fail_message();
            return Err(io_at(
                &self.out,
                format!("ffmpeg stopped taking frames ({e}){message}"),
            ));
        }
        Ok(())
    }

    /// Closes the input and waits for ffmpeg to finish the file.
    pub(crate) fn finish(mut self) -> Result<(), Error> {
        drop(self.child.stdin.take());
        let status = self
            .child
            .wait()
            .map_err(|e| io_at(&self.out, format!("waiting for ffmpeg: {e}")))?;
        let stderr = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if status.success() {
            Ok(())
        } else {
            Err(io_at(
                &self.out,
                format!("ffmpeg failed ({status}): {}", last_lines(&stderr)),
            ))
        }
    }

    fn fail_message(&mut self) -> String {
        drop(self.child.stdin.take());
        let _ = self.child.wait();
        let stderr = self
            .stderr
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_default();
        if stderr.trim().is_empty() {
            String::new()
        } else {
            format!(": {}", last_lines(&stderr))
        }
    }
}

impl Drop for Encoder {
    fn drop(&mut self) {
        // A render that failed half way: stop this ffmpeg (only ours, by its own handle).
        if self.child.stdin.is_some() {
            drop(self.child.stdin.take());
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

fn last_lines(text: &str) -> String {
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    lines[lines.len().saturating_sub(3)..].join(" / ")
}

/// The length of an audio file in seconds: read from the header of a PCM WAV, else asked of
/// `ffprobe` (next to `ffmpeg`).
pub(crate) fn audio_duration(path: &Path, ffmpeg: &Path) -> Result<f64, Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::from(e).in_file(path))?;
    if let Some(d) = wav_duration(&bytes) {
        return Ok(d);
    }
    let ffprobe = ffmpeg.with_file_name(
        ffmpeg
            .file_name()
            .and_then(|n| n.to_str())
            .map_or("ffprobe".to_string(), |n| n.replace("ffmpeg", "ffprobe")),
    );
    let out = Command::new(&ffprobe)
        .args([
            "-v",
            "error",
            "-show_entries",
            "format=duration",
            "-of",
            "csv=p=0",
        ])
        .arg(path)
        .output()
        .map_err(|e| {
            io_at(
                path,
                format!("not a WAV file, and cannot run ffprobe to read it: {e}"),
            )
        })?;
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse::<f64>()
        .map_err(|_| io_at(path, "ffprobe could not read this audio file".into()))
}

/// The duration of a RIFF WAVE file from its `fmt ` and `data` chunks.
pub(crate) fn wav_duration(b: &[u8]) -> Option<f64> {
    if b.len() < 12 || &b[0..4] != b"RIFF" || &b[8..12] != b"WAVE" {
        return None;
    }
    let mut pos = 12;
    let mut byte_rate = None;
    while pos + 8 <= b.len() {
        let id = &b[pos..pos + 4];
        let size = u32::from_le_bytes([b[pos + 4], b[pos + 5], b[pos + 6], b[pos + 7]]) as usize;
        let body = pos + 8;
        if id == b"fmt " && body + 12 <= b.len() {
            byte_rate = Some(u32::from_le_bytes([
                b[body + 8],
                b[body + 9],
                b[body + 10],
                b[body + 11],
            ]));
        }
        if id == b"data" {
            let rate = f64::from(byte_rate.filter(|r| *r > 0)?);
            // A streamed WAV may say 0 or too much; take what is there.
            let len = size.min(b.len() - body);
            return Some(len as f64 / rate);
        }
        pos = body + size + (size & 1);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wav_header_gives_duration() {
        let mut b = Vec::new();
        b.extend_from_slice(b"RIFF");
        b.extend_from_slice(&0u32.to_le_bytes());
        b.extend_from_slice(b"WAVEfmt ");
        b.extend_from_slice(&16u32.to_le_bytes());
        b.extend_from_slice(&1u16.to_le_bytes()); // PCM
        b.extend_from_slice(&1u16.to_le_bytes()); // mono
        b.extend_from_slice(&16000u32.to_le_bytes());
        b.extend_from_slice(&32000u32.to_le_bytes());
        b.extend_from_slice(&2u16.to_le_bytes());
        b.extend_from_slice(&16u16.to_le_bytes());
        b.extend_from_slice(b"data");
        b.extend_from_slice(&16000u32.to_le_bytes());
        b.extend(std::iter::repeat_n(0u8, 16000));
        assert_eq!(wav_duration(&b), Some(0.5));
        assert_eq!(wav_duration(b"nonsense"), None);
    }

    #[test]
    fn fps_is_exact() {
        assert_eq!(fps_arg(30.0), "30");
        assert_eq!(fps_arg(29.97), "30000/1001");
        assert_eq!(fps_arg(12.5), "12.5");
    }
}
