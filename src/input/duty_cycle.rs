//! A load case's duty cycle (`duty_cycle_csv`, docs/model.md section 24): a
//! CSV file of speed and torque samples, e.g. a drive cycle, read with a
//! bound on its size, reduced to the case's time share over the speed and
//! its mean torque per speed.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Largest duty-cycle file read, bytes.
pub const MAX_DUTY_CYCLE_BYTES: u64 = 16 * 1024 * 1024;

/// Most samples of a duty-cycle file (a 1 kHz log of 15 minutes).
pub const MAX_DUTY_CYCLE_SAMPLES: usize = 1_000_000;

/// Equal speed bins over a case's band that the samples are counted in.
pub const DUTY_CYCLE_BINS: usize = 24;

/// What a duty cycle gave its load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DutyCycle {
    /// The file as the design names it.
    pub file: String,
    /// Samples in the file.
    pub samples: usize,
    /// Samples on the case's flank inside its band (the others do not
    /// count for this case).
    pub counted: usize,
    /// Their time, s (their count when the file has no `time_s`).
    pub counted_time_s: f64,
    /// The file's whole time, s (its sample count without `time_s`).
    pub total_time_s: f64,
    /// Whether the file gives `time_s` (else every sample weighs the same).
    pub timed: bool,
}

/// The reduced duty cycle: time shares at the bin centres, the time-mean
/// torque magnitude there, and the summary.
pub struct Reduced {
    /// `[rpm, share]`: the band's ends and the bin centres.
    pub weights: Vec<[f64; 2]>,
    /// `[rpm, |T1| N m]` at the same speeds.
    pub torque: Vec<[f64; 2]>,
    /// What was read.
    pub summary: DutyCycle,
}

