"""`wcsph run`: a case run from its command line (solver/app/commands.py's ``configured``), resumed from
a checkpoint (solver/app/resume.py), on this process's MPI ranks."""
import json
import sys
from pathlib import Path

from solver.app.cli import EXIT_INTERRUPTED, EXIT_UNSTABLE
from solver.app.commands import command_line_overrides, configured
from solver.contract.errors import ParameterError
from solver.parallel.strips import world_from_environment
from solver.app.resume import continuing, load
from solver.app.run import run_case


def cmd_run(args):
    _, size = world_from_environment()
    resume = None
    if args.resume is not None:
        if args.out is not None and Path(args.out).resolve() != Path(args.resume).resolve():
            raise ParameterError("out", args.out, f"{args.resume} (a resumed run writes where it was)",
                                 "cannot resume into another folder:")
        overrides = command_line_overrides(args.case, args.config, args.set) if args.case else {}
        run, resume = load(args.resume, args.case, overrides, size)
        out = args.resume
    else:
        run = configured(args.case, args.config, args.set, ranks=size)
        out = args.out or f"out/{run.case_name}"
        if args.resumable:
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
