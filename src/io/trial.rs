//! The [`Trial`]: one recording in SI units, whatever file it came from.

use nalgebra::Vector3;

use crate::forceplate::{self, Plate, PlateError, PlateOptions, Wrenches};

/// A set of 3-D point trajectories: frames × points × 3, NaN for gaps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointSet {
    /// Point labels, in file order (blank labels are replaced by `point<N>`).
    pub labels: Vec<String>,
    /// Point descriptions (may be empty strings).
    pub descriptions: Vec<String>,
    /// Unit of each point's coordinates: `"m"` for markers, the file's unit for
    /// model outputs (`"deg"`, `"N"`, `"Nmm"`, …).
    pub units: Vec<String>,
    /// Number of frames.
    pub n_frames: usize,
    /// Coordinates, index `(frame * labels.len() + point) * 3 + axis`.
    pub data: Vec<f64>,
}

impl PointSet {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// True when there is no point.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Coordinates of `point` at `frame`, `None` for a gap or out of range.
    pub fn get(&self, frame: usize, point: usize) -> Option<Vector3<f64>> {
        if point >= self.len() || frame >= self.n_frames {
            return None;
        }
        let i = (frame * self.len() + point) * 3;
        let v = Vector3::new(self.data[i], self.data[i + 1], self.data[i + 2]);
        v.iter().all(|c| c.is_finite()).then_some(v)
    }

    /// Index of the first point called `label`.
    pub fn index(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    /// Fraction of frames (0–1) in which `point` is missing.
    pub fn gap_fraction(&self, point: usize) -> f64 {
        if self.n_frames == 0 {
            return 0.0;
        }
        let missing = (0..self.n_frames)
            .filter(|&f| self.get(f, point).is_none())
            .count();
        missing as f64 / self.n_frames as f64
    }
}

/// Analog channels, already scaled: `(raw − offset) · scale · gen_scale`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AnalogSet {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Samples per marker frame.
    pub samples_per_frame: usize,
    /// Channel labels.
    pub labels: Vec<String>,
    /// Channel units as written in the file (`"N"`, `"Nmm"`, `"V"`, …).
    pub units: Vec<String>,
    /// Channel descriptions.
    pub descriptions: Vec<String>,
    /// Samples per channel.
    pub n_samples: usize,
    /// Channel-major values, index `channel * n_samples + sample`, in the channel's unit.
    pub data: Vec<f64>,
}

impl AnalogSet {
    /// Number of channels.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// True when there is no channel.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Samples of channel `i`.
    pub fn channel(&self, i: usize) -> Option<&[f64]> {
        self.data.get(i * self.n_samples..(i + 1) * self.n_samples)
    }
}

/// A labelled time point (foot strike, seat-off, …).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Event {
    /// Event label (`"Foot Strike"`, `"Seating4"`).
    pub label: String,
    /// Context (`"Left"`, `"Right"`, `"General"`, or empty).
    pub context: String,
    /// Time from the start of the capture (s), as stored in the file.
    pub time_s: f64,
    /// Description (may be empty).
    pub description: String,
}

/// Where a C3D point went: into [`Trial::markers`] or [`Trial::model_outputs`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointRef {
    /// Index into `markers`.
    Marker(usize),
    /// Index into `model_outputs`.
    Output(usize),
}

/// One recording: markers, analog channels, force plates and events in SI units.
#[derive(Debug, Clone, Default)]
pub struct Trial {
    /// Where the trial came from (file path as given).
    pub source: String,
    /// File format description (`"C3D (Intel, float)"`, `"OpenSim TRC"`, …).
    pub format: String,
    /// Marker frame rate (Hz).
    pub point_rate_hz: f64,
    /// Number of the first frame in the capture (C3D header, 1-based).
    pub first_frame: u32,
    /// Marker trajectories (m, lab frame).
    pub markers: PointSet,
    /// Non-marker points written by modelling software (angles, forces, moments,
    /// powers), in their file units.
    pub model_outputs: PointSet,
    /// Analog channels.
    pub analog: AnalogSet,
    /// Events.
    pub events: Vec<Event>,
    /// Force plates described by the file.
    pub plates: Vec<Plate>,
    /// File order of the points (C3D `POINT:LABELS` order) and where each went.
    pub point_order: Vec<PointRef>,
    /// Length unit of the file's points as read (`"mm"`), and metres per unit.
    pub point_unit: (String, f64),
    /// Non-fatal problems found while reading, for the user.
    pub warnings: Vec<String>,
    /// `(frames read, frames announced)` when the file ends before its announced
    /// last frame: the recording is incomplete (the session pipeline refuses it).
    pub truncated: Option<(usize, usize)>,
}

impl Trial {
    /// Number of marker frames.
    pub fn n_frames(&self) -> usize {
        self.markers.n_frames.max(self.model_outputs.n_frames).max(
            self.analog
                .n_samples
                .checked_div(self.analog.samples_per_frame)
                .unwrap_or(0),
        )
    }

    /// Duration (s): frames / rate.
    pub fn duration_s(&self) -> f64 {
        if self.point_rate_hz > 0.0 {
            self.n_frames() as f64 / self.point_rate_hz
        } else {
            0.0
        }
    }

    /// Wrench series of plate `i` at the marker rate: the analog-rate series averaged
    /// over each frame (see [`Wrenches::resample_to_frames`]).
    pub fn plate_wrenches_at_frames(
        &self,
        i: usize,
        opts: &PlateOptions,
    ) -> Result<Wrenches, PlateError> {
        Ok(self
            .plate_wrenches(i, opts)?
            .resample_to_frames(self.analog.samples_per_frame))
    }

    /// Wrench series of plate `i` at the analog rate.
    pub fn plate_wrenches(&self, i: usize, opts: &PlateOptions) -> Result<Wrenches, PlateError> {
        let plate = &self.plates[i];
        let chans: Vec<&[f64]> = plate
            .channels
            .iter()
            .filter_map(|&c| self.analog.channel(c))
            .collect();
        forceplate::compute(
            plate,
            &chans,
            self.analog.rate_hz,
            self.analog.samples_per_frame,
            opts,
        )
    }
}
