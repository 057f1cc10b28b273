//! Gives `libfhgpc.so` a soname carrying the ABI version and a version script
//! that exports only `fhgpc_` symbols.
fn main() {
    let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if target_os == "linux" {
        let dir = std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR");
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libfhgpc.so.1");
        println!("cargo:rustc-cdylib-link-arg=-Wl,--version-script={dir}/fhgpc.map");
        println!("cargo:rerun-if-changed=fhgpc.map");
    }
}
