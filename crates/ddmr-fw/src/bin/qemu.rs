//! The `qemu` board: QEMU's mps2-an386 (Cortex-M4F, 25 MHz).
//!
//! CAN is SLCAN text on the CMSDK APB UART0 (0x4000_4000), which QEMU puts
//! on a host socket (`-serial tcp:…` or a chardev with `nodelay=on`) where
//! python-can's `slcan` interface reads it. The tick comes in one of two
//! ways, chosen by the first of two frames the host sends:
//!
//! - **lockstep**: the emulator's tick frame ([`ddmr_fw::wheel_loop::TICK_ID`]);
//!   the loop runs in `idle`, polling the UART, and the run is deterministic.
//! - **real time**: the start frame [`REALTIME_ID`] starts SysTick's
//!   exception at the loop's rate, and each tick is an RTIC hardware task
//!   bound to SysTick, as on a board whose drives send on their own clocks.
//!   The UART's receive interrupt puts each byte into a ring ([`RxRing`]);
//!   the tick takes every frame in it, runs the loop and sends its answer,
//!   as the `stm32f446` board drains bxCAN's FIFO; `idle` sleeps (WFI).
//!
//! At the end it prints its report over semihosting and exits QEMU: status
//! 0 when the run finished, 1 when supervision stopped it.
#![no_std]
#![no_main]

// The vector table and reset handler.
use cortex_m_rt as _;
use panic_semihosting as _;

/// What RTIC needs of a device crate (mps2-an386 has no PAC): the NVIC's
/// priority bits and the interrupt numbers it may bind. This board binds
/// none; its loop runs in `idle`.
pub mod mps2 {
    /// The Cortex-M4 in QEMU implements 3 priority bits.
    pub const NVIC_PRIO_BITS: u8 = 3;

    /// The board's interrupts RTIC may name (UART0's receive line; having
    /// no device crate to give it a vector, its handler is cortex-m-rt's
    /// `DefaultHandler`, see [`crate::DefaultHandler`]).
    #[derive(Clone, Copy, Debug)]
    #[repr(u16)]
    pub enum Interrupt {
        /// CMSDK UART0 receive.
        UART0RX = 0,
    }

    // SAFETY: the numbers are the board's (QEMU hw/arm/mps2.c: UART0 RX is IRQ 0).
    unsafe impl cortex_m::interrupt::InterruptNumber for Interrupt {
        fn number(self) -> u16 {
            self as u16
        }
    }
}

/// The CMSDK APB UART (QEMU's `cmsdk-apb-uart`), polled.
pub struct Uart {
    base: usize,
}

impl Uart {
    const DATA: usize = 0x00;
    const STATE: usize = 0x04;
    const CTRL: usize = 0x08;
    const INTSTATUS: usize = 0x0C;
    const BAUDDIV: usize = 0x10;
    const TX_FULL: u32 = 1 << 0;
    const RX_FULL: u32 = 1 << 1;
    const RX_INTEN: u32 = 1 << 3;
    const RX_INT: u32 = 1 << 1;

    /// UART0, transmitter and receiver enabled.
    fn uart0() -> Self {
        let u = Uart { base: 0x4000_4000 };
        u.set(Self::BAUDDIV, 16); // the smallest the block accepts
        u.set(Self::CTRL, 0b11);
        u
    }

    /// UART0 as it is, without touching its set-up: the receive
    /// interrupt's handle, and the real-time tick's transmitter.
    fn uart0_again() -> Self {
        Uart { base: 0x4000_4000 }
    }

    /// Raises the receive interrupt at each byte received.
    fn listen_rx(&self) {
        self.set(Self::CTRL, self.get(Self::CTRL) | Self::RX_INTEN);
    }

    /// Clears the receive interrupt (write one to clear).
    fn clear_rx(&self) {
        self.set(Self::INTSTATUS, Self::RX_INT);
    }

    fn get(&self, reg: usize) -> u32 {
        // SAFETY: a register of the UART block, which only this struct uses.
        unsafe { core::ptr::read_volatile((self.base + reg) as *const u32) }
    }

