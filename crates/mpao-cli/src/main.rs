mod app;
mod cli;

fn main() {
    quiet_broken_pipe();
    let cli = cli::parse();
    match cli::run(cli) {
        Ok(exit) => std::process::exit(exit.code()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

/// Output piped into a reader that stops early (`mpao robot info --json | head`) ends mpao
/// quietly with the shell's SIGPIPE status, as other command-line tools do, instead of a panic
/// from `println!`.
fn quiet_broken_pipe() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        previous(info)
    }));
}
