//! The movement design of one synthetic sit-to-stand: postures, peak angles, timing
//! and load-sharing parameters, nominal per condition with a small seeded per-trial
//! variation, turned into C² angle profiles and event times.
//!
//! Timing is in units of the rise duration `T` from rise onset `t₀` (end of the
//! seated hold): `t = t₀ + u T`. Pelvis, head and arms move over the whole rise
//! (`u ∈ [0, 1]`). The hip centres stay at seat height until seat-off but drift
//! forward with the knees during the flexion phase (the thighs slide a little on the
//! seat), reaching seat-off with a forward velocity; after seat-off they move on to
//! their standing x (done at `u_hx`) and rise to standing height (done at `u_hz`). The
//! shank and thigh angles follow from the hip path. The whole-body centre of mass
//! moves forward from its seated position through a design state at seat-off
//! (position relative to the heel, forward velocity and acceleration: the momentum
//! transfer of a dynamic rise) to its standing position; the trunk angle follows
//! from it (see [`crate::synth::motion`]).

use std::f64::consts::PI;

use super::motion::{LegGeometry, two_link};
use super::planar::{Angle, AngleStates, PlanarCom};
use super::profile::{Knot, Profile};
use super::rng::Rng;
use super::{Condition, SynthError};
use crate::synth::motion::SagittalProfiles;

/// Absolute sagittal angles of a posture (rad, about lab +y; see [`crate::synth::motion`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// Pelvis.
    pub pelvis: f64,
    /// Trunk.
    pub trunk: f64,
    /// Head relative to the trunk (c7 joint).
    pub head: f64,
    /// Thigh (−π/2 = horizontal, pointing forward).
    pub thigh: f64,
    /// Shank (> 0: knee ahead of the ankle).
    pub shank: f64,
    /// Shoulder joint angle relative to the trunk (< 0: arm forward).
    pub shoulder: f64,
    /// Elbow joint angle (< 0: forearm forward).
    pub elbow: f64,
}

/// Everything that shapes one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct StsDesign {
    /// Seated posture (held until rise onset).
    pub seated: Posture,
    /// Standing posture (reached at the end of the rise).
    pub standing: Posture,
    /// Centre of mass at seat-off, scaled to the subject: `(f, ρ, β)` = position as a
    /// fraction of the foot length ahead of the heels, forward velocity as a multiple
    /// of the mean flexion-phase velocity, and acceleration as a fraction of the
    /// constant deceleration that would stop it at its standing position (negative:
    /// braking).
    pub com_seat_off: (f64, f64, f64),
    /// Braking pulse of the centre of mass after seat-off (fast rises; `None`: the COM
    /// path goes straight from its seat-off state to rest): `(δu, γ)` puts a knot `δu`
    /// of the rise after seat-off whose acceleration is `γ` times the constant
    /// deceleration of `com_seat_off` (negative: braking), reached from the seat-off
    /// acceleration at a constant jerk. The feet then take the body's weight while the
    /// COM brakes hard, and their centre of pressure sweeps forward within a few tenths
    /// of a second, as in a fast momentum-transfer rise.
    pub com_brake: Option<(f64, f64)>,
    /// Hip centres at seat-off: forward drift since onset (m) and velocity (m/s).
    pub hip_seat_off: (f64, f64),
    /// Peak pelvis angle (rad) and its time (fraction of the rise).
    pub pelvis_peak: (f64, f64),
    /// Head angle relative to the trunk (rad) at the pelvis peak.
    pub head_peak: f64,
    /// Peak shoulder and elbow angles (rad), reached with the pelvis peak.
    pub arm_peak: (f64, f64),
    /// Seat-off time (fraction of the rise, before snapping to a frame).
    pub seat_off_u: f64,
    /// The hips reach their standing x (fraction of the rise).
    pub hip_x_end_u: f64,
    /// The hips reach their standing height (fraction of the rise).
    pub hip_z_end_u: f64,
    /// Seat load while seated as a fraction of body weight (`None`: from the static
    /// balance of the seated posture with the nominal COPs).
    pub seat_fraction: Option<f64>,
    /// Exponent `p` of the seat unloading `1 − uᵖ` between rise onset (`u = 0`) and
    /// seat-off (`u = 1`): 2 spreads it over the flexion phase; a larger `p` keeps the
    /// load on the seat longer and drops it at seat-off at the rate `p` times the mean
    /// one (the feet take up the body weight abruptly).
    pub seat_unload_power: f64,
    /// Left foot's share of the feet's vertical force.
    pub left_share: f64,
    /// Medial shear on each foot as a fraction of its vertical force.
    pub medial_shear: f64,
    /// Nominal foot COP, forward of the ankle (m).
    pub foot_cop_x: f64,
    /// Nominal seat COP as a fraction of the way from the ischia to the mid-thighs.
    pub seat_cop_fraction: f64,
}

