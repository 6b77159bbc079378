//! The STS report's figures, assembled from the trial analyses with the primitives of
//! [`super::svg`]. Each returns `(id, caption, svg)`.

use plotters::style::RGBColor;

use super::phases::{Phase, SeatSource};
use super::pose::Side;
use super::sts::{Align, GROUPS, SummaryRow, TrialAnalysis};
use super::svg::{
    self, Band, BarGroup, LegendEntry, Line, Mark, Panel, Shape, StickFrame, condition_colour,
};

/// A finished figure.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Element id (`fig-…`).
    pub id: String,
    /// Caption (HTML-escaped when written).
    pub caption: String,
    /// `<svg>` text.
    pub svg: String,
}

/// What every figure needs: the trials, the condition order, the time alignment.
pub struct Context<'a> {
    /// Trials in session order.
    pub trials: &'a [TrialAnalysis],
    /// Conditions in report order.
    pub conditions: &'a [String],
    /// Alignment event.
    pub align: Align,
    /// Body weight (N).
    pub body_weight_n: f64,
}

impl Context<'_> {
    fn colour(&self, t: &TrialAnalysis) -> RGBColor {
        condition_colour(&t.data.condition, self.conditions)
    }

    fn t0(&self, t: &TrialAnalysis) -> f64 {
        t.event_time(self.align)
    }

    /// `(x = time from the alignment event, y)` of a trial.
    fn series(&self, t: &TrialAnalysis, y: &[f64]) -> Vec<(f64, f64)> {
        let t0 = self.t0(t);
        t.data
            .time
            .iter()
            .zip(y)
            .map(|(x, v)| (x - t0, *v))
            .collect()
    }

    fn line(&self, t: &TrialAnalysis, y: &[f64]) -> Line {
        Line {
            points: self.series(t, y),
            colour: self.colour(t),
            width: 2,
            opacity: 0.9,
        }
    }

    fn legend(&self) -> Vec<LegendEntry> {
        self.conditions
            .iter()
            .map(|c| {
                let n = self
                    .trials
                    .iter()
                    .filter(|t| &t.data.condition == c)
                    .count();
                LegendEntry {
                    text: format!("{c} (n = {n})"),
                    colour: condition_colour(c, self.conditions),
                    line: true,
                }
            })
            .collect()
    }

    fn seat_off_lines(&self) -> Vec<(f64, RGBColor)> {
        self.trials
            .iter()
            .filter_map(|t| {
                let s = t.event_time(Align::SeatOff);
                s.is_finite().then(|| (s - self.t0(t), self.colour(t)))
            })
            .collect()
    }

    /// A panel over the aligned time axis with the seat-off lines.
    fn lines_panel(&self, title: &str, y_label: &str, lines: Vec<Line>) -> Panel {
        Panel {
            title: title.into(),
            x_label: self.align.axis_label().into(),
            y_label: y_label.into(),
            lines,
            vlines: self.seat_off_lines(),
            ..Panel::default()
        }
    }

    fn time_panel(&self, title: &str, y_label: &str, ys: Vec<(usize, Vec<f64>)>) -> Panel {
        let lines = ys
            .into_iter()
            .map(|(i, y)| self.line(&self.trials[i], &y))
            .collect();
        self.lines_panel(title, y_label, lines)
    }

    /// The trial's line for one side of a bilateral joint: right solid, left pale.
    fn side_line(&self, t: &TrialAnalysis, side: &str, y: &[f64]) -> Line {
        let (opacity, width) = if side == "l" { (0.4, 1) } else { (0.95, 2) };
        Line {
            opacity,
            width,
            ..self.line(t, y)
        }
    }

    /// The condition legend and the side key of [`Context::side_line`].
    fn sides_legend(&self) -> Vec<LegendEntry> {
        let mut legend = self.legend();
        legend.push(LegendEntry {
            text: "right: solid, left: pale".into(),
            colour: RGBColor(90, 90, 90),
            line: true,
        });
        legend
    }
}

