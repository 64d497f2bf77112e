//! `kinedec-sim-driver`: serves a simulated robot over the kinedec driver protocol, on stdio
//! or on a TCP port — a stand-in for a real robot in tests and demonstrations.

use std::io::{BufReader, Write};
use std::net::TcpListener;
use std::process::ExitCode;

use kinedec_dh::{DhRobot, ObservationNoise, SimulatedRobot, presets};

const USAGE: &str = "\
usage: kinedec-sim-driver (--robot FILE | --preset NAME) [--noise POS_M,ROT_RAD] [--seed S]
                          [--listen HOST:PORT [--once]]

Serves a simulated DH robot over the kinedec driver protocol (docs/DRIVER.md): on stdin/stdout,
or with --listen on a TCP port (one connection at a time, each starting a fresh robot with the
same seed; --once exits after the first). With --listen the bound address is printed to stderr
as `listening on tcp://HOST:PORT` (port 0 picks a free one).";

struct Args {
    robot: DhRobot,
    noise: ObservationNoise,
    seed: u64,
    listen: Option<String>,
    once: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = std::env::args().skip(1);
    let (mut robot, mut noise, mut seed, mut listen, mut once) =
        (None, ObservationNoise::NONE, 0u64, None, false);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--robot" => {
                let path = value()?;
                robot = Some(
                    DhRobot::from_json_file(&path).map_err(|e| format!("--robot {path}: {e}"))?,
                );
            }
            "--preset" => {
                let name = value()?;
                robot = Some(presets::by_name(&name).map_err(|e| format!("--preset: {e}"))?);
            }
            "--noise" => {
                let v = value()?;
                let parts: Vec<f64> = v
                    .split(',')
                    .map(|p| p.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| format!("--noise {v}: give POS_M,ROT_RAD, e.g. 0.001,0.001"))?;
                let [p, r] = parts[..] else {
                    return Err(format!("--noise {v}: give POS_M,ROT_RAD, e.g. 0.001,0.001"));
                };
                noise = ObservationNoise {
                    position_sigma: p,
                    orientation_sigma: r,
                };
            }
            "--seed" => {
                let v = value()?;
                seed = v
                    .parse()
                    .map_err(|_| format!("--seed {v}: not an unsigned integer"))?;
            }
            "--listen" => listen = Some(value()?),
            "--once" => once = true,
            "--help" | "-h" => return Err(String::new()),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let robot = robot.ok_or("give --robot FILE or --preset NAME")?;
    Ok(Args {
        robot,
        noise,
        seed,
        listen,
        once,
    })
}

fn simulated(args: &Args) -> Result<SimulatedRobot, String> {
    SimulatedRobot::with_noise(args.robot.clone(), args.noise, args.seed)
        .map_err(|e| format!("--noise: {e}"))
}

fn run(args: &Args) -> Result<(), String> {
    let name = Some(args.robot.name());
    match &args.listen {
        None => {
            let mut robot = simulated(args)?;
            let stdin = std::io::stdin().lock();
            let stdout = std::io::stdout().lock();
            kinedec_driver::serve(&mut robot, name, stdin, stdout).map_err(|e| e.to_string())?;
        }
        Some(address) => {
            let listener =
                TcpListener::bind(address).map_err(|e| format!("--listen {address}: {e}"))?;
            let bound = listener.local_addr().map_err(|e| e.to_string())?;
            eprintln!("listening on tcp://{bound}");
            let _ = std::io::stderr().flush();
            for stream in listener.incoming() {
                let stream = stream.map_err(|e| format!("accepting a connection: {e}"))?;
                let _ = stream.set_nodelay(true);
                let reader = BufReader::new(stream.try_clone().map_err(|e| e.to_string())?);
                let mut robot = simulated(args)?;
                if let Err(e) = kinedec_driver::serve(&mut robot, name, reader, &stream) {
                    eprintln!("kinedec-sim-driver: connection ended: {e}");
                }
                if args.once {
                    break;
                }
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) if e.is_empty() => {
            println!("{USAGE}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("kinedec-sim-driver: {e}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("kinedec-sim-driver: {e}");
            ExitCode::from(2)
        }
    }
}
