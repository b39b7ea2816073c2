//! The best path through a waterfall, decided a fixed number of pings late: a Viterbi over the
//! range bins of one side, with steps of a few samples a ping, an optional jump anywhere and an
//! optional "nothing there" state, so a seabed or a rope is followed as a track, not per ping.
//!
//! Plain arithmetic on the scores it is given: no clock or IO. Memory is bounded by the lag: one
//! row of back-pointers per ping of lag.

/// The costs of leaving and entering the "nothing there" state, in the emissions' units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbsentCosts {
    /// Paid once when a track starts.
    pub birth_cost: f64,
    /// Paid once when a track ends.
    pub death_cost: f64,
}

/// How a track may move from one ping to the next, and how late it is decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagTrackConfig {
    /// Pings between a ping's arrival and its decision (the look-ahead the decision uses).
    pub lag_pings: usize,
    /// Largest step in range from one ping to the next, samples.
    pub max_step: usize,
    /// Cost per sample of step.
    pub step_cost: f64,
    /// Cost of re-appearing anywhere (a track lost and found again); `None`: never.
    pub jump_cost: Option<f64>,
    /// The "nothing there" state and its costs; `None`: there always is a track.
    pub absent: Option<AbsentCosts>,
}

/// One ping's decided state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LagDecision {
    /// The ping it belongs to, counted from 0 since the last reset.
    pub ping: u64,
    /// The range bin, or `None` for "nothing there".
    pub state: Option<usize>,
}

/// Scores far below anything real (an emission for a bin that may not hold the track).
pub const FORBIDDEN: f64 = -1.0e6;
/// Floor of the normalised scores, so a bin forbidden for a long time cannot overflow.
const SCORE_FLOOR: f64 = -1.0e12;

/// The streaming fixed-lag Viterbi.
#[derive(Debug, Clone)]
pub struct FixedLagTrack {
    cfg: LagTrackConfig,
    bins: usize,
    score: Vec<f64>,
    absent_score: f64,
    next: Vec<f64>,
    /// Each bin's best predecessor this ping, as a number (copied into the ring when there is a
    /// lag; `bins` for absent).
    arg: Vec<f64>,
    /// `bin_number[j] == j as f64`: the bin numbers the predecessor passes select from.
    bin_number: Vec<f64>,
    /// `step_cost * d` for a step of `d = 1..=max_step` samples.
    step_costs: Vec<f64>,
    /// The first highest bin of `score` and its score (`None` when there is none), kept as the
    /// scores are normalised so neither the next ping nor [`Self::current`] scans them again.
    best: (Option<usize>, f64),
    /// Ring of `lag_pings` rows of `bins + 1` back-pointers (the last entry is the absent state's;
    /// a pointer equal to `bins` means "came from absent").
    back: Vec<u32>,
    /// Ring index of the next row written.
    head: usize,
    pushed: u64,
}

impl FixedLagTrack {
    /// A track over `bins` range bins.
    pub fn new(cfg: LagTrackConfig, bins: usize) -> Self {
        FixedLagTrack {
            cfg,
            bins,
            score: vec![0.0; bins],
            absent_score: 0.0,
            next: vec![0.0; bins],
            arg: Vec::with_capacity(bins),
            bin_number: (0..bins).map(|j| j as f64).collect(),
            step_costs: (1..=cfg.max_step)
                .map(|d| cfg.step_cost * d as f64)
                .collect(),
            best: (None, f64::NEG_INFINITY),
            back: vec![0; cfg.lag_pings * (bins + 1)],
            head: 0,
            pushed: 0,
        }
    }

    /// Range bins tracked.
    pub fn bins(&self) -> usize {
        self.bins
    }

    /// Pings pushed since the last reset.
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Forget everything (a new recording, or a ping of another length).
    pub fn reset(&mut self) {
        self.pushed = 0;
        self.head = 0;
        self.absent_score = 0.0;
    }

    /// The best state now, from the pings so far only (no look-ahead): what a gate on this very
    /// ping can use.
    pub fn current(&self) -> Option<usize> {
        if self.pushed == 0 {
            return None;
        }
        let (j, s) = self.best;
        match self.cfg.absent {
            Some(_) if self.absent_score >= s => None,
            _ => j,
        }
    }

    /// Add one ping's emission scores (one per bin; higher is likelier) and get the decision for
    /// the ping `lag_pings` before it, once there is one. `emission.len()` must equal `bins`.
    pub fn push(&mut self, emission: &[f64]) -> Option<LagDecision> {
        debug_assert_eq!(emission.len(), self.bins);
        let n = self.bins.min(emission.len());
        let row = self.head * (self.bins + 1);
        if self.pushed == 0 {
            self.start(&emission[..n], row);
        } else {
            self.advance(&emission[..n], row);
        }
        self.normalise();
        self.pushed += 1;
        if self.cfg.lag_pings > 0 {
            self.head = (self.head + 1) % self.cfg.lag_pings;
        }
        let lag = self.cfg.lag_pings as u64;
        if self.pushed <= lag {
            return None;
        }
        let mut state = self.best_state();
        for k in 0..self.cfg.lag_pings {
            state = self.step_back(k, state);
        }
        Some(LagDecision {
            ping: self.pushed - 1 - lag,
            state: (state < self.bins).then_some(state),
        })
    }

