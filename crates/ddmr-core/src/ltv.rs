//! The linear time-varying (LTV) unicycle law: LQR gains scheduled on the
//! reference speeds, as WPILib's `LTVUnicycleController`.
//!
//! The gains come from a discrete algebraic Riccati equation on the error
//! model eq. (15) linearised at (v_r, ω_r). Solving a Riccati equation
//! every tick would cost a control step tens of matrix solves, so the gains
//! are solved once on a grid of reference speeds ([`crate::lqr::gain_table`],
//! at start-up or on a host) and the loop only interpolates that table.
//!
//! The table lives inline ([`TABLE_CAPACITY`] gain matrices, fixed at
//! compile time) so that the law stays a `Copy` value with no lifetime and
//! no allocation, like every other [`crate::Law`]: about 3 KB in f64, 1.5 KB
//! in f32, which a Cortex-M4F holds comfortably in RAM or flash.

use crate::error::{finite, Error};
use crate::math;
use crate::real::Real;
use nalgebra::Matrix2x3;

/// The most gain matrices a table holds (nodes over v_r times nodes over ω_r).
pub const TABLE_CAPACITY: usize = 64;

/// One axis of the grid: `n` nodes at `start + i·step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis<T> {
    /// The first node (m/s for v_r, rad/s for ω_r).
    pub start: T,
    /// The spacing between nodes, > 0 (ignored when `n == 1`).
    pub step: T,
    /// The number of nodes, ≥ 1.
    pub n: usize,
}

impl<T: Real> Axis<T> {
    fn checked(self, name_start: &'static str, name_step: &'static str) -> Result<Self, Error> {
        finite(name_start, self.start)?;
        if self.n == 0 {
            return Err(Error::invalid("nodes", "at least 1", 0.0));
        }
        if self.n > 1 && !(self.step.finite() && self.step > T::ZERO) {
            return Err(Error::invalid(
                name_step,
                "finite and > 0",
                self.step.widen(),
            ));
        }
        Ok(self)
    }

    /// The node index at or below `x` and the fraction towards the next.
    ///
    /// Outside the grid the end node's gain is held (fraction 0). A fraction
    /// of exactly 0 means "this node", with no arithmetic, so a query on a
    /// node returns that node's gain bit for bit.
    /// Operation order: p = (x − start)/step; i = floor(p); f = p − i.
    #[inline]
    fn locate(&self, x: T) -> (usize, T) {
        if self.n == 1 {
            return (0, T::ZERO);
        }
        let p = (x - self.start) / self.step;
        let last = T::of_count((self.n - 1) as u64);
        if p > T::ZERO && p < last {
            let i = math::floor(p);
            // 0 <= i < n - 1 here, so the cast is exact.
            (i.widen() as usize, p - i)
        } else if p >= last {
            (self.n - 1, T::ZERO)
        } else {
            // Below the grid (or NaN, which the controller refuses later).
            (0, T::ZERO)
        }
    }
}

/// Gain matrices K (2×3, rows v and ω, columns e1, e2, e3) on a grid over
/// v_r and ω_r, row-major in v_r: entry `iv·nw + iw`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainTable<T> {
    v: Axis<T>,
    w: Axis<T>,
    k: [Matrix2x3<T>; TABLE_CAPACITY],
    dt: Option<T>,
}

/// a + (b − a)·f, entry by entry; `a` itself when f = 0.
#[inline]
fn lerp<T: Real>(a: &Matrix2x3<T>, b: &Matrix2x3<T>, f: T) -> Matrix2x3<T> {
    if f == T::ZERO {
        return *a;
    }
    a.zip_map(b, |a, b| a + (b - a) * f)
}

impl<T: Real> GainTable<T> {
    /// A table over the grid `v` × `w` with gains `k` (row-major in v_r;
    /// `v.n · w.n` of them, at most [`TABLE_CAPACITY`], every entry finite).
    pub fn new(v: Axis<T>, w: Axis<T>, k: &[Matrix2x3<T>]) -> Result<Self, Error> {
        let v = v.checked("v_start", "v_step")?;
        let w = w.checked("w_start", "w_step")?;
        let n = v.n * w.n;
        if n > TABLE_CAPACITY {
            return Err(Error::invalid(
                "nodes",
                "at most 64 (v nodes × ω nodes)",
                n as f64,
            ));
        }
        if k.len() != n {
            return Err(Error::invalid(
                "K",
                "one 2×3 matrix per grid node (v nodes × ω nodes)",
                k.len() as f64,
            ));
        }
        let mut table = [Matrix2x3::zeros(); TABLE_CAPACITY];
        for (slot, m) in table.iter_mut().zip(k) {
            for x in m.iter() {
                finite("K", *x)?;
            }
            *slot = *m;
        }
        Ok(Self {
            v,
            w,
            k: table,
            dt: None,
        })
    }

    /// The same table, marked as designed for the control period `dt` (s,
    /// finite and > 0): LQR gains are discrete-time gains, right only at the
    /// period they were discretised for, and a caller that knows the loop's
    /// period can compare it with [`GainTable::dt`].
    pub fn with_dt(self, dt: T) -> Result<Self, Error> {
        Ok(Self {
            dt: Some(crate::error::positive("dt", dt)?),
            ..self
        })
    }

    /// The control period the gains were designed for, if known (a table
    /// given as numbers, [`GainTable::new`], does not say).
    pub fn dt(&self) -> Option<T> {
        self.dt
    }

    /// The v_r axis.
    pub fn v_axis(&self) -> Axis<T> {
        self.v
    }
    /// The ω_r axis.
    pub fn w_axis(&self) -> Axis<T> {
        self.w
    }
    /// The gain matrices, row-major in v_r.
    pub fn gains(&self) -> &[Matrix2x3<T>] {
        &self.k[..self.v.n * self.w.n]
    }

    /// K at reference speeds (v_r, ω_r): bilinear between the grid nodes,
    /// the nearest edge's gains outside the grid.
    ///
    /// Operation order: along v_r first, at ω nodes j and j+1
    /// (K_j = lerp(K\[i\]\[j\], K\[i+1\]\[j\], f_v)), then along ω_r
    /// (lerp(K_j, K_j+1, f_w)), with lerp(a, b, f) = a + (b − a)·f.
    #[inline]
    pub fn at(&self, v_r: T, w_r: T) -> Matrix2x3<T> {
        let (iv, fv) = self.v.locate(v_r);
        let (iw, fw) = self.w.locate(w_r);
        let nw = self.w.n;
        let along_v = |j: usize| {
            let a = &self.k[iv * nw + j];
            if fv == T::ZERO {
                *a
            } else {
                lerp(a, &self.k[(iv + 1) * nw + j], fv)
            }
        };
        let kj = along_v(iw);
        if fw == T::ZERO {
            kj
        } else {
            lerp(&kj, &along_v(iw + 1), fw)
        }
    }

    /// Converts to another scalar type, validating again.
    pub fn cast<U: Real>(&self) -> Result<GainTable<U>, Error> {
        let c = |x: T| U::of_f64(x.widen());
        let axis = |a: Axis<T>| Axis {
            start: c(a.start),
            step: c(a.step),
            n: a.n,
        };
        let mut k = [Matrix2x3::<U>::zeros(); TABLE_CAPACITY];
        for (dst, src) in k.iter_mut().zip(self.gains()) {
            *dst = src.map(c);
        }
        let table = GainTable::new(axis(self.v), axis(self.w), &k[..self.v.n * self.w.n])?;
        match self.dt {
            Some(dt) => table.with_dt(c(dt)),
            None => Ok(table),
        }
    }
}
