//! The `stm32f446` board: an STM32F446 (e.g. NUCLEO-F446RE) at 180 MHz with
//! a CAN transceiver on bxCAN1 (PB8 = CAN1_RX, PB9 = CAN1_TX).
//!
//! The tick is TIM2's update interrupt at the loop rate, an RTIC hardware
//! task; each tick drains the receive FIFO into the loop, runs it and sends
//! its answer. The CAN bit rate is 250 kbit/s, ODrive's default. Nothing
//! here emulates bxCAN, so this board is only built by the test command;
//! docs/firmware.md says how to flash and wire it.
#![no_std]
#![no_main]

// The vector table comes from the device crate (its `rt` feature); a panic
// halts the core (no debugger to print to on a robot).
use panic_halt as _;

/// bxCAN's bit timing for 250 kbit/s from APB1 at 45 MHz: prescaler 12
/// (3.75 MHz, 15 time quanta a bit), TS1 = 12, TS2 = 2, SJW = 1; the sample
/// point at 13/15 = 87 % (CiA 301 recommends 87.5 %). The register holds
/// each field less one: (SJW−1)<<24 | (TS2−1)<<20 | (TS1−1)<<16 | (BRP−1).
const BTR_250K_AT_45MHZ: u32 = (1 << 20) | (11 << 16) | 11;
/// APB1's clock, which [`BTR_250K_AT_45MHZ`] assumes.
const PCLK1_HZ: u32 = 45_000_000;

#[rtic::app(device = stm32f4xx_hal::pac)]
mod app {
    use super::{BTR_250K_AT_45MHZ, PCLK1_HZ};
    use bxcan::filter::Mask32;
    use bxcan::Fifo;
    use ddmr_core::Pose;
    use ddmr_fw::config;
    use ddmr_fw::wheel_loop::{convert, Decision, WheelLoop};
    use stm32f4xx_hal::can::Can;
    use stm32f4xx_hal::pac;
    use stm32f4xx_hal::prelude::*;
    use stm32f4xx_hal::rcc::Config;
    use stm32f4xx_hal::timer::{CounterHz, Event, Flag};

    #[shared]
    struct Shared {}

    #[local]
    struct Local {
        wheel_loop: WheelLoop,
        can: bxcan::Can<Can<pac::CAN1>>,
        timer: CounterHz<pac::TIM2>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let dp = cx.device;
        let mut rcc = dp
            .RCC
            .freeze(Config::hse(8.MHz()).sysclk(180.MHz()).pclk1(PCLK1_HZ.Hz()));
        assert_eq!(
            rcc.clocks.pclk1().raw(),
            PCLK1_HZ,
            "CAN bit timing assumes APB1 at 45 MHz"
        );
        let gpiob = dp.GPIOB.split(&mut rcc);
        let can = dp.CAN1.can((gpiob.pb9, gpiob.pb8), &mut rcc);
        let mut can = bxcan::Can::builder(can)
            .set_bit_timing(BTR_250K_AT_45MHZ)
            .enable();
        can.modify_filters()
            .enable_bank(0, Fifo::Fifo0, Mask32::accept_all());

        let (x, y, th) = config::START;
        let mut wheel_loop =
            WheelLoop::new(Pose::new(x, y, th)).expect("the configuration is valid");
        let arm = wheel_loop.arm().expect("the arm frames encode");
        let _ = wheel_loop.send(&mut can, &arm);

        let mut timer = dp.TIM2.counter_hz(&mut rcc);
        timer
            .start((config::RATE as u32).Hz())
            .expect("the loop rate is a valid timer rate");
        timer.listen(Event::Update);
        (
            Shared {},
            Local {
                wheel_loop,
                can,
                timer,
            },
        )
    }

    /// One period: every frame received since the last tick goes to the
    /// loop, then the loop's answer goes out. After a stop the timer stops.
    #[task(binds = TIM2, local = [wheel_loop, can, timer], priority = 1)]
    fn tick(cx: tick::Context) {
        let (lp, can, timer) = (cx.local.wheel_loop, cx.local.can, cx.local.timer);
        timer.clear_flags(Flag::Update);
        loop {
            match can.receive() {
                Ok(f) => {
                    if let Some(f) = convert::<_, ddmr_core::can::Frame>(&f) {
                        lp.on_frame(&f);
                    }
                }
                Err(nb::Error::WouldBlock) => break,
                // A FIFO overrun lost frames; supervision sees what is missing.
                Err(nb::Error::Other(_)) => lp.counters.malformed += 1,
            }
        }
        match lp.tick() {
            Ok(Decision::Run(cmds)) => {
                let _ = lp.send(can, &cmds);
            }
            Ok(Decision::Stop(_, frames)) => {
                let _ = lp.send(can, &frames);
                timer.unlisten(Event::Update);
            }
            Err(_) => timer.unlisten(Event::Update),
        }
    }
}
