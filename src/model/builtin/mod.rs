//! Built-in models from the source papers (documented in `docs/models.md`).
//!
//! | name | source | bodies | DOF |
//! |---|---|---|---|
//! | `sts13` | Raison et al. 2012: sit-to-stand, 13 bodies, free root + 12 spherical joints, 28 markers, de Leva | 13 | 42 |
//! | `sts13pig` | `sts13` with Plug-in Gait markers, joint-centre points, Harrington hip centres | 13 | 42 |
//! | `human42` | `sts13` with the exact numbers of the peer benchmark model `shared/peers/human42.py` | 13 | 42 |
//! | `arm3` | Vadiraj et al. 2016: planar shoulder–elbow–wrist chain, per-subject Table II | 3 | 3 |
//! | `trunk3` | Kawaguchi & Takehara 2018: seated occupant, planar pelvis (x, y, θ) + spine + head | 3 | 5 |
//! | `huston17` | Huston: Huston's 17-body seated model, spherical joints | 17 | 54 |
//! | `passenger40` | seed 003: standing bus passenger, free root + spherical/universal/revolute joints, foot contact triangles, right-hand grip | 15 | 40 |
//! | `cgm` | Conventional Gait Model / Plug-in Gait lower body ([`crate::model::cgm`]), HAT in the pelvis | 7 | 22 |

mod arm3;
mod huston17;
mod passenger40;

mod sts13;
mod sts13pig;
mod trunk3;

pub use arm3::arm3;
pub use huston17::huston17;
pub use passenger40::{
    FOOT_CONTACTS, FOOT_TURN_OUT, FREE_ELBOW, HOLD_ELBOW, THUMS_AM50, passenger40,
    passenger40_stance,
};

pub use sts13::{human42, sts13};
pub use sts13pig::sts13pig;
pub use trunk3::trunk3;

use super::bsp::Sex;
use super::{Model, ModelError};

/// Subject anthropometry used to scale built-in models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subject {
    /// Body mass (kg).
    pub mass: f64,
    /// Stature (m).
    pub height: f64,
    /// Sex (selects the de Leva table).
    pub sex: Sex,
}

impl Default for Subject {
    /// A 75 kg, 1.75 m adult male (the peer benchmark subject).
    fn default() -> Self {
        Subject {
            mass: 75.0,
            height: 1.75,
            sex: Sex::Male,
        }
    }
}

/// Names and one-line descriptions of the built-in models.
pub const BUILTINS: [(&str, &str); 8] = [
    (
        "sts13",
        "Raison et al. 2012 sit-to-stand: 13 bodies, free root + 12 spherical joints (42 DOF), 28 markers, de Leva scaled to the subject",
    ),
    (
        "sts13pig",
        "sts13 with Vicon Plug-in Gait marker names, joint-centre points and Harrington hip centres",
    ),
    (
        "human42",
        "the peer benchmark model of shared/peers/human42.py (sts13 geometry with its exact numbers)",
    ),
    (
        "arm3",
        "Vadiraj et al. 2016 IMU arm: planar shoulder-elbow-wrist chain, Table II subject 1 (use --subject-table for others)",
    ),
    (
        "trunk3",
        "Kawaguchi & Takehara 2018 seated occupant: planar pelvis (x, y, theta) + spine + head, seat contact points",
    ),
    (
        "huston17",
        "Huston Huston 17-body seated model, spherical joints, Tables 8.2/8.3",
    ),
    (
        "passenger40",
        "seed 003 standing bus passenger: 15 bodies, free root + spherical L5/S1, T1/C7, shoulders, hips, ankles, universal elbows and wrists, revolute knees (40 DOF), heel/inner/outer-ball foot contacts, right-hand grip; de Leva scaled to the subject (THUMS AM50: --mass 77.1 --height 1.78)",
    ),
    (
        "cgm",
        "Conventional Gait Model (Plug-in Gait) lower body: Davis hips, chord-rule knees and ankles, static anatomical calibration, Dempster, head-arms-trunk in the pelvis",
    ),
];

/// Build the built-in model `name` for `subject`.
pub fn by_name(name: &str, subject: &Subject) -> Result<Model, ModelError> {
    match name {
        "sts13" => sts13(subject),
        "sts13pig" => sts13pig(subject),
        "human42" => human42(),
        "arm3" => arm3(&super::bsp::SubjectTable::seed002(1).expect("subject 1 exists")),
        "trunk3" => trunk3(subject),
        "huston17" => huston17(),
        "passenger40" => passenger40(subject),
        "cgm" => cgm(subject),
        other => Err(ModelError::UnknownBuiltin {
            name: other.to_string(),
        }),
    }
}

/// The built-in `cgm`: the CGM calibration ([`super::cgm::calibrate`]) on a typical
/// standing pose scaled to `subject`'s stature ([`super::cgm::typical_static`]).
/// Sessions replace it by the calibration on their own static trial.
pub fn cgm(subject: &Subject) -> Result<Model, ModelError> {
    use super::cgm::{CgmError, CgmOptions, CgmSubject, calibrate, typical_static};
    let (markers, meas) = typical_static(subject.height);
    let s = CgmSubject {
        mass: subject.mass,
        height: subject.height,
        sex: subject.sex,
    };
    calibrate(&markers, &meas, &s, &CgmOptions::default(), "built-in cgm")
        .map(|c| c.model)
        .map_err(|e| match e {
            CgmError::Model(m) => m,
            other => ModelError::BadParameter {
                model: "cgm".into(),
                what: other.to_string(),
            },
        })
}
