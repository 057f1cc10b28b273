//! Compiles DAQP's C sources (from the `daqp` source distribution that
//! `scripts/bench-peers` downloads; `DAQP_SRC` names its `csrc` folder) and
//! the small shim `csrc/daqp_shim.c` that the benchmark binds.

use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-env-changed=DAQP_SRC");
    println!("cargo:rerun-if-changed=csrc/daqp_shim.c");
    let root = PathBuf::from(std::env::var("DAQP_SRC").unwrap_or_else(|_| {
        panic!("DAQP_SRC is not set: run scripts/bench-peers, which downloads DAQP and sets it")
    }));
    let src = root.join("src");
    let include = root.join("include");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&src)
        .unwrap_or_else(|e| panic!("DAQP_SRC={}: no src/ ({e})", root.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "c"))
        .collect();
    assert!(
        !files.is_empty(),
        "DAQP_SRC={}: src/ has no C files",
        root.display()
    );
    files.sort();
    files.push(PathBuf::from("csrc/daqp_shim.c"));
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    cc::Build::new()
        .files(&files)
        .include(&include)
        .opt_level(3)
        // the flags of DAQP's own Python build (its setup.py), less PROFILING,
        // which would time every solve
        .flag("-fassociative-math")
        .flag("-fno-signed-zeros")
        .flag("-fno-trapping-math")
        .warnings(false)
        .compile("daqp");
}
