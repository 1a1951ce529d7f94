"""`tethersim`: run a scenario, analyze or replay a log.

    tethersim run config/scenarios/retrieval.yaml            # nodes over ROS 2, lock-step
    tethersim run config/scenarios/retrieval.yaml --inprocess # one process, no ROS
    tethersim analyze runs/retrieval-.../retrieval.mcap            # metrics + figures from a log
    tethersim replay runs/retrieval-.../retrieval.mcap --rate 10    # republish a log on its topics
    tethersim export runs/retrieval-.../retrieval.mcap --csv retrieval.csv  # one row per step
    tethersim check config/scenarios/retrieval.yaml          # validate a scenario only
    tethersim linearize config/scenarios/platform_transient_uncontrolled.yaml  # A, B, poles, ranks
    tethersim poles --l1-m 5000 500 --l2-m 5000 500          # a study a model contributes

A run leaves a folder runs/<scenario>-<UTC time>/ with scenario.yaml, <scenario>.mcap, metrics.json,
figures/*.png (and, over ROS 2, params/ and logs/ of every node). The folder is built as
<name>.partial and renamed when complete; a failed run is renamed <name>.failed with whatever
it produced, so nothing is lost and nothing half-written looks finished.
Exit codes: 0 complete, 1 run failed or an expectation was not met (with --check), 2 bad
input, 3 degraded (the run completed, but more steps than run.max_fallback_steps ran on the
fallback instead of the controller's command), 4 (analyze, export) the log holds part of the
run only: truncated, or fewer states than the sim published (metrics.json: complete false).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

from tether_base.threads import limit_math_threads

# One BLAS thread, as in every node (tether_base.threads): the matrices are 8 x 8, and a
# spinning OpenBLAS pool on a loaded two-core machine turned a 20 us triangular solve of the
# LQR design into 5-8 ms. Before numpy loads; a user's own setting wins.
limit_math_threads()

from tether_base.errors import ParameterError, ScenarioError  # noqa: E402
from tether_sim.cli_args import (CommandParser, check_environment, domain_id,  # noqa: E402
                                 output_file, output_folder, positive_float)
from tether_sim.cli_support import json_safe, load_scenario_naming_file  # noqa: E402

__all__ = ["main", "EXIT_DEGRADED", "EXIT_PARTIAL_LOG", "log_completeness"]

EXIT_DEGRADED = 3  # complete, but steps ran without their controller's command
EXIT_PARTIAL_LOG = 4  # analyze / export: the log holds part of the run (metrics of that part)

NO_CONTROLLER_WARNING = ("no controller: the sim integrates zero commands; commands published "
                         "on /tether/command are ignored")


def analyze_log(mcap_path: Path, out_dir: Path, scenario=None) -> dict:
    """Metrics and figures from a log alone (the scenario is read from the log's metadata)."""
    from tether_sim.analysis import RunData, check_expectations, compute_metrics
    from tether_sim.analysis.outcome import run_outcome
    from tether_sim.analysis.plots import write_figures
    from tether_base.scenario import parse_scenario

    data = RunData.from_log(mcap_path)
    if scenario is None and data.scenario_yaml:
        scenario = parse_scenario(data.scenario_yaml, f"{mcap_path} (embedded scenario)")
    metrics = compute_metrics(data, scenario)
    tolerated = scenario.run.max_fallback_steps if scenario is not None else 0
    recorded = scenario.record_topics if scenario is not None else ("/tether/command",)
    with_commands = "/tether/command" in recorded  # a log without commands: not reconciled
    logged = {"states": int(data.step.size), "commands": int(
        data.command_step.size + data.unmatched_commands + data.malformed_commands)
        if with_commands else None,
        "commands_by_node": data.logged_commands_by_node if with_commands else {}}
    outcome = run_outcome(data.events, tolerated, logged)
    result = {"log": str(mcap_path), **log_completeness(data, outcome, scenario),
              "outcome": outcome, "metrics": metrics,
              "expectations": (check_expectations(metrics, scenario.expect,
                                                  scenario.controller_name)
                               if scenario else [])}
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "metrics.json").write_text(json.dumps(json_safe(result), indent=2) + "\n")
    write_figures(data, out_dir / "figures", scenario,
                  title=_figure_title(scenario, result["outcome"]) if scenario else str(mcap_path))
    return result


