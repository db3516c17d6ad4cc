# Installed by catkin_python_setup(); do not run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["birs_planner"] + ["birs_planner." + sub for sub in (
    "bim", "common", "grid", "gui", "model", "navigation", "planning", "reporting", "ros")], package_dir={"": "src"}))
