//! The `holecomp` command line: parses arguments, calls the library, maps errors to exit
//! codes (0 done, 1 refused or failed with nothing written, 2 usage error).

mod cli;

fn main() {
    std::process::exit(cli::main());
}
