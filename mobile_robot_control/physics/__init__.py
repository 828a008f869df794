# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The plants behind one interface: eq. 12 (the core's) and MuJoCo (imported only here).

:func:`make_plant` chooses by the configuration's ``engine``; a plant is chosen, never
patched. Both give ``config``, ``t``, ``applied``, ``reset``, ``step``, ``odometry``,
``joint_state``, ``slip``, ``snapshot``/``restore``, ``diverged``, ``check_config`` and
``set_config`` (:class:`~..core.model.Plant`, :class:`.mujoco_plant.MujocoPlant`);
:func:`batch_plant` does the same for the N robots of the batch simulator
(:class:`~..core.batch.BatchPlantSim`, :class:`.mujoco_batch.MujocoBatchPlant`). The MuJoCo
modules, and ``mujoco`` with them, are imported for ``engine: mujoco`` only.
"""

from ..core.errors import ParameterError
from ..core.model import Plant, traction_config_params


def make_plant(config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
    """
    Return the plant of ``config`` (a ``PlantConfig``) at ``pose`` moving at ``twist``.

    :raises ParameterError: for a robot MuJoCo cannot have (an impossible robot, a bad
        model file, mode kinematic) or a missing ``mujoco`` package.
    """
    if config.engine == 'mujoco':
        try:
            from .mujoco_plant import MujocoPlant
        except ImportError as e:
            raise ParameterError('engine', f'mujoco needs the mujoco package (pip install '
                                           f'mujoco; rosdep key python3-mujoco-pip): {e}') \
                from None
        return MujocoPlant(config, pose=pose, twist=twist, t=t)
    return Plant(config, pose=pose, twist=twist, t=t)


def batch_plant(plants, total_steps=1000, sub=1):
    """
    Return the batch plant of ``plants`` (a ``PlantBatch``) by their engine.

    ``simulate_batch``'s ``plant_factory``: ``total_steps`` caps the noise drawn ahead,
    ``sub`` is the physics steps per control period.

    :raises ParameterError: as :func:`make_plant`, for any robot of the batch.
    """
    if plants.base.get('engine') == 'mujoco':
        try:
            from .mujoco_batch import MujocoBatchPlant
        except ImportError as e:
            raise ParameterError('engine', f'mujoco needs the mujoco package (pip install '
                                           f'mujoco; rosdep key python3-mujoco-pip): {e}') \
                from None
        return MujocoBatchPlant(plants, total_steps=total_steps, sub=sub)
    from ..core.batch import BatchPlantSim
    return BatchPlantSim(plants, total_steps=total_steps, sub=sub)


def check_config(config):
    """
    Raise :class:`ParameterError` for a configuration whose robot cannot be made.

    Without building it: a generated MuJoCo robot must be possible (:func:`.mjcf.layout`);
    a model file is read when the plant is made. eq. 12's traction limit needs wheel loads
    (:func:`~..core.model.wheel_loads`).
    """
    if config.engine == 'mujoco' and not config.model_file:
        from .mjcf import layout, need_dynamic
        need_dynamic(config)
        layout(config)
    elif config.engine == 'eq12' and config.traction_limit and config.mode == 'dynamic':
        traction_config_params(config)