    fn set(&self, reg: usize, v: u32) {
        // SAFETY: as in `get`.
        unsafe { core::ptr::write_volatile((self.base + reg) as *mut u32, v) }
    }
}

impl embedded_hal_nb::serial::ErrorType for Uart {
    type Error = core::convert::Infallible;
}

impl embedded_hal_nb::serial::Read<u8> for Uart {
    fn read(&mut self) -> nb::Result<u8, Self::Error> {
        if self.get(Self::STATE) & Self::RX_FULL == 0 {
            return Err(nb::Error::WouldBlock);
        }
        Ok(self.get(Self::DATA) as u8)
    }
}

impl embedded_hal_nb::serial::Write<u8> for Uart {
    fn write(&mut self, b: u8) -> nb::Result<(), Self::Error> {
        if self.get(Self::STATE) & Self::TX_FULL != 0 {
            return Err(nb::Error::WouldBlock);
        }
        self.set(Self::DATA, b as u32);
        Ok(())
    }

    fn flush(&mut self) -> nb::Result<(), Self::Error> {
        Ok(())
    }
}

use core::sync::atomic::{AtomicU32, AtomicU8, AtomicUsize, Ordering};

/// SysTick's clock on mps2-an386: the 25 MHz system clock.
const SYSTICK_HZ: u32 = 25_000_000;

/// The frame that starts the real-time mode: an extended id beside the
/// lockstep tick's, no data. Frames before it are taken in as feedback;
/// the first SysTick tick comes one period after it.
pub const REALTIME_ID: u32 = 0x1DD_0001;

/// Whether `frame` is the real-time start frame.
fn is_realtime_start(frame: &ddmr_core::can::Frame) -> bool {
    use ddmr_core::can::{ExtendedId, Id};
    matches!(frame.id(), Id::Extended(e) if e == ExtendedId::new(REALTIME_ID).unwrap())
        && frame.dlc() == 0
}

/// The bytes the UART received in real time, from its interrupt (the one
/// producer) to the tick task (the one consumer): a ring of atomics, so
/// neither masks the other. QEMU's UART holds one byte and the host's socket
/// the rest until it is read, so the interrupt reads every byte as it comes.
pub struct RxRing {
    buf: [AtomicU8; RX_RING],
    head: AtomicUsize,
    tail: AtomicUsize,
    /// Bytes lost to a full ring (a tick that never came).
    lost: AtomicU32,
}

/// Bytes the ring holds: many periods' feedback (a period's is about 70).
const RX_RING: usize = 2048;

#[allow(clippy::declare_interior_mutable_const)] // each element is its own atomic
const ZERO: AtomicU8 = AtomicU8::new(0);
static RX: RxRing = RxRing {
    buf: [ZERO; RX_RING],
    head: AtomicUsize::new(0),
    tail: AtomicUsize::new(0),
    lost: AtomicU32::new(0),
};

impl RxRing {
    /// The producer's side: one byte in (or counted lost when full).
    fn push(&self, b: u8) {
        let h = self.head.load(Ordering::Relaxed);
        if h.wrapping_sub(self.tail.load(Ordering::Acquire)) >= RX_RING {
            self.lost.fetch_add(1, Ordering::Relaxed);
            return;
        }
        self.buf[h % RX_RING].store(b, Ordering::Relaxed);
        self.head.store(h.wrapping_add(1), Ordering::Release);
    }

    /// The consumer's side: the oldest byte, if any.
    fn pop(&self) -> Option<u8> {
        let t = self.tail.load(Ordering::Relaxed);
        if t == self.head.load(Ordering::Acquire) {
            return None;
        }
        let b = self.buf[t % RX_RING].load(Ordering::Relaxed);
        self.tail.store(t.wrapping_add(1), Ordering::Release);
        Some(b)
    }
}

/// The real-time tick's serial port: reads what the interrupt put in the
/// ring, writes to the UART's transmitter.
pub struct RingPort {
    tx: Uart,
}

impl embedded_hal_nb::serial::ErrorType for RingPort {
    type Error = core::convert::Infallible;
}

