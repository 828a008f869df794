# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Copyright and license headers, in place of ``ament_copyright`` (not on PyPI).

Every .py file of the package, its tests and benchmarks, and ``setup.py`` starts (after an
optional ``#!`` line) with ``# Copyright <year> <holder>`` and
``# SPDX-License-Identifier: Apache-2.0``, the license that ``package.xml`` declares.
"""

import os
import re

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROOTS = ('mobile_robot_control', 'test', 'benchmarks', 'launch')
COPYRIGHT = re.compile(r'^# Copyright (19|20)\d\d(-(19|20)\d\d)? \S.*$')
SPDX = '# SPDX-License-Identifier: Apache-2.0'


def checked_files(repo):
    """Return the files whose header is checked, relative to ``repo``."""
    out = ['setup.py'] if os.path.exists(os.path.join(repo, 'setup.py')) else []
    for root in ROOTS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(repo, root)):
            dirnames[:] = sorted(d for d in dirnames if d[0] not in '._')
            out.extend(os.path.relpath(os.path.join(dirpath, f), repo)
                       for f in sorted(filenames) if f.endswith('.py'))
    return out


def header_problem(path):
    """Return why ``path`` lacks the header, or ``None`` when it has it."""
    with open(path, encoding='utf-8') as f:
        lines = f.read().splitlines()[:3]
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]
    if not lines or not COPYRIGHT.match(lines[0]):
        return 'first line is not "# Copyright <year> <holder>"'
    if len(lines) < 2 or lines[1].strip() != SPDX:
        return f'second line is not "{SPDX}"'
    return None


def missing_headers(repo):
    """Return ``['path: reason', ...]`` for every checked file without the header."""
    out = []
    for rel in checked_files(repo):
        problem = header_problem(os.path.join(repo, rel))
        if problem:
            out.append(f'{rel}: {problem}')
    return out


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    files = checked_files(REPO)
    assert 'setup.py' in files and os.path.join('test', 'test_copyright.py') in files
    problems = missing_headers(REPO)
    assert not problems, 'Files without the copyright header:\n' + '\n'.join(problems)


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright_check_fails_without_the_header(tmp_path):
    pkg = tmp_path / 'mobile_robot_control'
    pkg.mkdir()
    good = '# Copyright 2026 mobile_robot_control contributors\n' + SPDX + '\n'
    (tmp_path / 'setup.py').write_text(good, encoding='utf-8')
    (pkg / 'ok.py').write_text('#!/usr/bin/env python3\n' + good + '"""Doc."""\n',
                               encoding='utf-8')
    (pkg / 'none.py').write_text('"""No header."""\n', encoding='utf-8')
    (pkg / 'no_spdx.py').write_text('# Copyright 2026 someone\n\n', encoding='utf-8')
    (pkg / 'other.py').write_text('# Copyright 2026 someone\n# SPDX-License-Identifier: MIT\n',
                                  encoding='utf-8')
    (pkg / 'empty.py').write_text('', encoding='utf-8')
    (pkg / 'notes.txt').write_text('not python\n', encoding='utf-8')
    problems = missing_headers(str(tmp_path))
    assert sorted(p.split(':')[0] for p in problems) == [
        os.path.join('mobile_robot_control', n) for n in
        ('empty.py', 'no_spdx.py', 'none.py', 'other.py')]
