"""The solver's sub-commands of `wcsph` (``wcsph/__init__.py`` dispatches): run, params, cases, bench,
validate.

Errors in what the user typed end with one line on stderr and exit status 2; a run that failed (went
unstable, or could not write its output: a full disk) with exit status 3, its last good snapshot
kept; an interrupted one with 130. No tracebacks for expected failures.
"""
import json
import sys
from pathlib import Path

from solver.errors import ParameterError

EXIT_BAD_INPUT, EXIT_UNSTABLE, EXIT_INTERRUPTED = 2, 3, 130
CASE_HELP = "a case name (`wcsph cases`) or a case file path/to/case.py"


def register_run(sub):
    run = sub.add_parser("run", help="run a case")
    run.add_argument("case", nargs="?", default=None,
                     help=CASE_HELP + " (optional with --resume: the run's own)")
    run.add_argument("--out", default=None, help="output directory (default: out/CASE)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a parameter (repeatable); see `wcsph params CASE`")
    run.add_argument("--config", default=None, metavar="FILE.toml",
                     help="flat TOML table of parameters (--set wins over it)")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--resume", default=None, metavar="DIR",
                     help="continue the run in DIR from its last checkpoint (bitwise as if never stopped)")
    run.add_argument("--resumable", action="store_true",
                     help="with --out: continue from DIR's checkpoint when it holds one of this very run "
                          "(what job launchers use, so a killed or requeued job goes on), else start")
    run.set_defaults(func=cmd_run)


def register_params(sub):
    params = sub.add_parser("params", help="print a case's parameter table")
    params.add_argument("case", help=CASE_HELP)
    params.add_argument("--json", action="store_true", help="as JSON")
    params.set_defaults(func=cmd_params)


def register_cases(sub):
    cases = sub.add_parser("cases", help="list the registered cases")
    cases.add_argument("--json", action="store_true", help="as JSON, with every parameter")
    cases.set_defaults(func=cmd_cases)


def register_bench(sub):
    bench = sub.add_parser("bench", help="speed benchmark (prints figures)")
    bench.add_argument("--steps", type=int, default=100)
    bench.add_argument("--resolution", type=int, default=200)
    bench.set_defaults(func=cmd_bench)


def register_validate(sub):
    val = sub.add_parser("validate", help="run the cases' validation checks and write a report")
    val.add_argument("--quick", action="store_true", help="the quick subset (what CI runs)")
    val.add_argument("--out", default="out/validation", help="report folder (default: out/validation)")
    val.add_argument("--case", action="extend", nargs="+", default=[], metavar="NAME",
                     help="only these cases' checks (default: every registered case)")
    val.add_argument("--check", action="extend", nargs="+", default=[], metavar="NAME",
                     help="only these checks (NAME or CASE/NAME; see --list)")
    val.add_argument("--skip", action="extend", nargs="+", default=[], metavar="NAME",
                     help="leave these checks out of the runs; the report lists them as not run")
    val.add_argument("--reuse", action="store_true",
                     help="reuse the finished runs already in --out/runs whose every parameter "
                          "equals the set-up as it resolves today (others are remade)")
    val.add_argument("--ranks", type=int, default=1,
                     help="MPI ranks of each run whose check does not fix its own (default 1)")
    val.add_argument("--list", action="store_true", help="list the selected checks, run nothing")
    val.set_defaults(func=cmd_validate)


def _overrides(case, config, assignments):
    """Typed overrides from a TOML file and --set assignments (--set wins)."""
    from solver.cases.registry import get_case
    from solver.params import load_toml, parse_assignments

    overrides = load_toml(config) if config else {}
    overrides.update(parse_assignments(get_case(case), assignments))
    return overrides


def resolve_from_command_line(case, config, assignments, ranks=1):
    """The run configuration from a TOML file and --set assignments (--set wins)."""
    from solver.config import resolve

    return resolve(case, _overrides(case, config, assignments), ranks)