const PHASE_COLOURS: [(Phase, RGBColor); 4] = [
    (Phase::Seated, RGBColor(150, 150, 150)),
    (Phase::Transient1, RGBColor(255, 176, 0)),
    (Phase::Transient2, RGBColor(235, 80, 80)),
    (Phase::Standing, RGBColor(160, 110, 210)),
];

fn phase_bands(c: &Context, t: &TrialAnalysis) -> Vec<Band> {
    let t0 = c.t0(t);
    PHASE_COLOURS
        .iter()
        .filter_map(|(ph, col)| {
            let s = t.phases.span(*ph);
            s.present().then_some(Band {
                x0: s.start_s - t0,
                x1: s.end_s - t0,
                colour: *col,
                opacity: 0.18,
            })
        })
        .collect()
}

fn phase_legend() -> Vec<LegendEntry> {
    PHASE_COLOURS
        .iter()
        .map(|(p, c)| LegendEntry {
            text: p.short().into(),
            colour: *c,
            line: false,
        })
        .collect()
}

/// 1. Phases: seat and feet loads and COM speed per trial, phases shaded.
pub fn phases(c: &Context, vq: f64, rise_frac: f64, seat_thr: f64) -> Result<Figure, String> {
    let mut panels = Vec::new();
    let bw = c.body_weight_n;
    for t in c.trials {
        let bands = phase_bands(c, t);
        let seat_label = match &t.phases.seat_source {
            SeatSource::Plate(n, _) => format!("seat plate {n}"),
            SeatSource::Estimated => "seat load estimated".into(),
            SeatSource::None => "no seat load".into(),
        };
        let pct = |v: &[f64]| v.iter().map(|x| 100.0 * x / bw).collect::<Vec<_>>();
        let thr_line: Vec<f64> = vec![100.0 * seat_thr / bw; t.data.n_frames()];
        panels.push(Panel {
            title: format!(
                "{} ({}): vertical loads ({seat_label})",
                t.data.name, t.data.condition
            ),
            x_label: c.align.axis_label().into(),
            y_label: "vertical load (% body weight)".into(),
            lines: vec![
                Line {
                    points: c.series(t, &thr_line),
                    colour: RGBColor(120, 120, 120),
                    width: 1,
                    opacity: 0.8,
                },
                Line {
                    width: 3,
                    ..c.line(t, &pct(&t.phases.seat_load))
                },
                Line {
                    points: c.series(t, &pct(&t.phases.feet_load)),
                    colour: RGBColor(60, 60, 60),
                    width: 2,
                    opacity: 0.9,
                },
            ],
            bands: bands.clone(),
            ..Panel::default()
        });
        let thr: Vec<f64> = vec![vq; t.data.n_frames()];
        let rise: Vec<f64> = vec![t.phases.rise_level_m_s; t.data.n_frames()];
        panels.push(Panel {
            title: format!("{} ({}): COM speed", t.data.name, t.data.condition),
            x_label: c.align.axis_label().into(),
            y_label: "COM speed (m/s)".into(),
            lines: vec![
                Line {
                    points: c.series(t, &thr),
                    colour: RGBColor(120, 120, 120),
                    width: 1,
                    opacity: 0.8,
                },
                Line {
                    points: c.series(t, &rise),
                    colour: RGBColor(200, 120, 0),
                    width: 1,
                    opacity: 0.9,
                },
                Line {
                    width: 3,
                    ..c.line(t, &t.phases.com_speed)
                },
            ],
            bands,
            ..Panel::default()
        });
    }
    let mut legend: Vec<LegendEntry> = c
        .legend()
        .into_iter()
        .map(|l| LegendEntry {
            text: format!("seat load / COM speed, {}", l.text),
            ..l
        })
        .collect();
    legend.push(LegendEntry {
        text: "feet load".into(),
        colour: RGBColor(60, 60, 60),
        line: true,
    });
    legend.push(LegendEntry {
        text: format!("thresholds (seat {seat_thr} N, quiet {vq} m/s)"),
        colour: RGBColor(150, 150, 150),
        line: true,
    });
    legend.push(LegendEntry {
        text: format!("rise level ({:.0} % of peak COM speed)", 100.0 * rise_frac),
        colour: RGBColor(200, 120, 0),
        line: true,
    });
    legend.extend(phase_legend());
    Ok(Figure {
        id: "fig-phases".into(),
        caption: format!(
            "Phases per trial (seed 001 §2.2), shaded: seated equilibrium, transient 1 (thighs on the seat), transient 2 (no seat contact), standing equilibrium. Left: seat and feet vertical loads (% body weight, {bw:.0} N); right: whole-body COM speed. Boundaries: seat-off where the raw seat load falls below {seat_thr} N, refined to the unloading instant; onset and standing where the COM speed reaches and finally falls below {:.0} % of its rise peak (orange); the movement lies between stretches below the quiet band (< {vq} m/s).",
            100.0 * rise_frac
        ),
        svg: svg::panels("fig-phases-svg", "Phases", &panels, 2, (560, 250), &legend)?,
    })
}

