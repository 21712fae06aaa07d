use clap::Parser;
use uav_planner::cli::{Cli, Command, run_coordinate, run_plan, run_reproduce};

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Some(Command::Plan(args)) => run_plan(&args),
        Some(Command::Coordinate(args)) => run_coordinate(&args),
        Some(Command::Reproduce { out }) => run_reproduce(&out),
        Some(Command::Serve(args)) => uav_planner::service::serve(*args),
        Some(Command::Healthcheck { listen }) => uav_planner::service::healthcheck(listen),
        Some(Command::Openapi) => {
            print!("{}", uav_planner::service::api::openapi_yaml());
            Ok(())
        }
        None => uav_planner::service::serve(cli.serve),
    };
    match outcome {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            if let Some(stop) = e.downcast_ref::<uav_planner::cli::progress::Interrupted>() {
                eprintln!("{stop}");
                return std::process::ExitCode::from(uav_planner::cli::progress::EXIT_INTERRUPTED);
            }
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