def log_completeness(data, outcome: dict, scenario) -> dict:
    """Whether the log holds the whole run: its writer closed it, and it has every state the
    sim published (the sim's count from its end event; without one, the scenario's plan).
    complete false marks metrics of part of a run wherever they go (metrics.json, exit 4)."""
    in_log = int(data.step.size)
    not_recorded = scenario is not None and "/tether/state" not in scenario.record_topics
    if not_recorded:
        expected, source = None, "not counted (the scenario does not record /tether/state)"
    elif "steps" in outcome:
        expected, source = outcome["steps"] + 1, "the sim's end event"
    elif scenario is not None:
        expected, source = scenario.run.n_steps + 1, "the scenario (the log has no end event)"
    else:
        expected, source = None, "unknown (no end event, no scenario)"
    missing = None if expected is None else max(expected - in_log, 0)
    # unknown is not whole: without an end event or a scenario nothing says the run is there
    complete = data.log_complete and (missing == 0 or not_recorded)
    return {"complete": complete, "log_closed": data.log_complete,
            "states": {"in_log": in_log, "expected": expected, "missing": missing,
                       "expected_from": source}}


def _figure_title(scenario, outcome: dict) -> str:
    """The scenario's name; with the nodes that answered (from the sim's count, not the
    scenario) when the run's controller was a node of the user's own."""
    if scenario.external_node is None:
        return scenario.name
    nodes = ", ".join(outcome.get("answered_by") or ()) or f"{scenario.external_node} (no answer)"
    return f"{scenario.name} controlled by {nodes}"


def _print_summary(result: dict) -> bool:
    from tether_sim.analysis.outcome import outcome_line

    m = result["metrics"]
    print(f"  outcome                  {outcome_line(result['outcome'])}")
    print("  controllers              "
          f"{', '.join(m.get('controllers') or []) or '(none: uncontrolled)'}")
    keys = [k for k in ("n_states", "n_commands", "duration_orbits", "time_to_target_orbits",
                        "settling_time_orbits", "min_tension_N", "max_tension_N",
                        "max_abs_theta_deg", "max_abs_phi_deg", "final_length_m") if k in m]
    for k in keys:
        v = m[k]
        print(f"  {k:24s} {v:.6g}" if isinstance(v, float) else f"  {k:24s} {v}")
    if m.get("events"):
        print("  events                   "
              + ", ".join(f"{k}×{v}" for k, v in sorted(m["events"].items())))
    ok = True
    for row in result["expectations"]:
        rel = {"abs": "±", "max": "≤ +", "min": "≥ -"}[row["comparison"]]
        measured = row["measured"]
        shown = f"{measured:.4g}" if isinstance(measured, (int, float)) else str(measured)
        if row["ok"] is None:
            print(f"  expect {row['metric']}: {shown}, not graded: {row['not_applicable']}")
            continue
        ok &= row["ok"]
        print(f"  expect {row['metric']}: {shown} vs {row['expected']:g} {rel}{row['tolerance']:g} "
              f"{'ok' if row['ok'] else 'NOT MET'}  ({row['source']})")
    return ok




def cmd_run(args) -> int:
    # SIGTERM at any moment of a run (folder set-up, the run, the analysis) ends it through the
    # failure path below, not by the default action that left the folder .partial; the
    # handlers can be held while numba compiles (tether_base.node.runtime.stop_signals_held)
    from tether_base.node.runtime import install_sigterm_exit

    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    install_sigterm_exit()
    if previous[signal.SIGINT] is signal.SIG_IGN:  # `tethersim run S &` in a script: the
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # terminal's Ctrl-C is not for us
    try:
        return _run(args)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


