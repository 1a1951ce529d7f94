"""`tethersim` help texts and `tethersim check` messages (issue 8, items 8 and 10)."""

import argparse

import yaml

from tether_sim.cli import build_parser, main

BASE = "config/scenarios/retrieval.yaml"


def _actions_without_help(parser: argparse.ArgumentParser, path: str) -> list[str]:
    missing = []
    for action in parser._actions:
        name = f"{path} {'/'.join(action.option_strings) or action.dest}"
        if not action.help or action.help == argparse.SUPPRESS or not str(action.help).strip():
            missing.append(name)
        if isinstance(action, argparse._SubParsersAction):
            helped = {a.dest: a.help for a in action._choices_actions}
            for command, sub in action.choices.items():
                if not (helped.get(command) or "").strip():
                    missing.append(f"{path} {command} (the subcommand)")
                missing += _actions_without_help(sub, f"{path} {command}")
    return missing


def test_every_positional_option_and_subcommand_has_help():
    parser = build_parser()
    assert _actions_without_help(parser, "tethersim") == []
    # the walk sees what matters: subcommands, positionals and options
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert {"run", "analyze", "replay", "check", "wiring", "poles"} <= set(sub.choices)
    dests = {a.dest for a in sub.choices["replay"]._actions}
    assert {"log", "rate", "wait_for_subscribers", "no_wait"} <= dests


def test_check_warns_that_a_scenario_without_controller_ignores_commands(tmp_path, capsys):
    data = yaml.safe_load(open(BASE).read())
    del data["controller"]
    data.pop("expect")
    path = tmp_path / "uncontrolled.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["check", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "controller None" not in out and "no controller" in out
    assert ("warning: no controller: the sim integrates zero commands; commands published on "
            "/tether/command are ignored") in err


def test_check_of_a_controlled_scenario_does_not_warn(capsys):
    assert main(["check", BASE]) == 0
    out, err = capsys.readouterr()
    assert "controller lyapunov" in out and "warning" not in err


def test_yaml_errors_name_the_file_not_a_unicode_string(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nmodel: [unclosed\n")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "<unicode string>" not in err
    # the file, then where in it (tether_base.scenario_yaml reports the parser's position)
    assert f"{path}: malformed YAML at line" in err