/// 2. Kinematic fit: global relative error and RMS marker error over time.
pub fn fit(c: &Context) -> Result<Figure, String> {
    let gre: Vec<(usize, Vec<f64>)> = c
        .trials
        .iter()
        .enumerate()
        .map(|(i, t)| (i, t.gre.clone()))
        .collect();
    let rms: Vec<(usize, Vec<f64>)> = c
        .trials
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let f = &t.data.fit;
            (
                i,
                (0..t.data.n_frames())
                    .map(|k| {
                        if f.count[k] > 0 {
                            1e3 * (f.sum_sq[k] / f.count[k] as f64).sqrt()
                        } else {
                            f64::NAN
                        }
                    })
                    .collect(),
            )
        })
        .collect();
    let panels = vec![
        c.time_panel(
            "Global relative error (seed 001 Fig. 6)",
            "global relative error (%)",
            gre,
        ),
        c.time_panel("RMS marker error", "RMS marker error (mm)", rms),
    ];
    Ok(Figure {
        id: "fig-fit".into(),
        caption: "Kinematic fit over time: global relative error 100‖X_mod − X_exp‖/‖X_exp‖ over the markers fitted in each frame and the RMS marker distance (both from marker_fit). Thin vertical lines: seat-off.".into(),
        svg: svg::panels("fig-fit-svg", "Kinematic fit", &panels, 2, (560, 300), &c.legend())?,
    })
}

/// Sagittal coordinates `(forward, up)` of a lab point.
fn sagittal(t: &TrialAnalysis, x: f64, y: f64, z: f64) -> (f64, f64) {
    (t.forward.x * x + t.forward.y * y, z)
}

/// 3a. COM trajectory in the sagittal plane.
pub fn com_path(c: &Context) -> Result<Figure, String> {
    let mut lines = Vec::new();
    let mut marks = Vec::new();
    let mut labels = Vec::new();
    for t in c.trials {
        let p = &t.data.com.p;
        let (a, b) = analysis_window(t);
        let pts: Vec<(f64, f64)> = (0..t.data.n_frames())
            .filter(|&k| t.data.time[k] >= a - 1e-9 && t.data.time[k] <= b + 1e-9)
            .map(|k| sagittal(t, p[0][k], p[1][k], p[2][k]))
            .collect();
        let at = |time: f64| {
            let k = t.data.time.partition_point(|&x| x < time);
            (k < t.data.n_frames()).then(|| sagittal(t, p[0][k], p[1][k], p[2][k]))
        };
        for (ev, shape) in [
            (Align::Onset, Shape::Triangle),
            (Align::SeatOff, Shape::Dot),
            (Align::Standing, Shape::Cross),
        ] {
            let tm = t.event_time(ev);
            if tm.is_finite()
                && let Some(q) = at(tm)
            {
                marks.push(Mark {
                    at: q,
                    colour: c.colour(t),
                    shape,
                    size: 6,
                });
            }
        }
        // Name the paths when colour alone cannot tell the trials apart.
        if c.conditions.len() == 1
            && let Some(&(x, y)) = pts.first()
        {
            labels.push((x, y, format!(" {}", t.data.name), c.colour(t)));
        }
        lines.push(Line {
            points: pts,
            colour: c.colour(t),
            width: 2,
            opacity: 0.9,
        });
    }
    let mut legend = c.legend();
    legend.push(LegendEntry {
        text: "▲ onset  ● seat-off  ✕ standing".into(),
        colour: RGBColor(255, 255, 255),
        line: false,
    });
    let panel = Panel {
        title: "Whole-body COM (GCOM) in the sagittal plane (seed 001 Fig. 7)".into(),
        x_label: "forward (m, lab, along the subject's forward axis)".into(),
        y_label: "up (m)".into(),
        lines,
        marks,
        labels,
        equal_aspect: true,
        ..Panel::default()
    };
    Ok(Figure {
        id: "fig-com-path".into(),
        caption: "GCOM trajectory in the sagittal plane (equal scales) from the start of the seated phase (or the first frame) to the end of the standing phase (or the last frame); paths are named at their start when there is one condition. Markers: rise onset (triangle), seat-off (dot), standing reached (cross).".into(),
        svg: svg::panels("fig-com-path-svg", "COM path", &[panel], 1, (900, 420), &legend)?,
    })
}