const fn deg(x: f64) -> f64 {
    x * PI / 180.0
}

impl StsDesign {
    /// The nominal design of a condition (no variation).
    pub fn nominal(condition: Condition) -> Self {
        // Shared by all trials of a session (same chair, same foot placement): the
        // seated legs and pelvis fix the seat height and the plate layout.
        let seated = Posture {
            pelvis: deg(-5.0),
            trunk: deg(13.0),
            head: deg(-7.0),
            thigh: deg(-86.0),
            shank: deg(26.0),
            shoulder: deg(-8.0),
            elbow: deg(-15.0),
        };
        let standing = Posture {
            pelvis: deg(0.0),
            trunk: deg(3.5),
            head: deg(-3.0),
            thigh: deg(-2.0),
            shank: deg(3.0),
            shoulder: deg(-5.0),
            elbow: deg(-10.0),
        };
        // Timing and the seat-off state, found by a search that maximises the COP
        // margins inside the feet and under the seat (docs/methods/synth.md).
        let (u_peak, u_so, com, hip, hx, hz) = match condition {
            // Nearly quasi-static: the COM is 5 cm ahead of the heels at seat-off.
            // The legs finish with every other profile, at the end of the rise (the
            // search's 0.96 / 0.915 left 0.24 s of sub-noise settling after them).
            Condition::Slow => (0.40, 0.30, (0.209, 1.13, -0.93), (0.019, 0.15), 1.0, 1.0),
            // Momentum transfer: the COM reaches seat-off over the heels moving forward
            // at 1.6 times its mean flexion-phase speed, braking.
            Condition::Fast => (0.38, 0.349, (0.122, 1.62, -0.856), (0.012, 0.22), 1.0, 1.0),
        };
        // A fast rise (issue 14) brakes the COM hard just after seat-off while the seat
        // unloads abruptly and the arms swing forward: the feet's COP sweeps 100–150 mm
        // forward within 0.3 s and the ankle moment peaks sharply (docs/methods/synth.md
        // §3, "Fast rises").
        let (brake, seat_power, arms) = match condition {
            Condition::Slow => (None, 2.0, (deg(-28.0), deg(-30.0))),
            Condition::Fast => (Some((0.06, -1.5)), 4.0, (deg(-50.0), deg(-60.0))),
        };
        StsDesign {
            seated,
            standing,
            com_seat_off: com,
            com_brake: brake,
            hip_seat_off: hip,
            pelvis_peak: (deg(10.6), u_peak),
            head_peak: deg(-16.0),
            arm_peak: arms,
            seat_off_u: u_so,
            hip_x_end_u: hx,
            hip_z_end_u: hz,
            seat_fraction: None,
            seat_unload_power: seat_power,
            left_share: 0.51,
            medial_shear: 0.03,
            foot_cop_x: 0.0355,
            seat_cop_fraction: 0.47,
        }
    }

    /// The nominal design with a seeded per-trial variation; `scale` multiplies the
    /// standard deviations (seat-off COM 1 % of the foot length and 5 % of its velocity, pelvis peak
    /// 2°, seated trunk 1.5°, standing trunk 1°, head 2°, arms 3°, timing 0.01 of the
    /// rise, left share 0.01; all truncated at ±2 SD). The seated legs and pelvis do
    /// not vary: they fix the chair and plate layout of the session.
    /// `scale = 0` returns the nominal design.
    pub fn varied(condition: Condition, scale: f64, rng: &mut Rng) -> Self {
        let mut d = Self::nominal(condition);
        d.vary(scale, rng);
        d
    }

