//! The `hexdom` binary: see `hexdom --help`.

fn main() {
    match hexdom::cli::run() {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {}", hexdom::error_text(&e));
            std::process::exit(1);
        }
    }
}
