# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
flake8 as the ROS ament_python template runs it, plus what it checks on this machine.

``ament_flake8`` uses its own configuration (``ament_flake8/configuration/ament_flake8.ini``:
``max-line-length = 99``; the repository's ``setup.cfg`` [flake8] section says the same for
a plain ``flake8`` run). Quote style (flake8-quotes), import order (flake8-import-order,
google style), builtins, comprehensions and docstrings are plugins: a Jazzy install has them
as ``ament_flake8`` dependencies, PyPI's ``ros-jazzy-ament-flake8`` does not pull them in.
So the single-quote rule of the style guide is checked here by :func:`double_quoted`, which
follows flake8-quotes' defaults (inline strings in single quotes unless that needs an
escape; triple-quoted strings are free).
"""

import io
import json
import os
import subprocess
import sys
import tokenize

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SKIP_DIRS = {'build', 'install', 'log', 'runs'}


def python_files(root):
    """Return the .py files ament_flake8 checks under ``root`` (no dot or underscore dirs)."""
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames
                             if d[0] not in '._' and d not in SKIP_DIRS
                             and not os.path.exists(os.path.join(dirpath, d, 'AMENT_IGNORE')))
        out.extend(os.path.join(dirpath, f) for f in sorted(filenames) if f.endswith('.py'))
    return out


def _string_body(text):
    start = 0
    while text[start] not in '\'"':
        start += 1
    return text[start:], text[:start]


def double_quoted(source):
    """Return ``(line, col)`` of each inline string in double quotes that needs none."""
    found = []
    tokens = list(tokenize.generate_tokens(io.StringIO(source).readline))
    fstring_start = getattr(tokenize, 'FSTRING_START', None)
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if tok.type == tokenize.STRING:
            quoted, _ = _string_body(tok.string)
            if quoted.startswith('"') and not quoted.startswith('"""') \
                    and "'" not in quoted[1:-1]:
                found.append(tok.start)
        elif fstring_start is not None and tok.type == fstring_start:  # Python >= 3.12
            quoted, _ = _string_body(tok.string)
            depth, body, j = 1, '', i + 1
            while j < len(tokens) and depth:
                if tokens[j].type == fstring_start:
                    depth += 1
                elif tokens[j].type == tokenize.FSTRING_END:
                    depth -= 1
                if depth:
                    body += tokens[j].string
                j += 1
            if quoted == '"' and "'" not in body:
                found.append(tok.start)
        i += 1
    return found


def _ament_flake8(cwd):
    """
    Run ament_flake8 as its test template does, in a fresh interpreter; return (rc, errors).

    flake8 forks worker processes: forked from this test process, where other tests have
    started rclpy's middleware threads, they crashed (segmentation faults in the workers).
    """
    code = ('import json, sys\n'
            'from ament_flake8.main import main_with_errors\n'
            'rc, errors = main_with_errors(argv=[])\n'
            'sys.stdout.write(json.dumps([rc, list(errors)]))\n')
    out = subprocess.run([sys.executable, '-c', code], cwd=str(cwd), capture_output=True,
                         text=True, check=False)
    assert out.stdout, out.stderr
    rc, errors = json.loads(out.stdout.strip().splitlines()[-1])
    return rc, errors


@pytest.mark.slow
@pytest.mark.flake8
# linting every file takes ~20 s on a quiet machine, minutes on a loaded one
@pytest.mark.timeout(600)
@pytest.mark.linter
def test_flake8():
    rc, errors = _ament_flake8(REPO)
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)


@pytest.mark.slow
@pytest.mark.flake8
@pytest.mark.linter
def test_flake8_checks_99_columns(tmp_path):
    (tmp_path / 'fits.py').write_text("X = '" + 'a' * 93 + "'\n", encoding='utf-8')
    (tmp_path / 'long.py').write_text("X = '" + 'a' * 94 + "'\n", encoding='utf-8')
    assert len(open(tmp_path / 'fits.py').readline().rstrip('\n')) == 99
    rc, errors = _ament_flake8(tmp_path)
    assert rc == 1
    assert len(errors) == 1 and 'long.py:1:100: E501 line too long (100 > 99' in errors[0]


@pytest.mark.slow
@pytest.mark.flake8
@pytest.mark.linter
def test_single_quotes():
    bad = []
    for path in python_files(REPO):
        with open(path, encoding='utf-8') as f:
            source = f.read()
        rel = os.path.relpath(path, REPO)
        bad.extend(f'{rel}:{line}:{col + 1}: Q000 double quotes found but single quotes '
                   'preferred' for line, col in double_quoted(source))
    assert not bad, '\n'.join(bad)


def test_the_quote_check_itself():
    source = ('a = "x"\n'
              "b = 'x'\n"
              'c = "it\'s"\n'
              'd = """doc"""\n'
              'e = f"{a}"\n'
              'g = rb"x"\n')
    assert [pos[0] for pos in double_quoted(source)] == [1, 5, 6]


def test_python_files_skip_hidden_and_build_dirs(tmp_path):
    for d in ('pkg', '.venv', '_private', 'build'):
        (tmp_path / d).mkdir()
        (tmp_path / d / 'm.py').write_text('', encoding='utf-8')
    assert python_files(str(tmp_path)) == [str(tmp_path / 'pkg' / 'm.py')]
