fn main() {
    std::process::exit(dps::cli::main());
}
