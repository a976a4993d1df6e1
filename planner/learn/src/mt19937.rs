//! The lab's own random numbers, bit for bit: the Mersenne Twister (MT19937, Matsumoto and
//! Nishimura 1998) as numpy's legacy `np.random` and CPython's `random` use it, with their
//! seeding and the way each turns 32-bit words into the draws the lab's GA makes.
//!
//! The lab's `hierarchicalGA.py` draws its genes, mutations and the crossover and mutation
//! coin flips from numpy (`np.random.seed(s)`), while DEAP's crossover point and roulette draw
//! from Python's `random` (`random.seed(s)`). [`LabRandom`] holds both, so that a run of
//! `seed_ga` under it is the run of the lab's unmodified program under the same seed
//! (planner/learn/tests/lab_ga.rs checks 60 seeds against the program's own output).

const N: usize = 624;
const M: usize = 397;

/// One MT19937 state.
#[derive(Clone)]
pub struct Mt19937 {
    mt: [u32; N],
    index: usize,
}

impl Mt19937 {
    /// `init_genrand`: numpy's legacy `np.random.seed(s)` for an integer `s < 2**32`.
    pub fn numpy(seed: u32) -> Mt19937 {
        let mut mt = [0u32; N];
        mt[0] = seed;
        for i in 1..N {
            mt[i] = 1_812_433_253u32
                .wrapping_mul(mt[i - 1] ^ (mt[i - 1] >> 30))
                .wrapping_add(i as u32);
        }
        Mt19937 { mt, index: N }
    }

    /// `init_by_array` over the 32-bit words of `seed`, low first: CPython's
    /// `random.seed(s)` for a non-negative integer.
    pub fn python(seed: u64) -> Mt19937 {
        let key: Vec<u32> = if seed >> 32 == 0 {
            vec![seed as u32]
        } else {
            vec![seed as u32, (seed >> 32) as u32]
        };
        let mut s = Mt19937::numpy(19_650_218);
        let mt = &mut s.mt;
        let (mut i, mut j) = (1usize, 0usize);
        for _ in 0..N.max(key.len()) {
            let prev = mt[i - 1] ^ (mt[i - 1] >> 30);
            mt[i] = (mt[i] ^ prev.wrapping_mul(1_664_525))
                .wrapping_add(key[j])
                .wrapping_add(j as u32);
            i += 1;
            j += 1;
            if i >= N {
                mt[0] = mt[N - 1];
                i = 1;
            }
            if j >= key.len() {
                j = 0;
            }
        }
        for _ in 0..N - 1 {
            let prev = mt[i - 1] ^ (mt[i - 1] >> 30);
            mt[i] = (mt[i] ^ prev.wrapping_mul(1_566_083_941)).wrapping_sub(i as u32);
            i += 1;
            if i >= N {
                mt[0] = mt[N - 1];
                i = 1;
            }
        }
        mt[0] = 0x8000_0000;
        s
    }

    fn twist(&mut self) {
        for k in 0..N {
            let y = (self.mt[k] & 0x8000_0000) | (self.mt[(k + 1) % N] & 0x7fff_ffff);
            let odd = if y & 1 == 1 { 0x9908_b0df } else { 0 };
            self.mt[k] = self.mt[(k + M) % N] ^ (y >> 1) ^ odd;
        }
        self.index = 0;
    }

    /// The next 32-bit word (`genrand_int32`).
    pub fn next_u32(&mut self) -> u32 {
        if self.index >= N {
            self.twist();
        }
        let mut y = self.mt[self.index];
        self.index += 1;
        y ^= y >> 11;
        y ^= (y << 7) & 0x9d2c_5680;
        y ^= (y << 15) & 0xefc6_0000;
        y ^ (y >> 18)
    }

    /// A double in [0, 1) from 53 bits of two words (`genrand_res53`; numpy's
    /// `random_sample` and Python's `random()` alike).
    pub fn unit(&mut self) -> f64 {
        let a = f64::from(self.next_u32() >> 5);
        let b = f64::from(self.next_u32() >> 6);
        (a * 67_108_864.0 + b) / 9_007_199_254_740_992.0
    }

    /// numpy's legacy `randint(n)` (n < 2**32): words masked to the smallest all-ones mask
    /// covering n - 1, redrawn while above it. `n` of 0 or 1 gives 0 and draws nothing.
    pub fn numpy_below(&mut self, n: usize) -> usize {
        let max = n.saturating_sub(1) as u32;
        if max == 0 {
            return 0;
        }
        let mask = u32::MAX >> max.leading_zeros();
        loop {
            let v = self.next_u32() & mask;
            if v <= max {
                return v as usize;
            }
        }
    }

    /// CPython's `randrange(n)` (`_randbelow_with_getrandbits`): the top `n.bit_length()`
    /// bits of a word, redrawn while at least n. For n <= 2**32.
    pub fn python_below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let k = usize::BITS - n.leading_zeros();
        loop {
            let r = (self.next_u32() >> (32 - k)) as usize;
            if r < n {
                return r;
            }
        }
    }
}

/// The two generators of the lab's program under one seed
/// ([`crate::chromosome::Draws`] from each as the program draws).
#[derive(Clone)]
pub struct LabRandom {
    /// `np.random.seed(seed)`: genes, mutations, the crossover and mutation coin flips.
    pub numpy: Mt19937,
    /// `random.seed(seed)`: DEAP's `cxOnePoint` and `selRoulette`.
    pub python: Mt19937,
}

impl LabRandom {
    pub fn new(seed: u32) -> LabRandom {
        LabRandom {
            numpy: Mt19937::numpy(seed),
            python: Mt19937::python(u64::from(seed)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_are_numpys_and_pythons() {
        // python3 -c "import numpy as np; np.random.seed(3);
        //   print([np.random.randint(7) for _ in range(6)], ..., np.random.random())"
        let mut np = Mt19937::numpy(3);
        let v: Vec<usize> = (0..6).map(|_| np.numpy_below(7)).collect();
        assert_eq!(v, [2, 0, 1, 3, 0, 0]);
        let v: Vec<usize> = (0..3).map(|_| np.numpy_below(100)).collect();
        assert_eq!(v, [0, 21, 19]);
        assert_eq!(np.unit(), 0.8962930889334381);
        let mut np = Mt19937::numpy(0);
        assert_eq!(np.numpy_below(1 << 31), 209652396);
        assert_eq!(np.numpy_below(1), 0);
        assert_eq!(np.numpy_below(5), 0);
        // random.seed(3); [random.randint(1, 2) for _ in range(6)], random.random()
        let mut py = Mt19937::python(3);
        let v: Vec<usize> = (0..6).map(|_| 1 + py.python_below(2)).collect();
        assert_eq!(v, [1, 1, 2, 2, 1, 1]);
        assert_eq!(py.unit(), 0.9088184001853248);
        let mut py = Mt19937::python(0);
        assert_eq!(py.unit(), 0.8444218515250481);
        assert_eq!(1 + py.python_below(2), 2);
        assert_eq!(Mt19937::python(40).unit(), 0.4586067093870614);
    }
}
