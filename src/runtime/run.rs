//! The runner: one clock for frames, temperature records and sensor
//! changes, driving the [`Controller`] and the [`Monitor`].
//!
//! Frames are sent at exactly the times the tables give (each frame one
//! frame period after the one before); the monitor's timer and the
//! sensor's change times are separate events in the same queue and never
//! shift a frame. At an instant with several events, the monitor's records
//! are logged before the frame's.

use super::controller::Controller;
use super::monitor::Monitor;
use super::{Event, EventSink, Flow, RunError, SensorSource, ServoOutput, ms};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// When it ended (µs).
    pub end_us: u64,
    /// Why.
    pub reason: String,
    /// Frames sent.
    pub frames: u64,
    /// True when the controller stopped (no gait could move).
    pub stopped: bool,
}

/// Runs until `end_us` (inclusive), until the output asks to stop, or
/// until the controller stops. `end_reason` names the end at `end_us`
/// (e.g. "end of trace").
pub fn run(
    controller: &mut Controller<'_>,
    sensors: &mut dyn SensorSource,
    servos: &mut dyn ServoOutput,
    log: &mut dyn EventSink,
    end_us: u64,
    end_reason: &str,
) -> Result<RunSummary, RunError> {
    let mut monitor = Monitor::new(controller.policy().temperature_period_ms);
    let mut next_frame: Option<u64> = Some(0);
    let mut frames = 0u64;
    let mut now = 0u64;
    let summary = |end_us: u64, reason: String, frames: u64, stopped: bool| RunSummary {
        end_us,
        reason,
        frames,
        stopped,
    };
    loop {
        let change = sensors.next_change_after(now);
        let candidates = [next_frame, Some(monitor.next_temperature_us()), change];
        let Some(t) = candidates.into_iter().flatten().min() else {
            break;
        };
        if t > end_us {
            break;
        }
        now = t;
        let reading = sensors.read(t)?;
        // The monitor first: a smoke alarm is logged before a frame of the
        // same instant, but its handling takes no frame time.
        monitor.observe(t, &reading, log)?;
        if next_frame == Some(t) {
            match controller.step(t, &reading, log)? {
                Some(frame) => {
                    frames += 1;
                    next_frame = Some(t + u64::from(frame.period_us));
                    if let Flow::Stop(reason) = servos.send(t, &frame)? {
                        log.record(&Event::End {
                            time_ms: ms(t),
                            reason: reason.clone(),
                        })?;
                        return Ok(summary(t, reason, frames, false));
                    }
                }
                None => {
                    let reason = "the controller stopped: no gait can move".to_string();
                    log.record(&Event::End {
                        time_ms: ms(t),
                        reason: reason.clone(),
                    })?;
                    return Ok(summary(t, reason, frames, true));
                }
            }
        }
    }
    log.record(&Event::End {
        time_ms: ms(end_us),
        reason: end_reason.to_string(),
    })?;
    Ok(summary(end_us, end_reason.to_string(), frames, false))
}
