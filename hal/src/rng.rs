//! The workspace's one PRNG: xoshiro256** (Blackman and Vigna), its state filled from a
//! SplitMix64 stream of the seed. Value-stable: the same seed gives the same numbers on every
//! machine and in every version (the golden test below pins them), so a run, a simulated
//! person, a learner or an IK restart is reproduced from its seed bit for bit.

/// xoshiro256** seeded by SplitMix64.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut st = seed;
        Rng {
            s: [
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
            ],
        }
    }

    /// An independent stream derived from this one's state and a label (e.g. an agent id).
    pub fn fork(&self, label: &str) -> Rng {
        let h = label
            .bytes()
            .fold(self.s[0] ^ 0xcbf2_9ce4_8422_2325, |h, b| {
                (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
            });
        Rng::new(h)
    }

    pub fn next_u64(&mut self) -> u64 {
        let r = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        r
    }

    /// Uniform in [0, 1), 53 random bits.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range_f64(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    /// Uniform in 0..n (n > 0) without modulo bias: a draw from the largest multiple of n
    /// below 2^64, modulo n (a redraw, rarely, when it falls above). The rule that
    /// scripts/lab-ga-oracle.py reproduces in Python, so a seed means the same draws there.
    pub fn below(&mut self, n: usize) -> usize {
        let n = n.max(1) as u64;
        let zone = u64::MAX - (u64::MAX % n);
        loop {
            let v = self.next_u64();
            if v < zone {
                return (v % n) as usize;
            }
        }
    }

    pub fn chance(&mut self, p: f64) -> bool {
        self.f64() < p
    }

    /// Standard normal (Box-Muller, one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.f64().max(1e-300);
        let u2 = self.f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// An index drawn with probability proportional to `weights` (all >= 0); uniform when
    /// they do not sum to a positive number.
    pub fn weighted(&mut self, weights: &[f64]) -> usize {
        let total: f64 = weights.iter().sum();
        if !(total.is_finite() && total > 0.0) {
            return self.below(weights.len().max(1));
        }
        let mut x = self.f64() * total;
        for (i, w) in weights.iter().enumerate() {
            if x < *w {
                return i;
            }
            x -= w;
        }
        // Rounding: the last index with a positive weight.
        weights.iter().rposition(|w| *w > 0.0).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_value_stable() {
        // Pinned: a change here changes every seeded run of the workspace.
        let mut r = Rng::new(1);
        let first: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(
            first,
            [
                12_966_619_160_104_079_557,
                9_600_361_134_598_540_522,
                10_590_380_919_521_690_900
            ]
        );
        let mut r = Rng::new(42);
        let below: Vec<usize> = (0..8).map(|_| r.below(10)).collect();
        assert_eq!(below, [2, 2, 9, 3, 6, 4, 4, 7]);
        assert_eq!(
            Rng::new(7).fork("robot1").next_u64(),
            Rng::new(7).fork("robot1").next_u64()
        );
        assert_ne!(
            Rng::new(7).fork("robot1").next_u64(),
            Rng::new(7).fork("robot2").next_u64()
        );
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut r = Rng::new(3);
        let mut seen = [0usize; 5];
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..20_000 {
            seen[r.below(5)] += 1;
            let u = r.f64();
            assert!((0.0..1.0).contains(&u));
            let x = r.range_f64(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&x));
            let z = r.normal();
            sum += z;
            sq += z * z;
        }
        assert!(seen.iter().all(|&c| c > 3600), "{seen:?}");
        let (mean, var) = (sum / 20_000.0, sq / 20_000.0);
        assert!(
            mean.abs() < 0.05 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
        let mut hits = [0usize; 3];
        for _ in 0..4000 {
            hits[r.weighted(&[2.0, 0.0, 1.0])] += 1;
        }
        assert_eq!(hits[1], 0);
        assert!(hits[0] > hits[2]);
    }
}
