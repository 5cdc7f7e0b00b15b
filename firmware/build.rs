//! Puts memory.x on the linker search path and relinks when it changes;
//! sets `cfg(envelope)` (see src/main.rs).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // The envelope checks (and the embedded file) are compiled unless the
    // `baseline` (no core code) or `no-envelope` feature is on.
    println!("cargo::rustc-check-cfg=cfg(envelope)");
    if env::var_os("CARGO_FEATURE_BASELINE").is_none()
        && env::var_os("CARGO_FEATURE_NO_ENVELOPE").is_none()
    {
        println!("cargo:rustc-cfg=envelope");
    }
    println!("cargo:rerun-if-changed=data/envelope.bin");
}
