//! The simulator's `--log F` file (spec §8.7): `<Log Date>`, the Parameters, Lab and Grid XML,
//! then one `<LogInfo Time>` per running step with, per robot, `<Robot Name Id State>` holding
//! `<Pos X Y Dir/>`, `<Scores .../>` and a copy of the robot's latest Measures; `</Log>` at the end.
//!
//! Like the reference, a LogInfo is written at the start of every RUNNING step (after the actions
//! are read, before anything moves), so `Time` is the cycle the robots are in and the Measures are
//! the ones they were last sent. Unlike the reference, a write error never stops the simulator:
//! the log is abandoned and the error reported once.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use super::engine::RobotSnapshot;
use super::trace::state_name;
use crate::protocol::encode::{encode_parameters_element, write_attribute};
use crate::protocol::number::{write_g, write_i64, write_u64};
use crate::protocol::{Grid, Lab, Measures, Parameters, encode_lab, encode_measures};

/// Why the log could not be written.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("cannot create log file {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write log file {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// An open log file.
pub struct SimLog {
    path: PathBuf,
    out: BufWriter<File>,
    scratch: Vec<u8>,
}

/// `YYYY-MM-DDTHH:MM:SSZ` of a Unix time (days-from-civil inverse, proleptic Gregorian).
pub fn utc_timestamp(unix_seconds: u64) -> String {
    let days = i64::try_from(unix_seconds / 86_400).unwrap_or(0);
    let secs = unix_seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        secs / 3600,
        (secs / 60) % 60,
        secs % 60
    )
}

fn attr_g(out: &mut Vec<u8>, name: &str, v: f64) {
    write_attribute(out, b" ", name, |out| write_g(out, v));
}

fn attr_u(out: &mut Vec<u8>, name: &str, v: u64) {
    write_attribute(out, b" ", name, |out| write_u64(out, v));
}

/// The `<Parameters .../>` element exactly as the Reply carries it.
fn parameters_xml(params: &Parameters, out: &mut Vec<u8>) {
    encode_parameters_element(params, out);
    out.push(b'\n');
}

impl SimLog {
    /// Create (truncate) the file and write the header.
    pub fn create(
        path: &Path,
        params: &Parameters,
        lab: &Lab,
        grid: &Grid,
        date: &str,
    ) -> Result<SimLog, LogError> {
        let file = File::create(path).map_err(|source| LogError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let mut log = SimLog {
            path: path.to_path_buf(),
            out: BufWriter::new(file),
            scratch: Vec::with_capacity(4096),
        };
        let mut header = Vec::new();
        header.extend_from_slice(b"<Log Date=\"");
        header.extend_from_slice(date.as_bytes());
        header.extend_from_slice(b"\">\n");
        parameters_xml(params, &mut header);
        encode_lab(lab, &mut header);
        crate::protocol::encode_grid(grid, &mut header);
        log.write(&header)?;
        Ok(log)
    }

    /// Create the file with the current date.
    pub fn create_now(
        path: &Path,
        params: &Parameters,
        lab: &Lab,
        grid: &Grid,
    ) -> Result<SimLog, LogError> {
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        SimLog::create(path, params, lab, grid, &utc_timestamp(now))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), LogError> {
        self.out.write_all(bytes).map_err(|source| LogError::Write {
            path: self.path.clone(),
            source,
        })
    }

    /// One `<LogInfo>` record: every robot's pose, state and score, and its latest Measures.
    pub fn write_step(
        &mut self,
        time: u32,
        robots: impl Iterator<Item = RobotSnapshot>,
        measures: &[(u32, Measures)],
    ) -> Result<(), LogError> {
        let mut out = std::mem::take(&mut self.scratch);
        out.clear();
        out.extend_from_slice(b"<LogInfo");
        attr_u(&mut out, "Time", u64::from(time));
        out.extend_from_slice(b">\n");
        for robot in robots {
            out.extend_from_slice(b"<Robot Name=\"");
            out.extend_from_slice(robot.name.as_bytes());
            out.push(b'"');
            attr_u(&mut out, "Id", u64::from(robot.id));
            out.extend_from_slice(b" State=\"");
            out.extend_from_slice(state_name(robot.state).as_bytes());
            out.extend_from_slice(b"\">\n\t<Pos");
            attr_g(&mut out, "X", robot.x);
            attr_g(&mut out, "Y", robot.y);
            attr_g(&mut out, "Dir", robot.dir.to_degrees());
            out.extend_from_slice(b"/>\n\t<Scores Score=\"");
            write_i64(&mut out, robot.score.score);
            out.push(b'"');
            attr_u(&mut out, "ArrivalTime", u64::from(robot.score.arrival_time));
            attr_u(
                &mut out,
                "ReturningTime",
                u64::from(robot.score.returning_time),
            );
            attr_u(&mut out, "Collisions", u64::from(robot.score.collisions));
            out.extend_from_slice(if robot.score.collision {
                b" Collision=\"True\""
            } else {
                b" Collision=\"False\""
            });
            out.extend_from_slice(b" VisitedMask=\"");
            out.extend_from_slice(robot.score.visited_mask.as_bytes());
            out.extend_from_slice(b"\"/>\n");
            if let Some((_, m)) = measures.iter().find(|(id, _)| *id == robot.id) {
                let at = out.len();
                encode_measures(m, &mut out);
                // Measures go on the wire NUL-terminated; a file has no use for the NUL.
                while out.len() > at && out.last() == Some(&0) {
                    out.pop();
                }
            }
            out.extend_from_slice(b"</Robot>\n");
        }
        out.extend_from_slice(b"</LogInfo>\n");
        let result = self.write(&out);
        self.scratch = out;
        result
    }

    /// Write `</Log>` and flush.
    pub fn close(mut self) -> Result<(), LogError> {
        self.write(b"</Log>\n")?;
        self.out.flush().map_err(|source| LogError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::utc_timestamp;

    #[test]
    fn timestamps() {
        assert_eq!(utc_timestamp(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_timestamp(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_timestamp(1_797_242_597), "2026-12-14T10:03:17Z");
    }
}
