# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The batch plant's compiled loop takes the scalar plant's RK4 steps, bit for bit."""

import os
import subprocess
import sys

import numpy as np
import pytest

from mobile_robot_control.core import model as M
from mobile_robot_control.core.kernels import integrate_batch

N = 60


def _case(seed):
    rng = np.random.default_rng(seed)
    state = np.vstack([rng.normal(size=(5, N)), np.zeros((1, N))])   # v_y = 0: eq. 12
    p = np.abs(rng.normal(size=(8, N))) + 0.5            # m, I + m d^2, d, friction > 0
    p[7] = rng.uniform(0.005, 0.5, N)                    # coulomb_speed
    dist = rng.normal(size=(8, N)) * 5.0
    dist[4] = np.where(rng.random(N) < 0.5, 0.0, np.abs(dist[4]))   # omega: some none
    dist[5:7, rng.random(N) < 0.3] = 0.0                 # some without a step
    dist[7] = rng.uniform(0.0, 0.02, N)                  # step times inside the span
    command = rng.normal(size=(2, N)) * 20.0
    noise = rng.normal(size=(N, 10, 2))
    return state, p, dist, command, noise


@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('varies', [True, False])
@pytest.mark.parametrize('noisy', [True, False])
def test_each_robot_takes_the_steps_of_the_python_integrate(seed, varies, noisy):
    """integrate_batch of N robots equals the Python integrator robot by robot, to the last bit."""
    state, p, dist, command, noise = _case(seed)
    if not noisy:
        noise = noise[:, :0]
    out = state.copy()
    t0, h, n = 0.004, 1e-3, 10
    integrate_batch(out, p, dist, varies, command, noise, t0, h, n, False)
    for i in range(N):
        args = (float(command[0, i]), float(command[1, i]), tuple(dist[:, i].tolist()))
        ref = M.INTEGRATE_DYNAMICS(tuple(p[:, i].tolist()), tuple(state[:, i].tolist()), t0, h,
                                   n, args, varies, noise[i].tolist())
        assert tuple(out[:, i]) == ref, f'robot {i}'


def test_the_velocity_plant_takes_the_steps_of_the_python_integrate():
    """The kinematic mode's compiled steps (eq. 4 at the input velocity) equal the Python ones."""
    state, p, dist, command, noise = _case(3)
    out = state.copy()
    integrate_batch(out, p, dist, False, command, noise[:, :0], 0.0, 1e-3, 7, True)
    for i in range(N):
        ref = M.INTEGRATE_UNICYCLE(tuple(p[:, i].tolist()), tuple(state[:, i].tolist()), 0.0,
                                   1e-3, 7, (float(command[0, i]), float(command[1, i])), False,
                                   M.NO_NOISE)
        assert tuple(out[:, i]) == ref, f'robot {i}'


THREADS_CHILD = """
import sys
import numba
import numpy as np
sys.path.insert(0, sys.argv[1])
from test_kernels import _case
from mobile_robot_control.core.kernels import integrate_batch
state, p, dist, command, noise = _case(7)
integrate_batch(state, p, dist, True, command, noise, 0.0, 1e-3, 10, False)
print(numba.get_num_threads(), state.tobytes().hex())
"""


def test_the_batch_result_does_not_depend_on_the_number_of_threads():
    """integrate_batch on one and on two of numba's threads gives the same bits."""
    here = os.path.dirname(os.path.abspath(__file__))
    out = {}
    for threads in ('1', '2'):
        run = subprocess.run([sys.executable, '-c', THREADS_CHILD, here], capture_output=True,
                             text=True, timeout=300, check=True,
                             env=dict(os.environ, NUMBA_NUM_THREADS=threads))
        used, bits = run.stdout.split()
        assert used == threads, 'the child runs on that many threads'
        out[threads] = bits
    assert out['1'] == out['2']


