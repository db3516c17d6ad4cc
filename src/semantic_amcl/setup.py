# Installed by catkin_python_setup(); do not run directly.
from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(
    packages=["semantic_amcl", "semantic_amcl.map", "semantic_amcl.sensors", "semantic_amcl.pf", "semantic_amcl.ros"],
    package_dir={"": "src"}))
