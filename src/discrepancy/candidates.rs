//! Workflow step (c), the candidates: the baseline's mu nodes they are
//! simulated on, their runs per effect and parameter value, their surfaces
//! over mu x parameter and fits, and their report entries, compared with
//! the baseline on the points both predict. The two rounds (screen, then
//! complete the best) are driven by [`super::workflow::run`].

use super::fit::{fit_parameters, fit_surface, requests, Fit};
use super::interval::joint_fit;
use super::misfit::{aic, bic, Misfit};
use super::model::{Effect, ModelPoint, Request, SimCurve};
use super::observed::Observed;
use super::report::Candidate;
use super::settings::Settings;
use super::surface::{common_misfits, Node, Prediction, Surface};

impl Settings {
    /// The candidate's nonzero parameter values at G_ref: the screening
    /// values (`screen`: the largest node only; the surface is then linear
    /// in the parameter between 0 and it) or all of them.
    pub(super) fn candidate_values(&self, effect: Effect, screen: bool) -> Vec<f64> {
        let nodes = match effect {
            Effect::Adhesion => &self.adhesion_nodes[1..],
            Effect::InterfacialShearStrength => &self.shear_strength_nodes[1..],
            Effect::TipSubstrateContact => return vec![1.0],
        };
        match (screen, nodes.last()) {
            (true, Some(&v)) => vec![v],
            _ => nodes.to_vec(),
        }
    }
}

/// The baseline's mu nodes the candidates are simulated on, with the
/// baseline's nodes and curves there (the p = 0 column).
pub(super) struct CandidateGrid {
    mu: Vec<f64>,
    nodes: Vec<Node>,
    sims: Vec<Vec<SimCurve>>,
}

impl CandidateGrid {
    /// The nodes of [`candidate_mu_indices`].
    pub(super) fn new(
        settings: &Settings,
        mu_nodes: &[f64],
        nodes: &[Node],
        sims: &[Vec<SimCurve>],
    ) -> CandidateGrid {
        let pick = candidate_mu_indices(settings, mu_nodes);
        CandidateGrid {
            mu: pick.iter().map(|&i| mu_nodes[i]).collect(),
            nodes: pick.iter().map(|&i| nodes[i].clone()).collect(),
            sims: pick.iter().map(|&i| sims[i].clone()).collect(),
        }
    }

    /// The runs of `effect` at `values` on these mu nodes, values outer;
    /// the tip switch only where l_z is above `tip_lz`.
    pub(super) fn requests(
        &self,
        obs: &[Observed],
        settings: &Settings,
        effect: Effect,
        values: &[f64],
    ) -> Vec<Request> {
        let at = |mu: f64| ModelPoint {
            adhesion_range: settings.adhesion_range,
            ..ModelPoint::baseline(mu, settings.reference_shear_modulus)
        };
        let points: Vec<ModelPoint> = values
            .iter()
            .flat_map(|&v| self.mu.iter().map(move |&mu| at(mu).with(effect, v)))
            .collect();
        requests(obs, &points, |o| simulated(settings, effect, o))
    }
}

/// Whether `effect` is simulated for configuration `o`: all but the tip
/// switch at or below `tip_lz`, where it changes nothing (the
/// configuration keeps the baseline's curves).
fn simulated(settings: &Settings, effect: Effect, o: &Observed) -> bool {
    effect != Effect::TipSubstrateContact || o.config.lz() > settings.tip_lz
}

/// Indices into the sorted `mu_nodes` (the settings' nodes and the
/// refinements) of the candidates' mu nodes: those at least
/// `candidate_node_spacing` apart, the settings' nodes first and then the
/// refinements in the order they were made; ascending. All of them: a
/// candidate's own optimum can lie far from the baseline's (measured on
/// the hidden-tip data: 0.40 against 0.58; the three nodes nearest the
/// baseline's optimum, 0.5 to 0.7, left it on the edge at 0.5).
fn candidate_mu_indices(settings: &Settings, mu_nodes: &[f64]) -> Vec<usize> {
    let mut kept: Vec<f64> = Vec::new();
    for &mu in settings.mu_nodes.iter().chain(mu_nodes) {
        if kept
            .iter()
            .all(|k| (k - mu).abs() >= settings.candidate_node_spacing)
        {
            kept.push(mu);
        }
    }
    (0..mu_nodes.len())
        .filter(|&i| kept.iter().any(|k| (k - mu_nodes[i]).abs() < 1e-12))
        .collect()
}

/// A candidate's simulated columns: `columns[v][i]` are the curves of
/// every configuration at `values[v]` and mu node i (values sorted).
pub(super) struct CandidateRuns {
    pub(super) effect: Effect,
    values: Vec<f64>,
    columns: Vec<Vec<Vec<SimCurve>>>,
}

