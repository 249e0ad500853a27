//! Gives cortex-m-rt's `link.x` the board's memory map as `memory.x` in
//! `OUT_DIR` (`memory-stm32f446.x` with the `stm32f446` feature, else
//! `memory-qemu.x`, QEMU's mps2-an386), and `src/config.rs` its generated configuration as
//! `config.rs`: the file `DDMR_FW_CONFIG` names (`ddmr firmware build`
//! writes one from a robot file), else `src/default_config.rs`.
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let map = if std::env::var_os("CARGO_FEATURE_STM32F446").is_some() {
        "memory-stm32f446.x"
    } else {
        // Not `memory.x`: the linker looks in the crate's folder before the
        // search path, so a map of that name there would win for every board
        // (it did: the STM32 ELF was linked at the QEMU board's address 0).
        "memory-qemu.x"
    };
    std::fs::copy(dir.join(map), out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-qemu.x");
    println!("cargo:rerun-if-changed=memory-stm32f446.x");

    println!("cargo:rerun-if-env-changed=DDMR_FW_CONFIG");
    let config = match std::env::var_os("DDMR_FW_CONFIG") {
        Some(path) if !path.is_empty() => PathBuf::from(path),
        _ => dir.join("src").join("default_config.rs"),
    };
    println!("cargo:rerun-if-changed={}", config.display());
    if let Err(e) = std::fs::copy(&config, out.join("config.rs")) {
        panic!("cannot read the configuration {}: {e}", config.display());
    }
}
