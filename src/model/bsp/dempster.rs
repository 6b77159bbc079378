//! Dempster (1955) segment parameters as tabulated by Winter (Biomechanics and Motor
//! Control of Human Movement, 4th ed., 2009, Table 4.1) — the table Vicon Plug-in
//! Gait uses.
//!
//! Each row gives the segment mass as a fraction of body mass, the centre of mass as a
//! fraction of the segment length from its proximal end, and the radius of gyration
//! about the centre of mass as a fraction of the length. Dempster gives one radius of
//! gyration per segment; it is used for the two transverse axes, and the longitudinal
//! axis takes de Leva's (1996, male) longitudinal-to-sagittal ratio (Dempster measured
//! none); for the thorax–abdomen and the pelvis, which Winter lists without a radius,
//! de Leva's trunk and lower-trunk radii stand in. Lengths are the subject's own (joint centre to joint centre), not scaled from
//! stature, so no reference subject is needed.
//!
//! The rows of one body add up to 1: pelvis 0.142 + 2 × leg 0.161 + thorax–abdomen
//! 0.355 + head–neck 0.081 + 2 × arm 0.050.

/// The segments of the table used by biodyn's models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Segment {
    /// Head and neck (C7–T1 to ear canal).
    HeadNeck,
    /// Thorax and abdomen (C7–T1 to L4–L5).
    ThoraxAbdomen,
    /// Pelvis (L4–L5 to greater trochanter).
    Pelvis,
    /// Whole arm (glenohumeral joint to ulnar styloid, hand included).
    Arm,
    /// Thigh (hip to knee joint centre).
    Thigh,
    /// Leg / shank (knee to ankle joint centre).
    Shank,
    /// Foot (lateral malleolus to head of the 2nd metatarsal).
    Foot,
}

/// One row (fractions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Segment mass / body mass.
    pub mass_fraction: f64,
    /// Centre of mass distance from the proximal end / length.
    pub com_fraction: f64,
    /// Radius of gyration about the centre of mass / length, transverse axes.
    pub gyration: f64,
    /// Radius of gyration about the long axis / length (de Leva's ratio, see above).
    pub gyration_long: f64,
}

/// The table row of `segment`.
pub fn row_for(segment: Segment) -> Row {
    // (mass fraction, COM from proximal, radius of gyration about COM, long / transverse
    // ratio from de Leva 1996 male: thigh 14.9/32.9, shank 10.3/25.5, foot 12.4/25.7,
    // trunk 16.9/32.8, head 26.1/30.3, upper arm 15.8/28.5).
    let (m, c, r, long) = match segment {
        Segment::HeadNeck => (0.081, 1.0, 0.495, 26.1 / 30.3),
        // Winter gives no radius of gyration for these two: de Leva's (male) trunk
        // and lower-trunk sagittal radii stand in.
        Segment::ThoraxAbdomen => (0.355, 0.63, 0.328, 16.9 / 32.8),
        Segment::Pelvis => (0.142, 0.105, 0.615, 58.7 / 61.5),
        Segment::Arm => (0.050, 0.530, 0.368, 15.8 / 28.5),
        Segment::Thigh => (0.100, 0.433, 0.323, 14.9 / 32.9),
        Segment::Shank => (0.0465, 0.433, 0.302, 10.3 / 25.5),
        Segment::Foot => (0.0145, 0.50, 0.475, 12.4 / 25.7),
    };
    Row {
        mass_fraction: m,
        com_fraction: c,
        gyration: r,
        gyration_long: r * long,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_body_adds_up_to_its_mass() {
        use Segment::*;
        let s: f64 = [HeadNeck, ThoraxAbdomen, Pelvis]
            .iter()
            .map(|s| row_for(*s).mass_fraction)
            .sum::<f64>()
            + 2.0
                * [Arm, Thigh, Shank, Foot]
                    .iter()
                    .map(|s| row_for(*s).mass_fraction)
                    .sum::<f64>();
        assert!((s - 1.0).abs() < 1e-12, "{s}");
        // Winter's "total leg" row (0.161) is the sum of its parts.
        let leg: f64 = [Thigh, Shank, Foot]
            .iter()
            .map(|s| row_for(*s).mass_fraction)
            .sum();
        assert!((leg - 0.161).abs() < 1e-12);
    }
}