    /// Apply the per-trial variation of [`StsDesign::varied`] to this design.
    pub fn vary(&mut self, scale: f64, rng: &mut Rng) {
        let d = self;
        let mut n = |sd: f64| scale * rng.normal_clamped(sd);
        d.com_seat_off.0 += n(0.01);
        d.com_seat_off.1 *= 1.0 + n(0.05);
        d.pelvis_peak.0 += n(deg(2.0));
        d.head_peak += n(deg(2.0));
        d.arm_peak.0 += n(deg(3.0));
        d.arm_peak.1 += n(deg(3.0));
        d.seated.trunk += n(deg(1.5));
        d.standing.trunk += n(deg(1.0));
        let dt = n(0.01);
        d.pelvis_peak.1 += dt;
        d.seat_off_u += dt;
        d.left_share += n(0.01);
    }
}

/// Fraction of the peak whole-body COM speed that times the rise: rise onset when the
/// speed first reaches it, standing reached when it falls below it for good. The
/// default of the pipeline's `[phases] rise_com_speed_fraction`, so the generator's
/// events and the report's phases follow one definition.
pub const RISE_SPEED_FRACTION: f64 = 0.05;

/// How long (s) the speed must stay still before onset and after standing; the
/// default of `[phases] min_phase_s`.
pub const RISE_QUIET_S: f64 = 0.1;

/// Still means a COM speed below this (m/s) or below the rise level if that is
/// higher; the default of `[phases] quiet_com_speed_m_s`.
pub const QUIET_COM_SPEED_M_S: f64 = 0.05;

/// The designed movement's own times (s from the first frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovementTimes {
    /// The first segment leaves the seated posture (the trunk starts to flex).
    pub start_s: f64,
    /// The seat force reaches zero (a frame time).
    pub seat_off_s: f64,
    /// Every segment at its standing angle.
    pub end_s: f64,
}

/// Event times of a trial (s from the first frame), as written to the C3D file.
///
/// The movement starts and ends with zero acceleration (minimum-jerk-like knots), so
/// the COM moves less than 3 mm in its first and last 0.1 s (about 2 mm from
/// `standing_s` to `movement_end_s`): no recording can time [`MovementTimes::start_s`]
/// or `end_s` to a frame. The phase
/// events are therefore timed on the noise-free COM speed by the convention of
/// [`RISE_SPEED_FRACTION`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StsEvents {
    /// Movement start: the trunk starts to flex.
    pub movement_start_s: f64,
    /// Rise onset: the COM speed first reaches [`RISE_SPEED_FRACTION`] of its peak.
    pub rise_onset_s: f64,
    /// Seat-off: the seat force reaches zero (a frame time).
    pub seat_off_s: f64,
    /// Standing reached: the COM speed falls below [`RISE_SPEED_FRACTION`] of its
    /// peak and stays still after it.
    pub standing_s: f64,
    /// Movement end: every segment at its standing angle.
    pub movement_end_s: f64,
}