/// The analysed part of a trial: from the seated phase (or the first frame) to the
/// end of the standing phase (or the last frame).
pub fn analysis_window(t: &TrialAnalysis) -> (f64, f64) {
    let time = &t.data.time;
    let (first, last) = (time[0], time[time.len() - 1]);
    let seated = t.phases.span(Phase::Seated);
    let standing = t.phases.span(Phase::Standing);
    (
        if seated.present() {
            seated.start_s
        } else {
            first
        },
        if standing.present() {
            standing.end_s
        } else {
            last
        },
    )
}

/// 3b. COM velocity and acceleration components over time.
pub fn com_kinematics(c: &Context) -> Result<Figure, String> {
    let comp = |f: &dyn Fn(&TrialAnalysis) -> Vec<f64>| -> Vec<(usize, Vec<f64>)> {
        c.trials
            .iter()
            .enumerate()
            .map(|(i, t)| (i, f(t)))
            .collect()
    };
    let fwd = |t: &TrialAnalysis, v: &[Vec<f64>; 3]| -> Vec<f64> {
        (0..t.data.n_frames())
            .map(|k| t.forward.x * v[0][k] + t.forward.y * v[1][k])
            .collect()
    };
    let panels = vec![
        c.time_panel(
            "COM forward velocity",
            "forward velocity (m/s)",
            comp(&|t| fwd(t, &t.data.com.v)),
        ),
        c.time_panel(
            "COM vertical velocity",
            "vertical velocity (m/s)",
            comp(&|t| t.data.com.v[2].clone()),
        ),
        c.time_panel(
            "COM forward acceleration",
            "forward acceleration (m/s²)",
            comp(&|t| fwd(t, &t.data.com.a)),
        ),
        c.time_panel(
            "COM vertical acceleration",
            "vertical acceleration (m/s²)",
            comp(&|t| t.data.com.a[2].clone()),
        ),
    ];
    Ok(Figure {
        id: "fig-com-kinematics".into(),
        caption: "COM velocity and acceleration (forward = horizontal, perpendicular to the hip line; vertical = lab z). Thin vertical lines: seat-off of each trial.".into(),
        svg: svg::panels(
            "fig-com-kinematics-svg",
            "COM kinematics",
            &panels,
            2,
            (560, 260),
            &c.legend(),
        )?,
    })
}

fn axis_name(a: char) -> &'static str {
    match a {
        'X' => "x (forward)",
        'Y' => "y (left)",
        _ => "z (up)",
    }
}

