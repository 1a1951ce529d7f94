"""`tethersim sweep <campaign.yaml>`: run a campaign (docs/campaigns.md).

    tethersim sweep config/campaigns/retrieval_montecarlo.yaml [--executor local|dask]
        [--workers N] [--address tcp://host:8786] [--resume] [--out DIR] [--quiet]

Also `python -m tether_sim.campaign.cli ...` (the same arguments). Exit codes: 0 done, 1 some
cases did not run (a worker died: rerun with --resume), 2 a bad campaign file (nothing ran).
"""

from __future__ import annotations

import argparse
import sys

from tether_base.threads import limit_math_threads

__all__ = ["add_parser", "cmd_sweep", "main"]


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("campaign", help="campaign file (config/campaigns/*.yaml)")
    parser.add_argument("--executor", choices=("local", "dask"), default=None,
                        help="where the runs go (default: the file's executor.kind, else local)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: the file's, else every core)")
    parser.add_argument("--address", default=None,
                        help="a running Dask scheduler (implies --executor dask)")
    parser.add_argument("--resume", action="store_true",
                        help="finish a campaign whose output holds results: skip done cases")
    parser.add_argument("--out", default=None, help="output directory (default: the file's)")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """The `sweep` subcommand on a `tethersim` subparsers object."""
    parser = subparsers.add_parser("sweep", help="run a campaign: sweeps, Monte Carlo, gain "
                                   "tuning (local pool or Dask)")
    _arguments(parser)
    parser.set_defaults(func=cmd_sweep)
    return parser


def cmd_sweep(args) -> int:
    from tether_base.errors import ParameterError, ScenarioError
    from tether_sim.campaign.runner import CampaignIncomplete, run_campaign
    from tether_sim.campaign.spec import load_campaign

    if args.workers is not None and args.workers < 1:
        print(f"error: --workers = {args.workers}: must be >= 1", file=sys.stderr)
        return 2
    executor = "dask" if args.address else args.executor
    try:
        spec = load_campaign(args.campaign)  # every check before anything runs
    except (ScenarioError, ParameterError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        outcome = run_campaign(spec, executor=executor, workers=args.workers,
                               address=args.address, resume=args.resume, out=args.out,
                               progress=not args.quiet)
    except (ScenarioError, ParameterError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except CampaignIncomplete as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"{spec.name}: {outcome.n_cases} cases ({outcome.n_run} run now, {outcome.n_skipped} "
          f"done before), {outcome.n_failed} not ok this session, {outcome.wall_time_s:.1f} s on "
          f"{outcome.workers or 0} {outcome.executor} worker(s)")
    print(f"  table: {outcome.output / 'results.parquet'} and results.csv")
    for key, value in (outcome.analysis or {}).items():
        print(f"  {key}: {value}")
    return 0


def main(argv=None) -> int:
    limit_math_threads()
    parser = argparse.ArgumentParser(prog="tethersim sweep", description=__doc__.split("\n\n")[0])
    _arguments(parser)
    return cmd_sweep(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
