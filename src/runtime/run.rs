//! The runner: one clock for frames, temperature records and sensor
//! changes, driving the [`Controller`] and the [`Monitor`].
//!
//! Frames are sent at exactly the times the tables give (each frame one
//! frame period after the one before); the monitor's timer and the
//! sensor's change times are separate events in the same queue and never
//! shift a frame. At an instant with both, the frame is sent first and the
//! monitor's records follow.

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

/// When a run ends.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEnd {
    /// The last instant (µs, inclusive).
    pub at_us: u64,
    /// What ending there is called (e.g. "end of trace").
    pub reason: String,
    /// End as soon as the controller stops walking; otherwise the monitor
    /// goes on until `at_us` (a replay keeps logging temperature and smoke
    /// after the robot has stopped).
    pub when_stopped: bool,
}

/// Runs until `end`, or until the output asks to stop.
pub fn run(
    controller: &mut Controller<'_>,
    sensors: &mut dyn SensorSource,
    servos: &mut dyn ServoOutput,
    log: &mut dyn EventSink,
    end: &RunEnd,
) -> Result<RunSummary, RunError> {
    let end_us = end.at_us;
    let mut stopped = false;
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
        if next_frame == Some(t) {
            match controller.step(t, &reading, log)? {
                Some(frame) => {
                    frames += 1;
                    next_frame = Some(t + u64::from(frame.period_us));
                    let flow = servos.send(t, &frame)?;
                    monitor.observe(t, &reading, log)?;
                    if let Flow::Stop(reason) = flow {
                        log.record(&Event::End {
                            time_ms: ms(t),
                            reason: reason.clone(),
                        })?;
                        return Ok(summary(t, reason, frames, false));
                    }
                }
                None => {
                    monitor.observe(t, &reading, log)?;
                    stopped = true;
                    next_frame = None;
                    if end.when_stopped {
                        let reason = "the controller stopped: no gait can move".to_string();
                        log.record(&Event::End {
                            time_ms: ms(t),
                            reason: reason.clone(),
                        })?;
                        return Ok(summary(t, reason, frames, true));
                    }
                }
            }
        } else {
            monitor.observe(t, &reading, log)?;
        }
    }
    log.record(&Event::End {
        time_ms: ms(end_us),
        reason: end.reason.clone(),
    })?;
    Ok(summary(end_us, end.reason.clone(), frames, stopped))
}
