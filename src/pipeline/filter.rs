//! The pipeline's zero-phase low-pass: one definition for markers, coordinates and
//! plate loads, so that motion and loads keep the same band and the same end handling.

use crate::signal::{Butterworth, ButterworthSpec, EndPadding, SignalError};

use super::config::EndPaddingSetting;

/// 2nd-order Butterworth applied forward and backward, −3 dB at `cutoff_hz` after both
/// passes (Winter), at `rate_hz`. With [`EndPaddingSetting::Trend`] each run is
/// extended by reflection about a local parabola fitted to one cut-off period
/// (`rate/cutoff` samples) at each end, over two cut-off periods.
pub fn lowpass(
    cutoff_hz: f64,
    rate_hz: f64,
    padding: EndPaddingSetting,
) -> Result<Butterworth, SignalError> {
    let f = Butterworth::new(
        ButterworthSpec::lowpass(2, cutoff_hz).zero_phase_3db(),
        rate_hz,
    )?;
    Ok(match padding {
        EndPaddingSetting::Odd => f,
        EndPaddingSetting::Trend => {
            let period = rate_hz / cutoff_hz;
            f.with_padding(EndPadding::Trend {
                degree: 2,
                window: period.round() as usize,
                len: (2.0 * period).round() as usize,
            })
        }
    })
}
