//! Opening a session's input: a device, a WAV file at real-time pace, or pushed samples.

use xsheet_core::Error;
use xsheet_device::{Capture, CaptureConfig, Pusher};

use super::LiveSource;

pub(super) fn open_input(
    source: &LiveSource,
    capture: CaptureConfig,
    push_rate: u32,
    queue_seconds: Option<f64>,
) -> Result<(Capture, Option<Pusher>), Error> {
    // Capture chunks are about 10 ms.
    let chunks = |default: f64| (queue_seconds.unwrap_or(default) * 100.0).ceil().max(1.0) as usize;
    match source {
        LiveSource::File(path) => Ok((
            Capture::from_file_paced_with(path, None, chunks(0.5))?,
            None,
        )),
        LiveSource::Device(name) => {
            let mut config = CaptureConfig {
                device: name.clone(),
                ..capture
            };
            if queue_seconds.is_some() {
                config.queue_chunks = chunks(0.5);
            }
            Ok((Capture::open_with(&config)?, None))
        }
        LiveSource::Pushed => {
            let (input, pusher) = Capture::pushed(push_rate, chunks(30.0))?;
            Ok((input, Some(pusher)))
        }
    }
}