impl embedded_hal_nb::serial::Read<u8> for RingPort {
    fn read(&mut self) -> nb::Result<u8, Self::Error> {
        RX.pop().ok_or(nb::Error::WouldBlock)
    }
}

impl embedded_hal_nb::serial::Write<u8> for RingPort {
    fn write(&mut self, b: u8) -> nb::Result<(), Self::Error> {
        embedded_hal_nb::serial::Write::write(&mut self.tx, b)
    }

    fn flush(&mut self) -> nb::Result<(), Self::Error> {
        Ok(())
    }
}

/// UART0's receive interrupt (IRQ 0), the only one the board enables; any
/// other interrupt is a fault. The flag is cleared before the buffer is
/// read, so a byte that lands meanwhile raises it again.
#[cortex_m_rt::exception]
unsafe fn DefaultHandler(irqn: i16) {
    if irqn != mps2::Interrupt::UART0RX as i16 {
        panic!("unexpected interrupt {irqn}");
    }
    let uart = Uart::uart0_again();
    uart.clear_rx();
    while let Ok(b) = embedded_hal_nb::serial::Read::read(&mut Uart::uart0_again()) {
        RX.push(b);
    }
}

/// Why the real-time run ended, set by the SysTick task for `idle` to
/// report: [`NOT_DONE`] while it runs, else a `Fault` as `u8`.
static DONE: AtomicU8 = AtomicU8::new(NOT_DONE);
const NOT_DONE: u8 = u8::MAX;

/// What the real-time ticks measured, in SysTick counts (25 MHz).
#[derive(Default, Clone, Copy)]
pub struct Timing {
    /// The ticks' compute (the wheel loop's `tick`), summed and the largest.
    compute_sum: u64,
    compute_max: u32,
    /// From SysTick's wrap to the tick task's start, summed and the largest:
    /// the tick's latency, its period jitter as the firmware sees it.
    late_sum: u64,
    late_max: u32,
    /// Ticks that ended after the next wrap (the next tick then starts late).
    overruns: u32,
}

/// Bytes of stack ever used: cortex-m-rt's `paint-stack` filled it with
/// 0xCCCC_CCCC at reset; the lowest word changed since is the high-water mark.
fn stack_high_water() -> usize {
    extern "C" {
        static _stack_start: u32;
        static _stack_end: u32;
    }
    let (top, bottom) = (
        core::ptr::addr_of!(_stack_start) as usize,
        core::ptr::addr_of!(_stack_end) as usize,
    );
    let mut a = bottom;
    // SAFETY: every word in [bottom, top) is RAM of the stack region.
    while a < top && unsafe { core::ptr::read_volatile(a as *const u32) } == 0xCCCC_CCCC {
        a += 4;
    }
    top - a
}

#[rtic::app(device = crate::mps2, peripherals = false)]
mod app {
    use super::{
        is_realtime_start, stack_high_water, RingPort, Timing, Uart, DONE, NOT_DONE, RX, SYSTICK_HZ,
    };
    use core::sync::atomic::Ordering;
    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::{NVIC, SCB, SYST};
    use cortex_m_semihosting::{debug, hprintln};
    use ddmr_core::Pose;
    use ddmr_fw::config;
    use ddmr_fw::slcan::Slcan;
    use ddmr_fw::wheel_loop::{is_tick, Decision, Fault, WheelLoop};
    use embedded_can::nb::Can;

    #[shared]
    struct Shared {
        wheel_loop: WheelLoop,
        timing: Timing,
    }