/// 4a/4b. The three Cardan angles of `joint` (seed 001 Figs. 8–9).
pub fn cardan(c: &Context, joint: &str, label: &str, fig: &str) -> Result<Figure, String> {
    let seq = c
        .trials
        .iter()
        .find_map(|t| t.data.kinematics.get(joint).map(|k| k.euler_seq.clone()))
        .ok_or_else(|| format!("no joint {joint} in the kinematics tables"))?;
    let rnames: Vec<String> = seq
        .chars()
        .map(|a| match a {
            'X' => "R1".to_string(),
            'Y' => "R2".to_string(),
            _ => "R3".to_string(),
        })
        .collect();
    let panels: Vec<Panel> = seq
        .chars()
        .enumerate()
        .map(|(i, a)| {
            let ys = c
                .trials
                .iter()
                .enumerate()
                .filter_map(|(ti, t)| {
                    t.data
                        .kinematics
                        .get(joint)
                        .and_then(|k| k.euler_deg.get(i).cloned())
                        .map(|y| (ti, y))
                })
                .collect();
            c.time_panel(
                &format!("{label}: {} about {}", rnames[i], axis_name(a)),
                "angle (deg)",
                ys,
            )
        })
        .collect();
    Ok(Figure {
        id: fig.into(),
        caption: format!(
            "{label}: the consecutive Cardan angles {} ({seq} sequence, child relative to parent; axes of the neutral pose: x forward, y left, z up).",
            rnames.join(", ")
        ),
        svg: svg::panels(
            &format!("{fig}-svg"),
            label,
            &panels,
            3,
            (400, 270),
            &c.legend(),
        )?,
    })
}

/// 4c. Hip and knee flexion, ankle dorsiflexion (right solid, left pale).
pub fn flexions(c: &Context) -> Result<Figure, String> {
    let mut panels = Vec::new();
    for (j, title) in [
        ("hip", "hip flexion (thigh vs trunk line)"),
        ("knee", "knee flexion"),
        ("ankle", "ankle dorsiflexion (shank inclination)"),
    ] {
        let mut lines = Vec::new();
        for t in c.trials {
            for side in ["l", "r"] {
                if let Some(y) = t.angles.get(&format!("{j}_{side}")) {
                    lines.push(c.side_line(t, side, y));
                }
            }
        }
        panels.push(c.lines_panel(title, "angle (deg)", lines));
    }
    let legend = c.sides_legend();
    Ok(Figure {
        id: "fig-flexion".into(),
        caption: "Sagittal joint angles from the joint centres (independent of the segment-frame calibration): hip flexion = thigh (hip → knee) relative to the trunk line (sacrum → C7), knee flexion = thigh relative to shank (knee → ankle), ankle dorsiflexion = forward inclination of the shank (feet flat). Flexion and dorsiflexion positive; right side solid, left side pale.".into(),
        svg: svg::panels("fig-flexion-svg", "Flexion", &panels, 3, (400, 270), &legend)?,
    })
}

/// Non-root joints of the model, in table order.
fn joints(c: &Context) -> Vec<String> {
    let t = &c.trials[0];
    let mut v: Vec<String> = Vec::new();
    for (j, ax) in t.data.loads.keys() {
        if ax == "lab" && j != "root" && !v.contains(j) {
            v.push(j.clone());
        }
    }
    let order = [
        "sacrum",
        "c7",
        "shoulder_r",
        "shoulder_l",
        "elbow_r",
        "elbow_l",
        "hip_r",
        "hip_l",
        "knee_r",
        "knee_l",
        "ankle_r",
        "ankle_l",
    ];
    v.sort_by_key(|j| order.iter().position(|o| o == j).unwrap_or(order.len()));
    v
}

/// 5a. Global joint torque magnitude at each joint (seed 001 Fig. 10).
pub fn torques(c: &Context) -> Result<Figure, String> {
    let panels: Vec<Panel> = joints(c)
        .iter()
        .map(|j| {
            let ys = c
                .trials
                .iter()
                .enumerate()
                .filter_map(|(i, t)| {
                    t.data.wrench(j, "lab").map(|w| {
                        (
                            i,
                            (0..t.data.n_frames())
                                .map(|k| {
                                    (w.m[0][k].powi(2) + w.m[1][k].powi(2) + w.m[2][k].powi(2))
                                        .sqrt()
                                })
                                .collect(),
                        )
                    })
                })
                .collect();
            c.time_panel(&format!("{j}: |M|"), "torque magnitude (N·m)", ys)
        })
        .collect();
    Ok(Figure {
        id: "fig-torques".into(),
        caption: "Global joint torque magnitude |M| (parent on child, about the joint centre) at each joint.".into(),
        svg: svg::panels("fig-torques-svg", "Joint torques", &panels, 4, (330, 230), &c.legend())?,
    })
}

