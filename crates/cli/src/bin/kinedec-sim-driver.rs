//! `kinedec-sim-driver`: serves a simulated robot over the kinedec driver protocol, on stdio
//! or on a TCP port — a stand-in for a real robot in tests and demonstrations.

use std::io::{BufReader, Write};
use std::net::TcpListener;
use std::process::ExitCode;

use kinedec_chain::{SerialChain, Simulated};
use kinedec_dh::{DhRobot, ObservationNoise, presets};
use kinedec_robot::Robot;

const USAGE: &str = "\
usage: kinedec-sim-driver (--robot FILE | --preset NAME | --urdf FILE [--base LINK] [--tip LINK])
                          [--noise POS_M,ROT_RAD] [--seed S] [--listen HOST:PORT [--once]]

Serves a simulated robot (a DH robot file, a preset, or the serial chain of a URDF file from
--base to --tip, default: the root link and the only leaf) over the kinedec driver protocol (docs/DRIVER.md): on stdin/stdout,
or with --listen on a TCP port (one connection at a time, each starting a fresh robot with the
same seed; --once exits after the first). With --listen the bound address is printed to stderr
as `listening on tcp://HOST:PORT` (port 0 picks a free one).";

/// The simulated robot's kinematics.
#[derive(Clone)]
enum Model {
    Dh(DhRobot),
    Chain(SerialChain),
}

struct Args {
    robot: Model,
    noise: ObservationNoise,
    seed: u64,
    listen: Option<String>,
    once: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = std::env::args().skip(1);
    let (mut robot, mut noise, mut seed, mut listen, mut once) =
        (None, ObservationNoise::NONE, 0u64, None, false);
    let (mut urdf, mut base, mut tip): (Option<String>, Option<String>, Option<String>) =
        (None, None, None);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--robot" => {
                let path = value()?;
                robot = Some(Model::Dh(
                    DhRobot::from_json_file(&path).map_err(|e| format!("--robot {path}: {e}"))?,
                ));
            }
            "--preset" => {
                let name = value()?;
                robot = Some(Model::Dh(
                    presets::by_name(&name).map_err(|e| format!("--preset: {e}"))?,
                ));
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
            "--urdf" => urdf = Some(value()?),
            "--base" => base = Some(value()?),
            "--tip" => tip = Some(value()?),
            "--listen" => listen = Some(value()?),
            "--once" => once = true,
            "--help" | "-h" => return Err(String::new()),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if let Some(path) = &urdf {
        if robot.is_some() {
            return Err("give one of --robot, --preset and --urdf".into());
        }
        let chain = SerialChain::from_urdf_file(path, base.as_deref(), tip.as_deref())
            .map_err(|e| format!("--urdf {path}: {e}"))?;
        robot = Some(Model::Chain(chain));
    } else if base.is_some() || tip.is_some() {
        return Err("--base and --tip need --urdf".into());
    }
    let robot = robot.ok_or("give --robot FILE, --preset NAME or --urdf FILE")?;
    Ok(Args {
        robot,
        noise,
        seed,
        listen,
        once,
    })
}

/// A fresh simulated robot (noise generator seeded anew).
fn simulated(args: &Args) -> Result<Box<dyn Robot>, String> {
    let noise = |e: kinedec_chain::ChainError| format!("--noise: {e}");
    Ok(match &args.robot {
        Model::Dh(r) => {
            Box::new(Simulated::with_noise(r.clone(), args.noise, args.seed).map_err(noise)?)
        }
        Model::Chain(c) => {
            Box::new(Simulated::with_noise(c.clone(), args.noise, args.seed).map_err(noise)?)
        }
    })
}

fn name(args: &Args) -> &str {
    match &args.robot {
        Model::Dh(r) => r.name(),
        Model::Chain(c) => c.name(),
    }
}

fn run(args: &Args) -> Result<(), String> {
    let name = Some(name(args));
    match &args.listen {
        None => {
            let mut robot = simulated(args)?;
            let stdin = std::io::stdin().lock();
            let stdout = std::io::stdout().lock();
            kinedec_driver::serve(robot.as_mut(), name, stdin, stdout)
                .map_err(|e| e.to_string())?;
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
                if let Err(e) = kinedec_driver::serve(robot.as_mut(), name, reader, &stream) {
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
