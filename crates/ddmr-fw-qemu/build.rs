//! Puts `memory.x` (QEMU mps2-an386's memory map, read by cortex-m-rt's
//! `link.x`) where the linker finds it.
fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap();
    println!("cargo:rustc-link-search={dir}");
    println!("cargo:rerun-if-changed=memory.x");
}