    /// The first ping: every track is born on it (back-pointers to absent in ring row `row`).
    fn start(&mut self, emission: &[f64], row: usize) {
        let absent = self.bins as u32;
        let birth = self.cfg.absent.map_or(0.0, |a| a.birth_cost);
        for (s, e) in self.score.iter_mut().zip(emission) {
            *s = e - birth;
        }
        self.absent_score = 0.0;
        if self.cfg.lag_pings > 0 {
            self.back[row..row + emission.len()].fill(absent);
            self.back[row + self.bins] = absent;
        }
    }

    /// One Viterbi step: every bin's best predecessor (a step, a jump from the best bin, or a
    /// birth from absent, in that order of preference on ties) plus its emission, the back-pointers
    /// into ring row `row`; then the absent state's (staying, or the best bin's death).
    ///
    /// The candidates are tried one kind at a time over all bins (a pass per step size and
    /// direction), each bin seeing them in the same order as a bin-by-bin loop would: the same
    /// result, in loops without branches that the compiler vectorises.
    fn advance(&mut self, emission: &[f64], row: usize) {
        let n = emission.len();
        let absent = self.bins as u32;
        let (g, gs) = self.best;
        let (best, arg) = (&mut self.next[..n], &mut self.arg);
        best.copy_from_slice(&self.score[..n]);
        let (score, bin) = (&self.score[..n], &self.bin_number[..n]);
        arg.clear();
        arg.extend_from_slice(bin);
        for (d, &cost) in (1..).zip(&self.step_costs) {
            if d >= n {
                break;
            }
            // From d bins below, then from d bins above.
            relax(
                &mut best[d..],
                &mut arg[d..],
                &score[..n - d],
                &bin[..n - d],
                cost,
            );
            relax(
                &mut best[..n - d],
                &mut arg[..n - d],
                &score[d..],
                &bin[d..],
                cost,
            );
        }
        if let (Some(p), Some(g)) = (self.cfg.jump_cost, g) {
            relax_to(best, arg, gs - p, g as f64);
        }
        if let Some(a) = self.cfg.absent {
            relax_to(
                best,
                arg,
                self.absent_score - a.birth_cost,
                f64::from(absent),
            );
        }
        for (b, e) in best.iter_mut().zip(emission) {
            *b += e;
        }
        let mut absent_from = absent;
        if let Some(a) = self.cfg.absent {
            if let Some(g) = g.filter(|_| gs - a.death_cost > self.absent_score) {
                self.absent_score = gs - a.death_cost;
                absent_from = g as u32;
            }
        }
        if self.cfg.lag_pings > 0 {
            for (b, &a) in self.back[row..row + n].iter_mut().zip(arg.iter()) {
                *b = a as u32;
            }
            self.back[row + self.bins] = absent_from;
        }
        std::mem::swap(&mut self.score, &mut self.next);
    }

    /// Keep the scores near zero (the best at 0, none below [`SCORE_FLOOR`]), noting the best bin.
    fn normalise(&mut self) {
        let top = max_of(&self.score, self.absent_score);
        for s in &mut self.score {
            *s = (*s - top).max(SCORE_FLOOR);
        }
        self.best = first_max(&self.score);
        self.absent_score = (self.absent_score - top).max(SCORE_FLOOR);
    }

    /// The best state at the last ping, `bins` for absent.
    fn best_state(&self) -> usize {
        let (j, s) = self.best;
        match (self.cfg.absent, j) {
            (Some(_), _) if self.absent_score >= s => self.bins,
            (_, Some(j)) => j,
            _ => self.bins,
        }
    }

    /// Follow the back-pointer of the row `k` pings before the newest (0 = the newest).
    fn step_back(&self, k: usize, state: usize) -> usize {
        let lag = self.cfg.lag_pings;
        let ring = (self.head + lag - 1 - k) % lag;
        self.back[ring * (self.bins + 1) + state.min(self.bins)] as usize
    }

    /// Decide the pings still waiting (the end of a recording), oldest first.
    pub fn flush(&mut self) -> Vec<LagDecision> {
        if self.pushed == 0 {
            return Vec::new();
        }
        let waiting = (self.cfg.lag_pings as u64).min(self.pushed) as usize;
        let mut out = Vec::with_capacity(waiting);
        let mut state = self.best_state();
        for k in 0..waiting {
            out.push(LagDecision {
                ping: self.pushed - 1 - k as u64,
                state: (state < self.bins).then_some(state),
            });
            if k + 1 < waiting {
                state = self.step_back(k, state);
            }
        }
        out.reverse();
        self.reset();
        out
    }
}

