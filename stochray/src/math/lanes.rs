//! Four `f32` lanes side by side, for testing a packet of rays at once
//! ([`super::RayPacket`]): one SSE instruction per operation on x86-64, a
//! plain loop elsewhere. Every operation is IEEE-exact per lane (add, sub,
//! mul, div, sqrt), so a lane computes the very bits the scalar code does when
//! it performs the same operations in the same order.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Four `f32` lanes.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct F4(pub [f32; 4]);

/// Four lanes of a comparison: all bits set where true.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub struct M4([u32; 4]);

#[cfg(target_arch = "x86_64")]
impl F4 {
    #[inline(always)]
    fn m(self) -> __m128 {
        // SAFETY: SSE is part of x86-64; `F4` is 16-byte aligned.
        unsafe { _mm_load_ps(self.0.as_ptr()) }
    }

    #[inline(always)]
    fn from_m(v: __m128) -> F4 {
        let mut out = F4([0.0; 4]);
        // SAFETY: as above.
        unsafe { _mm_store_ps(out.0.as_mut_ptr(), v) };
        out
    }
}

#[cfg(target_arch = "x86_64")]
impl M4 {
    #[inline(always)]
    fn m(self) -> __m128 {
        // SAFETY: SSE is part of x86-64; `M4` is 16-byte aligned.
        unsafe { _mm_load_ps(self.0.as_ptr() as *const f32) }
    }

    #[inline(always)]
    fn from_m(v: __m128) -> M4 {
        let mut out = M4([0; 4]);
        // SAFETY: as above.
        unsafe { _mm_store_ps(out.0.as_mut_ptr() as *mut f32, v) };
        out
    }
}

/// `lanes!(a, b, |x, y| expr, _mm_op)`: the SSE instruction on x86-64, the
/// expression lane by lane elsewhere.
macro_rules! lanes {
    ($a:expr, $b:expr, |$x:ident, $y:ident| $e:expr, $sse:ident) => {{
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        let r = F4::from_m(unsafe { $sse($a.m(), $b.m()) });
        #[cfg(not(target_arch = "x86_64"))]
        let r = F4([0, 1, 2, 3].map(|i| {
            let ($x, $y) = ($a.0[i], $b.0[i]);
            $e
        }));
        r
    }};
}

macro_rules! compare {
    ($a:expr, $b:expr, |$x:ident, $y:ident| $e:expr, $sse:ident) => {{
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        let r = M4::from_m(unsafe { $sse($a.m(), $b.m()) });
        #[cfg(not(target_arch = "x86_64"))]
        let r = M4([0, 1, 2, 3].map(|i| {
            let ($x, $y) = ($a.0[i], $b.0[i]);
            if $e {
                u32::MAX
            } else {
                0
            }
        }));
        r
    }};
}

impl F4 {
    #[inline(always)]
    pub fn splat(v: f32) -> F4 {
        F4([v; 4])
    }

