//! The parity matrix on a Cortex-M4F: every run of `ddmr.parity.standard_runs`
//! (5 trajectories × 6 laws on a TurtleBot3 Burger), in f32 on the FPU and
//! in f64 in software, on QEMU's `mps2-an386` board. The matrix is
//! `src/matrix.rs`, generated from the Python registries
//! (`python -m ddmr.parity.firmware`).
//!
//! Each step's record (the 20 words of a `SimResult` row: t, q, q_ref,
//! u_ref, e, u_cmd, wheel, u, saturated) is folded into a digest
//! h = Σ wᵢ·(2i+1) mod 2⁶⁴, with wᵢ the bit pattern of the i-th value. A
//! change of any single word changes h (2i+1 is odd), so comparing the
//! digests with the host's (`tests/parity/test_parity_cortex_m4.py`) compares every
//! bit of every step. Output goes through Arm semihosting to QEMU's stdout.
//!
//! Before the runs it designs the LTV law's gain tables itself
//! (`ddmr_core::lqr::gain_table`: the Riccati solve in f64, in software on
//! this FPU) and prints every gain's bit pattern, which the host's table
//! and the NumPy reference's must match.
//!
//! Start-up is cortex-m-rt's (vector table, reset, RAM initialisation, the
//! FPU enabled), output and exit cortex-m-semihosting's: the same start-up
//! crates as the firmware, `crates/ddmr-fw`.
#![no_std]
#![no_main]

use core::fmt::Write;
use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, hio};
use ddmr_core::lqr::{self, Weights};
use ddmr_core::ltv::Axis;
use ddmr_core::{Controller, Error, Law, Pose, Real, Robot, Simulation, StepRecord, Trajectory};

/// Steps per run: 60 s at 100 Hz (the run has one more sample).
const STEPS: usize = 6000;
const DT: f64 = 0.01;

// --- the matrix, generated from `ddmr.parity.standard_runs`'s registries ------

/// The standard instances, as their kinds and parameter values.
#[rustfmt::skip]
mod matrix;

pub use ddmr_core::descriptor::{Arg, Spec};

fn trajectories() -> impl Iterator<Item = (&'static str, Trajectory<f64>, [f64; 3])> {
    matrix::TRAJECTORIES
        .iter()
        .map(|(name, spec, q0)| (*name, spec.build().unwrap_or_else(|_| fail()), *q0))
}

fn laws() -> impl Iterator<Item = (&'static str, Law<f64>)> {
    matrix::LAWS
        .iter()
        .map(|(name, spec)| (*name, spec.build().unwrap_or_else(|_| fail())))
}

// --- one run ------------------------------------------------------------------

/// A scalar whose bit pattern can be read.
trait Word: Real {
    const NAME: &'static str;
    fn word(self) -> u64;
}
impl Word for f32 {
    const NAME: &'static str = "float32";
    fn word(self) -> u64 {
        u64::from(self.to_bits())
    }
}
impl Word for f64 {
    const NAME: &'static str = "float64";
    fn word(self) -> u64 {
        self.to_bits()
    }
}

fn digest<T: Word>(r: &StepRecord<T>) -> u64 {
    let c = &r.command;
    let words = [
        r.t, r.q[0], r.q[1], r.q[2], c.q_ref[0], c.q_ref[1], c.q_ref[2], c.u_ref[0], c.u_ref[1],
        c.e[0], c.e[1], c.e[2], c.u_cmd[0], c.u_cmd[1], c.wheel[0], c.wheel[1], r.u[0], r.u[1],
    ];
    let mut h = 0u64;
    let mut i = 0u64;
    for w in words {
        h = h.wrapping_add(w.word().wrapping_mul(2 * i + 1));
        i += 1;
    }
    h.wrapping_add(u64::from(c.saturated).wrapping_mul(2 * i + 1))
}

/// What `ddmr.simulate` does: f64 parameters cast to `T` as the binding casts them.
fn setup<T: Real>(
    traj: &Trajectory<f64>,
    law: &Law<f64>,
    robot: &Robot<f64>,
    plant: &Robot<f64>,
    q0: [f64; 3],
) -> Result<Simulation<T>, Error> {
    let ctl = Controller::with_period(robot.cast::<T>()?, law.cast::<T>()?, traj.cast::<T>()?, DT)?;
    let q0 = Pose::new(T::of_f64(q0[0]), T::of_f64(q0[1]), T::of_f64(q0[2]));
    Simulation::with_plant(ctl, plant.cast::<T>()?, q0)
}

