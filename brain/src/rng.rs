//! The evaluation's random generator, and draws that can be skipped.
//!
//! A robot step draws its K CA steps' input spikes from one stream: one
//! 64-bit draw for each pair of inputs at each CA step. A pair whose inputs
//! both have probability 0 or 1 (a sensor that sees nothing, or one that is
//! saturated) needs no draw to know its spikes, but its draws must still be
//! taken, or every later draw of the stream moves. [`Pcg64Fast`] is the
//! generator rand_pcg calls `Pcg64Mcg` (O'Neill's `pcg64_fast`: a 128-bit
//! multiplicative congruential generator with the XSL RR output), bit for
//! bit and seeded the same way, whose state can also jump over `n` draws in
//! one multiplication (by the multiplier to the power `n`), so skipped
//! draws cost nothing and the stream stays the same.

use rand::{RngCore, SeedableRng};

/// pcg64_fast's multiplier (the same constant as rand_pcg's).
const MULTIPLIER: u128 = 0x2360_ED05_1FC6_5DA4_4385_DF64_9FCC_F645;

/// How many powers of the multiplier are kept: `POWERS[n]` is `MULTIPLIER^n`.
const POWER_TABLE: usize = 65;

const POWERS: [u128; POWER_TABLE] = {
    let mut t = [1u128; POWER_TABLE];
    let mut i = 1;
    while i < POWER_TABLE {
        t[i] = t[i - 1].wrapping_mul(MULTIPLIER);
        i += 1;
    }
    t
};

/// rand_pcg's `Pcg64Mcg`, bit for bit, with jumps (see the module's text).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Pcg64Fast {
    state: u128,
}

impl Pcg64Fast {
    /// Moves the state over `n` draws without making them.
    #[inline]
    pub fn discard(&mut self, mut n: u64) {
        let top = (POWER_TABLE - 1) as u64;
        while n > top {
            self.state = self.state.wrapping_mul(POWERS[POWER_TABLE - 1]);
            n -= top;
        }
        self.state = self.state.wrapping_mul(POWERS[n as usize]);
    }
}

/// Turns a 128-bit state into a 64-bit draw (XSL RR).
#[inline(always)]
fn output(state: u128) -> u64 {
    let rot = (state >> 122) as u32;
    (((state >> 64) as u64) ^ (state as u64)).rotate_right(rot)
}

impl SeedableRng for Pcg64Fast {
    type Seed = [u8; 16];

    /// As `Pcg64Mcg::from_seed`: the seed read as a little-endian `u128`,
    /// its low bit set. `seed_from_u64` is the trait's own, as for
    /// `Pcg64Mcg`, so the two agree on it too.
    fn from_seed(seed: Self::Seed) -> Self {
        Self {
            state: u128::from_le_bytes(seed) | 1,
        }
    }
}

impl RngCore for Pcg64Fast {
    #[inline]
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }

    #[inline]
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(MULTIPLIER);
        output(self.state)
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        rand::rand_core::impls::fill_bytes_via_next(self, dest)
    }
}

/// A generator a robot step can take its input spikes from: a draw after
/// skipping some, planned once ([`SpikeSource::jump`]) and made many times,
/// and skipping some at the end. The defaults make every skipped draw and
/// throw it away, which any generator can; [`Pcg64Fast`] multiplies its
/// state by a power of its multiplier instead, with the same result.
pub trait SpikeSource: RngCore {
    /// A plan to skip some draws and make the next one.
    type Jump: Copy;

    /// The plan to skip `skip` draws and make the next.
    fn jump(skip: u64) -> Self::Jump;

    /// The draw `jump` plans (as `skip + 1` calls of `next_u64` would give).
    fn draw_after(&mut self, jump: Self::Jump) -> u64;

    /// The draw `jump` plans, leaving the generator where it is: several
    /// peeks from one state do not wait on each other.
    fn peek(&self, jump: Self::Jump) -> u64;

    /// Skips `n` draws.
    fn skip(&mut self, n: u64);
}

impl SpikeSource for Pcg64Fast {
    type Jump = u128;

    #[inline]
    fn jump(skip: u64) -> u128 {
        let mut j = Pcg64Fast { state: 1 };
        j.discard(skip + 1);
        j.state
    }

    #[inline]
    fn draw_after(&mut self, jump: u128) -> u64 {
        self.state = self.state.wrapping_mul(jump);
        output(self.state)
    }

    #[inline]
    fn peek(&self, jump: u128) -> u64 {
        output(self.state.wrapping_mul(jump))
    }

    #[inline]
    fn skip(&mut self, n: u64) {
        self.discard(n)
    }
}

/// Any generator, drawing every draw a jump skips.
impl SpikeSource for rand_pcg::Pcg64Mcg {
    type Jump = u64;

    fn jump(skip: u64) -> u64 {
        skip
    }

    fn draw_after(&mut self, skip: u64) -> u64 {
        self.skip(skip);
        self.next_u64()
    }

    fn peek(&self, skip: u64) -> u64 {
        self.clone().draw_after(skip)
    }

    fn skip(&mut self, n: u64) {
        for _ in 0..n {
            self.next_u64();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn it_is_rand_pcgs_pcg64mcg_draw_for_draw() {
        for seed in [0, 1, 2001, u64::MAX, 0x9e37_79b9_7f4a_7c15] {
            let (mut a, mut b) = (Pcg64Fast::seed_from_u64(seed), Pcg64Mcg::seed_from_u64(seed));
            for _ in 0..1000 {
                assert_eq!(a.next_u64(), b.next_u64());
                assert_eq!(a.next_u32(), b.next_u32());
                assert_eq!(a.random_range(0..1000u32), b.random_range(0..1000u32));
                assert_eq!(a.random::<f64>().to_bits(), b.random::<f64>().to_bits());
            }
            let (mut x, mut y) = ([0u8; 13], [0u8; 13]);
            a.fill_bytes(&mut x);
            b.fill_bytes(&mut y);
            assert_eq!(x, y);
        }
    }

    #[test]
    fn a_jump_over_n_draws_lands_where_n_draws_do() {
        let mut r = Pcg64Mcg::seed_from_u64(7);
        for n in [0u64, 1, 2, 3, 31, 63, 64, 65, 127, 128, 129, 1000] {
            let mut jumped = Pcg64Fast::seed_from_u64(n);
            let mut drawn = jumped.clone();
            jumped.discard(n);
            for _ in 0..n {
                drawn.next_u64();
            }
            assert_eq!(jumped, drawn, "discard({n})");
            let skip = r.random_range(0..200u64);
            let (mut fast, mut slow) = (jumped.clone(), Pcg64Mcg::seed_from_u64(n));
            slow.skip(n);
            assert_eq!(
                fast.draw_after(Pcg64Fast::jump(skip)),
                slow.draw_after(Pcg64Mcg::jump(skip)),
                "a jump over {skip}"
            );
            fast.skip(skip);
            slow.skip(skip);
            assert_eq!(fast.next_u64(), slow.next_u64());
            // A peek is the same draw, and the generator stays put.
            let before = fast.clone();
            let peeked = (fast.peek(Pcg64Fast::jump(skip)), slow.peek(Pcg64Mcg::jump(skip)));
            assert_eq!(fast, before, "a peek moved the generator");
            assert_eq!(peeked.0, peeked.1, "a peek over {skip}");
            assert_eq!(peeked.0, fast.draw_after(Pcg64Fast::jump(skip)));
        }
    }
}
