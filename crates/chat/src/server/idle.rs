//! Idle frames between messages: the avatars at rest blink, glance and shrug.

use std::sync::Arc;
use std::time::Duration;

use xsheet_core::{Eyes, Frame, Key, Phone};

use super::flow::{broadcast, frame_text};
use super::hub::Hub;

/// How far ahead idle frames are sent.
const IDLE_AHEAD_MS: f64 = 2000.0;

/// An idle frame: the avatar at rest (keyframe 1, a pause, no emotion) at stream frame
/// `index`; its eyes blink for 4 frames (half, closed, closed, half) once in every 4 s, at a
/// place in the middle half of each 4 s that varies from one to the next (blinks 2 to 6 s
/// apart, "at irregular intervals", METHOD.md 6.3).
pub(super) fn idle_frame(index: u32, fps: f64) -> Frame {
    let rest = Key::REST;
    let period = (4.0 * fps).round().max(8.0) as u32;
    let slot = index / period;
    // In the middle half of its 4 s, so two blinks are at least 2 s apart.
    let at = period / 4 + (slot.wrapping_mul(2_654_435_761) >> 8) % (period / 2);
    let into = index % period;
    let eyes = if into >= at && into < at + 4 {
        if into == at || into == at + 3 {
            Eyes::Half
        } else {
            Eyes::Blink
        }
    } else {
        Eyes::Open
    };
    Frame {
        index,
        from: rest,
        to: rest,
        offset: 0,
        phone: Phone::Pau,
        phone_index: 0,
        eyes,
        emotion: None,
    }
}

/// Every 250 ms, for every participant whose avatar is not speaking, the idle frames of the
/// next seconds that change what shows (a blink, a glance, a shrug and their ends) go to every
/// page of the room.
pub(super) async fn idle_loop(hub: Arc<Hub>) {
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    let mut stop = hub.stop.clone();
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = stop.changed() => return,
        }
        let now_ms = hub.now_ms();
        let lead_ms = hub.lead.as_secs_f64() * 1000.0;
        let mut rooms = hub.rooms();
        for r in rooms.values_mut() {
            let mut batch = Vec::new();
            for (pid, p) in r.participants.iter_mut() {
                let Some(assets) = hub.avatars.get(&p.avatar) else {
                    continue;
                };
                let from = p
                    .idle_until_ms
                    .max(p.busy_until_ms)
                    .max(now_ms + lead_ms.min(200.0));
                let to = now_ms + IDLE_AHEAD_MS;
                if to <= from {
                    continue;
                }
                let period = 1000.0 / hub.fps;
                let first = (from / period).ceil() as u32;
                let last = (to / period).floor() as u32;
                if p.busy_until_ms > p.idle_until_ms {
                    // After speech, the rest pose is drawn again first.
                    p.idle_last = None;
                }
                for i in first..=last {
                    let f = idle_frame(i, hub.fps);
                    let look = xsheet_view::look(&assets.avatar, hub.fps, hub.draw, &f);
                    let key = (
                        f.eyes as u8,
                        look.idle.map_or(0, |s| s.idle.kind as u8 + 1),
                        look.pose,
                        look.idle.map_or(0, |s| s.lift_px),
                    );
                    if p.idle_last != Some(key) {
                        p.idle_last = Some(key);
                        batch.push(frame_text(
                            &hub,
                            &assets.avatar,
                            *pid,
                            None,
                            &f,
                            0.0,
                            now_ms,
                        ));
                    }
                }
                p.idle_until_ms = (f64::from(last) + 1.0) * period;
            }
            if !batch.is_empty() {
                let n = batch.len() as u64;
                broadcast(&hub, r, Arc::new(batch), n);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn idle_frames_blink_once_in_every_four_seconds() {
        let fps = 30.0;
        let frames: Vec<Frame> = (0..30 * 40).map(|i| idle_frame(i, fps)).collect();
        assert!(frames
            .iter()
            .all(|f| f.phone.is_pause() && f.emotion.is_none() && f.from == Key::REST));
        let starts: Vec<u32> = frames
            .windows(2)
            .filter(|w| w[0].eyes == Eyes::Open && w[1].eyes != Eyes::Open)
            .map(|w| w[1].index)
            .collect();
        assert_eq!(starts.len(), 10, "{starts:?}");
        let gaps: Vec<u32> = starts.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().any(|g| *g != gaps[0]), "regular: {gaps:?}");
        // Half, closed, closed, half.
        let s = starts[0] as usize;
        let eyes: Vec<Eyes> = frames[s..s + 5].iter().map(|f| f.eyes).collect();
        assert_eq!(
            eyes,
            [Eyes::Half, Eyes::Blink, Eyes::Blink, Eyes::Half, Eyes::Open]
        );
    }
}