    /// Lane by lane `self.sqrt()`.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        return F4::from_m(unsafe { _mm_sqrt_ps(self.m()) });
        #[cfg(not(target_arch = "x86_64"))]
        F4(self.0.map(f32::sqrt))
    }

    /// Lane by lane `self.copysign(sign)`.
    #[inline(always)]
    pub fn copysign(self, sign: F4) -> F4 {
        let bit = M4([0x8000_0000; 4]);
        F4::select(bit, sign, self)
    }

    /// Lane by lane `self < o`.
    #[inline(always)]
    pub fn lt(self, o: F4) -> M4 {
        compare!(self, o, |x, y| x < y, _mm_cmplt_ps)
    }

    #[inline(always)]
    pub fn le(self, o: F4) -> M4 {
        compare!(self, o, |x, y| x <= y, _mm_cmple_ps)
    }

    #[inline(always)]
    pub fn gt(self, o: F4) -> M4 {
        compare!(self, o, |x, y| x > y, _mm_cmpgt_ps)
    }

    #[inline(always)]
    pub fn eq(self, o: F4) -> M4 {
        compare!(self, o, |x, y| x == y, _mm_cmpeq_ps)
    }

    /// Lane by lane `if self < o { self } else { o }` (so `o` where either
    /// is NaN): one SSE instruction, where `f32::min`'s NaN rule costs three.
    #[inline(always)]
    pub fn min(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| if x < y { x } else { y }, _mm_min_ps)
    }

    /// Lane by lane `if self > o { self } else { o }` (so `o` where either
    /// is NaN).
    #[inline(always)]
    pub fn max(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| if x > y { x } else { y }, _mm_max_ps)
    }

    /// Lane by lane `self as i32`, for lanes within the range of `i32`
    /// (outside it SSE gives `i32::MIN` where `as` saturates).
    #[inline(always)]
    pub fn truncate(self) -> [i32; 4] {
        #[cfg(target_arch = "x86_64")]
        {
            let mut out = [0i32; 4];
            // SAFETY: SSE2 is part of x86-64; `out` has room for 16 bytes.
            unsafe {
                _mm_storeu_si128(out.as_mut_ptr() as *mut __m128i, _mm_cvttps_epi32(self.m()))
            };
            out
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.0.map(|x| x as i32)
    }

    /// Lane by lane `self.floor()`, exactly (also -0.0, infinities and NaN).
    /// Below 2²³ in magnitude a lane is truncated through `i32`, one less
    /// where that rounded up, and given back its sign (so −0.0 stays −0.0);
    /// from 2²³ up every `f32` is an integer already (or ±∞, NaN) and is its
    /// own floor. Without SSE4.1's `roundps`, `f32::floor` is a libm call.
    #[inline(always)]
    pub fn floor(self) -> F4 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64.
        return unsafe {
            let x = self.m();
            let truncated = _mm_cvtepi32_ps(_mm_cvttps_epi32(x));
            let rounded_up = _mm_cmpgt_ps(truncated, x);
            let down = _mm_sub_ps(truncated, _mm_and_ps(rounded_up, _mm_set1_ps(1.0)));
            let sign = _mm_set1_ps(-0.0);
            let floored = _mm_or_ps(_mm_andnot_ps(sign, down), _mm_and_ps(sign, x));
            let small = _mm_cmplt_ps(_mm_andnot_ps(sign, x), _mm_set1_ps(8_388_608.0));
            F4::from_m(_mm_or_ps(
                _mm_and_ps(small, floored),
                _mm_andnot_ps(small, x),
            ))
        };
        #[cfg(not(target_arch = "x86_64"))]
        F4(self.0.map(f32::floor))
    }

    /// Lane by lane `self as i32`, Rust's saturating conversion: NaN gives 0,
    /// values beyond the range `i32::MIN` or `i32::MAX`.
    #[inline(always)]
    pub fn to_i32_saturating(self) -> [i32; 4] {
        #[cfg(target_arch = "x86_64")]
        {
            let mut out = [0i32; 4];
            // SAFETY: SSE2 is part of x86-64; `out` has room for 16 bytes.
            unsafe {
                let x = self.m();
                // SSE gives i32::MIN for NaN and beyond the range either way;
                // flip it to i32::MAX at and above 2³¹, clear it for NaN.
                let converted = _mm_cvttps_epi32(x);
                let above = _mm_castps_si128(_mm_cmpge_ps(x, _mm_set1_ps(2_147_483_648.0)));
                let ordered = _mm_castps_si128(_mm_cmpord_ps(x, x));
                let saturated = _mm_and_si128(_mm_xor_si128(converted, above), ordered);
                _mm_storeu_si128(out.as_mut_ptr() as *mut __m128i, saturated);
            }
            out
        }
        #[cfg(not(target_arch = "x86_64"))]
        self.0.map(|x| x as i32)
    }

    /// The 4×4 transpose: lane `j` of result `i` is lane `i` of row `j`.
    #[inline(always)]
    pub fn transpose(rows: [F4; 4]) -> [F4; 4] {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        return unsafe {
            let [a, b, c, d] = rows.map(F4::m);
            let ab_low = _mm_unpacklo_ps(a, b);
            let cd_low = _mm_unpacklo_ps(c, d);
            let ab_high = _mm_unpackhi_ps(a, b);
            let cd_high = _mm_unpackhi_ps(c, d);
            [
                _mm_movelh_ps(ab_low, cd_low),
                _mm_movehl_ps(cd_low, ab_low),
                _mm_movelh_ps(ab_high, cd_high),
                _mm_movehl_ps(cd_high, ab_high),
            ]
            .map(F4::from_m)
        };
        #[cfg(not(target_arch = "x86_64"))]
        [0, 1, 2, 3].map(|i| F4(rows.map(|row| row.0[i])))
    }

    /// `if m { a } else { b }` lane by lane (bit by bit, for any mask).
    #[inline(always)]
    pub fn select(m: M4, a: F4, b: F4) -> F4 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        return F4::from_m(unsafe {
            _mm_or_ps(_mm_and_ps(m.m(), a.m()), _mm_andnot_ps(m.m(), b.m()))
        });
        #[cfg(not(target_arch = "x86_64"))]
        F4([0, 1, 2, 3]
            .map(|i| f32::from_bits((m.0[i] & a.0[i].to_bits()) | (!m.0[i] & b.0[i].to_bits()))))
    }
}

