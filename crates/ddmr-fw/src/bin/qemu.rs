//! The `qemu` board: QEMU's mps2-an386 (Cortex-M4F, 25 MHz).
//!
//! CAN is SLCAN text on the CMSDK APB UART0 (0x4000_4000), which QEMU puts
//! on a host socket (`-serial tcp:…` or a chardev with `nodelay=on`) where
//! python-can's `slcan` interface reads it. The tick is the emulator's
//! lockstep frame ([`ddmr_fw::wheel_loop::TICK_ID`]), so the run is
//! deterministic. At the end it prints its report over semihosting and
//! exits QEMU: status 0 when the run finished, 1 when supervision stopped it.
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

    /// The board's interrupts RTIC may name (UART0's receive line).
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
    const BAUDDIV: usize = 0x10;
    const TX_FULL: u32 = 1 << 0;
    const RX_FULL: u32 = 1 << 1;

    /// UART0, transmitter and receiver enabled.
    fn uart0() -> Self {
        let u = Uart { base: 0x4000_4000 };
        u.set(Self::BAUDDIV, 16); // the smallest the block accepts
        u.set(Self::CTRL, 0b11);
        u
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

/// SysTick's clock on mps2-an386: the 25 MHz system clock.
const SYSTICK_HZ: u32 = 25_000_000;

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
    use super::{stack_high_water, Uart, SYSTICK_HZ};
    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::SYST;
    use cortex_m_semihosting::{debug, hprintln};
    use ddmr_core::Pose;
    use ddmr_fw::config;
    use ddmr_fw::slcan::Slcan;
    use ddmr_fw::wheel_loop::{is_tick, Decision, Fault, WheelLoop};
    use embedded_can::nb::Can;

    #[shared]
    struct Shared {}

    #[local]
    struct Local {
        wheel_loop: WheelLoop,
        can: Slcan<Uart>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        // SysTick free-running on the core clock: the compute time of a tick.
        let mut syst = cx.core.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00FF_FFFF);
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
            Shared {},
            Local {
                wheel_loop,
                can: Slcan::new(Uart::uart0()),
            },
        )
    }

    /// Arms both axes, then runs a tick at each lockstep frame until the
    /// run ends or supervision stops it.
    #[idle(local = [wheel_loop, can])]
    fn idle(cx: idle::Context) -> ! {
        let (lp, can) = (cx.local.wheel_loop, cx.local.can);
        let arm = lp.arm().expect("the arm frames encode");
        let _ = lp.send(can, &arm);
        let (mut ticks_sum, mut ticks_max) = (0u64, 0u32);
        let fault = loop {
            let frame = match can.receive() {
                Ok(f) => f,
                Err(nb::Error::WouldBlock) => continue,
                Err(nb::Error::Other(_)) => {
                    lp.counters.malformed += 1;
                    continue;
                }
            };
            if !is_tick(&frame) {
                lp.on_frame(&frame);
                continue;
            }
            let t0 = SYST::get_current();
            let decision = lp.tick();
            // SysTick counts down, 24 bits; a tick lasts far less than a wrap.
            let spent = t0.wrapping_sub(SYST::get_current()) & 0x00FF_FFFF;
            ticks_sum += spent as u64;
            ticks_max = ticks_max.max(spent);
            match decision {
                Ok(Decision::Run(cmds)) => {
                    let _ = lp.send(can, &cmds);
                }
                Ok(Decision::Stop(fault, frames)) => {
                    let _ = lp.send(can, &frames);
                    break fault;
                }
                Err(_) => break Fault::Controller,
            }
        };
        let c = lp.counters;
        hprintln!(
            "ddmr-fw end fault={} ticks={} rx={} tx={} malformed={} stack={} step_systick_sum={} step_systick_max={} systick_hz={}",
            fault as u8,
            c.ticks,
            c.rx,
            c.tx,
            c.malformed,
            stack_high_water(),
            ticks_sum,
            ticks_max,
            SYSTICK_HZ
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
}
