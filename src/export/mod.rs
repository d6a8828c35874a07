//! Lookup-table exporters: one per format behind one trait, and the export
//! job that writes them with a manifest.
//!
//! Serialising ([`Exporter::serialize`]) is kept apart from writing
//! ([`crate::io::atomic`]). Every exporter reads the same
//! [`EncodedTable`]: the gait table plus its integer encoding in the chosen
//! units and the servo pulses, so every format carries the same integers.

pub mod binary;
pub mod board;
pub mod c_header;
pub mod csv;
pub mod job;
pub mod json;
pub mod keyframe;
pub mod keys;
pub mod set;

use nalgebra::Point3;

use spider_table::{FrameRecord, JOINTS, ValueUnit};

use crate::kinematics::foot_leg;
use crate::robot::servo::{PulseOutOfRange, angle_from_pulse_rad, pulse_us};
use crate::robot::{LegId, Robot};
use crate::table::GaitTable;
use crate::units::{deg_to_rad, rad_to_deg};

pub use job::{ExportOptions, Exported, GaitSource, JobError, Manifest, export};
pub use set::{SetError, SetManifest};

/// Why a table cannot be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// A frame has no joint angles for a leg (the gait fails its check).
    #[error(
        "gait '{gait}' frame {frame}: {leg} has no joint angles (foot out of reach); fix the gait first"
    )]
    MissingAngles {
        /// Gait.
        gait: String,
        /// Frame.
        frame: usize,
        /// Leg.
        leg: LegId,
    },
    /// A joint angle needs a pulse outside its servo's range.
    #[error("gait '{gait}' frame {frame}: {source}")]
    Pulse {
        /// Gait.
        gait: String,
        /// Frame.
        frame: usize,
        /// The mapping failure.
        source: PulseOutOfRange,
    },
    /// A serialiser failed (writing into memory; not expected).
    #[error("gait '{gait}': cannot serialise: {message}")]
    Serialise {
        /// Gait.
        gait: String,
        /// Why.
        message: String,
    },
    /// No keyframes meet the bound.
    #[error("{source}")]
    Keyframes {
        /// Gait.
        gait: String,
        /// Why.
        source: keyframe::KeyframeError,
    },
    /// The binary encoder refused the table.
    #[error("gait '{gait}': {source}")]
    Encode {
        /// Gait.
        gait: String,
        /// Why.
        source: spider_table::EncodeError,
    },
    /// A header field does not fit its binary field (e.g. a frame period
    /// beyond 4294967295 µs).
    #[error("gait '{gait}': its {field} of {value} does not fit the table's 32-bit field")]
    FieldRange {
        /// Gait.
        gait: String,
        /// The field and its unit.
        field: &'static str,
        /// The value that does not fit.
        value: f64,
    },
}

/// The output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Format {
    /// CSV for LabVIEW and spreadsheets.
    Csv,
    /// The JSON gait table plus `pwm_us`.
    Json,
    /// C header for microcontrollers.
    CHeader,
    /// Checksummed binary for loading into memory.
    Binary,
    /// Compact keyframe table as a C header (`NAME.keys.h`).
    KeysHeader,
    /// Compact keyframe table as a binary table, version 4 (`NAME.keys.bin`).
    KeysBinary,
}

impl Format {
    /// Every format, in manifest order.
    pub const ALL: [Format; 4] = [Format::Csv, Format::Json, Format::CHeader, Format::Binary];

    /// The compact keyframe formats.
    pub const KEYS: [Format; 2] = [Format::KeysHeader, Format::KeysBinary];

    /// Every format, the default four and the compact two.
    pub const EVERY: [Format; 6] = [
        Format::Csv,
        Format::Json,
        Format::CHeader,
        Format::Binary,
        Format::KeysHeader,
        Format::KeysBinary,
    ];

    /// `csv`, `json`, `c`, `bin`, `keys-h` or `keys-bin`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Json => "json",
            Format::CHeader => "c",
            Format::Binary => "bin",
            Format::KeysHeader => "keys-h",
            Format::KeysBinary => "keys-bin",
        }
    }

    /// True for the compact keyframe formats.
    pub fn is_keys(self) -> bool {
        Format::KEYS.contains(&self)
    }

    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Json => "json",
            Format::CHeader => "h",
            Format::Binary => "bin",
            Format::KeysHeader => "keys.h",
            Format::KeysBinary => "keys.bin",
        }
    }
}

