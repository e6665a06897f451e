//! The `tvdenoise` command: a thin layer over the library.
mod cli;

fn main() {
    std::process::exit(cli::main());
}
