fn main() -> std::process::ExitCode {
    swarmfield::cli::main()
}
