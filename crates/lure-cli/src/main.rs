//! The `lure` command: analysis of nonlinear feedback loops (see CLI.md for the contract).

mod analyze;
mod branch;
mod design;
mod df;
mod equilibria;
mod fail;
mod forced;
mod linearise;
mod lyap;
mod output;
mod plant;
mod portrait;
mod roa;
mod sector;
mod simulate;
mod stdout_check;
mod vdot;

use clap::{Parser, Subcommand};
use fail::Failure;
use std::path::PathBuf;
use std::process::ExitCode;

/// Analysis of nonlinear feedback systems: describing functions and limit cycles, phase
/// planes, Lyapunov methods and absolute stability.
#[derive(Parser)]
#[command(name = "lure", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The linear part alone: poles, zeros, phase crossovers and real-axis crossings.
    Plant {
        /// Loop file (TOML) with a `[plant]` table.
        file: PathBuf,
        /// Upper frequency of the crossing search, rad/s.
        #[arg(long)]
        max_frequency: Option<f64>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// Describing function N(A) of one element, e.g. `relay(output=1, hysteresis=0.2)`.
    Df {
        /// The element, inline: kind(name=value, ...).
        element: String,
        /// Comma-separated amplitudes A > 0.
        #[arg(long, allow_hyphen_values = true)]
        amplitudes: String,
        /// analytic (default where a closed form exists) or numeric.
        #[arg(long)]
        method: Option<String>,
        /// A bias B: the dual-input describing function (mean and fundamental) for the input
        /// B + A sin(wt) of a memoryless element.
        #[arg(long, allow_hyphen_values = true)]
        bias: Option<f64>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// Describing-function analysis of a loop: every predicted limit cycle, its stability and
    /// the critical gain.
    Analyze {
        /// Loop file (TOML) with `[plant]` and `[nonlinearity]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write figures (nyquist.svg) into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Forced response to r = R sin(wt): describing-function solutions, jumps (jump
    /// resonance) and the exact forced orbits.
    Forced {
        /// Loop file (TOML) with `[plant]` and `[nonlinearity]`.
        file: PathBuf,
        /// The forcing amplitude R > 0.
        #[arg(long, allow_hyphen_values = true)]
        amplitude: String,
        /// W1,W2[,N]: N frequencies (default 200, at most 10000) from W1 to W2 rad/s, geometric.
        #[arg(long, allow_hyphen_values = true)]
        frequencies: String,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write figures (forced-response.svg) into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Also simulate a slowly increasing and a slowly decreasing frequency sweep of the loop.
        #[arg(long)]
        sweep: bool,
        /// The sweep's relative frequency change per forcing cycle (default 0.001; implies --sweep).
        #[arg(long, allow_hyphen_values = true)]
        sweep_rate: Option<String>,
    },
    /// Limit cycles of the loop K G over a range of gains: branches, folds, critical gain.
    Branch {
        /// Loop file (TOML) with `[plant]` and `[nonlinearity]`.
        file: PathBuf,
        /// K1,K2[,N]: N gains (default 50, at most 10000) from K1 to K2, geometric.
        #[arg(long, allow_hyphen_values = true)]
        gain: String,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write figures (branch.svg) into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Time response of the closed loop (r = 0) with event-exact switching.
    Simulate {
        /// Loop file (TOML), or a system file (`[system]` x1 ... xn) with `--x0`.
        file: PathBuf,
        /// End time, s (default: the file's `[simulation] t_end`, else 50).
        #[arg(long, allow_hyphen_values = true)]
        t_end: Option<f64>,
        /// Initial plant output y(0), derivatives 0 (default: `[simulation] y0`, else 0.1).
        #[arg(long, allow_hyphen_values = true)]
        y0: Option<f64>,
        /// Initial state x1,x2,...,xn of a system file (one value per state).
        #[arg(long, allow_hyphen_values = true)]
        x0: Option<String>,
        /// Sampling interval (default: `[simulation] dt`, else t_end/2000).
        #[arg(long, allow_hyphen_values = true)]
        dt: Option<f64>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write the response figure (SVG).
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Phase-plane analysis of a planar system: equilibria, their kinds, limit cycles.
    Portrait {
        /// System file (TOML) with `[system]` and optional `[window]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write the portrait (SVG).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Number of trajectories drawn.
        #[arg(long, default_value_t = 64)]
        trajectories: usize,
    },
    /// Solves the Lyapunov equation A'P + PA = -Q and tests P (Sylvester's criterion).
    Lyap {
        /// A by rows, e.g. '0,1;-2,-3'.
        #[arg(long, allow_hyphen_values = true)]
        a: String,
        /// Q by rows (symmetric; default the identity).
        #[arg(long, allow_hyphen_values = true)]
        q: Option<String>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// dV/dt along a planar system for a candidate V, and its sign on the window.
    Vdot {
        /// System file (TOML).
        file: PathBuf,
        /// The candidate V, an expression in x1, x2.
        #[arg(long, allow_hyphen_values = true)]
        v: String,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// Absolute stability: circle and Popov criteria for a sector, and the Hurwitz sector.
    Sector {
        /// Loop file (TOML).
        file: PathBuf,
        /// The sector K1,K2 (K2 may be inf); default: the element's own sector.
        #[arg(long, allow_hyphen_values = true)]
        sector: Option<String>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write circle.svg and popov.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Nonlinear design: sliding mode, anti-windup, relay autotuning, describing-function
    /// compensation.
    Design {
        #[command(subcommand)]
        method: DesignMethod,
    },
    /// Every equilibrium of an n-state system in its window, certified, with its eigenvalues
    /// and kind.
    Equilibria {
        /// System file (TOML) with `[system]` x1 ... xn and optional `[parameters]`,
        /// `[inputs]`, `[outputs]`, `[window]`, `[equilibria]`.
        file: PathBuf,
        /// Work budget: boxes examined (default: the file's `[equilibria] max_boxes`, else
        /// 50000; at most 2000000).
        #[arg(long)]
        max_boxes: Option<u64>,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// The linearisation A, B, C, D of an n-state system at a point: eigenvalues,
    /// controllability, observability, transfer function.
    Linearise {
        /// System file (TOML), as for `equilibria`.
        file: PathBuf,
        /// The point: every state, and inputs (default: their nominal values), e.g.
        /// `x1=0,x2=0,x3=0,u1=1`.
        #[arg(long, allow_hyphen_values = true)]
        at: String,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
    /// Certified region-of-attraction estimate {V <= c} of the origin (planar files and n-state
    /// files with n <= 4), or Krasovskii's test.
    Roa {
        /// System file (TOML), optionally with `[lyapunov] p = [[..],..]` (n x n).
        file: PathBuf,
        /// Krasovskii's test instead: V = f'f, J + J' negative definite on the window.
        #[arg(long)]
        krasovskii: bool,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum DesignMethod {
    /// Sliding-mode control u = -M sgn(s) (or sat(s/phi)) of a plant b0/P(s): reaching,
    /// sliding, chattering.
    Sliding {
        /// Design file (TOML) with `[plant]` and `[sliding]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write sliding-time.svg and sliding-phase.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// PI(D) step response through a saturated actuator: none, clamping, back-calculation.
    Antiwindup {
        /// Design file (TOML) with `[plant]`, `[controller]`, `[actuator]`, optional `[antiwindup]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write antiwindup.svg and antiwindup-u.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Relay-feedback autotuning: Ku and Tu estimated and exact, PID settings.
    Autotune {
        /// Design file (TOML) with `[plant]` (delay allowed) and optional `[relay]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write autotune.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The smallest gain, lag or lead change that stops a predicted limit cycle, verified.
    Compensate {
        /// Loop file (TOML) with `[plant]`, `[nonlinearity]`, optional `[compensate] margin`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write compensate.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Gain scheduling on the output's set point: equilibria, local designs, interpolated
    /// gains, checked against the best fixed gains on a large transition.
    Schedule {
        /// Design file (TOML): an n-state plant with u1 and y1, `[schedule]`, optional `[actuator]`.
        file: PathBuf,
        /// Print one JSON object instead of the text report.
        #[arg(long)]
        json: bool,
        /// Write schedule.svg and schedule-poles.svg into this directory.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

/// Runs one command: each subcommand's file reads its input, computes its report through the
/// `lure` facade and prints it.
fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Plant { file, max_frequency, json } => plant::run(&file, max_frequency, json),
        Command::Df { element, amplitudes, method, bias, json } => {
            df::run(&element, &amplitudes, method.as_deref(), bias, json)
        }
        Command::Analyze { file, json, plot } => analyze::run(&file, json, plot.as_deref()),
        Command::Forced { file, amplitude, frequencies, json, plot, sweep, sweep_rate } => {
            let sweep = forced::Sweep { on: sweep, rate: sweep_rate.as_deref() };
            forced::run(&file, &amplitude, &frequencies, json, plot.as_deref(), sweep)
        }
        Command::Branch { file, gain, json, plot } => branch::run(&file, &gain, json, plot.as_deref()),
        Command::Simulate { file, t_end, y0, x0, dt, json, plot } => {
            simulate::run(&file, t_end, y0, x0.as_deref(), dt, json, plot.as_deref())
        }
        Command::Portrait { file, json, plot, trajectories } => {
            portrait::run(&file, json, plot.as_deref(), trajectories)
        }
        Command::Lyap { a, q, json } => lyap::run(&a, q.as_deref(), json),
        Command::Vdot { file, v, json } => vdot::run(&file, &v, json),
        Command::Roa { file, krasovskii, json } => roa::run(&file, krasovskii, json),
        Command::Equilibria { file, max_boxes, json } => equilibria::run(&file, max_boxes, json),
        Command::Linearise { file, at, json } => linearise::run(&file, &at, json),
        Command::Sector { file, sector, json, plot } => sector::run(&file, sector.as_deref(), json, plot.as_deref()),
        Command::Design { method } => match method {
            DesignMethod::Sliding { file, json, plot } => design::sliding::run(&file, json, plot.as_deref()),
            DesignMethod::Antiwindup { file, json, plot } => design::antiwindup::run(&file, json, plot.as_deref()),
            DesignMethod::Autotune { file, json, plot } => design::autotune::run(&file, json, plot.as_deref()),
            DesignMethod::Compensate { file, json, plot } => design::compensate::run(&file, json, plot.as_deref()),
            DesignMethod::Schedule { file, json, plot } => design::schedule::run(&file, json, plot.as_deref()),
        },
    }
}

/// Stack of the thread that does the work: recursion over expression trees is bounded by the
/// parser's depth limit, and this leaves a wide margin for it.
const WORK_STACK_BYTES: usize = 64 << 20;

/// One line on stderr and exit 1 for an output that cannot be written.
pub(crate) fn output_failure(what: &str) -> ! {
    eprintln!("lure: cannot write the output to stdout: {what}");
    std::process::exit(1)
}

fn main() -> ExitCode {
    // A closed pipe on stdout (`lure ... | head`) ends the program quietly instead of with a
    // panic message: the reader has what it wanted. Any other failure to write stdout (a full
    // disk, an I/O error) is exit 1 with one line.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if let Some(reason) = msg.strip_prefix("failed printing to stdout: ") {
            if reason.contains("Broken pipe") {
                std::process::exit(0);
            }
            output_failure(reason);
        }
        default_hook(info);
    }));
    // A stdout closed before the start (`>&-`): the runtime reopens a closed standard
    // descriptor on /dev/null before `main`, so it is recorded before the runtime starts (see
    // `stdout_check`); the report would go nowhere, which is a failure, not a success.
    if stdout_check::closed_at_start() {
        eprintln!("lure: standard output is closed: the report cannot be written (redirect it to a file or /dev/null)");
        return ExitCode::from(1);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            if code == 0 {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let msg = e.to_string();
            let first = msg.lines().next().unwrap_or("invalid arguments");
            eprintln!("{first}");
            return ExitCode::from(2);
        }
    };
    let work = std::thread::Builder::new().name("lure".into()).stack_size(WORK_STACK_BYTES).spawn(move || run(cli));
    let result = match work {
        Ok(handle) => match handle.join() {
            Ok(r) => r,
            // The panic hook has printed the message.
            Err(_) => return ExitCode::from(101),
        },
        Err(e) => Err(Failure::internal(format!("cannot start the worker thread: {e}"))),
    };
    // The last line of a text report may still sit in stdout's buffer; its write can fail too.
    {
        use std::io::Write;
        if let Err(e) = std::io::stdout().flush() {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                output_failure(&e.to_string());
            }
        }
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("lure: {}", f.message);
            ExitCode::from(f.code as u8)
        }
    }
}