/// A gait table with its integer encoding (what every exporter writes).
#[derive(Debug, Clone, PartialEq)]
pub struct EncodedTable<'a> {
    /// The table.
    pub table: &'a GaitTable,
    /// Units of [`Self::values`].
    pub units: ValueUnit,
    /// Per frame, the 12 joints (L11 … L43) as integers in `units`.
    pub values: Vec<[i32; JOINTS]>,
    /// Per frame, the 12 servo pulses (µs), always computed.
    pub pwm_us: Vec<[u16; JOINTS]>,
    /// PWM channel of each joint.
    pub channels: [u8; JOINTS],
    /// Per frame, the binary table's frame record.
    pub records: Vec<FrameRecord>,
    /// Gait id of the binary header.
    pub gait_id: u16,
    /// Frame period (µs) of the integer tables.
    pub frame_period_us: u32,
    /// Stride (µm) of the integer tables.
    pub stride_um: u32,
    /// Turn per cycle (µrad, counter-clockwise positive) of the integer
    /// tables: 0 for a straight gait.
    pub turn_urad: i32,
    /// The binary table in these units.
    pub binary: Vec<u8>,
    /// CRC-32 of the binary table (its last four bytes; named in the C
    /// header).
    pub binary_crc32: u32,
    /// The compact keyframe form, when a keys format is exported.
    pub keys: Option<keys::KeysEncoding>,
}

/// Encodes a table: pulses through the servo calibration (errors, never
/// clamps) and integer angles in `units`.
pub fn encode<'a>(
    robot: &Robot,
    table: &'a GaitTable,
    units: ValueUnit,
) -> Result<EncodedTable<'a>, ExportError> {
    let mut values = Vec::with_capacity(table.frames.len());
    let mut pwm = Vec::with_capacity(table.frames.len());
    for f in &table.frames {
        let mut v = [0i32; JOINTS];
        let mut p = [0u16; JOINTS];
        for leg in LegId::ALL {
            let Some(q) = f.joints_rad[leg.index()] else {
                return Err(ExportError::MissingAngles {
                    gait: table.gait_name.clone(),
                    frame: f.index,
                    leg,
                });
            };
            for (j, (servo, qj)) in robot.leg(leg).servo.iter().zip(q).enumerate() {
                let k = leg.index() * 3 + j;
                p[k] = pulse_us(servo, leg, j + 1, qj).map_err(|source| ExportError::Pulse {
                    gait: table.gait_name.clone(),
                    frame: f.index,
                    source,
                })?;
                v[k] = match units {
                    ValueUnit::PwmMicroseconds => i32::from(p[k]),
                    ValueUnit::CentiDegrees => (rad_to_deg(qj) * 100.0).round() as i32,
                    ValueUnit::TenThousandthRadians => (qj * 10_000.0).round() as i32,
                };
            }
        }
        values.push(v);
        pwm.push(p);
    }
    let channels: [u8; JOINTS] = std::array::from_fn(|k| robot.legs[k / 3].servo[k % 3].channel);
    let gait_id = spider_table::gait_id(&table.gait_name);
    let records = table.frame_records();
    let frame_period_us = header_field(table, "frame period (us)", table.frame_period_ms * 1000.0)?;
    let stride_um = header_field(table, "stride (um)", table.stride_mm * 1000.0)?;
    // Less than a full circle per cycle, so it fits an i32.
    let turn_urad = (table.turn_rad() * 1e6).round() as i32;
    let header = spider_table::EncodeHeader {
        gait_id,
        name: &table.gait_name,
        units,
        frame_period_us,
        stride_um,
        turn_urad,
        channels,
    };
    let mut binary = vec![0; spider_table::encoded_len_for(&header, values.len(), true)];
    spider_table::encode_into(&header, &values, Some(&records), &mut binary).map_err(|source| {
        ExportError::Encode {
            gait: table.gait_name.clone(),
            source,
        }
    })?;
    let binary_crc32 = spider_table::crc32(&binary[..binary.len() - spider_table::CRC_SIZE]);
    Ok(EncodedTable {
        table,
        units,
        values,
        pwm_us: pwm,
        channels,
        records,
        gait_id,
        frame_period_us,
        stride_um,
        turn_urad,
        binary,
        binary_crc32,
        keys: None,
    })
}

/// `value` rounded to a whole number for a `u32` header field (a frame
/// period in µs, at least 1; a stride in µm), or why it does not fit.
fn header_field(table: &GaitTable, field: &'static str, value: f64) -> Result<u32, ExportError> {
    let least = if field.starts_with("frame period") {
        1.0
    } else {
        0.0
    };
    // `max` takes the number of a NaN and a number: test the value itself.
    let rounded = value.round().max(least);
    if value.is_finite() && rounded <= f64::from(u32::MAX) {
        Ok(rounded as u32)
    } else {
        Err(ExportError::FieldRange {
            gait: table.gait_name.clone(),
            field,
            value,
        })
    }
}

