//! Shapley attribution of the held-out closure over the selected effects
//! (`docs/methods/gap.md` §5, "Attribution").
//!
//! Tour:
//! * A cooperative game on `k` players (the effects the diagnosis accepted into its
//!   model): `v(S)` is the held-out gain of the effect subset `S` — the weighted G2
//!   cost the subset removes from each unit when fitted on the other units, summed over
//!   units ([`HeldOutGame::value`]), with `v(∅) = 0`.
//! * Each effect's Shapley value `φ_i = Σ_{S ∌ i} |S|! (k − |S| − 1)! / k! ·
//!   (v(S ∪ {i}) − v(S))` — its marginal gain averaged over every order in which the
//!   effects could be added. Efficiency: `Σ_i φ_i = v(all) − v(∅)`, so the shares
//!   `φ_i / v(all)` divide the held-out closure among the effects; for effects whose
//!   signatures are orthogonal in the twin's metric (an additive `v`) each `φ_i` is
//!   that effect's own gain, and confounded effects split what they explain together.
//! * [`shapley`]: exact over all `2^k` subsets for `k ≤` [`EXACT_MAX`]; beyond, the mean
//!   over sampled permutations, each with its reverse (antithetic pairs), every `v(S)`
//!   computed once (memoised by subset bit mask).
//!
//! `v(S)` comes from one set of normal equations over the union of the players'
//! columns: each subset is a sub-block, so a subset costs a few small Cholesky solves,
//! not a pass over the frames.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use super::wls::{Normal, solve_sym};
use crate::synth::rng::Rng;

/// Most players attributed exactly (all `2^k` subsets); more are sampled.
pub const EXACT_MAX: usize = 6;
/// Permutations (antithetic pairs count two) of the sampled attribution.
pub const SAMPLED_PERMUTATIONS: usize = 256;

/// Shapley values of `v` over `k` players (`v` takes the subset as a bit mask, bit `i`
/// set when player `i` is in it; `v(0)` is the empty coalition's value). Exact for
/// `k ≤ EXACT_MAX`, else the mean over `SAMPLED_PERMUTATIONS` permutations drawn with
/// `seed`. Returns the values and whether they are exact.
pub fn shapley(k: usize, v: &mut dyn FnMut(u64) -> f64, seed: u64) -> (Vec<f64>, bool) {
    assert!(k < 64, "at most 63 players");
    let mut memo: HashMap<u64, f64> = HashMap::new();
    let mut val = |m: u64| *memo.entry(m).or_insert_with(|| v(m));
    if k <= EXACT_MAX {
        // w(s) = s! (k − s − 1)! / k!
        let fact = |n: usize| (1..=n).map(|x| x as f64).product::<f64>();
        let w: Vec<f64> = (0..k)
            .map(|s| fact(s) * fact(k - s - 1) / fact(k))
            .collect();
        let mut phi = vec![0.0; k];
        for m in 0..(1u64 << k) {
            let s = m.count_ones() as usize;
            for (i, p) in phi.iter_mut().enumerate() {
                if m & (1 << i) == 0 {
                    *p += w[s] * (val(m | 1 << i) - val(m));
                }
            }
        }
        return (phi, true);
    }
    let mut rng = Rng::new(seed);
    let mut phi = vec![0.0; k];
    let mut order: Vec<usize> = (0..k).collect();
    let pairs = SAMPLED_PERMUTATIONS / 2;
    for _ in 0..pairs {
        // Fisher–Yates.
        for i in (1..k).rev() {
            let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
            order.swap(i, j);
        }
        for pass in 0..2 {
            let mut m = 0u64;
            let mut prev = val(0);
            for step in 0..k {
                let i = if pass == 0 {
                    order[step]
                } else {
                    order[k - 1 - step]
                };
                m |= 1 << i;
                let now = val(m);
                phi[i] += now - prev;
                prev = now;
            }
        }
    }
    let n = (2 * pairs) as f64;
    (phi.into_iter().map(|p| p / n).collect(), false)
}

/// The held-out-gain game of a set of effects: the normal equations of the union of
/// their columns per held-out unit, the prior, and each player's columns.
pub(super) struct HeldOutGame {
    a: Vec<DMatrix<f64>>,
    b: Vec<DVector<f64>>,
    prior: DVector<f64>,
    /// Column indices (into the union) of each player.
    groups: Vec<Vec<usize>>,
}

impl HeldOutGame {
    /// From the union's normal equations (`nm`, its columns in player order) and the
    /// number of columns of each player.
    pub(super) fn new(nm: &Normal, sizes: &[usize]) -> Self {
        let mut groups = Vec::with_capacity(sizes.len());
        let mut at = 0;
        for &s in sizes {
            groups.push((at..at + s).collect());
            at += s;
        }
        assert_eq!(at, nm.prior.len(), "player sizes add up to the columns");
        HeldOutGame {
            a: nm.a.clone(),
            b: nm.b.clone(),
            prior: nm.prior.clone(),
            groups,
        }
    }

    /// Players.
    pub(super) fn players(&self) -> usize {
        self.groups.len()
    }

