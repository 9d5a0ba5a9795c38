//! The analog channel's files of a recording: `REC/analog.csv` (the ADC samples, part of the
//! measurement) and `REC.truth-analog.csv` beside it (the true line phase at each sample).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use recording::{truth_paths, RecordingError};

/// Name of the ADC sample file inside a recording directory.
pub(crate) const ANALOG_FILE: &str = "analog.csv";

/// One freeze's ADC samples and their truth.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AnalogRow {
    pub(crate) cycle: u64,
    pub(crate) t: u64,
    pub(crate) adc: [u16; 2],
    pub(crate) line_true: f64,
}

/// Both files, open for writing.
pub(crate) struct AnalogFiles {
    samples: (PathBuf, BufWriter<File>),
    truth: (PathBuf, BufWriter<File>),
}

impl AnalogFiles {
    /// Creates both files (refusing to overwrite) and writes their headers.
    pub(crate) fn create(rec_dir: &Path) -> Result<Self, RecordingError> {
        let samples = open(rec_dir.join(ANALOG_FILE), "cycle,t,adc_a,adc_b")?;
        let truth = open(truth_analog_path(rec_dir), "cycle,t,line_true,tau_true")?;
        Ok(Self { samples, truth })
    }

    /// Appends one row to each file.
    pub(crate) fn write(&mut self, r: &AnalogRow) -> Result<(), RecordingError> {
        let (p, w) = &mut self.samples;
        writeln!(w, "{},{},{},{}", r.cycle, r.t, r.adc[0], r.adc[1]).map_err(|e| io(p, e))?;
        let (p, w) = &mut self.truth;
        let tau = r.line_true - r.line_true.floor();
        writeln!(w, "{},{},{},{}", r.cycle, r.t, r.line_true, tau).map_err(|e| io(p, e))
    }

    /// Flushes both files.
    pub(crate) fn finish(self) -> Result<(), RecordingError> {
        for (p, mut w) in [self.samples, self.truth] {
            w.flush().map_err(|e| io(&p, e))?;
            w.get_ref().sync_all().map_err(|e| io(&p, e))?;
        }
        Ok(())
    }
}

/// `REC.truth-analog.csv`, beside the recording directory like the other truth files.
pub(crate) fn truth_analog_path(rec_dir: &Path) -> PathBuf {
    let cycles = truth_paths(rec_dir).cycles.into_os_string();
    let text = cycles.to_string_lossy();
    let base = text.strip_suffix(".truth.csv").unwrap_or(&text);
    PathBuf::from(format!("{base}.truth-analog.csv"))
}

fn open(path: PathBuf, header: &str) -> Result<(PathBuf, BufWriter<File>), RecordingError> {
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(&path)
        .map_err(|source| {
            if source.kind() == std::io::ErrorKind::AlreadyExists {
                RecordingError::AlreadyExists { path: path.clone() }
            } else {
                io(&path, source)
            }
        })?;
    let mut w = BufWriter::new(file);
    writeln!(w, "{header}").map_err(|e| io(&path, e))?;
    Ok((path, w))
}

fn io(path: &Path, source: std::io::Error) -> RecordingError {
    RecordingError::Io {
        path: path.to_path_buf(),
        action: "write",
        source,
    }
}