/// The joint angle (rad) an encoded value commands.
pub fn decode_angle_rad(robot: &Robot, units: ValueUnit, joint: usize, value: i32) -> f64 {
    let leg = &robot.legs[joint / 3];
    match units {
        ValueUnit::PwmMicroseconds => angle_from_pulse_rad(&leg.servo[joint % 3], f64::from(value)),
        ValueUnit::CentiDegrees => deg_to_rad(f64::from(value) / 100.0),
        ValueUnit::TenThousandthRadians => f64::from(value) / 10_000.0,
    }
}

/// What the integer encoding costs in accuracy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantisation {
    /// Largest |decoded − intended| joint angle (°).
    pub max_joint_error_deg: f64,
    /// Largest distance (mm) between FK of the decoded angles (less any
    /// sag offset) and the intended foot.
    pub max_foot_error_mm: f64,
}

/// Measures the quantisation error of an encoded table.
pub fn quantisation(robot: &Robot, enc: &EncodedTable<'_>) -> Quantisation {
    let mut q_err: f64 = 0.0;
    let mut p_err: f64 = 0.0;
    for (f, values) in enc.table.frames.iter().zip(&enc.values) {
        for leg in LegId::ALL {
            let l = robot.leg(leg);
            let Some(q) = f.joints_rad[leg.index()] else {
                continue;
            };
            let decoded: [f64; 3] = std::array::from_fn(|j| {
                decode_angle_rad(
                    robot,
                    enc.units,
                    leg.index() * 3 + j,
                    values[leg.index() * 3 + j],
                )
            });
            for j in 0..3 {
                q_err = q_err.max(rad_to_deg((decoded[j] - q[j]).abs()));
            }
            // A sag-compensated command lands on the foot less its offset.
            let offset = f.sag_offset_rad.map_or([0.0; 3], |o| o[leg.index()]);
            let decoded_planned: [f64; 3] = std::array::from_fn(|j| decoded[j] - offset[j]);
            let intended: Point3<f64> = l.leg_from_body_point(&f.feet_body_mm[leg.index()]);
            p_err = p_err.max((foot_leg(l, &decoded_planned) - intended).norm());
        }
    }
    Quantisation {
        max_joint_error_deg: q_err,
        max_foot_error_mm: p_err,
    }
}