    #[local]
    struct Local {
        syst: SYST,
        can: Slcan<Uart>,
        ring: Slcan<RingPort>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        // SysTick on the core clock, wrapping every period of the loop: it
        // times each tick's compute, and in real time its exception is the
        // tick. (Set here once: QEMU 7.2 did not always restart a running
        // SysTick from a new reload value, and the first real-time tick then
        // came one old period, 0.67 s, late.)
        let mut syst = cx.core.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(reload());
        syst.clear_current();
        syst.enable_counter();
        let (x, y, th) = config::START;
        let wheel_loop = WheelLoop::new(Pose::new(x, y, th)).expect("the configuration is valid");
        hprintln!(
            "ddmr-fw config wheel_radius={:?} half_track={:?} max_wheel_speed={:?} gear_ratio={:?} right={}/{} left={}/{} rate={:?} steps={} start={:?},{:?},{:?} law={} reference={}",
            config::WHEEL_RADIUS,
            config::HALF_TRACK,
            config::MAX_WHEEL_SPEED.unwrap_or(f64::INFINITY),
            config::GEAR_RATIO,
            config::RIGHT.0,
            config::RIGHT.1,
            config::LEFT.0,
            config::LEFT.1,
            config::RATE,
            config::steps(),
            x,
            y,
            th,
            config::LAW,
            config::REFERENCE,
        );
        (
            Shared {
                wheel_loop,
                timing: Timing::default(),
            },
            Local {
                syst,
                can: Slcan::new(Uart::uart0()),
                ring: Slcan::new(RingPort {
                    tx: Uart::uart0_again(),
                }),
            },
        )
    }

    /// Arms both axes, then takes in frames: the first lockstep tick runs
    /// the lockstep loop here; the real-time start frame hands the loop to
    /// the SysTick task and sleeps until it ends (see the module's docs).
    #[idle(local = [syst, can], shared = [wheel_loop, timing])]
    fn idle(mut cx: idle::Context) -> ! {
        let can = cx.local.can;
        cx.shared.wheel_loop.lock(|lp| {
            let arm = lp.arm().expect("the arm frames encode");
            let _ = lp.send(can, &arm);
        });
        let (mut ticks_sum, mut ticks_max) = (0u64, 0u32);
        let mut realtime = false;
        let fault = loop {
            let frame = match can.receive() {
                Ok(f) => f,
                Err(nb::Error::WouldBlock) => continue,
                Err(nb::Error::Other(_)) => {
                    cx.shared.wheel_loop.lock(|lp| lp.counters.malformed += 1);
                    continue;
                }
            };
            if is_realtime_start(&frame) {
                realtime = true;
                start_ticks(cx.local.syst);
                break wait_for_the_end();
            }
            if !is_tick(&frame) {
                cx.shared.wheel_loop.lock(|lp| lp.on_frame(&frame));
                continue;
            }
            let (spent, stop) = cx.shared.wheel_loop.lock(|lp| {
                let t0 = SYST::get_current();
                let decision = lp.tick();
                let spent = elapsed(t0, SYST::get_current());
                let stop = match decision {
                    Ok(Decision::Run(cmds)) => {
                        let _ = lp.send(can, &cmds);
                        None
                    }
                    Ok(Decision::Stop(fault, frames)) => {
                        let _ = lp.send(can, &frames);
                        Some(fault)
                    }
                    Err(_) => Some(Fault::Controller),
                };
                (spent, stop)
            });
            ticks_sum += spent as u64;
            ticks_max = ticks_max.max(spent);
            if let Some(fault) = stop {
                break fault;
            }
        };
        let c = cx.shared.wheel_loop.lock(|lp| lp.counters);
        let t = cx.shared.timing.lock(|t| *t);
        if realtime {
            (ticks_sum, ticks_max) = (t.compute_sum, t.compute_max);
        }
        hprintln!(
            "ddmr-fw end fault={} node={} ticks={} rx={} tx={} malformed={} stale={} stack={} step_systick_sum={} step_systick_max={} systick_hz={} realtime={} overruns={} late_systick_sum={} late_systick_max={} rx_lost={}",
            fault as u8,
            c.fault_node.map_or(-1, i16::from),
            c.ticks,
            c.rx,
            c.tx,
            c.malformed,
            c.stale,
            stack_high_water(),
            ticks_sum,
            ticks_max,
            SYSTICK_HZ,
            realtime as u8,
            t.overruns,
            t.late_sum,
            t.late_max,
            RX.lost.load(Ordering::Relaxed),
        );
        debug::exit(if fault == Fault::Finished {
            debug::EXIT_SUCCESS
        } else {
            debug::EXIT_FAILURE
        });
        loop {
            cortex_m::asm::wfi();
        }
    }

