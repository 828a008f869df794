# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Setuptools script of the ament_python package mobile_robot_control."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'mobile_robot_control'

NODES = [
    'reference_cart',
    'kinematic_commander',
    'dynamic_controller',
    'plant_simulator',
    'bringup',
    'recorder',
    'player',
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mobile_robot_control maintainers',
    maintainer_email='maintainers@mobile-robot-control.invalid',
    description='Robust adaptive torque-level control of a nonholonomic mobile robot (ROS 2).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            f'{name} = {package_name}.nodes.{name}:main' for name in NODES
        ] + [
            'mobile-robot-sim = mobile_robot_control.cli:sim_main',
            'mobile-robot-report = mobile_robot_control.cli:report_main',
            'mobile-robot-compare = mobile_robot_control.cli:compare_main',
        ],
    },
)