/// 5b. Joint force components (seed 001 Fig. 11), subject axes.
pub fn forces(c: &Context) -> Result<Figure, String> {
    // One row per joint; the two sides of a bilateral joint share its panels (right
    // solid, left pale), so every joint is shown without doubling the figure.
    // (base name, [(joint, side)])
    let mut rows: Vec<(String, Vec<(String, &str)>)> = Vec::new();
    let all = joints(c);
    for j in &all {
        let (base, side) = match j.rsplit_once('_') {
            Some((b, s)) if s == "l" || s == "r" => (b.to_string(), s),
            _ => (j.clone(), ""),
        };
        match rows.iter_mut().find(|(b, _)| *b == base) {
            Some((_, v)) => v.push((j.clone(), side)),
            None => rows.push((base, vec![(j.clone(), side)])),
        }
    }
    let mut panels = Vec::new();
    for (base, members) in &rows {
        let sides = if members.len() > 1 { " (R, L)" } else { "" };
        for (name, comp) in [("forward", 0usize), ("lateral (left)", 1), ("vertical", 2)] {
            let mut lines = Vec::new();
            for t in c.trials {
                for (joint, side) in members {
                    let Some(w) = t.data.wrench(joint, "lab") else {
                        continue;
                    };
                    let f = t.forward;
                    let y: Vec<f64> = (0..t.data.n_frames())
                        .map(|k| match comp {
                            0 => f.x * w.f[0][k] + f.y * w.f[1][k],
                            1 => -f.y * w.f[0][k] + f.x * w.f[1][k],
                            _ => w.f[2][k],
                        })
                        .collect();
                    lines.push(c.side_line(t, side, &y));
                }
            }
            panels.push(c.lines_panel(&format!("{base}{sides}: F {name}"), "force (N)", lines));
        }
    }
    let legend = c.sides_legend();
    Ok(Figure {
        id: "fig-forces".into(),
        caption: "Joint force components (parent on child) at every joint, in the subject's axes: forward, lateral (towards the subject's left, along the hip line), vertical. Bilateral joints: right side solid, left side pale.".into(),
        svg: svg::panels(
            "fig-forces-svg",
            "Joint forces",
            &panels,
            3,
            (360, 210),
            &legend,
        )?,
    })
}

/// 5c. Extensor moments over time (N·m/kg).
pub fn extensors(c: &Context) -> Result<Figure, String> {
    let panels: Vec<Panel> = GROUPS
        .iter()
        .map(|(key, label, _)| {
            let ys = c
                .trials
                .iter()
                .enumerate()
                .filter_map(|(i, t)| t.extensor.get(*key).map(|y| (i, y.clone())))
                .collect();
            c.time_panel(
                &format!("{label}: extensor moment"),
                "extensor moment (N·m/kg)",
                ys,
            )
        })
        .collect();
    Ok(Figure {
        id: "fig-extensors".into(),
        caption: "Sagittal extensor moments normalised to body mass (positive = extensor; hips, knees and ankles summed over both sides). The last panel is the total hip + knee extensor moment (FRSTST measure). Thin vertical lines: seat-off.".into(),
        svg: svg::panels("fig-extensors-svg", "Extensor moments", &panels, 3, (400, 270), &c.legend())?,
    })
}

