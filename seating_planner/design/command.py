"""
The ``seating-planner design`` subcommand.

``seating-planner design DESIGN.yaml [--json] [--plot FILE.png] [--engine E] [--workers N]
[--ray-address ADDR]`` prints the ranked fixtures (or one JSON document, :mod:`.report`),
and one progress line per stage on stderr.  Exit codes: 0 when the best fixture's top
push is robust (its plan's status is ``ok``), 3 when fixtures were verified but none is
robust, 5 when no fixture survived to verification, 2 bad input (one line on stderr
naming the field).
"""

import argparse
import json
import sys

from seating_planner import SeatingPlannerError

PROG = 'seating-planner'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``design`` subcommand's arguments to ``parser``."""
    parser.add_argument('design', help='design YAML file: a scenario without fixels, plus '
                        'design: (doc/fixture_design.md)')
    parser.add_argument('--json', action='store_true', help='print one JSON document')
    parser.add_argument('--plot', metavar='FILE.png', help='write a picture of the designs')
    parser.add_argument('--engine', choices=('auto', 'ray', 'process', 'serial'),
                        default='auto', help='where the fixtures are evaluated: auto (Ray '
                        'when installed, else a process pool; the default), ray, process, '
                        'serial (the results are the same)')
    parser.add_argument('--workers', type=int, metavar='N',
                        help='processes, or local Ray CPUs (default: the CPU count)')
    parser.add_argument('--ray-address', metavar='ADDR',
                        help='connect to a Ray cluster (ray://head:10001, or auto) instead of '
                        'starting a local Ray')
    parser.add_argument('--quiet', action='store_true', help='no progress lines on stderr')


def run(args: argparse.Namespace) -> int:
    """Run ``seating-planner design``; returns the exit code."""
    from seating_planner.design.engines import make_engine
    from seating_planner.design.report import design_to_dict, format_design
    from seating_planner.design.search import design_fixtures, load_design
    engine = None
    try:
        doc = load_design(args.design)
        engine = make_engine('ray' if args.ray_address and args.engine == 'auto'
                             else args.engine, args.workers, args.ray_address)

        def say(line: str) -> None:
            if not args.quiet:
                print(f'{PROG} design: {line}', file=sys.stderr, flush=True)

        result = design_fixtures(doc, engine, progress=say)
        if args.plot:
            from seating_planner.design.picture import plot_design
            plot_design(result, args.plot)
    except SeatingPlannerError as exc:
        if args.json:
            print(json.dumps({'status': exc.code, 'message': str(exc)}))
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return 2
    finally:
        if engine is not None:
            engine.close()
    if args.json:
        print(json.dumps(design_to_dict(result), indent=2, allow_nan=False))
    else:
        print(format_design(result))
    if not result.designs:
        return 5
    return 0 if result.designs[0]['status'] == 'ok' else 3