    /// SysTick's reload value for one period of the loop.
    fn reload() -> u32 {
        (SYSTICK_HZ as f64 / config::RATE) as u32 - 1
    }

    /// SysTick counts from `t0` to `t1`, both read within one period: it
    /// counts down, and past a wrap restarts at [`reload`].
    fn elapsed(t0: u32, t1: u32) -> u32 {
        if t1 <= t0 {
            t0 - t1
        } else {
            t0 + reload() + 1 - t1
        }
    }

    /// The real-time mode: SysTick's exception (the tick task) on, the
    /// first tick at its next wrap (within a period), and the UART's bytes
    /// to the ring from its receive interrupt. A byte that came before the
    /// interrupt was on is fetched by pending the interrupt once.
    fn start_ticks(syst: &mut SYST) {
        let uart = Uart::uart0_again();
        uart.clear_rx();
        uart.listen_rx();
        // SAFETY: the interrupt's handler (DefaultHandler) only moves bytes
        // into the ring, which nothing else fills.
        unsafe { NVIC::unmask(crate::mps2::Interrupt::UART0RX) };
        NVIC::pend(crate::mps2::Interrupt::UART0RX);
        syst.enable_interrupt();
        syst.enable_counter();
    }

    /// Sleeps until the SysTick task has stopped the run, then 0.2 s more
    /// for what still arrives, so that QEMU's socket closes with nothing
    /// unread and the host reads the stop frames before it is reset.
    /// Nothing here masks an interrupt.
    fn wait_for_the_end() -> Fault {
        let fault = loop {
            match DONE.load(Ordering::Acquire) {
                NOT_DONE => cortex_m::asm::wfi(),
                status => break Fault::from_status(status).unwrap_or(Fault::Controller),
            }
        };
        // SysTick still wraps every period, its exception off.
        // SAFETY: reading CSR (its COUNTFLAG) has no effect but clearing it.
        let wrapped = || unsafe { (*SYST::PTR).csr.read() } & (1 << 16) != 0;
        let mut wraps = 0;
        while wraps < (config::RATE / 5.0) as u32 {
            while RX.pop().is_some() {}
            if wrapped() {
                wraps += 1;
            }
        }
        fault
    }

    /// One real-time period: every frame received since the last tick goes
    /// to the loop, then the loop's answer goes out. After a stop, SysTick's
    /// exception is off and `idle` reports.
    #[task(binds = SysTick, local = [ring], shared = [wheel_loop, timing], priority = 1)]
    fn tick(cx: tick::Context) {
        let reload = reload();
        let late = reload - SYST::get_current().min(reload);
        let ring = cx.local.ring;
        (cx.shared.wheel_loop, cx.shared.timing).lock(|lp, timing| {
            loop {
                match ring.receive() {
                    Ok(f) => lp.on_frame(&f),
                    Err(nb::Error::WouldBlock) => break,
                    Err(nb::Error::Other(_)) => lp.counters.malformed += 1,
                }
            }
            let t0 = SYST::get_current();
            let decision = lp.tick();
            let spent = elapsed(t0, SYST::get_current());
            let stop = match decision {
                Ok(Decision::Run(cmds)) => {
                    let _ = lp.send(ring, &cmds);
                    None
                }
                Ok(Decision::Stop(fault, frames)) => {
                    let _ = lp.send(ring, &frames);
                    Some(fault)
                }
                Err(_) => Some(Fault::Controller),
            };
            timing.compute_sum += spent as u64;
            timing.compute_max = timing.compute_max.max(spent);
            timing.late_sum += late as u64;
            timing.late_max = timing.late_max.max(late);
            if let Some(fault) = stop {
                // SAFETY: only TICKINT changes; idle no longer writes SysTick.
                unsafe { (*SYST::PTR).csr.modify(|v| v & !0b10) };
                SCB::clear_pendst();
                DONE.store(fault as u8, Ordering::Release);
            } else if SCB::is_pendst_pending() {
                timing.overruns += 1;
            }
        });
    }
}
