# Installed by catkin_python_setup(); do not run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["bim_map_merge", "bim_map_merge.ros"], package_dir={"": "src"}))
