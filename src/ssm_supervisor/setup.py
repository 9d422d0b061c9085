"""ament_python package: installable with pip (editable) and with colcon (see package.xml)."""

from setuptools import find_packages, setup

NAME = "ssm_supervisor"


setup(
    name=NAME,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={NAME: ["py.typed", "data/*", "data/robots/*/*.yaml", "data/robots/*/tasks/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{NAME}"]),
        (f"share/{NAME}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="SSM cell maintainers",
    maintainer_email="maintainers@ssm-cell.invalid",
    description="SSM safety core and the 20 Hz supervisor node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "supervisor = ssm_supervisor.node:main",
        ],
    },
)