impl M4 {
    /// Bit `i` set for each true lane `i`.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        return unsafe { _mm_movemask_ps(self.m()) as u32 };
        #[cfg(not(target_arch = "x86_64"))]
        self.0
            .iter()
            .enumerate()
            .fold(0, |bits, (i, &m)| bits | (m >> 31) << i)
    }
}

impl Add for F4 {
    type Output = F4;
    #[inline(always)]
    fn add(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| x + y, _mm_add_ps)
    }
}

impl Sub for F4 {
    type Output = F4;
    #[inline(always)]
    fn sub(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| x - y, _mm_sub_ps)
    }
}

impl Mul for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| x * y, _mm_mul_ps)
    }
}

impl Div for F4 {
    type Output = F4;
    #[inline(always)]
    fn div(self, o: F4) -> F4 {
        lanes!(self, o, |x, y| x / y, _mm_div_ps)
    }
}

impl BitAnd for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitand(self, o: M4) -> M4 {
        M4([0, 1, 2, 3].map(|i| self.0[i] & o.0[i]))
    }
}

impl BitOr for M4 {
    type Output = M4;
    #[inline(always)]
    fn bitor(self, o: M4) -> M4 {
        M4([0, 1, 2, 3].map(|i| self.0[i] | o.0[i]))
    }
}

impl Not for M4 {
    type Output = M4;
    #[inline(always)]
    fn not(self) -> M4 {
        M4(self.0.map(|m| !m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane operation gives the scalar operation's bits, on ordinary
    /// values, zeros of both signs, infinities, NaN and random bit patterns.
    #[test]
    fn lanes_equal_scalar_operations_bit_for_bit() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.5,
            1e-39,
            3e38,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            // Where floor and the conversion to i32 change their rule.
            0.5,
            -0.5,
            -1.0,
            -1e-30,
            2.5,
            -2.5,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            -8_388_609.0,
            2_147_483_520.0,
            2_147_483_648.0,
            -2_147_483_648.0,
            -2_147_483_904.0,
        ];
        let mut rng = crate::sampling::rng::SplitMix64::new(11);
        for _ in 0..400 {
            values.push(f32::from_bits((rng.next() >> 32) as u32));
        }
        // And ordinary magnitudes, of either sign, where floor rounds.
        for _ in 0..400 {
            let unit = (rng.next() >> 40) as f32 / (1u32 << 24) as f32;
            values.push((unit - 0.5) * 200.0);
        }
        let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        for w in values.windows(8) {
            let a = F4([w[0], w[1], w[2], w[3]]);
            let b = F4([w[4], w[5], w[6], w[7]]);
            let mask = |m: M4| (0..4).map(|i| m.bits() >> i & 1 == 1).collect::<Vec<_>>();
            for i in 0..4 {
                let (x, y) = (a.0[i], b.0[i]);
                assert!(same((a + b).0[i], x + y));
                assert!(same((a - b).0[i], x - y));
                assert!(same((a * b).0[i], x * y));
                assert!(same((a / b).0[i], x / y));
                assert!(same(a.sqrt().0[i], x.sqrt()));
                assert_eq!(a.copysign(b).0[i].to_bits(), x.copysign(y).to_bits());
                assert_eq!(mask(a.lt(b))[i], x < y);
                assert_eq!(mask(a.le(b))[i], x <= y);
                assert_eq!(mask(a.gt(b))[i], x > y);
                assert_eq!(mask(a.eq(b))[i], x == y);
                assert!(same(a.floor().0[i], x.floor()), "floor({x:e})");
                assert_eq!(a.to_i32_saturating()[i], x as i32, "{x:e} as i32");
                let pick = F4::select(a.lt(b), a, b).0[i];
                assert_eq!(pick.to_bits(), if x < y { x } else { y }.to_bits());
            }
        }
    }

    #[test]
    fn transpose_swaps_rows_and_lanes() {
        let rows = [0, 1, 2, 3].map(|j| F4([0, 1, 2, 3].map(|i| (10 * j + i) as f32)));
        let columns = F4::transpose(rows);
        for (i, column) in columns.iter().enumerate() {
            for (j, row) in rows.iter().enumerate() {
                assert_eq!(column.0[j], row.0[i]);
            }
        }
    }
}
