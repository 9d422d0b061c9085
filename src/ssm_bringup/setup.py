"""ament_python package: installable with pip (editable) and with colcon (see package.xml)."""

from pathlib import Path

from setuptools import find_packages, setup

NAME = "ssm_bringup"
HERE = Path(__file__).resolve().parent


def data_tree(folder):
    """(share/<pkg>/<folder>/..., [files]) pairs for every file below ``folder``."""
    entries = []
    for path in sorted((HERE / folder).rglob("*")):
        if path.is_file():
            rel = path.relative_to(HERE)
            entries.append((f"share/{NAME}/{rel.parent}", [str(rel)]))
    return entries


setup(
    name=NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={NAME: ["py.typed", "data/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{NAME}"]),
        (f"share/{NAME}", ["package.xml"]),
        *data_tree("config"),
        *data_tree("launch"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="SSM cell maintainers",
    maintainer_email="maintainers@ssm-cell.invalid",
    description="Parameter files, launch file, launcher and the batch study of the SSM cell.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ssm-cell = ssm_bringup.launcher:main",
            "ssm-study = ssm_bringup.study:main",
            "ssm-study-compare = ssm_bringup.study_compare:main",
            "ssm-safety = ssm_bringup.safety_cli:main",
            "ssm-sweep = ssm_bringup.sweep:main",
            "ssm-params = ssm_bringup.params_cli:main",
        ],
    },
)
