# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The cost of SROS2: lockstep control steps per second, secured against unsecured.

Prints a markdown section (progress on stderr). The paper scenario in lockstep, as four node
processes and as ``bringup`` (one process), each run three ways, alternating: unsecured on
the wheels' Fast DDS; unsecured on ``../shared/secure-dds``'s Fast DDS (the same version
built with DDS-Security, security off: what the library alone costs); secured
(``ROS_SECURITY_ENABLE=true``, ``ROS_SECURITY_STRATEGY=Enforce``, a keystore made from
``security/policy.xml`` by ``ros2 security generate_artifacts``: every message signed and
encrypted between participants). The rate is the plant's own (its ``finished after ...
steps/s`` line: from ``t = 0`` to the last step). Needs ``../shared/ros2-tools`` and
``../shared/secure-dds``; without them the section says so.
"""

import os
import re
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
SHARED = os.path.join(os.path.dirname(REPO), 'shared')
CONFIG = os.path.join(REPO, 'config', 'paper.yaml')
POLICY = os.path.join(REPO, 'security', 'policy.xml')
NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator')
ROOT = '/mobile_robot_control'
STEPS = 1500
RATE = re.compile(r'finished after [\d.]+ s simulated \((\d+) steps in [\d.]+ s of wall '
                  r'time, (\d+) steps/s\)')
sys.path.insert(0, HERE)


def _sourced(script, args, env):
    """Return ``env`` as ``source script args`` leaves it."""
    proc = subprocess.run(['bash', '-c', f'source "{script}" {args} && env -0'], env=env,
                          capture_output=True, timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f'source {script}: {proc.stderr.decode().strip()[-300:]}')
    return dict(item.split('=', 1) for item in proc.stdout.decode().split('\0') if '=' in item)


def environments(folder):
    """Return ``{way: environment}`` of the three ways, or raise RuntimeError: why not."""
    tools = os.path.join(SHARED, 'ros2-tools', 'install.sh')
    secure = os.path.join(SHARED, 'secure-dds', 'env.bash')
    for path in (tools, secure):
        if not os.path.isfile(path):
            raise RuntimeError(f'{os.path.dirname(path)} is absent')
    proc = subprocess.run(['bash', tools, sys.prefix], capture_output=True, text=True,
                          timeout=600)
    if proc.returncode != 0:
        raise RuntimeError(f'ros2-tools install: {proc.stdout + proc.stderr}'.strip()[-300:])
    from soak import claim_domain
    base = dict(os.environ, ROS_DOMAIN_ID=str(claim_domain()),
                ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    base = _sourced(os.path.join(sys.prefix, 'ros2-tools.bash'), '', base)
    keystore = os.path.join(folder, 'keystore')
    proc = subprocess.run(['ros2', 'security', 'generate_artifacts', '-k', keystore, '-p',
                           POLICY], env=base, capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f'generate_artifacts: {proc.stdout + proc.stderr}'.strip()[-300:])
    secure_libs = _sourced(secure, f'"{sys.prefix}"', base)
    return {'unsecured': base,
            'unsecured, secure-dds build': secure_libs,
            'secured (Enforce)': dict(secure_libs, ROS_SECURITY_KEYSTORE=keystore,
                                      ROS_SECURITY_ENABLE='true',
                                      ROS_SECURITY_STRATEGY='Enforce')}


def _bin(name):
    return os.path.join(os.path.dirname(sys.executable), name)


def _rate(output):
    m = RATE.search(output)
    if m is None:
        raise RuntimeError('no rate in the plant\'s output:\n' + output[-2000:])
    return int(m.group(2))


def four_processes(env, secured):
    """Return the plant's steps per second of the four nodes as four processes."""
    from bench_ros import _stop
    procs = []
    try:
        for node in NODES[:3]:
            enclave = ['--enclave', f'{ROOT}/{node}'] if secured else []
            procs.append(subprocess.Popen(
                [_bin(node), '--ros-args', '--params-file', CONFIG, '--log-level', 'warn',
                 *enclave], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        enclave = ['--enclave', f'{ROOT}/plant_simulator'] if secured else []
        plant = subprocess.run(
            [_bin('plant_simulator'), '--ros-args', '--params-file', CONFIG, '-p',
             f'duration_s:={STEPS / 100.0}', '-p', 'start_min_subscribers:=2', *enclave],
            env=env, capture_output=True, text=True, timeout=600)
        return _rate(plant.stdout + plant.stderr)
    finally:
        _stop(procs)


def one_process(env, secured):
    """Return the plant's steps per second of ``bringup`` (one process, one participant)."""
    enclave = ['--enclave', ROOT] if secured else []
    proc = subprocess.run([_bin('bringup'), '--duration', str(STEPS / 100.0), '--no-visualize',
                           '--quiet', *enclave, '--ros-args', '--params-file', CONFIG],
                          env=env, capture_output=True, text=True, timeout=600)
    return _rate(proc.stdout + proc.stderr)


def main(argv=None):
    """Measure each way, alternating, and print the markdown section."""
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=2, help='runs of each way (median)')
    ap.add_argument('--full', action='store_true', help='three runs of each way')
    args, _ = ap.parse_known_args(argv)
    repeats = max(3, args.repeats) if args.full else args.repeats
    lines = ['## SROS2: the cost of security (lockstep control steps per second)', '']
    with tempfile.TemporaryDirectory() as folder:
        try:
            envs = environments(folder)
        except RuntimeError as e:
            print('\n'.join(lines + [f'Not measured: {e}.']))
            return 0
        rows = {}
        for label, measure in (('4 processes', four_processes), ('1 process (bringup)',
                                                                 one_process)):
            runs = {way: [] for way in envs}
            for i in range(repeats):
                for way, env in envs.items():
                    rate = measure(env, way.startswith('secured'))
                    runs[way].append(rate)
                    print(f'  {label}, {way}, run {i + 1}: {rate} steps/s', file=sys.stderr)
            rows[label] = {way: statistics.median(r) for way, r in runs.items()}
    ways = list(envs)
    lines += [f'Paper scenario, {STEPS} steps, median of {repeats} runs (the three ways '
              'alternating); the rate is the plant\'s own, from `t = 0` to the last step. '
              '"secure-dds build": `../shared/secure-dds`\'s Fast DDS 2.14.5 built with '
              'DDS-Security, security off; secured: `ROS_SECURITY_ENABLE=true`, '
              '`ROS_SECURITY_STRATEGY=Enforce`, each process in its enclave of '
              '`security/policy.xml` (`bringup --enclave`), every message between '
              'participants signed and encrypted (sros2\'s governance).', '',
              '| processes | ' + ' | '.join(f'{w} [steps/s]' for w in ways)
              + ' | secured / unsecured | secured / unsecured, same build |',
              '|---' * (len(ways) + 3) + '|']
    for label, r in rows.items():
        lines.append(f'| {label} | ' + ' | '.join(f'{r[w]:.0f}' for w in ways)
                     + f' | {r[ways[2]] / r[ways[0]]:.2f} | {r[ways[2]] / r[ways[1]]:.2f} |')
    lines += ['', 'One process is one participant: its nodes\' messages stay inside it (Fast '
              'DDS\'s intra-process delivery), and security, which protects what goes between '
              'participants, costs nothing measurable there. Between processes every message is '
              'encrypted and signed by its writer and checked and decrypted by each reader.']
    print('\n'.join(lines))
    return 0


if __name__ == '__main__':
    sys.exit(main())
