//! Finds ViSP 3.5 with pkg-config, compiles the C++ shim in `../cpp` and generates its bindings.
//!
//! Overrides: `VISP_PKG_CONFIG_NAME` (default `visp`) names the pkg-config package, for a
//! ViSP installed under another name; `PKG_CONFIG_PATH` finds a ViSP built from source.
//! `VISP_SYS_SANITIZE=address` builds the shim with AddressSanitizer and links GCC's runtime
//! (`scripts/asan.sh`: the runtime must then be preloaded, it has to come first).

use std::env;
use std::path::PathBuf;

const MIN_VERSION: &str = "3.5.0";
const MAX_VERSION: &str = "3.6.0";

fn main() {
    let package = env::var("VISP_PKG_CONFIG_NAME").unwrap_or_else(|_| "visp".to_owned());
    println!("cargo:rerun-if-env-changed=VISP_PKG_CONFIG_NAME");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    println!("cargo:rerun-if-env-changed=VISP_SYS_SANITIZE");
    let sanitize = match env::var("VISP_SYS_SANITIZE").as_deref() {
        Ok("address") => true,
        Ok("") | Err(_) => false,
        Ok(other) => {
            eprintln!("visp-sys: VISP_SYS_SANITIZE={other:?}: the only sanitizer supported is `address`");
            std::process::exit(1);
        }
    };

    // Probe without emitting link lines yet: the shim must come before ViSP on the link line.
    let visp =
        match pkg_config::Config::new().range_version(MIN_VERSION..MAX_VERSION).cargo_metadata(false).probe(&package) {
            Ok(library) => library,
            Err(error) => {
                eprintln!(
                    "visp-sys: ViSP {MIN_VERSION} (pkg-config package `{package}`, below {MAX_VERSION}) \
                 was not found: {error}\n\
                 On Debian 12 run `scripts/setup.sh` (it installs libvisp-dev), \
                 or set PKG_CONFIG_PATH to the folder holding visp.pc."
                );
                std::process::exit(1);
            }
        };

    let manifest = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let shim_dir = manifest.join("..").join("cpp");
    let header = shim_dir.join("visp_shim.h");
    let sources = ["tracker.cpp", "pose.cpp", "servo.cpp", "afma6.cpp", "quadprog.cpp", "dot.cpp", "handoff.cpp"];

    let mut build = cc::Build::new();
    build
        .cpp(true)
        // ViSP's .pc asks for these; the pkg-config crate does not pass cflags on. Its headers
        // do not compile as C++20: pin C++17.
        .std("c++17")
        .flag("-fopenmp")
        .flag_if_supported("-Wno-deprecated-copy")
        .flag_if_supported("-Wno-deprecated-declarations")
        .flag_if_supported("-Wno-unused-parameter")
        .include(&shim_dir);
    if sanitize {
        build.flag("-fsanitize=address").flag("-fno-omit-frame-pointer");
    }
    for path in &visp.include_paths {
        build.include(path);
    }
    for (name, value) in &visp.defines {
        build.define(name, value.as_deref());
    }
    for source in sources {
        let path = shim_dir.join(source);
        println!("cargo:rerun-if-changed={}", path.display());
        build.file(path);
    }
    println!("cargo:rerun-if-changed={}", header.display());
    println!("cargo:rerun-if-changed={}", shim_dir.join("shim_common.hpp").display());
    build.compile("visp_shim");

    for path in &visp.link_paths {
        println!("cargo:rustc-link-search=native={}", path.display());
    }
    for lib in &visp.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
    if sanitize {
        println!("cargo:rustc-link-lib=asan");
    }
    println!("cargo:rustc-link-lib=gomp");
    println!("cargo:rustc-link-lib=stdc++");
    println!("cargo:root={}", shim_dir.display());
    println!("cargo:version={}", visp.version);

    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .allowlist_function("vs_.*")
        .allowlist_type("vs_.*")
        .allowlist_var("VS_.*")
        .rustified_enum("vs_kind|vs_interaction")
        .derive_default(true)
        .layout_tests(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .unwrap_or_else(|error| {
            eprintln!("visp-sys: bindgen failed on {}: {error}", header.display());
            std::process::exit(1);
        });
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("bindings.rs");
    bindings.write_to_file(&out).unwrap_or_else(|error| {
        eprintln!("visp-sys: cannot write {}: {error}", out.display());
        std::process::exit(1);
    });
}