/// The file `file` (relative to the design file `origin`'s folder), read
/// and reduced over the band `band` (rpm) for the flank `coast`. `field`
/// names the key in errors (`load_case[1].duty_cycle_csv`).
pub fn read_duty_cycle(
    field: &str,
    file: &str,
    origin: &Path,
    band: [f64; 2],
    coast: bool,
) -> Result<Reduced> {
    let path = resolve(file, origin);
    let text = read_bounded(&path)?;
    let at = |line: u64, what: &str, value: &str, expected: &str| {
        Error::invalid(
            format!("{field} ({}), line {line}, {what}", path.display()),
            value,
            expected,
        )
    };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| at(1, "header", &e.to_string(), "a CSV header line"))?
        .clone();
    let column = |name: &str| headers.iter().position(|h| h == name);
    for h in headers.iter() {
        let known = ["speed_rpm", "torque_nm", "time_s"].contains(&h);
        let unit_of = ["speed", "torque", "time"].iter().any(|q| h.starts_with(q));
        if unit_of && !known {
            return Err(at(
                1,
                "header",
                h,
                "the columns speed_rpm (input speed, rpm), torque_nm (input torque, N m) and an \
                 optional time_s (s): other units are not converted",
            ));
        }
    }
    let (Some(ks), Some(kt)) = (column("speed_rpm"), column("torque_nm")) else {
        return Err(at(
            1,
            "header",
            &headers.iter().collect::<Vec<_>>().join(","),
            "a header with the columns speed_rpm and torque_nm (and optionally time_s)",
        ));
    };
    let k_time = column("time_s");
    // (line, time, rpm, torque) of every sample.
    let mut samples: Vec<(u64, f64, f64, f64)> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            at(
                line,
                "record",
                &e.to_string(),
                "a row with one value per header column",
            )
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        if samples.len() >= MAX_DUTY_CYCLE_SAMPLES {
            return Err(at(
                line,
                "samples",
                &format!("more than {MAX_DUTY_CYCLE_SAMPLES}"),
                &format!("at most {MAX_DUTY_CYCLE_SAMPLES} samples"),
            ));
        }
        let num = |k: usize, name: &str| -> Result<f64> {
            let raw = rec.get(k).unwrap_or("");
            match raw.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(at(line, name, raw, "a finite number")),
            }
        };
        let rpm = num(ks, "speed_rpm")?;
        if rpm < 0.0 {
            return Err(at(line, "speed_rpm", &rpm.to_string(), "a speed >= 0 rpm"));
        }
        let t = num(kt, "torque_nm")?;
        let time = match k_time {
            Some(k) => {
                let v = num(k, "time_s")?;
                if let Some(prev) = samples.last()
                    && v <= prev.1
                {
                    return Err(at(
                        line,
                        "time_s",
                        &v.to_string(),
                        &format!("a time after the previous sample's {} s", prev.1),
                    ));
                }
                v
            }
            None => samples.len() as f64,
        };
        samples.push((line, time, rpm, t));
    }
    if samples.is_empty() {
        return Err(at(
            1,
            "samples",
            "none",
            "at least one sample below the header",
        ));
    }
    // Each sample holds until the next; the last one as long as the one
    // before it (1 without time_s).
    let n = samples.len();
    let dt: Vec<f64> = (0..n)
        .map(|i| {
            if k_time.is_none() {
                1.0
            } else if i + 1 < n {
                samples[i + 1].1 - samples[i].1
            } else if n >= 2 {
                samples[n - 1].1 - samples[n - 2].1
            } else {
                1.0
            }
        })
        .collect();
    let [lo, hi] = band;
    let bins = if hi > lo { DUTY_CYCLE_BINS } else { 1 };
    let width = (hi - lo) / bins as f64;
    let mut time = vec![0.0; bins];
    let mut torque_time = vec![0.0; bins];
    let mut counted = 0usize;
    for (&(_, _, rpm, t), &d) in samples.iter().zip(&dt) {
        let on_flank = if coast { t < 0.0 } else { t > 0.0 };
        if !on_flank || rpm < lo || rpm > hi {
            continue;
        }
        let b = if bins == 1 {
            0
        } else {
            (((rpm - lo) / width) as usize).min(bins - 1)
        };
        counted += 1;
        time[b] += d;
        torque_time[b] += d * t.abs();
    }
    let counted_time: f64 = time.iter().sum();
    if counted == 0 || counted_time <= 0.0 {
        return Err(Error::invalid(
            format!("{field} ({})", path.display()),
            format!("{n} samples"),
            format!(
                "samples on the {} flank (torque_nm {} 0) inside the case's band [{lo}, {hi}] rpm",
                if coast { "coast" } else { "drive" },
                if coast { "<" } else { ">" }
            ),
        ));
    }
    let centre = |b: usize| {
        if bins == 1 {
            lo
        } else {
            lo + (b as f64 + 0.5) * width
        }
    };
    // The mean torque of each bin; an empty bin takes the line between its
    // nearest non-empty neighbours (flat beyond them): it weighs nothing,
    // but the sweeps pass through it.
    let full: Vec<usize> = (0..bins).filter(|&b| time[b] > 0.0).collect();
    let mean = |b: usize| torque_time[b] / time[b];
    let torque_at = |b: usize| -> f64 {
        if time[b] > 0.0 {
            return mean(b);
        }
        let before = full.iter().rev().find(|&&k| k < b);
        let after = full.iter().find(|&&k| k > b);
        match (before, after) {
            (Some(&a), Some(&c)) => mean(a) + (b - a) as f64 / (c - a) as f64 * (mean(c) - mean(a)),
            (Some(&a), None) => mean(a),
            (None, Some(&c)) => mean(c),
            (None, None) => unreachable!("a counted sample fills a bin"),
        }
    };
    let mut weights = Vec::with_capacity(bins + 2);
    let mut torque = Vec::with_capacity(bins + 2);
    if bins > 1 {
        weights.push([lo, time[0] / counted_time]);
        torque.push([lo, torque_at(0)]);
    }
    for (b, t) in time.iter().enumerate() {
        weights.push([centre(b), t / counted_time]);
        torque.push([centre(b), torque_at(b)]);
    }
    if bins > 1 {
        weights.push([hi, time[bins - 1] / counted_time]);
        torque.push([hi, torque_at(bins - 1)]);
    }
    Ok(Reduced {
        weights,
        torque,
        summary: DutyCycle {
            file: file.to_string(),
            samples: n,
            counted,
            counted_time_s: counted_time,
            total_time_s: dt.iter().sum(),
            timed: k_time.is_some(),
        },
    })
}

/// `file` relative to the folder of the design file `origin` (as given
/// when absolute).
fn resolve(file: &str, origin: &Path) -> PathBuf {
    let p = Path::new(file);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    origin
        .parent()
        .map_or_else(|| p.to_path_buf(), |dir| dir.join(p))
}

/// The text of `path`: a regular file of at most [`MAX_DUTY_CYCLE_BYTES`].
fn read_bounded(path: &Path) -> Result<String> {
    let io = |source| Error::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    let limit =
        format!("a duty cycle is a regular CSV file of at most {MAX_DUTY_CYCLE_BYTES} bytes");
    if !meta.is_file() {
        return Err(io(std::io::Error::other(format!(
            "not a regular file ({limit})"
        ))));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .map_err(io)?
        .take(MAX_DUTY_CYCLE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_DUTY_CYCLE_BYTES {
        return Err(io(std::io::Error::other(format!("too large ({limit})"))));
    }
    Ok(text)
}
