//! Reports: HTML pages with SVG figures and CSV/Parquet tables, built from a
//! session's or a study's results (DESIGN.md §2: `report` reads tables and calls the
//! algorithms, never the other way round).
//!
//! Tour, from the shared layers up:
//! * [`page`] — the self-contained HTML page builder ([`page::Page`],
//!   [`page::figure`]) and [`page::escape`], the one place text becomes HTML.
//! * [`figure`] — the one figure layer (plotters' SVG backend): palette, series,
//!   legends, panels, bar charts, stick figures and their animation. It imports
//!   [`page::escape`] only; no report's data.
//! * [`sts`] — `biodyn report sts`: the sit-to-stand comparison of Raison et al.
//!   2012 (phases, kinematic fit, COM, joint angles, joint efforts, stick figures).
//! * [`gap`] — `gap/report.html` of `biodyn gap`: verdict, gap-map heat maps,
//!   residual against time with the fitted signature, held-out before/after bars,
//!   ranked effects and confounds.
//! * [`arm`] — `biodyn report arm` / `biodyn arm …`: the IMU arm study of Vadiraj et
//!   al. 2016 (study folder, runner, Table I, consistency, ranking, synthetic study).
//!
//! The reports draw through [`figure`] and write through [`page`]; they do not
//! import each other. Methods: `docs/methods/report.md`, `docs/methods/imu.md`.

pub mod arm;
pub mod figure;
pub mod gap;
pub mod page;
pub mod sts;
