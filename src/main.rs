use clap::Parser;
use uav_planner::cli::{Cli, Command, run_coordinate, run_plan, run_reproduce};

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Some(Command::Plan(args)) => run_plan(&args),
        Some(Command::Coordinate { request }) => run_coordinate(&request),
        Some(Command::Reproduce { out }) => run_reproduce(&out),
        None => Err(anyhow::anyhow!("the HTTP service is not built yet; use `plan` or `coordinate`")),
    };
    match outcome {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
