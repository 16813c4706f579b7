//! Fuzz target: the filter update. The input bytes choose a filter (Mahony, Madgwick, Robust or
//! the MahonyBank lanes), a configuration, the precision and a stream of samples; the stream goes
//! through the conformance checks of `crates/attitude/tests/support/conform.rs` (the same code
//! as the proptests of `tests/conformance.rs`): finite unit attitude and invariants after every
//! sample, invalid `dt` changes nothing, no allocation, batch = per sample, split-and-restore
//! and reset bit-exact, garbage `set_attitude`. Any failed check panics, which the fuzzer
//! reports as a crash.
//!
//! Every float is one tag byte and its payload: raw bits (any float, NaN payloads, subnormals),
//! a special value (±0, ±inf, NaN, MAX, MIN_POSITIVE, ε, 1e30, 1e-30, 1900 °/s…), or a small
//! value with a 16-bit mantissa, so that plausible samples (which make the filters initialize
//! and correct) are cheap to reach.
#![no_main]

use attitude::filter::ImuSample;
use attitude::{Real, Vec3};
use libfuzzer_sys::fuzz_target;

#[path = "../../crates/attitude/tests/support/alloc_count.rs"]
mod alloc_count;
#[path = "../../crates/attitude/tests/support/conform.rs"]
mod conform;

/// Reads the input bytes; past the end every read gives zero.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map_or((0, &[][..]), |(b, r)| (*b, r));
        self.0 = rest;
        b
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(core::array::from_fn(|_| self.u8()))
    }
    fn float<T: Real>(&mut self, scale: f64, raw: impl Fn(u64) -> T) -> T {
        const SPECIAL: [f64; 12] = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            1e30,
            -1e-30,
            33.161_255_787_892_26, // 1900 °/s in rad/s
            9.81,
        ];
        match self.u8() {
            0..=31 => raw(self.u64()),
            32..=63 => T::lit(SPECIAL[usize::from(self.u8()) % SPECIAL.len()]),
            _ => T::lit((f64::from(self.u16() as i16) / 32768.0) * scale),
        }
    }
    fn vec<T: Real>(&mut self, scale: f64, raw: &impl Fn(u64) -> T) -> Vec3<T> {
        Vec3::new(
            self.float(scale, raw),
            self.float(scale, raw),
            self.float(scale, raw),
        )
    }
}

fn samples<T: Real>(b: &mut Bytes, raw: impl Fn(u64) -> T) -> Vec<ImuSample<T>> {
    let mut out = vec![];
    while !b.0.is_empty() && out.len() < 128 {
        let present = b.u8();
        let dt_s = b.float(0.2, &raw).abs_if(present & 8 != 0);
        let gyr_rad_s = b.vec(10.0, &raw);
        let acc_m_s2 = (present & 1 != 0).then(|| b.vec(20.0, &raw));
        let mag = (present & 2 != 0).then(|| b.vec(60.0, &raw));
        out.push(ImuSample {
            dt_s,
            gyr_rad_s,
            acc_m_s2,
            mag,
        });
    }
    out
}

trait AbsIf {
    fn abs_if(self, yes: bool) -> Self;
}
impl<T: Real> AbsIf for T {
    /// Mostly a positive `dt` (the tag bit), so that streams are not all `dt_invalid`.
    fn abs_if(self, yes: bool) -> Self {
        if yes {
            self.abs()
        } else {
            self
        }
    }
}

/// Every conformance check, and `set_attitude(q)` half way through the stream.
fn check<T: Real>(filter: u8, c: u8, q: [T; 4], input: &[ImuSample<T>]) {
    use conform::*;
    fn all<T: Real, F: Subject<T>>(make: &dyn Fn() -> F, q: [T; 4], input: &[ImuSample<T>]) {
        check_all(make, input);
        check_set_attitude(make, input, q);
    }
    match filter % 4 {
        0 => all(&|| mahony::<T>(c % 12), q, input),
        1 => all(&|| madgwick::<T>(c % 12), q, input),
        2 => all(&|| robust::<T>(c % 9), q, input),
        _ => all(&|| bank::<T>(c % 4), q, input),
    }
}

fn run<T: Real>(b: &mut Bytes, filter: u8, c: u8, raw: impl Fn(u64) -> T) {
    let q = core::array::from_fn(|_| b.float(1.0, &raw));
    let input = samples(b, raw);
    check::<T>(filter, c, q, &input);
}

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes(data);
    let (filter, c, prec) = (b.u8(), b.u8(), b.u8());
    if prec % 2 == 0 {
        run(&mut b, filter, c, f64::from_bits);
    } else {
        run(&mut b, filter, c, |x| f32::from_bits(x as u32));
    }
});