def _run(args) -> int:
    from tether_base.run_spec import RUN_SPEC_FILE

    scenario = load_scenario_naming_file(args.scenario)  # bad input fails here, before any folder
    if args.controller_node:
        if args.inprocess:
            raise ParameterError("--controller-node", args.controller_node,
                                 "a run over ROS 2 (your node is a ROS 2 node), not --inprocess")
        from tether_base.scenario import with_external_controller

        scenario = with_external_controller(scenario, args.controller_node)
    if not args.inprocess:  # a domain DDS refuses fails here, before any folder exists
        import os

        from tether_sim.domains import check_domain_id

        if args.domain_id is not None:
            check_domain_id(args.domain_id, "--domain-id")
        elif os.environ.get("ROS_DOMAIN_ID"):
            check_domain_id(os.environ["ROS_DOMAIN_ID"], "ROS_DOMAIN_ID")
    from tether_sim.run_folders import (mark_stale_partials, move_run_folder, new_run_folder,
                                        release_space, reserve_space, write_runner_file)

    for old, new, why in mark_stale_partials(Path(args.out)):  # left by a runner that died
        print(f"tethersim: marked {old.name} failed ({why}): {new}", file=sys.stderr)
    partial, final = new_run_folder(Path(args.out), scenario.run_label)
    failed = final.with_name(final.name + ".failed")  # where a failed run's folder goes
    reserve_space(partial)  # first: room for the failure reason should the disk fill up
    mcap_path = partial / f"{scenario.name}.mcap"  # the ROS runner names it the same way
    try:
        write_runner_file(partial)  # a .partial whose runner is gone is recognised as stale
        (partial / "scenario.yaml").write_text(scenario.source_yaml)
        scenario.write(partial / RUN_SPEC_FILE)  # the resolved run, as every node reads it
        if args.inprocess:
            from tether_sim.inprocess import print_progress, run_inprocess
            from tether_sim.recording import write_record_log

            print(f"running {scenario.name} in one process: {scenario.run.n_steps} steps")
            record = run_inprocess(scenario, progress=None if args.quiet else print_progress)
            sys.stderr.write("\n")
            write_record_log(record, scenario, mcap_path)
            print(f"  {scenario.run.n_steps / record.wall_time_s:,.0f} steps per wall second")
        else:
            from tether_sim.ros_runner import run_ros
            nodes = [n.name for n in scenario.wiring.nodes if n.started_by_runner]
            print(f"running {scenario.name} over ROS 2 ({', '.join(nodes)} as separate "
                  f"processes): {scenario.run.n_steps} steps")
            outcome = run_ros(scenario, partial, domain_id=args.domain_id,
                              timeout_s=args.timeout, progress=not args.quiet)
            if not outcome.ok:  # never metrics from part of the data
                raise RuntimeError(f"ROS run failed: {'; '.join(outcome.problems)}; exit codes "
                                   f"{outcome.exit_codes}; node logs in {failed / 'logs'}")
            mcap_path = outcome.mcap_path
            for warning in outcome.warnings:
                print(f"tethersim: warning: {warning}", file=sys.stderr)
            pace = ("lock-step steps per wall second" if scenario.run.mode == "lockstep" else
                    f"free-run steps per wall second (real_time_factor "
                    f"{scenario.run.real_time_factor:g}: the sim did not wait for commands)")
            print(f"  {outcome.steps} steps, {outcome.steps_per_s:,.0f} {pace} "
                  f"(ROS_DOMAIN_ID {outcome.domain_id})")
        release_space(partial)
        result = analyze_log(mcap_path, partial, scenario)
        if result["outcome"]["outcome"] == "failed":  # e.g. in process: a fallback abort
            raise RuntimeError(f"the run did not complete: {result['outcome']['why']}")
    except BaseException as exc:
        release_space(partial)
        _write_failure(partial, mcap_path, exc)
        move_run_folder(partial, failed)
        print(f"run failed; what it produced is in {failed}", file=sys.stderr)
        raise
    move_run_folder(partial, final)
    print(f"run folder: {final}")
    ok = _print_summary(result)
    if not ok and args.check:
        return 1
    return EXIT_DEGRADED if result["outcome"]["outcome"] == "degraded" else 0