impl StsEvents {
    /// C3D labels and times, in time order.
    pub fn labelled(&self) -> [(&'static str, f64); 5] {
        [
            ("Movement start", self.movement_start_s),
            ("Rise onset", self.rise_onset_s),
            ("Seat-off", self.seat_off_s),
            ("Standing", self.standing_s),
            ("Movement end", self.movement_end_s),
        ]
    }
}

/// A peak knot at `(t, p)` between `(t0, p0)` and `(t1, p1)`: zero rate, the
/// acceleration a raised cosine through the three points would have.
fn peak(t0: f64, p0: f64, t: f64, p: f64, t1: f64, p1: f64) -> Knot {
    let (d0, d1) = (t - t0, t1 - t);
    Knot {
        t,
        p,
        v: 0.0,
        a: -(PI * PI / 4.0) * ((p - p0) / (d0 * d0) + (p - p1) / (d1 * d1)),
    }
}

/// A profile at rest at `p0` until `t0`, through a peak `(tp, pp)`, at rest at `p1`
/// from `t1`.
fn bump(
    what: &str,
    t0: f64,
    p0: f64,
    tp: f64,
    pp: f64,
    t1: f64,
    p1: f64,
) -> Result<Profile, SynthError> {
    Profile::new(
        what,
        vec![
            Knot::rest(t0, p0),
            peak(t0, p0, tp, pp, t1, p1),
            Knot::rest(t1, p1),
        ],
    )
}

impl StsDesign {
    /// Profiles and movement times for a rise starting at `onset_s` lasting `rise_s`;
    /// seat-off is snapped to the frame grid of `frame_rate_hz`. `planar` (ankles at
    /// `ankle_x`) gives the seated and standing centre-of-mass positions.
    pub fn profiles(
        &self,
        legs: &LegGeometry,
        planar: &PlanarCom,
        ankle_x: f64,
        onset_s: f64,
        rise_s: f64,
        frame_rate_hz: f64,
    ) -> Result<(SagittalProfiles, MovementTimes), SynthError> {
        let at = |u: f64| onset_s + u * rise_s;
        let end = at(1.0);
        // Frame k is at k / rate (s), exactly as the recorder computes it.
        let t_so = (at(self.seat_off_u) * frame_rate_hz).round() / frame_rate_hz;
        let (hx_end, hz_end) = (at(self.hip_x_end_u), at(self.hip_z_end_u));
        let (s, e) = (&self.seated, &self.standing);
        if !(t_so > onset_s && t_so < hx_end.min(hz_end) && hx_end.max(hz_end) <= end) {
            return Err(SynthError::Design {
                what: format!(
                    "timing: seat-off ({t_so:.3} s) must fall after onset ({onset_s:.3} s) and before the hips reach their standing x and height ({hx_end:.3} s, {hz_end:.3} s), both by the end of the rise ({end:.3} s)"
                ),
            });
        }
        let hip = |p: &Posture| {
            (
                legs.shank * p.shank.sin() + legs.thigh * p.thigh.sin(),
                legs.shank * p.shank.cos() + legs.thigh * p.thigh.cos(),
            )
        };
        let (h0, h1) = (hip(s), hip(e));
        let (ppk, upk) = self.pelvis_peak;
        let x0 = planar.partials(s.trunk, &s.states()).g;
        let x1 = planar.partials(e.trunk, &e.states()).g;
        let (f, rho, beta) = self.com_seat_off;
        let xs = ankle_x + legs.heel_x + f * legs.foot_length;
        let vs = rho * (xs - x0) / (t_so - onset_s);
        let acs = beta * vs * vs / (2.0 * (x1 - xs));
        let (dh, vh) = self.hip_seat_off;
        if !(x0 < xs && xs < x1 && vs >= 0.0 && dh >= 0.0 && vh >= 0.0 && h0.0 + dh < h1.0) {
            return Err(SynthError::Design {
                what: format!(
                    "the centre of mass and the hips must move forward: COM seated {x0:.3} m, seat-off {xs:.3} m at {vs:.2} m/s, standing {x1:.3} m; hips drift {dh:.3} m at {vh:.2} m/s by seat-off"
                ),
            });
        }
        let hip_x = Profile::new(
            "hip_x",
            vec![
                Knot::rest(onset_s, h0.0),
                Knot {
                    t: t_so,
                    p: h0.0 + dh,
                    v: vh,
                    a: 0.0,
                },
                Knot::rest(hx_end, h1.0),
            ],
        )?;
        let knee = Self::knee_profile(legs, &hip_x, h0.1, t_so, hz_end, e.shank - e.thigh)?;
        let p = SagittalProfiles {
            pelvis: bump("pelvis", onset_s, s.pelvis, at(upk), ppk, end, e.pelvis)?,
            head: bump(
                "head",
                onset_s,
                s.head,
                at(upk),
                self.head_peak,
                end,
                e.head,
            )?,
            shoulder: bump(
                "shoulder",
                onset_s,
                s.shoulder,
                at(upk),
                self.arm_peak.0,
                end,
                e.shoulder,
            )?,
            elbow: bump(
                "elbow",
                onset_s,
                s.elbow,
                at(upk),
                self.arm_peak.1,
                end,
                e.elbow,
            )?,
            hip_x,
            knee,
            knee_from_s: t_so,
            seated_hip_z: h0.1,
            com_x: Profile::new("com_x", {
                let so = Knot {
                    t: t_so,
                    p: xs,
                    v: vs,
                    a: acs,
                };
                let mut knots = vec![Knot::rest(onset_s, x0), so];
                if let Some((du, gamma)) = self.com_brake {
                    // Constant jerk from the seat-off acceleration to the braking one.
                    let d = du * rise_s;
                    let ab = gamma * vs * vs / (2.0 * (x1 - xs));
                    let kb = Knot {
                        t: t_so + d,
                        p: xs + vs * d + d * d * (2.0 * acs + ab) / 6.0,
                        v: vs + d * (acs + ab) / 2.0,
                        a: ab,
                    };
                    if !(kb.t < end && kb.p < x1 && kb.v > 0.0) {
                        return Err(SynthError::Design {
                            what: format!(
                                "COM braking knot at {:.3} s ({:.3} m, {:.2} m/s) must come before the end of the rise ({end:.3} s), behind the standing COM ({x1:.3} m) and still moving forward",
                                kb.t, kb.p, kb.v
                            ),
                        });
                    }
                    knots.push(kb);
                }
                knots.push(Knot::rest(end, x1));
                knots
            })?,
        };
        let times = MovementTimes {
            start_s: onset_s,
            seat_off_s: t_so,
            end_s: end,
        };
        Ok((p, times))
    }