    /// `v(S)`: `Σ_u (2 θ̂₋ᵤᵀ b_u − θ̂₋ᵤᵀ A_u θ̂₋ᵤ)` on the columns of the players in
    /// `mask`, `θ̂₋ᵤ = (P + Σ_{u' ≠ u} A_u')⁻¹ Σ_{u' ≠ u} b_u'` (the held-out gain of
    /// `wls::stats` for that subset).
    pub(super) fn value(&self, mask: u64) -> f64 {
        let idx: Vec<usize> = self
            .groups
            .iter()
            .enumerate()
            .filter(|(i, _)| mask & (1 << i) != 0)
            .flat_map(|(_, g)| g.iter().copied())
            .collect();
        let p = idx.len();
        if p == 0 {
            return 0.0;
        }
        let sub_a = |a: &DMatrix<f64>| DMatrix::from_fn(p, p, |i, j| a[(idx[i], idx[j])]);
        let sub_b = |b: &DVector<f64>| DVector::from_fn(p, |i, _| b[idx[i]]);
        let au: Vec<DMatrix<f64>> = self.a.iter().map(sub_a).collect();
        let bu: Vec<DVector<f64>> = self.b.iter().map(sub_b).collect();
        let prior = DMatrix::from_diagonal(&sub_b(&self.prior));
        let a_all = au.iter().fold(prior, |acc, a| acc + a);
        let b_all = bu.iter().fold(DVector::zeros(p), |acc, b| acc + b);
        (0..au.len())
            .map(|u| {
                let th = solve_sym(&(&a_all - &au[u]), &(&b_all - &bu[u]));
                2.0 * th.dot(&bu[u]) - th.dot(&(&au[u] * &th))
            })
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On an additive game each player's Shapley value is its own contribution, and
    /// the values add up to `v(all) − v(∅)`, exactly and sampled.
    #[test]
    fn additive_game_gives_each_player_its_contribution() {
        for k in [1usize, 3, 6, 9] {
            let c: Vec<f64> = (0..k).map(|i| 1.5 * i as f64 - 2.0).collect();
            let base = 0.7;
            let mut v = |m: u64| {
                base + (0..k)
                    .filter(|i| m & (1 << i) != 0)
                    .map(|i| c[i])
                    .sum::<f64>()
            };
            let (phi, exact) = shapley(k, &mut v, 3);
            assert_eq!(exact, k <= EXACT_MAX);
            for i in 0..k {
                assert!((phi[i] - c[i]).abs() < 1e-12, "k {k} player {i}: {phi:?}");
            }
            let total: f64 = phi.iter().sum();
            assert!((total - c.iter().sum::<f64>()).abs() < 1e-12);
        }
    }

    /// A game with an interaction: two players that explain the same thing split it
    /// equally (symmetry), a dummy gets nothing, and efficiency holds — the exact
    /// values on 3 players, the sampled ones on 8 within sampling error.
    #[test]
    fn redundant_players_split_and_dummies_get_nothing() {
        // Players 0 and 1 are substitutes worth 10 together or alone, player 2 adds 4,
        // the rest are dummies.
        let game = |m: u64| {
            let sub = if m & 0b11 != 0 { 10.0 } else { 0.0 };
            let own = if m & 0b100 != 0 { 4.0 } else { 0.0 };
            sub + own
        };
        let (phi, exact) = shapley(3, &mut { game }, 1);
        assert!(exact);
        assert!((phi[0] - 5.0).abs() < 1e-12 && (phi[1] - 5.0).abs() < 1e-12);
        assert!((phi[2] - 4.0).abs() < 1e-12);
        let (phi, exact) = shapley(8, &mut { game }, 1);
        assert!(!exact);
        let total: f64 = phi.iter().sum();
        assert!((total - 14.0).abs() < 1e-9, "efficiency {total}");
        // Each antithetic pair gives the full 10 to player 0 in one order and to
        // player 1 in the reverse: the sampled shares are exactly 5 each.
        assert!(
            (phi[0] - 5.0).abs() < 1e-9 && (phi[1] - 5.0).abs() < 1e-9,
            "{phi:?}"
        );
        assert!((phi[2] - 4.0).abs() < 1e-9);
        assert!(phi[3..].iter().all(|p| p.abs() < 1e-12), "{phi:?}");
    }

    /// The held-out game on two orthogonal one-column players is additive: `v` of the
    /// pair is the sum of the singles, and the Shapley values are the singles'.
    #[test]
    fn held_out_game_of_orthogonal_players_is_additive() {
        let nu = 4;
        let a: Vec<DMatrix<f64>> = (0..nu)
            .map(|u| DMatrix::from_diagonal(&DVector::from_vec(vec![2.0 + u as f64, 1.0])))
            .collect();
        let b: Vec<DVector<f64>> = (0..nu)
            .map(|u| DVector::from_vec(vec![3.0 + 0.5 * u as f64, -1.0 + 0.2 * u as f64]))
            .collect();
        let nm = Normal {
            c: vec![0.0; nu],
            bt: vec![],
            ct: vec![],
            prior: DVector::from_vec(vec![0.1, 0.2]),
            a,
            b,
        };
        let g = HeldOutGame::new(&nm, &[1, 1]);
        assert_eq!(g.players(), 2);
        let (v1, v2, v12) = (g.value(1), g.value(2), g.value(3));
        assert!((v12 - v1 - v2).abs() < 1e-12 * v12.abs().max(1.0));
        let (phi, _) = shapley(2, &mut |m| g.value(m), 0);
        assert!((phi[0] - v1).abs() < 1e-12 && (phi[1] - v2).abs() < 1e-12);
        // A one-column game by hand: θ₋ᵤ = Σ_{u'≠u} b / (P + Σ_{u'≠u} a).
        let by_hand: f64 = (0..nu)
            .map(|u| {
                let (sa, sb): (f64, f64) = (0..nu)
                    .filter(|&x| x != u)
                    .map(|x| (2.0 + x as f64, 3.0 + 0.5 * x as f64))
                    .fold((0.1, 0.0), |s, x| (s.0 + x.0, s.1 + x.1));
                let th = sb / sa;
                2.0 * th * (3.0 + 0.5 * u as f64) - th * th * (2.0 + u as f64)
            })
            .sum();
        assert!((v1 - by_hand).abs() < 1e-12, "{v1} vs {by_hand}");
    }
}
