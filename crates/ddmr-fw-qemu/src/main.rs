//! The parity matrix on a Cortex-M4F: every run of `ddmr.parity.standard_runs`
//! (5 trajectories × 6 laws on a TurtleBot3 Burger), in f32 on the FPU and
//! in f64 in software, on QEMU's `mps2-an386` board.
//!
//! Each step's record (the 20 words of a `SimResult` row: t, q, q_ref,
//! u_ref, e, u_cmd, wheel, u, saturated) is folded into a digest
//! h = Σ wᵢ·(2i+1) mod 2⁶⁴, with wᵢ the bit pattern of the i-th value. A
//! change of any single word changes h (2i+1 is odd), so comparing the
//! digests with the host's (`tests/test_parity_cortex_m4.py`) compares every
//! bit of every step. Output goes through Arm semihosting to QEMU's stdout.
//!
//! No runtime crate: a vector table, a reset handler that enables the FPU
//! (CPACR) and leaves FPSCR at its reset value (round to nearest, no
//! flush-to-zero), and the two semihosting calls used.
#![no_std]
#![no_main]

use core::arch::asm;
use core::fmt::Write;
use ddmr_core::{
    Controller, Error, Gains, Law, Pose, Real, Robot, Simulation, StepRecord, Trajectory,
};
use nalgebra::Matrix2x3;

/// Steps per run: 60 s at 100 Hz (the run has one more sample).
const STEPS: usize = 6000;
const DT: f64 = 0.01;

// --- the matrix, as `ddmr.parity.standard_trajectories/standard_gains` ----------

fn trajectories() -> [(&'static str, Trajectory<f64>, [f64; 3]); 5] {
    let ok = |t: Result<Trajectory<f64>, Error>| t.unwrap_or_else(|_| fail());
    [
        (
            "arc",
            ok(Trajectory::constant(0.01, 0.02, Pose::new(0.0, 0.0, 0.0))),
            [0.0, 0.0, 0.78],
        ),
        (
            "line",
            ok(Trajectory::line(-0.15, 0.3, 0.5, -0.2)),
            [0.0, 0.0, 0.0],
        ),
        (
            "circle",
            ok(Trajectory::circle(1.0, 0.2, 0.0, 0.0, 0.0, true)),
            [1.2, 0.1, 1.7],
        ),
        (
            "figure_eight",
            ok(Trajectory::figure_eight(1.1, 0.9, 0.7, 0.7, 30.0)),
            [1.1, 0.8, 0.0],
        ),
        (
            "lemniscate",
            ok(Trajectory::lemniscate(1.0, 40.0, 0.0, 0.0)),
            [0.9, 0.1, 2.0],
        ),
    ]
}

fn laws() -> [(&'static str, Law<f64>); 6] {
    let ok = |g: Result<Gains<f64>, Error>| Law::Linear(g.unwrap_or_else(|_| fail()));
    let law = |l: Result<Law<f64>, Error>| l.unwrap_or_else(|_| fail());
    // ddmr.parity.STANDARD_K, row-major.
    let k = Matrix2x3::new(1.5, 0.3, -0.2, 0.1, 4.0, 2.5);
    [
        ("explicit", ok(Gains::explicit(2.4, 0.8, 2.4))),
        (
            "pole_placement",
            ok(Gains::pole_placement_with_guard(
                0.6,
                2.0,
                ddmr_core::gains::DEFAULT_V_MIN,
            )),
        ),
        ("scheduled", ok(Gains::scheduled(0.9, 85.0))),
        ("kanayama", law(Law::kanayama(10.0, 64.0, 16.0))),
        ("ramsete", law(Law::ramsete(2.0, 0.7))),
        ("matrix_gain", law(Law::matrix_gain(k))),
    ]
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
        r.t,
        r.q[0],
        r.q[1],
        r.q[2],
        c.reference.pose[0],
        c.reference.pose[1],
        c.reference.pose[2],
        c.reference.v,
        c.reference.w,
        c.error[0],
        c.error[1],
        c.error[2],
        c.demand[0],
        c.demand[1],
        c.wheels[0],
        c.wheels[1],
        r.u[0],
        r.u[1],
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

fn main() -> u32 {
    let mut out = Out::new();
    let burger = Robot::<f64>::turtlebot3_burger();
    let Ok(mismatch) = burger.with_wheel_radius(burger.wheel_radius() * 1.015) else {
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

/// Buffered text written with SYS_WRITE0 (one trap per 2 KiB, not per line).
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
            self.buf[self.len] = 0;
            // SAFETY: a NUL-terminated buffer that outlives the call.
            unsafe { semihost(SYS_WRITE0, self.buf.as_ptr() as usize) };
            self.len = 0;
        }
    }
}

impl Write for Out {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        for &b in s.as_bytes() {
            if self.len + 1 >= self.buf.len() {
                self.flush();
            }
            self.buf[self.len] = b;
            self.len += 1;
        }
        Ok(())
    }
}

const SYS_WRITE0: u32 = 0x04;
const SYS_EXIT: u32 = 0x18;
const ADP_STOPPED_APPLICATION_EXIT: usize = 0x20026;
const ADP_STOPPED_RUN_TIME_ERROR: usize = 0x20023;

/// An Arm semihosting call (`bkpt 0xab` on M-profile).
///
/// # Safety
/// `arg` must be what operation `op` expects.
unsafe fn semihost(op: u32, arg: usize) -> u32 {
    let r: u32;
    // SAFETY: the debugger (QEMU) services the breakpoint and returns in r0.
    unsafe { asm!("bkpt #0xab", inout("r0") op => r, in("r1") arg, options(nostack)) };
    r
}

fn exit(reason: usize) -> ! {
    loop {
        // SAFETY: SYS_EXIT takes the reason code itself on AArch32.
        unsafe { semihost(SYS_EXIT, reason) };
    }
}

fn fail() -> ! {
    exit(ADP_STOPPED_RUN_TIME_ERROR)
}

// --- start-up -----------------------------------------------------------------

/// Reset: enable the FPU (CP10/CP11 full access), then run `main`.
///
/// # Safety
/// Only the hardware calls it, through the vector table, once.
#[no_mangle]
pub unsafe extern "C" fn reset() -> ! {
    const CPACR: *mut u32 = 0xE000_ED88 as *mut u32;
    // SAFETY: CPACR is a System Control Block register, always mapped.
    unsafe {
        CPACR.write_volatile(CPACR.read_volatile() | (0xF << 20));
        asm!("dsb", "isb");
    }
    let code = run_main();
    exit(if code == 0 {
        ADP_STOPPED_APPLICATION_EXIT
    } else {
        ADP_STOPPED_RUN_TIME_ERROR
    })
}

/// Kept out of line so that no FP instruction is scheduled before the FPU is on.
#[inline(never)]
fn run_main() -> u32 {
    main()
}

unsafe extern "C" fn fault() -> ! {
    fail()
}

type Handler = unsafe extern "C" fn() -> !;

/// Reset, NMI, HardFault, MemManage, BusFault, UsageFault, 4 reserved,
/// SVCall, DebugMon, reserved, PendSV, SysTick (after the initial SP).
#[link_section = ".vector_table"]
#[used]
static VECTORS: [Option<Handler>; 15] = [
    Some(reset),
    Some(fault),
    Some(fault),
    Some(fault),
    Some(fault),
    Some(fault),
    None,
    None,
    None,
    None,
    Some(fault),
    Some(fault),
    None,
    Some(fault),
    Some(fault),
];

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fail()
}
