# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Every page of ``docs/results/`` is what its command writes today (a stale page fails).

``make test`` runs the comparison's first two scenarios (paper, uncertain) and checks their
sections and data against the committed page; ``make results-check`` (marker ``results``)
runs every page's whole command (:data:`~mobile_robot_control.analysis.results.PAGES`: the
comparison, the Monte Carlo study, the physics comparison, the tuning, some 25 minutes on 2
cores) into a temporary folder and checks each page and its data equal the committed ones.
``make results`` rewrites them.
"""

import json
import os
import re
import subprocess
import sys

import pytest

from conftest import REPO
from mobile_robot_control.analysis.results import ALSO, command, PAGES

RESULTS = os.path.join(REPO, 'docs', 'results')
BIN = os.path.dirname(sys.executable)


def _read(path):
    with open(path, encoding='utf-8') as f:
        return f.read()


def _sections(text):
    """Return ``{heading: text}`` of a page's ``## `` sections."""
    parts = re.split(r'^## ', text, flags=re.M)
    return {p.split('\n', 1)[0]: p for p in parts[1:]}


@pytest.mark.slow
def test_the_comparison_page_is_current_for_its_first_scenarios(tmp_path):
    names = ['paper', 'uncertain']
    cmd = command('compare', str(tmp_path), BIN) + ['--scenarios', *names, '--no-tuning',
                                                    '--no-rates', '--no-reverse']
    subprocess.run(cmd, check=True, cwd=REPO, capture_output=True, timeout=600)
    got, want = (_sections(_read(os.path.join(d, 'compare.md'))) for d in (tmp_path, RESULTS))
    for name in names:
        assert got[name] == want[name], f'docs/results/compare.md, {name}: run `make results`'
    data = json.loads(_read(os.path.join(tmp_path, 'compare.json')))
    committed = json.loads(_read(os.path.join(RESULTS, 'compare.json')))
    assert {n: committed[n] for n in names} == data


@pytest.mark.results
@pytest.mark.timeout(3600)
@pytest.mark.parametrize('page', sorted(PAGES))
def test_a_results_page_regenerates_equal_to_the_committed_one(tmp_path, page):
    subprocess.run(command(page, str(tmp_path), BIN, also_in_folder=True), check=True,
                   cwd=REPO, capture_output=True, timeout=3600)
    # a page names where its other file went: here the temporary folder, committed its place
    moved = ({os.path.join(str(tmp_path), os.path.basename(ALSO[page][1])): ALSO[page][1]}
             if page in ALSO else {})
    for name in PAGES[page][2]:
        got = _read(os.path.join(tmp_path, name))
        for here, committed in moved.items():
            got = got.replace(here, committed)
        assert got == _read(os.path.join(RESULTS, name)), \
            f'docs/results/{name} is stale: run `make results`'
    if page in ALSO:
        path = ALSO[page][1]
        assert _read(os.path.join(tmp_path, os.path.basename(path))) == \
            _read(os.path.join(REPO, path)), f'{path} is stale: run `make results`'
