# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The pages of ``docs/results/``: the command that writes each, and one run that writes them all.

``python -m mobile_robot_control.analysis.results --out docs/results [--pages NAME ...]``
(``make results``) runs each page's command with ``--out`` (``--report`` for the tuning)
set to the folder; ``test/test_results_pages.py`` runs them into a temporary folder and
checks that each page and its data equal the committed ones (``make results-check``). Every
page is a deterministic function of the package and its scenarios (seeded draws, no
timings), so that a page that no longer equals what the code gives is a stale page.
"""

import argparse
import os
import subprocess
import sys

# page -> (the command line, without its output folder; the option that takes the folder;
# the files it writes there that are compared: not the figures, which draw the same runs)
PAGES = {
    'compare': (['compare_controllers'], '--out', ('compare.md', 'compare.json')),
    'montecarlo': (['montecarlo', '--n', '1000', '--seed', '1', '--duration', '30'], '--out',
                   ('montecarlo.md', 'montecarlo.json')),
    'physics': (['compare_physics'], '--out', ('physics.md', 'physics.json')),
    'tuning': (['tune', '--scenario', 'config/uncertain.yaml', '--trials', '40', '--plants',
                '128', '--duration', '20', '--seed', '1', '--holdout', '500',
                '--holdout-seed', '1001', '--quantile', '95', '--gains', 'k4', 'gamma',
                'sigma', 'eps', '--max-saturated', '0.05'], '--report',
               ('tuning.md', 'tuning.json')),
}
# files a page's command writes outside its folder: option -> the committed file
ALSO = {'tuning': ('--out', os.path.join('config', 'studies', 'uncertain_tuned.yaml'))}


def command(page, folder, bindir=None, also_in_folder=False):
    """
    Return the command line that writes ``page`` into ``folder``.

    :data:`ALSO`'s files go to their committed place, or into ``folder`` too.
    """
    args, option, _ = PAGES[page]
    exe = args[0] if bindir is None else os.path.join(bindir, args[0])
    cmd = [exe, *args[1:], option, folder]
    if page in ALSO:
        flag, path = ALSO[page]
        cmd += [flag, os.path.join(folder, os.path.basename(path)) if also_in_folder else path]
    return cmd


def main(argv=None):
    """Write the pages; return the exit status (the first failing command's)."""
    ap = argparse.ArgumentParser(prog='results', description='write the pages of docs/results')
    ap.add_argument('--out', default=os.path.join('docs', 'results'), help='output folder')
    ap.add_argument('--pages', nargs='+', choices=sorted(PAGES), default=list(PAGES))
    args = ap.parse_args(argv)
    bindir = os.path.dirname(sys.executable)
    for page in args.pages:
        cmd = command(page, args.out, bindir)
        print(' '.join(cmd), file=sys.stderr, flush=True)
        status = subprocess.call(cmd)
        if status != 0:
            return status
    return 0


if __name__ == '__main__':
    sys.exit(main())
