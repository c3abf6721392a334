"""The command line: `wcsph run | params | bench | serve`.

Errors in what the user typed end with one line on stderr and exit status 2; an unstable run with
exit status 3; an interrupted one with 130. No tracebacks for expected failures.
"""
import argparse
import os
import sys

from solver.params import ParameterError

EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 2, 3, 130


def _parser():
    ap = argparse.ArgumentParser(prog="wcsph", description="Weakly-compressible SPH for viscous flow")
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a case")
    run.add_argument("case", help="cavity or poiseuille")
    run.add_argument("--out", default=None, help="output directory (default: out/CASE)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter (repeatable); see `wcsph params CASE`")
    run.add_argument("--config", default=None, metavar="FILE.toml",
                     help="flat TOML table of parameters (--set wins over it)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    params = sub.add_parser("params", help="print a case's parameter table")
    params.add_argument("case")
    params.add_argument("--json", action="store_true", help="as JSON")
    bench = sub.add_parser("bench", help="speed benchmark (prints figures)")
    bench.add_argument("--steps", type=int, default=100)
    bench.add_argument("--resolution", type=int, default=200)
    serve = sub.add_parser("serve", help="run the job service (HTTP)")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    return ap


def _resolve(case, config, assignments):
    from solver.params import load_toml, parse_assignments, resolve

    overrides = load_toml(config) if config else {}
    overrides.update(parse_assignments(case, assignments))
    return resolve(case, overrides)


def _cmd_run(args):
    from solver.run import run_case

    params = _resolve(args.case, args.config, args.set)
    out = args.out or f"out/{args.case}"
    result = run_case(args.case, params, out, progress_bar=not args.quiet and sys.stderr.isatty())
    if not result.root:  # another MPI rank: rank 0 reports
        return {"failed": EXIT_UNSTABLE, "interrupted": EXIT_INTERRUPTED}.get(result.state, 0)
    s = result.summary
    print(f"wcsph: {result.state}: {s['steps']} steps to t = {s['time']:.6g} s, "
          f"{s['particles']} particles, {s['wall_seconds']:.1f} s loop "
          f"({(s['particle_steps_per_second'] or 0) / 1e6:.3f} M particle-steps/s)")
    if "figures" in s:
        print(f"wcsph: figures: {s['figures']}")
    print(f"wcsph: results in {out}/ (particles.h5, fields.nc, profiles.nc, summary.json, *.png)")
    if result.state == "failed":
        print(f"wcsph: error: {result.message}", file=sys.stderr)
        return EXIT_UNSTABLE
    if result.state == "interrupted":
        print(f"wcsph: {result.message}; last snapshot kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _cmd_params(args):
    from solver.params import case_table, format_table

    if args.json:
        import json

        print(json.dumps([p.describe() for p in case_table(args.case)], indent=1))
    else:
        print(format_table(args.case))
    return 0


def _cmd_bench(args):
    from solver.bench import main as bench_main

    return bench_main(steps=args.steps, resolution=args.resolution)


def _cmd_serve(args):
    from service.main import serve

    serve(args.host, args.port)
    return 0


def main(argv=None):
    args = _parser().parse_args(argv)
    handler = {"run": _cmd_run, "params": _cmd_params, "bench": _cmd_bench, "serve": _cmd_serve}
    try:
        return handler[args.command](args)
    except ParameterError as exc:
        _error(exc)
        return EXIT_BAD_INPUT
    except (OSError, ValueError) as exc:  # unreadable config, bad TOML, unwritable output dir
        _error(exc)
        return EXIT_BAD_INPUT


def _error(exc):
    """One line on stderr; under mpiexec every rank meets the same bad input, and rank 0 says it."""
    if os.environ.get("PMI_RANK", "0") == "0":
        print(f"wcsph: error: {exc}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
