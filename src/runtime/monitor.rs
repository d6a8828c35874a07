//! Temperature and smoke monitoring, independent of walking (the paper's
//! LabVIEW front panel: a thermometer updated every 0.5 s and the red smoke
//! LED). The runner schedules it on its own timer, so it never moves a
//! frame.

use super::{Event, EventSink, Reading, RunError, ms};

/// The monitor's state: the alarm and the next temperature record.
#[derive(Debug, Clone, PartialEq)]
pub struct Monitor {
    period_us: u64,
    next_temperature_us: u64,
    alarm: bool,
}

impl Monitor {
    /// A monitor reporting temperature every `period_ms`, the first record
    /// at time 0, with the alarm off.
    pub fn new(period_ms: u32) -> Monitor {
        Monitor {
            period_us: u64::from(period_ms.max(1)) * 1000,
            next_temperature_us: 0,
            alarm: false,
        }
    }

    /// When the next temperature record is due (µs).
    pub fn next_temperature_us(&self) -> u64 {
        self.next_temperature_us
    }

    /// True while the smoke alarm is on.
    pub fn alarm(&self) -> bool {
        self.alarm
    }

    /// Looks at a reading taken at `t_us`: raises or clears the smoke alarm
    /// on a change, and writes the temperature when its record is due.
    pub fn observe(
        &mut self,
        t_us: u64,
        reading: &Reading,
        log: &mut dyn EventSink,
    ) -> Result<(), RunError> {
        if reading.smoke != self.alarm {
            self.alarm = reading.smoke;
            log.record(&Event::Smoke {
                time_ms: ms(t_us),
                alarm: self.alarm,
                red_led: self.alarm,
            })?;
        }
        if t_us >= self.next_temperature_us {
            log.record(&Event::Temperature {
                time_ms: ms(t_us),
                temperature_c: reading.temperature_c,
            })?;
            while self.next_temperature_us <= t_us {
                self.next_temperature_us += self.period_us;
            }
        }
        Ok(())
    }
}
