//! The pipeline's zero-phase low-pass: one definition for markers, coordinates and
//! plate loads, so that motion and loads keep the same band and the same end handling.

use crate::signal::{Butterworth, ButterworthSpec, EndPadding, SignalError};

use super::config::EndPaddingSetting;

/// What a [`lowpass`] filters: smooth motion or loads that may step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Marker positions, joint coordinates: the trend extension continues the local
    /// parabola, so end accelerations are not pulled to zero.
    Motion,
    /// Plate forces and moments: a straight-line trend, because a load may step (a
    /// heel strike) inside the fitted window, where a parabola would overshoot.
    Load,
}

/// 2nd-order Butterworth applied forward and backward, −3 dB at `cutoff_hz` after both
/// passes (Winter), at `rate_hz`. With [`EndPaddingSetting::Trend`] each run is
/// extended by reflection about a local trend fitted to one cut-off period
/// (`rate/cutoff` samples) at each end, continued by its tangent line to two periods
/// (at least SciPy's `padlen`): a parabola for [`Signal::Motion`] (a line when the
/// period is shorter than 8 samples, where a parabola would follow the noise), a line
/// for [`Signal::Load`].
pub fn lowpass(
    cutoff_hz: f64,
    rate_hz: f64,
    padding: EndPaddingSetting,
    signal: Signal,
) -> Result<Butterworth, SignalError> {
    let f = Butterworth::new(
        ButterworthSpec::lowpass(2, cutoff_hz).zero_phase_3db(),
        rate_hz,
    )?;
    Ok(match padding {
        EndPaddingSetting::Odd => f,
        EndPaddingSetting::Trend => {
            let degree = match signal {
                Signal::Motion => 2,
                Signal::Load => 1,
            };
            f.with_padding(EndPadding::trend_for_cutoff(degree, cutoff_hz, rate_hz))
        }
    })
}