/// 5d. Per-phase peaks and impulses by condition (mean ± SD).
pub fn peak_bars(c: &Context, summary: &[SummaryRow]) -> Result<Figure, String> {
    let colours: Vec<RGBColor> = c
        .conditions
        .iter()
        .map(|k| condition_colour(k, c.conditions))
        .collect();
    let mut charts = Vec::new();
    for ph in [Phase::Transient1, Phase::Transient2, Phase::Rise] {
        for (metric, what, unit) in [
            ("peak_extensor_moment", "peak extensor moment", "N·m/kg"),
            ("extensor_impulse", "extensor impulse", "N·m·s/kg"),
        ] {
            let groups: Vec<BarGroup> = GROUPS
                .iter()
                .map(|(key, _, _)| BarGroup {
                    label: key.to_string(),
                    values: c
                        .conditions
                        .iter()
                        .map(|cond| {
                            summary
                                .iter()
                                .find(|r| {
                                    &r.condition == cond
                                        && r.metric == metric
                                        && r.phase == ph.key()
                                        && r.joint == *key
                                })
                                .map(|r| (r.mean, r.sd))
                                .unwrap_or((f64::NAN, f64::NAN))
                        })
                        .collect(),
                })
                .collect();
            if groups
                .iter()
                .any(|g| g.values.iter().any(|v| v.0.is_finite()))
            {
                charts.push((
                    format!("{what}: {}", ph.short()),
                    format!("{what} ({unit})"),
                    groups,
                ));
            }
        }
    }
    let legend: Vec<LegendEntry> = c
        .legend()
        .into_iter()
        .map(|l| LegendEntry { line: false, ..l })
        .collect();
    Ok(Figure {
        id: "fig-peaks".into(),
        caption: "Per-phase peak and impulse (∫ moment dt) of the extensor moments, normalised to body mass: mean ± SD over the trials of each condition (no error bar for n = 1). hips+knees is the total hip + knee extensor effort (FRSTST measure).".into(),
        svg: svg::bars("fig-peaks-svg", "Peaks and impulses", &charts, &colours, &legend, (600, 300))?,
    })
}

/// The trial the snapshots show: the first `fast` trial, else the one with the
/// shortest complete rise, else the first.
pub fn snapshot_trial(trials: &[TrialAnalysis]) -> usize {
    if let Some(i) = trials.iter().position(|t| t.data.condition == "fast") {
        return i;
    }
    (0..trials.len())
        .filter(|&i| trials[i].rise_duration().is_finite())
        .min_by(|&a, &b| {
            trials[a]
                .rise_duration()
                .total_cmp(&trials[b].rise_duration())
        })
        .unwrap_or(0)
}

/// Snapshot instants `(time, label)`: onset, seat-off, peak upward COM velocity,
/// standing — or evenly spaced over the recording where an event is missing.
pub fn snapshot_times(t: &TrialAnalysis) -> Vec<(f64, String)> {
    let time = &t.data.time;
    let (first, last) = (time[0], time[time.len() - 1]);
    let rise = t.phases.span(Phase::Rise);
    let (a, b) = if rise.present() {
        (rise.start_s, rise.end_s)
    } else {
        (first, last)
    };
    let vz = &t.data.com.v[2];
    let kpeak = (0..time.len())
        .filter(|&k| time[k] >= a && time[k] <= b && vz[k].is_finite())
        .max_by(|&x, &y| vz[x].total_cmp(&vz[y]));
    let start = match t.phases.onset.as_ref() {
        Some(o) => (o.time_s, "rise onset".to_string()),
        None => (a, "first frame".to_string()),
    };
    let end = match t.phases.standing.as_ref() {
        Some(s) => (s.time_s, "standing reached".to_string()),
        None => (b, "last frame".to_string()),
    };
    let peak = kpeak.map(|k| (time[k], "peak upward COM velocity".to_string()));
    let mut out = vec![start.clone()];
    match (t.phases.seat_off.as_ref(), peak) {
        (Some(s), Some(p)) if (p.0 - s.time_s).abs() > 1.5 / t.data.rate_hz => {
            out.push((s.time_s, "seat-off".into()));
            out.push(p);
        }
        (Some(s), _) => {
            out.push((s.time_s, "seat-off".into()));
            out.push((
                0.5 * (s.time_s + end.0),
                "between seat-off and standing".into(),
            ));
        }
        (None, Some(p)) => {
            out.push((
                0.5 * (start.0 + p.0),
                "between start and peak velocity".into(),
            ));
            out.push(p);
        }
        (None, None) => {
            out.push((a + (b - a) / 3.0, "one third".into()));
            out.push((a + 2.0 * (b - a) / 3.0, "two thirds".into()));
        }
    }
    out.push(end);
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    out
}

fn segment_style(side: Side) -> (RGBColor, u32) {
    match side {
        Side::Right => (RGBColor(31, 90, 200), 4),
        Side::Left => (RGBColor(150, 175, 230), 3),
        Side::Axial => (RGBColor(20, 50, 140), 4),
    }
}