impl CandidateRuns {
    /// No runs yet.
    pub(super) fn new(effect: Effect) -> CandidateRuns {
        CandidateRuns {
            effect,
            values: Vec::new(),
            columns: Vec::new(),
        }
    }

    /// Adds the curves of [`CandidateGrid::requests`] at `values`.
    /// Configurations the tip switch skips keep the baseline's curves
    /// (module docs).
    pub(super) fn add(
        &mut self,
        obs: &[Observed],
        settings: &Settings,
        grid: &CandidateGrid,
        values: &[f64],
        curves: Vec<SimCurve>,
    ) {
        let mut it = curves.into_iter();
        for &v in values {
            let column: Vec<Vec<SimCurve>> = (0..grid.mu.len())
                .map(|i| {
                    obs.iter()
                        .enumerate()
                        .map(|(c, o)| {
                            if simulated(settings, self.effect, o) {
                                it.next().expect("one run per configuration and node")
                            } else {
                                grid.sims[i][c].clone()
                            }
                        })
                        .collect()
                })
                .collect();
            let k = self.values.partition_point(|&x| x < v);
            self.values.insert(k, v);
            self.columns.insert(k, column);
        }
    }

    /// The surface mu x [0, values...] (the 0 column is the baseline's;
    /// the switch has its one column only) and its fit.
    pub(super) fn fit(
        &self,
        obs: &[Observed],
        grid: &CandidateGrid,
    ) -> anyhow::Result<(Fit, Surface)> {
        let switch = self.effect == Effect::TipSubstrateContact;
        let mut nodes = Vec::new();
        for (i, base) in grid.nodes.iter().enumerate() {
            let mut row = if switch { vec![] } else { vec![base.clone()] };
            for column in &self.columns {
                row.push(Node::new(obs, &column[i])?);
            }
            nodes.push(row);
        }
        let mut p = if switch { vec![] } else { vec![0.0] };
        p.extend(&self.values);
        let surface = Surface {
            mu: grid.mu.clone(),
            p,
            nodes,
        };
        Ok((fit_surface(obs, &surface), surface))
    }
}

/// The report's entry for a fitted candidate, compared with the
/// baseline's prediction `base` on the points both predict.
pub(super) fn candidate(
    obs: &[Observed],
    effect: Effect,
    fit: &Fit,
    surface: &Surface,
    base: &Prediction,
    g_ref: f64,
) -> Candidate {
    let k = 3;
    let (mb, mc) = common_misfits(obs, base, &fit.prediction);
    let mut c = Candidate::fitted(
        effect,
        // Its values and intervals as reported, from the joint fit with G
        // free (on the surface as it is: only the final model is refined).
        &fit_parameters(effect, &joint_fit(obs, surface, k, None), g_ref),
        fit.misfit.gap(),
        fit.per_config.iter().map(Misfit::gap).collect(),
        aic(&fit.misfit, k),
        bic(&fit.misfit, k),
        bic(&mb, 2) - bic(&mc, k),
        mc.gap() / mb.gap(),
        fit.at_edge,
    );
    if effect != Effect::TipSubstrateContact {
        let nodes: Vec<String> = surface.p.iter().map(|v| format!("{v}")).collect();
        let screened = if surface.p.len() == 2 {
            " (screened: linear in the parameter)"
        } else {
            ""
        };
        let note = format!(
            "fitted on mu nodes {:?} x parameter nodes {} at G_ref{screened}",
            surface.mu,
            nodes.join(", ")
        );
        c.note = if c.note.is_empty() {
            note
        } else {
            format!("{}; {note}", c.note)
        };
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    // Nodes 0.3 / 0.5 / 0.7 refined at 0.4025, 0.41, 0.52: 0.41 and 0.52
    // are within 0.05 of kept nodes and are dropped.
    #[test]
    fn candidate_mu_nodes_are_spaced() {
        let s = Settings::default();
        let mu = [0.3, 0.4025, 0.41, 0.5, 0.52, 0.7];
        assert_eq!(candidate_mu_indices(&s, &mu), vec![0, 1, 3, 5]);
    }

    // Screening uses the largest node; completion all of them; the switch
    // has the one value.
    #[test]
    fn candidates_screen_on_their_largest_node() {
        let s = Settings::default();
        assert_eq!(s.candidate_values(Effect::Adhesion, true), vec![1.5]);
        assert_eq!(s.candidate_values(Effect::Adhesion, false), vec![0.75, 1.5]);
        assert_eq!(
            s.candidate_values(Effect::InterfacialShearStrength, true),
            vec![0.008]
        );
        assert_eq!(
            s.candidate_values(Effect::TipSubstrateContact, true),
            vec![1.0]
        );
    }
}