/// One output format.
pub trait Exporter {
    /// The format written.
    fn format(&self) -> Format;
    /// The file's bytes.
    fn serialize(&self, table: &EncodedTable<'_>) -> Result<Vec<u8>, ExportError>;
    /// Bytes of the table data proper (what a controller must hold in
    /// memory), for the memory report.
    fn payload_bytes(&self, table: &EncodedTable<'_>) -> usize;
}

/// The exporter for a format; `delimiter` and `numeric` are the CSV's
/// (see [`csv::CsvExporter`]).
pub fn exporter(format: Format, delimiter: u8, numeric: bool) -> Box<dyn Exporter> {
    match format {
        Format::Csv => Box::new(csv::CsvExporter { delimiter, numeric }),
        Format::Json => Box::new(json::JsonExporter),
        Format::CHeader => Box::new(c_header::CHeaderExporter),
        Format::Binary => Box::new(binary::BinaryExporter),
        Format::KeysHeader => Box::new(keys::KeysHeaderExporter),
        Format::KeysBinary => Box::new(keys::KeysBinaryExporter),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{planned, shipped_robot};

    const UNITS: [ValueUnit; 3] = [
        ValueUnit::PwmMicroseconds,
        ValueUnit::CentiDegrees,
        ValueUnit::TenThousandthRadians,
    ];

    /// Names, extensions and the compact pair: six formats, each its own.
    #[test]
    fn formats_are_named_and_each_has_its_exporter() {
        let names = Format::EVERY.map(Format::name);
        assert_eq!(names, ["csv", "json", "c", "bin", "keys-h", "keys-bin"]);
        let ext = Format::EVERY.map(Format::extension);
        assert_eq!(ext, ["csv", "json", "h", "bin", "keys.h", "keys.bin"]);
        let keys = Format::EVERY.map(Format::is_keys);
        assert_eq!(keys, [false, false, false, false, true, true]);
        assert_eq!(Format::ALL, Format::EVERY[..4]);
        assert_eq!(Format::KEYS, Format::EVERY[4..]);
        for f in Format::EVERY {
            assert_eq!(exporter(f, b',', false).format(), f);
        }
    }

    /// Every joint of every frame in each unit: the pulse through the
    /// servo's calibration, centidegrees or 10⁻⁴ rad rounded to nearest;
    /// the pulses always; the channels, ids, period, stride and turn of
    /// the header; and the binary table decoding to the same integers and
    /// records, its CRC its last four bytes.
    #[test]
    fn encoding_states_every_angle_in_its_units() {
        let robot = shipped_robot();
        let forward = planned(&robot, "forward");
        let turn = planned(&robot, "turn-left");
        for table in [&forward, &turn] {
            for units in UNITS {
                let enc = encode(&robot, table, units).unwrap();
                assert_eq!(enc.values.len(), table.frames.len());
                for (f, (v, p)) in table.frames.iter().zip(enc.values.iter().zip(&enc.pwm_us)) {
                    for k in 0..JOINTS {
                        let q = f.joints_rad[k / 3].unwrap()[k % 3];
                        let s = &robot.legs[k / 3].servo[k % 3];
                        let deg = q.to_degrees();
                        let pulse = s.centre_us + f64::from(s.direction) * s.us_per_deg * deg;
                        assert_eq!(
                            f64::from(p[k]),
                            pulse.round(),
                            "frame {} joint {k}",
                            f.index
                        );
                        let expected = match units {
                            ValueUnit::PwmMicroseconds => pulse.round(),
                            ValueUnit::CentiDegrees => (deg * 100.0).round(),
                            ValueUnit::TenThousandthRadians => (q * 1e4).round(),
                        };
                        assert_eq!(f64::from(v[k]), expected);
                        assert_eq!(enc.channels[k], s.channel);
                    }
                }
                assert_eq!(enc.gait_id, spider_table::gait_id(&table.gait_name));
                let period = (table.frame_period_ms * 1000.0).round();
                assert_eq!(f64::from(enc.frame_period_us), period);
                assert_eq!(f64::from(enc.stride_um), (table.stride_mm * 1000.0).round());
                assert_eq!(f64::from(enc.turn_urad), (table.turn_rad() * 1e6).round());
                assert_eq!(enc.records, table.frame_records());
                let view = spider_table::decode(&enc.binary).unwrap();
                assert_eq!(view.header.units, units);
                assert_eq!(view.header.gait_id, enc.gait_id);
                assert_eq!(view.header.frame_period_us, enc.frame_period_us);
                assert_eq!(view.header.stride_um, enc.stride_um);
                assert_eq!(view.header.turn_urad, enc.turn_urad);
                assert_eq!(view.header.channels, enc.channels);
                assert_eq!(view.header.name_str(), table.gait_name);
                for (k, v) in enc.values.iter().enumerate() {
                    assert_eq!(view.frame(k), Some(*v));
                    assert_eq!(view.record(k), Some(enc.records[k]));
                }
                let n = enc.binary.len();
                let tail = u32::from_le_bytes(enc.binary[n - 4..].try_into().unwrap());
                assert_eq!(enc.binary_crc32, tail);
                assert_eq!(enc.binary_crc32, view.header.crc32);
                assert!(enc.keys.is_none());
            }
        }
        assert_eq!(encode(&robot, &forward, UNITS[0]).unwrap().turn_urad, 0);
        assert_eq!(encode(&robot, &turn, UNITS[0]).unwrap().turn_urad, 523_599);
    }

    /// A frame without angles, or with an angle its servo cannot take, is
    /// refused naming the frame (and the leg, or the joint and pulse).
    #[test]
    fn encoding_refuses_missing_angles_and_pulses_out_of_range() {
        let robot = shipped_robot();
        let mut table = planned(&robot, "forward");
        table.frames[5].joints_rad[2] = None;
        let e = encode(&robot, &table, ValueUnit::CentiDegrees).unwrap_err();
        assert_eq!(
            e,
            ExportError::MissingAngles {
                gait: "forward".into(),
                frame: 5,
                leg: LegId::ALL[2],
            }
        );
        let mut table = planned(&robot, "forward");
        table.frames[8].joints_rad[1].as_mut().unwrap()[1] = 3.0;
        match encode(&robot, &table, ValueUnit::CentiDegrees).unwrap_err() {
            ExportError::Pulse {
                gait,
                frame,
                source,
            } => {
                assert_eq!((gait.as_str(), frame), ("forward", 8));
                assert_eq!(source.joint, LegId::ALL[1].joint_name(2));
            }
            other => panic!("{other}"),
        }
    }

    /// A header field is rounded to a whole number that fits 32 bits; a
    /// frame period at least 1 µs; beyond, or not a finite number, refused
    /// (a NaN too, which `f64::max` would have made the least value).
    #[test]
    fn header_fields_round_into_32_bits_or_are_refused() {
        let robot = shipped_robot();
        let table = planned(&robot, "forward");
        let period = "frame period (us)";
        assert_eq!(header_field(&table, period, 0.4), Ok(1));
        assert_eq!(header_field(&table, period, 2.5), Ok(3));
        assert_eq!(header_field(&table, "stride (um)", 0.4), Ok(0));
        assert_eq!(header_field(&table, "stride (um)", 1234.5), Ok(1235));
        let max = f64::from(u32::MAX);
        assert_eq!(header_field(&table, "stride (um)", max), Ok(u32::MAX));
        for value in [max + 1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = header_field(&table, "stride (um)", value).unwrap_err();
            let ExportError::FieldRange { field, .. } = &e else {
                panic!("{e}");
            };
            assert_eq!(*field, "stride (um)");
        }
        let mut slow = table.clone();
        slow.frame_period_ms = 5e6;
        let e = encode(&robot, &slow, ValueUnit::CentiDegrees).unwrap_err();
        assert_eq!(
            e.to_string(),
            "gait 'forward': its frame period (us) of 5000000000 does not fit the table's 32-bit field"
        );
    }

    /// Decoding an integer gives the angle it commands: within half a step
    /// of every planned angle, in each unit.
    #[test]
    fn decoded_angles_are_within_half_a_step() {
        let robot = shipped_robot();
        let table = planned(&robot, "forward");
        for units in UNITS {
            let enc = encode(&robot, &table, units).unwrap();
            let mut worst: f64 = 0.0;
            for (f, v) in table.frames.iter().zip(&enc.values) {
                for (k, &value) in v.iter().enumerate() {
                    let q = f.joints_rad[k / 3].unwrap()[k % 3];
                    let s = &robot.legs[k / 3].servo[k % 3];
                    let step = match units {
                        ValueUnit::PwmMicroseconds => (1.0 / s.us_per_deg).to_radians(),
                        ValueUnit::CentiDegrees => 0.01f64.to_radians(),
                        ValueUnit::TenThousandthRadians => 1e-4,
                    };
                    let e = (decode_angle_rad(&robot, units, k, value) - q).abs();
                    assert!(e <= 0.5 * step + 1e-12, "{units:?} joint {k}: {e}");
                    worst = worst.max(e / step);
                }
            }
            // Some angle falls near half a step: the rounding is to nearest.
            assert!(worst > 0.45, "{units:?} {worst}");
        }
    }

    /// The quantisation figures: the worst angle error is the decoded
    /// values' own, and the worst foot error is the FK of the decoded
    /// angles less the sag offset (the shipped forward is compensated).
    #[test]
    fn quantisation_measures_angles_and_feet() {
        let robot = shipped_robot();
        let table = planned(&robot, "forward");
        assert!(table.frames.iter().all(|f| f.sag_offset_rad.is_some()));
        let centideg = encode(&robot, &table, ValueUnit::CentiDegrees).unwrap();
        let q = quantisation(&robot, &centideg);
        let mut worst: f64 = 0.0;
        for (f, v) in table.frames.iter().zip(&centideg.values) {
            for (k, &value) in v.iter().enumerate() {
                let deg = f.joints_rad[k / 3].unwrap()[k % 3].to_degrees();
                worst = worst.max((f64::from(value) / 100.0 - deg).abs());
            }
        }
        assert!(
            (q.max_joint_error_deg - worst).abs() < 1e-9,
            "{q:?} {worst}"
        );
        assert!(
            q.max_foot_error_mm > 0.0 && q.max_foot_error_mm < 0.05,
            "{q:?}"
        );
        let pwm = quantisation(&robot, &encode(&robot, &table, UNITS[0]).unwrap());
        assert!(pwm.max_foot_error_mm > q.max_foot_error_mm && pwm.max_foot_error_mm < 1.0);
        // Half a microsecond at the finest servo's scale, at most.
        let finest = robot
            .legs
            .iter()
            .flat_map(|l| &l.servo)
            .map(|s| s.us_per_deg);
        let half_step_deg = 0.5 / finest.fold(f64::INFINITY, f64::min);
        assert!(pwm.max_joint_error_deg > 0.8 * half_step_deg, "{pwm:?}");
        assert!(pwm.max_joint_error_deg <= half_step_deg + 1e-9, "{pwm:?}");
    }
}