def _write_failure(folder: Path, mcap_path: Path, exc: BaseException) -> None:
    """metrics.json of a failed run: the reason, no metrics (they would be of part of a run)."""
    from tether_sim.run_folders import write_failure

    if isinstance(exc, KeyboardInterrupt):
        reason = "interrupted (SIGINT)"
    elif isinstance(exc, SystemExit) and isinstance(exc.code, int) and exc.code > 128:
        reason = f"stopped by {signal.Signals(exc.code - 128).name} (exit {exc.code})"
    else:
        reason = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    try:
        write_failure(folder, reason)
        (folder / "metrics.json").write_text(json.dumps(
            {"log": str(mcap_path), "failed": True, "reason": reason}, indent=2) + "\n")
    except OSError as exc:  # e.g. the disk that stopped the run is still full
        print(f"tethersim: could not write the failure reason into {folder}: "
              f"{exc.strerror or exc}", file=sys.stderr)


def cmd_analyze(args) -> int:
    path = Path(args.log)
    is_dir = path.is_dir()
    stale = path if is_dir else path.parent
    if stale.name.endswith(".partial"):  # a run folder: still running, or left by a dead runner
        from tether_sim.run_folders import mark_failed, stale_reason

        why = stale_reason(stale)
        if why is not None:
            moved = mark_failed(stale, why)
            print(f"tethersim: marked {stale.name} failed ({why}): {moved}", file=sys.stderr)
            path = moved if is_dir else moved / path.name
    if is_dir:  # a run folder: its log
        logs = sorted(path.glob("*.mcap"))
        if len(logs) != 1:
            print(f"tethersim: error: {path} holds {len(logs)} .mcap logs; name one",
                  file=sys.stderr)
            return 2
        path = logs[0]
    out = Path(args.out) if args.out else path.parent / f"{path.stem}-analysis"
    result = analyze_log(path, out)
    print(f"metrics and figures in {out}")
    ok = _print_summary(result)
    if not result["complete"]:
        print(f"tethersim: error: {_partial_log_line(result)}; metrics.json says complete: "
              "false", file=sys.stderr)
        return EXIT_PARTIAL_LOG
    return 0 if ok or not args.check else 1


def _partial_log_line(result: dict) -> str:
    states = result["states"]
    closed = "" if result["log_closed"] else "the log was not closed by its writer (truncated); "
    of = (f"of {states['expected']:,} expected ({states['expected_from']})"
          if states["expected"] is not None else "(the expected count is unknown)")
    return f"{closed}it holds {states['in_log']:,} states {of}"


def cmd_export(args) -> int:
    """One row per state step (tether_sim.analysis.dataframe) as CSV or Parquet."""
    from tether_sim.analysis import RunData
    from tether_sim.analysis.dataframe import MissingExtraError, require_table_format, write_table

    fmt, out = ("csv", args.csv) if args.csv else ("parquet", args.parquet)
    try:
        require_table_format(fmt)  # before reading the log
    except MissingExtraError as exc:
        print(f"tethersim: error: {exc}", file=sys.stderr)
        return 1
    data = RunData.from_log(args.log)
    frame = data.to_dataframe()
    write_table(frame, out, fmt)
    print(f"{len(frame)} steps x {len(frame.columns)} columns in {out}")
    if not data.log_complete:
        print(f"tethersim: error: {args.log} was not closed by its writer (truncated): the "
              "table holds the steps before the damage only", file=sys.stderr)
        return EXIT_PARTIAL_LOG
    return 0


def cmd_replay(args) -> int:
    from tether_sim.replay import replay, wait_from_args

    stats = replay(args.log, rate=args.rate or 0.0, topics=args.topics, domain_id=args.domain_id,
                   wait_for_subscribers_s=wait_from_args(args))
    print(f"replayed {stats.messages} messages in {stats.wall_time_s:.2f} s: "
          + ", ".join(f"{t} {n}" for t, n in sorted(stats.per_topic.items())))
    if not stats.complete:
        print("tethersim: error: the log is truncated: only the messages before the damage were "
              "replayed", file=sys.stderr)
        return 1
    return 0


