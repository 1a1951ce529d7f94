"""Property-based fuzzing of the five parsers, in the suite (issue 20, item 6).

Each test runs one target of tests/fuzz_targets.py on 2,000 inputs, derandomized: the same
inputs every run (until Hypothesis, the strategies or the real files they start from change),
so a failure here is reproducible. Property: the input parses or the parser raises the
project's own error, nothing else, within the targets' time and memory bounds. A failure shows
the input as found and the exception's own traceback, not shrunk: shrinking an input that
fails slowly (a hang, memory that grows to the limit) can take Hypothesis's five-minute limit.
`python -m bench.fuzz --target NAME --first-only` shrinks it; `python -m bench.fuzz
--examples 10000` is the long run (random seeds, every distinct failure, shrunk).

The explicit examples are regressions of defects the fuzzing found and that were fixed.
"""

from __future__ import annotations

from datetime import timedelta

import pytest
from hypothesis import HealthCheck, Phase, example, given, settings

import fuzz_targets as ft

pytestmark = pytest.mark.slow

SUITE = settings(max_examples=2000, derandomize=True,
                 deadline=timedelta(milliseconds=ft.DEADLINE_MS),
                 phases=[Phase.explicit, Phase.generate, Phase.target],  # no shrinking: above
                 # the composite strategies draw a few hundred choices per input
                 suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module", autouse=True)
def workspace(tmp_path_factory):
    """The odd files and the small real log, built once; the warm-up keeps first-use costs
    (imports, compiled models, the first figure) out of the deadline."""
    ws = ft.use_workspace(tmp_path_factory.mktemp("fuzz"))
    ft.warm_up()
    return ws


@SUITE
@given(ft.scenario_inputs())
def test_fuzz_scenario_loader(inp):
    ft.fuzz_scenario(inp)


@SUITE
@given(ft.campaign_inputs())
def test_fuzz_campaign_spec(inp):
    ft.fuzz_campaign(inp)


@SUITE
@given(ft.cdr_inputs())
def test_fuzz_cdr_decoder(inp):
    ft.fuzz_cdr(inp)


@SUITE
@given(ft.mcap_inputs())
# open_log of a FIFO hung in open() (and with it analyze, export and replay)
@example(ft.McapInput(odd_file="fifo"))
# a command-publishers record nested 3,000 deep: RecursionError from command_publishers()
@example(ft.McapInput("built", metadata=((
    "tethersim_command_publishers", {"integrated_node": "x", "nodes": '["x"]', "runs": "[" * 3000}),
)))
def test_fuzz_mcap_reader(inp):
    ft.fuzz_mcap(inp)


@SUITE
@given(ft.cli_inputs())
@example(ft.CliInput(("analyze", ft.WsPath("fifo"))))  # hung in open_log, as above
def test_fuzz_command_line(inp):
    ft.fuzz_cli(inp)
