# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Setuptools script of the ament_python package mobile_robot_control."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'mobile_robot_control'

# One style of executable: a console_scripts entry with a snake_case name. setup.cfg puts
# them in lib/mobile_robot_control, where `ros2 run mobile_robot_control <name>` finds them;
# the Makefile links them into .venv/bin, so that the same names work from the venv.
CONSOLE_SCRIPTS = [
    # the nodes (bringup: the four loop nodes on one executor), each through entry.py: it
    # takes the stop signals before the node's modules load
    'reference_cart = mobile_robot_control.entry:reference_cart',
    'kinematic_commander = mobile_robot_control.entry:kinematic_commander',
    'dynamic_controller = mobile_robot_control.entry:dynamic_controller',
    'plant_simulator = mobile_robot_control.entry:plant_simulator',
    'wheel_odometry = mobile_robot_control.entry:wheel_odometry',
    'bringup = mobile_robot_control.entry:bringup',
    'recorder = mobile_robot_control.entry:recorder',
    'player = mobile_robot_control.entry:player',
    'path_visualizer = mobile_robot_control.entry:path_visualizer',
    'viewer = mobile_robot_control.entry:viewer',
    # the commands that are not nodes
    'simulate = mobile_robot_control.cli:simulate_main',
    'report = mobile_robot_control.cli:report_main',
    'demo = mobile_robot_control.cli:demo_main',
    'compare_controllers = mobile_robot_control.cli:compare_main',
    'compare_physics = mobile_robot_control.analysis.physics:main',
    'montecarlo = mobile_robot_control.cli:montecarlo_main',
    'identify = mobile_robot_control.analysis.identify:main',
    'tune = mobile_robot_control.analysis.tune:main',
    'parameter_docs = mobile_robot_control.nodes.doc:main',
    'security_policy = mobile_robot_control.security:main',
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'benchmarks']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + ['config/fastdds.xml']),
        ('share/' + package_name + '/config/ros2_control', glob('config/ros2_control/*')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config/studies', glob('config/studies/*.yaml')),
        ('share/' + package_name + '/security', glob('security/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='mobile_robot_control maintainers',
    maintainer_email='maintainers@mobile-robot-control.invalid',
    description='Robust adaptive torque-level control of a nonholonomic mobile robot (ROS 2).',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': CONSOLE_SCRIPTS,
    },
)
