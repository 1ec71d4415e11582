"""The wheel's packages: every package under src/, and the top-level conf/, sweeps/ and analysis/
inside ablate_rl as ablate_rl/shipped/<folder> (where ablate_rl.config.layout finds them once installed).
Code, since pyproject.toml's `packages` is either found in one folder or listed by hand; the rest
of the packaging is in pyproject.toml."""

from setuptools import find_namespace_packages, setup

SHIPPED = ("conf", "sweeps", "analysis")
#: each shipped folder and every folder inside it, as a package of data (its files: package-data)
DATA = [p for folder in SHIPPED for p in find_namespace_packages(".", include=[folder, f"{folder}.*"])]

setup(
    packages=[*find_namespace_packages("src"), *(f"ablate_rl.shipped.{p}" for p in DATA)],
    package_dir={"": "src", **{f"ablate_rl.shipped.{folder}": folder for folder in SHIPPED}},
)
