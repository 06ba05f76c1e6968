"""The example problem files, shipped in the wheel as the package
``planner.examples`` (pyproject.toml maps it onto this folder): ``planner
init --example NAME`` prints ``NAME.yaml``, ``planner init --list`` names them."""
