from setuptools import setup
from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=["agsim_aico", "agsim_aico.experiments"], package_dir={"": "src"}))
