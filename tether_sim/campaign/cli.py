"""`tethersim sweep <campaign.yaml>`: run a campaign (docs/campaigns.md).

    tethersim sweep config/campaigns/retrieval_montecarlo.yaml [--executor local|dask]
        [--workers N] [--address tcp://host:8786] [--resume | --overwrite] [--out DIR]
        [--max-cases N] [--quiet]

Also `python -m tether_sim.campaign.cli ...` (the same arguments). Exit codes: 0 done, 1 some
cases did not run (a worker died, the disk filled up: rerun with --resume), 2 a bad campaign
file or argument (nothing ran), 3 every case is in the table but some of the logs keep_logs
asks for could not be written (column log_error), 128 + n stopped by signal n (SIGINT 130,
SIGTERM 143, SIGHUP 129: the completed rows are kept and the workers ended; --resume
finishes).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from tether_base.threads import limit_math_threads
from tether_sim.cli_args import CommandParser, output_folder, positive_int, scheduler_address

__all__ = ["add_parser", "cmd_sweep", "main", "EXIT_LOGS_MISSING"]

EXIT_LOGS_MISSING = 3


def _arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("campaign", help="campaign file (config/campaigns/*.yaml)")
    parser.add_argument("--executor", choices=("local", "dask"), default=None,
                        help="where the runs go (default: the file's executor.kind, else local)")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="worker processes (default: the file's, else every core)")
    parser.add_argument("--address", type=scheduler_address, default=None,
                        help="a running Dask scheduler, tcp://host:port (implies --executor dask)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="finish the campaign in the output folder: skip its done cases "
                            "(refused if the folder holds another campaign)")
    again.add_argument("--overwrite", action="store_true",
                       help="replace the results in the output folder (of this or another "
                            "campaign)")
    parser.add_argument("--out", default=None, type=output_folder,
                        help="output directory (default: the file's)")
    parser.add_argument("--max-cases", type=positive_int, default=None, metavar="N",
                        help="the most cases a campaign may have (default: "
                             "tether_sim.campaign.spec.MAX_CASES)")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """The `sweep` subcommand on a `tethersim` subparsers object."""
    parser = subparsers.add_parser("sweep", help="run a campaign: sweeps, Monte Carlo, gain "
                                   "tuning (local pool or Dask)")
    _arguments(parser)
    parser.set_defaults(func=cmd_sweep)
    return parser


_DONE = []  # set once the campaign's work is over (its table written)


def _raise_stopped(signum, _frame):
    from tether_sim.campaign.runner import CampaignStopped

    if not _DONE:
        raise CampaignStopped(signum)
    # the table is whole: end as the default action would, saying that nothing was lost
    sys.stderr.write(f"tethersim sweep: stopped by {signal.Signals(signum).name} after the "
                     "campaign completed (its table is whole)\n")
    sys.stderr.flush()
    os._exit(128 + signum)


def cmd_sweep(args) -> int:
    """The sweep command (module docstring); SIGTERM and SIGHUP stop it as SIGINT does. The
    handlers stay (unless the caller had its own): a signal after the campaign completed
    still ends the process, as by default, but says the table is whole."""
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGHUP)}
    _DONE.clear()
    for sig in previous:
        signal.signal(sig, _raise_stopped)
    try:
        return _sweep(args)
    finally:
        _DONE.append(True)
        for sig, handler in previous.items():
            if handler not in (signal.SIG_DFL, None):  # an embedding caller's own handler
                signal.signal(sig, handler)


def _sweep(args) -> int:
    from tether_base.errors import ParameterError, ScenarioError
    from tether_sim.campaign.runner import CampaignIncomplete, CampaignStopped, run_campaign
    from tether_sim.campaign.spec import MAX_CASES, load_campaign

    executor = "dask" if args.address else args.executor
    try:
        spec = load_campaign(args.campaign, max_cases=args.max_cases or MAX_CASES)
        outcome = run_campaign(spec, executor=executor, workers=args.workers,
                               address=args.address, resume=args.resume,
                               overwrite=args.overwrite, out=args.out, progress=not args.quiet)
        _DONE.append(True)  # the table is written: what follows is the summary
    except (ScenarioError, ParameterError) as exc:  # every check before anything runs
        print(f"tethersim: error: {exc}", file=sys.stderr)
        return 2
    except CampaignIncomplete as exc:
        print(f"tethersim: error: {exc}", file=sys.stderr)
        return 1
    except (CampaignStopped, KeyboardInterrupt) as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"tethersim sweep: {exc or 'stopped by SIGINT'}", file=sys.stderr)
        return 128 + int(signum)
    print(f"{spec.name}: {outcome.n_cases} cases ({outcome.n_run} run now, {outcome.n_skipped} "
          f"done before), {outcome.n_failed} not ok this session, {outcome.wall_time_s:.1f} s on "
          f"{outcome.workers or 0} {outcome.executor} worker(s)")
    print(f"  table: {outcome.output / 'results.parquet'} and results.csv")
    for key, value in (outcome.analysis or {}).items():
        print(f"  {key}: {value}")
    if outcome.logs_not_written:  # every row is there, but not every log keep_logs asked for
        print(f"tethersim sweep: error: {outcome.logs_not_written} of {outcome.n_cases} run "
              "logs could not be written (their rows are in the table; column log_error says "
              "why)", file=sys.stderr)
        return EXIT_LOGS_MISSING
    return 0


def main(argv=None) -> int:
    limit_math_threads()
    parser = CommandParser(prog="tethersim sweep", description=__doc__.split("\n\n")[0])
    _arguments(parser)
    return cmd_sweep(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
