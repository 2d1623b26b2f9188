//! The `radiosity` command: flags and glue over the `radiosity` library.

mod alloc;
mod args;
mod cmd;
mod config;
mod dist;
mod load;
mod progress;

use clap::Parser;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

fn main() {
    let cli = args::Cli::parse();
    let threads = match &cli.command {
        args::Command::Render(a) => a.solve.threads,
        args::Command::Export(a) => a.solve.threads,
        args::Command::Solve(a) => a.solve.threads,
        args::Command::Bench(a) => a.threads,
        args::Command::Inspect(_) => None,
        args::Command::Viewfactors(a) => a.vf.threads,
        args::Command::Heat(a) => a.vf.threads,
        args::Command::Photometry(a) => a.solve.threads,
        args::Command::Report(a) => a.solve.threads,
    };
    if let Some(n) = threads {
        if n == 0 {
            eprintln!("error: --threads must be at least 1");
            std::process::exit(2);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot start {n} threads: {e}");
            std::process::exit(1);
        }
    }
    dist::start();
    // Under MPI, the commands that solve run on every rank (and ranks other than 0 end
    // after the solve); the others run on rank 0 alone.
    let distributed = matches!(
        cli.command,
        args::Command::Render(_)
            | args::Command::Export(_)
            | args::Command::Solve(_)
            | args::Command::Photometry(_)
            | args::Command::Report(_)
    );
    if !distributed {
        dist::end_unless_root();
    }
    let result = match &cli.command {
        args::Command::Render(a) => cmd::render::run(a),
        args::Command::Export(a) => cmd::export::run(a),
        args::Command::Solve(a) => cmd::solve::run(a),
        args::Command::Bench(a) => cmd::bench::run(a),
        args::Command::Inspect(a) => cmd::inspect::run(a),
        args::Command::Viewfactors(a) => cmd::viewfactors::run(a),
        args::Command::Heat(a) => cmd::heat::run(a),
        args::Command::Photometry(a) => cmd::photometry::run(a),
        args::Command::Report(a) => cmd::report::run(a),
    };
    if let Err(e) = result {
        // Broken pipes (output piped into `head`) are not failures.
        if let Some(io) = e.downcast_ref::<std::io::Error>() {
            if io.kind() == std::io::ErrorKind::BrokenPipe {
                dist::finish();
                std::process::exit(0);
            }
        }
        match dist::label() {
            Some(l) => eprintln!("error ({l}): {e:#}"),
            None => eprintln!("error: {e:#}"),
        }
        dist::fail(1);
    }
    dist::finish();
}