    /// The knee-angle profile after seat-off: from the exact state of the two-link
    /// legs at seat-off (hip at seat height `z0` on its forward path) to rest at the
    /// standing angle `k1` at `hz_end` — a quintic in knee angle, which stays well
    /// conditioned near full extension where the hip height no longer is.
    fn knee_profile(
        legs: &LegGeometry,
        hip_x: &Profile,
        z0: f64,
        t_so: f64,
        hz_end: f64,
        k1: f64,
    ) -> Result<Profile, SynthError> {
        let x = hip_x.eval(t_so);
        let (sk, th) = two_link(legs, [x[0], z0], [x[1], 0.0], [x[2], 0.0]).ok_or_else(|| {
            SynthError::Design {
                what: format!("the legs cannot reach the seated hip position at {t_so:.3} s"),
            }
        })?;
        let knots = vec![
            Knot {
                t: t_so,
                p: sk[0] - th[0],
                v: sk[1] - th[1],
                a: sk[2] - th[2],
            },
            Knot::rest(hz_end, k1),
        ];
        // The seat-off knot carries the hips' forward drift (it need not be at rest);
        // the profile is used from seat-off on.
        Profile::from_moving_start("knee", knots)
    }

    /// Constant profiles holding the standing posture (static trial).
    pub fn standing_profiles(&self, legs: &LegGeometry, planar: &PlanarCom) -> SagittalProfiles {
        let e = &self.standing;
        SagittalProfiles {
            pelvis: Profile::constant(e.pelvis),
            head: Profile::constant(e.head),
            hip_x: Profile::constant(legs.shank * e.shank.sin() + legs.thigh * e.thigh.sin()),
            knee: Profile::constant(e.shank - e.thigh),
            knee_from_s: f64::NEG_INFINITY,
            seated_hip_z: legs.shank * e.shank.cos() + legs.thigh * e.thigh.cos(),
            shoulder: Profile::constant(e.shoulder),
            elbow: Profile::constant(e.elbow),
            com_x: Profile::constant(planar.partials(e.trunk, &e.states()).g),
        }
    }
}

impl Posture {
    /// The posture as angle states at rest (the trunk is not part of them).
    pub fn states(&self) -> AngleStates {
        let mut s = [[0.0; 3]; 6];
        s[Angle::Shank as usize][0] = self.shank;
        s[Angle::Thigh as usize][0] = self.thigh;
        s[Angle::Pelvis as usize][0] = self.pelvis;
        s[Angle::HeadRel as usize][0] = self.head;
        s[Angle::Shoulder as usize][0] = self.shoulder;
        s[Angle::Elbow as usize][0] = self.elbow;
        s
    }
}
