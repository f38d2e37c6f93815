//! The figure of a force-trace analysis: the measured force against the stage travel with the
//! landmarks B, E, D marked, and, when a prediction is given, a second panel with the predicted
//! particle centre (and the simulator's, when the trace carries it).

use crate::{Figure, Marker, Panel, Series, Style};

/// The data of a force-trace figure, SI units (m, N); drawn in nm and nN of travel from the
/// first sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceFigure<'a> {
    /// Figure title.
    pub title: String,
    /// Stage position of each sample, m.
    pub position_m: &'a [f64],
    /// Measured force of each sample, N.
    pub force_n: &'a [f64],
    /// Landmarks: label and stage position, m.
    pub landmarks: Vec<(String, f64)>,
    /// Predicted particle centre: `(stage position, centre)` pairs, m (no second panel when
    /// empty).
    pub predicted: Vec<(f64, f64)>,
    /// The simulator's particle centre of each sample, m, when the trace holds it.
    pub truth: Option<&'a [f64]>,
}

impl TraceFigure<'_> {
    /// The figure: the force panel, then the position panel when there is a prediction.
    pub fn figure(&self) -> Figure {
        let y0 = self.position_m.first().copied().unwrap_or(0.0);
        let nm = |y: f64| (y - y0) * 1e9;
        let mut force = Panel::new("stage travel (nm)", "force (nN)");
        force.series.push(Series::line(
            "measured force F_meas",
            self.position_m
                .iter()
                .zip(self.force_n)
                .map(|(&y, &f)| (nm(y), f * 1e9))
                .collect(),
        ));
        force.markers = self
            .landmarks
            .iter()
            .map(|(label, y)| Marker {
                x: nm(*y),
                label: format!(" {label}"),
            })
            .collect();
        let markers = force.markers.clone();
        let mut panels = vec![force];
        if !self.predicted.is_empty() {
            let mut pos = Panel::new("stage travel (nm)", "particle position (nm)");
            pos.series.push(Series::line(
                "predicted particle centre",
                self.predicted
                    .iter()
                    .map(|&(y, p)| (nm(y), nm(p)))
                    .collect(),
            ));
            if let Some(truth) = self.truth {
                let mut t = Series::line(
                    "particle centre (simulator)",
                    self.position_m
                        .iter()
                        .zip(truth)
                        .map(|(&y, &p)| (nm(y), nm(p)))
                        .collect(),
                );
                t.style = Style::Dashed;
                pos.series.push(t);
            }
            pos.markers = markers;
            panels.push(pos);
        }
        Figure {
            title: self.title.clone(),
            panels,
            width: 1000,
            panel_height: 420,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Travel is drawn in nm from the first sample and force in nN; the second panel appears
    /// only with a prediction and carries the landmarks too.
    #[test]
    fn panels_follow_the_data() {
        let y = [100e-9, 101e-9, 102e-9];
        let f = [0.0, 2e-9, 4e-9];
        let mut t = TraceFigure {
            title: "t".into(),
            position_m: &y,
            force_n: &f,
            landmarks: vec![("B".into(), 101e-9)],
            predicted: Vec::new(),
            truth: None,
        };
        let fig = t.figure();
        assert_eq!(fig.panels.len(), 1);
        let p = &fig.panels[0].series[0].points;
        assert!((p[2].0 - 2.0).abs() < 1e-9 && (p[2].1 - 4.0).abs() < 1e-9);
        assert!((fig.panels[0].markers[0].x - 1.0).abs() < 1e-9);
        t.predicted = vec![(101e-9, 150e-9)];
        let fig = t.figure();
        assert_eq!(fig.panels.len(), 2);
        assert!((fig.panels[1].series[0].points[0].1 - 50.0).abs() < 1e-9);
        assert_eq!(fig.panels[1].markers.len(), 1);
    }
}
