"""What pyproject.toml cannot say: the top-level ``urdf/`` folder ships inside the package as ``pmp_schema/urdf``."""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["pmp_schema*"]), "pmp_schema.urdf"],
    package_dir={"pmp_schema.urdf": "urdf"},
    package_data={"pmp_schema": ["py.typed"], "pmp_schema.urdf": ["**/*"]},
)