/// Sagittal stick frame of trial `t` at frame `k`.
pub fn stick_frame(t: &TrialAnalysis, k: usize, title: String) -> Option<StickFrame> {
    let sk = t.skeleton.as_ref()?;
    let pose = sk.pose(&t.data, k)?;
    let s = |p: &nalgebra::Vector3<f64>| sagittal(t, p.x, p.y, p.z);
    let gc = &t.data.global_cop;
    let cop = (gc[0][k].is_finite() && gc[2][k].is_finite())
        .then(|| sagittal(t, gc[0][k], gc[1][k], gc[2][k]));
    let floor = t
        .data
        .plates
        .iter()
        .map(|p| p.surface_z())
        .filter(|z| z.is_finite())
        .fold(f64::INFINITY, f64::min);
    let floor = if floor.is_finite() { floor } else { 0.0 };
    // Draw the left side first so the right side lies on top.
    let mut segs = pose.segments.clone();
    segs.sort_by_key(|x| match x.2 {
        Side::Left => 0,
        _ => 1,
    });
    Some(StickFrame {
        title,
        segments: segs
            .iter()
            .map(|(a, b, side)| {
                let (c, w) = segment_style(*side);
                (s(a), s(b), c, w)
            })
            .collect(),
        joints: pose
            .joints
            .iter()
            .map(|(j, p)| {
                let m = t
                    .data
                    .wrench(j, "lab")
                    .map(|w| (w.m[0][k].powi(2) + w.m[1][k].powi(2) + w.m[2][k].powi(2)).sqrt())
                    .unwrap_or(f64::NAN);
                (s(p), m, j.clone())
            })
            .collect(),
        com: {
            let p = &t.data.com.p;
            sagittal(t, p[0][k], p[1][k], p[2][k])
        },
        cop,
        floor,
    })
}

/// Common axis ranges of stick frames.
pub fn stick_ranges(frames: &[StickFrame]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for f in frames {
        for (a, b, _, _) in &f.segments {
            for p in [a, b] {
                x0 = x0.min(p.0);
                x1 = x1.max(p.0);
                y0 = y0.min(p.1);
                y1 = y1.max(p.1);
            }
        }
        y0 = y0.min(f.floor);
    }
    let (dx, dy) = (0.08 * (x1 - x0).max(0.1), 0.05 * (y1 - y0).max(0.1));
    ((x0 - dx, x1 + dx), (y0 - dy, y1 + dy))
}

/// 6. Stick figure snapshots (seed 001 Fig. 12).
pub fn snapshots(c: &Context) -> Result<Option<Figure>, String> {
    let i = snapshot_trial(c.trials);
    let t = &c.trials[i];
    if t.skeleton.is_none() {
        return Ok(None);
    }
    let frames: Vec<StickFrame> = snapshot_times(t)
        .into_iter()
        .filter_map(|(tm, label)| {
            let k = t
                .data
                .time
                .partition_point(|&x| x < tm - 0.5 / t.data.rate_hz)
                .min(t.data.n_frames() - 1);
            stick_frame(t, k, format!("{label}: t = {:.2} s", t.data.time[k]))
        })
        .collect();
    if frames.is_empty() {
        return Ok(None);
    }
    let m_max = frames
        .iter()
        .flat_map(|f| f.joints.iter().map(|j| j.1))
        .filter(|m| m.is_finite())
        .fold(0.0f64, f64::max);
    let ranges = stick_ranges(&frames);
    Ok(Some(Figure {
        id: "fig-snapshots".into(),
        caption: format!(
            "{} ({}) at four instants, sagittal view: fitted model (right side dark, left pale), global joint torques |M| as black circles (area ∝ |M|; largest {m_max:.0} N·m), GCOM (red dot) and GCOP (green star; the seat COP is included while the seat is loaded).",
            t.data.name, t.data.condition
        ),
        svg: svg::sticks(
            "fig-snapshots-svg",
            "Stick figures",
            &frames,
            ranges,
            m_max,
            (300, 380),
        )?,
    }))
}