/// A step candidate for every bin `i`: `from[i] - cost`, from the bin numbered `from_bin[i]`,
/// taken where it beats `best[i]` (strictly: an earlier candidate wins a tie).
fn relax(best: &mut [f64], arg: &mut [f64], from: &[f64], from_bin: &[f64], cost: f64) {
    let lanes = best
        .iter_mut()
        .zip(arg.iter_mut())
        .zip(from.iter().zip(from_bin));
    for ((b, a), (&s, &k)) in lanes {
        take_if_better(b, a, s - cost, k);
    }
}

/// The same candidate `value` from bin `from` for every bin (a jump, a birth), where it beats.
fn relax_to(best: &mut [f64], arg: &mut [f64], value: f64, from: f64) {
    for (b, a) in best.iter_mut().zip(arg.iter_mut()) {
        take_if_better(b, a, value, from);
    }
}

/// `(best, arg) = (value, from)` where `value > best`, without a branch, so the passes
/// vectorise (a branch per bin is mispredicted about as often as it is taken). Bin numbers are
/// whole `f64`s below 2^53, so `arg + (from - arg) * 1` is exactly `from`; `best` keeps its value
/// where `value` is not greater, NaN included (the select is the processor's max).
#[inline(always)]
fn take_if_better(best: &mut f64, arg: &mut f64, value: f64, from: f64) {
    let better = value > *best;
    *arg += (from - *arg) * f64::from(u8::from(better));
    *best = if better { value } else { *best };
}

/// The largest of `init` and `values`, NaNs ignored (as `f64::max`). Four running maxima, so
/// the loop vectorises: a maximum is the same in any order.
fn max_of(values: &[f64], init: f64) -> f64 {
    let mut lanes = [init; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder().iter().fold(init, |m, &v| m.max(v));
    for chunk in chunks {
        for (m, &v) in lanes.iter_mut().zip(chunk) {
            *m = m.max(v);
        }
    }
    lanes.iter().fold(rest, |m, &v| m.max(v))
}

/// The first bin of the highest score and that score, `(None, -inf)` when there are no bins.
/// The scores are normalised (no NaN), so the first bin equal to the maximum is the one a scan
/// for a strictly greater score ends on.
fn first_max(score: &[f64]) -> (Option<usize>, f64) {
    let top = max_of(score, f64::NEG_INFINITY);
    match score.iter().position(|&s| s == top) {
        Some(j) => (Some(j), score[j]),
        None => (None, f64::NEG_INFINITY),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(lag: usize, absent: bool) -> LagTrackConfig {
        LagTrackConfig {
            lag_pings: lag,
            max_step: 2,
            step_cost: 0.1,
            jump_cost: None,
            absent: absent.then_some(AbsentCosts {
                birth_cost: 3.0,
                death_cost: 1.0,
            }),
        }
    }

    /// Emissions with a bright bin `at[t]` (or none) over `bins` bins of zero.
    fn run(c: LagTrackConfig, bins: usize, at: &[Option<usize>], bias: f64) -> Vec<LagDecision> {
        let mut t = FixedLagTrack::new(c, bins);
        let mut out = Vec::new();
        for a in at {
            let mut e = vec![-bias; bins];
            if let Some(j) = a {
                e[*j] = 2.0;
            }
            out.extend(t.push(&e));
        }
        out.extend(t.flush());
        out
    }

    #[test]
    fn every_ping_is_decided_once_in_order_whatever_the_lag() {
        for lag in [0usize, 1, 5, 30] {
            let at: Vec<Option<usize>> = (0..12).map(|i| Some(10 + i / 3)).collect();
            let d = run(cfg(lag, false), 40, &at, 0.0);
            assert_eq!(
                d.iter().map(|d| d.ping).collect::<Vec<_>>(),
                (0..12).collect::<Vec<_>>(),
                "lag {lag}"
            );
            assert!(d.iter().all(|d| d.state == Some(10 + d.ping as usize / 3)));
        }
    }

    #[test]
    fn a_gap_in_a_track_is_bridged_and_a_lone_spike_is_not_a_track() {
        // A track at bin 20 with two missing pings, and elsewhere one bright bin once.
        let mut at: Vec<Option<usize>> = vec![Some(20); 20];
        at[8] = None;
        at[9] = None;
        at.extend(vec![None; 10]);
        at[25] = Some(5);
        let d = run(cfg(6, true), 40, &at, 0.5);
        for x in &d[..20] {
            assert_eq!(x.state, Some(20), "{x:?}");
        }
        assert!(d[20..].iter().all(|x| x.state.is_none()), "{:?}", &d[20..]);
    }

    #[test]
    fn the_lagged_decision_uses_pings_after_it() {
        // Two equally bright bins on ping 0; only bin 30 goes on.
        let mut t = FixedLagTrack::new(cfg(3, false), 40);
        let mut e = vec![0.0; 40];
        e[10] = 2.0;
        e[30] = 2.0;
        assert_eq!(t.push(&e), None);
        let mut e = vec![0.0; 40];
        e[30] = 2.0;
        for _ in 0..2 {
            assert_eq!(t.push(&e), None);
        }
        assert_eq!(
            t.push(&e),
            Some(LagDecision {
                ping: 0,
                state: Some(30)
            })
        );
    }
}