fn run<T: Word>(out: &mut Out, name: (&str, &str), sim: Result<Simulation<T>, Error>) {
    let _ = writeln!(out, "run {} {}/{} {}", T::NAME, name.0, name.1, STEPS + 1);
    let Ok(mut sim) = sim else {
        let _ = writeln!(out, "end setup-error 0");
        return;
    };
    for k in 0..=STEPS {
        match sim.step() {
            Ok(r) => {
                let sep = if k % 8 == 7 { "\n" } else { " " };
                let _ = write!(out, "{:016x}{sep}", digest(&r));
            }
            Err(_) => {
                let _ = writeln!(out, "\nend refused {k}");
                return;
            }
        }
    }
    let _ = writeln!(out, "\nend ok {}", STEPS + 1);
}

/// A grid axis: first node, step, nodes.
type Grid = (f64, f64, usize);

/// The LTV tables `ddmr.controllers.ltv(v_max=0.4)` and
/// `ltv(v_max=0.4, w_max=1.0, w_nodes=4)` build at 100 Hz (WPILib's
/// weights): name, v axis, ω axis.
const LTV_TABLES: [(&str, Grid, Grid); 2] = [
    ("wpilib", (-0.4, 0.0125, 64), (0.0, 1.0, 1)),
    ("eq15", (-0.4, 0.05, 16), (-1.0, 2.0 / 3.0, 4)),
];

/// One line per table: `ltv NAME` and the bit patterns of its gains (row
/// by row of each 2×3 K, node by node), or `ltv NAME error`.
fn ltv_tables(out: &mut Out) {
    for (name, (v0, dv, nv), (w0, dw, nw)) in LTV_TABLES {
        let axis = |start, step, n| Axis { start, step, n };
        let _ = write!(out, "ltv {name}");
        match lqr::gain_table(&Weights::WPILIB, DT, axis(v0, dv, nv), axis(w0, dw, nw)) {
            Ok(table) => {
                for k in table.gains() {
                    for i in 0..2 {
                        for j in 0..3 {
                            let _ = write!(out, " {:016x}", k[(i, j)].to_bits());
                        }
                    }
                }
                let _ = writeln!(out);
            }
            Err(_) => {
                let _ = writeln!(out, " error");
            }
        }
    }
}

fn main() -> u32 {
    let mut out = Out::new();
    ltv_tables(&mut out);
    let burger = Robot::<f64>::turtlebot3_burger();
    let Ok(mismatch) = burger.with_wheel_radius(burger.wheel_radius() * matrix::MISMATCH) else {
        fail()
    };
    for dtype in 0..2 {
        let mut i = 0;
        for (tname, traj, q0) in trajectories() {
            for (gname, g) in laws() {
                let plant = if i % 2 == 1 { mismatch } else { burger };
                if dtype == 0 {
                    run::<f32>(
                        &mut out,
                        (tname, gname),
                        setup(&traj, &g, &burger, &plant, q0),
                    );
                } else {
                    run::<f64>(
                        &mut out,
                        (tname, gname),
                        setup(&traj, &g, &burger, &plant, q0),
                    );
                }
                i += 1;
            }
        }
    }
    let _ = writeln!(out, "done");
    out.flush();
    0
}

// --- semihosting output -------------------------------------------------------

/// Buffered text for semihosting's stdout (one trap per 2 KiB, not per line).
struct Out {
    buf: [u8; 2048],
    len: usize,
}

impl Out {
    fn new() -> Self {
        Self {
            buf: [0; 2048],
            len: 0,
        }
    }
    fn flush(&mut self) {
        if self.len > 0 {
            let ok = hio::hstdout().and_then(|mut h| h.write_all(&self.buf[..self.len]));
            if ok.is_err() {
                fail()
            }
            self.len = 0;
        }
    }
}

impl Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            if self.len >= self.buf.len() {
                self.flush();
            }
            self.buf[self.len] = b;
            self.len += 1;
        }
        Ok(())
    }
}

fn fail() -> ! {
    exit(debug::EXIT_FAILURE)
}

/// Ends the QEMU run (semihosting SYS_EXIT); without a debugger it would
/// return, so the core then sleeps.
fn exit(status: debug::ExitStatus) -> ! {
    debug::exit(status);
    loop {
        cortex_m::asm::wfi();
    }
}

// --- start-up -----------------------------------------------------------------

/// cortex-m-rt's reset handler has initialised RAM and, on this hard-float
/// target, enabled the FPU (CPACR) before it calls this; FPSCR keeps its reset
/// value (round to nearest, no flush-to-zero).
#[entry]
fn start() -> ! {
    let code = main();
    exit(if code == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    })
}

#[exception]
unsafe fn HardFault(_: &ExceptionFrame) -> ! {
    fail()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fail()
}
