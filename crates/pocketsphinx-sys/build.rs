//! Links the system PocketSphinx and SphinxBase (Debian: libpocketsphinx-dev, libsphinxbase-dev).
fn main() {
    println!("cargo:rustc-link-lib=dylib=pocketsphinx");
    println!("cargo:rustc-link-lib=dylib=sphinxbase");
    println!("cargo:rerun-if-changed=build.rs");
}
