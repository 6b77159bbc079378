//! The figure layer of every report: SVG figures drawn with plotters' SVG backend,
//! returned as `<svg>` text for a [`crate::report::page`] to inline. It knows
//! nothing of any report's data.
//!
//! Tour:
//! * [`palette`] — the one colour policy: conditions, subjects, repeated trials,
//!   body sides, phase shading, the stick figure's marks, reference greys; `hex`.
//! * [`series`] — what a panel draws in data coordinates: [`series::Line`],
//!   [`series::Mark`] (dot, ring, cross, triangle, star), [`series::Band`],
//!   [`series::Bar`], [`series::Rule`] (reference lines), [`series::Label`].
//! * [`legend`] — [`legend::LegendEntry`] with its [`legend::Key`]; one legend row
//!   above a figure's panels.
//! * [`panel`] — [`panel::Panel`] (titled axes with units, numeric or category x
//!   axis, fixed or data ranges, equal scales) and [`panel::panels`], a figure of
//!   panels on a grid; [`panel::tick`] formats tick labels.
//! * [`bars`] — grouped bars with error bars ([`bars::BarChart`], [`bars::bars`]).
//! * [`heatmap`] — cell grids coloured on a diverging scale ([`heatmap::HeatMap`]).
//! * [`stick`] — sagittal stick figures ([`stick::StickFrame`], [`stick::sticks`]).
//! * [`animation`] — the animated stick figure and its player script.
//!
//! A finished figure is a [`Figure`]: element id, heading, caption and `<svg>`.

pub mod animation;
pub mod bars;
pub mod heatmap;
pub mod legend;
pub mod palette;
pub mod panel;
pub mod series;
pub mod stick;

/// Errors of the figure layer.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The SVG backend failed.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The data a figure needs is missing.
    #[error("{0}")]
    Missing(String),
}

impl FigureError {
    /// A plotters error as a [`FigureError::Draw`].
    pub fn draw(e: impl std::fmt::Debug) -> FigureError {
        FigureError::Draw(format!("{e:?}"))
    }
}

/// A finished figure, ready for [`crate::report::page::Page::figure`].
#[derive(Debug, Clone)]
pub struct Figure {
    /// Element id of the `<figure>` (`fig-…`).
    pub id: String,
    /// Heading above the figure (plain text; empty: none).
    pub heading: String,
    /// Caption (plain text, escaped when written).
    pub caption: String,
    /// The figure's body: `<svg>` text (and, for the animation, its controls).
    pub svg: String,
}

#[cfg(test)]
mod tests;