def cmd_check(args) -> int:
    s = load_scenario_naming_file(args.scenario)
    controller = (f"controller {s.controller_name}" if s.controller_name is not None
                  else "no controller")
    print(f"{s.name}: model {s.model_name}, {controller}, "
          f"{s.run.n_steps} steps of {s.run.control_period_s} s, {len(s.expect)} expectations")
    if s.controller_name is None:
        print(f"tethersim: warning: {NO_CONTROLLER_WARNING}", file=sys.stderr)
    return 0


def cmd_wiring(args) -> int:
    """The nodes, parameters and topics a run of the scenario would have."""
    import yaml

    from tether_base.scenario import load_scenario
    from tether_base.wiring import SCENARIO_FILE_PARAMETER

    scenario = load_scenario(args.scenario)
    if args.json:  # for the launch file, which runs under the ros2 CLI's Python, not ours
        import json
        from pathlib import Path

        wiring = scenario.wiring.with_run(
            {SCENARIO_FILE_PARAMETER: str(Path(args.scenario).resolve())}, args.output_path)
        print(json.dumps(wiring.to_dict(), indent=1))
        return 0
    wiring = scenario.wiring.with_run({"run_spec": "<run folder>/run_spec.json"},
                                      f"<run folder>/{scenario.name}.mcap")
    print(wiring.describe())
    if args.parameters:
        print(yaml.safe_dump(wiring.parameters(), sort_keys=False), end="")
    return 0


def cmd_linearize(args) -> int:
    """A and B of the scenario's model at its equilibrium or initial state, eigenvalues in units of
    the orbit rate, controllability and observability ranks (tether_base.linear_analysis)."""
    from tether_base.linear_analysis import format_report, report
    from tether_base.scenario import initial_state_kwargs
    from tether_base.registry import load_path, model_plug

    scenario = load_scenario_naming_file(args.scenario)
    plug = model_plug(scenario.model_name)
    if plug.linear_analysis is None:
        print(f"tethersim: error: model {scenario.model_name!r} of {args.scenario} does not "
              "linearize (its ModelPlug has no linear_analysis)", file=sys.stderr)
        return 2
    model = scenario.build_model()
    x0 = model.initial_state(**initial_state_kwargs(scenario.initial_state))
    function = load_path(plug.linear_analysis, f"model {scenario.model_name!r}: linear_analysis")
    systems = function(model, x0, args.at)
    if args.json:
        print(json.dumps(json_safe({"scenario": scenario.name, "model": scenario.model_name,
                                     "at": args.at or "the model's default", **report(systems)}),
                         indent=1))
        return 0
    print(f"{scenario.name}: model {scenario.model_name}")
    print(format_report(systems, matrices=not args.no_matrices))
    return 0