CHILD = """
import numpy as np
from mobile_robot_control.core import model as M
from mobile_robot_control.core.kernels import integrate_batch
p, x = (50.0, 6.5, 0.1, 1.0, 1.0, 0.0, 0.0, 0.01), (0.0, 0.0, 0.0, 0.5, 0.1, 0.0)
args = (10.0, 1.0, (0.0,) * 8)
state = np.array(x, dtype=float).reshape(6, 1)
integrate_batch(state, np.array(p).reshape(8, 1), np.zeros((8, 1)), False,
                np.array([[10.0], [1.0]]), np.zeros((1, 0, 2)), 0.0, 1e-3, 10, False)
print(state[3, 0], M.INTEGRATE_DYNAMICS(p, x, 0.0, 1e-3, 10, args, False, ())[3])
"""


@pytest.mark.slow
def test_an_edit_of_the_model_reaches_the_cached_compiled_plant(tmp_path):
    """
    Edit model.py's eq. 12 in a copy of the package: the compiled batch plant follows it.

    numba keys its cache by a function's own file; the batch kernel inlines model.py's
    functions, so that it kept the old equation after an edit of model.py (seen: 0.50191 m/s
    compiled against 0.50381 m/s in Python). Each run here compiles or loads from the cache.
    """
    import shutil
    shutil.copytree(os.path.join(os.path.dirname(M.__file__), '..'),
                    tmp_path / 'mobile_robot_control',
                    ignore=shutil.ignore_patterns('__pycache__', '*.pyc'))
    env = {k: v for k, v in os.environ.items() if k != 'NUMBA_CACHE_DIR'}
    env['PYTHONPATH'] = str(tmp_path)

    def run():
        out = subprocess.run([sys.executable, '-c', CHILD], capture_output=True, text=True,
                             cwd=tmp_path, env=env, timeout=300, check=True).stdout.split()
        return float(out[0]), float(out[1])
    compiled, python = run()
    assert compiled == python
    assert run() == (compiled, python)   # from the cache: the same
    model_py = tmp_path / 'mobile_robot_control' / 'core' / 'model.py'
    text = model_py.read_text()
    old = '(force - (bv * v + cv * tanh(v / sp))) / m + dw * w,'
    assert text.count(old) == 1
    model_py.write_text(text.replace(old, '2.0 * ' + old))
    edited, edited_python = run()
    assert edited_python != python, 'the edit changes the Python plant'
    assert edited == edited_python, 'and the compiled one, not a stale cache'


def test_only_the_batch_plant_loads_numba():
    """Importing the core, the simulators, the report and the nodes leaves numba unloaded."""
    code = ('import sys, mobile_robot_control.core.batch, mobile_robot_control.core.simulate, '
            'mobile_robot_control.core.identify, mobile_robot_control.analysis.report, '
            'mobile_robot_control.nodes.plant_simulator, mobile_robot_control.nodes.bringup; '
            "print('numba' in sys.modules); "
            'from mobile_robot_control.core.batch import BatchPlantSim, PlantBatch; '
            'from mobile_robot_control.core.scenario import default_scenario; '
            "BatchPlantSim(PlantBatch(default_scenario().values['plant_simulator'], 2)); "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    assert out.split() == ['False', 'True']


def test_the_noise_blocks_keep_each_robots_stream_whatever_the_steps_drawn():
    """_Noise gives robot i the scalar plant's uniform(-1, 1, 2) stream, across block refills."""
    from mobile_robot_control.core.batch import _Noise, PlantBatch
    from mobile_robot_control.core.scenario import default_scenario
    bounds = [[5.0, 1.0], [0.0, 0.0], [2.0, 3.0]]
    plants = PlantBatch(default_scenario().values['plant_simulator'], 3,
                        disturbance__noise_bound=bounds, disturbance__seed=[4, 0, 9])
    noise = _Noise(plants, total_steps=12, sub=4)   # blocks of 12 steps: refills below
    sizes = [4, 4, 3, 5, 7, 1, 12, 2]
    drawn = np.concatenate([noise.draw(n) for n in sizes], axis=1)
    assert drawn.shape == (3, sum(sizes), 2)
    for i, seed in enumerate([4, 0, 9]):
        expected = np.random.default_rng(seed).uniform(-1.0, 1.0, (sum(sizes), 2)) * bounds[i]
        np.testing.assert_array_equal(drawn[i], expected, err_msg=f'robot {i}')