def cmd_run(args):
    from solver.parallel.strips import world_from_environment
    from solver.run import run_case

    _, size = world_from_environment()
    resume = None
    if args.resume is not None:
        from solver.resume import load

        if args.out is not None and Path(args.out).resolve() != Path(args.resume).resolve():
            raise ParameterError("out", args.out, f"{args.resume} (a resumed run writes where it was)",
                                 "cannot resume into another folder:")
        overrides = _overrides(args.case, args.config, args.set) if args.case else {}
        run, resume = load(args.resume, args.case, overrides, size)
        out = args.resume
    else:
        if args.case is None:
            raise ParameterError("case", None, CASE_HELP, "missing:")
        run = resolve_from_command_line(args.case, args.config, args.set, ranks=size)
        out = args.out or f"out/{run.case_name}"
        if args.resumable:
            from solver.resume import continuing

            resume = continuing(out, run)
    result = run_case(run, out, progress_bar=not args.quiet and sys.stderr.isatty(), resume=resume)
    if not result.root:  # another MPI rank: rank 0 reports, and its exit status is the run's
        return EXIT_UNSTABLE if result.state == "failed" else 0
    s = result.summary
    print(f"wcsph: {result.state}: {s['steps']} steps to t = {s['time']:.6g} s, "
          f"{s['particles']} particles, {s['wall_seconds']:.1f} s loop "
          f"({(s['particle_steps_per_second'] or 0) / 1e6:.3f} M particle-steps/s)")
    if "figures" in s:
        print(f"wcsph: figures: {json.dumps(s['figures'])}")
    print(f"wcsph: results in {out}/ ({', '.join(s.get('files', [])) or 'summary.json'})")
    if result.state == "failed":
        print(f"wcsph: error: {result.message}", file=sys.stderr)
        return EXIT_UNSTABLE
    if result.state == "interrupted":
        print(f"wcsph: {result.message}; last snapshot kept", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def cmd_params(args):
    from solver.cases.registry import get_case
    from solver.params import format_table

    case = get_case(args.case)
    if args.json:
        print(json.dumps([p.describe() for p in case.table()], indent=1))
    else:
        print(format_table(case))
    return 0


def cmd_cases(args):
    from solver.cases.registry import all_cases

    cases = all_cases()
    if args.json:
        print(json.dumps([c.describe() for c in cases], indent=1))
        return 0
    width = max(len(c.name) for c in cases)
    for c in cases:
        print(f"{c.name:<{width}}  {c.title}  [{c.source}]")
    return 0


def cmd_bench(args):
    from solver.bench import main as bench_main

    return bench_main(steps=args.steps, resolution=args.resolution)


def cmd_validate(args):
    """Exit status 0 when every check passes, 1 when one fails (2: bad input, as elsewhere)."""
    from solver.validation.runner import selected_checks, validate, without

    if args.ranks < 1:
        raise ParameterError("ranks", args.ranks, "an integer >= 1", "out of range:")
    selection = selected_checks(args.case, args.quick, args.check)
    checks, skipped = without(selection, args.skip)
    if args.list:
        for c in checks:
            print(f"{c.case}/{c.name}{' [quick]' * c.quick}: {c.describe_setups()}; {c.figure_doc} "
                  f"{c.target.describe()} against {c.reference} ({c.source})")
        return 0
    command = "wcsph validate" + " --quick" * args.quick + \
        "".join(f" --case {n}" for n in args.case) + "".join(f" --check {n}" for n in args.check) + \
        "".join(f" --skip {n}" for n in args.skip) + f" --ranks {args.ranks}" * (args.ranks > 1)
    try:
        rows = validate(checks, args.out, args.ranks, say=lambda line: print(line, flush=True),
                        quick=args.quick, command=command, skipped=skipped, reuse=args.reuse,
                        selection=selection)
    except KeyboardInterrupt:  # the running `wcsph run` got the same Ctrl-C and kept its snapshot
        print("wcsph: validate interrupted; no report written", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0 if all(r["passed"] for r in rows if not r.get("skipped")) else 1