def add_model_studies(subparsers) -> None:
    """The subcommands every registered model contributes (ModelPlug.studies): each study's
    function adds its own parser; this module names no model."""
    from tether_base.registry import load_path, model_studies

    for command, path in model_studies().items():
        if command in subparsers.choices:
            raise ScenarioError(f"a model's study {command!r} ({path}) has the name of a "
                                "tethersim command")
        load_path(path, f"study {command!r}")(subparsers)


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(prog="tethersim", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                help="what to do (tethersim COMMAND -h: its options)")
    run = sub.add_parser("run", help="run a scenario (over ROS 2 unless --inprocess)")
    run.add_argument("scenario", help="scenario YAML file (e.g. config/scenarios/retrieval.yaml)")
    run.add_argument("--out", default="runs", type=output_folder,
                     help="folder that receives the run folder (default runs/)")
    run.add_argument("--inprocess", action="store_true", help="one process, no ROS")
    run.add_argument("--controller-node", metavar="NAME", default=None,
                     help="close the loop on your own ROS 2 node NAME instead of the scenario's "
                          "controller (controller external; the scenario's expectations are "
                          "reported as not applicable)")
    run.add_argument("--domain-id", type=domain_id, default=None,
                     help="ROS_DOMAIN_ID (default: a private one)")
    run.add_argument("--timeout", type=positive_float, default=None,
                     help="wall-time limit of the run, s")
    run.add_argument("--check", action="store_true", help="exit 1 if an expectation is not met")
    run.add_argument("--quiet", action="store_true", help="no progress line while the run steps")
    run.set_defaults(func=cmd_run)
    ana = sub.add_parser("analyze", help="metrics and figures from an MCAP log")
    ana.add_argument("log", help="MCAP log of a run (runs/<run>/<scenario>.mcap)")
    ana.add_argument("--out", default=None, type=output_folder,
                     help="folder for metrics.json and figures/ (default: <log name>-analysis "
                          "beside the log)")
    ana.add_argument("--check", action="store_true", help="exit 1 if an expectation is not met")
    ana.set_defaults(func=cmd_analyze)
    exp = sub.add_parser("export",
                         help="a log as a table: one row per state step, columns with units",
                         description="Write a log's states, with the command answering each step, "
                         "as one row per step (columns step, time_s, theta_rad, r_dot_m_s, "
                         "tension_<tether>_N, energy_J, outputs, mode, cmd_<channel>, ...; "
                         "see RunData.to_dataframe). Needs pandas: "
                         "pip install 'tethersim[notebook]'.")
    exp.add_argument("log", help="the run's MCAP log")
    fmt = exp.add_mutually_exclusive_group(required=True)
    fmt.add_argument("--csv", metavar="OUT.csv", type=output_file,
                     help="write CSV (no index column) to this file")
    fmt.add_argument("--parquet", metavar="OUT.parquet", type=output_file,
                     help="write Parquet to this file "
                          "(needs pyarrow: pip install 'tethersim[parquet]')")
    exp.set_defaults(func=cmd_export)
    rep = sub.add_parser("replay", help="republish an MCAP log on its topics")
    from tether_sim.replay import add_replay_arguments

    # log, --rate, --topics, --domain-id, --wait-for-subscribers, --no-wait
    add_replay_arguments(rep)
    rep.set_defaults(func=cmd_replay)
    chk = sub.add_parser("check", help="validate a scenario file")
    chk.add_argument("scenario", help="scenario YAML file to validate")
    chk.set_defaults(func=cmd_check)
    wir = sub.add_parser("wiring", help="print the nodes and topics of a scenario's run")
    wir.add_argument("scenario", help="scenario YAML file")
    wir.add_argument("--parameters", action="store_true", help="also every node's parameters")
    wir.add_argument("--json", action="store_true",
                     help="the wiring as JSON (the launch file reads it)")
    wir.add_argument("--output-path", default="", help="with --json: the recorder's MCAP file")
    wir.set_defaults(func=cmd_wiring)
    lin = sub.add_parser("linearize", help="A, B, eigenvalues (units of the orbit rate), "
                         "controllability and observability ranks of a scenario's model")
    lin.add_argument("scenario", help="scenario YAML file")
    lin.add_argument("--at", choices=("equilibrium", "initial"), default=None,
                     help="operating point: the equilibrium or the scenario's initial state "
                          "(default: the model's choice, docs/linearize.md)")
    lin.add_argument("--json", action="store_true", help="the whole report as JSON")
    lin.add_argument("--no-matrices", action="store_true", help="text without A and B")
    lin.set_defaults(func=cmd_linearize)
    add_model_studies(sub)  # e.g. `tethersim poles`: the commands the models contribute
    from tether_sim.campaign.cli import add_parser as add_sweep_parser

    add_sweep_parser(sub)  # `tethersim sweep`: campaigns (tether_sim/campaign, docs/campaigns.md)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_environment(parser, args.command)
    try:
        return args.func(args)
    except (ScenarioError, ParameterError) as exc:
        print(f"tethersim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tethersim: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a failed run: say what, keep the traceback out of the way
        from tether_sim.logs import LogError

        if isinstance(exc, LogError):
            print(f"tethersim: error: {exc}", file=sys.stderr)
            return 2
        print(f"tethersim: run failed: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
