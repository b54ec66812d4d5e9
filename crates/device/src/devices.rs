//! The audio devices of the default host: listing them, finding one by name, and the stream
//! configuration to open it with.

use cpal::traits::{DeviceTrait, HostTrait};
use cpal::SampleFormat;
use xsheet_core::{Error, Result};
use xsheet_decode::SAMPLE_RATE;

/// An input device and what it supports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeviceInfo {
    /// The name to open it by (for ALSA, the PCM name).
    pub name: String,
    /// Its description.
    pub description: String,
    /// Whether it is the host's default input.
    pub is_default: bool,
    /// The configurations it supports.
    pub configs: Vec<ConfigRange>,
    /// Why its configurations could not be read, if they could not.
    pub configs_error: Option<String>,
}

/// A range of supported input configurations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ConfigRange {
    /// Channels.
    pub channels: u16,
    /// Lowest rate.
    pub min_rate: u32,
    /// Highest rate.
    pub max_rate: u32,
    /// Sample format.
    pub format: SampleFormat,
}

impl std::fmt::Display for DeviceInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.name)?;
        if self.is_default {
            write!(f, " (default)")?;
        }
        if !self.description.is_empty() && self.description != self.name {
            write!(f, ": {}", self.description)?;
        }
        if let Some(e) = &self.configs_error {
            write!(f, "\n    (configurations unavailable: {e})")?;
        }
        // One line per sample format: the channel counts and rates it comes in.
        let mut formats: Vec<String> = Vec::new();
        for c in &self.configs {
            let name = c.format.to_string();
            if !formats.contains(&name) {
                formats.push(name);
            }
        }
        for name in formats {
            let of: Vec<&ConfigRange> = self
                .configs
                .iter()
                .filter(|c| c.format.to_string() == name)
                .collect();
            let ch_min = of.iter().map(|c| c.channels).min().unwrap_or(0);
            let ch_max = of.iter().map(|c| c.channels).max().unwrap_or(0);
            let lo = of.iter().map(|c| c.min_rate).min().unwrap_or(0);
            let hi = of.iter().map(|c| c.max_rate).max().unwrap_or(0);
            let channels = if ch_min == ch_max {
                format!("{ch_min} ch")
            } else {
                format!("{ch_min}-{ch_max} ch")
            };
            write!(f, "\n    {name}: {channels}, {lo}..{hi} Hz")?;
        }
        Ok(())
    }
}

pub(crate) fn cpal_error(what: &str, e: impl Into<xsheet_core::error::BoxError>) -> Error {
    Error::device(what, e)
}

/// A device error with nothing but its message.
pub(crate) fn device_message(message: String) -> Error {
    Error::Device {
        message,
        source: None,
    }
}

/// The input devices of the default host, with their supported rates and sample formats.
pub fn list_devices() -> Result<Vec<DeviceInfo>> {
    let host = cpal::default_host();
    let default_id = host.default_input_device().and_then(|d| d.id().ok());
    let devices = host
        .input_devices()
        .map_err(|e| cpal_error("listing audio input devices", e))?;
    let mut out = Vec::new();
    for d in devices {
        let id = d.id().ok();
        let name = id
            .as_ref()
            .map_or_else(|| d.to_string(), |i| i.id().to_owned());
        let description = d
            .description()
            .map(|desc| desc.name().to_owned())
            .unwrap_or_default();
        let (configs, configs_error) = match d.supported_input_configs() {
            Ok(it) => (
                it.map(|c| ConfigRange {
                    channels: c.channels(),
                    min_rate: c.min_sample_rate(),
                    max_rate: c.max_sample_rate(),
                    format: c.sample_format(),
                })
                .collect(),
                None,
            ),
            Err(e) => (Vec::new(), Some(e.to_string())),
        };
        out.push(DeviceInfo {
            is_default: id.is_some() && id == default_id,
            name,
            description,
            configs,
            configs_error,
        });
    }
    Ok(out)
}

/// Which way a device goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Direction {
    /// A capture device.
    Input,
    /// A playback device.
    Output,
}

impl Direction {
    fn word(self) -> &'static str {
        match self {
            Direction::Input => "input",
            Direction::Output => "output",
        }
    }
}

/// The device named `name` (its id, else its description), or the default one.
pub(crate) fn find_device(
    host: &cpal::Host,
    direction: Direction,
    name: Option<&str>,
) -> Result<cpal::Device> {
    let word = direction.word();
    let Some(name) = name else {
        let default = match direction {
            Direction::Input => host.default_input_device(),
            Direction::Output => host.default_output_device(),
        };
        return default.ok_or_else(|| device_message(format!("no default audio {word} device")));
    };
    let listing = |e| cpal_error(&format!("listing audio {word} devices"), e);
    let devices: Vec<cpal::Device> = match direction {
        Direction::Input => host.input_devices().map_err(listing)?.collect(),
        Direction::Output => host.output_devices().map_err(listing)?.collect(),
    };
    let mut by_description = None;
    for d in devices {
        if d.id().is_ok_and(|i| i.id() == name) {
            return Ok(d);
        }
        if by_description.is_none() && d.description().is_ok_and(|desc| desc.name() == name) {
            by_description = Some(d);
        }
    }
    by_description.ok_or_else(|| {
        device_message(format!(
            "no audio {word} device named '{name}' (`xsheet devices` lists them)"
        ))
    })
}

/// A device's name as `--device` takes it: its id, else what it calls itself.
pub(crate) fn device_name(device: &cpal::Device) -> String {
    device
        .id()
        .map(|i| i.id().to_owned())
        .unwrap_or_else(|_| device.to_string())
}

/// What a stream was asked to be, over the device's default.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Wanted {
    pub(crate) sample_rate: Option<u32>,
    pub(crate) channels: Option<u16>,
    pub(crate) sample_format: Option<SampleFormat>,
    pub(crate) buffer_frames: Option<u32>,
}

/// The stream configuration: the device's default with what was asked for over it. A device
/// with no default configuration still opens when everything is asked for; `no_default` names
/// it otherwise.
pub(crate) fn stream_config(
    default: std::result::Result<
        cpal::SupportedStreamConfig,
        impl std::error::Error + Send + Sync + 'static,
    >,
    wanted: Wanted,
    no_default: impl FnOnce() -> String,
) -> Result<(cpal::StreamConfig, SampleFormat)> {
    let (mut config, mut format) = match default {
        Ok(c) => (c.config(), c.sample_format()),
        Err(e) => {
            if wanted.sample_rate.is_none()
                || wanted.channels.is_none()
                || wanted.sample_format.is_none()
            {
                return Err(cpal_error(&no_default(), e));
            }
            (
                cpal::StreamConfig {
                    channels: 1,
                    sample_rate: SAMPLE_RATE,
                    buffer_size: cpal::BufferSize::Default,
                },
                SampleFormat::F32,
            )
        }
    };
    if let Some(r) = wanted.sample_rate {
        config.sample_rate = r;
    }
    if let Some(c) = wanted.channels {
        config.channels = c;
    }
    if let Some(f) = wanted.sample_format {
        format = f;
    }
    if let Some(b) = wanted.buffer_frames {
        config.buffer_size = cpal::BufferSize::Fixed(b);
    }
    Ok((config, format))
}
